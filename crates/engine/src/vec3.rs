//! Tiny 3-vector helpers on `[f64; 3]` (the storage type of every per-particle array), all
//! `#[inline(always)]` so the force kernel compiles to straight-line arithmetic.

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

// Fused forms for the contact law (`contact/`, `force.rs`): each a * b + c is one fused
// multiply-add (one rounding instead of two), in the order the SIMD loops use lane-wise, so
// the scalar and SIMD kernels give the same bits. Compiled to FMA instructions where the
// caller is (the kernels are dispatched to FMA builds where the CPU has FMA); elsewhere
// `f64::mul_add` is the correctly rounded library call, the same value.

/// a . b as a2 b2 + (a1 b1 + a0 b0), two fused multiply-adds.
#[inline(always)]
pub fn fdot(a: V3, b: V3) -> f64 {
    a[2].mul_add(b[2], a[1].mul_add(b[1], a[0] * b[0]))
}
/// a x b, each component a_i b_j - (a_k b_l) by one fused multiply-subtract.
#[inline(always)]
pub fn fcross(a: V3, b: V3) -> V3 {
    [
        a[1].mul_add(b[2], -(a[2] * b[1])),
        a[2].mul_add(b[0], -(a[0] * b[2])),
        a[0].mul_add(b[1], -(a[1] * b[0])),
    ]
}
/// y <- a x + y, fused.
#[inline(always)]
pub fn faxpy(y: &mut V3, a: f64, x: V3) {
    y[0] = a.mul_add(x[0], y[0]);
    y[1] = a.mul_add(x[1], y[1]);
    y[2] = a.mul_add(x[2], y[2]);
}
