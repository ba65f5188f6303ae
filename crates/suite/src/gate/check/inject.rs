//! Deliberate physics errors ([`Injection`]) the gate applies to its scenes to show that it
//! catches them (`granshear gate --inject`).

use super::*;
use granshear_scene::Faults;

/// A deliberate physics error, applied to every gate scene (never to the baseline).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Injection {
    /// Tangential stiffness multiplied by this factor (k_t / k_n = 2/7 * factor).
    KtScale(f64),
    /// Normal restitution set to this value (e_t and k_t kept as they were).
    En(f64),
    /// Shear-stage friction coefficient set to this value.
    Mu(f64),
    /// The tangential spring is not rotated into the current tangent plane.
    NoTangentProjection,
    /// The Lees-Edwards velocity shift of images across the sheared boundary is omitted.
    NoLeVelocityShift,
    /// Both dashpots derived with the pair's mass m instead of its effective mass m/2
    /// (gamma_n and gamma_t x sqrt 2), k_t and the time step kept: set through e_n, e_t.
    WrongEffectiveMass,
    /// The tangential dashpot derived on m_eff instead of the sticking contact's (2/7) m_eff
    /// (gamma_t x sqrt(7/2)), k_t kept: set through e_t.
    TangentialDashpotMass,
    /// The Coulomb test and cap on the tangential spring alone, the dashpot dropped while
    /// sliding (the spring-only sliding rule in a scene that uses spring plus dashpot).
    CapSpringOnly,
    /// The torque on particle j with the wrong sign, in every pair loop (scalar, AVX2,
    /// AVX-512).
    TorqueJSign,
    /// The derived k_t default with 1/3 instead of 2/7 (where the scene leaves
    /// `contact.kt_over_kn` unset, as the gate scenes do).
    KtDefaultOneThird,
    /// The Lees-Edwards image offset one step late: each shear step's forces see the previous
    /// step's offset.
    LeOffsetLate,
    /// The sign of sigma_xz flipped in the observables.
    SxzSign,
}

/// The restitution whose dashpot ([`granshear_scene::dashpot_for_restitution`]) on an oscillator
/// of mass `m` and stiffness `k` is `gamma` (below critical damping).
pub(super) fn restitution_for_dashpot(m: f64, k: f64, gamma: f64) -> f64 {
    let g = gamma / (2.0 * (m * k).sqrt());
    (-std::f64::consts::PI * g / (1.0 - g * g).sqrt()).exp()
}

impl Injection {
    /// Apply to a scene.
    pub fn apply(&self, scene: &mut Scene) {
        match *self {
            Injection::KtScale(f) => {
                let kt = scene.derived().kt;
                scene.contact.kt_over_kn = Some(kt / scene.contact.kn * f);
            }
            Injection::En(e) => {
                let kt = scene.derived().kt;
                scene.contact.et = Some(scene.et());
                scene.contact.kt_over_kn = Some(kt / scene.contact.kn);
                scene.contact.en = e;
            }
            Injection::Mu(m) => scene.contact.mu = m,
            Injection::NoTangentProjection => scene.inject_faults(Faults {
                no_tangent_projection: true,
                ..scene.faults()
            }),
            Injection::NoLeVelocityShift => scene.inject_faults(Faults {
                no_le_velocity_shift: true,
                ..scene.faults()
            }),
            Injection::WrongEffectiveMass => {
                let d = scene.derived();
                let kn = scene.contact.kn;
                let en = restitution_for_dashpot(d.meff, kn, 2f64.sqrt() * d.gamma_n);
                if d.gamma_t > 0.0 {
                    let mt = 2.0 / 7.0 * d.meff;
                    scene.contact.et =
                        Some(restitution_for_dashpot(mt, d.kt, 2f64.sqrt() * d.gamma_t));
                }
                scene.contact.kt_over_kn = Some(d.kt / kn);
                scene.contact.en = en;
                // the time step of the correct law: dt = dt_over_tc t_c(e_n)
                scene.integration.dt_over_tc *=
                    d.tc / granshear_scene::contact_duration(d.meff, kn, en);
            }
            Injection::TangentialDashpotMass => {
                let d = scene.derived();
                if d.gamma_t > 0.0 {
                    let mt = 2.0 / 7.0 * d.meff;
                    scene.contact.et =
                        Some(restitution_for_dashpot(mt, d.kt, 3.5f64.sqrt() * d.gamma_t));
                }
                scene.contact.kt_over_kn = Some(d.kt / scene.contact.kn);
            }
            Injection::CapSpringOnly => {
                scene.contact.sliding = granshear_scene::SlidingRule::SpringOnly
            }
            Injection::TorqueJSign => scene.inject_faults(Faults {
                torque_j_sign: true,
                ..scene.faults()
            }),
            Injection::KtDefaultOneThird => scene.inject_faults(Faults {
                kt_default_one_third: true,
                ..scene.faults()
            }),
            Injection::LeOffsetLate => scene.inject_faults(Faults {
                le_offset_late: true,
                ..scene.faults()
            }),
            Injection::SxzSign => scene.inject_faults(Faults {
                sxz_sign: true,
                ..scene.faults()
            }),
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Injection::KtScale(f) => format!("kt-scale={f}"),
            Injection::En(e) => format!("en={e}"),
            Injection::Mu(m) => format!("mu={m}"),
            Injection::NoTangentProjection => "no-tangent-projection".into(),
            Injection::NoLeVelocityShift => "no-le-velocity-shift".into(),
            Injection::WrongEffectiveMass => "wrong-meff".into(),
            Injection::TangentialDashpotMass => "dashpot-wrong-mass".into(),
            Injection::CapSpringOnly => "cap-spring-only".into(),
            Injection::TorqueJSign => "torque-j-sign".into(),
            Injection::KtDefaultOneThird => "kt-default-1-3".into(),
            Injection::LeOffsetLate => "le-offset-late".into(),
            Injection::SxzSign => "sxz-sign".into(),
        }
    }
}

impl FromStr for Injection {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let allowed = "allowed: kt-scale=F (F in (0, 10]), en=E (E in (0, 1]), mu=M (M in [0, 10]), no-tangent-projection, no-le-velocity-shift, wrong-meff, dashpot-wrong-mass, cap-spring-only, torque-j-sign, kt-default-1-3, le-offset-late, sxz-sign";
        let num = |v: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .map_err(|_| format!("--inject {s:?}: {v:?} is not a number; {allowed}"))
        };
        let out = match s.split_once('=') {
            Some(("kt-scale", v)) => Injection::KtScale(num(v)?),
            Some(("en", v)) => Injection::En(num(v)?),
            Some(("mu", v)) => Injection::Mu(num(v)?),
            None if s == "no-tangent-projection" => Injection::NoTangentProjection,
            None if s == "no-le-velocity-shift" => Injection::NoLeVelocityShift,
            None if s == "wrong-meff" => Injection::WrongEffectiveMass,
            None if s == "dashpot-wrong-mass" => Injection::TangentialDashpotMass,
            None if s == "cap-spring-only" => Injection::CapSpringOnly,
            None if s == "torque-j-sign" => Injection::TorqueJSign,
            None if s == "kt-default-1-3" => Injection::KtDefaultOneThird,
            None if s == "le-offset-late" => Injection::LeOffsetLate,
            None if s == "sxz-sign" => Injection::SxzSign,
            _ => return Err(format!("--inject {s:?} is unknown; {allowed}")),
        };
        let ok = match out {
            Injection::KtScale(f) => f > 0.0 && f <= 10.0,
            Injection::En(e) => e > 0.0 && e <= 1.0,
            Injection::Mu(m) => (0.0..=10.0).contains(&m),
            _ => true,
        };
        if ok {
            Ok(out)
        } else {
            Err(format!("--inject {s:?}: value out of range; {allowed}"))
        }
    }
}
