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

use crate::error::EngineError;
use crate::observe::{Observer, Region};
use crate::prepare::{prepare, sim_from_specimen};
use crate::progress::Progress;
use crate::sim::Sim;
use granshear_scene::{Driver, Scene, ShearStart};
use granshear_series::{
    atomic_write, windows_to_csv, write_meta, write_series, RunMeta, Sample, Specimen,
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

/// The git commit of the checkout this binary was built from, read at run time from the
/// source tree (`git rev-parse HEAD`), "unknown" when git or the tree is unavailable.
pub fn git_commit() -> String {
    std::process::Command::new("git")
        .args(["-C", env!("CARGO_MANIFEST_DIR"), "rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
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

/// Result of a shear stage, also when it stopped early.
pub(crate) struct ShearOutcome {
    pub samples: Vec<Sample>,
    pub meta: RunMeta,
    pub error: Option<EngineError>,
    pub dump: Option<String>,
}

fn check_specimen(scene: &Scene, sp: &Specimen) -> Result<(), EngineError> {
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
    let o = shear_inner(scene, specimen, threads, progress, None)?;
    match o.error {
        Some(e) => Err(e),
        None => Ok((o.samples, o.meta)),
    }
}

pub(crate) fn shear_inner(
    scene: &Scene,
    specimen: &Specimen,
    threads: usize,
    progress: bool,
    dump_every: Option<u64>,
) -> Result<ShearOutcome, EngineError> {
    check_specimen(scene, specimen)?;
    let d = scene.derived();
    let sc = scene.scales();
    let dia = scene.particles.diameter;
    let mut sim = sim_from_specimen(scene, specimen, scene.contact.mu, threads)?;
    sim.le_vel_shift = !scene.faults.no_le_velocity_shift;
    let l = sim.bx.l[2];
    let rate = d.rate;
    let region = match scene.shear.driver {
        Driver::LeesEdwards => {
            sim.set_shear_rate(rate);
            Region::whole()
        }
        Driver::Walls => {
            setup_walls(&mut sim, scene, rate);
            let e = (scene.shear.wall_thickness + scene.shear.wall_exclusion) * dia;
            Region {
                z_lo: e,
                z_hi: l - e,
                mobile_only: true,
                whole: false,
            }
        }
    };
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
    let mut obs = Observer::default();
    let steps = d.shear_steps;
    let every = d.sample_every;
    let dt_star = d.dt / sc.time;
    let mut samples = Vec::with_capacity((steps / every + 2) as usize);
    let stamp = |s: &mut Sample, k: u64| {
        s.step = k;
        s.t = k as f64 * dt_star;
        s.strain = rate * d.dt * k as f64;
    };
    let mut s0 = obs.measure(&sim, rate, region, &sc);
    stamp(&mut s0, 0);
    samples.push(s0);
    let mut dump = dump_every.map(|_| String::new());
    if let Some(buf) = dump.as_mut() {
        crate::dump::frame(buf, &sim, 0);
    }
    let bar = Progress::new(steps, "shear", progress);
    let t0 = Instant::now();
    let cpu0 = process_cpu_seconds();
    let mut error = None;
    let mut done = 0u64;
    for k in 1..=steps {
        let observe = k % every == 0 || k == steps;
        sim.step(observe);
        done = k;
        if observe {
            let mut s = obs.measure(&sim, rate, region, &sc);
            stamp(&mut s, k);
            let bad = !(s.p.is_finite() && s.z.is_finite());
            samples.push(s);
            if bad || s.max_overlap > 0.2 {
                if let Err(e) = sim.check_blowup("shear", k, dia) {
                    error = Some(e);
                    break;
                }
            }
        }
        if k % 1000 == 0 {
            if let Err(e) = sim.check_blowup("shear", k, dia) {
                error = Some(e);
                break;
            }
            let strain = rate * d.dt * k as f64;
            bar.set(k, || format!("strain {strain:.4}"));
        }
        if let (Some(de), Some(buf)) = (dump_every, dump.as_mut()) {
            if k % de == 0 {
                crate::dump::frame(buf, &sim, k);
            }
        }
    }
    bar.finish();
    let wall = t0.elapsed().as_secs_f64();
    let n = sim.st.len();
    let mut notes = vec![format!(
        "neighbour list builds: {}, pairs in the list at the end: {}; kernel: friction {}, dashpots {}, lees-edwards {}",
        sim.nl.builds,
        sim.nl.pairs.len(),
        sim.spec.fric,
        sim.spec.damp,
        sim.spec.le
    )];
    if let (Some(c0), Some(c1)) = (cpu0, process_cpu_seconds()) {
        let cpu = (c1 - c0).max(1e-9);
        notes.push(format!(
            "shear CPU time {cpu:.2} s for {wall:.2} s wall ({:.0} % of one core per thread; below 100 % means a loaded machine): {:.3e} particle-steps per CPU-second",
            100.0 * cpu / wall.max(1e-9) / sim.threads() as f64,
            done as f64 * n as f64 / cpu
        ));
    }
    if let Some(e) = &error {
        notes.push(format!("incomplete: {e}"));
    }
    if !scene.faults.is_none() {
        notes.push(format!("DELIBERATE FAULTS ACTIVE: {:?}", scene.faults));
    }
    let meta = RunMeta {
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
        dt: dt_star,
        threads: sim.threads(),
        particles: n,
        steps: done,
        wall_time_s: wall,
        shear_wall_time_s: wall,
        steps_per_s: done as f64 / wall.max(1e-9),
        particle_steps_per_s: (done as f64 * n as f64) / wall.max(1e-9),
        complete: error.is_none(),
        notes,
    };
    Ok(ShearOutcome {
        samples,
        meta,
        error,
        dump,
    })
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

/// Prepare (or reuse a specimen), shear, and write every output of the run atomically into
/// `opts.out`. On a blow-up the partial series is written with `complete = false` and the
/// error is returned. Nothing is written when the inputs are unusable.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<RunMeta, EngineError> {
    let t0 = Instant::now();
    let threads = opts.threads.unwrap_or(scene.integration.threads);
    if threads == 0 || threads > 256 {
        return Err(EngineError::Input {
            field: "--threads".into(),
            value: threads.to_string(),
            allowed: "1 ..= 256".into(),
        });
    }
    let (specimen, reused) = match &opts.specimen {
        Some(p) => {
            let sp = Specimen::read(p)?;
            check_specimen(scene, &sp)?;
            (sp, Some(p.clone()))
        }
        None => (prepare(scene, threads, opts.progress)?, None),
    };
    let d = scene.derived();
    let dump_every = if opts.dump || scene.output.dump_interval > 0.0 {
        let interval = if scene.output.dump_interval > 0.0 {
            scene.output.dump_interval
        } else {
            scene.shear.window
        };
        let steps = if d.rate > 0.0 {
            (interval / (d.rate * d.dt)).round() as u64
        } else {
            d.sample_every * 10
        };
        Some(steps.max(1))
    } else {
        None
    };
    let prep_time = t0.elapsed().as_secs_f64();
    let out = shear_inner(scene, &specimen, threads, opts.progress, dump_every)?;
    let mut meta = out.meta;
    meta.wall_time_s = t0.elapsed().as_secs_f64();
    match &reused {
        Some(p) => {
            meta.notes.push(format!("reused specimen {}", p.display()));
            if specimen.preparation_hash != scene.preparation_hash() {
                meta.notes.push(format!(
                    "WARNING: the specimen was prepared with preparation_hash {} (scene `{}`), this scene's is {}",
                    specimen.preparation_hash,
                    specimen.scene_name,
                    scene.preparation_hash()
                ));
            }
        }
        None => meta.notes.push(format!(
            "prepared in {prep_time:.1} s: Z0 = {:.4}, p0* = {:.4e}, stage times t* = {:?}",
            specimen.z0, specimen.p0, specimen.stage_times
        )),
    }
    let dir = &opts.out;
    specimen.write(&dir.join("specimen.json"))?;
    write_series(&dir.join("series.csv"), &out.samples)?;
    atomic_write(
        &dir.join("windows.csv"),
        windows_to_csv(&out.samples, scene.shear.window).as_bytes(),
    )?;
    if let Some(text) = &out.dump {
        atomic_write(&dir.join("dump.lammpstrj"), text.as_bytes())?;
    }
    write_meta(&dir.join("run.json"), &meta)?;
    match out.error {
        Some(e) => Err(e),
        None => Ok(meta),
    }
}
