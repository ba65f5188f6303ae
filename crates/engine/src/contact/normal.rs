//! Normal spring of the linear spring-dashpot law (paper, section 2, normal force
//! f^n = k_n delta_n n - gamma_n v^n): the elastic part k_n delta_n and its stored energy.
//! delta_n = R_i + R_j - |x_i - x_j| > 0 is the overlap.
//!
//! [`NormalModel::Hertz`] is the Hertzian alternative k_n delta_n^(3/2) (k_n then in
//! force/length^(3/2), the contact's 4/3 E* sqrt(R*)), chosen by a scene's
//! `contact.normal = "hertz"` (undamped there: `granshear_scene::NormalForce`); the engine
//! applies the same constant dashpot to it when `ContactLaw::gamma_n` is set. The paper's scenes
//! use the linear spring.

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

/// Hertzian elastic normal force magnitude k_n delta_n^(3/2), in any lanes.
#[inline(always)]
pub fn hertz_force<L: Lanes>(kn: L, overlap: L) -> L {
    (kn * overlap) * overlap.sqrt()
}

/// Energy stored in the Hertzian spring, (2/5) k_n delta_n^(5/2).
#[inline(always)]
pub fn hertz_energy(kn: f64, overlap: f64) -> f64 {
    0.4 * kn * overlap * overlap * overlap.sqrt()
}

/// Which elastic normal force the law uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NormalModel {
    /// k_n delta_n (the paper's).
    #[default]
    Linear,
    /// k_n delta_n^(3/2).
    Hertz,
}

impl NormalModel {
    /// The elastic normal force magnitude of this model.
    #[inline(always)]
    pub fn force<L: Lanes>(self, kn: L, overlap: L) -> L {
        match self {
            NormalModel::Linear => spring_force(kn, overlap),
            NormalModel::Hertz => hertz_force(kn, overlap),
        }
    }

    /// The energy stored by this model's spring.
    #[inline(always)]
    pub fn energy(self, kn: f64, overlap: f64) -> f64 {
        match self {
            NormalModel::Linear => spring_energy(kn, overlap),
            NormalModel::Hertz => hertz_energy(kn, overlap),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_forces_are_the_derivatives_of_their_energies() {
        // k_n = 2, delta_n = 0.01 (k_n != 1: the scenes' units have k_n = 1)
        let (kn, d) = (2.0, 0.01);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        let lin = NormalModel::Linear;
        let hz = NormalModel::Hertz;
        assert!(close(lin.force(kn, d), 0.02));
        assert!(close(lin.energy(kn, d), 1e-4));
        assert!(close(hz.force(kn, d), 2e-3));
        assert!(close(hz.energy(kn, d), 8e-6));
        for m in [lin, hz] {
            let h = 1e-6;
            let de = (m.energy(kn, d + h) - m.energy(kn, d - h)) / (2.0 * h);
            let f = m.force(kn, d);
            assert!((de - f).abs() < 1e-8 * f, "{m:?}: dE/d delta {de} vs f {f}");
        }
    }
}
