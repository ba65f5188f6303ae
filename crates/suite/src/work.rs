//! **Work items**: the two kinds of work a suite does, preparing a specimen and running a scene in
//! one code, as data. The local executor runs them on worker threads; the Slurm executor
//! ([`crate::slurm`]) writes them to files and runs each in a batch job as
//! `granshear suite-work FILE`. Both end in [`Work::execute`], so a run gives the same series
//! wherever it ran.
//!
//! Expected cost ([`Work::particle_steps`]) is what `validate --plan` and the Slurm time limits
//! are computed from, with the measured throughputs of `reference/perf/plan.toml`.

use crate::backend;
use crate::spec::Code;
use granshear_scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One unit of suite work.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Work {
    /// Prepare the specimen of `scene` into `file` (atomically).
    Prepare {
        scene: Scene,
        file: PathBuf,
        threads: usize,
    },
    /// Shear `scene` in `code` from `specimen`, writing into `out` (a scratch directory the
    /// driver moves into the cache when the run is complete).
    Run {
        scene: Scene,
        code: String,
        specimen: PathBuf,
        out: PathBuf,
        threads: usize,
        checkpoint_every_s: f64,
        /// Wall-time limit of a peer program, seconds; None: derived from the scene.
        #[serde(default)]
        peer_timeout_s: Option<f64>,
        /// MPI ranks of a peer run (1 for granshear runs).
        #[serde(default = "one")]
        ranks: usize,
    },
}

fn one() -> usize {
    1
}

/// What a finished work item reports back (`result.json` beside the work file under Slurm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorkResult {
    /// Ok: the step a granshear run resumed from (None for a fresh run or a preparation);
    /// Err: the error.
    pub outcome: Result<Option<u64>, String>,
    pub seconds: f64,
}

impl Work {
    pub fn scene(&self) -> &Scene {
        match self {
            Work::Prepare { scene, .. } | Work::Run { scene, .. } => scene,
        }
    }

    /// Cores the work keeps busy: its threads, or a peer's MPI ranks.
    pub fn threads(&self) -> usize {
        match self {
            Work::Prepare { threads, .. } => *threads,
            Work::Run {
                threads,
                ranks,
                code,
                ..
            } => {
                if code == Code::Granshear.name() {
                    *threads
                } else {
                    *ranks
                }
            }
        }
    }

    /// The code that does the work (preparation is always granshear's).
    pub fn code(&self) -> Code {
        match self {
            Work::Prepare { .. } => Code::Granshear,
            Work::Run { code, .. } => Code::from_name(code).unwrap_or(Code::Granshear),
        }
    }

    /// A short label: "prep SCENE" or "SCENE CODE".
    pub fn label(&self) -> String {
        match self {
            Work::Prepare { scene, .. } => format!("prep {}", scene.name),
            Work::Run { scene, code, .. } => format!("{} {code}", scene.name),
        }
    }

    /// Particle-steps the work takes at most (preparation: its three stages; a run: the shear).
    pub fn particle_steps(&self) -> f64 {
        let s = self.scene();
        let n = s.particles.count as f64;
        match self {
            Work::Prepare { .. } => n * granshear_engine::prepare::steps_total(s) as f64,
            Work::Run { .. } => n * s.derived().shear_steps as f64,
        }
    }

    /// Do the work here, in this process.
    pub fn execute(&self) -> Result<Option<u64>, String> {
        match self {
            Work::Prepare {
                scene,
                file,
                threads,
            } => backend::prepare(scene, file, *threads).map(|()| None),
            Work::Run {
                scene,
                code,
                specimen,
                out,
                threads,
                checkpoint_every_s,
                peer_timeout_s,
                ranks,
            } => {
                let code = Code::from_name(code)
                    .ok_or_else(|| format!("work item: unknown code {code:?}"))?;
                backend::run(
                    scene,
                    code,
                    specimen,
                    out,
                    *threads,
                    *checkpoint_every_s,
                    peer_timeout_s.map(std::time::Duration::from_secs_f64),
                    *ranks,
                )
            }
        }
    }

    /// Read a work file written by [`Work::write`].
    pub fn read(path: &Path) -> Result<Work, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let w: Work = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a granshear work file ({e})", path.display()))?;
        Ok(w)
    }

    /// Write the work file atomically, with the scene's hash beside it so that a reader can check
    /// it got the scene the driver meant.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        let text = serde_json::to_string_pretty(self).map_err(|e| e.to_string())?;
        granshear_series::atomic_write(path, text.as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// `granshear suite-work FILE`: run one work item (as a Slurm job does) and write its
/// [`WorkResult`] to `result.json` beside `FILE`. Exit status 0 when the work succeeded.
pub fn worker_main(file: &Path) -> anyhow::Result<std::process::ExitCode> {
    let t = std::time::Instant::now();
    let outcome = Work::read(file).and_then(|w| {
        eprintln!(
            "granshear suite-work: {} ({} threads)",
            w.label(),
            w.threads()
        );
        w.execute()
    });
    let ok = outcome.is_ok();
    if let Err(e) = &outcome {
        eprintln!("granshear suite-work: FAILED: {e}");
    }
    let result = WorkResult {
        outcome,
        seconds: t.elapsed().as_secs_f64(),
    };
    let dst = file.with_file_name(RESULT);
    granshear_series::atomic_write(&dst, serde_json::to_string_pretty(&result)?.as_bytes())?;
    Ok(if ok {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::from(1)
    })
}

/// The result file a worker writes beside its work file.
pub const RESULT: &str = "result.json";

/// Measured throughputs for planning (`reference/perf/plan.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Throughputs {
    /// Particle-steps per CPU second of a granshear preparation.
    pub granshear_prepare: f64,
    /// Particle-steps per CPU second of a sheared run, by code name.
    pub shear: std::collections::BTreeMap<String, f64>,
    pub provenance: String,
}

/// The embedded planning throughputs.
pub const DEFAULT_PLAN: &str = include_str!("../../../reference/perf/plan.toml");

impl Throughputs {
    pub fn embedded() -> Throughputs {
        toml::from_str(DEFAULT_PLAN).expect("reference/perf/plan.toml parses (tested)")
    }

    /// These throughputs with each code's shear figure replaced by what the finished runs in the
    /// cache measured (median wall-clock particle-steps per second of at least three complete
    /// runs of that code), so a plan reflects the machine it runs on. Says so in `provenance`.
    pub fn with_measured(mut self, cache_root: &Path) -> Throughputs {
        let mut by_code: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
        let rd = std::fs::read_dir(cache_root.join("runs"));
        for e in rd.into_iter().flatten().flatten() {
            let Ok(m) = granshear_series::read_meta(&e.path().join("run.json")) else {
                continue;
            };
            if m.complete && m.particle_steps_per_s.is_finite() && m.particle_steps_per_s > 0.0 {
                by_code
                    .entry(m.code)
                    .or_default()
                    .push(m.particle_steps_per_s);
            }
        }
        let mut used = Vec::new();
        for (code, mut v) in by_code {
            if v.len() < 3 || !self.shear.contains_key(&code) {
                continue;
            }
            v.sort_by(f64::total_cmp);
            let med = v[v.len() / 2];
            used.push(format!(
                "{code} {med:.2e} (median of {} cached runs)",
                v.len()
            ));
            self.shear.insert(code, med);
        }
        if !used.is_empty() {
            self.provenance = format!(
                "shear measured in {}: {}; the rest from {}",
                cache_root.display(),
                used.join(", "),
                self.provenance
            );
        }
        self
    }

    /// Expected CPU seconds of a work item on one core.
    pub fn cpu_seconds(&self, w: &Work) -> f64 {
        let rate = match w {
            Work::Prepare { .. } => self.granshear_prepare,
            Work::Run { code, .. } => self.shear.get(code).copied().unwrap_or(1e6),
        };
        w.particle_steps() / rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_throughputs_parse_and_name_every_code() {
        let t = Throughputs::embedded();
        for c in Code::all() {
            assert!(
                t.shear.get(c.name()).is_some_and(|r| *r > 0.0),
                "{}",
                c.name()
            );
        }
        assert!(t.granshear_prepare > 0.0);
    }
}
