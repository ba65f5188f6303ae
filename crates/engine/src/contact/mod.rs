//! The contact law, composed from its parts: [`normal`] (linear spring, or Hertzian:
//! [`NormalModel`], a scene's `contact.normal`), [`damping`] (absolute
//! dashpots), [`tangential`] (spring with history, tangent-plane rotation, Coulomb cap). This is
//! the only place the pair force is written: every pair loop in `force.rs` (scalar, AVX2,
//! AVX-512) runs this one definition, and only supplies the inputs (separation, radii, relative
//! velocities, the stored spring) and accumulates the results.
//!
//! The law is the paper's (section 2, eq. 1; Silbert et al. 2001):
//! f^n = k_n delta_n n - gamma_n v^n, f^t = -k_t delta_t - gamma_t v^t, |f^t| <= mu |f^n|.
//! Kernels are chosen once per run from the scene (const generics, monomorphised): `FRIC`
//! (mu > 0 or tangential spring used: history and spins), `DAMP` (e < 1: dashpots).
//!
//! Generic over lanes ([`crate::lanes::Lanes`]): `f64` for one contact, four or eight contacts
//! in a SIMD vector. The law's coefficients are broadcast once per kernel call
//! ([`ContactLaw::lanes`] -> [`LawLanes`]); branches are selects with lane masks (a rare
//! branch, such as the spring's direct rescale or the Coulomb cap, runs only if a lane needs it).
//! The composition is [`normal_and_overlap`] (geometry), [`LawLanes::trial`] (normal force,
//! tangential kinematics, trial tangential force, Coulomb test) and [`LawLanes::finish`] (cap,
//! total force, torques); the AVX-512 loop keeps the [`Trial`] between two passes.
//!
//! Arithmetic: every a b + c of the law is one fused multiply-add (`vec3::fdot`, `fcross`,
//! `faxpy`, [`Lanes::fma`]), one rounding instead of two, and every other operation one IEEE
//! operation, the same in every lane width: all kernels give the same bits
//! (`tests/simd_kernel.rs` checks the law on random contacts in every width, and the loops'
//! packing around it).
//!
//! A new sub-model is written here once, in [`Lanes`] operations, and called from
//! [`LawLanes::trial`] or [`LawLanes::finish`]; its coefficients go into [`LawLanes`].

pub mod damping;
pub mod normal;
pub mod tangential;

use crate::lanes::Lanes;
use crate::vec3::{fcross, fdot, lscale, V3};
use granshear_scene::{CoulombNormal, NormalForce, Scene, SlidingRule};
pub use normal::NormalModel;
pub use tangential::{TangentialLanes, TangentialLaw, TangentialTrial};

/// All coefficients of the pair law, in the scene's units, validated on construction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    pub kn: f64,
    pub gamma_n: f64,
    /// The elastic normal force (the scene's `contact.normal`).
    pub normal: NormalModel,
    pub tangential: TangentialLaw,
    /// The torque on j with the wrong sign (true only under the deliberate fault
    /// `torque_j_sign`).
    pub torque_j_sign: bool,
}

impl ContactLaw {
    /// Build from a scene with friction coefficient `mu` (stage-dependent: mu0 in preparation,
    /// the scene's mu during shear).
    pub fn from_scene(scene: &Scene, mu: f64) -> Result<ContactLaw, String> {
        let d = scene.derived();
        let c = &scene.contact;
        damping::validate(d.gamma_n, d.meff, c.kn, "gamma_n")?;
        damping::validate(d.gamma_t, 2.0 / 7.0 * d.meff, d.kt, "gamma_t")?;
        if !(c.kn.is_finite() && c.kn > 0.0) {
            return Err(format!(
                "contact.kn = {}: allowed a finite number > 0",
                c.kn
            ));
        }
        let tangential = TangentialLaw::new(
            d.kt,
            d.gamma_t,
            mu,
            c.coulomb_normal == CoulombNormal::Total,
            c.sliding == SlidingRule::SpringOnly,
            !scene.faults().no_tangent_projection,
        )?;
        Ok(ContactLaw {
            kn: c.kn,
            gamma_n: d.gamma_n,
            normal: match c.normal {
                NormalForce::Linear => NormalModel::Linear,
                NormalForce::Hertz => NormalModel::Hertz,
            },
            tangential,
            torque_j_sign: scene.faults().torque_j_sign,
        })
    }

    /// The law's coefficients in lanes `L` for a kernel call with time step `dt`; `advance`: a
    /// time step (springs rotated and advanced), not a set-up evaluation.
    ///
    /// # Safety
    /// As [`Lanes::splat`]: the CPU has `L`'s instructions.
    #[inline(always)]
    pub unsafe fn lanes<L: Lanes>(&self, dt: f64, advance: bool) -> LawLanes<L> {
        // SAFETY: the caller's
        unsafe {
            LawLanes {
                kn: L::splat(self.kn),
                gamma_n: L::splat(self.gamma_n),
                normal: self.normal,
                zero: L::splat(0.0),
                one: L::splat(1.0),
                tangential: self.tangential.lanes(dt, advance),
                torque_j_sign: self.torque_j_sign,
            }
        }
    }

    /// [`ContactLaw::lanes`] for one contact at a time (the scalar loop).
    #[inline(always)]
    pub fn scalar(&self, dt: f64, advance: bool) -> LawLanes<f64> {
        // SAFETY: f64 lanes need no instruction set
        unsafe { self.lanes(dt, advance) }
    }

    /// Stored elastic energy of a contact (normal + tangential springs).
    #[inline(always)]
    pub fn energy(&self, overlap: f64, shear: V3) -> f64 {
        self.normal.energy(self.kn, overlap) + self.tangential.energy(shear)
    }
}

/// The unit normal n = d / |d| and the overlap r_i + r_j - |d| of contacts with separation `d`
/// (j's image to i) and |d|^2 = `r2`, radii `ri`, `rj` (a square root and a division).
#[inline(always)]
pub fn normal_and_overlap<L: Lanes>(one: L, d: [L; 3], r2: L, ri: L, rj: L) -> ([L; 3], L) {
    let rsum = ri + rj;
    let r = r2.sqrt();
    let inv = one / r;
    ([d[0] * inv, d[1] * inv, d[2] * inv], rsum - r)
}

/// One component of a contact's velocity inputs from its two particles: v_i - v_j and the
/// radius-weighted spin sum r_j w_j + r_i w_i (fused). Component by component, so the SIMD
/// loops also apply it to (x, y, z, 0) rows of one contact before transposing them.
#[inline(always)]
pub fn relative_velocity<L: Lanes>(vi: L, vj: L, wi: L, wj: L, ri: L, rj: L) -> (L, L) {
    (vi - vj, rj.fma(wj, ri * wi))
}

/// [`ContactLaw`]'s coefficients in lanes `L` ([`ContactLaw::lanes`]), the form every kernel
/// runs the law in.
#[derive(Debug, Clone, Copy)]
pub struct LawLanes<L> {
    pub kn: L,
    pub gamma_n: L,
    pub normal: NormalModel,
    pub zero: L,
    pub one: L,
    pub tangential: TangentialLanes<L>,
    /// [`ContactLaw::torque_j_sign`].
    pub torque_j_sign: bool,
}

/// The law up to the Coulomb test ([`LawLanes::trial`]), the input of [`LawLanes::finish`]. The
/// AVX-512 loop keeps it between its two passes.
#[derive(Debug, Clone, Copy)]
pub struct Trial<L: Lanes> {
    /// Unit normal, j to i.
    pub n: [L; 3],
    /// Normal force's magnitude (spring plus dashpot).
    pub fnm: L,
    /// Tangential relative velocity of the contact points.
    pub vt: [L; 3],
    pub tangential: TangentialTrial<L>,
}

/// What the law gives for contacts: force on i (on j the opposite), the torques r_i n x f_t and
/// r_j n x f_t (subtracted from i and j), the spring to store, the sliding lanes.
#[derive(Debug, Clone, Copy)]
pub struct PairForce<L: Lanes> {
    pub f: [L; 3],
    pub ti: [L; 3],
    pub tj: [L; 3],
    pub spring: [L; 3],
    pub sliding: L::Mask,
}

impl<L: Lanes> LawLanes<L> {
    /// The composition's first half, on the lanes of `active`: normal force ([`normal`], with
    /// its dashpot from [`damping`] under DAMP), then with FRIC the tangential kinematics and
    /// the tangential trial force with the Coulomb test ([`tangential`]). Inputs: unit normal
    /// `n` and `overlap` ([`normal_and_overlap`]), `vr` = v_i - v_j (with the image's velocity
    /// shift), `w` = r_j w_j + r_i w_i ([`relative_velocity`]), the stored `spring`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the contact's geometry and state, plain values
    pub fn trial<const FRIC: bool, const DAMP: bool>(
        &self,
        n: [L; 3],
        overlap: L,
        vr: [L; 3],
        w: [L; 3],
        spring: [L; 3],
        active: <L as Lanes>::Mask,
    ) -> Trial<L> {
        let vn = fdot(vr, n);
        let fel = self.normal.force(self.kn, overlap);
        let fnm = if DAMP {
            damping::with_normal_dashpot(fel, self.gamma_n, vn)
        } else {
            fel
        };
        let zero = self.zero;
        if !FRIC {
            return Trial {
                n,
                fnm,
                vt: [zero; 3],
                tangential: TangentialTrial {
                    ft: [zero; 3],
                    spring,
                    f2: zero,
                    cap: zero,
                    sliding: zero.lt(zero),
                },
            };
        }
        // v_t = v_r - v_n n - w x n
        let wxn = fcross(w, n);
        let vt = [
            vn.fnma(n[0], vr[0]) - wxn[0],
            vn.fnma(n[1], vr[1]) - wxn[1],
            vn.fnma(n[2], vr[2]) - wxn[2],
        ];
        let cap_n = if self.tangential.cap_total {
            fnm.abs()
        } else {
            fel
        };
        let tangential = self.tangential.trial::<DAMP>(n, vt, spring, cap_n, active);
        Trial {
            n,
            fnm,
            vt,
            tangential,
        }
    }

    /// The composition's second half: the Coulomb cap ([`tangential`]), the total force
    /// f_n n + f_t (fused) and the torques with the radii `ri`, `rj`. Without FRIC the force
    /// is f_n n alone.
    #[inline(always)]
    pub fn finish<const FRIC: bool, const DAMP: bool>(
        &self,
        t: Trial<L>,
        ri: L,
        rj: L,
    ) -> PairForce<L> {
        let n = t.n;
        let zero = self.zero;
        if !FRIC {
            return PairForce {
                f: lscale(n, t.fnm),
                ti: [zero; 3],
                tj: [zero; 3],
                spring: t.tangential.spring,
                sliding: t.tangential.sliding,
            };
        }
        let sliding = t.tangential.sliding;
        let (ft, spring) = self.tangential.cap::<DAMP>(t.vt, t.tangential);
        let f = [
            t.fnm.fma(n[0], ft[0]),
            t.fnm.fma(n[1], ft[1]),
            t.fnm.fma(n[2], ft[2]),
        ];
        let tq = fcross(n, ft);
        // under the fault the torque on j is -r_j n x f_t, which its subtraction adds
        let rj = if self.torque_j_sign { zero - rj } else { rj };
        PairForce {
            f,
            ti: lscale(tq, ri),
            tj: lscale(tq, rj),
            spring,
            sliding,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two particles in a dilute box, the law's inputs given as `[contact]` lines.
    fn scene(contact: &str) -> Scene {
        let text = format!(
            "name = \"pair\"\n[particles]\ncount = 2\n[contact]\n{contact}\n\
             [preparation]\nnu0 = 0.01\nmu0 = 0.0\nnu = 0.01\n[shear]\nrate = 0.0\nstrain = 0.1\n"
        );
        Scene::from_toml_str(&text, "pair.toml").unwrap()
    }

    #[test]
    fn from_scene_refuses_a_normal_stiffness_that_is_not_a_finite_positive_number() {
        // a scene file is validated when loaded; the law refuses on its own a k_n set after
        // loading (e_n = 1: no dashpot, so the stiffness is the first thing checked)
        let mut sc = scene("en = 1.0");
        assert_eq!(ContactLaw::from_scene(&sc, 0.3).unwrap().kn, 1.0);
        for kn in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            sc.contact.kn = kn;
            assert_eq!(
                ContactLaw::from_scene(&sc, 0.3),
                Err(format!("contact.kn = {kn}: allowed a finite number > 0"))
            );
        }
    }

    #[test]
    fn from_scene_takes_the_scenes_sliding_rule_and_coulomb_normal() {
        let cases = [
            ("", false, true),
            ("sliding = \"spring-only\"", true, true),
            ("coulomb_normal = \"elastic\"", false, false),
        ];
        for (line, spring_only, cap_total) in cases {
            let law = ContactLaw::from_scene(&scene(&format!("en = 0.7\n{line}")), 0.3).unwrap();
            let t = law.tangential;
            assert_eq!(
                (t.spring_only, t.cap_total),
                (spring_only, cap_total),
                "{line}"
            );
            // a sliding contact (|f_n| = 0.01, cap 0.003): the spring-only rule leaves the
            // spring alone at the cap, the other the spring plus dashpot force
            let (vt, mut s) = ([0.1, 0.0, 0.0], [0.5, 0.0, 0.0]);
            let (f, sliding) = t.step::<true>([0.0, 0.0, 1.0], vt, &mut s, 0.01, 0.01, true);
            assert!(sliding, "{line}");
            assert!((f[0] + 0.003).abs() < 1e-15, "{line}: {f:?}");
            let held = if spring_only {
                -t.kt * s[0]
            } else {
                -t.kt * s[0] - t.gamma_t * vt[0]
            };
            assert!((held + 0.003).abs() < 1e-15, "{line}: {held}");
        }
    }

    #[test]
    fn from_scene_rotates_the_spring_unless_the_fault_is_injected() {
        let mut sc = scene("en = 0.7");
        assert!(ContactLaw::from_scene(&sc, 0.3).unwrap().tangential.project);
        sc.inject_faults(granshear_scene::Faults {
            no_tangent_projection: true,
            ..Default::default()
        });
        assert!(!ContactLaw::from_scene(&sc, 0.3).unwrap().tangential.project);
    }

    #[test]
    fn heavy_particles_with_strong_tangential_damping_are_accepted() {
        // m_eff = 2.6 (density 10) and e_t = 0.1: gamma_t is its critical damping
        // 2 sqrt((2/7) m_eff k_t) times sqrt(ln^2 e_t / (pi^2 + ln^2 e_t)) = 0.591
        let mut sc = scene("en = 0.7\net = 0.1");
        sc.particles.density = 10.0;
        let d = sc.derived();
        let law = ContactLaw::from_scene(&sc, 0.3).unwrap();
        assert_eq!(law.tangential.gamma_t, d.gamma_t);
        let ratio = d.gamma_t / (2.0 * (2.0 / 7.0 * d.meff * d.kt).sqrt());
        assert!((ratio - 0.591).abs() < 1e-3, "{ratio}");
    }

    #[test]
    fn tangential_velocity_of_the_contact_points_includes_the_spins() {
        // contact point of i at -r_i n, of j at +r_j n: v_t = v_r - v_n n - (r_i w_i + r_j w_j) x n
        let law = ContactLaw {
            kn: 1.0,
            gamma_n: 0.0,
            normal: NormalModel::Linear,
            tangential: TangentialLaw::new(2.0 / 7.0, 0.0, 0.3, true, false, true).unwrap(),
            torque_j_sign: false,
        };
        let n = [0.6, 0.0, 0.8];
        let w = [0.2, 0.5, 0.1];
        // w x n = (0.4, -0.1, -0.3); v_r = 0
        let t = law
            .scalar(0.01, true)
            .trial::<true, false>(n, 0.01, [0.0; 3], w, [0.0; 3], true);
        let want = [-0.4, 0.1, 0.3];
        for a in 0..3 {
            assert!((t.vt[a] - want[a]).abs() < 1e-15, "{:?}", t.vt);
        }
    }
}
