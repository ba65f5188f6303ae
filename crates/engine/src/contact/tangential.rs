//! Tangential spring with history and Coulomb cap (paper, section 2:
//! f^t = -k_t delta_t t - gamma_t v^t, |f^t| <= mu |f^n|; Luding 2008 for keeping delta_t in the
//! tangent plane).
//!
//! Each step, for a contact with unit normal n (from j to i) and tangential relative velocity of
//! the contact points v_t:
//! 1. rotate: delta_t <- delta_t - (delta_t . n) n, rescaled to its previous length, so the
//!    spring stays in the current tangent plane as the contact rotates (skipped under the
//!    deliberate fault `no_tangent_projection`);
//! 2. integrate: delta_t <- delta_t + v_t dt;
//! 3. trial force f_t = -k_t delta_t - gamma_t v_t;
//! 4. Coulomb cap with the scene's conventions:
//!    * [`CoulombNormal`]: the cap uses |f_n| of spring plus dashpot (`Total`) or k_n delta_n
//!      (`Elastic`);
//!    * [`SlidingRule::SpringAndDashpot`]: if |f_t| > mu |f_n|, f_t is scaled to the cap and the
//!      spring is reset so that -k_t delta_t - gamma_t v_t equals it (LAMMPS gran/hooke/history);
//!    * [`SlidingRule::SpringOnly`]: if |k_t delta_t| > mu |f_n|, the spring alone is truncated
//!      to the cap and the dashpot is dropped, f_t = -k_t delta_t (LIGGGHTS, Cundall-Strack).
//!
//! [`CoulombNormal`]: granshear_scene::CoulombNormal
//! [`SlidingRule::SpringAndDashpot`]: granshear_scene::SlidingRule
//! [`SlidingRule::SpringOnly`]: granshear_scene::SlidingRule

use crate::vec3::{faxpy, fdot, norm2, scale, V3};

/// Below this relative loss of spring length^2 by the tangent-plane projection, the rescale
/// to the old length uses its series (see [`TangentialLaw::step`]).
pub(crate) const X_SERIES: f64 = 1e-6;

/// Tangential law coefficients, validated by [`TangentialLaw::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentialLaw {
    pub kt: f64,
    pub gamma_t: f64,
    pub mu: f64,
    /// Cap with spring plus dashpot normal force (true) or spring only (false).
    pub cap_total: bool,
    /// Sliding rule: truncate the spring alone and drop the dashpot (true) or rescale so spring
    /// plus dashpot meet the cap (false).
    pub spring_only: bool,
    /// Rotate the spring into the tangent plane (false only under the deliberate fault).
    pub project: bool,
}

impl TangentialLaw {
    pub fn new(
        kt: f64,
        gamma_t: f64,
        mu: f64,
        cap_total: bool,
        spring_only: bool,
        project: bool,
    ) -> Result<TangentialLaw, String> {
        if !(kt.is_finite() && kt >= 0.0) {
            return Err(format!("contact kt = {kt}: allowed a finite number >= 0"));
        }
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(format!("contact mu = {mu}: allowed a finite number >= 0"));
        }
        if !(gamma_t.is_finite() && gamma_t >= 0.0) {
            return Err(format!("gamma_t = {gamma_t}: allowed a finite number >= 0"));
        }
        Ok(TangentialLaw {
            kt,
            gamma_t,
            mu,
            cap_total,
            spring_only,
            project,
        })
    }

    /// One step of the tangential law. `fn_cap` is |f_n| by the scene's convention. With
    /// `advance` (a time step) the stored spring is rotated into the tangent plane and advanced
    /// by `vt dt`; without it (a set-up evaluation) it is only read, and truncated to the
    /// Coulomb cap when sliding. Returns (force on i, sliding?).
    #[inline(always)]
    pub fn step<const DAMP: bool>(
        &self,
        n: V3,
        vt: V3,
        shear: &mut V3,
        fn_cap: f64,
        dt: f64,
        advance: bool,
    ) -> (V3, bool) {
        if advance && self.project {
            let old2 = fdot(*shear, *shear);
            if old2 > 0.0 {
                // the reciprocal depends on the stored spring only: it is computed while the
                // normal is (not after it, on the step's dependency chain)
                let inv_old2 = 1.0 / old2;
                let sn = fdot(*shear, n);
                faxpy(shear, -sn, n);
                // rescale to the old length: f = sqrt(old2 / new2) = (1 - x)^(-1/2) with
                // x = sn^2 / old2 the relative loss of length^2 (new2 = old2 - sn^2: n is a
                // unit vector). A contact's normal turns little per step (x ~ 1e-8 here), and
                // for x < X_SERIES the series 1 + x/2 + 3x^2/8 is exact to rounding (next
                // term 5x^3/16 < 3e-19): no square root. Otherwise the direct form.
                let x = sn * sn * inv_old2;
                if x < X_SERIES {
                    *shear = scale(*shear, x.mul_add(0.375f64.mul_add(x, 0.5), 1.0));
                } else {
                    let new2 = fdot(*shear, *shear);
                    if new2 > 0.0 {
                        *shear = scale(*shear, (old2 / new2).sqrt());
                    }
                }
            }
        }
        if advance {
            faxpy(shear, dt, vt);
        }
        let cap = self.mu * fn_cap;
        let kt = self.kt;
        if self.spring_only {
            let s2 = kt * kt * fdot(*shear, *shear);
            if s2 > cap * cap {
                let f = if s2 > 0.0 { cap / s2.sqrt() } else { 0.0 };
                *shear = scale(*shear, f);
                return (scale(*shear, -kt), true);
            }
            let mut ft = scale(*shear, -kt);
            if DAMP {
                faxpy(&mut ft, -self.gamma_t, vt);
            }
            return (ft, false);
        }
        let mut ft = scale(*shear, -kt);
        if DAMP {
            faxpy(&mut ft, -self.gamma_t, vt);
        }
        let f2 = fdot(ft, ft);
        if f2 > cap * cap {
            let s = if f2 > 0.0 { cap / f2.sqrt() } else { 0.0 };
            ft = scale(ft, s);
            if kt > 0.0 {
                // spring such that -kt shear - gamma_t vt = ft
                let mut sh = ft;
                if DAMP {
                    faxpy(&mut sh, self.gamma_t, vt);
                }
                *shear = scale(sh, -1.0 / kt);
            }
            return (ft, true);
        }
        (ft, false)
    }

    /// Energy stored in the tangential spring, k_t |delta_t|^2 / 2.
    #[inline(always)]
    pub fn energy(&self, shear: V3) -> f64 {
        0.5 * self.kt * norm2(shear)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vec3::{axpy, dot};

    fn law(project: bool, spring_only: bool) -> TangentialLaw {
        TangentialLaw::new(2.0 / 7.0, 0.033, 0.3, true, spring_only, project).unwrap()
    }

    #[test]
    fn spring_is_rotated_into_the_new_tangent_plane_keeping_its_length() {
        let n = [0.0, 0.6, 0.8];
        let mut s = [1e-3, 1e-3, 0.0];
        let len0 = norm2(s).sqrt();
        let (_, sliding) = law(true, false).step::<true>(n, [0.0; 3], &mut s, 1.0, 0.01, true);
        assert!(!sliding);
        assert!(dot(s, n).abs() < 1e-18, "in plane: {}", dot(s, n));
        assert!((norm2(s).sqrt() - len0).abs() < 1e-15);
        // the deliberate fault leaves it out of the plane
        let mut s = [1e-3, 1e-3, 0.0];
        law(false, false).step::<true>(n, [0.0; 3], &mut s, 1.0, 0.01, true);
        assert!(dot(s, n).abs() > 1e-4);
    }

    #[test]
    fn small_rotations_keep_the_length_as_the_direct_rescale_does() {
        // the normal turns by 1e-6 .. 1e-3 rad (x = sn^2 / |s|^2 from 1e-12 to 1e-6: the
        // series branch), and once by 0.1 rad (the direct branch)
        for (k, theta) in [1e-6f64, 1e-5, 1e-4, 5e-4, 9.9e-4, 0.1].iter().enumerate() {
            let n = [theta.sin(), 0.0, theta.cos()];
            let s0 = [2.5e-3, -1.5e-3, 0.0];
            let len0 = norm2(s0).sqrt();
            let mut s = s0;
            law(true, false).step::<true>(n, [0.0; 3], &mut s, 1.0, 0.01, true);
            assert!(dot(s, n).abs() < 1e-18, "case {k}: in plane {}", dot(s, n));
            let rel = (norm2(s).sqrt() - len0).abs() / len0;
            assert!(rel < 4e-16, "case {k}: relative length change {rel:e}");
            // the direct form on the same projection
            let mut d = s0;
            let sn = dot(d, n);
            axpy(&mut d, -sn, n);
            let d = scale(d, (norm2(s0) / norm2(d)).sqrt());
            for a in 0..3 {
                assert!(
                    (s[a] - d[a]).abs() <= 4.0 * f64::EPSILON * len0,
                    "case {k}: {s:?} {d:?}"
                );
            }
        }
    }

    #[test]
    fn coulomb_cap_and_sliding_rules() {
        let n = [0.0, 0.0, 1.0];
        let vt = [0.1, 0.0, 0.0];
        let fn_cap = 0.01;
        // spring-and-dashpot: |f_t| = mu |f_n| and -kt s - gamma_t vt reproduces it
        let l = law(true, false);
        let mut s = [0.5, 0.0, 0.0];
        let (f, sl) = l.step::<true>(n, vt, &mut s, fn_cap, 0.01, true);
        assert!(sl);
        assert!((norm2(f).sqrt() - 0.3 * fn_cap).abs() < 1e-15);
        let back = -l.kt * s[0] - l.gamma_t * vt[0];
        assert!((back - f[0]).abs() < 1e-15);
        // spring-only: the spring alone is at the cap and the dashpot is dropped
        let l = law(true, true);
        let mut s = [0.5, 0.0, 0.0];
        let (f, sl) = l.step::<true>(n, vt, &mut s, fn_cap, 0.01, true);
        assert!(sl);
        assert!((l.kt * s[0] - 0.3 * fn_cap).abs() < 1e-15);
        assert!((f[0] + 0.3 * fn_cap).abs() < 1e-15);
    }
}
