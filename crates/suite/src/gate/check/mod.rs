//! Running the gate and judging it ([`run_gate`]), and accepting a new baseline ([`accept`]).
//! The jobs are apart, in the submodules `inject` (the deliberate errors), `judge` (the steady
//! means), `trajectory` (the trajectory layer), `accept` and `render` (the text of the report);
//! this module runs the scenes and puts the verdicts together.
//!
//! For every gate scene and code path ([`KernelPath`]: SIMD level and thread count) the current
//! engine runs the whole pipeline (three-step preparation and shear) once per seed, runs in
//! parallel over `workers`. At one thread the series should be the baseline's bits; every
//! narrower SIMD level must give the widest level's bits at the same thread count. Then, per
//! path:
//! 1. **Steady means** ([`judge_quantities`]): for Z, p*, T*, sigma_xz/p with the comparator's
//!    margins (its tolerances file, default `reference/tolerances.toml`) and for the gate's own
//!    quantities (`[extra.*]`, e.g. the sliding fraction and ekin / (k_n d^2)), or the scene's
//!    own margin where `[scene.margins]` sets one, TOST at the comparator's alpha on the seed
//!    means over [steady_from, end]: side mean, standard error from the between-seed spread,
//!    df = seeds - 1, Welch. Independent seeds make this exact
//!    whatever the autocorrelation inside a run. When both sides ran the same seeds (the
//!    baseline and the current engine always do), the decision uses the **seed-paired**
//!    differences instead: mean of the per-seed differences, standard error from their spread,
//!    df = seeds - 1 (what a specimen fixes cancels).
//! 2. The comparator itself (`compare_runs`) on the two ensembles: its **onset** verdict
//!    counts; its steady verdicts are shown for information only, because its MSER-5
//!    truncation is the latest over all runs and with 16 noisy N = 500 runs one of them
//!    usually sits at the search bound, which forbids "agree" (measured on the gate scene:
//!    8 of 8 runs of identical physics judged "inconclusive"). The steady start is instead a
//!    property of the gate scene (`steady_from`), checked by MSER-5 on the *ensemble mean*
//!    ([`ensemble_steady`], a note when late).
//! 3. **Trajectory** ([`check_trajectory`]): the baseline's stored specimen of the trajectory
//!    seed is sheared for `trajectory.steps` steps and every common sample is compared with the
//!    baseline series: max |current - baseline| / max |baseline| per quantity <= `rel_tol`.
//!    Round-off growth over the horizon is ~1e-13, a first-order change of the force law
//!    1e-3 or more (tests/gate_trajectory.rs).
//! 4. **Paired transient** ([`check_paired`], a scene's `[scene.paired]`): the baseline's
//!    stored specimens of a few seeds are sheared by the current engine over a short strain
//!    window, and the window means of p*, T*, ... are judged against the baseline series of the
//!    same specimens, paired by specimen (TOST on the per-seed differences, a small relative
//!    margin). Before the runs of one specimen decorrelate, a change of round-off leaves these
//!    means unchanged to ~1e-10 %, while a change of the law moves them (docs/MUTANTS.md).
//! 5. Stored peer ensembles (e.g. LAMMPS on the same specimens) are judged like 1 with the
//!    comparator's margins, on the quantities both codes measure.
//! 6. **Prepared state** ([`check_prepared`]): the specimens the current runs prepared (their
//!    `specimen.json`) against the baseline's prepared states, the one layer besides 1 that
//!    sees stages (i)-(iii): exact checks (the packing fraction reached is the scene's nu, the
//!    stage (i) and (ii) durations are the baseline's, the relaxation ends by its
//!    `ke_threshold` in more than half the seeds whose baseline relaxation did) and, with the
//!    scene's `[scene.prepared]` margins, TOST of Z0, p0* or the relaxation time on the seeds
//!    as in 1.
//!
//! A scene passes when every required verdict is "agree" (equivalence shown: "inconclusive"
//! fails too, the burden of proof is on agreement) and the trajectory is reproduced.
//!
//! [`Injection`] applies a deliberate physics error to every scene after the baseline checks,
//! to prove that the gate catches it (`--inject`).

use super::baseline::{self, Baseline, HistoryEntry, Provenance, SourceProvenance};
use super::spec::{GateScene, GateSpec, COMPARATOR_QUANTITIES};
use super::{io_err, GateError};
use granshear_compare::stats::{mser5, tost, tost_diff, Equivalence, MeanEstimate, Verdict};
use granshear_compare::tolerances::Margin;
use granshear_compare::{compare_runs, CompareOptions, Comparison};
use granshear_engine::RunOptions;
use granshear_scene::Scene;
use granshear_series::{read_run, sha256_hex, Quantity, Run, Sample, Specimen};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

mod accept;
mod inject;
mod judge;
mod paired;
mod prepared;
mod render;
mod trajectory;

pub use accept::{accept, Accepted};
pub use inject::Injection;
pub use judge::{ensemble_steady, judge_quantities};
pub use paired::{check_paired, PairedResult, SpecimenChange};
pub use prepared::{
    check_prepared, current_prepared, judge_prepared, relaxed_by_threshold, PreparedResult,
};
pub use trajectory::{check_trajectory, check_trajectory_on};

/// One code path the gate runs its scenes on: the SIMD level of the pair loop (0 scalar,
/// 1 AVX2, 2 AVX-512; capped with `granshear_engine::cpu::set_simd_cap`) and the thread count
/// of every run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct KernelPath {
    pub simd: u8,
    pub threads: usize,
}

impl KernelPath {
    /// "avx512, 1 thread".
    pub fn describe(&self) -> String {
        format!(
            "{}, {} thread{}",
            granshear_engine::cpu::simd_name(self.simd),
            self.threads,
            if self.threads == 1 { "" } else { "s" }
        )
    }
}

/// Options of [`run_gate`] and [`accept`].
#[derive(Debug, Clone)]
pub struct GateOptions {
    /// Directory for the current runs (`<work>/<scene>/seed-<s>/`; one subdirectory
    /// `<simd>-t<threads>` per code path when several are run).
    pub work: PathBuf,
    pub inject: Option<Injection>,
    /// Overrides the gate file's `workers`.
    pub workers: Option<usize>,
    /// One line per finished run on stderr.
    pub progress: bool,
    /// Threads of every run of [`run_ensemble`] (the baselines are accepted with 1).
    pub threads: usize,
    /// The code paths [`run_gate`] runs every scene on; empty: the widest SIMD level this CPU
    /// has, one thread (the baselines' path).
    pub paths: Vec<KernelPath>,
}

impl GateOptions {
    pub fn new(work: PathBuf) -> GateOptions {
        GateOptions {
            work,
            inject: None,
            workers: None,
            progress: false,
            threads: 1,
            paths: Vec::new(),
        }
    }
}

/// TOST verdict of one steady quantity on the seed ensembles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuantityResult {
    pub quantity: String,
    /// Where the margin comes from: "comparator" (its tolerances file), "gate" (`[extra]`) or
    /// "scene" (the gate scene's `[scene.margins]`).
    pub margin_from: String,
    pub required: bool,
    pub verdict: Verdict,
    pub current: MeanEstimate,
    pub other: MeanEstimate,
    pub equivalence: Equivalence,
    /// True when the decision used seed-paired differences.
    #[serde(default)]
    pub paired: bool,
}

/// MSER-5 end of the transient of an ensemble-mean series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SteadyCheck {
    pub quantity: String,
    /// Strain where MSER-5 puts the end of the transient of the ensemble mean.
    pub mser_strain: f64,
    pub detected: bool,
    /// True when detected and not after the gate's `steady_from`.
    pub ok: bool,
}

/// Short-horizon trajectory check of one quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryQuantity {
    pub quantity: String,
    /// max |current - baseline| / max |baseline| over the common samples.
    pub max_rel_dev: f64,
    /// Step of the largest deviation.
    pub at_step: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryResult {
    pub seed: u64,
    pub steps: u64,
    pub samples: usize,
    pub rel_tol: f64,
    pub quantities: Vec<TrajectoryQuantity>,
    pub pass: bool,
    pub note: String,
}

/// Comparison with one stored peer ensemble.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PeerResult {
    pub code: String,
    pub runs: usize,
    pub steady: Vec<QuantityResult>,
    pub error: Option<String>,
}

/// Everything the gate found about one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneReport {
    pub scene: String,
    pub scene_hash: String,
    pub seeds: Vec<u64>,
    pub baseline_accepted_at: String,
    pub baseline_accepted_by: String,
    pub baseline_why: String,
    pub baseline_commit: String,
    pub run_failures: Vec<String>,
    /// Steady range of the means: [steady_from, common end].
    pub steady_from: f64,
    pub steady_to: f64,
    /// MSER-5 on the current ensemble mean: the transient must be over by `steady_from`.
    pub steady_check: Vec<SteadyCheck>,
    /// Steady quantities against the baseline ensemble.
    pub steady: Vec<QuantityResult>,
    /// The comparator's full comparison (its onset verdict counts; its MSER-based steady
    /// verdicts are shown for information, see the module docs of `granshear_suite::gate`).
    pub comparator: Option<Comparison>,
    pub comparator_error: Option<String>,
    pub trajectory: Option<TrajectoryResult>,
    /// The paired transient (`[scene.paired]`), part of the statistical layer.
    #[serde(default)]
    pub paired: Option<PairedResult>,
    /// The prepared-state layer: the current engine's prepared specimens against the
    /// baseline's (absent in reports written before it, and when a run failed).
    #[serde(default)]
    pub prepared: Option<PreparedResult>,
    /// Current series byte-identical to the baseline (of `seeds.len()`).
    pub identical: usize,
    pub peers: Vec<PeerResult>,
    /// Observations that do not fail the gate (a late end of the transient: the means are
    /// still taken from `steady_from`, and a real change shows in them).
    pub notes: Vec<String>,
    /// Why the scene fails (empty when it passes).
    pub failures: Vec<String>,
    pub pass: bool,
    pub wall_s: f64,
    /// The code path these runs took (absent in reports written before paths were gated).
    #[serde(default)]
    pub path: Option<KernelPath>,
    /// Series byte-identical to those of the widest SIMD level at the same thread count
    /// (every SIMD loop gives the scalar loop's bits), when this is a narrower level.
    #[serde(default)]
    pub same_bits_as_widest: Option<usize>,
}

/// The gate's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GateReport {
    pub gate: String,
    pub git_commit: String,
    /// How the binary was built (commit, dirty tree, rustc, target features).
    #[serde(default)]
    pub build: Option<granshear_series::BuildInfo>,
    pub injected: Option<String>,
    pub scenes: Vec<SceneReport>,
    pub pass: bool,
    pub wall_s: f64,
}

fn seed_scene(scene: &Scene, seed: u64, inject: Option<Injection>) -> Scene {
    let mut s = scene.clone();
    s.seed = seed;
    if let Some(i) = inject {
        i.apply(&mut s);
    }
    s
}

/// Run the ensemble of one scene into `<work>/<scene>/seed-<s>/`. Returns per seed the run
/// directory, or the error message of a failed run.
pub fn run_ensemble(
    scene: &Scene,
    seeds: &[u64],
    opts: &GateOptions,
    workers: usize,
) -> Vec<Result<PathBuf, String>> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<PathBuf, String>>>> = Mutex::new(vec![None; seeds.len()]);
    std::thread::scope(|s| {
        for _ in 0..workers.min(seeds.len()).max(1) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= seeds.len() {
                    break;
                }
                let sc = seed_scene(scene, seeds[k], opts.inject);
                let out = opts
                    .work
                    .join(&scene.name)
                    .join(format!("seed-{}", seeds[k]));
                let t0 = Instant::now();
                let r = granshear_engine::run(
                    &sc,
                    &RunOptions {
                        out: out.clone(),
                        specimen: None,
                        threads: Some(opts.threads.max(1)),
                        progress: false,
                        dump: false,
                    },
                )
                .map(|_| out)
                .map_err(|e| format!("seed {}: run failed: {e}", seeds[k]));
                if opts.progress {
                    eprintln!(
                        "gate: {} seed {} {} in {:.1} s",
                        scene.name,
                        seeds[k],
                        if r.is_ok() { "done" } else { "FAILED" },
                        t0.elapsed().as_secs_f64()
                    );
                }
                results.lock().expect("no panics while holding the lock")[k] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .expect("threads joined")
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("not run".into())))
        .collect()
}

fn stale_check(gs: &GateScene, scene: &Scene, b: &Baseline) -> Result<(), GateError> {
    let p = &b.provenance;
    let bad = |message: String| GateError::Baseline {
        path: b.dir.join("PROVENANCE.json"),
        message,
    };
    if p.scene_hash != scene.hash() {
        return Err(bad(format!(
            "accepted for scene hash {}, but {} now hashes to {}: the scene changed; run `granshear gate accept --why \"...\"` to store a baseline for it",
            p.scene_hash,
            gs.file.display(),
            scene.hash()
        )));
    }
    if p.seeds != gs.seeds {
        return Err(bad(format!(
            "holds seeds {:?}, the gate file asks for {:?}; run `granshear gate accept --why \"...\"`",
            p.seeds, gs.seeds
        )));
    }
    Ok(())
}

fn common_end(a: &[Run], b: &[Run]) -> f64 {
    a.iter()
        .chain(b)
        .filter_map(|r| r.samples.last().map(|s| s.strain))
        .fold(f64::INFINITY, f64::min)
}

fn quantity_failures(prefix: &str, q: &[QuantityResult], failures: &mut Vec<String>) {
    for r in q {
        if r.required && r.verdict != Verdict::Agree {
            failures.push(format!(
                "{prefix}: {} {} (diff {:+.3e}, 90% CI [{:+.3e}, {:+.3e}], margin {:.3e})",
                r.quantity,
                r.verdict.name(),
                r.equivalence.diff,
                r.equivalence.ci_lo,
                r.equivalence.ci_hi,
                r.equivalence.margin
            ));
        }
    }
}

/// Judge one scene's current runs (made on `threads` threads) against its baseline.
#[allow(clippy::too_many_arguments)] // the scene, its baseline and runs, and how they were made
fn judge_scene(
    spec: &GateSpec,
    gs: &GateScene,
    scene: &Scene,
    base: &Baseline,
    results: Vec<Result<PathBuf, String>>,
    inject: Option<Injection>,
    t0: Instant,
    threads: usize,
) -> Result<SceneReport, GateError> {
    let p = &base.provenance;
    let mut failures = Vec::new();
    let mut run_failures = Vec::new();
    let mut current = Vec::new();
    let mut dirs = Vec::new();
    let mut identical = 0;
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Ok(dir) => {
                dirs.push((gs.seeds[k], dir.clone()));
                let csv = dir.join("series.csv");
                let bytes = std::fs::read(&csv).map_err(|e| io_err(&csv, e))?;
                if p.granshear
                    .runs
                    .iter()
                    .any(|b| b.seed == gs.seeds[k] && b.series_sha256 == sha256_hex(&bytes))
                {
                    identical += 1;
                }
                current.push(read_run(&dir)?);
            }
            Err(e) => run_failures.push(e),
        }
    }
    failures.extend(run_failures.iter().cloned());
    let ok_runs = run_failures.is_empty();
    let mut notes = Vec::new();
    let steady_to = common_end(&current, &base.granshear);
    let mut steady_check = Vec::new();
    let mut steady = Vec::new();
    let mut comparator = None;
    let mut comparator_error = None;
    let mut prepared = None;
    if ok_runs {
        steady_check = ensemble_steady(&current, gs.steady_from);
        for c in &steady_check {
            if !c.ok {
                notes.push(format!(
                    "steady state: MSER-5 on the ensemble-mean {} puts the end of the transient at strain {:.3}{}, after steady_from = {}",
                    c.quantity,
                    c.mser_strain,
                    if c.detected { "" } else { " (search bound: not steady)" },
                    gs.steady_from
                ));
            }
        }
        steady = judge_quantities(
            spec,
            &current,
            &base.granshear,
            gs.steady_from,
            steady_to,
            true,
            gs,
        );
        quantity_failures("vs baseline", &steady, &mut failures);
        let pr = check_prepared(spec, gs, scene, base, &dirs)?;
        failures.extend(
            pr.exact_failures
                .iter()
                .map(|f| format!("prepared state: {f}")),
        );
        quantity_failures("prepared state", &pr.quantities, &mut failures);
        prepared = Some(pr);
        let opts = CompareOptions {
            label_a: "current".into(),
            label_b: "baseline".into(),
            ..CompareOptions::default()
        };
        match compare_runs(&current, &base.granshear, &spec.tolerances, &opts) {
            Ok(c) => {
                if c.onset.required && c.onset.verdict != Verdict::Agree {
                    failures.push(format!(
                        "vs baseline: solidification onset {} ({})",
                        c.onset.verdict.name(),
                        c.onset.note
                    ));
                }
                comparator = Some(c);
            }
            Err(e) => {
                failures.push(format!("vs baseline: comparator: unusable input: {e}"));
                comparator_error = Some(e.to_string());
            }
        }
    }
    let base_traj = base
        .granshear
        .iter()
        .zip(&p.granshear.runs)
        .find(|(_, r)| r.seed == spec.file.trajectory.seed)
        .map(|(run, _)| run.samples.clone())
        .unwrap_or_default();
    // the stored specimens are sheared: an error of the preparation alone does not act there
    let shear_inject = inject.filter(|i| !i.preparation_only());
    let trajectory = check_trajectory_on(
        spec,
        scene,
        &base.dir,
        &base_traj,
        shear_inject,
        None,
        threads,
    )?;
    if !trajectory.pass {
        let worst = trajectory
            .quantities
            .iter()
            .filter(|q| q.max_rel_dev > trajectory.rel_tol)
            .map(|q| format!("{} {:.2e} at step {}", q.quantity, q.max_rel_dev, q.at_step))
            .collect::<Vec<_>>()
            .join(", ");
        failures.push(format!(
            "trajectory: {} steps from the seed-{} specimen deviate from the baseline beyond {:.0e} ({}{})",
            trajectory.steps, trajectory.seed, trajectory.rel_tol, worst, trajectory.note
        ));
    }
    let series: Vec<(u64, &[Sample])> = base
        .granshear
        .iter()
        .zip(&p.granshear.runs)
        .map(|(run, r)| (r.seed, run.samples.as_slice()))
        .collect();
    let paired = check_paired(
        spec,
        gs,
        scene,
        &base.dir,
        &series,
        shear_inject,
        None,
        threads,
    )?;
    if let Some(pr) = &paired {
        quantity_failures("paired transient", &pr.quantities, &mut failures);
        if let Some(e) = &pr.error {
            failures.push(format!("paired transient: {e}"));
        }
    }
    let mut peers = Vec::new();
    if ok_runs {
        for code in &gs.peers {
            let Some(runs) = base.peers.get(code) else {
                continue;
            };
            let to = common_end(&current, runs);
            let q = judge_quantities(spec, &current, runs, gs.steady_from, to, false, gs);
            let error = if q.is_empty() {
                Some("no quantity measured by both sides".to_string())
            } else {
                None
            };
            let mut pf = Vec::new();
            quantity_failures(&format!("vs {code}"), &q, &mut pf);
            if let Some(e) = &error {
                pf.push(format!("vs {code}: {e}"));
            }
            if gs.peers_required {
                failures.extend(pf);
            } else {
                notes.extend(pf.into_iter().map(|f| format!("{f} (peers not required)")));
            }
            peers.push(PeerResult {
                code: code.clone(),
                runs: runs.len(),
                steady: q,
                error,
            });
        }
    }
    Ok(SceneReport {
        scene: scene.name.clone(),
        scene_hash: scene.hash(),
        seeds: gs.seeds.clone(),
        baseline_accepted_at: p.granshear.accepted_at.clone(),
        baseline_accepted_by: p.granshear.accepted_by.clone(),
        baseline_why: p.granshear.why.clone(),
        baseline_commit: p.granshear.git_commit.clone(),
        run_failures,
        steady_from: gs.steady_from,
        steady_to,
        steady_check,
        steady,
        comparator,
        comparator_error,
        trajectory: Some(trajectory),
        paired,
        prepared,
        identical,
        peers,
        notes,
        pass: failures.is_empty(),
        failures,
        wall_s: t0.elapsed().as_secs_f64(),
        path: None,
        same_bits_as_widest: None,
    })
}

fn workers(spec: &GateSpec, opts: &GateOptions) -> Result<usize, GateError> {
    let w = opts.workers.unwrap_or(spec.file.workers);
    if !(1..=64).contains(&w) {
        return Err(GateError::Input(format!(
            "--workers = {w}: allowed 1 ..= 64"
        )));
    }
    Ok(w)
}

/// Run the gate: every scene against its stored baseline. Errors are unusable input (no or a
/// stale baseline, unreadable files); a physics disagreement is a report that does not pass.
pub fn run_gate(spec: &GateSpec, opts: &GateOptions) -> Result<GateReport, GateError> {
    let t0 = Instant::now();
    let w = workers(spec, opts)?;
    let mut bases = Vec::new();
    for (gs, scene) in spec.file.scene.iter().zip(&spec.scenes) {
        let b = baseline::load(&spec.baselines, &scene.name)?.ok_or_else(|| {
            GateError::Baseline {
                path: baseline::scene_dir(&spec.baselines, &scene.name),
                message: format!(
                    "no baseline for scene {}: store one with `granshear gate accept --why \"first baseline\"`",
                    scene.name
                ),
            }
        })?;
        stale_check(gs, scene, &b)?;
        bases.push(b);
    }
    let have = granshear_engine::cpu::simd_available();
    let mut paths = if opts.paths.is_empty() {
        vec![KernelPath {
            simd: have,
            threads: 1,
        }]
    } else {
        opts.paths.clone()
    };
    for p in &paths {
        if p.simd > have {
            return Err(GateError::Input(format!(
                "--simd {}: this CPU (or GRANSHEAR_SIMD) allows up to {}",
                granshear_engine::cpu::simd_name(p.simd),
                granshear_engine::cpu::simd_name(have)
            )));
        }
        if !(1..=64).contains(&p.threads) {
            return Err(GateError::Input(format!(
                "--threads {}: allowed 1 ..= 64",
                p.threads
            )));
        }
    }
    // Per thread count, the widest level first: the narrower ones must give its bits.
    paths.sort_by(|a, b| a.threads.cmp(&b.threads).then(b.simd.cmp(&a.simd)));
    paths.dedup();
    let several = paths.len() > 1;
    let mut scenes = Vec::new();
    for ((gs, scene), base) in spec.file.scene.iter().zip(&spec.scenes).zip(&bases) {
        let mut widest: Option<(usize, Vec<Option<String>>)> = None;
        for path in &paths {
            let ts = Instant::now();
            let mut o = opts.clone();
            o.threads = path.threads;
            if several {
                o.work = opts.work.join(format!(
                    "{}-t{}",
                    granshear_engine::cpu::simd_name(path.simd),
                    path.threads
                ));
            }
            granshear_engine::cpu::set_simd_cap(Some(path.simd));
            let results = run_ensemble(scene, &gs.seeds, &o, w);
            let judged = judge_scene(
                spec,
                gs,
                scene,
                base,
                results.clone(),
                opts.inject,
                ts,
                path.threads,
            );
            granshear_engine::cpu::set_simd_cap(None);
            let mut r = judged?;
            r.path = Some(*path);
            let hashes: Vec<Option<String>> = results
                .iter()
                .map(|x| {
                    x.as_ref()
                        .ok()
                        .and_then(|d| std::fs::read(d.join("series.csv")).ok())
                        .map(|b| sha256_hex(&b))
                })
                .collect();
            match &widest {
                Some((t, wide)) if *t == path.threads => {
                    let same = hashes
                        .iter()
                        .zip(wide)
                        .filter(|(a, b)| a.is_some() && a == b)
                        .count();
                    r.same_bits_as_widest = Some(same);
                    if same < gs.seeds.len() {
                        let differ: Vec<String> = hashes
                            .iter()
                            .zip(wide)
                            .zip(&gs.seeds)
                            .filter(|((a, b), _)| a.is_none() || a != b)
                            .map(|(_, s)| s.to_string())
                            .collect();
                        r.failures.push(format!(
                            "{}: the series of seed(s) {} differ from the widest SIMD level's at {} thread(s): every SIMD loop must give the scalar loop's bits",
                            path.describe(),
                            differ.join(", "),
                            path.threads
                        ));
                        r.pass = false;
                    }
                }
                _ => widest = Some((path.threads, hashes)),
            }
            if opts.progress {
                eprintln!(
                    "gate: {} on {}: {} in {:.1} s",
                    scene.name,
                    path.describe(),
                    if r.pass { "pass" } else { "FAIL" },
                    r.wall_s
                );
            }
            scenes.push(r);
        }
    }
    Ok(GateReport {
        gate: spec.path.display().to_string(),
        build: Some(granshear_series::build::build()),
        git_commit: granshear_engine::run::git_commit(),
        injected: opts.inject.map(|i| i.describe()),
        pass: scenes.iter().all(|s| s.pass),
        scenes,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gate_scene() -> Scene {
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../decks/gate/gate_dense.toml"))
            .unwrap()
    }

    #[test]
    fn mass_injections_scale_the_dashpots_and_keep_kt_and_dt() {
        let s = gate_scene();
        let d = s.derived();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let mut w = s.clone();
        "wrong-meff".parse::<Injection>().unwrap().apply(&mut w);
        let dw = w.derived();
        assert!(rel(dw.gamma_n, 2f64.sqrt() * d.gamma_n) < 1e-12, "{dw:?}");
        assert!(rel(dw.gamma_t, 2f64.sqrt() * d.gamma_t) < 1e-12, "{dw:?}");
        assert!(
            rel(dw.kt, d.kt) < 1e-15 && rel(dw.dt, d.dt) < 1e-14,
            "{dw:?}"
        );
        let mut t = s.clone();
        "dashpot-wrong-mass"
            .parse::<Injection>()
            .unwrap()
            .apply(&mut t);
        let dt = t.derived();
        assert!(rel(dt.gamma_t, 3.5f64.sqrt() * d.gamma_t) < 1e-12, "{dt:?}");
        assert!(dt.gamma_n == d.gamma_n && rel(dt.kt, d.kt) < 1e-15 && dt.dt == d.dt);
        let mut c = s.clone();
        "cap-spring-only"
            .parse::<Injection>()
            .unwrap()
            .apply(&mut c);
        assert_eq!(c.contact.sliding, granshear_scene::SlidingRule::SpringOnly);
        assert!(c.hash() != s.hash());
    }
}
