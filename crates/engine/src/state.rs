//! Particle state as contiguous per-quantity arrays (structure of arrays at the quantity level:
//! one `Vec<[f64; 3]>` per vector field, one `Vec<f64>` per scalar), in the scene's units
//! (shipped scenes: d = rho_p = k_n = 1, so lengths are in d, times in t*).
//! Velocities are in the lab frame (streaming profile included).

use crate::vec3::V3;

/// Role of a particle: integrated, or a frozen wall particle moving at a prescribed velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Mobile,
    /// Frozen wall particle: velocity prescribed (walls driver), no force integration.
    Wall,
}

#[derive(Debug, Clone, Default)]
pub struct State {
    pub pos: Vec<V3>,
    pub vel: Vec<V3>,
    pub omega: Vec<V3>,
    pub force: Vec<V3>,
    pub torque: Vec<V3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1 / I with I = m d^2 / 10 (solid sphere); 0 for wall particles.
    pub inv_inertia: Vec<f64>,
    pub mobile: Vec<bool>,
}

impl State {
    pub fn new(
        pos: Vec<V3>,
        vel: Vec<V3>,
        omega: Vec<V3>,
        diameter: &[f64],
        mass: &[f64],
    ) -> State {
        let n = pos.len();
        let radius: Vec<f64> = diameter.iter().map(|d| 0.5 * d).collect();
        let inv_mass = mass.iter().map(|m| 1.0 / m).collect();
        let inv_inertia = mass
            .iter()
            .zip(diameter)
            .map(|(m, d)| 10.0 / (m * d * d))
            .collect();
        State {
            pos,
            vel,
            omega,
            force: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
            radius,
            mass: mass.to_vec(),
            inv_mass,
            inv_inertia,
            mobile: vec![true; n],
        }
    }
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(0.0, f64::max)
    }
    pub fn role(&self, i: usize) -> Role {
        if self.mobile[i] {
            Role::Mobile
        } else {
            Role::Wall
        }
    }
}
