//! Velocity Verlet with rotation (spheres: no orientation is needed, only spins):
//! v(t+dt/2) = v(t) + dt/2 f(t)/m, x(t+dt) = x(t) + dt v(t+dt/2), forces at t+dt (damping uses
//! the half-step velocities, as LAMMPS does), v(t+dt) = v(t+dt/2) + dt/2 f(t+dt)/m; the same for
//! omega with torques and I = m d^2 / 10. Wall particles move at their prescribed velocity.
//! Background damping of preparation stage (iii): f += -b m v, torque += -b I omega.

use crate::state::State;

/// Half kick of particle `i`: v += dt/2 f/m and, with `spin`, omega += dt/2 torque/I.
#[inline(always)]
fn half_kick(st: &mut State, i: usize, h: f64, spin: bool) {
    let a = st.inv_mass[i] * h;
    let f = st.force[i];
    let v = &mut st.vel[i];
    v[0] += a * f[0];
    v[1] += a * f[1];
    v[2] += a * f[2];
    if spin {
        let b = st.inv_inertia[i] * h;
        let t = st.torque[i];
        let w = &mut st.omega[i];
        w[0] += b * t[0];
        w[1] += b * t[1];
        w[2] += b * t[2];
    }
}

/// First half kick and drift. `spin`: integrate angular velocities (frictional kernels only).
pub fn first_half(st: &mut State, dt: f64, spin: bool) {
    let h = 0.5 * dt;
    for i in 0..st.pos.len() {
        if st.mobile[i] {
            half_kick(st, i, h, spin);
        }
        let v = st.vel[i];
        let p = &mut st.pos[i];
        p[0] += dt * v[0];
        p[1] += dt * v[1];
        p[2] += dt * v[2];
    }
}

/// Second half kick.
pub fn second_half(st: &mut State, dt: f64, spin: bool) {
    let h = 0.5 * dt;
    for i in 0..st.pos.len() {
        if st.mobile[i] {
            half_kick(st, i, h, spin);
        }
    }
}

/// Add the background viscous force -b m v and torque -b I omega (b in 1/time).
pub fn background_damping(st: &mut State, b: f64) {
    for i in 0..st.pos.len() {
        let m = st.mass[i];
        let inertia = 1.0 / st.inv_inertia[i];
        for k in 0..3 {
            st.force[i][k] -= b * m * st.vel[i][k];
            st.torque[i][k] -= b * inertia * st.omega[i][k];
        }
    }
}
