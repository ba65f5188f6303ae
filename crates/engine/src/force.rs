//! The force loop over the Verlet half list: pair geometry (image, overlap, normal, relative
//! velocities with the Lees-Edwards velocity shift) handed to the contact law
//! ([`crate::contact`]), forces and torques accumulated. Monomorphised over `FRIC` (history and
//! spins), `DAMP` (dashpots), `LE` (sheared images) and `OBS` (also store each pair's force for
//! the observables; only at sampling steps). The caller selects the instance once per step.
//!
//! Parallel version: the pair array is cut into as many contiguous chunks as threads, each
//! chunk accumulates into its own force/torque buffer, and the buffers are summed in chunk
//! order, so a given thread count always gives the same bits.

use crate::boundary::SimBox;
use crate::contact::ContactLaw;
use crate::neighbor::Pair;
use crate::vec3::{cross, dot, V3};

/// Per-pair record written at observation steps: force on i and whether the contact slides.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairObs {
    pub f: V3,
    pub sliding: bool,
}

/// Read-only inputs of the force loop.
pub struct Inputs<'a> {
    pub law: &'a ContactLaw,
    pub bx: SimBox,
    pub dt: f64,
    /// Apply the Lees-Edwards velocity shift to images across z (false only under the fault).
    pub le_vel_shift: bool,
    /// Advance the tangential springs (a time step); false in set-up evaluations.
    pub advance_history: bool,
    pub pos: &'a [V3],
    pub vel: &'a [V3],
    pub omega: &'a [V3],
    pub radius: &'a [f64],
}

/// Accumulate pair forces of `pairs` into `force`/`torque` (which the caller zeroed).
#[inline(never)]
pub fn pair_loop<const FRIC: bool, const DAMP: bool, const LE: bool, const OBS: bool>(
    inp: &Inputs,
    pairs: &mut [Pair],
    obs: &mut [PairObs],
    force: &mut [V3],
    torque: &mut [V3],
) {
    let bx = inp.bx;
    let law = inp.law;
    let dt = inp.dt;
    let shear_vel = if inp.le_vel_shift { bx.shear_vel } else { 0.0 };
    for (k, p) in pairs.iter_mut().enumerate() {
        let i = p.i as usize;
        let j = p.j as usize;
        let pi = inp.pos[i];
        let pj = inp.pos[j];
        let (ix, iy, iz) = (p.img[0] as f64, p.img[1] as f64, p.img[2] as f64);
        let mut sx = ix * bx.l[0];
        if LE {
            sx += iz * bx.offset;
        }
        let d = [
            pi[0] - pj[0] - sx,
            pi[1] - pj[1] - iy * bx.l[1],
            pi[2] - pj[2] - iz * bx.l[2],
        ];
        let r2 = dot(d, d);
        let ri = inp.radius[i];
        let rj = inp.radius[j];
        let rsum = ri + rj;
        if r2 >= rsum * rsum {
            if p.touch {
                p.touch = false;
                if FRIC {
                    p.shear = [0.0; 3];
                }
            }
            if OBS {
                obs[k] = PairObs::default();
            }
            continue;
        }
        p.touch = true;
        let r = r2.sqrt();
        let inv = 1.0 / r;
        let n = [d[0] * inv, d[1] * inv, d[2] * inv];
        let overlap = rsum - r;
        let vi = inp.vel[i];
        let vj = inp.vel[j];
        let mut vr = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
        if LE {
            vr[0] -= iz * shear_vel;
        }
        let vn = dot(vr, n);
        let vt = if FRIC {
            let wi = inp.omega[i];
            let wj = inp.omega[j];
            let w = [
                ri * wi[0] + rj * wj[0],
                ri * wi[1] + rj * wj[1],
                ri * wi[2] + rj * wj[2],
            ];
            let wxn = cross(w, n);
            [
                vr[0] - vn * n[0] - wxn[0],
                vr[1] - vn * n[1] - wxn[1],
                vr[2] - vn * n[2] - wxn[2],
            ]
        } else {
            [0.0; 3]
        };
        let pf = law.force::<FRIC, DAMP>(overlap, n, vn, vt, &mut p.shear, dt, inp.advance_history);
        let f = pf.f;
        {
            let fi = &mut force[i];
            fi[0] += f[0];
            fi[1] += f[1];
            fi[2] += f[2];
        }
        {
            let fj = &mut force[j];
            fj[0] -= f[0];
            fj[1] -= f[1];
            fj[2] -= f[2];
        }
        if FRIC {
            let t = cross(n, pf.ft);
            let ti = &mut torque[i];
            ti[0] -= ri * t[0];
            ti[1] -= ri * t[1];
            ti[2] -= ri * t[2];
            let tj = &mut torque[j];
            tj[0] -= rj * t[0];
            tj[1] -= rj * t[1];
            tj[2] -= rj * t[2];
        }
        if OBS {
            obs[k] = PairObs {
                f,
                sliding: pf.sliding,
            };
        }
    }
}

/// The kernel instance for a run or stage, chosen once from the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KernelSpec {
    pub fric: bool,
    pub damp: bool,
    pub le: bool,
}

/// Dispatch to the monomorphised instance (once per call, i.e. once per step per chunk).
pub fn run_kernel(
    spec: KernelSpec,
    obs_on: bool,
    inp: &Inputs,
    pairs: &mut [Pair],
    obs: &mut [PairObs],
    force: &mut [V3],
    torque: &mut [V3],
) {
    macro_rules! go {
        ($f:expr, $d:expr, $l:expr) => {
            if obs_on {
                pair_loop::<$f, $d, $l, true>(inp, pairs, obs, force, torque)
            } else {
                pair_loop::<$f, $d, $l, false>(inp, pairs, obs, force, torque)
            }
        };
    }
    match (spec.fric, spec.damp, spec.le) {
        (false, false, false) => go!(false, false, false),
        (false, false, true) => go!(false, false, true),
        (false, true, false) => go!(false, true, false),
        (false, true, true) => go!(false, true, true),
        (true, false, false) => go!(true, false, false),
        (true, false, true) => go!(true, false, true),
        (true, true, false) => go!(true, true, false),
        (true, true, true) => go!(true, true, true),
    }
}
