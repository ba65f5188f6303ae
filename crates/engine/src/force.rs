//! The force loop over the Verlet half list: pair geometry (image, overlap, normal, relative
//! velocities with the Lees-Edwards velocity shift) handed to the contact law
//! ([`crate::contact`]), forces and torques accumulated into the particles' wrenches
//! ([`Wrench`]: force and torque in one cache line). Monomorphised over `FRIC` (history and
//! spins), `DAMP` (dashpots), `LE` (sheared images) and `OBS` (also store each pair's force for
//! the observables; only at sampling steps). The caller selects the instance once per step.
//!
//! Parallel version: the pair array is cut into as many contiguous chunks as threads; chunk 0
//! accumulates into the state's wrenches, every other chunk into a buffer of its own, and
//! the buffers are added in chunk order, so a given thread count always gives the same bits.

use crate::boundary::SimBox;
use crate::contact::{self, ContactLaw};
use crate::cpu::simd_level;
use crate::lanes::Lanes;
use crate::neighbor::{Pair, Spring};
use crate::state::Wrench;
use crate::vec3::{fdot, V3};

/// Per-pair record written at observation steps, so that the observables need neither the
/// positions nor a square root again: the force on i, the separation d = x_i - x_j - shift of
/// j's image and the overlap r_i + r_j - |d| (both as the contact law computed them, scene
/// units), and whether the contact slides. Written only for the pairs that touch (the others
/// keep whatever record they had: readers look at the pairs flagged as touching). 64 bytes,
/// aligned so that each record is one cache line (the writes are sparse: one record written
/// must not fetch two lines).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(align(64))]
pub struct PairObs {
    pub f: V3,
    pub d: V3,
    pub overlap: f64,
    pub sliding: bool,
}

/// Add a contact's force `f` on i and its opposite on j.
#[inline(always)]
fn add_force(wrench: &mut [Wrench], i: usize, j: usize, f: V3) {
    let fi = &mut wrench[i].force;
    fi[0] += f[0];
    fi[1] += f[1];
    fi[2] += f[2];
    let fj = &mut wrench[j].force;
    fj[0] -= f[0];
    fj[1] -= f[1];
    fj[2] -= f[2];
}

/// Subtract a contact's torques `ti` from i and `tj` from j (r n x f_t with each radius).
#[inline(always)]
fn sub_torque(wrench: &mut [Wrench], i: usize, j: usize, ti: V3, tj: V3) {
    let a = &mut wrench[i].torque;
    a[0] -= ti[0];
    a[1] -= ti[1];
    a[2] -= ti[2];
    let b = &mut wrench[j].torque;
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
    /// Every radius is `radius[0]`, bit for bit ([`uniform_radius`]; callers evaluate it once
    /// per step): the SIMD loops then use it as a constant.
    pub uniform: bool,
}

/// Accumulate pair forces of `pairs` into `wrench` (which the caller zeroed): the scalar loop,
/// compiled with FMA instructions where the CPU has them ([`pair_loop_portable`] otherwise;
/// the same bits, the law's fused multiply-adds being exact either way).
#[inline(never)]
pub fn pair_loop<const FRIC: bool, const DAMP: bool, const LE: bool, const OBS: bool>(
    inp: &Inputs,
    pairs: &mut [Pair],
    springs: &mut [Spring],
    obs: &mut [PairObs],
    wrench: &mut [Wrench],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has FMA
        unsafe { pair_loop_fma::<FRIC, DAMP, LE, OBS>(inp, pairs, springs, obs, wrench) };
        return;
    }
    pair_loop_portable::<FRIC, DAMP, LE, OBS>(inp, pairs, springs, obs, wrench)
}

/// [`pair_loop`] compiled with FMA instructions.
///
/// # Safety
/// The CPU must support FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn pair_loop_fma<const FRIC: bool, const DAMP: bool, const LE: bool, const OBS: bool>(
    inp: &Inputs,
    pairs: &mut [Pair],
    springs: &mut [Spring],
    obs: &mut [PairObs],
    wrench: &mut [Wrench],
) {
    pair_loop_body::<FRIC, DAMP, LE, OBS>(inp, pairs, springs, obs, wrench)
}

/// [`pair_loop`] compiled for the baseline target: each fused multiply-add a library call
/// (what a CPU without FMA runs; the tests compare its bits with the other loops').
#[inline(never)]
pub fn pair_loop_portable<const FRIC: bool, const DAMP: bool, const LE: bool, const OBS: bool>(
    inp: &Inputs,
    pairs: &mut [Pair],
    springs: &mut [Spring],
    obs: &mut [PairObs],
    wrench: &mut [Wrench],
) {
    pair_loop_body::<FRIC, DAMP, LE, OBS>(inp, pairs, springs, obs, wrench)
}

/// The scalar pair loop's body, compiled into each caller's instruction set.
#[inline(always)]
fn pair_loop_body<const FRIC: bool, const DAMP: bool, const LE: bool, const OBS: bool>(
    inp: &Inputs,
    pairs: &mut [Pair],
    springs: &mut [Spring],
    obs: &mut [PairObs],
    wrench: &mut [Wrench],
) {
    let bx = inp.bx;
    let law = inp.law.scalar(inp.dt, inp.advance_history);
    let shear_vel = if inp.le_vel_shift { bx.shear_vel } else { 0.0 };
    let (l, off) = (bx.l, bx.offset);
    assert_eq!(pairs.len(), springs.len(), "a spring per pair");
    for (k, (p, spring)) in pairs.iter_mut().zip(springs.iter_mut()).enumerate() {
        let i = p.i as usize;
        let j = p.j as usize;
        let pi = inp.pos[i];
        let pj = inp.pos[j];
        let img = [p.img[0] as f64, p.img[1] as f64, p.img[2] as f64];
        let dp = [pi[0] - pj[0], pi[1] - pj[1], pi[2] - pj[2]];
        let (d, r2) = separation::<f64, LE>(dp, img, l, off);
        let ri = inp.radius[i];
        let rj = inp.radius[j];
        let rsum = ri + rj;
        if r2 >= rsum * rsum {
            if p.touch {
                p.touch = false;
                if FRIC {
                    *spring = Spring::ZERO;
                }
            }
            // no observation record: the observer reads only the pairs flagged as touching
            continue;
        }
        p.touch = true;
        let (n, overlap) = contact::normal_and_overlap(1.0, d, r2, ri, rj);
        let (vi, vj) = (inp.vel[i], inp.vel[j]);
        let (wi, wj) = if FRIC {
            (inp.omega[i], inp.omega[j])
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let mut vr = [0.0; 3];
        let mut w = [0.0; 3];
        for a in 0..3 {
            (vr[a], w[a]) = contact::relative_velocity(vi[a], vj[a], wi[a], wj[a], ri, rj);
        }
        if LE {
            vr = image_velocity(vr, img[2], shear_vel);
        }
        let t = law.trial::<FRIC, DAMP>(n, overlap, vr, w, spring.shear, true);
        let pf = law.finish::<FRIC, DAMP>(t, ri, rj);
        let f = pf.f;
        add_force(wrench, i, j, f);
        if FRIC {
            spring.shear = pf.spring;
            sub_torque(wrench, i, j, pf.ti, pf.tj);
        }
        if OBS {
            obs[k] = PairObs {
                f,
                d,
                overlap,
                sliding: pf.sliding,
            };
        }
    }
}

/// The separation d = dp - shift of j's image (`dp` = x_i - x_j, `img` the image as f64, `l`
/// the box lengths, `off` the Lees-Edwards offset, with LE) and |d|^2 (the shift unfused, as
/// [`SimBox::image_shift`] gives it; the square fused), in any lanes: the contact test of every
/// loop.
#[inline(always)]
fn separation<L: Lanes, const LE: bool>(dp: [L; 3], img: [L; 3], l: [L; 3], off: L) -> ([L; 3], L) {
    let mut sx = img[0] * l[0];
    if LE {
        sx = sx + img[2] * off;
    }
    let d = [dp[0] - sx, dp[1] - img[1] * l[1], dp[2] - img[2] * l[2]];
    (d, fdot(d, d))
}

/// v_i - v_j with the Lees-Edwards velocity shift of j's image (`iz` its z image, `shear_vel`
/// the shift per image): v_x - iz shear_vel, fused.
#[inline(always)]
fn image_velocity<L: Lanes>(vr: [L; 3], iz: L, shear_vel: L) -> [L; 3] {
    [iz.fnma(shear_vel, vr[0]), vr[1], vr[2]]
}

/// The kernel instance for a run or stage, chosen once from the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KernelSpec {
    pub fric: bool,
    pub damp: bool,
    pub le: bool,
}

/// Dispatch to the monomorphised instance (once per call, i.e. once per step per chunk), on
/// the widest SIMD loop that [`simd_level`] allows.
pub fn run_kernel(
    spec: KernelSpec,
    obs_on: bool,
    inp: &Inputs,
    pairs: &mut [Pair],
    springs: &mut [Spring],
    obs: &mut [PairObs],
    wrench: &mut [Wrench],
) {
    run_kernel_with(simd_level(), spec, obs_on, inp, pairs, springs, obs, wrench);
}

/// [`run_kernel`] with the pair loop `simd` (see [`simd_level`]; a SIMD loop is used only where
/// the CPU has its instructions and the kernel has a SIMD version): all give the same bits
/// (tests compare them).
#[allow(clippy::too_many_arguments)] // the kernel's slices, as `run_kernel`, plus the choice
pub fn run_kernel_with(
    simd: u8,
    spec: KernelSpec,
    obs_on: bool,
    inp: &Inputs,
    pairs: &mut [Pair],
    springs: &mut [Spring],
    obs: &mut [PairObs],
    wrench: &mut [Wrench],
) {
    assert!(
        !obs_on || obs.len() >= pairs.len(),
        "observation records: {} for {} pairs",
        obs.len(),
        pairs.len()
    );
    assert_eq!(
        springs.len(),
        pairs.len(),
        "springs: {} for {} pairs",
        springs.len(),
        pairs.len()
    );
    macro_rules! go {
        ($f:expr, $d:expr, $l:expr) => {
            if obs_on {
                pair_loop::<$f, $d, $l, true>(inp, pairs, springs, obs, wrench)
            } else {
                pair_loop::<$f, $d, $l, false>(inp, pairs, springs, obs, wrench)
            }
        };
    }
    if simd > 0 && spec.fric && spec.damp && crate::cpu::has_avx2_fma() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX2 is present; the slices are those the scalar loop takes.
        unsafe {
            let wide = simd >= 2 && crate::cpu::has_avx512();
            debug_assert_eq!(inp.uniform, uniform_radius(inp.radius));
            macro_rules! packed {
                ($l:expr, $o:expr) => {
                    match (wide, inp.uniform) {
                        (true, true) => avx2::pair_loop_packed512::<$l, $o, true>(
                            inp, pairs, springs, obs, wrench,
                        ),
                        (true, false) => avx2::pair_loop_packed512::<$l, $o, false>(
                            inp, pairs, springs, obs, wrench,
                        ),
                        (false, true) => {
                            avx2::pair_loop_packed::<$l, $o, true>(inp, pairs, springs, obs, wrench)
                        }
                        (false, false) => avx2::pair_loop_packed::<$l, $o, false>(
                            inp, pairs, springs, obs, wrench,
                        ),
                    }
                };
            }
            match (spec.le, obs_on) {
                (false, false) => packed!(false, false),
                (false, true) => packed!(false, true),
                (true, false) => packed!(true, false),
                (true, true) => packed!(true, true),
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

/// Do all particles have the same radius? Then the SIMD loops use it as a constant instead of
/// gathering radii (the paper's scenes are monodisperse). One pass over the radii, evaluated
/// once per step, not per thread, so it cannot go stale; a fold without early exit, which
/// vectorises (the short-circuiting `all` was about 0.5 % of a step at N = 2000). Compared as
/// f64, not as bits: one `cmpeqpd` per two radii, where the 64-bit integer compare took three
/// instructions on the baseline x86-64 target (0.7 % of a step at N = 2000). Equal f64 are the
/// same value (a NaN is unequal to everything, so it makes the radii non-uniform; a zero
/// radius of either sign adds the same to a sum of radii).
///
/// Compiled for AVX-512 where the CPU has it (eight compares per instruction; the result is
/// the same boolean).
pub fn uniform_radius(radius: &[f64]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if simd_level() >= 2 {
        // SAFETY: simd_level 2 means the CPU has AVX-512F
        return unsafe { uniform_radius_avx512(radius) };
    }
    uniform_radius_impl(radius)
}

/// [`uniform_radius_impl`] compiled with AVX-512F.
///
/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn uniform_radius_avx512(radius: &[f64]) -> bool {
    uniform_radius_impl(radius)
}

#[inline(always)]
fn uniform_radius_impl(radius: &[f64]) -> bool {
    match radius.first() {
        Some(&r0) => radius.iter().fold(true, |same, &r| same & (r == r0)),
        None => true,
    }
}

/// The pair loop a kernel runs on at `level`: the SIMD loops exist only for the frictional,
/// damped spring-and-dashpot law; every other kernel is scalar.
pub fn kernel_simd(spec: KernelSpec, spring_only: bool, level: u8) -> u8 {
    if spec.fric && spec.damp && !spring_only {
        level
    } else {
        0
    }
}

/// The SIMD pair loops: gather, pack, transpose and write back; the contact law itself is
/// [`crate::contact`]'s, instantiated in four lanes ([`crate::lanes::F64x4`]) and eight
/// ([`crate::lanes::F64x8`]). `pair_loop_packed` (AVX2): the contact test on four consecutive
/// pairs in the lanes of 256-bit vectors (positions loaded as (x, y, z, 0) rows and transposed
/// into lanes, radii unless all are equal gathered by index), the touching lanes left-packed
/// into a staging buffer, and the frictional, damped contact law run on full vectors of staged
/// contacts once a block of them is ready (`run_block`; velocities and spins again by rows,
/// the springs by aligned rows of their own array, [`Spring`]), so no lane computes a pair
/// that does not touch (about 60 % of the Verlet pairs); the results are accumulated lane by
/// lane in pair order. From `PREFETCH_MIN_N` particles the test prefetches the j side and the
/// springs of the pairs `PF` ahead.
/// `pair_loop_packed512` (AVX-512F/VL) is the same with eight lanes, the native compress and
/// mask registers (`run_block512`), whose results are transposed into (x, y, z, 0) rows and
/// added to the particles' wrenches ([`Wrench`]) by whole rows (`write_rows`). The law is the
/// scalar loop's, operation for operation, and contacts are accumulated in pair order, so the
/// bits are those of [`pair_loop`]; `tests/simd_kernel.rs` checks it. Only for FRIC and DAMP
/// (the paper's scenes, either sliding rule); other kernels stay scalar.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use crate::contact::{LawLanes, Trial};
    use crate::lanes::{F64x4, F64x8, M4, M8};
    use std::arch::x86_64::*;

    /// The four lanes' 3-vectors of components `v` as four (x, y, z, 0) rows, lane l in row l
    /// (a 4 x 4 transpose with a zero column: eight shuffles), for [`write_rows`].
    #[inline(always)]
    unsafe fn rows256(v: &[__m256d; 3]) -> [__m256d; 4] {
        let zero = _mm256_setzero_pd();
        // (x0, y0, x2, y2), (x1, y1, x3, y3), (z0, 0, z2, 0), (z1, 0, z3, 0)
        let (a, b) = (
            _mm256_unpacklo_pd(v[0], v[1]),
            _mm256_unpackhi_pd(v[0], v[1]),
        );
        let (c, d) = (
            _mm256_unpacklo_pd(v[2], zero),
            _mm256_unpackhi_pd(v[2], zero),
        );
        [
            _mm256_permute2f128_pd::<0x20>(a, c),
            _mm256_permute2f128_pd::<0x20>(b, d),
            _mm256_permute2f128_pd::<0x31>(a, c),
            _mm256_permute2f128_pd::<0x31>(b, d),
        ]
    }

    /// The springs of the `W` staged contacts from slot `o` (pairs `st.k[o..o + W]`), each
    /// one aligned 256-bit load of its (x, y, z, 0) row, as `W` rows.
    ///
    /// # Safety
    /// The CPU must support AVX; `springs` holds every pair of `st.k[o..o + W]`; o + W <= SLOTS.
    #[inline(always)]
    unsafe fn spring_rows<const W: usize>(
        springs: *const Spring,
        st: &Stage,
        o: usize,
    ) -> [__m256d; W] {
        // SAFETY: the caller's contract; a spring row is 32-byte aligned
        std::array::from_fn(|l| unsafe {
            _mm256_load_pd(springs.add(st.k[o + l] as usize) as *const f64)
        })
    }

    /// The eight lanes' 3-vectors of components `v` (x, y, z of eight lanes) as eight
    /// (x, y, z, 0) rows, lane l in row l, in registers: the transpose that lets the
    /// write-back move a contact's vector with one 256-bit operation instead of three scalar
    /// ones. Eight two-source permutes.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[inline(always)]
    unsafe fn rows512(v: &[__m512d; 3]) -> [__m256d; 8] {
        let zero = _mm512_setzero_pd();
        let idx = |a: [i64; 8]| _mm512_setr_epi64(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]);
        // (x0, y0, x1, y1, ..) and (z0, 0, z1, 0, ..) of lanes 0..4, then of lanes 4..8
        let (lo, hi) = (
            idx([0, 8, 1, 9, 2, 10, 3, 11]),
            idx([4, 12, 5, 13, 6, 14, 7, 15]),
        );
        // rows 0, 1 (2, 3) of such a pair of vectors
        let (ra, rb) = (
            idx([0, 1, 8, 9, 2, 3, 10, 11]),
            idx([4, 5, 12, 13, 6, 7, 14, 15]),
        );
        let half = |sel| {
            let xy = _mm512_permutex2var_pd(v[0], sel, v[1]);
            let z0 = _mm512_permutex2var_pd(v[2], sel, zero);
            let (a, b) = (
                _mm512_permutex2var_pd(xy, ra, z0),
                _mm512_permutex2var_pd(xy, rb, z0),
            );
            [
                _mm512_castpd512_pd256(a),
                _mm512_extractf64x4_pd::<1>(a),
                _mm512_castpd512_pd256(b),
                _mm512_extractf64x4_pd::<1>(b),
            ]
        };
        let (a, b) = (half(lo), half(hi));
        [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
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

    /// The same left-pack for two sets of four 32-bit lanes at once (lanes 0..4 and 4..8 of
    /// a 256-bit vector: the i and j indices), unused slots again copies of lane 0 (and 4).
    const PACK2: [[i32; 8]; 16] = {
        let mut t = [[0i32, 0, 0, 0, 4, 4, 4, 4]; 16];
        let mut m = 0;
        while m < 16 {
            let mut o = 0;
            let mut l = 0;
            while l < 4 {
                if m & (1 << l) != 0 {
                    t[m][o] = l;
                    t[m][4 + o] = 4 + l;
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
    /// Slots of the staging buffer: stores of up to eight lanes start below BLOCK, so at most
    /// BLOCK + 7 slots are filled, and the last (partial) group of eight reads at most eight
    /// slots from BLOCK + 7 - 1 on: BLOCK + 16 covers both.
    const SLOTS: usize = BLOCK + 16;
    /// The [`Pair`] and [`Spring`] layouts the loops read (asserted in `neighbor.rs`): bytes
    /// per pair; the 32-bit word of the image-and-touch bytes; a spring is one aligned
    /// (x, y, z, 0) row of four f64.
    const PAIR_BYTES: usize = std::mem::size_of::<Pair>();
    const IMG_DWORD: usize = std::mem::offset_of!(Pair, img) / 4;
    const _: () = assert!(PAIR_BYTES == 12 && std::mem::size_of::<Spring>() == 32);
    const _: () = assert!(std::mem::offset_of!(Pair, img).is_multiple_of(4));

    /// Touching pairs waiting for the contact law: pair index, 3 i, 3 j (32-bit), separation,
    /// r^2, radii (unless uniform) and z image.
    struct Stage {
        k: [i32; SLOTS],
        i3: [i32; SLOTS],
        j3: [i32; SLOTS],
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
        /// Move slots from..to (the ones not yet run, fewer than eight: the laws run whole
        /// groups of four or eight) to the front. Eight slots are always moved, a fixed-size
        /// copy: the `copy_within` of each array was a `memmove` call, ten per block, about
        /// 5 % of a contact's cost. `from` + 8 <= BLOCK + 15 < SLOTS.
        #[inline(always)]
        fn carry(&mut self, from: usize, to: usize) {
            debug_assert!(from <= to && to - from <= 8 && from + 8 <= SLOTS);
            fn front<T: Copy>(a: &mut [T; SLOTS], from: usize) {
                let moved: [T; 8] = a[from..from + 8].try_into().unwrap();
                a[..8].copy_from_slice(&moved);
            }
            front(&mut self.k, from);
            front(&mut self.i3, from);
            front(&mut self.j3, from);
            front(&mut self.d0, from);
            front(&mut self.d1, from);
            front(&mut self.d2, from);
            front(&mut self.r2, from);
            front(&mut self.ri, from);
            front(&mut self.rj, from);
            front(&mut self.iz, from);
        }
    }

    /// The law's first halves ([`Trial`], [`LawLanes::trial`]) of a block's staged contacts,
    /// one per group of eight slots, between the two passes of [`run_block512`]. Left
    /// uninitialised (the kernel would otherwise zero 10 KB at every call): pass 2 reads only
    /// the groups pass 1 wrote.
    struct Mid {
        t: [std::mem::MaybeUninit<Trial<F64x8>>; SLOTS / 8 + 1],
    }

    impl Mid {
        fn new() -> Mid {
            Mid {
                t: [const { std::mem::MaybeUninit::uninit() }; SLOTS / 8 + 1],
            }
        }
    }

    /// The law's coefficients in lanes `L` for the loops' inputs, and the Lees-Edwards velocity
    /// shift (0 under the fault).
    ///
    /// # Safety
    /// As [`Lanes::splat`].
    #[inline(always)]
    unsafe fn law_lanes<L: Lanes>(inp: &Inputs) -> (LawLanes<L>, L) {
        let shear_vel = if inp.le_vel_shift {
            inp.bx.shear_vel
        } else {
            0.0
        };
        // SAFETY: the caller's
        unsafe {
            (
                inp.law.lanes(inp.dt, inp.advance_history),
                L::splat(shear_vel),
            )
        }
    }

    /// The loops index with 32-bit lanes: 3 times a particle index, and a pair index (the
    /// stage's), must fit.
    fn check_32bit(inp: &Inputs, pairs: usize) {
        assert!(
            3 * inp.pos.len() < i32::MAX as usize,
            "particle index beyond 32 bits"
        );
        assert!(pairs < i32::MAX as usize, "pair index beyond 32 bits");
    }

    /// Prefetch the j side (position, velocity, spin, wrench) of `ahead`, pairs that the loop
    /// reaches PF pairs later, and their springs (`springs`, the rows of those pairs: one line
    /// per two rows).
    #[inline(always)]
    fn prefetch_j(inp: &Inputs, ahead: &[Pair], springs: &[Spring], wrench: &[Wrench]) {
        for s in springs.iter().step_by(2) {
            // SAFETY: a prefetch does not fault
            unsafe { _mm_prefetch::<_MM_HINT_T0>(s as *const Spring as *const i8) };
        }
        for p in ahead {
            let j = p.j as usize;
            // SAFETY: prefetches do not fault; the addresses are those of particle j anyway
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(inp.pos.as_ptr().add(j) as *const i8);
                _mm_prefetch::<_MM_HINT_T0>(inp.vel.as_ptr().add(j) as *const i8);
                _mm_prefetch::<_MM_HINT_T0>(inp.omega.as_ptr().add(j) as *const i8);
                _mm_prefetch::<_MM_HINT_T0>(wrench.as_ptr().add(j) as *const i8);
            }
        }
    }

    /// Four (x, y, z, _) rows as three vectors of four lanes (a 4 x 3 transpose: seven
    /// shuffles), for [`sep_rows256`] and [`rel_rows256`].
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[inline(always)]
    unsafe fn lanes3_256(r: [__m256d; 4]) -> [__m256d; 3] {
        // (x0, x1, z0, z1), (y0, y1, _, _), and the same of rows 2 and 3
        let (a, b) = (
            _mm256_unpacklo_pd(r[0], r[1]),
            _mm256_unpackhi_pd(r[0], r[1]),
        );
        let (c, d) = (
            _mm256_unpacklo_pd(r[2], r[3]),
            _mm256_unpackhi_pd(r[2], r[3]),
        );
        [
            _mm256_permute2f128_pd::<0x20>(a, c),
            _mm256_permute2f128_pd::<0x20>(b, d),
            _mm256_permute2f128_pd::<0x31>(a, c),
        ]
    }

    /// The mask of a [`V3`] entry's three f64 in a 256-bit masked load (the fourth lane reads
    /// nothing, so the last entry of an array is safe).
    #[inline(always)]
    unsafe fn mask3() -> __m256i {
        unsafe { _mm256_setr_epi64x(-1, -1, -1, 0) }
    }

    /// [`crate::neighbor::rows512::sep_rows`] for the AVX2 test: x_i - x_j of the four pairs `p` in lanes, per pair one
    /// masked load of each position, their difference, and a 4 x 3 transpose (the six
    /// 4-lane gathers this replaces).
    ///
    /// # Safety
    /// The CPU must support AVX2; `pos` must point to the positions, holding the particles of
    /// `p` (at least four pairs).
    #[inline(always)]
    unsafe fn sep_rows256(pos: *const f64, p: &[Pair]) -> [__m256d; 3] {
        let m = unsafe { mask3() };
        let ld = |q: *const f64| unsafe { _mm256_maskload_pd(q, m) };
        let row = |a: &Pair| unsafe {
            _mm256_sub_pd(ld(pos.add(3 * a.i as usize)), ld(pos.add(3 * a.j as usize)))
        };
        unsafe { lanes3_256([row(&p[0]), row(&p[1]), row(&p[2]), row(&p[3])]) }
    }

    /// v_i - v_j and r_j w_j + r_i w_i of staged slot `s` as two (x, y, z, 0) rows, the
    /// scalar loop's operations on the rows; `ld` is the width's masked load of a [`V3`]
    /// (x, y, z and a zero), for [`rel_rows`] and [`rel_rows256`].
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA and what `ld` uses; `vel` and `omg` hold the staged
    /// particles of slot `s`.
    #[inline(always)]
    unsafe fn contact_rows<const UNI: bool, L: Fn(*const f64) -> __m256d>(
        ld: &L,
        vel: *const f64,
        omg: *const f64,
        st: &Stage,
        s: usize,
        r0: __m256d,
    ) -> (__m256d, __m256d) {
        let (i, j) = (st.i3[s] as usize, st.j3[s] as usize);
        // SAFETY: as the caller's contract
        unsafe {
            let (vi, vj) = (ld(vel.add(i)), ld(vel.add(j)));
            let (wi, wj) = (ld(omg.add(i)), ld(omg.add(j)));
            let (ri, rj) = if UNI {
                (r0, r0)
            } else {
                (_mm256_set1_pd(st.ri[s]), _mm256_set1_pd(st.rj[s]))
            };
            let (vr, w) = contact::relative_velocity(
                F64x4(vi),
                F64x4(vj),
                F64x4(wi),
                F64x4(wj),
                F64x4(ri),
                F64x4(rj),
            );
            (vr.0, w.0)
        }
    }

    /// [`rel_rows`] for the AVX2 law: v_i - v_j and r_j w_j + r_i w_i of the four staged
    /// contacts from slot `o`, per contact one masked load of each particle's velocity and
    /// spin and the scalar loop's operations on the rows, then two 4 x 3 transposes.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA; `vel` and `omg` as for [`rel_rows`]; o + 4 <= SLOTS.
    #[inline(always)]
    unsafe fn rel_rows256<const UNI: bool>(
        vel: *const f64,
        omg: *const f64,
        st: &Stage,
        o: usize,
        r0: __m256d,
    ) -> ([__m256d; 3], [__m256d; 3]) {
        // SAFETY (all blocks): AVX2 and FMA; the indices are the staged ones
        let m = unsafe { mask3() };
        let ld = |p: *const f64| unsafe { _mm256_maskload_pd(p, m) };
        let mut vr = [unsafe { _mm256_setzero_pd() }; 4];
        let mut w = vr;
        for l in 0..4 {
            (vr[l], w[l]) = unsafe { contact_rows::<UNI, _>(&ld, vel, omg, st, o + l, r0) };
        }
        unsafe { (lanes3_256(vr), lanes3_256(w)) }
    }

    /// After the contact test of `lanes` pairs from `k`: the pairs whose contact flag changes
    /// (`was`: bit l set if pair k + l touched at the last evaluation, `m`: if it touches now)
    /// get the new flag, and the ones that no longer touch lose their spring, one rarely taken
    /// branch (a per-lane branch mispredicts on the random touch pattern; the springs of
    /// touching pairs are written by the law). Pairs that do not touch get no observation
    /// record (the observer reads only the pairs flagged as touching).
    #[inline(always)]
    fn after_test(
        pairs: &mut [Pair],
        springs: &mut [Spring],
        k: usize,
        lanes: usize,
        was: i32,
        m: i32,
    ) {
        // both rare: contacts begin and end far less often than once per step
        let changed = was ^ m;
        if changed != 0 {
            for l in 0..lanes {
                if changed & (1 << l) != 0 {
                    let now = m & (1 << l) != 0;
                    pairs[k + l].touch = now;
                    if !now {
                        springs[k + l] = Spring::ZERO;
                    }
                }
            }
        }
    }

    /// Write `valid` lanes of a law's results back in lane (= pair) order, `W` lanes a law
    /// (four: AVX2, eight: AVX-512), from the results as (x, y, z, 0) rows ([`rows256`],
    /// [`rows512`]; force, torque on i, torque on j, spring): the spring of
    /// pair `k[l]`, with OBS its observation record (`slide`: bit l set if lane l slides), and
    /// its force and torques added to the two particles' wrenches ([`Wrench`]) as the scalar
    /// loop adds them: with four lanes one 256-bit load, operation and store per padded row,
    /// with eight one 512-bit load, addition and store per wrench, the rows to subtract negated
    /// (x - y and x + (-y) are the same IEEE operation); the fourth lanes stay 0 (0 + 0, 0 - 0,
    /// 0 + -0). Each component gets the scalar loop's operation in its order, so the
    /// bits are the same. Unchecked indexing: five bounds checks per contact were a tenth of
    /// the loop's instructions, on indices the contact test has already used. Exact-size
    /// stores, not masked ones: a masked store does not forward to the next load of the same
    /// entry (2200 steps/s instead of 8500 at N = 2000).
    ///
    /// With OBS the record also gets the staged separation of slot `o + l` and `overlap[l]`
    /// (r_i + r_j - sqrt(r^2) of the staged slots, by [`contact::normal_and_overlap`], lane-wise;
    /// recomputed at observation steps rather than carried through every step's passes), so
    /// the observer reads no positions.
    ///
    /// # Safety
    /// `st.k[o..o + valid]` are pairs of `pairs` (and with OBS of `obs`), whose i and j are
    /// slots of `wrench`; `o + W <= SLOTS`; the CPU must support AVX, and AVX-512F if W = 8.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the rows and the kernel's slices
    unsafe fn write_rows<const W: usize, const OBS: bool>(
        valid: usize,
        st: &Stage,
        o: usize,
        overlap: &[f64; 8],
        rows: &[[__m256d; W]; 4],
        slide: u32,
        pairs: &mut [Pair],
        springs: &mut [Spring],
        obs: &mut [PairObs],
        wrench: &mut [Wrench],
    ) {
        let k = &st.k[o..o + W];
        debug_assert!(valid <= W && o + W <= SLOTS);
        let [f, ti, tj, sp] = rows;
        let wp = wrench.as_mut_ptr() as *mut f64;
        let (base, sbase) = (pairs.as_ptr(), springs.as_mut_ptr());
        for l in 0..valid {
            let k = k[l] as usize;
            debug_assert!(k < pairs.len() && k < springs.len() && (!OBS || k < obs.len()));
            // SAFETY: the caller's contract: k is a pair, its i and j slots of both arrays
            unsafe {
                let p = &*base.add(k);
                // the spring's (x, y, z, 0) row as one aligned 256-bit store (the rows'
                // fourth lane is +0, the spring's zero word)
                _mm256_store_pd(sbase.add(k) as *mut f64, sp[l]);
                let (i, j) = (p.i as usize, p.j as usize);
                debug_assert!(i < wrench.len() && j < wrench.len());
                // each wrench's force row at 8 f64 a slot, its torque row 4 f64 further
                let (wi, wj) = (wp.add(8 * i), wp.add(8 * j));
                if W == 8 {
                    // [f, -t_i] onto i, [-f, -t_j] onto j (only in the AVX-512 loop)
                    let sign = _mm256_set1_pd(-0.0);
                    let (neg_f, neg_ti, neg_tj) = (
                        _mm256_xor_pd(f[l], sign),
                        _mm256_xor_pd(ti[l], sign),
                        _mm256_xor_pd(tj[l], sign),
                    );
                    let on_i = _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(f[l]), neg_ti);
                    let on_j = _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(neg_f), neg_tj);
                    _mm512_store_pd(wi, _mm512_add_pd(_mm512_load_pd(wi), on_i));
                    _mm512_store_pd(wj, _mm512_add_pd(_mm512_load_pd(wj), on_j));
                } else {
                    let upd = |at: *mut f64, add: bool, v: __m256d| {
                        let old = _mm256_load_pd(at);
                        let new = if add {
                            _mm256_add_pd(old, v)
                        } else {
                            _mm256_sub_pd(old, v)
                        };
                        _mm256_store_pd(at, new);
                    };
                    // the order of `add_force` and `sub_torque`
                    upd(wi, true, f[l]);
                    upd(wj, false, f[l]);
                    upd(wi.add(4), false, ti[l]);
                    upd(wj.add(4), false, tj[l]);
                }
                if OBS {
                    let mut f4 = [0.0; 4];
                    _mm256_storeu_pd(f4.as_mut_ptr(), f[l]);
                    let s = o + l;
                    *obs.get_unchecked_mut(k) = PairObs {
                        f: [f4[0], f4[1], f4[2]],
                        d: [st.d0[s], st.d1[s], st.d2[s]],
                        overlap: overlap[l],
                        sliding: slide & (1 << l) != 0,
                    };
                }
            }
        }
    }

    /// Run staged contacts 0..cnt through the frictional, damped contact law, four at a time:
    /// whole groups only, or all of them when `last`. Returns how many were run (the caller
    /// carries the rest over). Each lane does the scalar loop's operations in its order and the
    /// results are accumulated lane by lane, in staged (= pair) order.
    ///
    /// # Safety
    /// As [`pair_loop_packed`]; the staged indices are valid pairs and particles.
    #[target_feature(enable = "avx2,fma")]
    #[allow(clippy::too_many_arguments)] // the kernel's slices plus the stage
    unsafe fn run_block<const LE: bool, const OBS: bool, const UNI: bool>(
        inp: &Inputs,
        st: &Stage,
        cnt: usize,
        last: bool,
        pairs: &mut [Pair],
        springs: &mut [Spring],
        obs: &mut [PairObs],
        wrench: &mut [Wrench],
    ) -> usize {
        // SAFETY: AVX2 and FMA, this function's target
        let (law, sv) = unsafe { law_lanes::<F64x4>(inp) };
        let vel = inp.vel.as_ptr() as *const f64;
        let omg = inp.omega.as_ptr() as *const f64;
        let r0 = _mm256_set1_pd(inp.radius.first().copied().unwrap_or(0.0));
        let sbase = springs.as_ptr();
        let mut o = 0;
        while o < cnt && (o + 4 <= cnt || last) {
            let valid = (cnt - o).min(4);
            let touch = M4(_mm256_castsi256_pd(_mm256_cmpgt_epi64(
                _mm256_set1_epi64x(valid as i64),
                _mm256_set_epi64x(3, 2, 1, 0),
            )));
            let ld = |a: &[f64; SLOTS]| F64x4(unsafe { _mm256_loadu_pd(a.as_ptr().add(o)) });
            let (d, r2, iz) = ([ld(&st.d0), ld(&st.d1), ld(&st.d2)], ld(&st.r2), ld(&st.iz));
            let (ri, rj) = if UNI {
                (F64x4(r0), F64x4(r0))
            } else {
                (ld(&st.ri), ld(&st.rj))
            };
            // the whole law in one pass (four lanes leave room for its chains)
            let (n, overlap) = contact::normal_and_overlap(law.one, d, r2, ri, rj);
            // SAFETY: AVX2; the staged slots hold valid particle indices and pairs
            let (vr, w) = unsafe { rel_rows256::<UNI>(vel, omg, st, o, r0) };
            let mut vr = F64x4::wrap3(vr);
            if LE {
                vr = image_velocity(vr, iz, sv);
            }
            let sp = F64x4::wrap3(unsafe { lanes3_256(spring_rows::<4>(sbase, st, o)) });
            let t = law.trial::<true, true>(n, overlap, vr, F64x4::wrap3(w), sp, touch);
            let pf = law.finish::<true, true>(t, ri, rj);
            let slide = pf.sliding.bits();
            let mut overlap8 = [0.0; 8];
            if OBS {
                // SAFETY: AVX2, eight slots
                unsafe { _mm256_storeu_pd(overlap8.as_mut_ptr(), overlap.0) };
            }
            // SAFETY: AVX2; the staged pairs are valid pairs, their i and j valid slots
            unsafe {
                let r = |v| rows256(&F64x4::raw3(v));
                let rows = [r(pf.f), r(pf.ti), r(pf.tj), r(pf.spring)];
                write_rows::<4, OBS>(
                    valid, st, o, &overlap8, &rows, slide, pairs, springs, obs, wrench,
                )
            };
            o += valid;
        }
        o
    }

    /// [`super::pair_loop`] for FRIC = DAMP = true on AVX2, with the touching pairs packed:
    /// the contact test runs on four consecutive pairs, the touching ones are moved (in pair
    /// order) into a staging buffer, and the contact law runs on four staged contacts at a
    /// time, so its lanes are not spent on pairs that do not touch. `UNI`: every particle has
    /// the radius `inp.radius[0]` (no radius gathers).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA; `wrench`, `inp.pos`, `inp.vel`, `inp.omega` and
    /// `inp.radius` must hold every particle index of `pairs`, and 3 * index must fit in an
    /// i32; `springs` one per pair; `obs` at least as many entries as `pairs` when OBS; with UNI
    /// all radii equal.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn pair_loop_packed<const LE: bool, const OBS: bool, const UNI: bool>(
        inp: &Inputs,
        pairs: &mut [Pair],
        springs: &mut [Spring],
        obs: &mut [PairObs],
        wrench: &mut [Wrench],
    ) {
        check_32bit(inp, pairs.len());
        let bx = inp.bx;
        let np = pairs.len();
        let main = np - np % 4;
        let pos = inp.pos.as_ptr() as *const f64;
        let rad = inp.radius.as_ptr();
        let s = _mm256_set1_pd;
        let r0 = s(inp.radius.first().copied().unwrap_or(0.0));
        let (l0, l1, l2, off) = (s(bx.l[0]), s(bx.l[1]), s(bx.l[2]), s(bx.offset));
        // byte shuffles taking image component c of the four pairs' image-and-touch words
        let img_c = |c: i8| {
            _mm_setr_epi8(
                c,
                4 + c,
                8 + c,
                12 + c,
                -1,
                -1,
                -1,
                -1,
                -1,
                -1,
                -1,
                -1,
                -1,
                -1,
                -1,
                -1,
            )
        };
        let (sel_x, sel_y, sel_z) = (img_c(0), img_c(1), img_c(2));
        let mut st = Stage::default();
        let mut cnt = 0usize;
        let mut k = 0;
        // Large scenes (state beyond a core's L2) prefetch the j side of the pairs PF ahead:
        // their loads are what the loop waits for there; small scenes would only pay for the
        // extra instructions (reference/perf/PROFILE.md, 2026-12-14).
        let prefetch = inp.pos.len() >= PREFETCH_MIN_N;
        while k < main {
            // derived anew after each iteration's writes to `pairs`
            let base = pairs.as_ptr() as *const u8;
            if prefetch && k + PF + 4 <= np {
                let ahead = k + PF..k + PF + 4;
                prefetch_j(inp, &pairs[ahead.clone()], &springs[ahead], wrench);
            }
            // The headers of pairs k..k + 4 straight from memory: (i, j) as one 8-byte load
            // each, transposed into four i and four j lanes, and the image-and-touch words.
            let (ii, jj, words) = unsafe {
                let hdr = |l: usize| base.add((k + l) * PAIR_BYTES);
                let ij = |l: usize| _mm_loadl_epi64(hdr(l) as *const __m128i);
                let w = |l: usize| (hdr(l) as *const i32).add(IMG_DWORD).read_unaligned();
                let t0 = _mm_unpacklo_epi32(ij(0), ij(1));
                let t1 = _mm_unpacklo_epi32(ij(2), ij(3));
                (
                    _mm_unpacklo_epi64(t0, t1),
                    _mm_unpackhi_epi64(t0, t1),
                    _mm_setr_epi32(w(0), w(1), w(2), w(3)),
                )
            };
            // 3 * index without a multiply: i + i + i
            let ii3 = _mm_add_epi32(_mm_add_epi32(ii, ii), ii);
            let jj3 = _mm_add_epi32(_mm_add_epi32(jj, jj), jj);
            let img =
                |sel: __m128i| _mm256_cvtepi32_pd(_mm_cvtepi8_epi32(_mm_shuffle_epi8(words, sel)));
            let (ix, iy, iz) = (img(sel_x), img(sel_y), img(sel_z));
            // bit 0 of each word's top byte (touch) to the sign bit
            let was = _mm_movemask_ps(_mm_castsi128_ps(_mm_slli_epi32::<7>(words)));
            // SAFETY: AVX2; the pairs' particles are slots of `pos` (the caller's contract)
            let dp = unsafe { sep_rows256(pos, &pairs[k..k + 4]) };
            let w = F64x4;
            let (d, r2) = separation::<F64x4, LE>(
                F64x4::wrap3(dp),
                [w(ix), w(iy), w(iz)],
                [w(l0), w(l1), w(l2)],
                w(off),
            );
            let ([d0, d1, d2], r2) = (F64x4::raw3(d), r2.0);
            let (ri, rj) = if UNI {
                (r0, r0)
            } else {
                unsafe {
                    (
                        _mm256_i32gather_pd::<8>(rad, ii),
                        _mm256_i32gather_pd::<8>(rad, jj),
                    )
                }
            };
            let rsum = _mm256_add_pd(ri, rj);
            // touching unless r2 >= rsum^2 (NaN counts as touching, as in the scalar loop)
            let touch = _mm256_cmp_pd::<_CMP_NGE_UQ>(r2, _mm256_mul_pd(rsum, rsum));
            let m = _mm256_movemask_pd(touch);
            after_test(pairs, springs, k, 4, was, m);
            if m != 0 {
                // move the touching lanes to staged slots cnt.. (cnt < BLOCK here)
                let perm =
                    unsafe { _mm256_loadu_si256(PACK[m as usize].as_ptr() as *const __m256i) };
                let perm2 =
                    unsafe { _mm256_loadu_si256(PACK2[m as usize].as_ptr() as *const __m256i) };
                let pk = |v: __m256d| {
                    _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(v), perm))
                };
                let k32 = k as i32;
                let kv = _mm256_setr_epi32(k32, k32 + 1, k32 + 2, k32 + 3, 0, 0, 0, 0);
                let ij3 = _mm256_permutevar8x32_epi32(_mm256_set_m128i(jj3, ii3), perm2);
                let kp = _mm256_permutevar8x32_epi32(kv, perm2);
                unsafe {
                    let put = |a: &mut [f64; SLOTS], v: __m256d| {
                        _mm256_storeu_pd(a.as_mut_ptr().add(cnt), pk(v))
                    };
                    put(&mut st.d0, d0);
                    put(&mut st.d1, d1);
                    put(&mut st.d2, d2);
                    put(&mut st.r2, r2);
                    put(&mut st.iz, iz);
                    if !UNI {
                        put(&mut st.ri, ri);
                        put(&mut st.rj, rj);
                    }
                    let put4 = |a: &mut [i32; SLOTS], v: __m128i| {
                        _mm_storeu_si128(a.as_mut_ptr().add(cnt) as *mut __m128i, v)
                    };
                    put4(&mut st.k, _mm256_castsi256_si128(kp));
                    put4(&mut st.i3, _mm256_castsi256_si128(ij3));
                    put4(&mut st.j3, _mm256_extracti128_si256::<1>(ij3));
                }
                cnt += m.count_ones() as usize;
            }
            k += 4;
            // a block of staged contacts is run long after it was stored (no store-to-load
            // forwarding stalls); up to 3 carry over to the next block, in order
            if cnt >= BLOCK || k >= main {
                let o = unsafe {
                    run_block::<LE, OBS, UNI>(inp, &st, cnt, k >= main, pairs, springs, obs, wrench)
                };
                st.carry(o, cnt);
                cnt -= o;
            }
        }
        let tail_obs = if OBS { &mut obs[main..] } else { &mut obs[..0] };
        super::pair_loop::<true, true, LE, OBS>(
            inp,
            &mut pairs[main..],
            &mut springs[main..],
            tail_obs,
            wrench,
        );
    }

    /// [`run_block`] eight contacts at a time in 512-bit vectors (masks instead of blends):
    /// the same law in every lane, accumulated in staged order, so the same bits. In two
    /// passes over the block's groups of eight: the law's first half ([`LawLanes::trial`]) of
    /// every group into [`Mid`], then its second half ([`LawLanes::finish`]) and the
    /// write-back. The law is one long dependency chain (square root, division, then the
    /// spring, then the cap's square root and division); in one pass the out-of-order window holds little more than one group's
    /// chain, and waiting for the cap stalled it (the two instructions after it took 12 % of
    /// the loop's samples). Split, each pass's chains are shorter and the next group's
    /// overlap them: 1.04-1.07 times the speed at N = 2000 (`par.sh`; a third pass, for the
    /// normals, or a separate one for the cap, was slower).
    ///
    /// # Safety
    /// As [`run_block`], and the CPU must support AVX-512F and AVX-512VL.
    #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
    #[allow(clippy::too_many_arguments)] // the kernel's slices plus the stage
    unsafe fn run_block512<const LE: bool, const OBS: bool, const UNI: bool>(
        inp: &Inputs,
        st: &Stage,
        mid: &mut Mid,
        cnt: usize,
        last: bool,
        pairs: &mut [Pair],
        springs: &mut [Spring],
        obs: &mut [PairObs],
        wrench: &mut [Wrench],
    ) -> usize {
        // SAFETY: AVX-512F, this function's target
        let (law, sv) = unsafe { law_lanes::<F64x8>(inp) };
        let vel = inp.vel.as_ptr() as *const f64;
        let omg = inp.omega.as_ptr() as *const f64;
        let r0 = _mm512_set1_pd(inp.radius.first().copied().unwrap_or(0.0));
        let sbase = springs.as_ptr();
        let ld = |a: &[f64; SLOTS], o: usize| F64x8(unsafe { _mm512_loadu_pd(a.as_ptr().add(o)) });
        let radii = |o| {
            if UNI {
                (F64x8(r0), F64x8(r0))
            } else {
                (ld(&st.ri, o), ld(&st.rj, o))
            }
        };
        // pass 1: the law's first half on every group, kept in `mid`
        let mut o = 0;
        while o < cnt && (o + 8 <= cnt || last) {
            let valid = (cnt - o).min(8);
            let touch = M8(((1u32 << valid) - 1) as __mmask8);
            let (d, r2, iz) = (
                [ld(&st.d0, o), ld(&st.d1, o), ld(&st.d2, o)],
                ld(&st.r2, o),
                ld(&st.iz, o),
            );
            let (ri, rj) = radii(o);
            let (n, overlap) = contact::normal_and_overlap(law.one, d, r2, ri, rj);
            // SAFETY: AVX-512F and VL; the staged slots hold valid particle indices and pairs
            let (vr, w) = unsafe { rel_rows::<UNI>(vel, omg, st, o, r0) };
            let mut vr = F64x8::wrap3(vr);
            if LE {
                vr = image_velocity(vr, iz, sv);
            }
            // SAFETY: AVX-512F; the staged slots hold pairs of `springs`
            let sp = unsafe {
                let r = spring_rows::<8>(sbase, st, o);
                let two =
                    |a: usize| _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(r[a]), r[a + 1]);
                F64x8::wrap3(crate::neighbor::rows512::lanes3([
                    two(0),
                    two(2),
                    two(4),
                    two(6),
                ]))
            };
            mid.t[o / 8].write(law.trial::<true, true>(n, overlap, vr, F64x8::wrap3(w), sp, touch));
            o += valid;
        }
        let end = o;
        // pass 2: the second half on every group, in staged order, and the write-back
        let mut o = 0;
        while o < end {
            let valid = (end - o).min(8);
            // SAFETY: a group pass 1 wrote
            let t = unsafe { mid.t[o / 8].assume_init_read() };
            let (ri, rj) = radii(o);
            let pf = law.finish::<true, true>(t, ri, rj);
            let mut overlap8 = [0.0; 8];
            if OBS {
                // the first pass's overlap, by the same operations (its normal is not used)
                let zero = [law.zero; 3];
                let (_, ov) = contact::normal_and_overlap(law.one, zero, ld(&st.r2, o), ri, rj);
                // SAFETY: AVX-512F, eight slots
                unsafe { _mm512_storeu_pd(overlap8.as_mut_ptr(), ov.0) };
            }
            // SAFETY: AVX-512F; the staged pairs are valid pairs, their i and j valid slots
            unsafe {
                let r = |v| rows512(&F64x8::raw3(v));
                let rows = [r(pf.f), r(pf.ti), r(pf.tj), r(pf.spring)];
                write_rows::<8, OBS>(
                    valid,
                    st,
                    o,
                    &overlap8,
                    &rows,
                    pf.sliding.bits(),
                    pairs,
                    springs,
                    obs,
                    wrench,
                )
            };
            o += valid;
        }
        o
    }

    /// The relative velocity v_i - v_j and the radius-weighted spin sum r_j w_j + r_i w_i
    /// of the eight staged contacts from slot `o`, by rows instead of gathers: per contact
    /// one masked 256-bit load of each particle's velocity and spin (x, y, z, and 0 in the
    /// fourth lane: the mask reads nothing past the particle, so the last one is safe), the
    /// scalar loop's operations on the rows (v_i - v_j; r_j w_j + r_i w_i fused), both rows
    /// in one 512-bit vector, and the eight vectors transposed into lanes (20 shuffles: six
    /// of the eight components are needed): 32 loads a group where twelve gathers were 96,
    /// with the same bits (measured in `reference/perf/PROFILE.md`).
    ///
    /// # Safety
    /// The CPU must support AVX-512F and VL; `vel` and `omg` must point to the [`V3`] arrays
    /// of velocities and spins, holding every staged particle (3 i and 3 j are staged);
    /// o + 8 <= SLOTS.
    #[inline(always)]
    unsafe fn rel_rows<const UNI: bool>(
        vel: *const f64,
        omg: *const f64,
        st: &Stage,
        o: usize,
        r0: __m512d,
    ) -> ([__m512d; 3], [__m512d; 3]) {
        // SAFETY (all blocks): AVX-512F and VL; the indices are the staged ones
        let mut c = [unsafe { _mm512_setzero_pd() }; 8];
        let r0 = _mm512_castpd512_pd256(r0);
        let ld = |p: *const f64| unsafe { _mm256_maskz_loadu_pd(0b0111, p) };
        for (l, c) in c.iter_mut().enumerate() {
            let (vr, w) = unsafe { contact_rows::<UNI, _>(&ld, vel, omg, st, o + l, r0) };
            *c = _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(vr), w);
        }
        // rows (vr x, y, z, 0, w x, y, z, 0) to lanes; first the components 0, 2, 4, 6 (lo)
        // and 1, 3, 5, 7 (hi) of pairs of contacts
        let lo = |x, y| _mm512_unpacklo_pd(x, y);
        let hi = |x, y| _mm512_unpackhi_pd(x, y);
        let t = [
            lo(c[0], c[1]),
            lo(c[2], c[3]),
            lo(c[4], c[5]),
            lo(c[6], c[7]),
        ];
        let u = [
            hi(c[0], c[1]),
            hi(c[2], c[3]),
            hi(c[4], c[5]),
            hi(c[6], c[7]),
        ];
        // then of four contacts: components 0 and 4, 2 and 6, 1 and 5 (in 256-bit halves)
        let even = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
        let odd = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
        let q = |x, y, p| _mm512_permutex2var_pd(x, p, y);
        let (a04, a26, a15) = (q(t[0], t[1], even), q(t[0], t[1], odd), q(u[0], u[1], even));
        let (b04, b26, b15) = (q(t[2], t[3], even), q(t[2], t[3], odd), q(u[2], u[3], even));
        // and of all eight: the low halves (components 0, 1, 2: v_r) and the high (4, 5, 6: w)
        let lo4 = |x, y| _mm512_shuffle_f64x2::<0x44>(x, y);
        let hi4 = |x, y| _mm512_shuffle_f64x2::<0xEE>(x, y);
        (
            [lo4(a04, b04), lo4(a15, b15), lo4(a26, b26)],
            [hi4(a04, b04), hi4(a15, b15), hi4(a26, b26)],
        )
    }

    /// [`pair_loop_packed`] with the contact test on eight consecutive pairs in the lanes of
    /// 512-bit vectors: the pair headers by 32-bit gathers, the positions by rows
    /// ([`crate::neighbor::rows512::sep_rows`]), the touching lanes left-packed by the native compress instruction into
    /// the same staging buffer, and the same contact law eight lanes wide ([`run_block512`],
    /// velocities and spins by rows too: [`rel_rows`]); the last `pairs.len() % 8` pairs as
    /// one more group, from a padded copy. Every lane does the scalar loop's operations, so
    /// the bits are those of the scalar and AVX2 loops (`tests/simd_kernel.rs`).
    ///
    /// # Safety
    /// As [`pair_loop_packed`], and the CPU must support AVX-512F and AVX-512VL.
    #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
    pub unsafe fn pair_loop_packed512<const LE: bool, const OBS: bool, const UNI: bool>(
        inp: &Inputs,
        pairs: &mut [Pair],
        springs: &mut [Spring],
        obs: &mut [PairObs],
        wrench: &mut [Wrench],
    ) {
        check_32bit(inp, pairs.len());
        let bx = inp.bx;
        let np = pairs.len();
        let pos = inp.pos.as_ptr() as *const f64;
        let rad = inp.radius.as_ptr();
        let s = _mm512_set1_pd;
        let r0 = s(inp.radius.first().copied().unwrap_or(0.0));
        let (l0, l1, l2, off) = (s(bx.l[0]), s(bx.l[1]), s(bx.l[2]), s(bx.offset));
        let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let mut st = Stage::default();
        let mut mid = Mid::new();
        let mut cnt = 0usize;
        let prefetch = inp.pos.len() >= PREFETCH_MIN_N;
        let mut k = 0;
        while k < np {
            let lanes = (np - k).min(8);
            // the last np % 8 pairs as eight: copies of the first of them in the lanes after
            // them (valid indices; those lanes are masked off below), read instead of `pairs`
            let pad: [Pair; 8];
            let group: &[Pair] = if lanes == 8 {
                &pairs[k..k + 8]
            } else {
                let mut p = [pairs[k]; 8];
                p[..lanes].copy_from_slice(&pairs[k..]);
                pad = p;
                &pad
            };
            let valid = ((1u32 << lanes) - 1) as i32;
            if prefetch && k + PF + 8 <= np {
                let ahead = k + PF..k + PF + 8;
                prefetch_j(inp, &pairs[ahead.clone()], &springs[ahead], wrench);
            }
            // i, j and the image-and-touch word of pairs k..k + 8 (derived anew after each
            // iteration's writes to `pairs`)
            // SAFETY: AVX-512F and VL; `group` holds eight pairs
            let (ii, jj, words) = unsafe { crate::neighbor::rows512::headers(group) };
            let ii3 = _mm256_add_epi32(_mm256_add_epi32(ii, ii), ii);
            let jj3 = _mm256_add_epi32(_mm256_add_epi32(jj, jj), jj);
            // image bytes 0, 1, 2 of each word, sign-extended, exactly as `i8 as f64`
            let ix = _mm512_cvtepi32_pd(_mm256_srai_epi32::<24>(_mm256_slli_epi32::<24>(words)));
            let iy = _mm512_cvtepi32_pd(_mm256_srai_epi32::<24>(_mm256_slli_epi32::<16>(words)));
            let iz = _mm512_cvtepi32_pd(_mm256_srai_epi32::<24>(_mm256_slli_epi32::<8>(words)));
            // bit 0 of each word's top byte (touch) to the sign bit
            let was = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_slli_epi32::<7>(words)));
            // SAFETY: AVX-512F and VL; the pairs' particles are slots of `pos` (checked by
            // the caller's contract, as for the gathers of the AVX2 test)
            let dp = unsafe { crate::neighbor::rows512::sep_rows(pos, group) };
            let w = F64x8;
            let (d, r2) = separation::<F64x8, LE>(
                F64x8::wrap3(dp),
                [w(ix), w(iy), w(iz)],
                [w(l0), w(l1), w(l2)],
                w(off),
            );
            let ([d0, d1, d2], r2) = (F64x8::raw3(d), r2.0);
            let (ri, rj) = if UNI {
                (r0, r0)
            } else {
                unsafe {
                    (
                        _mm512_i32gather_pd::<8>(ii, rad),
                        _mm512_i32gather_pd::<8>(jj, rad),
                    )
                }
            };
            let rsum = _mm512_add_pd(ri, rj);
            // touching unless r2 >= rsum^2 (NaN counts as touching, as in the scalar loop)
            let m = _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(r2, _mm512_mul_pd(rsum, rsum)) as i32 & valid;
            after_test(pairs, springs, k, lanes, was & valid, m);
            if m != 0 {
                // compress the touching lanes into staged slots cnt.. (cnt < BLOCK here, so
                // the eight slots written stay inside SLOTS)
                let mk = m as __mmask8;
                unsafe {
                    let put = |a: &mut [f64; SLOTS], v: __m512d| {
                        _mm512_storeu_pd(a.as_mut_ptr().add(cnt), _mm512_maskz_compress_pd(mk, v))
                    };
                    put(&mut st.d0, d0);
                    put(&mut st.d1, d1);
                    put(&mut st.d2, d2);
                    put(&mut st.r2, r2);
                    put(&mut st.iz, iz);
                    if !UNI {
                        put(&mut st.ri, ri);
                        put(&mut st.rj, rj);
                    }
                    let put8 = |a: &mut [i32; SLOTS], v: __m256i| {
                        _mm256_storeu_si256(
                            a.as_mut_ptr().add(cnt) as *mut __m256i,
                            _mm256_maskz_compress_epi32(mk, v),
                        )
                    };
                    put8(
                        &mut st.k,
                        _mm256_add_epi32(_mm256_set1_epi32(k as i32), lane),
                    );
                    put8(&mut st.i3, ii3);
                    put8(&mut st.j3, jj3);
                }
                cnt += m.count_ones() as usize;
            }
            k += lanes;
            if cnt >= BLOCK || k >= np {
                let o = unsafe {
                    run_block512::<LE, OBS, UNI>(
                        inp,
                        &st,
                        &mut mid,
                        cnt,
                        k >= np,
                        pairs,
                        springs,
                        obs,
                        wrench,
                    )
                };
                st.carry(o, cnt);
                cnt -= o;
            }
        }
    }
}
