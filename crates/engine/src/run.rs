//! The shear stage and the run driver: constant-volume shear at constant rate from a prepared
//! specimen, by Lees-Edwards boundaries (flow x, gradient z, vorticity y; the image above
//! displaced by rate L t along x) or by two rough walls of frozen particles, sampling the
//! observables every `sample_interval` of strain, and writing every output of a run
//! atomically: `DIR/series.csv`, `DIR/windows.csv`, `DIR/run.json`, `DIR/specimen.json` and on
//! request `DIR/dump.lammpstrj`.
//!
//! Walls driver: particles of the specimen with z < wall_thickness d become the bottom wall,
//! those with z >= L - wall_thickness d the top wall; they are frozen (no spin) and move at
//! -V and +V along x with V = rate L / 2, so the nominal rate is 2V/L as in the paper. z is no
//! longer periodic. Measurements use mobile particles in wall_thickness + wall_exclusion d
//! from either box face inwards.
//!
//! Shear starts from the specimen at rest by default (the boundary moves instantly, the profile
//! develops), or from the affine profile u(z) = rate (z - L/2) e_x (`shear.start = "affine"`).
//!
//! Checkpoints ([`run_resumable`], `granshear run --checkpoint-every S`): during the shear
//! stage the run writes `DIR/checkpoint.bin` (format in [`crate::checkpoint`]) every S seconds
//! of wall time, each time with the partial `DIR/series.csv` and a `DIR/run.json` saying
//! `complete = false`; `DIR/specimen.json` is written before the first step. All of them are
//! written by temporary file and rename, so a `kill -9` at any moment leaves the previous
//! checkpoint or the new one (never a torn file) and a readable partial series. Run again into
//! the same DIR (automatic, or `--resume` to insist) and the run continues from the checkpoint:
//! the final `series.csv`, `windows.csv`, `specimen.json` and `dump.lammpstrj` are
//! byte-identical to those of an uninterrupted run with the same scene, seed and thread count
//! (`specimen.json` except its `wall_time_s` when each run prepared its own specimen), and so
//! is `run.json` except the wall-clock and speed fields (`wall_time_s`,
//! `shear_wall_time_s`, `steps_per_s`, `particle_steps_per_s`), the CPU-time note, the seconds
//! of the "prepared in" note when each run prepared its own specimen, `git_commit`
//! (read when the run ends) and one added note saying where it resumed. A checkpoint of another
//! run (different scene hash, engine version, thread count, dump interval or reused specimen) is
//! refused with an error naming the field; `--fresh` discards it. A run that ends (complete or
//! blown up) deletes its checkpoint. The run's own preparation (no `--specimen`) is
//! checkpointed the same way (stages (i)-(iii) after the random gas is made; a kill while the
//! gas is made repeats that deterministic part), and `granshear prepare --out FILE` writes
//! `FILE.checkpoint.bin` ([`crate::prepare::prepare_resumable`]).

use crate::checkpoint::{
    self, Flow, RunCheckpoint, ShearCheckpoint, SimSnapshot, SpecimenSource, Stage, CHECKPOINT_FILE,
};
use crate::error::EngineError;
use crate::observe::{Observer, Region};
use crate::prepare::{
    prep_steps_done, prep_steps_total, prepare, prepare_loop, sim_from_specimen, PrepRun,
};
use crate::progress::Progress;
use crate::schedule::{next_interval_from, CheckpointOptions};
use crate::sim::Sim;
use granshear_scene::{Driver, Scene, ShearStart};
use granshear_series::{
    atomic_write, sha256_hex, windows_to_csv, write_meta, write_series, RunMeta, Sample, Specimen,
    FORMAT_VERSION,
};
use std::path::PathBuf;
use std::time::Instant;

/// Options of [`run`].
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Run directory: series.csv, run.json, windows.csv, specimen.json.
    pub out: PathBuf,
    /// Reuse this prepared specimen instead of preparing.
    pub specimen: Option<PathBuf>,
    /// Overrides scene.integration.threads.
    pub threads: Option<usize>,
    /// Progress bar (forced off when stderr is not a terminal).
    pub progress: bool,
    /// Write particle snapshots (LAMMPS dump format) every `output.dump_interval` of strain, or
    /// every window when that is 0.
    pub dump: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            out: PathBuf::from("run"),
            specimen: None,
            threads: None,
            progress: false,
            dump: false,
        }
    }
}

/// The git commit this binary was built from, embedded at build time
/// ([`granshear_series::build`]), "unknown" when it was not recorded.
pub fn git_commit() -> String {
    granshear_series::build::build().git_commit
}

/// CPU seconds (user + system, all threads) used by this process so far, from
/// `/proc/self/stat` (Linux, 100 ticks/s); None elsewhere. Lets a run on a loaded machine
/// report its throughput per CPU-second beside the wall-clock one.
pub fn process_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ut: f64 = f.get(11)?.parse().ok()?;
    let st: f64 = f.get(12)?.parse().ok()?;
    Some((ut + st) / 100.0)
}

/// How [`run_resumable`] ended without an error.
// returned once per run: the size of the metadata does not matter
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum RunStatus {
    /// Every output written. `resumed_from`: the shear step this session resumed at.
    Complete {
        meta: RunMeta,
        resumed_from: Option<u64>,
    },
    /// Stopped by [`CheckpointOptions::stop_after`] after shear step `step` of `steps`, with the
    /// checkpoint, the partial series.csv and run.json (complete = false) written; or by
    /// [`CheckpointOptions::stop_in_preparation`] after preparation step `step` of at most
    /// `steps` (stage "preparation"), with the checkpoint written.
    Stopped {
        stage: &'static str,
        step: u64,
        steps: u64,
        checkpoint: PathBuf,
    },
}

/// The shear stage between two steps: what the loop carries from one step to the next.
pub(crate) struct ShearRun {
    sim: Sim,
    region: Region,
    samples: Vec<Sample>,
    dump: Option<String>,
    /// The dump's frames streamed to the run directory as they are made (a run with a
    /// directory); None also when writing to it failed (the dump is then written at the end).
    stream: Option<crate::dump::Stream>,
    /// Steps done.
    done: u64,
}

/// Check that a specimen fits the scene (particle count, box edges).
pub fn check_specimen(scene: &Scene, sp: &Specimen) -> Result<(), EngineError> {
    let n = scene.particles.count;
    if sp.len() != n {
        return Err(EngineError::Input {
            field: "specimen particles".into(),
            value: sp.len().to_string(),
            allowed: format!("particles.count = {n} of scene `{}`", scene.name),
        });
    }
    let l = scene.derived().l;
    for (name, v) in [("lx", sp.lx), ("ly", sp.ly), ("lz", sp.lz)] {
        if (v - l).abs() > 1e-9 * l || !v.is_finite() {
            return Err(EngineError::Input {
                field: format!("specimen {name}"),
                value: format!("{v}"),
                allowed: format!(
                    "the scene's box edge L = {l} (preparation.nu = {})",
                    scene.preparation.nu
                ),
            });
        }
    }
    Ok(())
}

/// Shear a specimen as the scene says; returns the samples and the run metadata. A blow-up is
/// an error (use [`run`] to also get the partial series written).
pub fn shear(
    scene: &Scene,
    specimen: &Specimen,
    threads: usize,
    progress: bool,
) -> Result<(Vec<Sample>, RunMeta), EngineError> {
    let mut r = shear_start(scene, specimen, threads, None)?;
    let t0 = Instant::now();
    let cpu0 = process_cpu_seconds();
    let error = shear_loop(scene, &mut r, progress, &mut |_| Flow::Go);
    let cpu = cpu_since(cpu0);
    let meta = shear_meta(scene, &r, t0.elapsed().as_secs_f64(), cpu, error.as_ref());
    match error {
        Some(e) => Err(e),
        None => Ok((r.samples, meta)),
    }
}

fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|t| t.as_secs())
        .unwrap_or(0)
}

fn cpu_since(c0: Option<f64>) -> Option<f64> {
    Some(process_cpu_seconds()? - c0?)
}

/// The measurement region of the scene's driver in a box of height `lz`.
fn region_for(scene: &Scene, lz: f64) -> Region {
    match scene.shear.driver {
        Driver::LeesEdwards => Region::whole(),
        Driver::Walls => {
            let e = (scene.shear.wall_thickness + scene.shear.wall_exclusion)
                * scene.particles.diameter;
            Region {
                z_lo: e,
                z_hi: lz - e,
                mobile_only: true,
                whole: false,
            }
        }
    }
}

/// Set up the shear stage from a specimen: boundaries, start profile, the sample at step 0 and
/// the first dump frame.
fn shear_start(
    scene: &Scene,
    specimen: &Specimen,
    threads: usize,
    dump_every: Option<u64>,
) -> Result<ShearRun, EngineError> {
    check_specimen(scene, specimen)?;
    let d = scene.derived();
    let sc = scene.scales();
    let dia = scene.particles.diameter;
    let mut sim = sim_from_specimen(scene, specimen, scene.contact.mu, threads)?;
    sim.le_vel_shift = !scene.faults().no_le_velocity_shift;
    sim.le_offset_late = scene.faults().le_offset_late;
    let l = sim.bx.l[2];
    let rate = d.rate;
    match scene.shear.driver {
        Driver::LeesEdwards => sim.set_shear_rate(rate),
        Driver::Walls => setup_walls(&mut sim, scene, rate),
    }
    let region = region_for(scene, l);
    if scene.shear.start == ShearStart::Affine {
        for i in 0..sim.st.len() {
            if sim.st.mobile[i] {
                sim.st.vel[i][0] += rate * (sim.st.pos[i][2] - 0.5 * l);
            }
        }
    }
    sim.compute_forces(true);
    // A specimen that starts beyond the blow-up limit (corrupt or hand-made file) would be
    // launched apart silently: refuse it before the first step.
    let (_, start_overlap) = sim.elastic_energy_and_max_overlap();
    if start_overlap > 0.2 * dia || start_overlap.is_nan() {
        return Err(EngineError::Input {
            field: "specimen largest overlap".into(),
            value: format!("{:.4} d", start_overlap / dia),
            allowed: "<= 0.2 d (the blow-up limit); the specimen is corrupt or was not prepared for this scene".into(),
        });
    }
    let mut samples = Vec::with_capacity((d.shear_steps / d.sample_every + 2) as usize);
    let mut s0 = Observer::default().measure(&sim, rate, region, &sc);
    observable_faults(scene, &mut s0);
    stamp(scene, &mut s0, 0);
    samples.push(s0);
    let mut dump = dump_every.map(|_| String::new());
    if let Some(buf) = dump.as_mut() {
        crate::dump::frame(buf, &sim, 0);
    }
    Ok(ShearRun {
        sim,
        region,
        samples,
        dump,
        stream: None,
        done: 0,
    })
}

/// The deliberate faults of the observables (`sxz_sign`) on a shear sample.
fn observable_faults(scene: &Scene, s: &mut Sample) {
    if scene.faults().sxz_sign {
        s.sxz = -s.sxz;
    }
}

/// Step, strain and time of a sample at shear step `k` (dimensionless t = k dt / t*).
fn stamp(scene: &Scene, s: &mut Sample, k: u64) {
    let d = scene.derived();
    s.step = k;
    s.t = k as f64 * (d.dt / scene.scales().time);
    s.strain = d.rate * d.dt * k as f64;
}

/// Advance `r` from step `r.done + 1` to the scene's last shear step, sampling, checking for
/// blow-ups, dumping, and calling `hook` after every step (it may stop the loop). Returns the
/// blow-up, if any.
fn shear_loop(
    scene: &Scene,
    r: &mut ShearRun,
    progress: bool,
    hook: &mut dyn FnMut(&ShearRun) -> Flow,
) -> Option<EngineError> {
    let d = scene.derived();
    let sc = scene.scales();
    let dia = scene.particles.diameter;
    let rate = d.rate;
    let steps = d.shear_steps;
    let every = d.sample_every;
    let dump_every = dump_interval(scene, r.dump.is_some());
    let mut obs = Observer::default();
    let bar = Progress::new(steps, "shear", progress);
    bar.set(r.done, String::new);
    let mut error = None;
    for k in r.done + 1..=steps {
        let observe = k % every == 0 || k == steps;
        let dump_now = matches!((dump_every, r.dump.as_ref()), (Some(de), Some(_)) if k % de == 0);
        // the second half kick waits for the next step's first half unless this step's
        // velocities are read (sample, blow-up check, dump); a checkpoint keeps the flag
        let defer = !(observe || k % 1000 == 0 || dump_now);
        r.sim.step_deferred(observe, defer);
        r.done = k;
        if observe {
            let mut s = obs.measure(&r.sim, rate, r.region, &sc);
            observable_faults(scene, &mut s);
            stamp(scene, &mut s, k);
            let bad = !(s.p.is_finite() && s.z.is_finite());
            r.samples.push(s);
            if bad || s.max_overlap > 0.2 {
                if let Err(e) = r.sim.check_blowup("shear", k, dia) {
                    error = Some(e);
                    break;
                }
            }
        }
        if k % 1000 == 0 {
            if let Err(e) = r.sim.check_blowup("shear", k, dia) {
                error = Some(e);
                break;
            }
            let strain = rate * d.dt * k as f64;
            bar.set(k, || format!("strain {strain:.4}"));
        }
        if let (true, Some(buf)) = (dump_now, r.dump.as_mut()) {
            let at = buf.len();
            crate::dump::frame(buf, &r.sim, k);
            if let Some(Err(e)) = r.stream.as_mut().map(|s| s.append(&buf[at..])) {
                eprintln!("warning: dump frame at step {k} not streamed ({e}); the dump is written when the run ends");
                r.stream = None;
            }
        }
        if hook(r) == Flow::Stop {
            break;
        }
    }
    // a loop stopped by its hook may have left the last kick pending
    r.sim.settle();
    bar.finish();
    error
}

/// Run metadata of the shear stage as it stands (`shear_wall` and `shear_cpu` in seconds,
/// summed over the sessions of a resumed run).
fn shear_meta(
    scene: &Scene,
    r: &ShearRun,
    shear_wall: f64,
    shear_cpu: Option<f64>,
    error: Option<&EngineError>,
) -> RunMeta {
    let sim = &r.sim;
    let done = r.done;
    let wall = shear_wall;
    let n = sim.st.len();
    let d = scene.derived();
    let mut notes = vec![format!(
        "neighbour list builds: {}, pairs in the list at the end: {}; kernel: friction {}, dashpots {}, lees-edwards {}",
        sim.nl.builds,
        sim.nl.pairs.len(),
        sim.spec.fric,
        sim.spec.damp,
        sim.spec.le
    )];
    if let Some(cpu) = shear_cpu {
        let cpu = cpu.max(1e-9);
        notes.push(format!(
            "shear CPU time {cpu:.2} s for {wall:.2} s wall ({:.0} % of one core per thread; below 100 % means a loaded machine): {:.3e} particle-steps per CPU-second",
            100.0 * cpu / wall.max(1e-9) / sim.threads() as f64,
            done as f64 * n as f64 / cpu
        ));
    }
    if let Some(e) = error {
        notes.push(format!("incomplete: {e}"));
    }
    if !scene.faults().is_none() {
        notes.push(format!("DELIBERATE FAULTS ACTIVE: {:?}", scene.faults()));
    }
    RunMeta {
        format_version: FORMAT_VERSION,
        code: "granshear".into(),
        code_version: env!("CARGO_PKG_VERSION").into(),
        git_commit: git_commit(),
        scene_name: scene.name.clone(),
        scene_hash: scene.hash(),
        scene: serde_json::to_value(scene).unwrap_or(serde_json::Value::Null),
        driver: match scene.shear.driver {
            Driver::LeesEdwards => "lees-edwards".into(),
            Driver::Walls => "walls".into(),
        },
        seed: scene.seed,
        dt: d.dt / scene.scales().time,
        threads: sim.threads(),
        particles: n,
        steps: done,
        wall_time_s: wall,
        shear_wall_time_s: wall,
        steps_per_s: done as f64 / wall.max(1e-9),
        particle_steps_per_s: (done as f64 * n as f64) / wall.max(1e-9),
        complete: error.is_none(),
        notes,
        build: Some(granshear_series::BuildInfo {
            simd: Some(
                crate::cpu::simd_name(crate::force::kernel_simd(
                    sim.spec,
                    sim.law.tangential.spring_only,
                    crate::cpu::simd_level(),
                ))
                .into(),
            ),
            ..granshear_series::build::build()
        }),
    }
}

fn setup_walls(sim: &mut Sim, scene: &Scene, rate: f64) {
    let l = sim.bx.l[2];
    let t = scene.shear.wall_thickness * scene.particles.diameter;
    let v = 0.5 * rate * l;
    // wrap first so the slabs are well defined
    sim.rebuild();
    sim.bx.periodic_z = false;
    sim.bx.shear_vel = 0.0;
    sim.spec.le = false;
    for i in 0..sim.st.len() {
        let z = sim.st.pos[i][2];
        let vx = if z < t {
            -v
        } else if z >= l - t {
            v
        } else {
            continue;
        };
        sim.st.mobile[i] = false;
        sim.st.vel[i] = [vx, 0.0, 0.0];
        sim.st.omega[i] = [0.0; 3];
    }
    // rebuild without z periodicity: contacts across the (now closed) z boundary and pairs of
    // two wall particles drop out, the others keep their history
    sim.rebuild();
}

/// Steps between dump frames: every `output.dump_interval` of strain, or every window when the
/// run was asked for a dump without an interval; None without a dump. An interval of at least
/// the sample interval is rounded to a whole number of samples, so every frame has its row in
/// the series.
fn dump_interval(scene: &Scene, dump: bool) -> Option<u64> {
    if !(dump || scene.output.dump_interval > 0.0) {
        return None;
    }
    let d = scene.derived();
    let interval = if scene.output.dump_interval > 0.0 {
        scene.output.dump_interval
    } else {
        scene.shear.window
    };
    let steps = if d.rate <= 0.0 {
        d.sample_every * 10
    } else if interval >= d.sample_interval {
        (interval / d.sample_interval).round() as u64 * d.sample_every
    } else {
        (interval / (d.rate * d.dt)).round() as u64
    };
    Some(steps.max(1))
}

/// Notes of the run (beside the shear stage's): where the specimen came from.
fn specimen_notes(
    scene: &Scene,
    specimen: &Specimen,
    source: Option<&SpecimenSource>,
    prep_time: f64,
) -> Vec<String> {
    let mut notes = Vec::new();
    match source {
        Some(s) => {
            notes.push(format!("reused specimen {}", s.path));
            if specimen.preparation_hash != scene.preparation_hash() {
                notes.push(format!(
                    "WARNING: the specimen was prepared with preparation_hash {} (scene `{}`), this scene's is {}",
                    specimen.preparation_hash,
                    specimen.scene_name,
                    scene.preparation_hash()
                ));
            }
        }
        None => notes.push(format!(
            "prepared in {prep_time:.1} s: Z0 = {:.4}, p0* = {:.4e}, stage times t* = {:?}",
            specimen.z0, specimen.p0, specimen.stage_times
        )),
    }
    notes
}

/// Prepare (or reuse a specimen), shear, and write every output of the run atomically into
/// `opts.out`. On a blow-up the partial series is written with `complete = false` and the
/// error is returned. Nothing is written when the inputs are unusable. No checkpoints (see
/// [`run_resumable`]); a checkpoint left in `opts.out` by an interrupted run is discarded.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<RunMeta, EngineError> {
    match run_resumable(scene, opts, &CheckpointOptions::disabled())? {
        RunStatus::Complete { meta, .. } => Ok(meta),
        RunStatus::Stopped { stage, step, .. } => Err(EngineError::Other(format!(
            "run stopped at {stage} step {step} without a stop being asked for"
        ))),
    }
}

/// [`run`] with checkpoints: writes `DIR/checkpoint.bin` during the shear stage (and the run's
/// own preparation) as `ck` says and continues from one found in `DIR` (see the module docs for
/// the guarantee). The final outputs are those of [`run`] with the same scene, seed and threads,
/// byte for byte except the wall-clock fields of run.json.
pub fn run_resumable(
    scene: &Scene,
    opts: &RunOptions,
    ck: &CheckpointOptions,
) -> Result<RunStatus, EngineError> {
    let t0 = Instant::now();
    let threads = opts.threads.unwrap_or(scene.integration.threads);
    if threads == 0 || threads > 256 {
        return Err(EngineError::Input {
            field: "--threads".into(),
            value: threads.to_string(),
            allowed: "1 ..= 256".into(),
        });
    }
    ck.validate()?;
    let dir = &opts.out;
    let ck_path = dir.join(CHECKPOINT_FILE);
    checkpoint::remove_stale_temps(dir);
    let d = scene.derived();
    let steps = d.shear_steps;
    let dump_every = dump_interval(scene, opts.dump);
    let source = match &opts.specimen {
        Some(p) => {
            let bytes = std::fs::read(p).map_err(|e| EngineError::Input {
                field: "--specimen".into(),
                value: p.display().to_string(),
                allowed: format!("a readable specimen file ({e})"),
            })?;
            Some(SpecimenSource {
                path: p.display().to_string(),
                sha256: sha256_hex(&bytes),
            })
        }
        None => None,
    };
    let existing: Option<RunCheckpoint> = checkpoint::load(
        &ck_path,
        ck.resume,
        "a run directory holding the checkpoint of an interrupted `granshear run`",
    )?;
    // wall, shear wall and shear CPU seconds of the sessions before this one, and resumes
    let mut before = (0.0, 0.0, Some(0.0), 0u32);
    let mut resumed_from = None;
    let mut prep_resume = None;
    let mut shear_resume = None;
    if let Some(c) = existing {
        c.check(&ck_path, scene, threads, dump_every, source.as_ref())?;
        before = (c.wall_s, c.shear_wall_s, c.shear_cpu_s, c.resumes + 1);
        match c.stage {
            Stage::Prepare(p) => prep_resume = Some((PrepRun::restore(&p)?, p.wall_s)),
            Stage::Shear(s) => {
                let sim = s.sim.restore()?;
                let region = region_for(scene, sim.bx.l[2]);
                resumed_from = Some(s.done);
                let r = ShearRun {
                    sim,
                    region,
                    samples: s.samples,
                    dump: s.dump,
                    stream: None,
                    done: s.done,
                };
                let sp = c.specimen.ok_or_else(|| {
                    EngineError::Other("checkpoint of the shear stage without its specimen".into())
                })?;
                shear_resume = Some((sp, c.prep_time_s, r));
            }
        }
    }
    let (specimen, prep_time, mut r) = match shear_resume {
        Some(x) => x,
        None => {
            let prep_before = before.0;
            let specimen = match &opts.specimen {
                Some(p) => {
                    let sp = Specimen::read(p)?;
                    check_specimen(scene, &sp)?;
                    sp
                }
                None if ck.writes() || prep_resume.is_some() => {
                    let (start, wall_before) = match prep_resume {
                        Some((r, w)) => (Some(r), w),
                        None => (None, 0.0),
                    };
                    let resumes = before.3;
                    let mut last = Instant::now();
                    let mut failure: Option<String> = None;
                    let mut stopped_at = None;
                    let mut hook = |pr: &PrepRun, wall: f64| -> Flow {
                        let g = prep_steps_done(scene, pr.stage, pr.k);
                        let stop = ck.stop_in_preparation == Some(g);
                        if stop || ck.due(g, last) {
                            let w0 = Instant::now();
                            let c = RunCheckpoint {
                                engine_version: env!("CARGO_PKG_VERSION").into(),
                                git_commit: git_commit(),
                                scene_name: scene.name.clone(),
                                scene_hash: scene.hash(),
                                threads,
                                dump_every,
                                specimen_source: None,
                                specimen: None,
                                prep_time_s: wall,
                                wall_s: wall,
                                shear_wall_s: 0.0,
                                shear_cpu_s: Some(0.0),
                                resumes,
                                written_unix_s: unix_now(),
                                stage: Stage::Prepare(pr.snapshot(wall)),
                            };
                            if let Err(e) = checkpoint::write(&ck_path, &c) {
                                eprintln!(
                                    "warning: checkpoint at preparation step {g} not written: {e}"
                                );
                                failure = Some(format!(
                                    "checkpoint at preparation step {g} not written: {e}"
                                ));
                            }
                            last = next_interval_from(w0);
                        }
                        if stop {
                            stopped_at = Some(g);
                            Flow::Stop
                        } else {
                            Flow::Go
                        }
                    };
                    let sp =
                        prepare_loop(scene, threads, opts.progress, start, wall_before, &mut hook)?;
                    match sp {
                        Some(sp) => sp,
                        None => {
                            if let Some(f) = failure {
                                return Err(EngineError::Other(f));
                            }
                            return Ok(RunStatus::Stopped {
                                stage: "preparation",
                                step: stopped_at.unwrap_or(0),
                                steps: prep_steps_total(scene),
                                checkpoint: ck_path,
                            });
                        }
                    }
                }
                None => prepare(scene, threads, opts.progress)?,
            };
            let prep_time = prep_before + t0.elapsed().as_secs_f64();
            let r = shear_start(scene, &specimen, threads, dump_every)?;
            // a checkpoint of the preparation stays until the first one of the shear replaces
            // it (a kill in between resumes the preparation's end: the same outputs)
            if ck.writes() {
                specimen.write(&dir.join("specimen.json"))?;
            }
            (specimen, prep_time, r)
        }
    };
    if let Some(text) = &r.dump {
        std::fs::create_dir_all(dir)
            .and_then(|_| crate::dump::Stream::create(dir, text))
            .map(|s| r.stream = Some(s))
            .unwrap_or_else(|e| {
                eprintln!(
                    "warning: dump not streamed to {} ({e}); it is written when the run ends",
                    dir.display()
                )
            });
    }
    let (wall0, shear_wall0, cpu_before, resumes) = before;
    let notes = specimen_notes(scene, &specimen, source.as_ref(), prep_time);
    let s0 = Instant::now();
    let cpu0 = process_cpu_seconds();
    let clocks = |s0: Instant| {
        let shear_wall = shear_wall0 + s0.elapsed().as_secs_f64();
        let cpu = cpu_before.and_then(|c| Some(c + cpu_since(cpu0)?));
        (wall0 + t0.elapsed().as_secs_f64(), shear_wall, cpu)
    };
    let mut last = Instant::now();
    let mut ck_failure: Option<String> = None;
    let mut stopped = false;
    let mut hook = |r: &ShearRun| -> Flow {
        let k = r.done;
        if k >= steps {
            return Flow::Go;
        }
        let stop = ck.stop_after == Some(k);
        if stop || ck.due(k, last) {
            let w0 = Instant::now();
            let (wall, shear_wall, cpu) = clocks(s0);
            let c = RunCheckpoint {
                engine_version: env!("CARGO_PKG_VERSION").into(),
                git_commit: git_commit(),
                scene_name: scene.name.clone(),
                scene_hash: scene.hash(),
                threads,
                dump_every,
                specimen_source: source.clone(),
                specimen: Some(specimen.clone()),
                prep_time_s: prep_time,
                wall_s: wall,
                shear_wall_s: shear_wall,
                shear_cpu_s: cpu,
                resumes,
                written_unix_s: unix_now(),
                stage: Stage::Shear(ShearCheckpoint {
                    sim: SimSnapshot::capture(&r.sim),
                    done: k,
                    samples: r.samples.clone(),
                    dump: r.dump.clone(),
                }),
            };
            let mut meta = shear_meta(scene, r, shear_wall, cpu, None);
            meta.wall_time_s = wall;
            meta.complete = false;
            meta.notes.extend(notes.iter().cloned());
            meta.notes.push(format!(
                "interrupted or still running: checkpoint at shear step {k} of {steps} in {}; `granshear run` of the same scene into this directory resumes it",
                ck_path.display()
            ));
            // series first, checkpoint last: a kill in between leaves a series at least as long
            // as the checkpoint's, which the resumed run rewrites with the same values
            let written = write_series(&dir.join("series.csv"), &r.samples)
                .map_err(EngineError::from)
                .and_then(|_| write_meta(&dir.join("run.json"), &meta).map_err(EngineError::from))
                .and_then(|_| checkpoint::write(&ck_path, &c));
            if let Err(e) = written {
                eprintln!("warning: checkpoint at shear step {k} not written: {e}");
                ck_failure = Some(format!("checkpoint at shear step {k} not written: {e}"));
                if stop {
                    stopped = true;
                    return Flow::Stop;
                }
            }
            last = next_interval_from(w0);
        }
        if stop {
            stopped = true;
            Flow::Stop
        } else {
            Flow::Go
        }
    };
    let error = shear_loop(scene, &mut r, opts.progress, &mut hook);
    if stopped {
        if let Some(f) = ck_failure {
            return Err(EngineError::Other(f));
        }
        return Ok(RunStatus::Stopped {
            stage: "shear",
            step: r.done,
            steps,
            checkpoint: ck_path,
        });
    }
    let (wall, shear_wall, cpu) = clocks(s0);
    let mut meta = shear_meta(scene, &r, shear_wall, cpu, error.as_ref());
    meta.wall_time_s = wall;
    meta.notes.extend(notes);
    if let Some(k) = resumed_from {
        meta.notes.push(format!(
            "resumed from a checkpoint at shear step {k} of {steps} (resume {resumes}); the series is that of an uninterrupted run with the same seed and threads"
        ));
    }
    if let Some(f) = ck_failure {
        meta.notes.push(f);
    }
    specimen.write(&dir.join("specimen.json"))?;
    write_series(&dir.join("series.csv"), &r.samples)?;
    atomic_write(
        &dir.join("windows.csv"),
        windows_to_csv(&r.samples, scene.shear.window).as_bytes(),
    )?;
    if let Some(text) = &r.dump {
        let streamed = r.stream.take().map(|s| s.finish());
        if !matches!(streamed, Some(Ok(_))) {
            atomic_write(&dir.join(crate::dump::DUMP_FILE), text.as_bytes())?;
            let _ = std::fs::remove_file(dir.join(crate::dump::PART_FILE));
        }
    }
    write_meta(&dir.join("run.json"), &meta)?;
    // the outputs are final: the checkpoint is spent (a kill before this line resumes and
    // writes the same outputs again)
    if ck_path.exists() {
        let _ = std::fs::remove_file(&ck_path);
    }
    match error {
        Some(e) => Err(e),
        None => Ok(RunStatus::Complete { meta, resumed_from }),
    }
}
