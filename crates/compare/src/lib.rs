//! granshear-compare: the verdicts users act on. It owns the statistics of correlated series
//! ([`stats`]), the cross-code comparator (`granshear compare`, [`compare_runs`]), the
//! critical-point analysis (`granshear critical`, [`critical_point`]) and their tolerances and
//! reference values, kept as data in `reference/`. It reads only the series format
//! (`granshear_series`), never the engine, so any producer can be judged.

pub mod cli;
pub mod compare;
pub mod critical;
pub mod critical_model;
pub mod stats;
pub mod tolerances;

pub use compare::{
    agreement_study, compare_runs, pairs_by_seed, seed_pairs, AgreementStudy, CompareOptions,
    Comparison, SteadyStart,
};
pub use critical::{
    critical_difference, critical_point, CriticalDifference, CriticalReference, CriticalResult,
};
pub use stats::Verdict;
pub use tolerances::Tolerances;

use granshear_series::{Run, SeriesError};
use std::path::{Path, PathBuf};

/// Errors of the comparator: all of them mean unusable input (exit code 2 in the CLI).
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// Unreadable, empty, truncated, NaN-carrying or wrongly shaped series or run.json. (Its
    /// message already includes the I/O cause, so no error source is chained: printed once.)
    #[error("{0}")]
    Series(SeriesError),
    #[error("tolerances {path}: {message}")]
    Tolerances { path: PathBuf, message: String },
    #[error("critical reference {path}: {message}")]
    Reference { path: PathBuf, message: String },
    #[error("strain ranges do not overlap: {detail}")]
    NoOverlap { detail: String },
    #[error("{0}")]
    Input(String),
}

/// JSON has no NaN: serde_json writes NaN ("no value": not measured, no crossing) as `null`; this
/// reads `null` back as NaN so that saved results round-trip.
pub(crate) mod nan_serde {
    use serde::{Deserialize, Deserializer};
    pub fn de<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

impl From<SeriesError> for CompareError {
    fn from(e: SeriesError) -> Self {
        CompareError::Series(e)
    }
}

/// Read runs (run directories or `series.csv` files).
pub fn read_runs(paths: &[PathBuf]) -> Result<Vec<Run>, CompareError> {
    paths
        .iter()
        .map(|p| granshear_series::read_run(Path::new(p)).map_err(CompareError::from))
        .collect()
}

/// The runs under `root` whose directory names start with `prefix` (a suite cache's `runs/` and a
/// sweep's name, say), in name order, grouped by the code their `run.json` names ("?" without one).
pub fn runs_by_code(
    root: &Path,
    prefix: &str,
) -> Result<std::collections::BTreeMap<String, Vec<Run>>, CompareError> {
    let io = |error| {
        CompareError::Series(SeriesError::Io {
            path: root.to_path_buf(),
            error,
        })
    };
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .map_err(io)?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .map(|e| e.path())
        .filter(|p| p.join("run.json").is_file())
        .collect();
    dirs.sort();
    let mut by_code = std::collections::BTreeMap::<String, Vec<Run>>::new();
    for r in read_runs(&dirs)? {
        let code = r.meta.as_ref().map_or("?".into(), |m| m.code.clone());
        by_code.entry(code).or_default().push(r);
    }
    Ok(by_code)
}

/// The `series.csv` an input names, canonicalised: a run directory and its `series.csv`, or two
/// spellings of one path (`a`, `./a`, a symbolic link), are the same input.
fn canonical_series(path: &Path) -> Result<PathBuf, CompareError> {
    let file = if path.is_dir() {
        path.join("series.csv")
    } else {
        path.to_path_buf()
    };
    file.canonicalize().map_err(|error| {
        CompareError::Series(SeriesError::Io {
            path: file.clone(),
            error,
        })
    })
}

/// Refuse inputs that would fake independence. The independent unit is the specimen (seed): an
/// input given twice (the same canonical path, anywhere in `groups`), two runs of one ensemble
/// with the same (scene hash, seed), or two byte-identical series in one ensemble would be
/// counted as independent seeds and shrink every interval. Each group is `(label, paths, runs)`,
/// one ensemble, with `runs[i]` read from `paths[i]`. Returns notes for what passes but is worth
/// saying: byte-identical series on two sides (a run compared with a copy of itself).
pub fn check_independence(
    groups: &[(&str, &[PathBuf], &[Run])],
) -> Result<Vec<String>, CompareError> {
    use std::collections::BTreeMap;
    let mut by_path: BTreeMap<PathBuf, Vec<String>> = BTreeMap::new();
    // Series bytes per group: hash -> the inputs with those bytes.
    let mut by_bytes: Vec<BTreeMap<String, Vec<String>>> = Vec::new();
    for (label, paths, runs) in groups {
        let mut bytes: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let mut by_seed: BTreeMap<(String, u64), Vec<String>> = BTreeMap::new();
        for (p, r) in paths.iter().zip(runs.iter()) {
            let shown = format!("{} ({label})", p.display());
            let canon = canonical_series(p)?;
            let text = std::fs::read(&canon).map_err(|error| {
                CompareError::Series(SeriesError::Io {
                    path: canon.clone(),
                    error,
                })
            })?;
            bytes
                .entry(granshear_series::sha256_hex(&text))
                .or_default()
                .push(p.display().to_string());
            by_path.entry(canon).or_default().push(shown);
            if let Some(m) = &r.meta {
                by_seed
                    .entry((m.scene_hash.clone(), m.seed))
                    .or_default()
                    .push(p.display().to_string());
            }
        }
        let dup_seed: Vec<String> = by_seed
            .iter()
            .filter(|(_, v)| v.len() > 1)
            .map(|((h, seed), v)| {
                format!(
                    "seed {seed} of scene hash {} in {}",
                    &h[..h.len().min(12)],
                    v.join(", ")
                )
            })
            .collect();
        if !dup_seed.is_empty() {
            return Err(CompareError::Input(format!(
                "{label}: runs of the same scene and seed are one specimen, not independent seeds: {}; give each seed once",
                dup_seed.join("; ")
            )));
        }
        let dup_bytes: Vec<String> = bytes
            .values()
            .filter(|v| v.len() > 1)
            .map(|v| v.join(", "))
            .collect();
        if !dup_bytes.is_empty() {
            return Err(CompareError::Input(format!(
                "{label}: byte-identical series are one run, not independent seeds: {}; give each run once",
                dup_bytes.join("; ")
            )));
        }
        by_bytes.push(bytes);
    }
    let dup_path: Vec<String> = by_path
        .iter()
        .filter(|(_, v)| v.len() > 1)
        .map(|(c, v)| format!("{} given as {}", c.display(), v.join(" and ")))
        .collect();
    if !dup_path.is_empty() {
        return Err(CompareError::Input(format!(
            "the same run is given more than once: {}; give each run once",
            dup_path.join("; ")
        )));
    }
    let mut notes = Vec::new();
    for (i, gi) in by_bytes.iter().enumerate() {
        for gj in &by_bytes[i + 1..] {
            for (h, pi) in gi {
                if let Some(pj) = gj.get(h) {
                    notes.push(format!(
                        "{} and {} are byte-identical series: this shows only that they are the same run",
                        pi.join(", "),
                        pj.join(", ")
                    ));
                }
            }
        }
    }
    Ok(notes)
}

/// Refuse runs whose run.json says `complete = false`, and series with no run.json (whose code,
/// scene and seed are unknown), unless `allow` (`--allow-incomplete`); then return one note per
/// such run, to be shown with the result. With `needs_meta` (a consumer that reads the scene from
/// run.json) a series without run.json is refused whatever `allow`.
pub fn check_complete(
    runs: &[Run],
    allow: bool,
    needs_meta: bool,
) -> Result<Vec<String>, CompareError> {
    let mut notes = Vec::new();
    for r in runs {
        let problem = match &r.meta {
            None if needs_meta => {
                return Err(CompareError::Input(format!(
                    "{}: no run.json beside the series; it is needed for the scene (nu, shear rate, mu) and the seed",
                    r.dir.display()
                )))
            }
            None => format!(
                "{}: no run.json beside the series: its code, scene and seed are unknown (and duplicated seeds cannot be detected)",
                r.dir.display()
            ),
            Some(m) if !m.complete => format!(
                "{}: run.json says the run is incomplete (complete = false; notes: {}): the series is truncated",
                r.dir.display(),
                m.notes.join("; ")
            ),
            Some(_) => continue,
        };
        if !allow {
            return Err(CompareError::Input(format!(
                "{problem}; pass --allow-incomplete to use it anyway"
            )));
        }
        notes.push(format!("used by --allow-incomplete: {problem}"));
    }
    Ok(notes)
}
