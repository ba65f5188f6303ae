//! The suite's only contact with the producers of series: the granshear engine
//! (`granshear_engine::prepare`, `granshear_engine::run`) and the peer driver
//! (`granshear_peers::run_external`, peers starting from the granshear-prepared specimen).

use crate::spec::Code;
use granshear_scene::Scene;
use std::path::Path;

fn peer(code: Code) -> Option<granshear_peers::Code> {
    code.peer()
}

/// Version banner of an installed peer program (its [`granshear_peers::Peer::probe_version`],
/// bounded in time), None when it is not installed or does not answer.
pub fn peer_version(code: Code) -> Option<String> {
    let pc = peer(code)?;
    let program = granshear_peers::run::find_program(pc).ok()?;
    let v = pc.probe_version(&program)?;
    Some(format!("{} {v} ({})", code.name(), program.display()))
}

/// What [`prepare`] stores, part of the specimen cache key (change it when that changes).
pub const SPECIMEN_KIND: &str = "prepared, tangential history cleared";

/// Prepare the specimen of `scene` into `file` (atomically).
///
/// The stored specimen carries no tangential spring history: neither LAMMPS nor LIGGGHTS can read
/// it from a data file, so every code of a suite (granshear included) starts the shear from the
/// same positions, velocities and spins with all springs at zero — like for like.
pub fn prepare(scene: &Scene, file: &Path, threads: usize) -> Result<(), String> {
    let sp = granshear_engine::prepare(scene, threads, false).map_err(|e| e.to_string())?;
    granshear_peers::data::without_history(&sp)
        .write(file)
        .map_err(|e| e.to_string())
}

/// Run `scene` in `code` from the prepared `specimen` into `out` (a peer on `ranks` MPI ranks).
/// Returns the step a granshear run resumed from, when it continued from a checkpoint of an
/// interrupted suite.
#[allow(clippy::too_many_arguments)]
pub fn run(
    scene: &Scene,
    code: Code,
    specimen: &Path,
    out: &Path,
    threads: usize,
    checkpoint_every_s: f64,
    peer_timeout: Option<std::time::Duration>,
    ranks: usize,
) -> Result<Option<u64>, String> {
    match peer(code) {
        None => {
            let opts = granshear_engine::RunOptions {
                out: out.to_path_buf(),
                specimen: Some(specimen.to_path_buf()),
                threads: Some(threads),
                progress: false,
                ..Default::default()
            };
            // Checkpoints every `checkpoint_every_s` of wall time; a checkpoint left in `out` by an interrupted suite is
            // resumed. One that belongs to another run (it cannot, by the cache key, unless the
            // thread count changed) is discarded and the run starts over.
            use granshear_engine::{run_resumable, CheckpointOptions, Resume, RunStatus};
            let ck = CheckpointOptions::every(checkpoint_every_s);
            let had_checkpoint = out.join(crate::cache::CHECKPOINT).is_file();
            let status = match run_resumable(scene, &opts, &ck) {
                Err(granshear_engine::EngineError::Input { .. }) if had_checkpoint => {
                    let fresh = CheckpointOptions {
                        resume: Resume::Fresh,
                        ..ck
                    };
                    run_resumable(scene, &opts, &fresh)
                }
                r => r,
            }
            .map_err(|e| e.to_string())?;
            match status {
                RunStatus::Complete { resumed_from, .. } => Ok(resumed_from),
                RunStatus::Stopped { step, .. } => Err(format!(
                    "the run stopped at step {step} without finishing (checkpoint kept in {})",
                    out.display()
                )),
            }
        }
        Some(pc) => {
            let opts = granshear_peers::ExternalOptions {
                from: granshear_peers::StartFrom::Specimen(specimen.to_path_buf()),
                progress: false,
                threads: Some(threads),
                timeout: peer_timeout,
                ranks,
            };
            granshear_peers::run_external(scene, pc, out, &opts)
                .map(|_| None)
                .map_err(|e| e.to_string())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The version probe names each installed peer and leaves no log file in the working
    /// directory (`liggghts -h` alone writes `log.liggghts` there). The peers are required
    /// under CI (`.ci/run` installs them); elsewhere a missing one is reported and passed over.
    #[test]
    fn peer_version_names_the_program_and_writes_no_log() {
        for &pc in granshear_peers::Code::all() {
            let code = Code::Peer(pc);
            let log = pc.log_name();
            let found = granshear_peers::run::find_program(pc);
            if let Err(e) = &found {
                assert!(std::env::var_os("CI").is_none(), "{e}");
                eprintln!("{e}");
                continue;
            }
            let dir = std::env::current_dir().unwrap();
            let before = dir.join(log).exists();
            let v = peer_version(code).expect("a banner from an installed peer");
            assert!(v.starts_with(code.name()), "{v}");
            assert!(
                before || !dir.join(log).exists(),
                "{} -h wrote {log} into {}",
                code.name(),
                dir.display()
            );
        }
    }
}
