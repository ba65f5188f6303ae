//! `granshear run SCENE --out DIR [--specimen FILE] [--threads N] [--dump]
//! [--checkpoint-every S] [--resume | --fresh]` and `granshear prepare SCENE --out FILE
//! [--threads N] [--checkpoint-every S] [--resume | --fresh]`.

use crate::prepare::{prepare_resumable, PrepareStatus};
use crate::run::{run_resumable, RunOptions, RunStatus};
use crate::schedule::{CheckpointOptions, Resume, DEFAULT_CHECKPOINT_EVERY_S};
use anyhow::{Context, Result};
use granshear_scene::Scene;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Print to stdout, ignoring a closed pipe (`granshear run ... | head` must not panic).
macro_rules! out {
    ($($t:tt)*) => {{
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Run directory to write (series.csv, run.json, windows.csv, specimen.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Reuse a prepared specimen (specimen.json from `granshear prepare` or an earlier run).
    #[arg(long)]
    pub specimen: Option<PathBuf>,
    /// Worker threads (overrides integration.threads).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also write particle snapshots in the LAMMPS dump format (DIR/dump.lammpstrj).
    #[arg(long)]
    pub dump: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the run's metadata (run.json), its last sample and its directory as one JSON
    /// object on stdout instead of the summary lines.
    #[arg(long)]
    pub json: bool,
    /// Write DIR/checkpoint.bin every S seconds of wall time during the run's own preparation
    /// and the shear stage (with the partial series.csv and run.json); 0 disables. Running
    /// again into DIR resumes from it.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_CHECKPOINT_EVERY_S)]
    pub checkpoint_every: f64,
    /// Insist on resuming: an error when DIR holds no checkpoint (without this flag a
    /// checkpoint of the same run is resumed automatically).
    #[arg(long, conflicts_with = "fresh")]
    pub resume: bool,
    /// Discard a checkpoint in DIR and start over.
    #[arg(long)]
    pub fresh: bool,
    /// Replace the results of another run (another code, scene or seed) found in DIR.
    #[arg(long)]
    pub force: bool,
    /// Testing hook: stop after this shear step with a checkpoint written (exit 0).
    #[arg(long, hide = true, value_name = "STEP")]
    pub stop_after: Option<u64>,
    /// Testing hook: stop after this step of the run's own preparation (exit 0).
    #[arg(long, hide = true, value_name = "STEP")]
    pub stop_in_preparation: Option<u64>,
}

fn resume_mode(resume: bool, fresh: bool) -> Resume {
    if resume {
        Resume::Require
    } else if fresh {
        Resume::Fresh
    } else {
        Resume::Auto
    }
}

/// A warning when `threads` exceeds the cores this process may use: the threads then share
/// cores, and the force loop's threads wait for each other at every step.
pub fn oversubscription_warning(threads: usize) -> Option<String> {
    let cores = std::thread::available_parallelism().ok()?.get();
    (threads > cores).then(|| {
        format!(
            "warning: {threads} threads on {cores} available core(s): the threads will share cores and the run will be much slower than with --threads {cores} or fewer"
        )
    })
}

/// Everything `run` can refuse, refused before any work: thread count, checkpoint interval,
/// the specimen, and the output directory (writable, not holding another run).
fn check_run_inputs(scene: &Scene, a: &RunArgs, ck: &CheckpointOptions) -> Result<()> {
    let threads = a.threads.unwrap_or(scene.integration.threads);
    if threads == 0 || threads > 256 {
        anyhow::bail!("--threads = {threads} is invalid: allowed 1 ..= 256");
    }
    ck.validate()?;
    if let Some(p) = &a.specimen {
        let sp = granshear_series::Specimen::read(p)?;
        crate::run::check_specimen(scene, &sp)
            .with_context(|| format!("--specimen {}", p.display()))?;
    }
    if let Some(w) = oversubscription_warning(threads) {
        eprintln!("{w}");
    }
    use granshear_series::outdir;
    outdir::check_dir(&a.out)?;
    let resuming = !a.fresh && a.out.join(crate::checkpoint::CHECKPOINT_FILE).is_file();
    let me = outdir::RunIdentity {
        code: "granshear".into(),
        scene_name: scene.name.clone(),
        seed: scene.seed,
        scene_hash: scene.hash(),
    };
    let mut will_write = vec![
        "series.csv",
        "run.json",
        "windows.csv",
        "specimen.json",
        crate::checkpoint::CHECKPOINT_FILE,
    ];
    if a.dump || scene.output.dump_interval > 0.0 {
        will_write.push("dump.lammpstrj");
    }
    outdir::claim_run_dir(&a.out, &me, a.force, resuming, &will_write)?;
    Ok(())
}

pub fn main(a: RunArgs) -> Result<ExitCode> {
    let scene = Scene::load(&a.scene)?;
    let opts = RunOptions {
        out: a.out.clone(),
        specimen: a.specimen.clone(),
        threads: a.threads,
        progress: !a.quiet,
        dump: a.dump,
    };
    let ck = CheckpointOptions {
        every_s: Some(a.checkpoint_every),
        every_steps: None,
        resume: resume_mode(a.resume, a.fresh),
        stop_after: a.stop_after,
        stop_in_preparation: a.stop_in_preparation,
    };
    check_run_inputs(&scene, &a, &ck)?;
    let status = run_resumable(&scene, &opts, &ck)
        .with_context(|| format!("run of {}", a.scene.display()))?;
    let meta = match status {
        RunStatus::Complete { meta, resumed_from } => {
            if let (Some(k), false) = (resumed_from, a.json) {
                out!("resumed from the checkpoint at shear step {k}");
            }
            meta
        }
        RunStatus::Stopped {
            stage,
            step,
            steps,
            checkpoint,
        } => {
            out!(
                "{}: stopped after {stage} step {step} of {steps}; checkpoint {}",
                scene.name,
                checkpoint.display()
            );
            return Ok(ExitCode::SUCCESS);
        }
    };
    let samples = granshear_series::read_series(&a.out.join("series.csv"))?;
    let last = samples.last().copied().unwrap_or_default();
    if a.json {
        let j = serde_json::json!({
            "out": a.out.display().to_string(),
            "run": meta,
            "final": last,
        });
        out!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(ExitCode::SUCCESS);
    }
    out!(
        "{}: {} steps, {} particles, {} thread{}, {:.1} s ({:.0} steps/s, {:.3e} particle-steps/s)",
        scene.name,
        meta.steps,
        meta.particles,
        meta.threads,
        if meta.threads == 1 { "" } else { "s" },
        meta.shear_wall_time_s,
        meta.steps_per_s,
        meta.particle_steps_per_s
    );
    out!(
        "final: strain {:.4}  Z {:.3}  Z_nr {:.3}  p* {:.4e}  T* {:.4e}  sxz/p {:.4}",
        last.strain,
        last.z,
        last.z_nr,
        last.p,
        last.temp,
        last.sxz / last.p
    );
    for n in &meta.notes {
        out!("note: {n}");
    }
    out!("wrote {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}

#[derive(clap::Args, Debug)]
pub struct PrepareArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Specimen file to write (JSON, see granshear_series::specimen).
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (overrides integration.threads).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Write FILE.checkpoint.bin every S seconds of wall time during stages (i)-(iii); 0
    /// disables. Preparing again into FILE resumes from it.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_CHECKPOINT_EVERY_S)]
    pub checkpoint_every: f64,
    /// Insist on resuming: an error when there is no FILE.checkpoint.bin.
    #[arg(long, conflicts_with = "fresh")]
    pub resume: bool,
    /// Discard FILE.checkpoint.bin and start over.
    #[arg(long)]
    pub fresh: bool,
    /// Replace a file that is not a specimen of this preparation and seed.
    #[arg(long)]
    pub force: bool,
    /// Testing hook: stop after this preparation step with a checkpoint written (exit 0).
    #[arg(long, hide = true, value_name = "STEP")]
    pub stop_after: Option<u64>,
}

pub fn prepare_main(a: PrepareArgs) -> Result<ExitCode> {
    let scene = Scene::load(&a.scene)?;
    let threads = a.threads.unwrap_or(scene.integration.threads);
    if threads == 0 || threads > 256 {
        anyhow::bail!("--threads = {threads} is invalid: allowed 1 ..= 256");
    }
    let ck = CheckpointOptions {
        every_s: Some(a.checkpoint_every),
        every_steps: None,
        resume: resume_mode(a.resume, a.fresh),
        stop_after: a.stop_after,
        stop_in_preparation: None,
    };
    ck.validate()?;
    if let Some(w) = oversubscription_warning(threads) {
        eprintln!("{w}");
    }
    granshear_series::outdir::check_file(&a.out)?;
    granshear_series::outdir::claim_specimen_file(
        &a.out,
        &scene.name,
        &scene.preparation_hash(),
        scene.seed,
        a.force,
    )?;
    let status = prepare_resumable(&scene, threads, !a.quiet, &a.out, &ck)
        .with_context(|| format!("preparation of {}", a.scene.display()))?;
    let sp = match status {
        PrepareStatus::Complete {
            specimen,
            resumed_from,
        } => {
            if let Some(k) = resumed_from {
                out!("resumed from the checkpoint at preparation step {k}");
            }
            specimen
        }
        PrepareStatus::Stopped {
            step,
            steps,
            checkpoint,
        } => {
            out!(
                "{}: stopped after preparation step {step} of at most {steps}; checkpoint {}",
                scene.name,
                checkpoint.display()
            );
            return Ok(ExitCode::SUCCESS);
        }
    };
    out!(
        "{}: N = {}, L = {:.4}, Z0 = {:.4}, p0* = {:.4e}, KE/N = {:.2e}, stage times t* = {:?}, {:.1} s",
        scene.name,
        sp.len(),
        sp.lx,
        sp.z0,
        sp.p0,
        sp.ke_final,
        sp.stage_times,
        sp.wall_time_s
    );
    out!("wrote {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}
