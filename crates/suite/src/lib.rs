//! **Validation suites**: `granshear validate`. A suite (TOML data in `decks/suites/`, tiers
//! `quick`, `ci`, `nightly`, `paper`) lists scenes, the codes that run them, the comparisons to
//! make and the checks (steady bounds, critical values of nu sweeps). This crate owns:
//!
//! * [`spec`]: the suite format and its validation;
//! * [`cache`]: specimens and finished runs cached by a hash of their inputs, so nothing is
//!   redone and an interrupted suite resumes where it stopped;
//! * [`exec`]: planning and running the runs in parallel (granshear, LAMMPS, LIGGGHTS or their
//!   stored references), with progress on stderr;
//! * [`steady`]: steady means with confidence intervals for the suite's own checks;
//! * [`validate`]: the verdicts and the report (`granshear_report` draws and writes it);
//! * [`cli`]: the command line;
//! * [`gate`]: the physics gate (`granshear gate`, `granshear gate accept`), owned by the gate
//!   engineer.
//!
//! Every number in a verdict is dimensionless (scaled by d, rho_p, k_n, as the series are).

pub mod backend;
pub mod cache;
pub mod cli;
pub mod exec;
pub mod gate;
pub mod spec;
pub mod steady;
pub mod validate;
