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
use crate::force::{run_kernel, uniform_radius, Inputs, KernelSpec, PairObs};
use crate::integrate::{self, Span};
use crate::neighbor::{NeighborList, Pair, Spring};
use crate::state::{State, Wrench};
use crate::vec3::{norm2, V3};
use std::sync::atomic::{AtomicU64, Ordering};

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
    /// Advance the Lees-Edwards offset after the step's force evaluation, so that it sees the
    /// previous step's offset (true only under the fault).
    pub le_offset_late: bool,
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
    /// Wrench buffers of team parts 0..threads - 1 (the last part accumulates into the
    /// state), zeroed where needed by the part that accumulates into them.
    bufs: Vec<Vec<Wrench>>,
    /// How the force team splits particles and pairs for the current list.
    plan: TeamPlan,
    /// Scratch: the buffers' data pointers for the current job (no allocation per step).
    buf_ptrs: Vec<SyncPtr<Wrench>>,
    /// The last step's second half kick is deferred to the next step's first half
    /// ([`Sim::step_deferred`]): velocities and spins are then half a kick behind.
    kick_pending: bool,
    /// Per member: largest squared displacement (since the build), radius and squared
    /// displacement since the last filtering of its slot range (f64 bits).
    slots: Vec<Slot>,
}

/// One member's reduction slot, on a cache line of its own.
#[repr(align(128))]
#[derive(Debug, Default)]
struct Slot(AtomicU64, AtomicU64, AtomicU64);

/// What the neighbour list needs before a step's force evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ListDue {
    Nothing,
    /// Filter the outer list again (two levels).
    Refine,
    /// A cell build (with the wrap and, when due, the spatial reorder).
    Build,
}

/// The force team's split of particles and pairs for one neighbour list (see `Sim::team_job`).
#[derive(Debug, Default)]
struct TeamPlan {
    /// (list builds, inner-list filterings, particles, pairs) it was made for.
    key: Option<(u64, u64, usize, usize)>,
    /// Particle regions: part k owns the slots `bounds[k]..bounds[k + 1]` (threads + 1 entries).
    bounds: Vec<usize>,
    /// Part k's pairs are `pair_bounds[k]..pair_bounds[k + 1]`: those whose i is in region k.
    pair_bounds: Vec<usize>,
    /// For each part but the last: the distinct j beyond its region of its pairs, ascending.
    ghosts: Vec<Vec<u32>>,
}

impl TeamPlan {
    /// Cut `pairs` (sorted by i) into `t` chunks of about equal pair count, at particle
    /// boundaries (with no pairs, regions of equal particle count). After a spatial reorder on
    /// a team the slots go slab by slab (`Sim::sort_spatially`), and these cuts fall near
    /// the slab planes. Only the list decides them, so a restored checkpoint cuts alike.
    fn make(&mut self, pairs: &[Pair], n: usize, t: usize) {
        let np = pairs.len();
        self.bounds.clear();
        self.bounds.push(0);
        for k in 1..t {
            let b = if np == 0 {
                k * n / t
            } else {
                let at = k * np / t;
                if at < np {
                    pairs[at].i as usize
                } else {
                    n
                }
            };
            let prev = *self.bounds.last().unwrap();
            self.bounds.push(b.clamp(prev, n));
        }
        self.bounds.push(n);
        self.pair_bounds.clear();
        for &b in &self.bounds {
            self.pair_bounds
                .push(pairs.partition_point(|p| (p.i as usize) < b));
        }
        self.ghosts.resize_with(t - 1, Vec::new);
        for k in 0..t - 1 {
            let beyond = self.bounds[k + 1] as u32;
            let g = &mut self.ghosts[k];
            g.clear();
            g.extend(
                pairs[self.pair_bounds[k]..self.pair_bounds[k + 1]]
                    .iter()
                    .map(|p| p.j)
                    .filter(|&j| j >= beyond),
            );
            g.sort_unstable();
            g.dedup();
        }
    }

    /// The entries of the ghost list `ghosts` in region `k`.
    fn within<'a>(&self, ghosts: &'a [u32], k: usize) -> &'a [u32] {
        let (lo, hi) = (self.bounds[k], self.bounds[k + 1]);
        let a = ghosts.partition_point(|&g| (g as usize) < lo);
        let z = ghosts.partition_point(|&g| (g as usize) < hi);
        &ghosts[a..z]
    }
}

/// Ask the caches for the entries `at` of each of `arrays` ahead of a pass that touches them in
/// a scattered order; `write`: for writing (the line is taken exclusive). The team's ghost
/// entries are lines another core wrote or read last, 200-600 ns away on this VM: asked for
/// together their transfers overlap, where the kernel's own prefetch (a few pairs ahead) waits
/// for them nearly one by one (the measurement: `reference/perf/PROFILE.md`, "the team's split,
/// ghost prefetch").
#[inline]
fn prefetch_at<T>(arrays: &[*const T], at: &[u32], write: bool) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_ET0, _MM_HINT_T1};
        for &g in at {
            for &a in arrays {
                // SAFETY: a prefetch does not fault and reads nothing; g is a slot (< n) of
                // each array, so the address is in bounds anyway
                unsafe {
                    let p = a.add(g as usize) as *const i8;
                    if write {
                        _mm_prefetch::<_MM_HINT_ET0>(p);
                    } else {
                        _mm_prefetch::<_MM_HINT_T1>(p);
                    }
                }
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (arrays, at, write);
}

/// Default of [`Sim::sort_every`]: reorder every 4th neighbour-list build. It was every 10th
/// while a build came about every 200 steps of the bench scene; since the criteria subtract the
/// shear flow a build comes about every 470 steps, and every 4th keeps the reorders about as
/// far apart in steps (N = 2000, examples/batches shear, 5 runs each: mean step 71.95 -> 70.72
/// us, minimum 50.08 -> 49.41 us; every 2nd: 70.48 / 49.41).
pub const SORT_EVERY: u64 = 4;
/// Default of [`Sim::sort_min_n`].
pub const SORT_MIN_N: usize = 1024;
/// The inner skin of the two-level neighbour list as a fraction of the scene's skin (the
/// environment variable `GRANSHEAR_INNER_SKIN` overrides it, for measurements; 0 or >= 1 gives
/// a one-level list). Chosen from `reference/perf/INNER_SKIN.md` (and its history there): at
/// skin 0.2 d an inner skin of 0.02 d; the displacement criteria subtract the shear flow, so an
/// inner list that thin still lasts.
pub const INNER_SKIN_FRACTION: f64 = 0.1;

/// The inner skin fraction in force: [`INNER_SKIN_FRACTION`] unless the environment says
/// otherwise.
fn inner_skin_fraction() -> f64 {
    std::env::var("GRANSHEAR_INNER_SKIN")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|f| f.is_finite())
        .unwrap_or(INNER_SKIN_FRACTION)
}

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
        let mut nl = NeighborList::new(skin);
        nl.set_inner_skin(skin * inner_skin_fraction());
        let mut sim = Sim {
            st,
            bx,
            nl,
            law,
            spec,
            dt,
            background: 0.0,
            le_vel_shift: true,
            le_offset_late: false,
            step: 0,
            obs: Vec::new(),
            momentum_jump: 0.0,
            sort_every: SORT_EVERY,
            sort_min_n: SORT_MIN_N,
            threads,
            pool,
            bufs: Vec::new(),
            plan: TeamPlan::default(),
            buf_ptrs: Vec::with_capacity(threads),
            slots: (0..threads).map(|_| Slot::default()).collect(),
            kick_pending: false,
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
        let np = nl.pairs.len();
        Ok(Sim {
            st,
            bx,
            nl,
            law,
            spec,
            dt,
            background,
            le_vel_shift,
            le_offset_late: false,
            step,
            obs: vec![PairObs::default(); np],
            momentum_jump,
            sort_every: SORT_EVERY,
            sort_min_n: SORT_MIN_N,
            threads,
            pool,
            bufs: Vec::new(),
            plan: TeamPlan::default(),
            buf_ptrs: Vec::with_capacity(threads),
            slots: (0..threads).map(|_| Slot::default()).collect(),
            kick_pending: false,
        })
    }

    /// Is the last step's second half kick still to be done ([`Sim::step_deferred`])?
    pub fn kick_pending(&self) -> bool {
        self.kick_pending
    }

    /// Restore a deferred kick (a checkpoint taken between deferred steps).
    pub fn set_kick_pending(&mut self, pending: bool) {
        self.kick_pending = pending;
    }

    /// Do a deferred second half kick now (velocities and spins at full step again).
    pub fn settle(&mut self) {
        if self.kick_pending {
            integrate::second_half(&mut self.st, self.dt, self.spec.fric);
            self.kick_pending = false;
        }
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
        self.fit_obs();
    }

    /// Filter the outer list into the inner one (two-level lists; no wrap, no reorder).
    fn refine(&mut self) {
        self.nl.refine(&self.st, &self.bx);
        self.fit_obs();
    }

    /// An observation record for every pair of the (new) list.
    fn fit_obs(&mut self) {
        let np = self.nl.pairs.len();
        if self.obs.len() < np {
            self.obs.resize(np, PairObs::default());
        }
    }

    /// What the list needs before the next force evaluation, from the first half's maxima
    /// (a build when there is no build reference to measure against).
    fn list_due(&self, m: &integrate::Moved) -> ListDue {
        let have_ref = self.nl.pos_at_build.len() == self.st.len();
        if !have_ref || self.nl.rebuild_due(m.max_disp2, m.max_radius, &self.bx) {
            ListDue::Build
        } else if self.nl.two_level()
            && (self.nl.filtering.pos.len() != self.st.len()
                || self
                    .nl
                    .refine_due(m.max_disp2_refine, m.max_radius, &self.bx))
        {
            ListDue::Refine
        } else {
            ListDue::Nothing
        }
    }

    /// The positions the first half measures displacements against, and whether it does a
    /// deferred kick first.
    fn refs<'a>(nl: &'a NeighborList, bx: &SimBox, n: usize, pending: bool) -> integrate::Refs<'a> {
        let build = (nl.pos_at_build.len() == n).then_some(&nl.pos_at_build[..]);
        let refine =
            (nl.two_level() && nl.filtering.pos.len() == n).then_some(&nl.filtering.pos[..]);
        integrate::Refs {
            build,
            refine,
            flow: nl.flow(bx),
            pending,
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
        // with a force team of t > 1 threads the slots go slab by slab (t slabs of equal
        // height across z, the shear gradient, which the flow does not mix), in Morton order
        // within each: the team's regions are then about the slabs (see `TeamPlan::make`), two
        // planes apart, with far fewer ghosts than halves of one Morton curve (2000 particles:
        // 631 ghosts of 1000 for halves of the curve). One thread keeps the plain curve.
        let t = self.threads;
        let lz = l[2];
        let slab_of = |z: f64| -> usize {
            if t < 2 || !z.is_finite() {
                0
            } else {
                ((z.rem_euclid(lz) / lz * t as f64) as usize).min(t - 1)
            }
        };
        let mut keyed: Vec<(usize, u64, u32)> = (0..n)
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
                (slab_of(p[2]), key, s as u32)
            })
            .collect();
        keyed.sort_unstable();
        let order: Vec<u32> = keyed.iter().map(|&(_, _, s)| s).collect();
        let mut inv = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            inv[old as usize] = new as u32;
        }
        self.st.permute(&order);
        let mut hist: Vec<(Pair, Spring)> = self
            .nl
            .with_springs()
            .map(|(p, s)| renumbered(p, s, inv[p.i as usize], inv[p.j as usize]))
            .collect();
        hist.sort_unstable_by_key(|(p, _)| (p.i, p.j));
        (self.nl.pairs, self.nl.springs) = hist.into_iter().unzip();
        self.nl.pos_at_build.clear();
        self.nl.filtering.pos.clear();
        // the pairs were renumbered: the team's split must be made again
        self.plan.key = None;
    }

    /// Evaluate all pair forces (and background damping) at the current positions.
    pub fn compute_forces(&mut self, observe: bool) {
        // the forces a deferred kick needs are overwritten here
        self.settle();
        if self.pool.is_some() {
            self.team_job(false, observe, false, false);
        } else {
            integrate::zero_span(&mut Span::all(&mut self.st));
            self.evaluate_serial(observe, false);
        }
    }

    /// The pair loop of one thread into `st.wrench` (zeroed by the caller), then
    /// background damping.
    fn evaluate_serial(&mut self, observe: bool, advance_history: bool) {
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
            uniform: uniform_radius(&self.st.radius),
        };
        let np = self.nl.pairs.len();
        run_kernel(
            self.spec,
            observe,
            &inp,
            &mut self.nl.pairs,
            &mut self.nl.springs,
            &mut self.obs[..np],
            &mut self.st.wrench,
        );
        if self.background > 0.0 {
            integrate::background_damping(&mut self.st, self.background);
        }
    }

    /// One velocity-Verlet step; `observe` also stores per-pair forces for the observables.
    pub fn step(&mut self, observe: bool) {
        self.step_deferred(observe, false);
    }

    /// [`Sim::step`], with `defer` leaving its second half kick to the next step's first half
    /// (or to [`Sim::settle`]): one pass over the particles fewer, the same bits (the same
    /// operations in the same order). Until then velocities and spins are half a kick behind;
    /// the caller settles before it reads them (observation, blow-up checks, dumps; a
    /// checkpoint stores the flag instead). Every step does a pending kick first.
    pub fn step_deferred(&mut self, observe: bool, defer: bool) {
        let spin = self.spec.fric;
        if self.spec.le && !self.le_offset_late {
            self.bx.offset += self.bx.shear_vel * self.dt;
        }
        if self.pool.is_some() {
            if let Some(due) = self.team_job(true, observe, true, !defer) {
                self.update_list(due);
                self.team_job(false, observe, true, !defer);
            }
        } else {
            let refs = Self::refs(&self.nl, &self.bx, self.st.len(), self.kick_pending);
            let m = integrate::first_half_span(&mut Span::all(&mut self.st), self.dt, spin, refs);
            let due = self.list_due(&m);
            self.update_list(due);
            self.evaluate_serial(observe, true);
            if !defer {
                integrate::second_half(&mut self.st, self.dt, spin);
            }
        }
        self.kick_pending = defer;
        if self.spec.le && self.le_offset_late {
            self.bx.offset += self.bx.shear_vel * self.dt;
        }
        self.step += 1;
    }

    /// Do what a step has found due for the list (after the drift).
    fn update_list(&mut self, due: ListDue) {
        match due {
            ListDue::Build => self.rebuild_for_step(),
            ListDue::Refine => self.refine(),
            ListDue::Nothing => {}
        }
    }

    /// The list rebuild a step has found due (after the drift), with a spatial reorder first
    /// when one is due.
    fn rebuild_for_step(&mut self) {
        if self.sort_due() {
            self.sort_spatially();
        }
        self.rebuild();
    }

    /// The work split of the force team for the current neighbour list, made again when the
    /// list (its build count), the particle count or the pair count changed.
    fn team_plan(&mut self) {
        let (n, np, t) = (self.st.len(), self.nl.pairs.len(), self.threads);
        let key = (self.nl.builds, self.nl.refines, n, np);
        if self.plan.key == Some(key) {
            return;
        }
        self.plan.make(&self.nl.pairs, n, t);
        self.plan.key = Some(key);
    }

    /// Diagnostics of the force team's split for the current list: per part, the slots of its
    /// region and its ghosts (distinct j beyond the region); empty on one thread.
    pub fn team_split(&mut self) -> Vec<(usize, usize)> {
        if self.pool.is_none() {
            return Vec::new();
        }
        self.team_plan();
        let p = &self.plan;
        (0..self.threads)
            .map(|k| {
                let ghosts = p.ghosts.get(k).map_or(0, Vec::len);
                (p.bounds[k + 1] - p.bounds[k], ghosts)
            })
            .collect()
    }

    /// The parallel part of an evaluation or step on the force team (two or more threads), as
    /// up to three team jobs. Part k of each takes particle region k, the slots
    /// `bounds[k]..bounds[k + 1]` of [`TeamPlan`], and the pairs whose i lies in it (the list
    /// is sorted by i, so these are one chunk); such a pair's j is in region k or a later one,
    /// where it is a *ghost* of part k:
    /// 1. with `first_half`, on its region: the first half of a step (kick, drift, largest
    ///    displacement; the forces are not zeroed here). Without it (an evaluation outside a
    ///    step, or a step's second call after a rebuild) nothing;
    /// 2. with `first_half`, here on the caller: whether the list must be rebuilt, from the
    ///    parts' maxima (the same numbers, hence the same decision, as one thread's); if so
    ///    this returns false: the caller rebuilds and calls again without `first_half`;
    /// 3. the pair loop over its chunk. The last part touches only its own region and
    ///    accumulates straight into `st.wrench`; part k before it into its buffer
    ///    k. Each part zeroes what it then accumulates into (its region and its ghosts) and
    ///    nothing else, so the lines it writes stay in its own core's cache;
    /// 4. on its region: a buffered part copies its buffer's region into the state, then every
    ///    part adds the ghost entries that earlier parts hold for its region (in part order),
    ///    then background damping and, with `kick`, the second half kick.
    ///
    /// Between the cores only what must cross does: ghost positions and velocities (read in
    /// 3) and ghost forces (read in 4). Before this split the pair chunks were cut by pair
    /// count and every member zeroed and then reduced whole-length buffers, so that half of
    /// every force array moved between the cores each step (slow on this VM: 200-600 ns a
    /// round trip, measured) and two threads were slower than one below N = 32 000.
    ///
    /// The bits depend only on the thread count (regions, chunks and the order of the sums are
    /// fixed by it and by the list), not on which thread runs which part. Allocates nothing
    /// except when the list changed (the plan's ghost lists).
    fn team_job(
        &mut self,
        first_half: bool,
        observe: bool,
        advance_history: bool,
        kick: bool,
    ) -> Option<ListDue> {
        self.team_plan();
        let team = self.pool.as_ref().expect("team_job needs the force team");
        let threads = team.threads();
        let n = self.st.len();
        let np = self.nl.pairs.len();
        // Size the scratch before any pointer into it is taken: the observation records for
        // every pair, and one wrench buffer per member but the last (allocated on
        // the first job and when the particle count changes; zeroed by their part as needed).
        if self.obs.len() < np {
            self.obs.resize(np, PairObs::default());
        }
        self.bufs.resize_with(threads - 1, Vec::new);
        self.buf_ptrs.clear();
        for b in &mut self.bufs {
            if b.len() != n {
                *b = vec![Wrench::default(); n];
            }
            self.buf_ptrs.push(SyncPtr(b.as_mut_ptr()));
        }
        let st = &mut self.st;
        let raw_parts = Raw {
            pos: SyncPtr(st.pos.as_mut_ptr()),
            vel: SyncPtr(st.vel.as_mut_ptr()),
            omega: SyncPtr(st.omega.as_mut_ptr()),
            wrench: SyncPtr(st.wrench.as_mut_ptr()),
            mass: st.mass.as_ptr(),
            inv_mass: st.inv_mass.as_ptr(),
            inv_inertia: st.inv_inertia.as_ptr(),
            radius: st.radius.as_ptr(),
            mobile: st.mobile.as_ptr(),
            pairs: SyncPtr(self.nl.pairs.as_mut_ptr()),
            springs: SyncPtr(self.nl.springs.as_mut_ptr()),
            obs: SyncPtr(self.obs.as_mut_ptr()),
        };
        let bufs = &self.buf_ptrs[..];
        let slots = &self.slots[..threads];
        let plan = &self.plan;
        let (law, bx, dt, spec, background) =
            (&self.law, self.bx, self.dt, self.spec, self.background);
        let (le_vel_shift, spin) = (self.le_vel_shift, self.spec.fric);
        let uniform = uniform_radius(&st.radius);
        let refs = Self::refs(&self.nl, &self.bx, n, self.kick_pending);
        // closures capture this reference (Sync), not the raw fields one by one
        let raw = &raw_parts;
        let region = |k: usize| (plan.bounds[k], plan.bounds[k + 1]);
        // SAFETY (all three jobs): part k touches the slots region(k) of the state in jobs 1
        // and 3; in job 2 its pair chunk, and either (the last part) region(k) of the state's
        // wrenches or buffer k (region(k) and its ghosts, all later slots); in job 3 it
        // reads the ghost entries in region(k) of earlier parts' buffers, which nobody writes
        // in job 3. Parts of one job are disjoint, each `run` returns only after all its parts
        // are done, and `self` is borrowed meanwhile.
        if first_half {
            team.run(&|k| {
                let (lo, hi) = region(k);
                // the particles of this region that earlier parts read as ghosts last step
                for ghosts in &plan.ghosts[..k] {
                    let at = plan.within(ghosts, k);
                    prefetch_at(&[raw.pos.get(), raw.vel.get(), raw.omega.get()], at, true);
                }
                let mut span = unsafe { raw.span(lo, hi) };
                let part = integrate::Refs {
                    build: refs.build.map(|q| &q[lo..hi]),
                    refine: refs.refine.map(|q| &q[lo..hi]),
                    ..refs
                };
                let m = integrate::first_half_span_zeroing(&mut span, dt, spin, part, false);
                slots[k].0.store(m.max_disp2.to_bits(), Ordering::Relaxed);
                slots[k].1.store(m.max_radius.to_bits(), Ordering::Relaxed);
                slots[k]
                    .2
                    .store(m.max_disp2_refine.to_bits(), Ordering::Relaxed);
            });
            // the same maxima, hence the same decision, as one thread's
            let mut m = integrate::Moved {
                max_disp2: 0.0,
                max_disp2_refine: 0.0,
                max_radius: 0.0,
            };
            for s in slots {
                let get = |a: &AtomicU64| f64::from_bits(a.load(Ordering::Relaxed));
                m.max_disp2 = m.max_disp2.max(get(&s.0));
                m.max_radius = m.max_radius.max(get(&s.1));
                m.max_disp2_refine = m.max_disp2_refine.max(get(&s.2));
            }
            let due = self.list_due(&m);
            if due != ListDue::Nothing {
                return Some(due);
            }
        }
        team.run(&|k| {
            let (plo, phi) = (plan.pair_bounds[k], plan.pair_bounds[k + 1]);
            let inp = unsafe {
                Inputs {
                    law,
                    bx,
                    dt,
                    le_vel_shift,
                    advance_history,
                    pos: std::slice::from_raw_parts(raw.pos.get(), n),
                    vel: std::slice::from_raw_parts(raw.vel.get(), n),
                    omega: std::slice::from_raw_parts(raw.omega.get(), n),
                    radius: std::slice::from_raw_parts(raw.radius, n),
                    uniform,
                }
            };
            let wp = if k + 1 == threads {
                raw.wrench.get()
            } else {
                bufs[k].get()
            };
            let (pc, sc, oc, w) = unsafe {
                (
                    std::slice::from_raw_parts_mut(raw.pairs.get().add(plo), phi - plo),
                    std::slice::from_raw_parts_mut(raw.springs.get().add(plo), phi - plo),
                    std::slice::from_raw_parts_mut(raw.obs.get().add(plo), phi - plo),
                    std::slice::from_raw_parts_mut(wp, n),
                )
            };
            // zeroed here, by the member that accumulates into them (lines it then owns)
            let (lo, hi) = region(k);
            w[lo..hi].fill(Wrench::default());
            if let Some(ghosts) = plan.ghosts.get(k) {
                // the ghosts' lines were written by their owners in this step's first half
                // (and its buffer entries read by them in the last step's reduction): ask for
                // all of them at once, not one by one as the loop reaches them
                prefetch_at(
                    &[raw.pos.get(), raw.vel.get(), raw.omega.get()],
                    ghosts,
                    false,
                );
                prefetch_at(&[w.as_ptr()], ghosts, true);
                for &g in ghosts {
                    w[g as usize] = Wrench::default();
                }
            }
            run_kernel(spec, observe, &inp, pc, sc, oc, w);
        });
        team.run(&|k| {
            let (lo, hi) = region(k);
            let mut span = unsafe { raw.span(lo, hi) };
            if k + 1 < threads {
                let wb = unsafe { std::slice::from_raw_parts(bufs[k].get().add(lo), hi - lo) };
                span.wrench.copy_from_slice(wb);
            }
            for (b, ghosts) in bufs[..k].iter().zip(&plan.ghosts) {
                let ghosts = plan.within(ghosts, k);
                prefetch_at(&[b.get()], ghosts, false);
                let wb = unsafe { std::slice::from_raw_parts(b.get(), n) };
                integrate::add_ghosts(&mut span, lo, wb, ghosts);
            }
            integrate::finish_span(&mut span, background, dt, kick, spin);
        });
        None
    }

    /// Affine isotropic rescale of box and positions by `s` (< 1 compresses); velocities are
    /// peculiar and left unchanged.
    pub fn scale_box(&mut self, s: f64) {
        // the positions and the lists' reference positions alike
        for a in [
            &mut self.st.pos,
            &mut self.nl.pos_at_build,
            &mut self.nl.filtering.pos,
        ] {
            for p in a.iter_mut() {
                p[0] *= s;
                p[1] *= s;
                p[2] *= s;
            }
        }
        self.nl.filtering.offset *= s;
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
        for (p, sp) in self.nl.with_springs() {
            let (i, j) = (p.i as usize, p.j as usize);
            let s = self.bx.image_shift(p.img);
            let d = [
                self.st.pos[i][0] - self.st.pos[j][0] - s[0],
                self.st.pos[i][1] - self.st.pos[j][1] - s[1],
                self.st.pos[i][2] - self.st.pos[j][2] - s[2],
            ];
            let ov = self.st.radius[i] + self.st.radius[j] - norm2(d).sqrt();
            if ov > 0.0 {
                e += self.law.energy(ov, sp.shear);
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
        // the normal spring's energy at an overlap of 0.2 d (k_n (0.2 d)^2 / 2 for the linear one)
        let limit = self.law.normal.energy(self.law.kn, 0.2 * d);
        if e_per > limit || !e_per.is_finite() {
            return Err(EngineError::BlowUp {
                stage: stage.into(),
                step,
                cause: format!(
                    "energy per particle {e_per:.3e} exceeds {limit:.3e} (the normal spring's energy at an overlap of 0.2 d): energy growth"
                ),
            });
        }
        Ok(())
    }

    /// Contacts with history, images relative to the current (wrapped) positions, numbered by
    /// particle id (`st.id`, not slot), i < j, sorted by (i, j). Call right after
    /// [`Sim::rebuild`] so images match wrapped positions. Each with its spring.
    pub fn contact_history(&self) -> Vec<(Pair, Spring)> {
        let id = &self.st.id;
        let mut h: Vec<(Pair, Spring)> = self
            .nl
            .with_springs()
            .filter(|(p, _)| p.touch)
            .map(|(p, s)| renumbered(p, s, id[p.i as usize], id[p.j as usize]))
            .collect();
        h.sort_unstable_by_key(|(p, _)| (p.i, p.j));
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

/// Raw views of the state, pair list and observation records for the members of a team job
/// (see `Sim::team_job` for who touches what when).
#[derive(Clone, Copy)]
struct Raw {
    pos: SyncPtr<V3>,
    vel: SyncPtr<V3>,
    omega: SyncPtr<V3>,
    wrench: SyncPtr<Wrench>,
    mass: *const f64,
    inv_mass: *const f64,
    inv_inertia: *const f64,
    radius: *const f64,
    mobile: *const bool,
    pairs: SyncPtr<Pair>,
    springs: SyncPtr<Spring>,
    obs: SyncPtr<PairObs>,
}

// SAFETY: shared only with the members of one `Team::run`, each dereferencing its own parts.
unsafe impl Sync for Raw {}
unsafe impl Send for Raw {}

impl Raw {
    /// The slots [lo, hi) as a span.
    ///
    /// # Safety
    /// No other live reference may overlap the slots [lo, hi) of the per-particle arrays.
    unsafe fn span<'a>(&self, lo: usize, hi: usize) -> Span<'a> {
        let m = hi - lo;
        unsafe {
            Span {
                pos: std::slice::from_raw_parts_mut(self.pos.get().add(lo), m),
                vel: std::slice::from_raw_parts_mut(self.vel.get().add(lo), m),
                omega: std::slice::from_raw_parts_mut(self.omega.get().add(lo), m),
                wrench: std::slice::from_raw_parts_mut(self.wrench.get().add(lo), m),
                mass: std::slice::from_raw_parts(self.mass.add(lo), m),
                inv_mass: std::slice::from_raw_parts(self.inv_mass.add(lo), m),
                inv_inertia: std::slice::from_raw_parts(self.inv_inertia.add(lo), m),
                radius: std::slice::from_raw_parts(self.radius.add(lo), m),
                mobile: std::slice::from_raw_parts(self.mobile.add(lo), m),
            }
        }
    }
}

/// A raw pointer that may be shared with the force team (each member dereferences a disjoint
/// part; see `Sim::evaluate`).
#[derive(Debug)]
struct SyncPtr<T>(*mut T);

impl<T> Clone for SyncPtr<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for SyncPtr<T> {}

// SAFETY: only used to hand disjoint sub-slices to the members of a `Team::run`, which does not
// return before they are done.
unsafe impl<T> Sync for SyncPtr<T> {}
unsafe impl<T> Send for SyncPtr<T> {}

impl<T> SyncPtr<T> {
    fn get(&self) -> *mut T {
        self.0
    }
}

/// A pair and its spring with the particles renumbered to `a` (was i) and `b` (was j), stored
/// with the lower number first: swapping the two reverses the image and the spring.
fn renumbered(p: &Pair, s: &Spring, a: u32, b: u32) -> (Pair, Spring) {
    if a < b {
        (Pair { i: a, j: b, ..*p }, *s)
    } else {
        let q = Pair {
            i: b,
            j: a,
            img: [-p.img[0], -p.img[1], -p.img[2]],
            ..*p
        };
        let t = s.shear;
        (q, Spring::new([-t[0], -t[1], -t[2]]))
    }
}
