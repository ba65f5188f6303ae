//! Baseline storage. Layout under the gate's baselines directory (`reference/baselines/`):
//!
//! ```text
//! <scene>/PROVENANCE.json            who accepted what, when, why, from which commit and scene
//! <scene>/HISTORY.jsonl              one JSON line per acceptance, never rewritten
//! <scene>/granshear/seed-<s>/series.csv, run.json      the accepted granshear ensemble
//! <scene>/granshear/seed-<t>/specimen.json              the prepared specimens of the trajectory seed and the paired seeds
//! <scene>/<peer>/seed-<s>/series.csv, run.json          stored peer ensembles (e.g. lammps)
//! ```
//!
//! Every file is written atomically (`granshear_series::atomic_write`); a new granshear
//! ensemble is written beside the old one and swapped in by renames.

use super::{io_err, GateError};
use granshear_series::{atomic_write, read_run, sha256_hex, Run};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Provenance of one stored run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunProvenance {
    pub seed: u64,
    /// Hash of the resolved scene of this run (seed included).
    pub scene_hash: String,
    /// SHA-256 of the stored series.csv.
    pub series_sha256: String,
    pub samples: usize,
    /// The run's prepared state (Z0, p0*, stage times, ...), for the gate's prepared-state
    /// layer; absent in baselines accepted before it was recorded (their run.json notes carry
    /// it: [`PreparedState::from_notes`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prepared: Option<PreparedState>,
}

/// What the preparation (stages (i)-(iii)) of one seed reached, as the prepared-state layer of
/// the gate compares it (dimensionless, as in the specimen file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreparedState {
    pub seed: u64,
    /// Coordination number of the prepared packing.
    pub z0: f64,
    /// Pressure p0* = p0 d / k_n of the prepared packing.
    pub p0: f64,
    /// Kinetic energy per particle / (k_n d^2) at the end of stage (iii) (None when read from
    /// a run.json note, which does not carry it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ke_final: Option<f64>,
    /// Durations of stages (i), (ii), (iii), t*.
    pub stage_times: [f64; 3],
    /// Volume fraction of the specimen: sum of pi d^3 / 6 over the box volume (None when read
    /// from a run.json note).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu: Option<f64>,
}

impl PreparedState {
    /// The prepared state recorded in a specimen.
    pub fn of_specimen(sp: &granshear_series::Specimen) -> PreparedState {
        let solid: f64 = sp
            .diameter
            .iter()
            .map(|d| std::f64::consts::PI * d.powi(3) / 6.0)
            .sum();
        PreparedState {
            seed: sp.seed,
            z0: sp.z0,
            p0: sp.p0,
            ke_final: Some(sp.ke_final),
            stage_times: sp.stage_times,
            nu: Some(solid / (sp.lx * sp.ly * sp.lz)),
        }
    }

    /// The prepared state in a run.json note of a run that prepared its own specimen:
    /// "prepared in T s: Z0 = Z, p0* = P, stage times t* = [T1, T2, T3]" (None without one).
    pub fn from_notes(seed: u64, notes: &[String]) -> Option<PreparedState> {
        notes.iter().find_map(|n| {
            let rest = n.strip_prefix("prepared in ")?;
            let (_, rest) = rest.split_once(": Z0 = ")?;
            let (z0, rest) = rest.split_once(", p0* = ")?;
            let (p0, rest) = rest.split_once(", stage times t* = [")?;
            let t: Vec<f64> = rest
                .strip_suffix(']')?
                .split(',')
                .map(|x| x.trim().parse().ok())
                .collect::<Option<_>>()?;
            Some(PreparedState {
                seed,
                z0: z0.trim().parse().ok()?,
                p0: p0.trim().parse().ok()?,
                ke_final: None,
                stage_times: t.try_into().ok()?,
                nu: None,
            })
        })
    }
}

/// Provenance of one stored ensemble (granshear or a peer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SourceProvenance {
    /// Producing code ("granshear", "lammps", ...).
    pub code: String,
    pub code_version: String,
    /// granshear commit that produced the runs (or generated the peer decks).
    pub git_commit: String,
    /// True when the working tree had uncommitted changes at that time.
    pub git_dirty: bool,
    /// How the accepting binary was built and which SIMD level its runs used (absent in
    /// baselines accepted before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub build: Option<granshear_series::BuildInfo>,
    /// UTC time of acceptance, ISO 8601.
    pub accepted_at: String,
    pub accepted_by: String,
    pub why: String,
    pub runs: Vec<RunProvenance>,
}

/// `<scene>/PROVENANCE.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub scene: String,
    /// Scene file as given in the gate file.
    pub scene_file: String,
    /// Hash of the resolved scene as in the file (its own seed): a changed scene makes the
    /// baseline stale.
    pub scene_hash: String,
    pub seeds: Vec<u64>,
    pub trajectory_seed: u64,
    pub granshear: SourceProvenance,
    #[serde(default)]
    pub peers: BTreeMap<String, SourceProvenance>,
}

/// One line of `HISTORY.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    pub accepted_at: String,
    pub accepted_by: String,
    pub why: String,
    pub code: String,
    pub git_commit: String,
    pub git_dirty: bool,
    pub scene_hash: String,
    pub seeds: Vec<u64>,
    /// What the gate said about the new runs against the previous baseline ("pass", "fail:
    /// ...", or "no previous baseline").
    pub gate_before: String,
}

/// A stored baseline of one scene.
#[derive(Debug, Clone)]
pub struct Baseline {
    pub dir: PathBuf,
    pub provenance: Provenance,
    pub granshear: Vec<Run>,
    /// Stored peer ensembles by code name.
    pub peers: BTreeMap<String, Vec<Run>>,
}

pub fn scene_dir(baselines: &Path, scene: &str) -> PathBuf {
    baselines.join(scene)
}

pub fn seed_dir(scene_dir: &Path, code: &str, seed: u64) -> PathBuf {
    scene_dir.join(code).join(format!("seed-{seed}"))
}

/// Read the baseline of `scene` (None when there is none yet).
pub fn load(baselines: &Path, scene: &str) -> Result<Option<Baseline>, GateError> {
    let dir = scene_dir(baselines, scene);
    let pp = dir.join("PROVENANCE.json");
    if !pp.exists() {
        return Ok(None);
    }
    let bad = |message: String| GateError::Baseline {
        path: pp.clone(),
        message,
    };
    let text = std::fs::read_to_string(&pp).map_err(|e| io_err(&pp, e))?;
    let provenance: Provenance =
        serde_json::from_str(&text).map_err(|e| bad(format!("unreadable: {e}")))?;
    let read = |code: &str, src: &SourceProvenance| -> Result<Vec<Run>, GateError> {
        let mut runs = Vec::new();
        for r in &src.runs {
            let d = seed_dir(&dir, code, r.seed);
            let csv = d.join("series.csv");
            let bytes = std::fs::read(&csv).map_err(|e| io_err(&csv, e))?;
            if sha256_hex(&bytes) != r.series_sha256 {
                return Err(bad(format!(
                    "{} does not match its recorded SHA-256 (edited by hand?); re-accept the baseline",
                    csv.display()
                )));
            }
            runs.push(read_run(&d)?);
        }
        Ok(runs)
    };
    let granshear = read("granshear", &provenance.granshear)?;
    let mut peers = BTreeMap::new();
    for (code, src) in &provenance.peers {
        peers.insert(code.clone(), read(code, src)?);
    }
    Ok(Some(Baseline {
        dir,
        provenance,
        granshear,
        peers,
    }))
}

impl Baseline {
    /// The prepared state of every granshear run, in the order of its runs: from PROVENANCE.json
    /// where recorded, else from the stored specimen.json, else from the run.json note.
    pub fn prepared(&self) -> Result<Vec<PreparedState>, GateError> {
        let mut out = Vec::new();
        for (run, r) in self.granshear.iter().zip(&self.provenance.granshear.runs) {
            if let Some(p) = &r.prepared {
                out.push(p.clone());
                continue;
            }
            let sp = seed_dir(&self.dir, "granshear", r.seed).join("specimen.json");
            if sp.is_file() {
                out.push(PreparedState::of_specimen(
                    &granshear_series::Specimen::read(&sp)?,
                ));
                continue;
            }
            let notes = run.meta.as_ref().map(|m| m.notes.as_slice()).unwrap_or(&[]);
            out.push(
                PreparedState::from_notes(r.seed, notes).ok_or_else(|| GateError::Baseline {
                    path: seed_dir(&self.dir, "granshear", r.seed).join("run.json"),
                    message: format!(
                        "seed {}: no prepared state (no `prepared` in PROVENANCE.json, no specimen.json, no \"prepared in ...\" note in run.json); run `granshear gate accept --why \"...\"` to store one",
                        r.seed
                    ),
                })?,
            );
        }
        Ok(out)
    }
}

fn copy_atomic(from: &Path, to: &Path) -> Result<(), GateError> {
    let bytes = std::fs::read(from).map_err(|e| io_err(from, e))?;
    atomic_write(to, &bytes)?;
    Ok(())
}

/// Store an ensemble of run directories (`runs[i]` is the run of `seeds[i]`) as
/// `<scene_dir>/<code>/seed-<s>/`, replacing what was there; the seeds in `specimen_seeds` also keep
/// their `specimen.json`. Returns the run provenances, each with the run's prepared state when
/// its directory holds the specimen it sheared.
pub fn store_ensemble(
    scene_dir: &Path,
    code: &str,
    runs: &[(u64, PathBuf)],
    specimen_seeds: &[u64],
) -> Result<Vec<RunProvenance>, GateError> {
    let fresh = scene_dir.join(format!("{code}.new"));
    if fresh.exists() {
        std::fs::remove_dir_all(&fresh).map_err(|e| io_err(&fresh, e))?;
    }
    let mut out = Vec::new();
    for (seed, src) in runs {
        let dst = fresh.join(format!("seed-{seed}"));
        copy_atomic(&src.join("series.csv"), &dst.join("series.csv"))?;
        copy_atomic(&src.join("run.json"), &dst.join("run.json"))?;
        if specimen_seeds.contains(seed) {
            copy_atomic(&src.join("specimen.json"), &dst.join("specimen.json"))?;
        }
        let run = read_run(&dst)?;
        let bytes = std::fs::read(dst.join("series.csv")).map_err(|e| io_err(&dst, e))?;
        out.push(RunProvenance {
            seed: *seed,
            scene_hash: run
                .meta
                .as_ref()
                .map(|m| m.scene_hash.clone())
                .unwrap_or_default(),
            series_sha256: sha256_hex(&bytes),
            samples: run.samples.len(),
            prepared: (code == "granshear")
                .then(|| granshear_series::Specimen::read(&src.join("specimen.json")).ok())
                .flatten()
                .map(|sp| PreparedState::of_specimen(&sp)),
        });
    }
    let live = scene_dir.join(code);
    let old = scene_dir.join(format!("{code}.old"));
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| io_err(&old, e))?;
    }
    if live.exists() {
        std::fs::rename(&live, &old).map_err(|e| io_err(&live, e))?;
    }
    std::fs::rename(&fresh, &live).map_err(|e| io_err(&fresh, e))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| io_err(&old, e))?;
    }
    Ok(out)
}

pub fn write_provenance(scene_dir: &Path, p: &Provenance) -> Result<(), GateError> {
    let text = serde_json::to_string_pretty(p).map_err(|e| io_err(scene_dir, e))?;
    atomic_write(&scene_dir.join("PROVENANCE.json"), (text + "\n").as_bytes())?;
    Ok(())
}

/// Append one line to `<scene_dir>/HISTORY.jsonl` (rewritten atomically with the new line).
pub fn append_history(scene_dir: &Path, e: &HistoryEntry) -> Result<(), GateError> {
    let path = scene_dir.join("HISTORY.jsonl");
    let mut text = if path.exists() {
        std::fs::read_to_string(&path).map_err(|e| io_err(&path, e))?
    } else {
        String::new()
    };
    if !text.is_empty() && !text.ends_with('\n') {
        text.push('\n');
    }
    text.push_str(&serde_json::to_string(e).map_err(|er| io_err(&path, er))?);
    text.push('\n');
    atomic_write(&path, text.as_bytes())?;
    Ok(())
}

/// UTC now as ISO 8601 (seconds), without a date library: civil date from days since 1970
/// (Howard Hinnant's algorithm).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Who is accepting: `$GRANSHEAR_USER`, else `git config user.name`, else `$USER`, else
/// "unknown".
pub fn who() -> String {
    let env = |k: &str| std::env::var(k).ok().filter(|s| !s.trim().is_empty());
    env("GRANSHEAR_USER")
        .or_else(|| {
            std::process::Command::new("git")
                .args(["config", "user.name"])
                .output()
                .ok()
                .filter(|o| o.status.success())
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
                .filter(|s| !s.is_empty())
        })
        .or_else(|| env("USER"))
        .unwrap_or_else(|| "unknown".into())
}

/// True when the source tree has uncommitted changes (false when git is unavailable).
pub fn git_dirty() -> bool {
    std::process::Command::new("git")
        .args([
            "-C",
            env!("CARGO_MANIFEST_DIR"),
            "status",
            "--porcelain",
            "--untracked-files=no",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .is_some_and(|o| !o.stdout.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_now_is_iso8601() {
        let s = utc_now();
        assert_eq!(s.len(), 20, "{s}");
        assert!(s.ends_with('Z') && s.as_bytes()[10] == b'T', "{s}");
        let y: i32 = s[..4].parse().unwrap();
        assert!(y >= 2024, "{s}");
    }
}
