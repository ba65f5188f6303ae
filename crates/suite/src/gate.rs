//! **The physics gate**: `granshear gate` and `granshear gate accept`. A gate (TOML data in
//! `decks/gate/gate.toml`) names small, fast, sensitive scenes and the seeds of each; the gate
//! runs them with the current engine (preparation and shear, runs in parallel) on every code
//! path a user can run — each SIMD level of the pair loop the CPU has (scalar, AVX2, AVX-512),
//! with 1 and 2 threads (`--simd`, `--threads`; [`check::KernelPath`]) — and compares each with
//! the stored baselines in `reference/baselines/<scene>/` (the narrower SIMD levels must also
//! give the widest one's bits): the
//! last accepted granshear ensemble and, when stored, peer (LAMMPS) ensembles. Accepting a new
//! baseline is the deliberate, separate command `granshear gate accept --why TEXT`, which records
//! why, who, when, the git commit and the scene hashes in `PROVENANCE.json` and appends to
//! `HISTORY.jsonl`.
//!
//! Layers of checks, each of which can fail the gate (details in [`check`]):
//! 1. **steady means** of Z, p*, T*, sigma_xz/p with the comparator's margins and of the gate's
//!    own quantities (sliding fraction, energies), TOST on the seed ensembles;
//! 2. the comparator's **solidification onset**;
//! 3. **short-horizon trajectory**: from the baseline's stored specimen, the first few hundred
//!    steps must reproduce the baseline series to a relative tolerance far above round-off
//!    growth and far below any first-order change of the force law;
//! 4. stored **peer** ensembles, judged like 1;
//! 5. the **paired transient**: the baseline's stored specimens of a few seeds re-sheared over a
//!    short strain window, judged seed by seed (`[scene.paired]`);
//! 6. the **prepared state**: the specimens the current engine prepares for every seed (stages
//!    (i)-(iii), the one thing besides 1 that 3 and 5 do not see) against the baseline's: exact
//!    checks (packing fraction reached, stage times, relaxation ended by its `ke_threshold` in
//!    most seeds) and TOST of Z0, p0* or the relaxation time with the scene's
//!    `[scene.prepared]` margins.
//!
//! Modules: [`spec`] (gate file), [`baseline`] (storage and provenance), [`check`] (running and
//! judging), [`cli`] (command line). All compared quantities are dimensionless (scaled by d,
//! rho_p, k_n as in the series format).

pub mod baseline;
pub mod check;
pub mod cli;
pub mod junit;
pub mod spec;

pub use check::{accept, run_gate, GateOptions, GateReport, Injection};
pub use spec::GateSpec;

use std::path::PathBuf;

/// Errors of the gate: unusable input or a failed operation (exit code 2). A physics
/// disagreement is not an error: it is a [`GateReport`] that does not pass (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum GateError {
    #[error("gate file {path}: {message}")]
    Spec { path: PathBuf, message: String },
    #[error("baseline {path}: {message}")]
    Baseline { path: PathBuf, message: String },
    #[error("{0}")]
    Input(String),
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error(transparent)]
    Series(#[from] granshear_series::SeriesError),
    #[error(transparent)]
    Scene(#[from] granshear_scene::SceneError),
    #[error(transparent)]
    Compare(#[from] granshear_compare::CompareError),
    #[error(transparent)]
    Engine(#[from] granshear_engine::EngineError),
    #[error(transparent)]
    Peer(#[from] granshear_peers::PeerError),
}

pub(crate) fn io_err(path: &std::path::Path, e: impl std::fmt::Display) -> GateError {
    GateError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}
