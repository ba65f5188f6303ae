//! **granshear-peers**: LAMMPS and LIGGGHTS as real peers of the granshear engine. For a scene it
//! generates an input deck and a data file that make the program run the same protocol with the
//! same parameters ([`deck`], [`data`]), runs the real program and follows its log ([`run`]),
//! and parses what it printed into granshear's series format ([`log`]), so that any code can be
//! compared with any other by `granshear compare`.
//!
//! Every unit and convention conversion lives in [`units`]. What was verified about the two
//! programs installed here, with the evidence, is in `crates/peers/PEERS.md`.
//!
//! Public API for the suite: [`run_external`] with [`Code`] and [`ExternalOptions`].

pub mod cli;
pub mod collision;
pub mod data;
pub mod deck;
pub mod golden;
pub mod launch;
pub mod log;
pub mod run;
pub mod specimens;
pub mod units;
pub mod yade;

pub use deck::{generate, Deck, Start, StartMode};
pub use run::{run_external, ExternalOptions, StartFrom};

use std::path::PathBuf;

/// A peer program.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Code {
    Lammps,
    Liggghts,
}

impl Code {
    pub const ALL: [Code; 2] = [Code::Lammps, Code::Liggghts];

    /// Name as used in run.json `code`, directory names and the `--code` option.
    pub fn name(self) -> &'static str {
        match self {
            Code::Lammps => "lammps",
            Code::Liggghts => "liggghts",
        }
    }
    /// Executable looked up on PATH when the environment variable [`Code::env_var`] is not set.
    pub fn default_binary(self) -> &'static str {
        match self {
            Code::Lammps => "lmp",
            Code::Liggghts => "liggghts",
        }
    }
    /// Environment variable naming the executable.
    pub fn env_var(self) -> &'static str {
        match self {
            Code::Lammps => "GRANSHEAR_LAMMPS",
            Code::Liggghts => "GRANSHEAR_LIGGGHTS",
        }
    }
    /// How to install it (Debian/Ubuntu).
    pub fn install_hint(self) -> &'static str {
        match self {
            Code::Lammps => "apt-get install -y lammps",
            Code::Liggghts => "apt-get install -y liggghts",
        }
    }
    /// Log file the deck's run writes (`-log`).
    pub fn log_name(self) -> &'static str {
        match self {
            Code::Lammps => "log.lammps",
            Code::Liggghts => "log.liggghts",
        }
    }
    pub fn from_name(s: &str) -> Option<Code> {
        Code::ALL.into_iter().find(|c| c.name() == s)
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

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
