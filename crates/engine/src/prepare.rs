//! The paper's three-step preparation (section 2.1), and conversion between a [`Sim`] and the
//! prepared-specimen file ([`Specimen`]).
//!
//! Protocol (all times in t*):
//! * stage (i), [`random_gas`]: N centres placed by random sequential addition at a dilute
//!   volume fraction min(nu0, 0.25) with the diameters shrunk by (0.25/nu0)^(1/3), then the
//!   diameters grown linearly to d over [`GROWTH_TIME`] (frictionless, velocities rescaled to
//!   the gas temperature every 10 steps), then [`UNLAP_TIME`] at most of damped frictionless
//!   relaxation at rest to remove the remaining overlaps (until the largest is below
//!   [`UNLAP_TOL`] d), then fresh Gaussian velocities at `gas_temperature` with zero total
//!   momentum. The result is a random non-overlapping gas at nu0. [`prepare`] then lets it
//!   evolve frictionless for `gas_time` (randomisation, the gas cools by inelastic collisions).
//! * stage (ii): friction mu0, affine isotropic compression L0 -> L with L linear in time over
//!   `compression_time` (velocities are peculiar and not rescaled).
//! * stage (iii): constant volume with background damping f = -b m v, torque = -b I omega,
//!   until the kinetic energy per particle is below `ke_threshold` k_n d^2 (checked every 50
//!   steps) or after `max_relax_time`.
//!
//! Every random choice comes from a ChaCha8 generator seeded with `scene.seed`; given the seed
//! and the thread count the specimen is bit-for-bit reproducible.
//!
//! Stages (i)-(iii) after the random gas can be checkpointed and resumed bit for bit
//! ([`prepare_resumable`], `granshear prepare --checkpoint-every S`, and `granshear run` while it
//! prepares its own specimen); the format is in [`crate::checkpoint`].

use crate::boundary::SimBox;
use crate::checkpoint::{self, Flow, PrepareCheckpoint, PrepareFileCheckpoint, SimSnapshot};
use crate::contact::ContactLaw;
use crate::error::EngineError;
use crate::neighbor::{Pair, Spring};
use crate::observe::{Observer, Region};
use crate::progress::Progress;
use crate::schedule::CheckpointOptions;
use crate::sim::Sim;
use crate::state::State;
use crate::vec3::V3;
use granshear_scene::Scene;
use granshear_series::{ContactHistory, Specimen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Duration of the diameter growth of stage (i), t*.
pub const GROWTH_TIME: f64 = 200.0;
/// Longest damped relaxation to remove overlaps after growth, t*.
pub const UNLAP_TIME: f64 = 400.0;
/// Largest overlap (in d) accepted in the random gas.
pub const UNLAP_TOL: f64 = 1e-4;
/// Volume fraction of the random sequential placement.
pub const RSA_NU: f64 = 0.25;

pub(crate) fn law(scene: &Scene, mu: f64) -> Result<ContactLaw, EngineError> {
    ContactLaw::from_scene(scene, mu).map_err(|m| EngineError::Input {
        field: "contact".into(),
        value: m,
        allowed: "coefficients of a valid linear spring-dashpot law".into(),
    })
}

fn damped(scene: &Scene) -> bool {
    scene.contact.en < 1.0 || (scene.et() < 1.0 && scene.contact.tangential_damping)
}

/// The cell of `p` in a grid of `nc`^3 cells of edge `w`; a coordinate whose quotient by `w`
/// rounds up to `nc` (a point within rounding of the upper face) is in the last cell.
fn rsa_cell(p: V3, w: f64, nc: usize) -> [usize; 3] {
    [
        ((p[0] / w) as usize).min(nc - 1),
        ((p[1] / w) as usize).min(nc - 1),
        ((p[2] / w) as usize).min(nc - 1),
    ]
}

/// Random sequential addition of `n` spheres of diameter `dia` in a periodic cube of edge `l`.
fn rsa(n: usize, dia: f64, l: f64, rng: &mut ChaCha8Rng) -> Result<Vec<V3>, EngineError> {
    let nc = ((l / dia).floor() as usize).max(1);
    let w = l / nc as f64;
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nc * nc * nc];
    let mut pos: Vec<V3> = Vec::with_capacity(n);
    let bx = SimBox::cubic(l);
    let d2 = dia * dia;
    let cell = |p: V3| rsa_cell(p, w, nc);
    let mut tries = 0u64;
    while pos.len() < n {
        tries += 1;
        if tries > 1000 * n as u64 + 100_000 {
            return Err(EngineError::Other(format!(
                "random placement of {n} spheres failed after {tries} attempts"
            )));
        }
        let p = [
            rng.gen::<f64>() * l,
            rng.gen::<f64>() * l,
            rng.gen::<f64>() * l,
        ];
        let c = cell(p);
        let mut ok = true;
        'outer: for dx in [nc - 1, 0, 1] {
            for dy in [nc - 1, 0, 1] {
                for dz in [nc - 1, 0, 1] {
                    let id = (((c[2] + dz) % nc) * nc + (c[1] + dy) % nc) * nc + (c[0] + dx) % nc;
                    for &j in &cells[id] {
                        let (d, _) = bx.min_image(p, pos[j as usize]);
                        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < d2 {
                            ok = false;
                            break 'outer;
                        }
                    }
                }
            }
        }
        if ok {
            let id = (c[2] * nc + c[1]) * nc + c[0];
            cells[id].push(pos.len() as u32);
            pos.push(p);
        }
    }
    Ok(pos)
}

/// Gaussian velocities with variance `t` per component (T = <|v|^2>/3), zero total momentum.
fn random_velocities(n: usize, t: f64, rng: &mut ChaCha8Rng) -> Vec<V3> {
    let sd = t.max(0.0).sqrt();
    let mut v: Vec<V3> = if sd > 0.0 {
        let g = Normal::new(0.0, sd).expect("finite sd");
        (0..n)
            .map(|_| [g.sample(rng), g.sample(rng), g.sample(rng)])
            .collect()
    } else {
        vec![[0.0; 3]; n]
    };
    let mut m = [0.0; 3];
    for x in &v {
        for k in 0..3 {
            m[k] += x[k] / n as f64;
        }
    }
    for x in &mut v {
        for k in 0..3 {
            x[k] -= m[k];
        }
    }
    v
}

fn rescale_temperature(sim: &mut Sim, t: f64) {
    let n = sim.st.len() as f64;
    let v2: f64 = sim
        .st
        .vel
        .iter()
        .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        .sum();
    let cur = v2 / (3.0 * n);
    if cur > 0.0 {
        let s = (t / cur).sqrt();
        for v in &mut sim.st.vel {
            for x in v.iter_mut() {
                *x *= s;
            }
        }
    }
}

/// Build a simulation from a specimen, with friction `mu` and contact history loaded.
pub fn sim_from_specimen(
    scene: &Scene,
    sp: &Specimen,
    mu: f64,
    threads: usize,
) -> Result<Sim, EngineError> {
    let st = State::new(
        sp.pos.clone(),
        sp.vel.clone(),
        sp.omega.clone(),
        &sp.diameter,
        &sp.mass,
    );
    let mut bx = SimBox::cubic(sp.lx);
    bx.l = [sp.lx, sp.ly, sp.lz];
    bx.offset = sp.le_offset;
    let d = scene.derived();
    let mut sim = Sim::new(
        st,
        bx,
        law(scene, mu)?,
        d.dt,
        scene.integration.skin * scene.particles.diameter,
        threads,
        damped(scene),
    )?;
    let hist: Vec<(Pair, Spring)> = sp
        .contacts
        .iter()
        .map(|c| {
            let pair = Pair {
                i: c.i.min(c.j),
                j: c.i.max(c.j),
                img: c.image,
                touch: true,
            };
            let shear = if c.i <= c.j {
                c.shear
            } else {
                [-c.shear[0], -c.shear[1], -c.shear[2]]
            };
            (pair, Spring::new(shear))
        })
        .collect();
    sim.nl.import_history(hist);
    sim.compute_forces(false);
    Ok(sim)
}

/// Snapshot a simulation as a specimen (wraps positions first so images match).
pub fn specimen_from_sim(scene: &Scene, sim: &mut Sim) -> Specimen {
    sim.rebuild();
    let contacts = sim
        .contact_history()
        .into_iter()
        .map(|(p, s)| ContactHistory {
            i: p.i,
            j: p.j,
            image: p.img,
            shear: s.shear,
        })
        .collect();
    let st = &sim.st;
    Specimen {
        format_version: granshear_series::specimen::SPECIMEN_VERSION,
        preparation_hash: scene.preparation_hash(),
        scene_name: scene.name.clone(),
        seed: scene.seed,
        lx: sim.bx.l[0],
        ly: sim.bx.l[1],
        lz: sim.bx.l[2],
        le_offset: sim.bx.offset,
        // by particle id: the engine may have reordered its slots (`State::id`)
        diameter: st.by_id(&st.radius).iter().map(|r| 2.0 * r).collect(),
        mass: st.by_id(&st.mass),
        pos: st.by_id(&st.pos),
        vel: st.by_id(&st.vel),
        omega: st.by_id(&st.omega),
        contacts,
        z0: f64::NAN,
        p0: f64::NAN,
        ke_final: f64::NAN,
        stage_times: [0.0; 3],
        wall_time_s: 0.0,
    }
}

/// Stage (i) start: a random non-overlapping frictionless gas at nu0 with Gaussian velocities
/// at `gas_temperature` (see the module docs for how dense gases are reached). Deterministic
/// from `scene.seed`; single-threaded.
pub fn random_gas(scene: &Scene) -> Result<Specimen, EngineError> {
    random_gas_threads(scene, 1, false)
}

fn random_gas_threads(
    scene: &Scene,
    threads: usize,
    progress: bool,
) -> Result<Specimen, EngineError> {
    let t0 = Instant::now();
    let d = scene.derived();
    let sc = scene.scales();
    let n = scene.particles.count;
    let dia = scene.particles.diameter;
    let nu0 = scene.preparation.nu0;
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    let nu_s = nu0.min(RSA_NU);
    let s0 = (nu_s / nu0).cbrt();
    let pos = rsa(n, s0 * dia, d.l0, &mut rng)?;
    let t_gas = scene.preparation.gas_temperature * sc.temperature;
    let vel = random_velocities(n, t_gas, &mut rng);
    let mut st = State::new(pos, vel, vec![[0.0; 3]; n], &vec![dia; n], &vec![d.mass; n]);
    for r in st.radius.iter_mut() {
        *r *= s0;
    }
    let mut sim = Sim::new(
        st,
        SimBox::cubic(d.l0),
        law(scene, 0.0)?,
        d.dt,
        scene.integration.skin * dia,
        threads,
        damped(scene),
    )?;
    // growth
    let growth_steps = if s0 < 1.0 {
        (GROWTH_TIME * sc.time / d.dt).ceil() as u64
    } else {
        0
    };
    let unlap_steps = (UNLAP_TIME * sc.time / d.dt).ceil() as u64;
    let bar = Progress::new(growth_steps + unlap_steps, "gas", progress);
    for k in 1..=growth_steps {
        let s = s0 + (1.0 - s0) * k as f64 / growth_steps as f64;
        for r in sim.st.radius.iter_mut() {
            *r = 0.5 * dia * s;
        }
        sim.step(false);
        if k.is_multiple_of(10) {
            rescale_temperature(&mut sim, t_gas);
        }
        if k.is_multiple_of(1000) {
            sim.check_blowup("preparation stage (i), growth", k, dia)?;
            bar.set(k, || format!("growing s = {s:.3}"));
        }
    }
    for r in sim.st.radius.iter_mut() {
        *r = 0.5 * dia;
    }
    // remove overlaps: at rest with background damping (critical-ish for the pair mode)
    for v in sim.st.vel.iter_mut() {
        *v = [0.0; 3];
    }
    sim.background = 1.0 / sc.time;
    let mut k = 0u64;
    loop {
        let (_, mo) = sim.elastic_energy_and_max_overlap();
        if mo < UNLAP_TOL * dia || k >= unlap_steps {
            break;
        }
        for _ in 0..20 {
            sim.step(false);
        }
        k += 20;
        if k.is_multiple_of(1000) {
            bar.set(growth_steps + k, || format!("overlap {:.1e} d", mo / dia));
        }
    }
    bar.finish();
    sim.background = 0.0;
    let vel = random_velocities(n, t_gas, &mut rng);
    sim.st.vel = sim.st.by_slot(&vel);
    let mut sp = specimen_from_sim(scene, &mut sim);
    sp.contacts.clear();
    sp.z0 = 0.0;
    sp.p0 = 0.0;
    sp.ke_final = sim.kinetic_energy() / n as f64 / sc.energy;
    sp.wall_time_s = t0.elapsed().as_secs_f64();
    Ok(sp)
}

/// The preparation between two steps of stages (i)-(iii), after the random gas was made.
pub(crate) struct PrepRun {
    pub sim: Sim,
    /// 1: free frictionless gas, 2: compression, 3: damped relaxation.
    pub stage: u8,
    /// Steps done in that stage.
    pub k: u64,
    /// Box edge when the compression started (NaN before).
    pub l0: f64,
    /// KE per particle at the last check of stage (iii), k_n d^2.
    pub ke: f64,
}

impl PrepRun {
    pub(crate) fn snapshot(&self, wall_s: f64) -> PrepareCheckpoint {
        PrepareCheckpoint {
            sim: SimSnapshot::capture(&self.sim),
            stage: self.stage,
            k: self.k,
            l0: self.l0,
            ke: self.ke,
            wall_s,
        }
    }
    pub(crate) fn restore(c: &PrepareCheckpoint) -> Result<PrepRun, EngineError> {
        Ok(PrepRun {
            sim: c.sim.restore()?,
            stage: c.stage,
            k: c.k,
            l0: c.l0,
            ke: c.ke,
        })
    }
}

/// Steps of the three stages of the preparation.
fn stage_steps(scene: &Scene) -> [u64; 3] {
    let d = scene.derived();
    let t = scene.scales().time;
    let p = &scene.preparation;
    [
        (p.gas_time * t / d.dt).ceil() as u64,
        (p.compression_time * t / d.dt).ceil() as u64,
        (p.max_relax_time * t / d.dt).ceil() as u64,
    ]
}

/// Preparation steps done before step `k` of `stage` (a single count over the three stages,
/// for checkpoint intervals and the stop hook).
pub(crate) fn prep_steps_done(scene: &Scene, stage: u8, k: u64) -> u64 {
    let s = stage_steps(scene);
    match stage {
        1 => k,
        2 => s[0] + k,
        _ => s[0] + s[1] + k,
    }
}

/// Most steps the preparation can take (stage (iii) may end early).
pub(crate) fn prep_steps_total(scene: &Scene) -> u64 {
    stage_steps(scene).iter().sum()
}

/// Most integration steps the preparation of `scene` can take, over its three stages (for
/// planning: `granshear validate --plan`, batch time limits).
pub fn steps_total(scene: &Scene) -> u64 {
    prep_steps_total(scene)
}

/// Stages (i)-(iii) of the preparation; returns the specimen with Z0, p0* measured at the end.
pub fn prepare(scene: &Scene, threads: usize, progress: bool) -> Result<Specimen, EngineError> {
    prepare_loop(scene, threads, progress, None, 0.0, &mut |_, _| Flow::Go)?.ok_or_else(|| {
        EngineError::Other("the preparation stopped without a stop being asked for".into())
    })
}

/// The preparation from `start` (None: make the random gas first), calling `hook` with the
/// state and the wall seconds so far (`wall_before` plus this session's) after every step of
/// stages (i) and (ii) and every 50-step block of stage (iii); None when the hook stopped it.
/// Resumed from a [`PrepRun`] it gives the same specimen bits as without the interruption
/// (except `wall_time_s`).
pub(crate) fn prepare_loop(
    scene: &Scene,
    threads: usize,
    progress: bool,
    start: Option<PrepRun>,
    wall_before: f64,
    hook: &mut dyn FnMut(&PrepRun, f64) -> Flow,
) -> Result<Option<Specimen>, EngineError> {
    let t0 = Instant::now();
    let wall = |t0: Instant| wall_before + t0.elapsed().as_secs_f64();
    let d = scene.derived();
    let sc = scene.scales();
    let p = &scene.preparation;
    let dia = scene.particles.diameter;
    let n = scene.particles.count;
    let dt = d.dt;
    let [gas_steps, comp_steps, relax_steps] = stage_steps(scene);
    let mut r = match start {
        Some(r) => r,
        None => {
            let gas = random_gas_threads(scene, threads, progress)?;
            PrepRun {
                sim: sim_from_specimen(scene, &gas, 0.0, threads)?,
                stage: 1,
                k: 0,
                l0: f64::NAN,
                ke: f64::INFINITY,
            }
        }
    };
    // stage (i): randomise, frictionless
    if r.stage == 1 {
        let bar = Progress::new(gas_steps, "stage (i)", progress);
        while r.k < gas_steps {
            r.k += 1;
            let k = r.k;
            r.sim.step(false);
            if k.is_multiple_of(1000) {
                r.sim.check_blowup("preparation stage (i)", k, dia)?;
                bar.set(k, String::new);
            }
            if hook(&r, wall(t0)) == Flow::Stop {
                return Ok(None);
            }
        }
        bar.finish();
        // stage (ii) starts: friction mu0, compression L0 -> L
        r.sim.set_law(law(scene, p.mu0)?);
        r.stage = 2;
        r.k = 0;
        r.l0 = r.sim.bx.l[0];
    }
    if r.stage == 2 {
        let bar = Progress::new(comp_steps, "stage (ii)", progress);
        let (l0, l1) = (r.l0, d.l);
        while r.k < comp_steps {
            r.k += 1;
            let k = r.k;
            let target = l0 + (l1 - l0) * k as f64 / comp_steps as f64;
            let s = target / r.sim.bx.l[0];
            r.sim.scale_box(s);
            r.sim.step(false);
            if k.is_multiple_of(1000) {
                r.sim.check_blowup("preparation stage (ii)", k, dia)?;
                let nu = n as f64 * std::f64::consts::PI * dia.powi(3) / 6.0 / r.sim.bx.volume();
                bar.set(k, || format!("nu = {nu:.4}"));
            }
            if hook(&r, wall(t0)) == Flow::Stop {
                return Ok(None);
            }
        }
        if (r.sim.bx.l[0] - l1).abs() > 0.0 {
            let s = l1 / r.sim.bx.l[0];
            r.sim.scale_box(s);
            r.sim.bx.l = [l1; 3];
        }
        bar.finish();
        // stage (iii) starts: relaxation with background damping
        r.sim.background = p.background_damping / sc.time;
        r.stage = 3;
        r.k = 0;
        r.ke = f64::INFINITY;
    }
    let bar = Progress::new(relax_steps, "stage (iii)", progress);
    while r.k < relax_steps {
        for _ in 0..50 {
            r.sim.step(false);
        }
        r.k += 50;
        let k = r.k;
        r.ke = r.sim.kinetic_energy() / n as f64 / sc.energy;
        if r.ke < p.ke_threshold {
            break;
        }
        if k.is_multiple_of(1000) {
            r.sim.check_blowup("preparation stage (iii)", k, dia)?;
            let ke = r.ke;
            bar.set(k, || format!("KE/N = {ke:.2e}"));
        }
        if hook(&r, wall(t0)) == Flow::Stop {
            return Ok(None);
        }
    }
    bar.finish();
    let mut sim = r.sim;
    sim.background = 0.0;
    let relax_time = r.k as f64 * dt / sc.time;
    // measure Z0, p0
    sim.rebuild();
    sim.compute_forces(true);
    let s = Observer::default().measure(&sim, 0.0, Region::whole(), &sc);
    let mut sp = specimen_from_sim(scene, &mut sim);
    sp.z0 = s.z;
    sp.p0 = s.p;
    sp.ke_final = r.ke;
    sp.stage_times = [
        gas_steps as f64 * dt / sc.time,
        comp_steps as f64 * dt / sc.time,
        relax_time,
    ];
    sp.wall_time_s = wall(t0);
    Ok(Some(sp))
}

/// How [`prepare_resumable`] ended without an error.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum PrepareStatus {
    /// The specimen is written. `resumed_from`: the preparation step this session resumed at.
    Complete {
        specimen: Specimen,
        resumed_from: Option<u64>,
    },
    /// Stopped by `CheckpointOptions::stop_after` after preparation step `step` of at most
    /// `steps`, with the checkpoint written.
    Stopped {
        step: u64,
        steps: u64,
        checkpoint: PathBuf,
    },
}

/// The checkpoint of `granshear prepare --out FILE`: `FILE.checkpoint.bin` beside it.
pub fn prepare_checkpoint_path(out: &Path) -> PathBuf {
    let mut name = out
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_else(|| "specimen.json".into());
    name.push(".checkpoint.bin");
    out.with_file_name(name)
}

/// [`prepare`] with checkpoints (`granshear prepare --out FILE`): writes
/// [`prepare_checkpoint_path`]`(out)` during stages (i)-(iii) as `ck` says (steps are counted
/// over the three stages; `stop_after` is a preparation step), continues from one found there,
/// and writes the specimen to `out` at the end (then deletes the checkpoint). The specimen is
/// the one of [`prepare`] with the same scene, seed and threads, bit for bit (its
/// `wall_time_s` aside). A checkpoint of another preparation is refused naming the field
/// (`preparation_hash`, `threads`, `engine_version`).
pub fn prepare_resumable(
    scene: &Scene,
    threads: usize,
    progress: bool,
    out: &Path,
    ck: &CheckpointOptions,
) -> Result<PrepareStatus, EngineError> {
    if threads == 0 || threads > 256 {
        return Err(EngineError::Input {
            field: "--threads".into(),
            value: threads.to_string(),
            allowed: "1 ..= 256".into(),
        });
    }
    ck.validate()?;
    let path = prepare_checkpoint_path(out);
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        checkpoint::remove_stale_temps(dir);
    }
    let existing: Option<PrepareFileCheckpoint> = checkpoint::load(
        &path,
        ck.resume,
        "the checkpoint of an interrupted `granshear prepare --out FILE`",
    )?;
    let (start, wall_before, resumes, resumed_from) = match existing {
        Some(c) => {
            c.check(&path, scene, threads)?;
            let at = prep_steps_done(scene, c.prep.stage, c.prep.k);
            (
                Some(PrepRun::restore(&c.prep)?),
                c.prep.wall_s,
                c.resumes + 1,
                Some(at),
            )
        }
        None => (None, 0.0, 0, None),
    };
    let mut last = Instant::now();
    let mut failure: Option<String> = None;
    let mut stopped_at = None;
    let mut hook = |pr: &PrepRun, wall: f64| -> Flow {
        let g = prep_steps_done(scene, pr.stage, pr.k);
        let stop = ck.stop_after == Some(g);
        if stop || ck.due(g, last) {
            let w0 = Instant::now();
            let c = PrepareFileCheckpoint {
                engine_version: env!("CARGO_PKG_VERSION").into(),
                git_commit: granshear_series::build::build().git_commit,
                scene_name: scene.name.clone(),
                preparation_hash: scene.preparation_hash(),
                threads,
                resumes,
                written_unix_s: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|t| t.as_secs())
                    .unwrap_or(0),
                prep: pr.snapshot(wall),
            };
            if let Err(e) = checkpoint::write(&path, &c) {
                eprintln!("warning: checkpoint at preparation step {g} not written: {e}");
                failure = Some(format!(
                    "checkpoint at preparation step {g} not written: {e}"
                ));
            }
            last = crate::schedule::next_interval_from(w0);
        }
        if stop {
            stopped_at = Some(g);
            Flow::Stop
        } else {
            Flow::Go
        }
    };
    match prepare_loop(scene, threads, progress, start, wall_before, &mut hook)? {
        Some(sp) => {
            sp.write(out)?;
            if path.exists() {
                let _ = std::fs::remove_file(&path);
            }
            Ok(PrepareStatus::Complete {
                specimen: sp,
                resumed_from,
            })
        }
        None => {
            if let Some(f) = failure {
                return Err(EngineError::Other(f));
            }
            Ok(PrepareStatus::Stopped {
                step: stopped_at.unwrap_or(0),
                steps: prep_steps_total(scene),
                checkpoint: path,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random sequential addition places every sphere, none overlapping another or its
    /// periodic images, at the stage's volume fraction (N = 400, nu = 0.25, where about half
    /// of the late tries are rejected), inside the box.
    #[test]
    fn random_sequential_addition_places_no_overlapping_spheres() {
        let (n, dia) = (400, 1.3);
        let l = dia * (n as f64 * std::f64::consts::PI / (6.0 * RSA_NU)).cbrt();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let pos = rsa(n, dia, l, &mut rng).unwrap();
        assert_eq!(pos.len(), n);
        let bx = SimBox::cubic(l);
        let mut closest = f64::INFINITY;
        for (i, p) in pos.iter().enumerate() {
            assert!(p.iter().all(|&x| (0.0..l).contains(&x)), "{i}: {p:?}");
            for q in &pos[..i] {
                let (d, _) = bx.min_image(*p, *q);
                closest = closest.min((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt());
            }
        }
        assert!(closest >= dia, "closest centres {closest} < d = {dia}");
    }

    /// A coordinate just below the box edge whose quotient by the cell edge rounds up to the
    /// cell count (as `rng.gen::<f64>() * l` can give: here l - ulp) is in the last cell.
    #[test]
    fn a_point_within_rounding_of_the_upper_face_is_in_the_last_cell() {
        let l = 21.289824318069073;
        let nc = 21;
        let w = l / nc as f64;
        let x = f64::from_bits(l.to_bits() - 1);
        assert_eq!((x / w) as usize, nc, "the case rounds up to nc");
        assert_eq!(rsa_cell([x; 3], w, nc), [nc - 1; 3]);
        assert_eq!(rsa_cell([0.0, 0.5 * w, 1.5 * w], w, nc), [0, 0, 1]);
    }

    /// The preparation's stage lengths are given in t*, so in steps they do not depend on the
    /// unit system: the same scene in units of d = 4, rho_p = 2, k_n = 2 (time unit 8)
    /// takes as many steps per stage, ceil(time / (dt / t*)) each.
    #[test]
    fn stage_steps_do_not_depend_on_the_units() {
        let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../decks/small/small_packing_nu060_r1e-3.toml");
        let unit = Scene::load(&p).unwrap();
        let mut scaled = unit.clone();
        scaled.particles.diameter = 4.0;
        scaled.particles.density = 2.0;
        scaled.contact.kn = 2.0;
        assert_eq!(scaled.scales().time, 8.0);
        let dt = unit.derived().dt / unit.scales().time;
        let pr = &unit.preparation;
        let want =
            [pr.gas_time, pr.compression_time, pr.max_relax_time].map(|t| (t / dt).ceil() as u64);
        assert_eq!(stage_steps(&unit), want);
        assert_eq!(stage_steps(&scaled), want);
    }
}
