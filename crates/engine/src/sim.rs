//! The simulation object: particle [`State`], [`SimBox`], [`NeighborList`], [`ContactLaw`] and
//! the kernel choice, advanced one velocity-Verlet step at a time. Preparation and the shear
//! driver (`prepare.rs`, `run.rs`) drive it; nothing here knows about stages or output.
//! The step allocates nothing (buffers are sized at rebuilds) except at a spatial reorder.
//!
//! Spatial reorder (issue #6): with `sort_every` = K > 0 and at least `sort_min_n` particles,
//! a step that has to rebuild the neighbour list first reorders the particle slots into Morton
//! order of a cell grid (cells of edge about the list cutoff) whenever `nl.builds % K == 1`
//! (the first rebuild a step triggers after [`Sim::new`], then every K-th). Neighbours then sit
//! near each other in memory, so the pair loop's j-side loads and stores hit the cache at large
//! N. Every per-particle array is permuted and `st.id` follows ([`State::permute`]); the
//! neighbour pairs (contact history) are renumbered with the same permutation, a pair whose
//! order flips being stored as (j, i) with image and spring negated. The decision depends only
//! on saved state (`nl.builds`, positions), so a given thread count gives the same bits and a
//! checkpointed run resumes to the same bits. Sums over particles and pairs are taken in slot
//! order, so a reordered run differs from an unordered one in the last bits only.

use crate::boundary::SimBox;
use crate::contact::ContactLaw;
use crate::error::EngineError;
use crate::force::{run_kernel, Inputs, KernelSpec, PairObs};
use crate::integrate;
use crate::neighbor::{NeighborList, Pair};
use crate::state::State;
use crate::vec3::{norm2, V3};

pub struct Sim {
    pub st: State,
    pub bx: SimBox,
    pub nl: NeighborList,
    pub law: ContactLaw,
    pub spec: KernelSpec,
    /// Time step (scene units).
    pub dt: f64,
    /// Background damping b (1/time), 0 outside preparation stage (iii).
    pub background: f64,
    /// Apply the Lees-Edwards velocity shift in pair velocities (false only under the fault).
    pub le_vel_shift: bool,
    /// Steps taken since construction.
    pub step: u64,
    /// Per-pair forces of the last observation step (parallel to `nl.pairs`).
    pub obs: Vec<PairObs>,
    /// Sum over wraps of the x-velocity jumps times mass (momentum injected by the Lees-Edwards
    /// remap): lab-frame momentum minus this is conserved.
    pub momentum_jump: f64,
    /// Reorder the slots spatially every this many list builds (0 = never); see the module docs.
    /// Like `sort_min_n`, a setting not saved in checkpoints: a restored run uses the defaults.
    pub sort_every: u64,
    /// Reorder only with at least this many particles (below, the state fits in cache).
    pub sort_min_n: usize,
    threads: usize,
    pool: Option<crate::team::Team>,
    bufs: Vec<(Vec<V3>, Vec<V3>)>,
}

/// Default of [`Sim::sort_every`]: reorder every 10th neighbour-list build.
pub const SORT_EVERY: u64 = 10;
/// Default of [`Sim::sort_min_n`].
pub const SORT_MIN_N: usize = 1024;

/// Spread the low 21 bits of `v` to every third bit (Morton interleave).
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

impl Sim {
    /// Build a simulation; forces are evaluated once so the first step has f(t).
    pub fn new(
        st: State,
        bx: SimBox,
        law: ContactLaw,
        dt: f64,
        skin: f64,
        threads: usize,
        damp: bool,
    ) -> Result<Sim, EngineError> {
        let threads = threads.max(1);
        let pool = force_team(threads)?;
        let spec = KernelSpec {
            fric: law.tangential.mu > 0.0,
            damp,
            le: false,
        };
        let mut sim = Sim {
            st,
            bx,
            nl: NeighborList::new(skin),
            law,
            spec,
            dt,
            background: 0.0,
            le_vel_shift: true,
            step: 0,
            obs: Vec::new(),
            momentum_jump: 0.0,
            sort_every: SORT_EVERY,
            sort_min_n: SORT_MIN_N,
            threads,
            pool,
            bufs: Vec::new(),
        };
        sim.rebuild();
        sim.compute_forces(false);
        Ok(sim)
    }

    /// Rebuild a simulation from saved parts exactly as they were (a checkpoint, see
    /// [`crate::checkpoint`]): unlike [`Sim::new`] nothing is wrapped, rebuilt or evaluated, so
    /// the next [`Sim::step`] does what the saved simulation's next step would have done, bit
    /// for bit (the stored forces are f(t) of the first half kick; the neighbour list, its
    /// build reference and the pair order are the saved ones). Only scratch space (thread
    /// pool, per-thread buffers, per-pair observation records) is made anew.
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        st: State,
        bx: SimBox,
        nl: NeighborList,
        law: ContactLaw,
        spec: KernelSpec,
        dt: f64,
        background: f64,
        le_vel_shift: bool,
        step: u64,
        momentum_jump: f64,
        threads: usize,
    ) -> Result<Sim, EngineError> {
        let threads = threads.max(1);
        let pool = force_team(threads)?;
        let n = st.len();
        let np = nl.pairs.len();
        let bufs = if threads > 1 {
            (0..threads)
                .map(|_| (vec![[0.0; 3]; n], vec![[0.0; 3]; n]))
                .collect()
        } else {
            Vec::new()
        };
        Ok(Sim {
            st,
            bx,
            nl,
            law,
            spec,
            dt,
            background,
            le_vel_shift,
            step,
            obs: vec![PairObs::default(); np],
            momentum_jump,
            sort_every: SORT_EVERY,
            sort_min_n: SORT_MIN_N,
            threads,
            pool,
            bufs,
        })
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Change the contact law (e.g. friction mu0 -> mu between stages); picks the kernel again.
    pub fn set_law(&mut self, law: ContactLaw) {
        self.spec.fric = law.tangential.mu > 0.0;
        self.law = law;
    }

    /// Switch on Lees-Edwards shear at `rate` (1/time): the image above moves at rate * L_z.
    pub fn set_shear_rate(&mut self, rate: f64) {
        self.bx.shear_vel = rate * self.bx.l[2];
        self.spec.le = self.bx.periodic_z && rate != 0.0;
    }

    /// Wrap every particle into the box (Lees-Edwards remap across z), reduce the offset modulo
    /// L_x, and rebuild the neighbour list keeping contact history.
    pub fn rebuild(&mut self) {
        let bx = self.bx;
        let mut jump = 0.0;
        for i in 0..self.st.len() {
            let dv = bx.wrap(&mut self.st.pos[i], &mut self.st.vel[i]);
            if dv != 0.0 {
                jump += self.st.mass[i] * dv;
            }
        }
        self.momentum_jump += jump;
        self.bx.offset = self.bx.offset.rem_euclid(self.bx.l[0]);
        self.nl.build(&self.st, &self.bx);
        let np = self.nl.pairs.len();
        if self.obs.len() < np {
            self.obs.resize(np, PairObs::default());
        }
        let n = self.st.len();
        if self.threads > 1 {
            self.bufs
                .resize_with(self.threads, || (Vec::new(), Vec::new()));
            for b in &mut self.bufs {
                b.0.resize(n, [0.0; 3]);
                b.1.resize(n, [0.0; 3]);
            }
        }
    }

    /// Is a spatial reorder due before the next (step-triggered) rebuild?
    fn sort_due(&self) -> bool {
        let k = self.sort_every;
        k > 0 && self.st.len() >= self.sort_min_n.max(2) && self.nl.builds % k == 1 % k
    }

    /// Reorder the particle slots into Morton order of a grid of cells of edge >= the list
    /// cutoff (ties keep the current slot order), renumbering the neighbour pairs alike. Call
    /// only right before [`Sim::rebuild`] (the list's build reference is then renewed).
    pub fn sort_spatially(&mut self) {
        let n = self.st.len();
        let rc = if self.nl.cutoff > 0.0 {
            self.nl.cutoff
        } else {
            2.0 * self.st.max_radius() + self.nl.skin
        };
        let l = self.bx.l;
        let mut nc = [1i64; 3];
        let mut w = [1.0f64; 3];
        for k in 0..3 {
            nc[k] = ((l[k] / rc).floor() as i64).clamp(1, 1 << 21);
            w[k] = l[k] / nc[k] as f64;
        }
        let mut keyed: Vec<(u64, u32)> = (0..n)
            .map(|s| {
                let p = self.st.pos[s];
                let mut key = 0u64;
                for k in 0..3 {
                    let c = if p[k].is_finite() {
                        ((p[k] / w[k]).floor() as i64).rem_euclid(nc[k])
                    } else {
                        0
                    };
                    key |= spread3(c as u64) << k;
                }
                (key, s as u32)
            })
            .collect();
        keyed.sort_unstable();
        let order: Vec<u32> = keyed.iter().map(|&(_, s)| s).collect();
        let mut inv = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            inv[old as usize] = new as u32;
        }
        self.st.permute(&order);
        for p in self.nl.pairs.iter_mut() {
            let (a, b) = (inv[p.i as usize], inv[p.j as usize]);
            if a < b {
                p.i = a;
                p.j = b;
            } else {
                p.i = b;
                p.j = a;
                p.img = [-p.img[0], -p.img[1], -p.img[2]];
                p.shear = [-p.shear[0], -p.shear[1], -p.shear[2]];
            }
        }
        self.nl.pairs.sort_unstable_by_key(|p| (p.i, p.j));
        self.nl.pos_at_build.clear();
    }

    /// Evaluate all pair forces (and background damping) at the current positions.
    pub fn compute_forces(&mut self, observe: bool) {
        self.evaluate(observe, false);
    }

    fn evaluate(&mut self, observe: bool, advance_history: bool) {
        let n = self.st.len();
        let inp = Inputs {
            law: &self.law,
            bx: self.bx,
            dt: self.dt,
            le_vel_shift: self.le_vel_shift,
            advance_history,
            pos: &self.st.pos,
            vel: &self.st.vel,
            omega: &self.st.omega,
            radius: &self.st.radius,
        };
        let spec = self.spec;
        let pairs = &mut self.nl.pairs[..];
        let np = pairs.len();
        let obs = &mut self.obs[..np];
        match &self.pool {
            None => {
                for f in self.st.force.iter_mut() {
                    *f = [0.0; 3];
                }
                for t in self.st.torque.iter_mut() {
                    *t = [0.0; 3];
                }
                run_kernel(
                    spec,
                    observe,
                    &inp,
                    pairs,
                    obs,
                    &mut self.st.force,
                    &mut self.st.torque,
                );
            }
            Some(team) => {
                // Member k of the team takes pairs [k chunk, (k + 1) chunk) and its own force
                // and torque buffers; the buffers are summed below in member order, so the bits
                // depend only on the thread count.
                let chunk = np.div_ceil(self.threads).max(1);
                let pp = SyncPtr(pairs.as_mut_ptr());
                let op = SyncPtr(obs.as_mut_ptr());
                let bp = SyncPtr(self.bufs.as_mut_ptr());
                let members = self.bufs.len().min(self.threads);
                team.run(&|k| {
                    if k >= members {
                        return;
                    }
                    let lo = (k * chunk).min(np);
                    let hi = ((k + 1) * chunk).min(np);
                    // SAFETY: the ranges [lo, hi) of different members are disjoint, buffer k
                    // is touched by member k only, and `run` returns after every member is done.
                    let (pc, oc, (fb, tb)) = unsafe {
                        (
                            std::slice::from_raw_parts_mut(pp.get().add(lo), hi - lo),
                            std::slice::from_raw_parts_mut(op.get().add(lo), hi - lo),
                            &mut *bp.get().add(k),
                        )
                    };
                    for f in fb.iter_mut() {
                        *f = [0.0; 3];
                    }
                    for t in tb.iter_mut() {
                        *t = [0.0; 3];
                    }
                    run_kernel(spec, observe, &inp, pc, oc, fb, tb);
                });
                let used = np.div_ceil(chunk).min(self.threads);
                let force = &mut self.st.force;
                let torque = &mut self.st.torque;
                for k in 0..n {
                    let mut f = [0.0; 3];
                    let mut t = [0.0; 3];
                    for b in &self.bufs[..used] {
                        for a in 0..3 {
                            f[a] += b.0[k][a];
                            t[a] += b.1[k][a];
                        }
                    }
                    force[k] = f;
                    torque[k] = t;
                }
            }
        }
        if self.background > 0.0 {
            integrate::background_damping(&mut self.st, self.background);
        }
    }

    /// One velocity-Verlet step; `observe` also stores per-pair forces for the observables.
    pub fn step(&mut self, observe: bool) {
        let spin = self.spec.fric;
        integrate::first_half(&mut self.st, self.dt, spin);
        if self.spec.le {
            self.bx.offset += self.bx.shear_vel * self.dt;
        }
        if self.nl.needs_rebuild(&self.st, &self.bx) {
            if self.sort_due() {
                self.sort_spatially();
            }
            self.rebuild();
        }
        self.evaluate(observe, true);
        integrate::second_half(&mut self.st, self.dt, spin);
        self.step += 1;
    }

    /// Affine isotropic rescale of box and positions by `s` (< 1 compresses); velocities are
    /// peculiar and left unchanged.
    pub fn scale_box(&mut self, s: f64) {
        for p in self.st.pos.iter_mut() {
            p[0] *= s;
            p[1] *= s;
            p[2] *= s;
        }
        for p in self.nl.pos_at_build.iter_mut() {
            p[0] *= s;
            p[1] *= s;
            p[2] *= s;
        }
        self.bx.l = [self.bx.l[0] * s, self.bx.l[1] * s, self.bx.l[2] * s];
        self.bx.offset *= s;
        self.nl.offset_at_build *= s;
    }

    /// Kinetic energy (translational + rotational) of mobile particles in the lab frame.
    pub fn kinetic_energy(&self) -> f64 {
        let st = &self.st;
        let mut e = 0.0;
        for i in 0..st.len() {
            if st.mobile[i] {
                e += 0.5 * st.mass[i] * norm2(st.vel[i])
                    + 0.5 / st.inv_inertia[i] * norm2(st.omega[i]);
            }
        }
        e
    }

    /// Elastic energy stored in all contacts and the largest overlap, from positions (cheap
    /// pass over the list, used by the blow-up check).
    pub fn elastic_energy_and_max_overlap(&self) -> (f64, f64) {
        let mut e = 0.0;
        let mut m = 0.0f64;
        for p in &self.nl.pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            let s = self.bx.image_shift(p.img);
            let d = [
                self.st.pos[i][0] - self.st.pos[j][0] - s[0],
                self.st.pos[i][1] - self.st.pos[j][1] - s[1],
                self.st.pos[i][2] - self.st.pos[j][2] - s[2],
            ];
            let ov = self.st.radius[i] + self.st.radius[j] - norm2(d).sqrt();
            if ov > 0.0 {
                e += self.law.energy(ov, p.shear);
                m = m.max(ov);
            }
        }
        (e, m)
    }

    /// Stop with a clear error if the state is not finite, an overlap exceeds 0.2 d, or the
    /// energy per particle exceeds what compresses one contact by 0.2 d (energy growth).
    pub fn check_blowup(&self, stage: &str, step: u64, d: f64) -> Result<(), EngineError> {
        let bad = self
            .st
            .pos
            .iter()
            .chain(&self.st.vel)
            .chain(&self.st.omega)
            .position(|v| !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite()));
        if let Some(k) = bad {
            return Err(EngineError::BlowUp {
                stage: stage.into(),
                step,
                cause: format!(
                    "non-finite position, velocity or spin of particle {}",
                    k % self.st.len()
                ),
            });
        }
        let (eel, mo) = self.elastic_energy_and_max_overlap();
        if mo > 0.2 * d {
            return Err(EngineError::BlowUp {
                stage: stage.into(),
                step,
                cause: format!(
                    "overlap {:.4} d exceeds 0.2 d (time step too large or particles too soft for this rate?)",
                    mo / d
                ),
            });
        }
        let n = self.st.len() as f64;
        let e_per = (eel + self.kinetic_energy()) / n;
        let limit = 0.5 * self.law.kn * (0.2 * d) * (0.2 * d);
        if e_per > limit || !e_per.is_finite() {
            return Err(EngineError::BlowUp {
                stage: stage.into(),
                step,
                cause: format!(
                    "energy per particle {e_per:.3e} exceeds {limit:.3e} (= k_n (0.2 d)^2 / 2): energy growth"
                ),
            });
        }
        Ok(())
    }

    /// Contacts with history, images relative to the current (wrapped) positions, numbered by
    /// particle id (`st.id`, not slot), i < j, sorted by (i, j). Call right after
    /// [`Sim::rebuild`] so images match wrapped positions.
    pub fn contact_history(&self) -> Vec<Pair> {
        let id = &self.st.id;
        let mut h: Vec<Pair> = self
            .nl
            .pairs
            .iter()
            .filter(|p| p.touch)
            .map(|p| {
                let (a, b) = (id[p.i as usize], id[p.j as usize]);
                if a < b {
                    Pair { i: a, j: b, ..*p }
                } else {
                    Pair {
                        i: b,
                        j: a,
                        img: [-p.img[0], -p.img[1], -p.img[2]],
                        shear: [-p.shear[0], -p.shear[1], -p.shear[2]],
                        ..*p
                    }
                }
            })
            .collect();
        h.sort_unstable_by_key(|p| (p.i, p.j));
        h
    }
}

/// The force team of a simulation on `threads` threads (none for one thread).
fn force_team(threads: usize) -> Result<Option<crate::team::Team>, EngineError> {
    if threads < 2 {
        return Ok(None);
    }
    crate::team::Team::new(threads)
        .map(Some)
        .map_err(|e| EngineError::Other(format!("cannot start {threads} threads: {e}")))
}

/// A raw pointer that may be shared with the force team (each member dereferences a disjoint
/// part; see `Sim::evaluate`).
struct SyncPtr<T>(*mut T);

// SAFETY: only used to hand disjoint sub-slices to the members of a `Team::run`, which does not
// return before they are done.
unsafe impl<T> Sync for SyncPtr<T> {}
unsafe impl<T> Send for SyncPtr<T> {}

impl<T> SyncPtr<T> {
    fn get(&self) -> *mut T {
        self.0
    }
}
