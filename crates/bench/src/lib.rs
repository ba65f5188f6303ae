//! **granshear-bench**: the measurements behind "fast and accurate" (issue 6), as
//! `granshear bench`:
//! * [`throughput`]: steps/s and particle-steps/s of granshear and LAMMPS on the same prepared
//!   specimen and the same deck (LAMMPS deck from `granshear_peers`), for several N and thread
//!   (or MPI process) counts, in one invocation, with the ratio granshear/LAMMPS;
//! * [`precision`]: work against precision (run time and error against dt/t_c and the skin) for
//!   granshear and LAMMPS;
//! * [`skipping`]: the saving of each kernel skip (frictionless, elastic, no shear, sampling).
//!
//! Shared helpers live in [`common`] (scene variants, the prepared-specimen cache, LAMMPS
//! runner, table writers). All physical quantities are in the paper's dimensionless units
//! (d = rho_p = k_n = 1); timings are wall-clock seconds on the machine the command runs on.
//!
//! **The API the suite uses.** A suite's `[performance]` table (`granshear_suite::performance`)
//! puts these same measurements into its report instead of measuring differently: it calls
//! [`throughput::measure`] with [`throughput::Settings`] and [`throughput::to_markdown`],
//! [`precision::measure`], [`precision::Point`], [`precision::to_markdown`] and
//! [`precision::write_plots`], and prints the host's [`load_average`] beside the timings. That is
//! the whole surface the suite relies on; the rest ([`common`], [`cli`], [`skipping`]) is
//! `granshear bench`'s own.

pub mod cli;
pub mod common;
pub mod precision;
pub mod skipping;
pub mod throughput;

pub use common::load_average;
