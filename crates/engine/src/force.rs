//! The force loop over the Verlet half list: pair geometry (image, overlap, normal, relative
//! velocities with the Lees-Edwards velocity shift) handed to the contact law
//! ([`crate::contact`]), forces and torques accumulated. Monomorphised over `FRIC` (history and
//! spins), `DAMP` (dashpots), `LE` (sheared images) and `OBS` (also store each pair's force for
//! the observables; only at sampling steps). The caller selects the instance once per step.
//!
//! Parallel version: the pair array is cut into as many contiguous chunks as threads; chunk 0
//! accumulates into the state's force/torque, every other chunk into a buffer of its own, and
//! the buffers are added in chunk order, so a given thread count always gives the same bits.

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

/// Add a contact's force `f` on i and its opposite on j.
#[inline(always)]
fn add_force(force: &mut [V3], i: usize, j: usize, f: V3) {
    let fi = &mut force[i];
    fi[0] += f[0];
    fi[1] += f[1];
    fi[2] += f[2];
    let fj = &mut force[j];
    fj[0] -= f[0];
    fj[1] -= f[1];
    fj[2] -= f[2];
}

/// Subtract a contact's torques `ti` from i and `tj` from j (r n x f_t with each radius).
#[inline(always)]
fn sub_torque(torque: &mut [V3], i: usize, j: usize, ti: V3, tj: V3) {
    let a = &mut torque[i];
    a[0] -= ti[0];
    a[1] -= ti[1];
    a[2] -= ti[2];
    let b = &mut torque[j];
    b[0] -= tj[0];
    b[1] -= tj[1];
    b[2] -= tj[2];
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
        add_force(force, i, j, f);
        if FRIC {
            let t = cross(n, pf.ft);
            sub_torque(
                torque,
                i,
                j,
                [ri * t[0], ri * t[1], ri * t[2]],
                [rj * t[0], rj * t[1], rj * t[2]],
            );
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

/// Dispatch to the monomorphised instance (once per call, i.e. once per step per chunk), on
/// AVX2 when [`simd_enabled`].
pub fn run_kernel(
    spec: KernelSpec,
    obs_on: bool,
    inp: &Inputs,
    pairs: &mut [Pair],
    obs: &mut [PairObs],
    force: &mut [V3],
    torque: &mut [V3],
) {
    run_kernel_with(simd_level(), spec, obs_on, inp, pairs, obs, force, torque);
}

/// [`run_kernel`] with the pair loop `simd` (see [`simd_level`]; the AVX2 loops are used only
/// where the CPU has AVX2 and the kernel has an AVX2 version): all give the same bits (tests
/// compare them).
#[allow(clippy::too_many_arguments)] // the kernel's slices, as `run_kernel`, plus the choice
pub fn run_kernel_with(
    simd: u8,
    spec: KernelSpec,
    obs_on: bool,
    inp: &Inputs,
    pairs: &mut [Pair],
    obs: &mut [PairObs],
    force: &mut [V3],
    torque: &mut [V3],
) {
    assert!(
        !obs_on || obs.len() >= pairs.len(),
        "observation records: {} for {} pairs",
        obs.len(),
        pairs.len()
    );
    macro_rules! go {
        ($f:expr, $d:expr, $l:expr) => {
            if obs_on {
                pair_loop::<$f, $d, $l, true>(inp, pairs, obs, force, torque)
            } else {
                pair_loop::<$f, $d, $l, false>(inp, pairs, obs, force, torque)
            }
        };
    }
    if simd > 0 && spec.fric && spec.damp && !inp.law.tangential.spring_only && avx2::available() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX2 is present; the slices are those the scalar loop takes.
        unsafe {
            match (spec.le, obs_on) {
                (false, false) => {
                    avx2::pair_loop_packed::<false, false>(inp, pairs, obs, force, torque)
                }
                (false, true) => {
                    avx2::pair_loop_packed::<false, true>(inp, pairs, obs, force, torque)
                }
                (true, false) => {
                    avx2::pair_loop_packed::<true, false>(inp, pairs, obs, force, torque)
                }
                (true, true) => {
                    avx2::pair_loop_packed::<true, true>(inp, pairs, obs, force, torque)
                }
            }
            return;
        }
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

/// Which pair loop [`run_kernel`] uses for the kernels that have an AVX2 version: 0 scalar,
/// 1 AVX2 with the touching pairs packed (the default where the CPU has AVX2). The environment
/// variable `GRANSHEAR_SIMD=0` forces the scalar loop (A/B measurements); decided once per
/// process. Both give the same bits, so the choice does not affect results. (An unpacked AVX2
/// loop, level 1 of 91725a3, was slower than the packed one and is gone.)
pub fn simd_level() -> u8 {
    static LEVEL: std::sync::OnceLock<u8> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(|| {
        let want = match std::env::var("GRANSHEAR_SIMD")
            .ok()
            .as_deref()
            .map(str::trim)
        {
            Some("0") => 0,
            _ => 1,
        };
        if avx2::available() {
            want
        } else {
            0
        }
    })
}

/// The AVX2 pair loop, `pair_loop_packed`: the contact test on four consecutive pairs in the
/// lanes of 256-bit vectors (positions and radii gathered by index), the touching lanes
/// left-packed into a staging buffer, and the whole frictional, damped contact law run
/// lane-wise (selects instead of branches) on full vectors of staged contacts once a block of
/// them is ready, so no lane computes a pair that does not touch (about 60 % of the Verlet
/// pairs); the results are accumulated lane by lane in pair order. Every lane
/// does the scalar loop's operations in the scalar loop's order (no fused multiply-add, exact
/// negations, IEEE sqrt and division) and contacts are accumulated in pair order, so the bits
/// are those of [`pair_loop`]; `tests/simd_kernel.rs` checks it. Only for FRIC and DAMP with
/// the spring-and-dashpot sliding rule (the paper's scenes); other kernels stay scalar.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use std::arch::x86_64::*;

    pub fn available() -> bool {
        std::arch::is_x86_feature_detected!("avx2")
    }

    /// The lanes of a vector, lane 0 first.
    #[inline(always)]
    unsafe fn lanes(v: __m256d) -> [f64; 4] {
        let mut a = [0.0; 4];
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
        a
    }

    /// Components 0, 1, 2 of `base[idx / 3]` for the four lanes of `idx3` (= 3 * index).
    #[inline(always)]
    unsafe fn gather3(base: *const f64, idx3: __m256i) -> [__m256d; 3] {
        unsafe {
            [
                _mm256_i64gather_pd::<8>(base, idx3),
                _mm256_i64gather_pd::<8>(base.add(1), idx3),
                _mm256_i64gather_pd::<8>(base.add(2), idx3),
            ]
        }
    }

    /// For each 4-bit lane mask, the 32-bit lane indices that move the selected 64-bit lanes
    /// to the front, in lane order (a left-pack; AVX2 has no compress instruction). The slots
    /// after them get copies of lane 0, so every staged slot holds a valid pair and particle
    /// index (gathers of unused lanes stay in bounds).
    const PACK: [[i32; 8]; 16] = {
        let mut t = [[0i32, 1, 0, 1, 0, 1, 0, 1]; 16];
        let mut m = 0;
        while m < 16 {
            let mut o = 0;
            let mut l = 0;
            while l < 4 {
                if m & (1 << l) != 0 {
                    t[m][2 * o] = 2 * l;
                    t[m][2 * o + 1] = 2 * l + 1;
                    o += 1;
                }
                l += 1;
            }
            m += 1;
        }
        t
    };

    /// Staged contacts after which a block is run (then at most 3 wait for the next block).
    const BLOCK: usize = 60;
    /// How many pairs ahead the j side is prefetched (six 4-pair iterations).
    const PF: usize = 24;
    /// Particle count from which the loop prefetches: N = 8000 and 32 000 gain 10-20 %,
    /// N = 500 and 2000 gain nothing (measured 2026-12-14, medians of 8 alternations).
    const PREFETCH_MIN_N: usize = 4096;
    /// Slots of the staging buffer: a block, 3 carried over and 4 written by the last store.
    const SLOTS: usize = BLOCK + 8;

    /// Touching pairs waiting for the contact law: pair index, 3 i, 3 j, separation, r^2,
    /// radii and z image.
    struct Stage {
        k: [i64; SLOTS],
        i3: [i64; SLOTS],
        j3: [i64; SLOTS],
        d0: [f64; SLOTS],
        d1: [f64; SLOTS],
        d2: [f64; SLOTS],
        r2: [f64; SLOTS],
        ri: [f64; SLOTS],
        rj: [f64; SLOTS],
        iz: [f64; SLOTS],
    }

    impl Default for Stage {
        fn default() -> Stage {
            Stage {
                k: [0; SLOTS],
                i3: [0; SLOTS],
                j3: [0; SLOTS],
                d0: [0.0; SLOTS],
                d1: [0.0; SLOTS],
                d2: [0.0; SLOTS],
                r2: [0.0; SLOTS],
                ri: [0.0; SLOTS],
                rj: [0.0; SLOTS],
                iz: [0.0; SLOTS],
            }
        }
    }

    impl Stage {
        /// Move slots from..to (the ones not yet run) to the front.
        #[inline(always)]
        fn carry(&mut self, from: usize, to: usize) {
            self.k.copy_within(from..to, 0);
            self.i3.copy_within(from..to, 0);
            self.j3.copy_within(from..to, 0);
            self.d0.copy_within(from..to, 0);
            self.d1.copy_within(from..to, 0);
            self.d2.copy_within(from..to, 0);
            self.r2.copy_within(from..to, 0);
            self.ri.copy_within(from..to, 0);
            self.rj.copy_within(from..to, 0);
            self.iz.copy_within(from..to, 0);
        }
    }

    /// [`super::pair_loop`] for FRIC = DAMP = true on AVX2, with the touching pairs packed:
    /// the contact test runs on four consecutive pairs, the touching ones are moved (in pair
    /// order) into a staging buffer, and the contact law runs on four staged contacts at a
    /// time, so its lanes are not spent on pairs that do not touch.
    ///
    /// # Safety
    /// The CPU must support AVX2; `force`, `torque`, `inp.pos`, `inp.vel`, `inp.omega` and
    /// `inp.radius` must hold every particle index of `pairs`; `obs` at least as many entries
    /// as `pairs` when OBS.
    #[target_feature(enable = "avx2")]
    pub unsafe fn pair_loop_packed<const LE: bool, const OBS: bool>(
        inp: &Inputs,
        pairs: &mut [Pair],
        obs: &mut [PairObs],
        force: &mut [V3],
        torque: &mut [V3],
    ) {
        let bx = inp.bx;
        let law = inp.law;
        let tl = &law.tangential;
        let advance = inp.advance_history;
        let project = advance && tl.project;
        let shear_vel = if inp.le_vel_shift { bx.shear_vel } else { 0.0 };
        let np = pairs.len();
        let main = np - np % 4;
        let pos = inp.pos.as_ptr() as *const f64;
        let vel = inp.vel.as_ptr() as *const f64;
        let omg = inp.omega.as_ptr() as *const f64;
        let rad = inp.radius.as_ptr();
        let s = _mm256_set1_pd;
        let (l0, l1, l2, off, sv) = (
            s(bx.l[0]),
            s(bx.l[1]),
            s(bx.l[2]),
            s(bx.offset),
            s(shear_vel),
        );
        let (zero, one) = (_mm256_setzero_pd(), s(1.0));
        let sign = s(-0.0);
        let (half, c375, xser) = (s(0.5), s(0.375), s(crate::contact::tangential::X_SERIES));
        let (kn, neg_gn, mu) = (s(law.kn), s(-law.gamma_n), s(tl.mu));
        let (neg_kt, neg_gt, gt) = (s(-tl.kt), s(-tl.gamma_t), s(tl.gamma_t));
        let neg_inv_kt = s(-1.0 / tl.kt);
        let dtv = s(inp.dt);
        let reset = tl.kt > 0.0;
        let mut st = Stage::default();
        let mut cnt = 0usize;
        // The contact law on staged lanes 0..4 (those of `$valid` only), accumulated in lane
        // (= pair) order.
        macro_rules! contact {
            ($off:expr, $valid:expr) => {{
                let o: usize = $off;
                let m: i32 = $valid;
                let kk = [st.k[o], st.k[o + 1], st.k[o + 2], st.k[o + 3]];
                let q = kk.map(|k| pairs[k as usize]);
                let ii3 = unsafe { _mm256_loadu_si256(st.i3.as_ptr().add(o) as *const __m256i) };
                let jj3 = unsafe { _mm256_loadu_si256(st.j3.as_ptr().add(o) as *const __m256i) };
                let ld = |a: &[f64; SLOTS]| unsafe { _mm256_loadu_pd(a.as_ptr().add(o)) };
                let (d0, d1, d2, r2) = (ld(&st.d0), ld(&st.d1), ld(&st.d2), ld(&st.r2));
                let (ri, rj, iz) = (ld(&st.ri), ld(&st.rj), ld(&st.iz));
                let rsum = _mm256_add_pd(ri, rj);
                let touch = _mm256_castsi256_pd(_mm256_cmpgt_epi64(
                    _mm256_set1_epi64x(i64::from(m.count_ones())),
                    _mm256_set_epi64x(3, 2, 1, 0),
                ));
                let r = _mm256_sqrt_pd(r2);
                let inv = _mm256_div_pd(one, r);
                let n = [
                    _mm256_mul_pd(d0, inv),
                    _mm256_mul_pd(d1, inv),
                    _mm256_mul_pd(d2, inv),
                ];
                let overlap = _mm256_sub_pd(rsum, r);
                let (vi, vj) = unsafe { (gather3(vel, ii3), gather3(vel, jj3)) };
                let mut vr = [
                    _mm256_sub_pd(vi[0], vj[0]),
                    _mm256_sub_pd(vi[1], vj[1]),
                    _mm256_sub_pd(vi[2], vj[2]),
                ];
                if LE {
                    vr[0] = _mm256_sub_pd(vr[0], _mm256_mul_pd(iz, sv));
                }
                let dot = |a: &[__m256d; 3], b: &[__m256d; 3]| {
                    _mm256_add_pd(
                        _mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
                        _mm256_mul_pd(a[2], b[2]),
                    )
                };
                let vn = dot(&vr, &n);
                let (wi, wj) = unsafe { (gather3(omg, ii3), gather3(omg, jj3)) };
                let w = [
                    _mm256_add_pd(_mm256_mul_pd(ri, wi[0]), _mm256_mul_pd(rj, wj[0])),
                    _mm256_add_pd(_mm256_mul_pd(ri, wi[1]), _mm256_mul_pd(rj, wj[1])),
                    _mm256_add_pd(_mm256_mul_pd(ri, wi[2]), _mm256_mul_pd(rj, wj[2])),
                ];
                let cross = |a: &[__m256d; 3], b: &[__m256d; 3]| {
                    [
                        _mm256_sub_pd(_mm256_mul_pd(a[1], b[2]), _mm256_mul_pd(a[2], b[1])),
                        _mm256_sub_pd(_mm256_mul_pd(a[2], b[0]), _mm256_mul_pd(a[0], b[2])),
                        _mm256_sub_pd(_mm256_mul_pd(a[0], b[1]), _mm256_mul_pd(a[1], b[0])),
                    ]
                };
                let wxn = cross(&w, &n);
                let vt = [0, 1, 2]
                    .map(|a| _mm256_sub_pd(_mm256_sub_pd(vr[a], _mm256_mul_pd(vn, n[a])), wxn[a]));
                // normal force: spring plus dashpot
                let fel = _mm256_mul_pd(kn, overlap);
                let fnm = _mm256_add_pd(fel, _mm256_mul_pd(neg_gn, vn));
                let fnv = [0, 1, 2].map(|a| _mm256_mul_pd(fnm, n[a]));
                let cap_n = if tl.cap_total {
                    _mm256_andnot_pd(sign, fnm)
                } else {
                    fel
                };
                // tangential spring
                let sh = |c: usize| {
                    _mm256_set_pd(q[3].shear[c], q[2].shear[c], q[1].shear[c], q[0].shear[c])
                };
                let mut sp = [sh(0), sh(1), sh(2)];
                if project {
                    let old2 = dot(&sp, &sp);
                    let has = _mm256_cmp_pd::<_CMP_GT_OQ>(old2, zero);
                    let inv_old2 = _mm256_div_pd(one, old2);
                    let sn = dot(&sp, &n);
                    let neg_sn = _mm256_xor_pd(sn, sign);
                    let pr = [0, 1, 2].map(|a| _mm256_add_pd(sp[a], _mm256_mul_pd(neg_sn, n[a])));
                    let x = _mm256_mul_pd(_mm256_mul_pd(sn, sn), inv_old2);
                    let series = _mm256_add_pd(
                        one,
                        _mm256_mul_pd(x, _mm256_add_pd(half, _mm256_mul_pd(c375, x))),
                    );
                    let use_series = _mm256_cmp_pd::<_CMP_LT_OQ>(x, xser);
                    // the direct form (a division and a square root) only if a touching lane with
                    // a spring needs it: rare (the normal turns far less than 1e-3 rad per step)
                    let need = _mm256_andnot_pd(use_series, _mm256_and_pd(has, touch));
                    let factor = if _mm256_movemask_pd(need) != 0 {
                        let new2 = dot(&pr, &pr);
                        let direct = _mm256_sqrt_pd(_mm256_div_pd(old2, new2));
                        let direct =
                            _mm256_blendv_pd(one, direct, _mm256_cmp_pd::<_CMP_GT_OQ>(new2, zero));
                        _mm256_blendv_pd(direct, series, use_series)
                    } else {
                        series
                    };
                    for a in 0..3 {
                        sp[a] = _mm256_blendv_pd(sp[a], _mm256_mul_pd(pr[a], factor), has);
                    }
                }
                if advance {
                    for a in 0..3 {
                        sp[a] = _mm256_add_pd(sp[a], _mm256_mul_pd(dtv, vt[a]));
                    }
                }
                let cap = _mm256_mul_pd(mu, cap_n);
                let mut ft = [0, 1, 2].map(|a| {
                    _mm256_add_pd(_mm256_mul_pd(sp[a], neg_kt), _mm256_mul_pd(neg_gt, vt[a]))
                });
                let f2 = dot(&ft, &ft);
                let sliding = _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GT_OQ>(f2, _mm256_mul_pd(cap, cap)),
                    touch,
                );
                // the cap (a square root and a division) only if a touching lane slides
                if _mm256_movemask_pd(sliding) != 0 {
                    let sc = _mm256_div_pd(cap, _mm256_sqrt_pd(f2));
                    let sc = _mm256_blendv_pd(zero, sc, _mm256_cmp_pd::<_CMP_GT_OQ>(f2, zero));
                    let ftc = [0, 1, 2].map(|a| _mm256_mul_pd(ft[a], sc));
                    if reset {
                        for a in 0..3 {
                            let back = _mm256_mul_pd(
                                _mm256_add_pd(ftc[a], _mm256_mul_pd(gt, vt[a])),
                                neg_inv_kt,
                            );
                            sp[a] = _mm256_blendv_pd(sp[a], back, sliding);
                        }
                    }
                    for a in 0..3 {
                        ft[a] = _mm256_blendv_pd(ft[a], ftc[a], sliding);
                    }
                }
                let fv = [0, 1, 2].map(|a| _mm256_add_pd(fnv[a], ft[a]));
                let t = cross(&n, &ft);
                let ti = [0, 1, 2].map(|a| _mm256_mul_pd(ri, t[a]));
                let tj = [0, 1, 2].map(|a| _mm256_mul_pd(rj, t[a]));
                let (fv, ti, tj, sp) = unsafe {
                    (
                        fv.map(|v| lanes(v)),
                        ti.map(|v| lanes(v)),
                        tj.map(|v| lanes(v)),
                        sp.map(|v| lanes(v)),
                    )
                };
                let slide = _mm256_movemask_pd(sliding);
                for l in 0..4 {
                    if m & (1 << l) == 0 {
                        continue;
                    }
                    let k = kk[l] as usize;
                    let p = &mut pairs[k];
                    p.touch = true;
                    p.shear = [sp[0][l], sp[1][l], sp[2][l]];
                    let f = [fv[0][l], fv[1][l], fv[2][l]];
                    let (i, j) = (p.i as usize, p.j as usize);
                    add_force(force, i, j, f);
                    sub_torque(
                        torque,
                        i,
                        j,
                        [ti[0][l], ti[1][l], ti[2][l]],
                        [tj[0][l], tj[1][l], tj[2][l]],
                    );
                    if OBS {
                        obs[k] = PairObs {
                            f,
                            sliding: slide & (1 << l) != 0,
                        };
                    }
                }
            }};
        }
        let mut k = 0;
        // Large scenes (state beyond a core's L2) prefetch the j side of the pairs PF ahead:
        // their loads are what the loop waits for there; small scenes would only pay for the
        // extra instructions (reference/perf/PROFILE.md, 2026-12-14).
        let prefetch = inp.pos.len() >= PREFETCH_MIN_N;
        while k < main {
            if prefetch && k + PF + 4 <= np {
                for p in &pairs[k + PF..k + PF + 4] {
                    let j = p.j as usize;
                    unsafe {
                        _mm_prefetch::<_MM_HINT_T0>(pos.add(3 * j) as *const i8);
                        _mm_prefetch::<_MM_HINT_T0>(vel.add(3 * j) as *const i8);
                        _mm_prefetch::<_MM_HINT_T0>(omg.add(3 * j) as *const i8);
                        _mm_prefetch::<_MM_HINT_T0>(force.as_ptr().add(j) as *const i8);
                    }
                }
            }
            let q = [pairs[k], pairs[k + 1], pairs[k + 2], pairs[k + 3]];
            let iv = q.map(|p| p.i as i64);
            let jv = q.map(|p| p.j as i64);
            let ii = _mm256_set_epi64x(iv[3], iv[2], iv[1], iv[0]);
            let jj = _mm256_set_epi64x(jv[3], jv[2], jv[1], jv[0]);
            // 3 * index without a 64-bit multiply: i + i + i
            let ii3 = _mm256_add_epi64(_mm256_add_epi64(ii, ii), ii);
            let jj3 = _mm256_add_epi64(_mm256_add_epi64(jj, jj), jj);
            let img = |c: usize| {
                _mm256_set_pd(
                    q[3].img[c] as f64,
                    q[2].img[c] as f64,
                    q[1].img[c] as f64,
                    q[0].img[c] as f64,
                )
            };
            let (ix, iy, iz) = (img(0), img(1), img(2));
            let (pi, pj) = unsafe { (gather3(pos, ii3), gather3(pos, jj3)) };
            let mut sx = _mm256_mul_pd(ix, l0);
            if LE {
                sx = _mm256_add_pd(sx, _mm256_mul_pd(iz, off));
            }
            let d0 = _mm256_sub_pd(_mm256_sub_pd(pi[0], pj[0]), sx);
            let d1 = _mm256_sub_pd(_mm256_sub_pd(pi[1], pj[1]), _mm256_mul_pd(iy, l1));
            let d2 = _mm256_sub_pd(_mm256_sub_pd(pi[2], pj[2]), _mm256_mul_pd(iz, l2));
            let r2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(d0, d0), _mm256_mul_pd(d1, d1)),
                _mm256_mul_pd(d2, d2),
            );
            let (ri, rj) = unsafe {
                (
                    _mm256_i64gather_pd::<8>(rad, ii),
                    _mm256_i64gather_pd::<8>(rad, jj),
                )
            };
            let rsum = _mm256_add_pd(ri, rj);
            // touching unless r2 >= rsum^2 (NaN counts as touching, as in the scalar loop)
            let touch = _mm256_cmp_pd::<_CMP_NGE_UQ>(r2, _mm256_mul_pd(rsum, rsum));
            let m = _mm256_movemask_pd(touch);
            // Lanes that touched at the last evaluation and no longer do lose their spring; a
            // per-lane branch here mispredicts on the random touch pattern, this one is rarely
            // taken (separations are few per step). Touching lanes are written by the law.
            let was = (q[0].touch as i32)
                | (q[1].touch as i32) << 1
                | (q[2].touch as i32) << 2
                | (q[3].touch as i32) << 3;
            let gone = was & !m;
            if gone != 0 {
                for (l, p) in pairs[k..k + 4].iter_mut().enumerate() {
                    if gone & (1 << l) != 0 {
                        p.touch = false;
                        p.shear = [0.0; 3];
                    }
                }
            }
            if OBS && m != 0b1111 {
                for l in 0..4 {
                    if m & (1 << l) == 0 {
                        obs[k + l] = PairObs::default();
                    }
                }
            }
            if m != 0 {
                // move the touching lanes to staged slots cnt.. (cnt < BLOCK here)
                let perm =
                    unsafe { _mm256_loadu_si256(PACK[m as usize].as_ptr() as *const __m256i) };
                let pk = |v: __m256d| {
                    _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(v), perm))
                };
                let kv = _mm256_set_epi64x(k as i64 + 3, k as i64 + 2, k as i64 + 1, k as i64);
                unsafe {
                    let put = |a: &mut [f64; SLOTS], v: __m256d| {
                        _mm256_storeu_pd(a.as_mut_ptr().add(cnt), pk(v))
                    };
                    put(&mut st.d0, d0);
                    put(&mut st.d1, d1);
                    put(&mut st.d2, d2);
                    put(&mut st.r2, r2);
                    put(&mut st.ri, ri);
                    put(&mut st.rj, rj);
                    put(&mut st.iz, iz);
                    let puti = |a: &mut [i64; SLOTS], v: __m256i| {
                        _mm256_storeu_si256(
                            a.as_mut_ptr().add(cnt) as *mut __m256i,
                            _mm256_permutevar8x32_epi32(v, perm),
                        )
                    };
                    puti(&mut st.k, kv);
                    puti(&mut st.i3, ii3);
                    puti(&mut st.j3, jj3);
                }
                cnt += m.count_ones() as usize;
            }
            k += 4;
            // a block of staged contacts is run long after it was stored (no store-to-load
            // forwarding stalls); up to 3 carry over to the next block, in order
            if cnt >= BLOCK || k >= main {
                let mut o = 0;
                while o + 4 <= cnt {
                    contact!(o, 0b1111);
                    o += 4;
                }
                if k >= main && o < cnt {
                    contact!(o, (1 << (cnt - o)) - 1);
                    o = cnt;
                }
                st.carry(o, cnt);
                cnt -= o;
            }
        }
        let tail_obs = if OBS { &mut obs[main..] } else { &mut obs[..0] };
        super::pair_loop::<true, true, LE, OBS>(inp, &mut pairs[main..], tail_obs, force, torque);
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod avx2 {
    pub fn available() -> bool {
        false
    }
}
