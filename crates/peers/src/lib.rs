//! **granshear-peers**: LAMMPS and LIGGGHTS as real peers of the granshear engine. For a scene it
//! generates an input deck and a data file that make the program run the same protocol with the
//! same parameters ([`deck`], [`data`]), runs the real program and follows its log ([`run`]),
//! and parses what it printed into granshear's series format ([`log`]), so that any code can be
//! compared with any other by `granshear compare`.
//!
//! Every unit and convention conversion lives in [`units`]. What was verified about the two
//! programs installed here, with the evidence, is in `crates/peers/PEERS.md`.
//!
//! Each program is a [`Peer`] (trait and registry in [`peer`]; LAMMPS in [`lammps`], LIGGGHTS in
//! [`liggghts`], Yade in [`yade`]), named by a [`Code`] found in the [`registry`]. Adding a peer is one module and
//! one registry line (see [`peer`]).
//!
//! Public API for the suite: [`run_external`] with [`Code`] and [`ExternalOptions`].

pub mod cli;
pub mod collision;
pub mod contacts;
pub mod data;
pub mod deck;
pub mod golden;
pub mod import;
pub mod lammps;
pub mod lammps_family;
pub mod launch;
pub mod liggghts;
pub mod log;
pub mod peer;
pub mod run;
pub mod specimens;
pub mod units;
pub mod yade;

pub use deck::{generate, Deck, Start, StartMode};
pub use peer::{by_name, Capabilities, Code, Peer};

/// Every registered peer ([`peer`] says what one provides), in the order reports list them.
/// Adding a peer is its module and a line here; the registry lives at the crate root, above
/// the peers' modules, so that no module depends on the modules of the peers it lists.
pub fn registry() -> &'static [&'static dyn Peer] {
    &[&lammps::LAMMPS, &liggghts::LIGGGHTS, &yade::Yade]
}
pub use run::{run_external, ExternalOptions, StartFrom};

use std::path::PathBuf;

/// Errors of deck generation and peer runs. Each names what to look at: a field, a file and
/// line, or the command that would fix it.
#[derive(Debug, thiserror::Error)]
pub enum PeerError {
    #[error("{code} cannot run this scene: field `{field}` = {value}; {code} supports {allowed}")]
    Convention {
        code: Code,
        field: String,
        value: String,
        allowed: String,
    },
    #[error("{code} is not installed: no `{binary}` found (looked at ${env} and on PATH); install it with `{hint}` or set {env} to the executable")]
    Missing {
        code: Code,
        binary: String,
        env: &'static str,
        hint: &'static str,
    },
    #[error("{0}")]
    Input(String),
    #[error("{code} run failed: {problem} (partial series with {rows} rows written to {dir}, marked complete = false){tail}")]
    Run {
        code: Code,
        problem: String,
        rows: usize,
        dir: PathBuf,
        /// The last lines of the program's log and screen output (each on its own line), or "".
        tail: String,
    },
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error(transparent)]
    Series(#[from] granshear_series::SeriesError),
    #[error(transparent)]
    Scene(#[from] granshear_scene::SceneError),
}
