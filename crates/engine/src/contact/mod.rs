//! The contact law, composed from its parts: [`normal`] (linear spring), [`damping`] (absolute
//! dashpots), [`tangential`] (spring with history, tangent-plane rotation, Coulomb cap). This is
//! the only place the pair force is written; the neighbour loop in `force.rs` only supplies the
//! geometry (overlap, unit normal, relative velocities) and accumulates the result.
//!
//! The law is the paper's (section 2, eq. 1; Silbert et al. 2001):
//! f^n = k_n delta_n n - gamma_n v^n, f^t = -k_t delta_t - gamma_t v^t, |f^t| <= mu |f^n|.
//! Kernels are chosen once per run from the scene (const generics, monomorphised): `FRIC`
//! (mu > 0 or tangential spring used: history and spins), `DAMP` (e < 1: dashpots).
//!
//! Arithmetic: every a b + c of the law is one fused multiply-add (`vec3::fdot`, `fcross`,
//! `faxpy`, `f64::mul_add`), one rounding instead of two; the SIMD kernels in `force.rs` repeat
//! the same operations lane-wise, so all kernels give the same bits. Changing an operation here
//! means changing it there (`tests/simd_kernel.rs` compares the bits).

pub mod damping;
pub mod normal;
pub mod tangential;

use crate::vec3::V3;
use granshear_scene::{CoulombNormal, Scene, SlidingRule};
pub use tangential::TangentialLaw;

/// All coefficients of the pair law, in the scene's units, validated on construction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    pub kn: f64,
    pub gamma_n: f64,
    pub tangential: TangentialLaw,
}

/// What one contact produced.
#[derive(Debug, Clone, Copy)]
pub struct PairForce {
    /// Force on i (on j it is the opposite).
    pub f: V3,
    /// Tangential part of f (for torques).
    pub ft: V3,
    pub sliding: bool,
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
            !scene.faults.no_tangent_projection,
        )?;
        Ok(ContactLaw {
            kn: c.kn,
            gamma_n: d.gamma_n,
            tangential,
        })
    }

    /// The pair force for overlap `overlap` > 0, unit normal n (j to i), relative velocity of
    /// the centres `vn_scalar` = (v_i - v_j) . n and tangential relative velocity of the
    /// contact points `vt`; `shear` is the contact's stored spring, advanced by `vt dt` (and
    /// kept in the tangent plane) only when `advance` is true: a time step, not a set-up
    /// evaluation.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the hot pair kernel: plain values, no struct to build
    pub fn force<const FRIC: bool, const DAMP: bool>(
        &self,
        overlap: f64,
        n: V3,
        vn_scalar: f64,
        vt: V3,
        shear: &mut V3,
        dt: f64,
        advance: bool,
    ) -> PairForce {
        let fel = normal::spring_force(self.kn, overlap);
        let fnm = if DAMP {
            damping::with_normal_dashpot(fel, self.gamma_n, vn_scalar)
        } else {
            fel
        };
        if !FRIC {
            return PairForce {
                f: [fnm * n[0], fnm * n[1], fnm * n[2]],
                ft: [0.0; 3],
                sliding: false,
            };
        }
        let cap_n = if self.tangential.cap_total {
            fnm.abs()
        } else {
            fel
        };
        let (ft, sliding) = self
            .tangential
            .step::<DAMP>(n, vt, shear, cap_n, dt, advance);
        // f_n n + f_t, fused
        let f = [
            fnm.mul_add(n[0], ft[0]),
            fnm.mul_add(n[1], ft[1]),
            fnm.mul_add(n[2], ft[2]),
        ];
        PairForce { f, ft, sliding }
    }

    /// Stored elastic energy of a contact (normal + tangential springs).
    #[inline(always)]
    pub fn energy(&self, overlap: f64, shear: V3) -> f64 {
        normal::spring_energy(self.kn, overlap) + self.tangential.energy(shear)
    }
}
