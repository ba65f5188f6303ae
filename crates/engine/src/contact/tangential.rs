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

use crate::lanes::{Lanes, Mask};
use crate::vec3::{faxpy, fdot, lscale, norm2, V3};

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

    /// The coefficients in lanes `L` for a kernel call with time step `dt`; `advance`: a time
    /// step (the spring is rotated and advanced), not a set-up evaluation.
    ///
    /// # Safety
    /// As [`Lanes::splat`]: the CPU has `L`'s instructions.
    #[inline(always)]
    pub unsafe fn lanes<L: Lanes>(&self, dt: f64, advance: bool) -> TangentialLanes<L> {
        // SAFETY: the caller's
        let s = |x: f64| unsafe { L::splat(x) };
        TangentialLanes {
            mu: s(self.mu),
            neg_kt: s(-self.kt),
            kt2: s(self.kt * self.kt),
            gamma_t: s(self.gamma_t),
            neg_inv_kt: s(-1.0 / self.kt),
            dt: s(dt),
            zero: s(0.0),
            one: s(1.0),
            half: s(0.5),
            three_eighths: s(0.375),
            x_series: s(X_SERIES),
            cap_total: self.cap_total,
            spring_only: self.spring_only,
            advance,
            project: advance && self.project,
            reset: self.kt > 0.0,
        }
    }

    /// One step of the tangential law on one contact (the scalar form of
    /// [`TangentialLanes::trial`] and [`TangentialLanes::cap`]). `fn_cap` is |f_n| by the
    /// scene's convention. With `advance` (a time step) the stored spring is rotated into the
    /// tangent plane and advanced by `vt dt`; without it (a set-up evaluation) it is only read,
    /// and truncated to the Coulomb cap when sliding. Returns (force on i, sliding?).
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
        // SAFETY: f64 lanes need no instruction set
        let tl = unsafe { self.lanes::<f64>(dt, advance) };
        let t = tl.trial::<DAMP>(n, vt, *shear, fn_cap, true);
        let sliding = t.sliding;
        let (ft, spring) = tl.cap::<DAMP>(vt, t);
        *shear = spring;
        (ft, sliding)
    }

    /// Energy stored in the tangential spring, k_t |delta_t|^2 / 2.
    #[inline(always)]
    pub fn energy(&self, shear: V3) -> f64 {
        0.5 * self.kt * norm2(shear)
    }
}

/// The tangential law's coefficients in lanes `L` ([`TangentialLaw::lanes`]: each broadcast
/// once per kernel call), with the scene's conventions as flags.
#[derive(Debug, Clone, Copy)]
pub struct TangentialLanes<L> {
    pub mu: L,
    pub neg_kt: L,
    pub kt2: L,
    pub gamma_t: L,
    pub neg_inv_kt: L,
    pub dt: L,
    pub zero: L,
    pub one: L,
    pub half: L,
    pub three_eighths: L,
    pub x_series: L,
    /// Cap with spring plus dashpot normal force (true) or spring only (false).
    pub cap_total: bool,
    /// The sliding rule of [`TangentialLaw::spring_only`].
    pub spring_only: bool,
    /// Advance the spring by `vt dt` (a time step).
    pub advance: bool,
    /// Rotate the spring into the tangent plane first (a time step, without the fault).
    pub project: bool,
    /// A sliding spring is reset to the capped force (needs k_t > 0).
    pub reset: bool,
}

/// The tangential law up to the Coulomb test ([`TangentialLanes::trial`]), the input of the
/// cap ([`TangentialLanes::cap`]).
#[derive(Debug, Clone, Copy)]
pub struct TangentialTrial<L: Lanes> {
    /// Trial force -k_t delta_t - gamma_t v_t (the dashpot only with DAMP).
    pub ft: [L; 3],
    /// The spring, rotated and advanced.
    pub spring: [L; 3],
    /// The squared force the cap bounds: |f_t|^2, or |k_t delta_t|^2 under the spring-only rule.
    pub f2: L,
    /// mu |f_n|.
    pub cap: L,
    /// Lanes over the cap (only `active` ones).
    pub sliding: L::Mask,
}

impl<L: Lanes> TangentialLanes<L> {
    /// Steps 1-3 of the module doc and the Coulomb test, on the lanes of `active` (the others
    /// never slide and never take the rare branch below): unit normal `n`, tangential relative
    /// velocity `vt`, the stored `spring`, `fn_cap` = |f_n| by the scene's convention. Branches
    /// become selects; the projection's direct rescale (a division and a square root) runs only
    /// if an active lane with a spring needs it.
    #[inline(always)]
    pub fn trial<const DAMP: bool>(
        &self,
        n: [L; 3],
        vt: [L; 3],
        spring: [L; 3],
        fn_cap: L,
        active: L::Mask,
    ) -> TangentialTrial<L> {
        let (zero, one) = (self.zero, self.one);
        let mut sp = spring;
        if self.project {
            let old2 = fdot(sp, sp);
            let has = old2.gt(zero);
            // the reciprocal depends on the stored spring only: it is computed while the
            // normal is (not after it, on the step's dependency chain)
            let inv_old2 = one / old2;
            let sn = fdot(sp, n);
            let pr = [
                sn.fnma(n[0], sp[0]),
                sn.fnma(n[1], sp[1]),
                sn.fnma(n[2], sp[2]),
            ];
            // rescale to the old length: f = sqrt(old2 / new2) = (1 - x)^(-1/2) with
            // x = sn^2 / old2 the relative loss of length^2 (new2 = old2 - sn^2: n is a
            // unit vector). A contact's normal turns little per step (x ~ 1e-8 here), and
            // for x < X_SERIES the series 1 + x/2 + 3x^2/8 is exact to rounding (next
            // term 5x^3/16 < 3e-19): no square root. Otherwise the direct form (the
            // projection alone if new2 = 0).
            let x = (sn * sn) * inv_old2;
            let series = x.fma(self.three_eighths.fma(x, self.half), one);
            let use_series = x.lt(self.x_series);
            let need = (has & active).and_not(use_series);
            let factor = if need.any() {
                let new2 = fdot(pr, pr);
                let direct = L::select(new2.gt(zero), (old2 / new2).sqrt(), one);
                L::select(use_series, series, direct)
            } else {
                series
            };
            sp = L::select_3(has, lscale(pr, factor), sp);
        }
        if self.advance {
            faxpy(&mut sp, self.dt, vt);
        }
        let cap = self.mu * fn_cap;
        let mut ft = lscale(sp, self.neg_kt);
        if DAMP {
            for a in 0..3 {
                ft[a] = self.gamma_t.fnma(vt[a], ft[a]);
            }
        }
        let f2 = if self.spring_only {
            self.kt2 * fdot(sp, sp)
        } else {
            fdot(ft, ft)
        };
        TangentialTrial {
            ft,
            spring: sp,
            f2,
            cap,
            sliding: f2.gt(cap * cap) & active,
        }
    }

    /// Step 4 of the module doc on the sliding lanes of `t` (a square root and a division, only
    /// if a lane slides): under the spring-only rule the spring is truncated to the cap and the
    /// force is the spring's alone; otherwise the force is scaled to the cap and the spring
    /// reset so that -k_t delta_t - gamma_t v_t equals it. Returns (force on i, spring).
    #[inline(always)]
    pub fn cap<const DAMP: bool>(&self, vt: [L; 3], t: TangentialTrial<L>) -> ([L; 3], [L; 3]) {
        let (mut ft, mut sp, sliding) = (t.ft, t.spring, t.sliding);
        if sliding.any() {
            let zero = self.zero;
            let sc = L::select(t.f2.gt(zero), t.cap / t.f2.sqrt(), zero);
            if self.spring_only {
                let spc = lscale(sp, sc);
                ft = L::select_3(sliding, lscale(spc, self.neg_kt), ft);
                sp = L::select_3(sliding, spc, sp);
            } else {
                let ftc = lscale(ft, sc);
                if self.reset {
                    // the spring such that -kt spring - gamma_t vt = ftc
                    let mut back = ftc;
                    if DAMP {
                        faxpy(&mut back, self.gamma_t, vt);
                    }
                    sp = L::select_3(sliding, lscale(back, self.neg_inv_kt), sp);
                }
                ft = L::select_3(sliding, ftc, ft);
            }
        }
        (ft, sp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vec3::{axpy, dot, scale};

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
    fn coefficients_are_refused_unless_finite_and_non_negative() {
        let new = |kt, gamma_t, mu| TangentialLaw::new(kt, gamma_t, mu, true, false, true);
        // zero is allowed for each: no spring, no dashpot, no friction
        assert!(new(0.0, 0.0, 0.0).is_ok());
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            let want = |name: &str| Err(format!("{name} = {bad}: allowed a finite number >= 0"));
            assert_eq!(new(bad, 0.0, 0.3), want("contact kt"));
            assert_eq!(new(0.2, bad, 0.3), want("gamma_t"));
            assert_eq!(new(0.2, 0.0, bad), want("contact mu"));
        }
    }

    #[test]
    fn without_a_spring_a_sliding_dashpot_is_capped_and_no_spring_is_stored() {
        // k_t = 0: the tangential force is the dashpot's, -gamma_t v_t, capped at mu |f_n|;
        // there is no spring to reset (a reset would divide by k_t)
        let l = TangentialLaw::new(0.0, 0.5, 0.3, true, false, true).unwrap();
        let n = [0.0, 0.0, 1.0];
        let vt = [0.1, 0.0, 0.0];
        let mut s = [0.0; 3];
        for step in 0..2 {
            let (f, sliding) = l.step::<true>(n, vt, &mut s, 0.01, 0.01, true);
            assert!(
                sliding,
                "step {step}: |gamma_t v_t| = 0.05 > mu |f_n| = 0.003"
            );
            assert!(
                (f[0] + 0.003).abs() < 1e-15 && f[1] == 0.0 && f[2] == 0.0,
                "{f:?}"
            );
            assert!(s.iter().all(|x| x.is_finite()), "step {step}: spring {s:?}");
        }
    }

    #[test]
    fn stored_energy_is_the_springs_work() {
        // k_t = 0.5, |delta_t| = 0.05; with k_n = 2, delta_n = 0.01 the contact stores both
        let t = TangentialLaw::new(0.5, 0.0, 0.3, true, false, true).unwrap();
        let s = [0.03, 0.0, -0.04];
        assert!((t.energy(s) - 6.25e-4).abs() < 1e-18);
        let c = crate::contact::ContactLaw {
            kn: 2.0,
            gamma_n: 0.0,
            normal: crate::contact::NormalModel::Linear,
            tangential: t,
            torque_j_sign: false,
        };
        assert!((c.energy(0.01, s) - (1e-4 + 6.25e-4)).abs() < 1e-18);
    }

    #[test]
    fn small_rotations_rescale_by_the_series_to_the_bit() {
        // below X_SERIES the rescale is 1 + x/2 + 3x^2/8, fused as in the law: the direct
        // form agrees to a few ulp (above) but not bit for bit, and every stored series and
        // baseline depends on these bits
        let s0 = [2.5e-3, -1.5e-3, 0.0];
        for theta in [1e-6f64, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 5e-4, 9.9e-4] {
            let n = [theta.sin(), 0.0, theta.cos()];
            let mut s = s0;
            law(true, false).step::<true>(n, [0.0; 3], &mut s, 1.0, 0.01, true);
            let old2 = s0[2].mul_add(s0[2], s0[1].mul_add(s0[1], s0[0] * s0[0]));
            let sn = s0[2].mul_add(n[2], s0[1].mul_add(n[1], s0[0] * n[0]));
            let x = (sn * sn) * (1.0 / old2);
            assert!(x < X_SERIES);
            let f = x.mul_add(0.375f64.mul_add(x, 0.5), 1.0);
            for a in 0..3 {
                let want = (-sn).mul_add(n[a], s0[a]) * f;
                assert_eq!(s[a].to_bits(), want.to_bits(), "theta {theta:e}: {s:?}");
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
