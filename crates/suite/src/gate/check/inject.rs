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
    /// Preparation only: stage (ii) compresses with the shear's friction mu instead of mu0.
    PrepMu0AsMu,
    /// Preparation only: the compression target's volume fraction multiplied by this factor
    /// (the specimen, and so the shear, at nu x factor).
    PrepNuScale(f64),
    /// Preparation only: the random gas of stage (i) made at this volume fraction nu0.
    PrepNu0(f64),
    /// Preparation only: the relaxation's kinetic-energy threshold ignored (stage (iii) always
    /// runs to max_relax_time).
    PrepNoRelaxThreshold,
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
            Injection::PrepMu0AsMu => scene.preparation.mu0 = scene.contact.mu,
            Injection::PrepNuScale(f) => scene.preparation.nu *= f,
            Injection::PrepNu0(v) => scene.preparation.nu0 = v,
            Injection::PrepNoRelaxThreshold => scene.preparation.ke_threshold = 0.0,
        }
    }

    /// True for the errors of the preparation alone, which do not act on a shear of a stored
    /// specimen (the paired transient and the trajectory layer shear without them).
    pub fn preparation_only(&self) -> bool {
        matches!(
            self,
            Injection::PrepMu0AsMu
                | Injection::PrepNuScale(_)
                | Injection::PrepNu0(_)
                | Injection::PrepNoRelaxThreshold
        )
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
            Injection::PrepMu0AsMu => "prep-mu0-as-mu".into(),
            Injection::PrepNuScale(f) => format!("prep-nu-scale={f}"),
            Injection::PrepNu0(v) => format!("prep-nu0={v}"),
            Injection::PrepNoRelaxThreshold => "prep-no-relax-threshold".into(),
        }
    }
}

impl FromStr for Injection {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let allowed = "allowed: kt-scale=F (F in (0, 10]), en=E (E in (0, 1]), mu=M (M in [0, 10]), no-tangent-projection, no-le-velocity-shift, wrong-meff, dashpot-wrong-mass, cap-spring-only, torque-j-sign, kt-default-1-3, le-offset-late, sxz-sign; preparation only: prep-mu0-as-mu, prep-nu-scale=F (F in [0.9, 1.1]), prep-nu0=V (V in (0, 0.55]), prep-no-relax-threshold";
        let num = |v: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .map_err(|_| format!("--inject {s:?}: {v:?} is not a number; {allowed}"))
        };
        let out = match s.split_once('=') {
            Some(("kt-scale", v)) => Injection::KtScale(num(v)?),
            Some(("en", v)) => Injection::En(num(v)?),
            Some(("mu", v)) => Injection::Mu(num(v)?),
            Some(("prep-nu-scale", v)) => Injection::PrepNuScale(num(v)?),
            Some(("prep-nu0", v)) => Injection::PrepNu0(num(v)?),
            None if s == "no-tangent-projection" => Injection::NoTangentProjection,
            None if s == "no-le-velocity-shift" => Injection::NoLeVelocityShift,
            None if s == "wrong-meff" => Injection::WrongEffectiveMass,
            None if s == "dashpot-wrong-mass" => Injection::TangentialDashpotMass,
            None if s == "cap-spring-only" => Injection::CapSpringOnly,
            None if s == "torque-j-sign" => Injection::TorqueJSign,
            None if s == "kt-default-1-3" => Injection::KtDefaultOneThird,
            None if s == "le-offset-late" => Injection::LeOffsetLate,
            None if s == "sxz-sign" => Injection::SxzSign,
            None if s == "prep-mu0-as-mu" => Injection::PrepMu0AsMu,
            None if s == "prep-no-relax-threshold" => Injection::PrepNoRelaxThreshold,
            _ => return Err(format!("--inject {s:?} is unknown; {allowed}")),
        };
        let ok = match out {
            Injection::KtScale(f) => f > 0.0 && f <= 10.0,
            Injection::En(e) => e > 0.0 && e <= 1.0,
            Injection::Mu(m) => (0.0..=10.0).contains(&m),
            Injection::PrepNuScale(f) => (0.9..=1.1).contains(&f),
            Injection::PrepNu0(v) => v > 0.0 && v <= 0.55,
            _ => true,
        };
        if ok {
            Ok(out)
        } else {
            Err(format!("--inject {s:?}: value out of range; {allowed}"))
        }
    }
}
