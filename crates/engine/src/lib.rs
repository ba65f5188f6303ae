//! **granshear-engine**: the DEM engine behind `granshear run`. Soft frictional spheres with the
//! paper's linear spring-dashpot law (Vescovi, Berzi & di Prisco, section 2, eq. 1), the
//! three-step preparation (section 2.1) and constant-volume shear by Lees-Edwards boundaries or
//! rough walls, sampled into the series format of `granshear_series`.
//!
//! Files follow the data flow, one job each:
//! * [`contact`]: the pair law ([`contact::normal`], [`contact::damping`],
//!   [`contact::tangential`]), written once, generic over the lane types of [`lanes`] (`f64`,
//!   four and eight f64 lanes), and run by every pair loop; change the physics there and
//!   nowhere else;
//! * [`state`] (per-particle arrays), [`boundary`] (periodic, Lees-Edwards, closed z, and the
//!   affine shear flow that neighbour lists and integrator measure displacements against),
//!   [`cpu`] (which SIMD level runs), [`neighbor`] (cell + Verlet lists with history),
//!   [`force`] (the pair loops: gather, pack, transpose and accumulate around the law),
//!   [`integrate`] (velocity Verlet), [`sim`] (one step of all of them);
//! * [`observe`] (Z, p, T, stress, energies), [`schedule`] (when checkpoints are written),
//!   [`checkpoint`] (the checkpoint file of a long run), [`prepare`](mod@prepare) (stages
//!   (i)-(iii)), [`run`](mod@run) (shear stage, outputs, resuming), [`dump`] (LAMMPS dump
//!   snapshots), [`progress`], [`cli`].
//!
//! The modules use each other without cycles, and none uses [`cli`]
//! (`tests/module_cycles.rs` at the workspace root fails otherwise).
//!
//! Units: the scene's own (shipped scenes use d = rho_p = k_n = 1); every output is made
//! dimensionless with d, rho_p, k_n.

// Index loops over particle arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod boundary;
pub mod checkpoint;
pub mod cli;
pub mod contact;
pub mod cpu;
pub mod dump;
pub mod error;
pub mod force;
pub mod integrate;
pub mod lanes;
pub mod neighbor;
pub mod observe;
pub mod prepare;
pub mod progress;
pub mod run;
pub mod schedule;
pub mod sim;
pub mod state;
pub mod team;
pub mod vec3;

pub use error::EngineError;
pub use prepare::{prepare, random_gas};
pub use run::{run, run_resumable, shear, RunOptions, RunStatus};
pub use schedule::{CheckpointOptions, Resume};
