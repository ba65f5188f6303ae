//! Particle state as contiguous per-quantity arrays (structure of arrays at the quantity level:
//! one `Vec<[f64; 3]>` per vector field, one `Vec<f64>` per scalar), in the scene's units
//! (shipped scenes: d = rho_p = k_n = 1, so lengths are in d, times in t*).
//! Velocities are in the lab frame (streaming profile included).
//!
//! Slots and ids: the arrays are indexed by *slot*. [`crate::sim::Sim`] may reorder the slots
//! into spatial (Morton) order for cache locality ([`State::permute`]); `id[slot]` is the
//! particle's identity, its index in the specimen / scene it came from (0-based). Everything
//! that leaves the engine with a particle's identity (specimens, dumps) goes through
//! [`State::by_id`] / [`State::slot_of_id`]; sums over particles are order-free in meaning.

use crate::vec3::{V3, V4};

/// Role of a particle: integrated, or a frozen wall particle moving at a prescribed velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Mobile,
    /// Frozen wall particle: velocity prescribed (walls driver), no force integration.
    Wall,
}

/// The force and the torque on one particle, each padded ([`V4`], fourth lane 0), side by
/// side in one 64-byte cache line (aligned): a contact's update of a particle touches one line
/// instead of two, and the AVX-512 loop adds both rows in one 512-bit operation
/// (`reference/perf/PROFILE.md`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(64))]
pub struct Wrench {
    pub force: V4,
    pub torque: V4,
}

const _: () =
    assert!(std::mem::size_of::<Wrench>() == 64 && std::mem::offset_of!(Wrench, torque) == 32);

#[derive(Debug, Clone, Default)]
pub struct State {
    pub pos: Vec<V3>,
    pub vel: Vec<V3>,
    pub omega: Vec<V3>,
    /// Force and torque of the last evaluation.
    pub wrench: Vec<Wrench>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1 / I with I = m d^2 / 10 (solid sphere); 0 for wall particles.
    pub inv_inertia: Vec<f64>,
    pub mobile: Vec<bool>,
    /// Identity of the particle in each slot (a permutation of 0..n; identity until the first
    /// spatial reorder).
    pub id: Vec<u32>,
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
            wrench: vec![Wrench::default(); n],
            radius,
            mass: mass.to_vec(),
            inv_mass,
            inv_inertia,
            mobile: vec![true; n],
            id: (0..n as u32).collect(),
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
    /// Is `id` the identity permutation (no reorder has happened)?
    pub fn in_id_order(&self) -> bool {
        self.id.iter().enumerate().all(|(s, &i)| s == i as usize)
    }

    /// Slot of each particle id: `slot_of_id()[id] = slot`.
    pub fn slot_of_id(&self) -> Vec<u32> {
        let mut inv = vec![0u32; self.id.len()];
        for (s, &i) in self.id.iter().enumerate() {
            inv[i as usize] = s as u32;
        }
        inv
    }

    /// A per-slot array (`a[slot]`) rearranged by particle id (`out[id]`).
    pub fn by_id<T: Copy>(&self, a: &[T]) -> Vec<T> {
        let mut out = a.to_vec();
        for (s, &i) in self.id.iter().enumerate() {
            out[i as usize] = a[s];
        }
        out
    }

    /// A per-id array (`a[id]`, e.g. velocities drawn for particles 0..n) rearranged by slot.
    pub fn by_slot<T: Copy>(&self, a: &[T]) -> Vec<T> {
        self.id.iter().map(|&i| a[i as usize]).collect()
    }

    /// The forces of the last evaluation, slot by slot (a copy, for checks and reports).
    pub fn forces(&self) -> Vec<V4> {
        self.wrench.iter().map(|w| w.force).collect()
    }

    /// The torques of the last evaluation, slot by slot (a copy).
    pub fn torques(&self) -> Vec<V4> {
        self.wrench.iter().map(|w| w.torque).collect()
    }

    /// Reorder every per-particle array: new slot `s` takes what old slot `order[s]` held
    /// (`order` must be a permutation of 0..n).
    pub fn permute(&mut self, order: &[u32]) {
        fn gather<T: Copy>(a: &mut Vec<T>, order: &[u32]) {
            let g: Vec<T> = order.iter().map(|&o| a[o as usize]).collect();
            *a = g;
        }
        debug_assert_eq!(order.len(), self.len());
        gather(&mut self.pos, order);
        gather(&mut self.vel, order);
        gather(&mut self.omega, order);
        gather(&mut self.wrench, order);
        gather(&mut self.radius, order);
        gather(&mut self.mass, order);
        gather(&mut self.inv_mass, order);
        gather(&mut self.inv_inertia, order);
        gather(&mut self.mobile, order);
        gather(&mut self.id, order);
    }

    pub fn role(&self, i: usize) -> Role {
        if self.mobile[i] {
            Role::Mobile
        } else {
            Role::Wall
        }
    }
}
