//! Tiny 3-vector helpers on `[f64; 3]` (the storage type of every per-particle array), all
//! `#[inline(always)]` so the force kernel compiles to straight-line arithmetic.

use crate::lanes::Lanes;

pub type V3 = [f64; 3];

/// A 3-vector padded to four lanes, the fourth always 0: the force and torque accumulators,
/// each of which the SIMD force loop adds to with one 256-bit load, operation and store (a
/// 24-byte stride needs three scalar ones, or a masked store that the next load of the same
/// entry cannot forward from).
pub type V4 = [f64; 4];

#[inline(always)]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline(always)]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline(always)]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
pub fn norm2(a: V3) -> f64 {
    dot(a, a)
}
#[inline(always)]
pub fn axpy(y: &mut V3, a: f64, x: V3) {
    y[0] += a * x[0];
    y[1] += a * x[1];
    y[2] += a * x[2];
}

// Fused forms for the contact law (`contact/`) and the pair loops (`force.rs`), generic over
// the lane type ([`Lanes`]: one contact in `f64`, or four or eight in SIMD vectors): each
// a * b + c is one fused multiply-add (one rounding instead of two), in the same order in
// every width, so every kernel gives the same bits.

/// a . b as a2 b2 + (a1 b1 + a0 b0), two fused multiply-adds.
#[inline(always)]
pub fn fdot<L: Lanes>(a: [L; 3], b: [L; 3]) -> L {
    a[2].fma(b[2], a[1].fma(b[1], a[0] * b[0]))
}
/// a x b, each component a_i b_j - (a_k b_l) by one fused multiply-subtract.
#[inline(always)]
pub fn fcross<L: Lanes>(a: [L; 3], b: [L; 3]) -> [L; 3] {
    [
        a[1].fms(b[2], a[2] * b[1]),
        a[2].fms(b[0], a[0] * b[2]),
        a[0].fms(b[1], a[1] * b[0]),
    ]
}
/// y <- a x + y, fused.
#[inline(always)]
pub fn faxpy<L: Lanes>(y: &mut [L; 3], a: L, x: [L; 3]) {
    for k in 0..3 {
        y[k] = a.fma(x[k], y[k]);
    }
}
/// a s, component by component.
#[inline(always)]
pub fn lscale<L: Lanes>(a: [L; 3], s: L) -> [L; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
