//! **Cache** of prepared specimens and finished runs, keyed by a hash of everything that
//! determines them, so that a suite never redoes work and an interrupted suite resumes where it
//! stopped:
//!
//! * `cache/specimens/<scene>-<key>/specimen.json`, key = hash of the scene's preparation hash,
//!   the engine's identity (version, commit, hash of uncommitted engine changes) and the suite's
//!   thread count;
//! * `cache/runs/<scene>-<code>-<key>/{series.csv,run.json,...}`, key = hash of the resolved scene,
//!   the code, the code's identity, the specimen key it started from and the thread count.
//!
//! A run is produced in a scratch directory `cache/runs/.partial-<name>-<pid>` and renamed into
//! place only when its `run.json` says `complete = true`, so an entry that exists is finished and
//! an interruption at any moment loses only the runs that were in flight. A granshear run in
//! flight writes `checkpoint.bin` into its scratch directory (every minute of wall time); a later
//! suite adopts the scratch directory of a dead process that holds one and the engine resumes
//! from it, to the series it would have written uninterrupted (`granshear_engine::run_resumable`).

use granshear_series::{read_meta, sha256_hex};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Move the finished directory `new` to `dst`, replacing an older `dst`: the old one is moved
/// aside to `.old-<name>` first and removed last, so an interruption leaves one of the two
/// whole (the report, a stored reference). `new` and `dst` must be on the same file system.
pub fn replace_dir(new: &Path, dst: &Path) -> anyhow::Result<()> {
    use anyhow::Context;
    let into = || format!("renaming {} to {}", new.display(), dst.display());
    if dst.exists() {
        let name = dst.file_name().and_then(|n| n.to_str()).unwrap_or("dir");
        let old = dst.with_file_name(format!(".old-{name}"));
        if old.exists() {
            std::fs::remove_dir_all(&old).with_context(|| format!("removing {}", old.display()))?;
        }
        std::fs::rename(dst, &old).with_context(|| format!("moving aside {}", dst.display()))?;
        std::fs::rename(new, dst).with_context(into)?;
        std::fs::remove_dir_all(&old).with_context(|| format!("removing {}", old.display()))?;
    } else {
        std::fs::rename(new, dst).with_context(into)?;
    }
    Ok(())
}

/// The engine's checkpoint file in a run directory.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Whether process `pid` is this one or still running (Linux: `/proc/<pid>` exists).
fn pid_alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

/// The cache root and the identities that go into keys.
#[derive(Debug, Clone)]
pub struct Cache {
    pub root: PathBuf,
}

/// Crates whose source determines a run's series (the physics and the peer decks).
pub const PHYSICS_PATHS: [&str; 4] = [
    "crates/engine",
    "crates/scene",
    "crates/series",
    "crates/peers",
];

/// Identity of the granshear source that produces runs, for cache keys: the crate version and a
/// hash of the committed trees of [`PHYSICS_PATHS`] plus any uncommitted change to them (so a
/// commit elsewhere, say to the report, does not invalidate finished runs, while editing the
/// engine without committing does). Returns (version, identity). Outside git, or when git cannot
/// say what changed (it fails, or runs past [`GIT_LIMIT`]), the identity is the hash of the
/// running executable (`exe.<hash>`), so runs of another engine are never taken for this one's.
pub fn source_identity(repo: &Path) -> (String, String) {
    let version = env!("CARGO_PKG_VERSION").to_string();
    let git = |args: &[&str]| -> Option<String> {
        let mut cmd = Command::new("git");
        cmd.arg("-C").arg(repo).args(args);
        let (outcome, out) = granshear_peers::launch::capture_stdout(&mut cmd, GIT_LIMIT).ok()?;
        outcome.success().then_some(out)
    };
    let mut tree_args = vec!["ls-tree", "HEAD", "--"];
    tree_args.extend(PHYSICS_PATHS);
    let mut diff_args = vec!["diff", "HEAD", "--"];
    diff_args.extend(PHYSICS_PATHS);
    let mut status_args = vec!["status", "--porcelain", "--untracked-files=all", "--"];
    status_args.extend(PHYSICS_PATHS);
    let (Some(trees), Some(d), Some(st)) = (git(&tree_args), git(&diff_args), git(&status_args))
    else {
        return (version, executable_identity());
    };
    let mut key = trees;
    key.push_str(&d);
    // Untracked files count by content, not only by name.
    for line in st.lines().filter(|l| l.starts_with("??")) {
        key.push_str(line);
        if let Ok(bytes) = std::fs::read(repo.join(line[3..].trim())) {
            key.push_str(&sha256_hex(&bytes));
        }
    }
    (
        version,
        format!("src.{}", &sha256_hex(key.as_bytes())[..16]),
    )
}

/// Wall-time limit of each git command of [`source_identity`].
pub const GIT_LIMIT: std::time::Duration = std::time::Duration::from_secs(60);

/// `exe.<16 hex digits>`: the hash of the running executable, the engine that makes the runs
/// (`exe.unreadable` when it cannot be read, which no cached run carries).
fn executable_identity() -> String {
    match std::env::current_exe().and_then(std::fs::read) {
        Ok(bytes) => format!("exe.{}", &sha256_hex(&bytes)[..16]),
        Err(_) => "exe.unreadable".into(),
    }
}

/// Hash of a list of key parts, 16 hex digits.
pub fn key(parts: &[&str]) -> String {
    let joined = parts.join("\u{1f}");
    sha256_hex(joined.as_bytes())[..16].to_string()
}

impl Cache {
    pub fn new(root: impl Into<PathBuf>) -> Cache {
        Cache { root: root.into() }
    }

    pub fn specimen_dir(&self, scene: &str, key: &str) -> PathBuf {
        self.root.join("specimens").join(format!("{scene}-{key}"))
    }

    pub fn run_dir(&self, scene: &str, code: &str, key: &str) -> PathBuf {
        self.root.join("runs").join(format!("{scene}-{code}-{key}"))
    }

    /// A scratch directory for a run in progress. When an interrupted suite (its process gone)
    /// left a scratch directory for the same run with a checkpoint in it, that directory is
    /// adopted (renamed to this process) so the run resumes; otherwise a fresh one is made
    /// (removed first if a previous attempt of this process left it).
    pub fn partial_dir(&self, final_dir: &Path) -> std::io::Result<PathBuf> {
        let name = final_dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let parent = final_dir.parent().unwrap_or(Path::new("."));
        let dir = parent.join(format!(".partial-{name}-{}", std::process::id()));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        let prefix = format!(".partial-{name}-");
        if let Ok(rd) = std::fs::read_dir(parent) {
            for e in rd.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                let Some(pid) = n.strip_prefix(&prefix).and_then(|p| p.parse::<u32>().ok()) else {
                    continue;
                };
                if !pid_alive(pid) && e.path().join(CHECKPOINT).is_file() {
                    std::fs::rename(e.path(), &dir)?;
                    return Ok(dir);
                }
            }
        }
        std::fs::create_dir_all(&dir)?;
        Ok(dir)
    }

    /// The scratch directory of a run executed by a Slurm job: a fixed name, so that a driver
    /// started again finds the directory its jobs write into (and a granshear run's checkpoint
    /// there). [`Cache::sweep_stale_partials`] leaves it alone (no process id in its name).
    pub fn slurm_partial_dir(&self, final_dir: &Path) -> PathBuf {
        let name = final_dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        final_dir
            .parent()
            .unwrap_or(Path::new("."))
            .join(format!(".partial-{name}-slurm"))
    }

    /// Remove scratch directories left by suites that were interrupted (their process is gone;
    /// Linux: no `/proc/<pid>`), except those holding a checkpoint, which the next suite that
    /// plans the same run resumes. Returns how many were removed.
    pub fn sweep_stale_partials(&self) -> usize {
        let Ok(rd) = std::fs::read_dir(self.root.join("runs")) else {
            return 0;
        };
        let mut n = 0;
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let Some(rest) = name.strip_prefix(".partial-") else {
                continue;
            };
            let Some(pid) = rest.rsplit('-').next().and_then(|p| p.parse::<u32>().ok()) else {
                continue;
            };
            if pid_alive(pid) || e.path().join(CHECKPOINT).is_file() {
                continue;
            }
            if std::fs::remove_dir_all(e.path()).is_ok() {
                n += 1;
            }
        }
        n
    }

    /// Move a finished run into place. Refuses a run whose `run.json` is missing or says
    /// `complete = false` (the scratch directory is kept for inspection).
    pub fn commit_run(&self, partial: &Path, final_dir: &Path) -> Result<(), String> {
        let meta = read_meta(&partial.join("run.json")).map_err(|e| e.to_string())?;
        if !meta.complete {
            return Err(format!(
                "run in {} is incomplete (complete = false{}); not cached",
                partial.display(),
                if meta.notes.is_empty() {
                    String::new()
                } else {
                    format!(": {}", meta.notes.join("; "))
                }
            ));
        }
        if final_dir.exists() {
            std::fs::remove_dir_all(final_dir)
                .map_err(|e| format!("{}: {e}", final_dir.display()))?;
        }
        std::fs::rename(partial, final_dir)
            .map_err(|e| format!("{} -> {}: {e}", partial.display(), final_dir.display()))
    }

    /// Whether a finished run is in the cache: its directory exists, it has a series, and its
    /// metadata says complete.
    pub fn has_run(&self, dir: &Path) -> bool {
        dir.join("series.csv").is_file()
            && read_meta(&dir.join("run.json"))
                .map(|m| m.complete)
                .unwrap_or(false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use granshear_series::{write_meta, write_series, RunMeta, Sample};

    /// Outside git the identity is the running engine's, not one shared by every engine.
    #[test]
    fn outside_git_the_identity_is_the_executable() {
        let dir = tempfile::tempdir().unwrap();
        let (_, id) = source_identity(dir.path());
        let exe = std::fs::read(std::env::current_exe().unwrap()).unwrap();
        assert_eq!(id, format!("exe.{}", &sha256_hex(&exe)[..16]));
        // inside the repository: the source trees
        let (_, id) = source_identity(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
        assert!(id.starts_with("src."), "{id}");
    }

    fn meta(complete: bool) -> RunMeta {
        RunMeta {
            format_version: granshear_series::FORMAT_VERSION,
            code: "granshear".into(),
            code_version: "0".into(),
            git_commit: "x".into(),
            scene_name: "s".into(),
            scene_hash: "h".into(),
            scene: serde_json::Value::Null,
            driver: "lees-edwards".into(),
            seed: 1,
            dt: 0.03,
            threads: 1,
            particles: 10,
            steps: 1,
            wall_time_s: 0.0,
            shear_wall_time_s: 0.0,
            steps_per_s: 0.0,
            particle_steps_per_s: 0.0,
            complete,
            notes: vec!["interrupted".into()],
            build: None,
        }
    }

    #[test]
    fn only_complete_runs_enter_the_cache() {
        let tmp = tempfile::tempdir().unwrap();
        let c = Cache::new(tmp.path());
        let fin = c.run_dir("s", "granshear", &key(&["a", "b"]));
        let part = c.partial_dir(&fin).unwrap();
        write_series(
            &part.join("series.csv"),
            &[Sample {
                z: 1.0,
                p: 1.0,
                ..Default::default()
            }],
        )
        .unwrap();
        write_meta(&part.join("run.json"), &meta(false)).unwrap();
        let err = c.commit_run(&part, &fin).unwrap_err();
        assert!(
            err.contains("incomplete") && err.contains("interrupted"),
            "{err}"
        );
        assert!(!c.has_run(&fin));
        write_meta(&part.join("run.json"), &meta(true)).unwrap();
        c.commit_run(&part, &fin).unwrap();
        assert!(c.has_run(&fin) && !part.exists());
        // A scratch directory of a dead process is swept, one of this process is kept.
        let dead = tmp.path().join("runs/.partial-s-granshear-x-4294967295");
        std::fs::create_dir_all(&dead).unwrap();
        let mine = c.partial_dir(&c.run_dir("t", "granshear", "k")).unwrap();
        assert_eq!(c.sweep_stale_partials(), 1);
        assert!(!dead.exists() && mine.exists());
    }

    #[test]
    fn a_dead_run_with_a_checkpoint_is_kept_and_adopted() {
        let tmp = tempfile::tempdir().unwrap();
        let c = Cache::new(tmp.path());
        let fin = c.run_dir("s", "granshear", "k");
        let dead = tmp.path().join("runs/.partial-s-granshear-k-4294967295");
        std::fs::create_dir_all(&dead).unwrap();
        std::fs::write(dead.join(CHECKPOINT), b"state").unwrap();
        std::fs::write(dead.join("series.csv"), b"partial").unwrap();
        // Not swept: it can be resumed.
        assert_eq!(c.sweep_stale_partials(), 0);
        assert!(dead.exists());
        // The next attempt of the same run takes it over, checkpoint and partial series included.
        let part = c.partial_dir(&fin).unwrap();
        assert!(!dead.exists());
        assert_eq!(std::fs::read(part.join(CHECKPOINT)).unwrap(), b"state");
        // Another run does not.
        let other = c.partial_dir(&c.run_dir("t", "granshear", "k")).unwrap();
        assert!(!other.join(CHECKPOINT).exists());
    }

    #[test]
    fn keys_depend_on_every_part() {
        assert_eq!(key(&["a", "b"]), key(&["a", "b"]));
        assert_ne!(key(&["a", "b"]), key(&["ab"]));
        assert_ne!(key(&["a", "b"]), key(&["b", "a"]));
    }
}
