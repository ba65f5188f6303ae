//! The first half of a step ([`super::first_half_impl`]) eight slots at a time in 512-bit
//! vectors. Eight slots' `[f64; 3]` entries are 24 contiguous f64, three vectors, so
//! positions, velocities, spins and the references load and store whole; the padded force
//! and torque rows of the slots' wrenches ([`crate::state::Wrench`], 64 bytes each) are loaded
//! two slots to a vector and compacted to the same layout by two-source permutes, and the
//! per-slot factors (dt/2 / m, dt/2 / I) are repeated three times each by one permute per
//! vector. Every component gets the scalar loop's operations in its order (products, then
//! sums; no fused multiply-add), so the bits are the scalar loop's. A block of eight with a
//! slot that does not move (a wall particle), and the last `n % 8` slots, go through the
//! scalar body.
//!
//! The squared displacement |x - x_ref|^2 of a slot is (dx^2 + dy^2) + dz^2: the squares of
//! each component are gathered from the component layout into one lane per slot by two
//! permutes, then added and folded into one running maximum per lane; `maxpd` keeps its
//! second operand when the first is NaN, as [`super::above`] does.

use super::{first_half_one, Maxima, Moved, Span};
use crate::boundary::Affine;
use crate::state::Wrench;
use crate::vec3::V3;
use std::arch::x86_64::*;

/// Eight `true` bytes: a block of eight slots that all move.
const ALL_MOBILE: u64 = 0x0101_0101_0101_0101;

/// The three vectors of eight slots' 3-vectors from `p` (24 f64).
#[inline(always)]
unsafe fn load3(p: *const f64) -> [__m512d; 3] {
    unsafe {
        [
            _mm512_loadu_pd(p),
            _mm512_loadu_pd(p.add(8)),
            _mm512_loadu_pd(p.add(16)),
        ]
    }
}

#[inline(always)]
unsafe fn store3(p: *mut f64, v: &[__m512d; 3]) {
    unsafe {
        _mm512_storeu_pd(p, v[0]);
        _mm512_storeu_pd(p.add(8), v[1]);
        _mm512_storeu_pd(p.add(16), v[2]);
    }
}

/// Eight padded rows (x, y, z, 0), one every 8 f64 from `p` (the force or the torque rows of
/// eight wrenches), as 24 components in slot order.
#[inline(always)]
unsafe fn load_rows(p: *const f64, idx: &[__m512i; 3]) -> [__m512d; 3] {
    // rows k and k + 1 in one vector
    macro_rules! two {
        ($k:expr) => {
            _mm512_insertf64x4::<1>(
                _mm512_castpd256_pd512(_mm256_loadu_pd(p.add(8 * $k))),
                _mm256_loadu_pd(p.add(8 * $k + 8)),
            )
        };
    }
    unsafe {
        let r: [__m512d; 4] = [two!(0), two!(2), two!(4), two!(6)];
        [
            _mm512_permutex2var_pd(r[0], idx[0], r[1]),
            _mm512_permutex2var_pd(r[1], idx[1], r[2]),
            _mm512_permutex2var_pd(r[2], idx[2], r[3]),
        ]
    }
}

/// Eight per-slot values repeated three times each, in the component layout.
#[inline(always)]
unsafe fn repeat3(a: __m512d, idx: &[__m512i; 3]) -> [__m512d; 3] {
    unsafe {
        [
            _mm512_permutexvar_pd(idx[0], a),
            _mm512_permutexvar_pd(idx[1], a),
            _mm512_permutexvar_pd(idx[2], a),
        ]
    }
}

/// The kick v += (dt/2 / m) f, once or (PEND) twice, of eight slots: `v` their 24 velocity
/// (or spin) components, `inv` their eight 1/m (or 1/I), `f` their first padded force (or
/// torque) row, the next ones 8 f64 apart; `h` holds dt/2. Returns the new components (also
/// stored).
#[inline(always)]
unsafe fn kick<const PEND: bool>(
    v: *mut f64,
    inv: *const f64,
    f: *const f64,
    h: __m512d,
    rep: &[__m512i; 3],
    rows: &[__m512i; 3],
) -> [__m512d; 3] {
    unsafe {
        let mut x = load3(v);
        let a = repeat3(_mm512_mul_pd(_mm512_loadu_pd(inv), h), rep);
        let f = load_rows(f, rows);
        for c in 0..3 {
            let af = _mm512_mul_pd(a[c], f[c]);
            if PEND {
                x[c] = _mm512_add_pd(x[c], af);
            }
            x[c] = _mm512_add_pd(x[c], af);
        }
        store3(v, &x);
        x
    }
}

/// Fold eight slots' squared displacements between `p` and the reference at `q`, less the
/// affine flow (`strain`, `center`: [`crate::boundary::affine_disp2`], in its operations), into the
/// running maxima `acc` (one lane per slot of the block).
#[inline(always)]
unsafe fn fold_disp2(
    acc: &mut __m512d,
    p: &[__m512d; 3],
    q: *const f64,
    strain: __m512d,
    center: __m512d,
) {
    unsafe {
        let q = load3(q);
        let si = |v: __m512d| _mm512_castpd_si512(v);
        let pd = |v: __m512i| _mm512_castsi512_pd(v);
        // each slot's reference z at its x component (two components up, across vectors)
        let qz = [
            pd(_mm512_alignr_epi64::<2>(si(q[1]), si(q[0]))),
            pd(_mm512_alignr_epi64::<2>(si(q[2]), si(q[1]))),
            pd(_mm512_alignr_epi64::<2>(si(q[2]), si(q[2]))),
        ];
        // the x components: 0, 3, 6 | 9, 12, 15 | 18, 21
        let xs: [__mmask8; 3] = [0b0100_1001, 0b1001_0010, 0b0010_0100];
        let mut d = [
            _mm512_sub_pd(p[0], q[0]),
            _mm512_sub_pd(p[1], q[1]),
            _mm512_sub_pd(p[2], q[2]),
        ];
        for v in 0..3 {
            let flow = _mm512_mul_pd(strain, _mm512_sub_pd(qz[v], center));
            d[v] = _mm512_mask_sub_pd(d[v], xs[v], d[v], flow);
        }
        let [d0, d1, d2] = d;
        let s = [
            _mm512_mul_pd(d0, d0),
            _mm512_mul_pd(d1, d1),
            _mm512_mul_pd(d2, d2),
        ];
        // component c of slot k is entry 3 k + c of the 24, in vector (3 k + c) / 8: of x,
        // slots 0..6 are in the first two vectors and 6, 7 in the third; of y and z, slots
        // 0..5 and 5..8. Written out per component (a closure of SIMD values is not always
        // inlined)
        let ix = |a: [i64; 8]| _mm512_loadu_si512(a.as_ptr() as *const __m512i);
        macro_rules! comp {
            ($lo:expr, $from_third:expr, $hi:expr) => {
                _mm512_mask_permutexvar_pd(
                    _mm512_permutex2var_pd(s[0], ix($lo), s[1]),
                    $from_third,
                    ix($hi),
                    s[2],
                )
            };
        }
        let dx2 = comp!(
            [0, 3, 6, 9, 12, 15, 0, 0],
            0b1100_0000,
            [0, 0, 0, 0, 0, 0, 2, 5]
        );
        let dy2 = comp!(
            [1, 4, 7, 10, 13, 0, 0, 0],
            0b1110_0000,
            [0, 0, 0, 0, 0, 0, 3, 6]
        );
        let dz2 = comp!(
            [2, 5, 8, 11, 14, 0, 0, 0],
            0b1110_0000,
            [0, 0, 0, 0, 0, 1, 4, 7]
        );
        let sum = _mm512_add_pd(_mm512_add_pd(dx2, dy2), dz2);
        // (dx^2 + dy^2) + dz^2 as the scalar loop adds them; maxpd keeps its second operand
        // when the first is NaN
        *acc = _mm512_max_pd(sum, *acc);
    }
}

/// [`super::first_half_impl`] with AVX-512F.
///
/// # Safety
/// The CPU must support AVX-512F; `s` is trimmed (every array as long as `pos`); `q` (with
/// REF) and `r` (with REF2) hold at least as many entries.
#[target_feature(enable = "avx512f")]
pub unsafe fn first_half<
    const SPIN: bool,
    const REF: bool,
    const REF2: bool,
    const ZERO: bool,
    const PEND: bool,
>(
    s: &mut Span,
    dt: f64,
    q: &[V3],
    r: &[V3],
    aff: &Affine,
) -> Moved {
    let n = s.pos.len();
    assert!(
        s.vel.len() == n
            && s.omega.len() == n
            && s.wrench.len() == n
            && s.inv_mass.len() == n
            && s.inv_inertia.len() == n
            && s.radius.len() == n
            && s.mobile.len() == n
            && (!REF || q.len() >= n)
            && (!REF2 || r.len() >= n)
    );
    let _: () = assert!(size_of::<V3>() == 24 && size_of::<Wrench>() == 64);
    let (h, dtv) = (_mm512_set1_pd(0.5 * dt), _mm512_set1_pd(dt));
    let ix = |a: [i64; 8]| _mm512_loadu_si512(a.as_ptr() as *const __m512i);
    let rows = [
        ix([0, 1, 2, 4, 5, 6, 8, 9]),
        ix([2, 4, 5, 6, 8, 9, 10, 12]),
        ix([5, 6, 8, 9, 10, 12, 13, 14]),
    ];
    let rep = [
        ix([0, 0, 0, 1, 1, 1, 2, 2]),
        ix([2, 3, 3, 3, 4, 4, 4, 5]),
        ix([5, 5, 6, 6, 6, 7, 7, 7]),
    ];
    let zero = _mm512_setzero_pd();
    let strain = aff.strain.map(|e| _mm512_set1_pd(e));
    let center = _mm512_set1_pd(aff.center);
    let (mut m2, mut m2r, mut rmax) = (zero, zero, zero);
    let mut mx = Maxima::default();
    let main = n - n % 8;
    let mut i = 0;
    while i < main {
        let moving = u64::from_ne_bytes(
            // SAFETY: eight bools of slots i..i + 8 < n, each one byte 0 or 1
            unsafe { (s.mobile.as_ptr().add(i) as *const [u8; 8]).read_unaligned() },
        );
        if moving != ALL_MOBILE {
            for k in i..i + 8 {
                first_half_one::<SPIN, REF, REF2, ZERO, PEND>(s, k, dt, q, r, aff, &mut mx);
            }
            i += 8;
            continue;
        }
        // SAFETY: slots i..i + 8 of arrays of length n (asserted), 3 f64 each or 8 (wrenches)
        unsafe {
            let at3 = |p: *const V3| (p as *const f64).add(3 * i);
            let wr = (s.wrench.as_mut_ptr() as *mut f64).add(8 * i);
            let vp = (s.vel.as_mut_ptr() as *mut f64).add(3 * i);
            let v = kick::<PEND>(vp, s.inv_mass.as_ptr().add(i), wr, h, &rep, &rows);
            if SPIN {
                let wp = (s.omega.as_mut_ptr() as *mut f64).add(3 * i);
                let inv = s.inv_inertia.as_ptr().add(i);
                kick::<PEND>(wp, inv, wr.add(4), h, &rep, &rows);
            }
            let pp = s.pos.as_mut_ptr() as *mut f64;
            let mut p = load3(pp.add(3 * i));
            for c in 0..3 {
                p[c] = _mm512_add_pd(p[c], _mm512_mul_pd(dtv, v[c]));
            }
            store3(pp.add(3 * i), &p);
            if ZERO {
                for o in 0..8 {
                    _mm512_storeu_pd(wr.add(8 * o), zero);
                }
            }
            rmax = _mm512_max_pd(_mm512_loadu_pd(s.radius.as_ptr().add(i)), rmax);
            if REF {
                fold_disp2(&mut m2, &p, at3(q.as_ptr()), strain[0], center);
            }
            if REF2 {
                fold_disp2(&mut m2r, &p, at3(r.as_ptr()), strain[1], center);
            }
        }
        i += 8;
    }
    for k in main..n {
        first_half_one::<SPIN, REF, REF2, ZERO, PEND>(s, k, dt, q, r, aff, &mut mx);
    }
    let tail = mx.moved();
    let (d, dr, rm) = (
        _mm512_reduce_max_pd(m2),
        _mm512_reduce_max_pd(m2r),
        _mm512_reduce_max_pd(rmax),
    );
    Moved {
        max_disp2: tail.max_disp2.max(d),
        max_disp2_refine: tail.max_disp2_refine.max(dr),
        max_radius: tail.max_radius.max(rm),
    }
}

#[cfg(test)]
mod tests {
    use super::super::first_half_impl;
    use super::*;
    use crate::state::State;
    use crate::vec3::V4;

    /// A state of `n` slots with values of every magnitude (xorshift), two slots fixed (one in
    /// the second block of eight, one in the tail), and two reference position sets.
    fn state(n: usize, seed: u64) -> (State, Vec<V3>, Vec<V3>) {
        let mut x = seed | 1;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut v3 = |s: f64| -> Vec<V3> {
            (0..n)
                .map(|_| [s * next(), s * next(), s * next()])
                .collect()
        };
        let (pos, vel, omega, q, r) = (v3(7.0), v3(0.3), v3(1.1), v3(7.0), v3(7.0));
        let mut v4 = |s: f64| -> Vec<V4> {
            (0..n)
                .map(|_| [s * next(), s * next(), s * next(), 0.0])
                .collect()
        };
        let (force, torque) = (v4(13.0), v4(0.7));
        let wrench = force
            .into_iter()
            .zip(torque)
            .map(|(force, torque)| Wrench { force, torque })
            .collect();
        let diameter: Vec<f64> = (0..n).map(|i| 1.0 + (i % 5) as f64 * 0.02).collect();
        let mass: Vec<f64> = (0..n).map(|i| 0.5 + (i % 7) as f64 * 0.1).collect();
        let mut st = State::new(pos, vel, omega, &diameter, &mass);
        st.wrench = wrench;
        st.mobile = (0..n).map(|i| i != 11 && i + 2 != n).collect();
        (st, q, r)
    }

    fn bits(st: &State) -> Vec<u64> {
        let rows = st.pos.iter().chain(&st.vel).chain(&st.omega).flatten();
        let pads = st
            .wrench
            .iter()
            .flat_map(|w| w.force.iter().chain(&w.torque));
        rows.chain(pads).map(|v| v.to_bits()).collect()
    }

    fn same<
        const SPIN: bool,
        const REF: bool,
        const REF2: bool,
        const ZERO: bool,
        const PEND: bool,
    >() {
        // no flow, and the strains since two references against a flow centred in the box
        let flows = [
            Affine {
                strain: [0.0; 2],
                center: 0.0,
            },
            Affine {
                strain: [0.0137, -0.0291],
                center: 3.1,
            },
        ];
        for (n, aff) in [0, 5, 8, 37, 64]
            .into_iter()
            .flat_map(|n| flows.map(|f| (n, f)))
        {
            let ((mut a, q, r), (mut b, _, _)) = (state(n, 99), state(n, 99));
            let dt = 0.0173;
            let ma = first_half_impl::<SPIN, REF, REF2, ZERO, PEND>(
                &mut Span::all(&mut a),
                dt,
                &q,
                &r,
                &aff,
                false,
            );
            // SAFETY: the caller checked AVX-512F; the span is whole, q and r as long
            let mb = unsafe {
                first_half::<SPIN, REF, REF2, ZERO, PEND>(&mut Span::all(&mut b), dt, &q, &r, &aff)
            };
            assert_eq!(bits(&a), bits(&b), "n {n}");
            assert_eq!(ma, mb, "n {n}");
            if REF && n > 0 {
                assert!(ma.max_disp2 > 1.0, "the test's references are far");
            }
        }
    }

    #[test]
    fn first_half_has_the_scalar_bits() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            eprintln!("no AVX-512F here: nothing to compare");
            return;
        }
        same::<true, true, true, true, true>();
        same::<true, true, true, true, false>();
        same::<true, true, false, false, false>();
        same::<false, true, true, true, true>();
        same::<false, false, false, false, false>();
        same::<true, false, false, true, true>();
    }

    /// Each slot in turn is the one far from its references (every lane of a block of eight,
    /// and the tail): the largest squared displacements are that slot's, bit for bit as the
    /// scalar loop finds them. A lane that read another slot's component would show here even
    /// where random states hide it behind a larger true maximum.
    #[test]
    fn every_slot_reaches_the_largest_displacement() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            eprintln!("no AVX-512F here: nothing to compare");
            return;
        }
        let n = 21;
        let aff = Affine {
            strain: [0.0137, -0.0291],
            center: 3.1,
        };
        for k in 0..n {
            let (mut a, _, _) = state(n, 7);
            let mut q = a.pos.clone();
            let mut r = a.pos.clone();
            q[k] = [q[k][0] + 0.3, q[k][1] - 0.7, q[k][2] + 1.1];
            let m = (k + 5) % n;
            r[m] = [r[m][0] - 0.9, r[m][1] + 0.2, r[m][2] + 0.4];
            a.mobile = vec![true; n];
            let mut b = a.clone();
            let ma = first_half_impl::<true, true, true, true, false>(
                &mut Span::all(&mut a),
                0.0,
                &q,
                &r,
                &aff,
                false,
            );
            // SAFETY: AVX-512F checked above; the span is whole, q and r as long
            let mb = unsafe {
                first_half::<true, true, true, true, false>(
                    &mut Span::all(&mut b),
                    0.0,
                    &q,
                    &r,
                    &aff,
                )
            };
            assert_eq!(ma, mb, "far slots {k} and {m}");
            assert!(ma.max_disp2 > 1.0 && ma.max_disp2_refine > 0.5, "{ma:?}");
        }
    }
}
