//! Velocity Verlet with rotation (spheres: no orientation is needed, only spins):
//! v(t+dt/2) = v(t) + dt/2 f(t)/m, x(t+dt) = x(t) + dt v(t+dt/2), forces at t+dt (damping uses
//! the half-step velocities, as LAMMPS does), v(t+dt) = v(t+dt/2) + dt/2 f(t+dt)/m; the same for
//! omega with torques and I = m d^2 / 10. Wall particles move at their prescribed velocity.
//! Background damping of preparation stage (iii): f += -b m v, torque += -b I omega.
//!
//! The per-step O(N) work is written for a [`Span`], a contiguous range of particle slots, so
//! that the members of the force team (`crate::team`) each integrate their own range; one
//! thread uses one span of all slots. The first half also zeroes the force and torque it has
//! consumed (the pair loop accumulates into them next) and measures the largest squared
//! displacement since the neighbour-list build (less the affine shear flow since then,
//! [`affine_disp2`]), fusing three passes over the particles into one. All quantities in scene
//! units (shipped scenes: d = rho_p = k_n = 1).

use crate::boundary::{affine_disp2, Affine};
use crate::state::{State, Wrench};
use crate::vec3::V3;

#[cfg(target_arch = "x86_64")]
mod avx512;

/// The per-particle arrays of a contiguous range of slots (all slots for one thread).
pub struct Span<'a> {
    pub pos: &'a mut [V3],
    pub vel: &'a mut [V3],
    pub omega: &'a mut [V3],
    pub wrench: &'a mut [Wrench],
    pub mass: &'a [f64],
    pub inv_mass: &'a [f64],
    pub inv_inertia: &'a [f64],
    pub radius: &'a [f64],
    pub mobile: &'a [bool],
}

impl<'a> Span<'a> {
    /// Every slot of `st`.
    pub fn all(st: &'a mut State) -> Span<'a> {
        Span {
            pos: &mut st.pos,
            vel: &mut st.vel,
            omega: &mut st.omega,
            wrench: &mut st.wrench,
            mass: &st.mass,
            inv_mass: &st.inv_mass,
            inv_inertia: &st.inv_inertia,
            radius: &st.radius,
            mobile: &st.mobile,
        }
    }
}

/// Half kick of slot `i` of a span: v += dt/2 f/m and, with `spin`, omega += dt/2 torque/I.
#[inline(always)]
fn half_kick(s: &mut Span, i: usize, h: f64, spin: bool) {
    let a = s.inv_mass[i] * h;
    let f = s.wrench[i].force;
    let v = &mut s.vel[i];
    v[0] += a * f[0];
    v[1] += a * f[1];
    v[2] += a * f[2];
    if spin {
        let b = s.inv_inertia[i] * h;
        let t = s.wrench[i].torque;
        let w = &mut s.omega[i];
        w[0] += b * t[0];
        w[1] += b * t[1];
        w[2] += b * t[2];
    }
}

impl Span<'_> {
    /// Cut every array to the length of `pos` (panics if one is shorter), so that indexing
    /// below that length needs no bounds checks in the loops.
    #[inline(always)]
    fn trimmed(&mut self) -> Span<'_> {
        let n = self.pos.len();
        Span {
            pos: &mut self.pos[..n],
            vel: &mut self.vel[..n],
            omega: &mut self.omega[..n],
            wrench: &mut self.wrench[..n],
            mass: &self.mass[..n],
            inv_mass: &self.inv_mass[..n],
            inv_inertia: &self.inv_inertia[..n],
            radius: &self.radius[..n],
            mobile: &self.mobile[..n],
        }
    }
}

/// Largest squared displacements and largest radius found by [`first_half_span`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moved {
    /// max |x - x_build|^2 over the span (length^2; 0 without a build reference).
    pub max_disp2: f64,
    /// max |x - x_refine|^2 over the span against the inner list's reference (length^2; 0
    /// without one: one-level lists).
    pub max_disp2_refine: f64,
    /// Largest radius in the span (length).
    pub max_radius: f64,
}

/// The reference positions the first half measures displacements against (the span's range
/// of them): the last list build's and, for a two-level list, the last filtering's; and
/// whether the last step's second half kick is still to be done (`pending`, a deferred kick:
/// it is then done first, with the same forces, as [`finish_span`] would have done it).
/// Displacements are measured against the affine shear flow since each reference (`flow`,
/// [`affine_disp2`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Refs<'a> {
    pub build: Option<&'a [V3]>,
    pub refine: Option<&'a [V3]>,
    pub flow: Affine,
    pub pending: bool,
}

/// First half kick and drift of a span; then force and torque are zeroed (consumed) for the
/// next accumulation. The largest squared displacements since the references in `refs` are
/// measured on the drifted positions. `spin`: integrate angular velocities (frictional
/// kernels only).
pub fn first_half_span(s: &mut Span, dt: f64, spin: bool, refs: Refs) -> Moved {
    first_half_span_zeroing(s, dt, spin, refs, true)
}

/// [`first_half_span`], zeroing force and torque only with `zero` (the force team zeroes them
/// in the pair loop instead, on the core that accumulates into them).
pub fn first_half_span_zeroing(s: &mut Span, dt: f64, spin: bool, refs: Refs, zero: bool) -> Moved {
    let mut s = s.trimmed();
    let n = s.pos.len();
    let q = refs.build.map(|q| &q[..n]);
    // without a build reference the list is rebuilt anyway: the inner one is not needed
    let r = refs.refine.filter(|_| q.is_some()).map(|r| &r[..n]);
    let aff = &refs.flow;
    macro_rules! go {
        ($spin:literal, $zero:literal, $pend:literal) => {
            match (q, r) {
                (Some(q), Some(r)) => {
                    first_half_impl::<$spin, true, true, $zero, $pend>(&mut s, dt, q, r, aff, true)
                }
                (Some(q), None) => first_half_impl::<$spin, true, false, $zero, $pend>(
                    &mut s,
                    dt,
                    q,
                    &[],
                    aff,
                    true,
                ),
                (None, _) => first_half_impl::<$spin, false, false, $zero, $pend>(
                    &mut s,
                    dt,
                    &[],
                    &[],
                    aff,
                    true,
                ),
            }
        };
    }
    match (spin, zero, refs.pending) {
        (true, true, false) => go!(true, true, false),
        (false, true, false) => go!(false, true, false),
        (true, false, false) => go!(true, false, false),
        (false, false, false) => go!(false, false, false),
        (true, true, true) => go!(true, true, true),
        (false, true, true) => go!(false, true, true),
        (true, false, true) => go!(true, false, true),
        (false, false, true) => go!(false, false, true),
    }
}

/// The larger of a running maximum `m` (never NaN) and `x`, skipping a NaN `x` as
/// `f64::max` does; one `maxsd` instead of `f64::max`'s NaN-handling sequence (3 % of a step
/// at N = 2000). The running maxima here are of non-negative values.
#[inline(always)]
fn above(m: f64, x: f64) -> f64 {
    if x > m {
        x
    } else {
        m
    }
}

/// The running maxima of the first half: four lanes each (slot i goes to lane i % 4),
/// combined at the end: max is exact and order-free (NaN is skipped either way), so this is
/// the one-chain result, without a chain of dependent max operations through every particle.
#[derive(Default)]
struct Maxima {
    m2: [f64; 4],
    m2r: [f64; 4],
    rmax: [f64; 4],
}

impl Maxima {
    fn moved(&self) -> Moved {
        let all = |m: [f64; 4]| m[0].max(m[1]).max(m[2].max(m[3]));
        Moved {
            max_disp2: all(self.m2),
            max_disp2_refine: all(self.m2r),
            max_radius: all(self.rmax),
        }
    }
}

/// The first half of slot `i` of a trimmed span (see [`first_half_impl`]): its deferred kick
/// (`PEND`), kick, drift, zeroing (`ZERO`) and displacements against `q` (`REF`) and `r`
/// (`REF2`), folded into the running maxima.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the span, the step and the references of one slot
fn first_half_one<
    const SPIN: bool,
    const REF: bool,
    const REF2: bool,
    const ZERO: bool,
    const PEND: bool,
>(
    s: &mut Span,
    i: usize,
    dt: f64,
    q: &[V3],
    r: &[V3],
    aff: &Affine,
    mx: &mut Maxima,
) {
    let h = 0.5 * dt;
    if s.mobile[i] {
        if PEND {
            // the last step's second half, then this step's first: two roundings, as in
            // two passes
            half_kick(s, i, h, SPIN);
        }
        half_kick(s, i, h, SPIN);
    }
    let v = s.vel[i];
    let p = &mut s.pos[i];
    p[0] += dt * v[0];
    p[1] += dt * v[1];
    p[2] += dt * v[2];
    if ZERO {
        s.wrench[i] = Wrench::default();
    }
    let lane = i % 4;
    mx.rmax[lane] = above(mx.rmax[lane], s.radius[i]);
    if REF {
        let d2 = affine_disp2(s.pos[i], q[i], aff.strain[0], aff.center);
        mx.m2[lane] = above(mx.m2[lane], d2);
    }
    if REF2 {
        let d2 = affine_disp2(s.pos[i], r[i], aff.strain[1], aff.center);
        mx.m2r[lane] = above(mx.m2r[lane], d2);
    }
}

/// [`first_half_span`] for a trimmed span, monomorphised over spins and the displacement
/// measurements (`REF`: `q` holds the build positions of the span; `REF2`: `r` the positions
/// of the last filtering of a two-level list) and the deferred kick (`PEND`). With `simd`
/// eight slots at a time in AVX-512 vectors where the CPU has it ([`avx512`], the same bits);
/// otherwise, or without AVX-512 (or with `GRANSHEAR_SIMD` below 2), one slot at a time.
#[inline(always)]
fn first_half_impl<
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
    simd: bool,
) -> Moved {
    #[cfg(target_arch = "x86_64")]
    if simd && crate::cpu::simd_level() >= 2 {
        // SAFETY: AVX-512F is available (simd_level 2); the span is trimmed, q and r (when
        // used) hold its slots
        return unsafe { avx512::first_half::<SPIN, REF, REF2, ZERO, PEND>(s, dt, q, r, aff) };
    }
    let _ = simd;
    let mut mx = Maxima::default();
    for i in 0..s.pos.len() {
        first_half_one::<SPIN, REF, REF2, ZERO, PEND>(s, i, dt, q, r, aff, &mut mx);
    }
    mx.moved()
}

/// Zero force and torque of a span (before an evaluation outside a step).
pub fn zero_span(s: &mut Span) {
    s.wrench.fill(Wrench::default());
}

/// Add another member's force and torque at the slots `at` (ascending, absolute slot numbers
/// within the span, whose first slot is `lo`) from its whole-length buffer `wb`.
pub fn add_ghosts(s: &mut Span, lo: usize, wb: &[Wrench], at: &[u32]) {
    for &g in at {
        let g = g as usize;
        let w = &mut s.wrench[g - lo];
        for k in 0..3 {
            w.force[k] += wb[g].force[k];
            w.torque[k] += wb[g].torque[k];
        }
    }
}

/// Background damping `b` (1/time, 0 = none) of the span, then with `kick` the second half
/// kick (`spin`: also angular velocities).
pub fn finish_span(s: &mut Span, b: f64, dt: f64, kick: bool, spin: bool) {
    if b > 0.0 {
        background_span(s, b);
    }
    if kick {
        let h = 0.5 * dt;
        let mut s = s.trimmed();
        let n = s.pos.len();
        if spin {
            for i in 0..n {
                if s.mobile[i] {
                    half_kick(&mut s, i, h, true);
                }
            }
        } else {
            for i in 0..n {
                if s.mobile[i] {
                    half_kick(&mut s, i, h, false);
                }
            }
        }
    }
}

/// Second half kick of every particle.
pub fn second_half(st: &mut State, dt: f64, spin: bool) {
    finish_span(&mut Span::all(st), 0.0, dt, true, spin);
}

fn background_span(s: &mut Span, b: f64) {
    for i in 0..s.pos.len() {
        let m = s.mass[i];
        let inertia = 1.0 / s.inv_inertia[i];
        for k in 0..3 {
            s.wrench[i].force[k] -= b * m * s.vel[i][k];
            s.wrench[i].torque[k] -= b * inertia * s.omega[i][k];
        }
    }
}

/// Add the background viscous force -b m v and torque -b I omega (b in 1/time).
pub fn background_damping(st: &mut State, b: f64) {
    background_span(&mut Span::all(st), b);
}
