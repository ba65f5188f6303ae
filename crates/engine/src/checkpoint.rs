//! Checkpoints of a long run: everything the step loop needs to continue bit for bit, in one
//! file written atomically (`DIR/checkpoint.bin`), and the checks that refuse a checkpoint that
//! does not belong to the run being resumed. [`crate::run`](mod@crate::run) decides when to write one and how to
//! resume from it; this module owns the format.
//!
//! File layout (all of it covered by the checksum except the header itself):
//! * bytes 0..8: the magic `GSHCKPT\n`;
//! * bytes 8..12: [`CHECKPOINT_FORMAT`], little-endian u32;
//! * bytes 12..76: SHA-256 of the payload, 64 lowercase hex digits;
//! * bytes 76..: the payload, [`RunCheckpoint`] in CBOR (serde, `ciborium`): every f64 is stored
//!   exactly (CBOR floats are IEEE binary; NaN stays NaN), unlike decimal text.
//!
//! What is stored (see [`SimSnapshot`]): positions, velocities, spins, the forces and torques of
//! the last evaluation (f(t) of the next half kick: evaluating them again would advance the
//! tangential springs a second time), masses, radii and inverse inertia, wall/mobile roles, the
//! box with the unwrapped Lees-Edwards offset and shear velocity, the neighbour list verbatim
//! (pair order, image indices, contact flags and tangential springs, and the positions, offset,
//! box and diameter at the last build that decide the next rebuild), the kernel choice, the
//! contact law, the step counter and the momentum bookkeeping. The list is not rebuilt on resume:
//! a rebuild wraps positions and moves the build reference, which changes when the next rebuild
//! happens and so the last bits of everything after it. Nothing in the shear stage draws random
//! numbers, so there is no generator state. Beside the simulation: the samples so far, the dump
//! frames so far, the prepared specimen, and the identity of the run (engine version, scene hash,
//! threads, dump interval, reused specimen file and its SHA-256) that [`RunCheckpoint::check`]
//! compares with the run being resumed. A checkpoint taken during the run's own preparation
//! ([`Stage::Prepare`], no specimen yet) holds the simulation, the stage (i)-(iii), the steps
//! done in it, the box edge at the start of the compression and the last kinetic energy;
//! `granshear prepare --out FILE` writes the same in a [`PrepareFileCheckpoint`] to
//! `FILE.checkpoint.bin`, identified by `Scene::preparation_hash` (a scene that differs only in
//! its shear resumes the same preparation). The preparation draws random numbers only while the
//! random gas is made, before the first checkpoint, so no generator state is stored either.
//!
//! All quantities are in the scene's units, as in the simulation (shipped scenes: d = rho_p =
//! k_n = 1); nothing here is rescaled.

use crate::boundary::SimBox;
use crate::contact::{ContactLaw, NormalModel, TangentialLaw};
use crate::error::EngineError;
use crate::force::KernelSpec;
use crate::neighbor::{Filtering, NeighborList, Pair, Spring};
use crate::sim::Sim;
use crate::state::{State, Wrench};
use crate::vec3::V3;
use granshear_scene::Scene;
use granshear_series::{atomic_write, sha256_hex, Sample, Specimen};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Name of the checkpoint inside a run directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";
/// Version of the layout above and of [`RunCheckpoint`]; a file of another version is refused.
pub const CHECKPOINT_FORMAT: u32 = 1;
const MAGIC: &[u8; 8] = b"GSHCKPT\n";
const HEADER: usize = 8 + 4 + 64;

/// One neighbour pair as stored (mirror of [`Pair`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairRecord {
    pub i: u32,
    pub j: u32,
    pub img: [i8; 3],
    pub touch: bool,
    /// Tangential spring delta_t (scene length units).
    pub shear: V3,
}

/// The contact law as stored (mirror of [`ContactLaw`]), scene units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LawRecord {
    pub kn: f64,
    pub gamma_n: f64,
    pub kt: f64,
    pub gamma_t: f64,
    /// Friction coefficient of the stage (dimensionless).
    pub mu: f64,
    pub cap_total: bool,
    pub spring_only: bool,
    pub project: bool,
    /// The Hertzian normal force instead of the linear one (absent in older checkpoints).
    #[serde(default)]
    pub hertz: bool,
    /// The deliberate fault [`ContactLaw::torque_j_sign`] (stored only when set).
    #[serde(default, skip_serializing_if = "is_false")]
    pub torque_j_sign: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// The outer level of a two-level neighbour list: its pairs (no history: the inner list in
/// [`SimSnapshot::pairs`] holds it) and the references of the last filtering.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OuterRecord {
    pub inner_skin: f64,
    pub pairs: Vec<(u32, u32, [i8; 3])>,
    pub filtering: Filtering,
    pub refines: u64,
}

/// Everything of a [`Sim`] that its next step reads, in scene units. Scratch space (cell lists,
/// per-thread force buffers, per-pair observation records) is not stored: it is overwritten
/// before it is read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimSnapshot {
    pub pos: Vec<V3>,
    pub vel: Vec<V3>,
    pub omega: Vec<V3>,
    pub force: Vec<V3>,
    pub torque: Vec<V3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    pub inv_inertia: Vec<f64>,
    pub mobile: Vec<bool>,
    /// Particle id of each slot (`State::id`: the engine may reorder slots spatially); empty in
    /// checkpoints written before reordering existed, read as the identity.
    #[serde(default)]
    pub id: Vec<u32>,
    pub box_l: V3,
    /// Lees-Edwards offset, unwrapped since the last rebuild (length).
    pub box_offset: f64,
    /// Lees-Edwards image velocity rate * L_z (length / time).
    pub box_shear_vel: f64,
    pub periodic_z: bool,
    pub pairs: Vec<PairRecord>,
    pub pos_at_build: Vec<V3>,
    pub offset_at_build: f64,
    pub l_at_build: V3,
    pub dmax_at_build: f64,
    pub cutoff: f64,
    pub skin: f64,
    pub builds: u64,
    /// The outer list when the list has two levels (absent: one level, as files before it).
    #[serde(default)]
    pub outer: Option<OuterRecord>,
    pub fric: bool,
    pub damp: bool,
    pub le: bool,
    pub law: LawRecord,
    /// Time step (scene time units).
    pub dt: f64,
    /// Background damping b (1 / time).
    pub background: f64,
    pub le_vel_shift: bool,
    /// The deliberate fault [`Sim::le_offset_late`] (stored only when set).
    #[serde(default, skip_serializing_if = "is_false")]
    pub le_offset_late: bool,
    pub step: u64,
    pub momentum_jump: f64,
    pub threads: usize,
    /// The last step's second half kick is still to be done (`Sim::step_deferred`).
    #[serde(default)]
    pub kick_pending: bool,
}

impl SimSnapshot {
    /// Copy the state of `sim` (read only: the simulation is not touched).
    pub fn capture(sim: &Sim) -> SimSnapshot {
        let st = &sim.st;
        let nl = &sim.nl;
        let t = &sim.law.tangential;
        SimSnapshot {
            pos: st.pos.clone(),
            vel: st.vel.clone(),
            omega: st.omega.clone(),
            force: st
                .wrench
                .iter()
                .map(|w| [w.force[0], w.force[1], w.force[2]])
                .collect(),
            torque: st
                .wrench
                .iter()
                .map(|w| [w.torque[0], w.torque[1], w.torque[2]])
                .collect(),
            radius: st.radius.clone(),
            mass: st.mass.clone(),
            inv_mass: st.inv_mass.clone(),
            inv_inertia: st.inv_inertia.clone(),
            mobile: st.mobile.clone(),
            id: st.id.clone(),
            box_l: sim.bx.l,
            box_offset: sim.bx.offset,
            box_shear_vel: sim.bx.shear_vel,
            periodic_z: sim.bx.periodic_z,
            pairs: nl
                .with_springs()
                .map(|(p, s)| PairRecord {
                    i: p.i,
                    j: p.j,
                    img: p.img,
                    touch: p.touch,
                    shear: s.shear,
                })
                .collect(),
            pos_at_build: nl.pos_at_build.clone(),
            offset_at_build: nl.offset_at_build,
            l_at_build: nl.l_at_build,
            dmax_at_build: nl.dmax_at_build,
            cutoff: nl.cutoff,
            skin: nl.skin,
            builds: nl.builds,
            outer: nl.two_level().then(|| OuterRecord {
                inner_skin: nl.inner_skin,
                pairs: nl.outer.iter().map(|p| (p.i, p.j, p.img)).collect(),
                filtering: nl.filtering.clone(),
                refines: nl.refines,
            }),
            fric: sim.spec.fric,
            damp: sim.spec.damp,
            le: sim.spec.le,
            law: LawRecord {
                kn: sim.law.kn,
                gamma_n: sim.law.gamma_n,
                kt: t.kt,
                gamma_t: t.gamma_t,
                mu: t.mu,
                cap_total: t.cap_total,
                spring_only: t.spring_only,
                project: t.project,
                hertz: sim.law.normal == NormalModel::Hertz,
                torque_j_sign: sim.law.torque_j_sign,
            },
            dt: sim.dt,
            background: sim.background,
            le_vel_shift: sim.le_vel_shift,
            le_offset_late: sim.le_offset_late,
            step: sim.step,
            momentum_jump: sim.momentum_jump,
            threads: sim.threads(),
            kick_pending: sim.kick_pending(),
        }
    }

    /// Check that the arrays fit together and fit `n` particles (a file that passed the
    /// checksum but was written by a different program must not make the step loop index out
    /// of bounds).
    pub fn validate(&self, n: usize) -> Result<(), EngineError> {
        let lens = [
            ("positions", self.pos.len()),
            ("velocities", self.vel.len()),
            ("spins", self.omega.len()),
            ("forces", self.force.len()),
            ("torques", self.torque.len()),
            ("radii", self.radius.len()),
            ("masses", self.mass.len()),
            ("inverse masses", self.inv_mass.len()),
            ("inverse inertiae", self.inv_inertia.len()),
            ("roles", self.mobile.len()),
            ("positions at the last list build", self.pos_at_build.len()),
        ];
        for (what, len) in lens {
            if len != n {
                return Err(bad(
                    &format!("checkpoint {what}"),
                    &len.to_string(),
                    &format!("{n} (particles.count of the scene)"),
                ));
            }
        }
        if !self.id.is_empty() {
            let mut seen = vec![false; n];
            let ok = self.id.len() == n
                && self.id.iter().all(|&i| {
                    let fresh = (i as usize) < n && !seen[i as usize];
                    if fresh {
                        seen[i as usize] = true;
                    }
                    fresh
                });
            if !ok {
                return Err(bad(
                    "checkpoint particle ids",
                    &format!("{} ids, not a permutation", self.id.len()),
                    &format!("a permutation of 0..{n}"),
                ));
            }
        }
        check_pairs(
            "checkpoint neighbour pair",
            self.pairs.iter().map(|p| (p.i, p.j)),
            n,
        )?;
        if let Some(o) = &self.outer {
            if o.filtering.pos.len() != n && !o.filtering.pos.is_empty() {
                return Err(bad(
                    "checkpoint positions at the inner list's filtering",
                    &o.filtering.pos.len().to_string(),
                    &format!("{n} (one per particle) or none"),
                ));
            }
            check_pairs(
                "checkpoint outer neighbour pair",
                o.pairs.iter().map(|&(i, j, _)| (i, j)),
                n,
            )?;
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(bad(
                "checkpoint dt",
                &self.dt.to_string(),
                "a finite time step > 0",
            ));
        }
        Ok(())
    }

    /// The simulation exactly as it was captured (see [`Sim::from_parts`]).
    pub fn restore(&self) -> Result<Sim, EngineError> {
        self.validate(self.pos.len())?;
        let st = State {
            pos: self.pos.clone(),
            vel: self.vel.clone(),
            omega: self.omega.clone(),
            wrench: self
                .force
                .iter()
                .zip(&self.torque)
                .map(|(f, t)| Wrench {
                    force: [f[0], f[1], f[2], 0.0],
                    torque: [t[0], t[1], t[2], 0.0],
                })
                .collect(),
            radius: self.radius.clone(),
            mass: self.mass.clone(),
            inv_mass: self.inv_mass.clone(),
            inv_inertia: self.inv_inertia.clone(),
            mobile: self.mobile.clone(),
            id: if self.id.is_empty() {
                (0..self.pos.len() as u32).collect()
            } else {
                self.id.clone()
            },
        };
        let bx = SimBox {
            l: self.box_l,
            offset: self.box_offset,
            shear_vel: self.box_shear_vel,
            periodic_z: self.periodic_z,
        };
        let mut nl = NeighborList::new(self.skin);
        (nl.pairs, nl.springs) = self
            .pairs
            .iter()
            .map(|p| {
                let pair = Pair {
                    i: p.i,
                    j: p.j,
                    img: p.img,
                    touch: p.touch,
                };
                (pair, Spring::new(p.shear))
            })
            .unzip();
        nl.pos_at_build = self.pos_at_build.clone();
        nl.offset_at_build = self.offset_at_build;
        nl.l_at_build = self.l_at_build;
        nl.dmax_at_build = self.dmax_at_build;
        nl.cutoff = self.cutoff;
        nl.builds = self.builds;
        if let Some(o) = &self.outer {
            nl.set_inner_skin(o.inner_skin);
            nl.outer = o
                .pairs
                .iter()
                .map(|&(i, j, img)| Pair::fresh(i, j, img))
                .collect();
            nl.filtering = o.filtering.clone();
            nl.refines = o.refines;
            if !nl.two_level() {
                return Err(bad(
                    "checkpoint inner skin",
                    &o.inner_skin.to_string(),
                    &format!("(0, {}) (below the skin)", self.skin),
                ));
            }
            nl.relink().map_err(|(i, j)| {
                bad(
                    "checkpoint inner neighbour pair",
                    &format!("({i}, {j})"),
                    "a pair of the outer list",
                )
            })?;
        }
        let l = self.law;
        let law = ContactLaw {
            kn: l.kn,
            gamma_n: l.gamma_n,
            normal: if l.hertz {
                NormalModel::Hertz
            } else {
                NormalModel::Linear
            },
            tangential: TangentialLaw {
                kt: l.kt,
                gamma_t: l.gamma_t,
                mu: l.mu,
                cap_total: l.cap_total,
                spring_only: l.spring_only,
                project: l.project,
            },
            torque_j_sign: l.torque_j_sign,
        };
        let spec = KernelSpec {
            fric: self.fric,
            damp: self.damp,
            le: self.le,
        };
        let mut sim = Sim::from_parts(
            st,
            bx,
            nl,
            law,
            spec,
            self.dt,
            self.background,
            self.le_vel_shift,
            self.step,
            self.momentum_jump,
            self.threads,
        )?;
        sim.set_kick_pending(self.kick_pending);
        sim.le_offset_late = self.le_offset_late;
        Ok(sim)
    }
}

/// Whether a step loop goes on after a step (what a checkpoint hook answers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Go,
    Stop,
}

/// The preparation (stages (i)-(iii) of [`crate::prepare`](mod@crate::prepare)) between two steps, after the random
/// gas was made (an interruption while the gas is made is not checkpointed: making it again is
/// deterministic and takes a small part of the preparation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrepareCheckpoint {
    pub sim: SimSnapshot,
    /// 1: free frictionless gas, 2: compression, 3: damped relaxation.
    pub stage: u8,
    /// Steps done in that stage.
    pub k: u64,
    /// Box edge when the compression started (length; NaN before stage 2).
    pub l0: f64,
    /// Kinetic energy per particle at the last check of stage 3, in k_n d^2 (dimensionless).
    pub ke: f64,
    /// Wall seconds of the preparation so far (summed over sessions).
    pub wall_s: f64,
}

/// A checkpoint of `granshear prepare --out FILE` (written to `FILE.checkpoint.bin`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrepareFileCheckpoint {
    pub engine_version: String,
    pub git_commit: String,
    pub scene_name: String,
    /// `Scene::preparation_hash`: what determines the specimen.
    pub preparation_hash: String,
    pub threads: usize,
    pub resumes: u32,
    pub written_unix_s: u64,
    pub prep: PrepareCheckpoint,
}

impl PrepareFileCheckpoint {
    /// Refuse a checkpoint of another preparation, naming the field that differs.
    pub fn check(&self, path: &Path, scene: &Scene, threads: usize) -> Result<(), EngineError> {
        let at = path.display();
        check_engine_version(path, &self.engine_version)?;
        if self.preparation_hash != scene.preparation_hash() {
            return Err(bad(
                &format!("checkpoint {at} preparation_hash"),
                &format!("{} (scene `{}`)", self.preparation_hash, self.scene_name),
                &format!(
                    "{} (scene `{}` being prepared: its particles, contact, integration, preparation or seed differ; {FRESH})",
                    scene.preparation_hash(),
                    scene.name
                ),
            ));
        }
        if self.threads != threads || self.prep.sim.threads != threads {
            return Err(threads_differ(path, self.threads, threads));
        }
        if !(1..=3).contains(&self.prep.stage) {
            return Err(bad(
                &format!("checkpoint {at} preparation stage"),
                &self.prep.stage.to_string(),
                "1, 2 or 3",
            ));
        }
        self.prep.sim.validate(scene.particles.count)
    }
}

/// Where the specimen of a run came from when it was not prepared by the run itself.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SpecimenSource {
    /// The `--specimen` path as given.
    pub path: String,
    /// SHA-256 of the file's bytes when the run started.
    pub sha256: String,
}

/// The shear stage between two steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShearCheckpoint {
    pub sim: SimSnapshot,
    /// Shear steps done (the next step is `done + 1`).
    pub done: u64,
    /// Samples so far (the series up to step `done`).
    pub samples: Vec<Sample>,
    /// Dump frames so far (LAMMPS text), when the run dumps.
    pub dump: Option<String>,
}

/// Which loop the checkpoint interrupts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Stage {
    /// The run's own preparation (no `--specimen`).
    Prepare(PrepareCheckpoint),
    Shear(ShearCheckpoint),
}

/// A checkpoint of `granshear run`: identity of the run, its prepared specimen, its clocks, and
/// the interrupted stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunCheckpoint {
    /// `CARGO_PKG_VERSION` of the engine that wrote it.
    pub engine_version: String,
    /// Git commit of the checkout at the time (information only).
    pub git_commit: String,
    pub scene_name: String,
    /// `Scene::hash` of the scene being run.
    pub scene_hash: String,
    /// Worker threads (the pair sums, and so the bits, depend on it).
    pub threads: usize,
    /// Dump interval in steps, None when the run writes no dump.
    pub dump_every: Option<u64>,
    pub specimen_source: Option<SpecimenSource>,
    /// The prepared (or reused) specimen the shear started from (None while preparing).
    pub specimen: Option<Specimen>,
    /// Wall seconds of the preparation (for the run.json note).
    pub prep_time_s: f64,
    /// Wall and CPU seconds of the run so far, summed over its sessions up to this checkpoint.
    pub wall_s: f64,
    pub shear_wall_s: f64,
    pub shear_cpu_s: Option<f64>,
    /// How many times the run was resumed before this checkpoint was written.
    pub resumes: u32,
    /// Unix time (s) when it was written.
    pub written_unix_s: u64,
    pub stage: Stage,
}

/// What every refusal of a checkpoint tells the user to do instead.
const FRESH: &str = "pass --fresh to discard the checkpoint and start over";

/// Refuse a checkpoint written by another engine version.
fn check_engine_version(path: &Path, saved: &str) -> Result<(), EngineError> {
    if saved == env!("CARGO_PKG_VERSION") {
        return Ok(());
    }
    Err(bad(
        &format!("checkpoint {} engine_version", path.display()),
        saved,
        &format!(
            "{} (the engine resuming it; {FRESH})",
            env!("CARGO_PKG_VERSION")
        ),
    ))
}

/// The refusal of a checkpoint written with `saved` threads when this run has `threads`.
fn threads_differ(path: &Path, saved: usize, threads: usize) -> EngineError {
    bad(
        &format!("checkpoint {} threads", path.display()),
        &saved.to_string(),
        &format!(
            "{threads} (--threads of this run; the pair sums and so the bits depend on it: pass --threads {saved} or {FRESH})"
        ),
    )
}

/// The checkpoint at `path` as `resume` says: deleted (Fresh), read when it exists (Auto), or
/// read and required (Require: its absence is an error whose allowed value is `what`).
pub fn load<T: serde::de::DeserializeOwned>(
    path: &Path,
    resume: crate::schedule::Resume,
    what: &str,
) -> Result<Option<T>, EngineError> {
    use crate::schedule::Resume;
    if resume == Resume::Fresh {
        if path.exists() {
            std::fs::remove_file(path).map_err(|e| {
                EngineError::Other(format!("cannot discard {}: {e}", path.display()))
            })?;
        }
        return Ok(None);
    }
    if path.exists() {
        return read(path).map(Some);
    }
    if resume == Resume::Require {
        return Err(EngineError::Input {
            field: "--resume".into(),
            value: format!("{} (no such file)", path.display()),
            allowed: what.into(),
        });
    }
    Ok(None)
}

/// Every pair (i, j) of `pairs` has i < j < n, or the error names the first that does not.
fn check_pairs(
    field: &str,
    mut pairs: impl Iterator<Item = (u32, u32)>,
    n: usize,
) -> Result<(), EngineError> {
    match pairs.find(|&(i, j)| i as usize >= n || j as usize >= n || i >= j) {
        Some((i, j)) => Err(bad(field, &format!("({i}, {j})"), &format!("i < j < {n}"))),
        None => Ok(()),
    }
}

fn bad(field: &str, value: &str, allowed: &str) -> EngineError {
    EngineError::Input {
        field: field.into(),
        value: value.into(),
        allowed: allowed.into(),
    }
}

impl RunCheckpoint {
    /// Refuse a checkpoint that does not belong to this run; the error names the field that
    /// differs, the checkpoint's value and this run's, and how to start over.
    pub fn check(
        &self,
        path: &Path,
        scene: &Scene,
        threads: usize,
        dump_every: Option<u64>,
        specimen: Option<&SpecimenSource>,
    ) -> Result<(), EngineError> {
        let at = path.display();
        check_engine_version(path, &self.engine_version)?;
        if self.scene_hash != scene.hash() {
            return Err(bad(
                &format!("checkpoint {at} scene_hash"),
                &format!("{} (scene `{}`)", self.scene_hash, self.scene_name),
                &format!(
                    "{} (scene `{}` being run: the scene file changed or is another one; {FRESH})",
                    scene.hash(),
                    scene.name
                ),
            ));
        }
        if self.threads != threads {
            return Err(threads_differ(path, self.threads, threads));
        }
        if self.dump_every != dump_every {
            let show = |d: Option<u64>| match d {
                Some(k) => format!("a dump every {k} steps"),
                None => "no dump".to_string(),
            };
            return Err(bad(
                &format!("checkpoint {at} dump"),
                &show(self.dump_every),
                &format!(
                    "{} (this run's --dump / output.dump_interval; {FRESH})",
                    show(dump_every)
                ),
            ));
        }
        let same = match (&self.specimen_source, specimen) {
            (None, None) => true,
            // the same bytes, wherever the file is now
            (Some(a), Some(b)) => a.sha256 == b.sha256,
            _ => false,
        };
        if !same {
            let show = |s: Option<&SpecimenSource>| match s {
                Some(s) => format!(
                    "--specimen {} (sha256 {})",
                    s.path,
                    s.sha256.chars().take(16).collect::<String>()
                ),
                None => "prepared by the run (no --specimen)".to_string(),
            };
            return Err(bad(
                &format!("checkpoint {at} specimen"),
                &show(self.specimen_source.as_ref()),
                &format!("{} (this run; {FRESH})", show(specimen)),
            ));
        }
        let n = scene.particles.count;
        match &self.stage {
            Stage::Prepare(p) => {
                p.sim.validate(n)?;
                if !(1..=3).contains(&p.stage) || p.sim.threads != threads {
                    return Err(bad(
                        &format!("checkpoint {at} preparation stage"),
                        &format!("{} on {} threads", p.stage, p.sim.threads),
                        &format!("stage 1, 2 or 3 on {threads} threads"),
                    ));
                }
            }
            Stage::Shear(s) => {
                if self.specimen.is_none() {
                    return Err(bad(
                        &format!("checkpoint {at} specimen"),
                        "missing",
                        "the specimen of the shear stage (the file is not a checkpoint of this engine)",
                    ));
                }
                s.sim.validate(n)?;
                if s.sim.threads != threads {
                    return Err(bad(
                        &format!("checkpoint {at} simulation threads"),
                        &s.sim.threads.to_string(),
                        &threads.to_string(),
                    ));
                }
                let steps = scene.derived().shear_steps;
                if s.done > steps {
                    return Err(bad(
                        &format!("checkpoint {at} shear steps done"),
                        &s.done.to_string(),
                        &format!("<= {steps} (the scene's shear steps)"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The file's bytes: header, checksum, CBOR payload.
pub fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, EngineError> {
    let mut payload = Vec::new();
    ciborium::into_writer(value, &mut payload)
        .map_err(|e| EngineError::Other(format!("cannot encode a checkpoint: {e}")))?;
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&CHECKPOINT_FORMAT.to_le_bytes());
    out.extend_from_slice(sha256_hex(&payload).as_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Parse bytes written by [`encode`]; `path` only names the file in errors.
pub fn decode<T: serde::de::DeserializeOwned>(path: &Path, bytes: &[u8]) -> Result<T, EngineError> {
    let field = format!("checkpoint {}", path.display());
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(bad(
            &field,
            &format!("{} bytes without the GSHCKPT header", bytes.len()),
            "a checkpoint written by `granshear run` (delete it or pass --fresh)",
        ));
    }
    let mut v = [0u8; 4];
    v.copy_from_slice(&bytes[8..12]);
    let version = u32::from_le_bytes(v);
    if version != CHECKPOINT_FORMAT {
        return Err(bad(
            &format!("{field} format"),
            &version.to_string(),
            &format!(
                "{CHECKPOINT_FORMAT} (this engine's checkpoint format; pass --fresh to start over)"
            ),
        ));
    }
    let stored = String::from_utf8_lossy(&bytes[12..HEADER]).into_owned();
    let payload = &bytes[HEADER..];
    let actual = sha256_hex(payload);
    if stored != actual {
        return Err(bad(
            &format!("{field} checksum"),
            &format!("sha256 {actual} of the payload"),
            &format!("{stored} as recorded in the header (the file is corrupt; pass --fresh to start over)"),
        ));
    }
    ciborium::from_reader(payload).map_err(|e| {
        bad(
            &format!("{field} payload"),
            &e.to_string(),
            "a checkpoint of this engine's format (pass --fresh to start over)",
        )
    })
}

/// Write a checkpoint atomically (temporary file in the same directory, fsync, rename): a kill
/// at any moment leaves the previous checkpoint or the new one, never a torn file.
pub fn write<T: Serialize>(path: &Path, value: &T) -> Result<usize, EngineError> {
    let bytes = encode(value)?;
    atomic_write(path, &bytes)?;
    Ok(bytes.len())
}

/// Read and verify a checkpoint file.
pub fn read<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, EngineError> {
    let bytes = std::fs::read(path).map_err(|e| {
        bad(
            &format!("checkpoint {}", path.display()),
            &format!("unreadable ({e})"),
            "a readable file",
        )
    })?;
    decode(path, &bytes)
}

/// Remove temporary files that `atomic_write` left in `dir` when a process was killed between
/// creating and renaming them (`.NAME.PID.tmp` whose PID no longer runs). Files of live
/// processes, and anything else, are left alone.
pub fn remove_stale_temps(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix('.').and_then(|r| r.strip_suffix(".tmp")) else {
            continue;
        };
        let Some((_, pid)) = rest.rsplit_once('.') else {
            continue;
        };
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        let alive = pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists();
        if !alive {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_and_corruption_is_refused() {
        let values = vec![0.1f64, -0.0, f64::MIN_POSITIVE, 1e-310, 1.0 / 3.0, f64::MAX];
        let bytes = encode(&values).unwrap();
        let back: Vec<f64> = decode(Path::new("x"), &bytes).unwrap();
        for (a, b) in values.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        let nan: Vec<f64> = decode(Path::new("x"), &encode(&vec![f64::NAN]).unwrap()).unwrap();
        assert!(nan[0].is_nan());
        let mut torn = bytes.clone();
        torn.truncate(bytes.len() - 3);
        let e = decode::<Vec<f64>>(Path::new("ck"), &torn)
            .unwrap_err()
            .to_string();
        assert!(e.contains("checkpoint ck checksum"), "{e}");
        let mut flipped = bytes.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        assert!(decode::<Vec<f64>>(Path::new("ck"), &flipped).is_err());
        let e = decode::<Vec<f64>>(Path::new("ck"), b"hello")
            .unwrap_err()
            .to_string();
        assert!(e.contains("GSHCKPT"), "{e}");
        let mut old = bytes;
        old[8] = 99;
        let e = decode::<Vec<f64>>(Path::new("ck"), &old)
            .unwrap_err()
            .to_string();
        assert!(e.contains("format = 99"), "{e}");
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let d = tempfile::tempdir().unwrap();
        // pid 4194304 is above the Linux pid limit: never alive
        let dead = d.path().join(".checkpoint.bin.4194304.tmp");
        let live = d
            .path()
            .join(format!(".series.csv.{}.tmp", std::process::id()));
        let other = d.path().join("series.csv");
        for f in [&dead, &live, &other] {
            std::fs::write(f, b"x").unwrap();
        }
        remove_stale_temps(d.path());
        assert!(!dead.exists());
        assert!(live.exists() && other.exists());
    }
}
