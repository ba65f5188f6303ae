//! **Output locations**: checked before any work, and claimed before anything is written, so
//! that a command never fails after minutes of preparation for want of a writable `--out`, never
//! overwrites another run's results without being told to, and never leaves a directory that
//! mixes two runs while looking complete.
//!
//! - [`check_dir`] / [`check_file`]: the place can be written (a directory, not a file; created
//!   if missing; a probe file written and removed).
//! - [`claim_run_dir`]: a run directory holding another run (another code, scene or seed:
//!   `run.json`'s `code` and `scene_hash`) is refused unless forced. A run that starts afresh
//!   then removes the outputs it will not write again (a dump of an earlier run, another code's
//!   log) and marks an earlier `run.json` of the same run `complete = false` until the new one
//!   replaces it.
//! - [`claim_specimen_file`]: the same for a specimen file (`preparation_hash` and `seed`).

use crate::{read_meta, write_meta, Specimen};
use std::path::{Path, PathBuf};

/// Every file a granshear or peer run writes into its run directory.
pub const RUN_OUTPUTS: [&str; 11] = [
    "series.csv",
    "run.json",
    "windows.csv",
    "specimen.json",
    "dump.lammpstrj",
    "checkpoint.bin",
    "log.lammps",
    "log.liggghts",
    "screen.txt",
    "in.granshear",
    "data.granshear",
];

/// Why an output location is refused.
#[derive(Debug, thiserror::Error)]
pub enum OutError {
    #[error("--out {path}: {message}")]
    Unusable { path: PathBuf, message: String },
    #[error("--out {path} holds {holds}; this is {this}. Refused, so as not to overwrite it: choose another --out, or give --force to replace it")]
    Occupied {
        path: PathBuf,
        holds: String,
        this: String,
    },
}

/// Who a run is: the fields of `run.json` that tell two runs apart.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunIdentity {
    pub code: String,
    pub scene_name: String,
    pub seed: u64,
    pub scene_hash: String,
}

impl std::fmt::Display for RunIdentity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "a {} run of scene `{}` (seed {}, scene hash {})",
            self.code, self.scene_name, self.seed, self.scene_hash
        )
    }
}

fn unusable(path: &Path, message: impl Into<String>) -> OutError {
    OutError::Unusable {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Check that `dir` can take a run's outputs: it is a directory (created if missing) in which a
/// file can be written.
pub fn check_dir(dir: &Path) -> Result<(), OutError> {
    if dir.exists() && !dir.is_dir() {
        return Err(unusable(dir, "is a file, not a directory"));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| unusable(dir, format!("cannot create the directory: {e}")))?;
    let probe = dir.join(format!(".granshear-write-probe.{}", std::process::id()));
    std::fs::write(&probe, b"")
        .map_err(|e| unusable(dir, format!("cannot write in the directory: {e}")))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Check that `file` can be written: not a directory, in a directory where a file can be
/// written (created if missing).
pub fn check_file(file: &Path) -> Result<(), OutError> {
    if file.is_dir() {
        return Err(unusable(file, "is a directory, not a file"));
    }
    if file.file_name().is_none() {
        return Err(unusable(file, "names no file"));
    }
    let parent = file
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    check_dir(parent).map_err(|e| match e {
        OutError::Unusable { message, .. } => unusable(
            file,
            format!("its directory {}: {message}", parent.display()),
        ),
        other => other,
    })
}

/// What [`claim_run_dir`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Claimed {
    /// Nothing of a run was there.
    Empty,
    /// An earlier run of the same identity (rerun or resume).
    SameRun,
    /// Another run, replaced as `--force` asked.
    Replaced(String),
}

/// Claim `dir` for the run `me` (after [`check_dir`]). Refuses a directory whose `run.json`
/// belongs to another code, scene or seed (or is not run metadata at all) unless `force`.
/// Unless `resuming` (a checkpoint of the same run will continue), the files of
/// [`RUN_OUTPUTS`] that are not in `will_write` are removed (all of them when another run is
/// replaced), and an earlier `run.json` of the same run is rewritten with `complete = false`,
/// so a run killed before it ends leaves no directory that looks complete.
pub fn claim_run_dir(
    dir: &Path,
    me: &RunIdentity,
    force: bool,
    resuming: bool,
    will_write: &[&str],
) -> Result<Claimed, OutError> {
    let meta_path = dir.join("run.json");
    let claimed = if meta_path.exists() {
        match read_meta(&meta_path) {
            Ok(m) if m.code == me.code && m.scene_hash == me.scene_hash => Claimed::SameRun,
            Ok(m) => Claimed::Replaced(
                RunIdentity {
                    code: m.code,
                    scene_name: m.scene_name,
                    seed: m.seed,
                    scene_hash: m.scene_hash,
                }
                .to_string(),
            ),
            Err(e) => {
                Claimed::Replaced(format!("a run.json that is not usable run metadata ({e})"))
            }
        }
    } else {
        Claimed::Empty
    };
    if let Claimed::Replaced(holds) = &claimed {
        if !force {
            return Err(OutError::Occupied {
                path: dir.to_path_buf(),
                holds: holds.clone(),
                this: me.to_string(),
            });
        }
    }
    if resuming && !matches!(claimed, Claimed::Replaced(_)) {
        return Ok(claimed);
    }
    let remove_all = matches!(claimed, Claimed::Replaced(_));
    for name in RUN_OUTPUTS {
        if remove_all || !will_write.contains(&name) {
            let p = dir.join(name);
            if p.is_file() {
                std::fs::remove_file(&p)
                    .map_err(|e| unusable(dir, format!("cannot remove {}: {e}", p.display())))?;
            }
        }
    }
    if claimed == Claimed::SameRun {
        if let Ok(mut m) = read_meta(&meta_path) {
            if m.complete {
                m.complete = false;
                m.notes.push(
                    "superseded: a new run of this scene started in this directory; these are the previous run's outputs until it finishes"
                        .into(),
                );
                write_meta(&meta_path, &m)
                    .map_err(|e| unusable(dir, format!("cannot mark run.json incomplete: {e}")))?;
            }
        }
    }
    Ok(claimed)
}

/// Claim the specimen file `file` (after [`check_file`]) for a preparation with
/// `preparation_hash` and `seed`: an existing file that is not a specimen, or the specimen of
/// another preparation or seed, is refused unless `force`.
pub fn claim_specimen_file(
    file: &Path,
    scene_name: &str,
    preparation_hash: &str,
    seed: u64,
    force: bool,
) -> Result<Claimed, OutError> {
    if !file.exists() {
        return Ok(Claimed::Empty);
    }
    let holds = match Specimen::read(file) {
        Ok(s) if s.preparation_hash == preparation_hash && s.seed == seed => {
            return Ok(Claimed::SameRun)
        }
        Ok(s) => format!(
            "the specimen of scene `{}` (seed {}, preparation hash {})",
            s.scene_name, s.seed, s.preparation_hash
        ),
        Err(e) => format!("a file that is not a specimen ({e})"),
    };
    if !force {
        return Err(OutError::Occupied {
            path: file.to_path_buf(),
            holds,
            this: format!(
                "the preparation of scene `{scene_name}` (seed {seed}, preparation hash {preparation_hash})"
            ),
        });
    }
    Ok(Claimed::Replaced(holds))
}
