//! **Build provenance**: how the granshear binary that produced a run was built (commit, whether
//! the source tree was dirty, rustc, the target features it was compiled for) and which SIMD
//! level its pair loop ran. The values are embedded at build time by the `granshear` binary's
//! `build.rs` and handed to the libraries once at start-up ([`set_build`]); a library used
//! without that binary reports "unknown".

use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

/// Provenance of the producing build, recorded in `run.json` (`build`), the report and the gate
/// baselines. Every field is optional on read, so older files stay readable.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BuildInfo {
    /// git commit the binary was built from ("unknown" outside git).
    #[serde(default = "unknown")]
    pub git_commit: String,
    /// Whether the source tree (crates/, src/, the manifests) had uncommitted changes at build
    /// time; None when unknown.
    #[serde(default)]
    pub git_dirty: Option<bool>,
    /// `rustc --version` of the compiler that built the binary.
    #[serde(default = "unknown")]
    pub rustc: String,
    /// Target features the code was compiled for (`CARGO_CFG_TARGET_FEATURE`), comma-separated;
    /// wider instructions are chosen at run time (`simd`).
    #[serde(default = "unknown")]
    pub target_features: String,
    /// SIMD level of the run's pair loop: "avx512", "avx2" or "scalar" (None: not a granshear
    /// engine run, or not recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simd: Option<String>,
}

fn unknown() -> String {
    "unknown".into()
}

impl Default for BuildInfo {
    fn default() -> Self {
        BuildInfo {
            git_commit: unknown(),
            git_dirty: None,
            rustc: unknown(),
            target_features: unknown(),
            simd: None,
        }
    }
}

impl BuildInfo {
    /// One line for reports: "commit abc123def456 (dirty), rustc 1.xx, features ..., SIMD avx512".
    pub fn summary(&self) -> String {
        format!(
            "commit {}{}, {}, target features {}{}",
            &self.git_commit[..self.git_commit.len().min(12)],
            match self.git_dirty {
                Some(true) => " (dirty tree)",
                Some(false) => " (clean tree)",
                None => " (tree state unknown)",
            },
            self.rustc,
            self.target_features,
            self.simd
                .as_ref()
                .map(|s| format!(", SIMD level {s}"))
                .unwrap_or_default()
        )
    }
}

static BUILD: OnceLock<BuildInfo> = OnceLock::new();

/// Record the running binary's build provenance (once per process; later calls are ignored).
pub fn set_build(info: BuildInfo) {
    let _ = BUILD.set(info);
}

/// The running binary's build provenance ("unknown" fields when [`set_build`] was not called).
pub fn build() -> BuildInfo {
    BUILD.get().cloned().unwrap_or_default()
}
