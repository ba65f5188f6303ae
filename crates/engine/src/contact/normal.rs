//! Normal spring of the linear spring-dashpot law (paper, section 2, normal force
//! f^n = k_n delta_n n - gamma_n v^n): the elastic part k_n delta_n and its stored energy.
//! delta_n = R_i + R_j - |x_i - x_j| > 0 is the overlap.

use crate::lanes::Lanes;

/// Elastic normal force magnitude k_n delta_n (repulsive for delta_n > 0), in any lanes.
#[inline(always)]
pub fn spring_force<L: Lanes>(kn: L, overlap: L) -> L {
    kn * overlap
}

/// Energy stored in the normal spring, k_n delta_n^2 / 2.
#[inline(always)]
pub fn spring_energy(kn: f64, overlap: f64) -> f64 {
    0.5 * kn * overlap * overlap
}
