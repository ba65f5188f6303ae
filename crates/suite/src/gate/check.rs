//! Running the gate and judging it ([`run_gate`]), and accepting a new baseline ([`accept`]).
//!
//! For every gate scene and code path ([`KernelPath`]: SIMD level and thread count) the current
//! engine runs the whole pipeline (three-step preparation and shear) once per seed, runs in
//! parallel over `workers`. At one thread the series should be the baseline's bits; every
//! narrower SIMD level must give the widest level's bits at the same thread count. Then, per
//! path:
//! 1. **Steady means** ([`judge_quantities`]): for Z, p*, T*, sigma_xz/p with the comparator's
//!    margins (its tolerances file, default `reference/tolerances.toml`) and for the gate's own
//!    quantities (`[extra.*]`, e.g. the sliding fraction and ekin / (k_n d^2)), TOST at the
//!    comparator's alpha on the seed means over [steady_from, end]: side mean, standard error
//!    from the between-seed spread, df = seeds - 1, Welch. Independent seeds make this exact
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
//! 4. Stored peer ensembles (e.g. LAMMPS on the same specimens) are judged like 1 with the
//!    comparator's margins, on the quantities both codes measure.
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

/// A deliberate physics error, applied to every gate scene (never to the baseline).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Injection {
    /// Tangential stiffness multiplied by this factor (k_t / k_n = 2/7 * factor).
    KtScale(f64),
    /// Normal restitution set to this value (e_t and k_t kept as they were).
    En(f64),
    /// Shear-stage friction coefficient set to this value.
    Mu(f64),
    /// The tangential spring is not rotated into the current tangent plane.
    NoTangentProjection,
    /// The Lees-Edwards velocity shift of images across the sheared boundary is omitted.
    NoLeVelocityShift,
    /// Both dashpots derived with the pair's mass m instead of its effective mass m/2
    /// (gamma_n and gamma_t x sqrt 2), k_t and the time step kept: set through e_n, e_t.
    WrongEffectiveMass,
    /// The tangential dashpot derived on m_eff instead of the sticking contact's (2/7) m_eff
    /// (gamma_t x sqrt(7/2)), k_t kept: set through e_t.
    TangentialDashpotMass,
    /// The Coulomb test and cap on the tangential spring alone, the dashpot dropped while
    /// sliding (the spring-only sliding rule in a scene that uses spring plus dashpot).
    CapSpringOnly,
}

/// The restitution whose dashpot ([`granshear_scene::dashpot_for_restitution`]) on an oscillator
/// of mass `m` and stiffness `k` is `gamma` (below critical damping).
fn restitution_for_dashpot(m: f64, k: f64, gamma: f64) -> f64 {
    let g = gamma / (2.0 * (m * k).sqrt());
    (-std::f64::consts::PI * g / (1.0 - g * g).sqrt()).exp()
}

impl Injection {
    /// Apply to a scene.
    pub fn apply(&self, scene: &mut Scene) {
        match *self {
            Injection::KtScale(f) => {
                let kt = scene.derived().kt;
                scene.contact.kt_over_kn = Some(kt / scene.contact.kn * f);
            }
            Injection::En(e) => {
                let kt = scene.derived().kt;
                scene.contact.et = Some(scene.et());
                scene.contact.kt_over_kn = Some(kt / scene.contact.kn);
                scene.contact.en = e;
            }
            Injection::Mu(m) => scene.contact.mu = m,
            Injection::NoTangentProjection => scene.faults.no_tangent_projection = true,
            Injection::NoLeVelocityShift => scene.faults.no_le_velocity_shift = true,
            Injection::WrongEffectiveMass => {
                let d = scene.derived();
                let kn = scene.contact.kn;
                let en = restitution_for_dashpot(d.meff, kn, 2f64.sqrt() * d.gamma_n);
                if d.gamma_t > 0.0 {
                    let mt = 2.0 / 7.0 * d.meff;
                    scene.contact.et =
                        Some(restitution_for_dashpot(mt, d.kt, 2f64.sqrt() * d.gamma_t));
                }
                scene.contact.kt_over_kn = Some(d.kt / kn);
                scene.contact.en = en;
                // the time step of the correct law: dt = dt_over_tc t_c(e_n)
                scene.integration.dt_over_tc *=
                    d.tc / granshear_scene::contact_duration(d.meff, kn, en);
            }
            Injection::TangentialDashpotMass => {
                let d = scene.derived();
                if d.gamma_t > 0.0 {
                    let mt = 2.0 / 7.0 * d.meff;
                    scene.contact.et =
                        Some(restitution_for_dashpot(mt, d.kt, 3.5f64.sqrt() * d.gamma_t));
                }
                scene.contact.kt_over_kn = Some(d.kt / scene.contact.kn);
            }
            Injection::CapSpringOnly => {
                scene.contact.sliding = granshear_scene::SlidingRule::SpringOnly
            }
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Injection::KtScale(f) => format!("kt-scale={f}"),
            Injection::En(e) => format!("en={e}"),
            Injection::Mu(m) => format!("mu={m}"),
            Injection::NoTangentProjection => "no-tangent-projection".into(),
            Injection::NoLeVelocityShift => "no-le-velocity-shift".into(),
            Injection::WrongEffectiveMass => "wrong-meff".into(),
            Injection::TangentialDashpotMass => "dashpot-wrong-mass".into(),
            Injection::CapSpringOnly => "cap-spring-only".into(),
        }
    }
}

impl FromStr for Injection {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let allowed = "allowed: kt-scale=F (F in (0, 10]), en=E (E in (0, 1]), mu=M (M in [0, 10]), no-tangent-projection, no-le-velocity-shift, wrong-meff, dashpot-wrong-mass, cap-spring-only";
        let num = |v: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .map_err(|_| format!("--inject {s:?}: {v:?} is not a number; {allowed}"))
        };
        let out = match s.split_once('=') {
            Some(("kt-scale", v)) => Injection::KtScale(num(v)?),
            Some(("en", v)) => Injection::En(num(v)?),
            Some(("mu", v)) => Injection::Mu(num(v)?),
            None if s == "no-tangent-projection" => Injection::NoTangentProjection,
            None if s == "no-le-velocity-shift" => Injection::NoLeVelocityShift,
            None if s == "wrong-meff" => Injection::WrongEffectiveMass,
            None if s == "dashpot-wrong-mass" => Injection::TangentialDashpotMass,
            None if s == "cap-spring-only" => Injection::CapSpringOnly,
            _ => return Err(format!("--inject {s:?} is unknown; {allowed}")),
        };
        let ok = match out {
            Injection::KtScale(f) => f > 0.0 && f <= 10.0,
            Injection::En(e) => e > 0.0 && e <= 1.0,
            Injection::Mu(m) => (0.0..=10.0).contains(&m),
            _ => true,
        };
        if ok {
            Ok(out)
        } else {
            Err(format!("--inject {s:?}: value out of range; {allowed}"))
        }
    }
}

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
    /// Where the margin comes from: "comparator" (its tolerances file) or "gate" (`[extra]`).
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

/// Steady means of a quantity per run over [lo, hi] of strain.
fn run_means(runs: &[Run], q: Quantity, lo: f64, hi: f64) -> Vec<f64> {
    runs.iter()
        .filter_map(|r| {
            let v: Vec<f64> = r
                .samples
                .iter()
                .filter(|s| s.strain >= lo - 1e-12 && s.strain <= hi + 1e-12)
                .map(|s| q.of(s))
                .filter(|v| v.is_finite())
                .collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect()
}

/// Seed-paired differences current - other of the per-run means `mc`, `mo` (one per run, in
/// run order): mean, standard error from their spread, df = pairs - 1. None unless both sides
/// hold the same >= 3 distinct seeds ([`granshear_compare::seed_pairs`]) and every run has a mean.
fn paired_estimate(
    current: &[Run],
    other: &[Run],
    mc: &[f64],
    mo: &[f64],
) -> Option<(f64, f64, f64)> {
    if mc.len() != current.len() || mo.len() != other.len() {
        return None;
    }
    let pairs = granshear_compare::seed_pairs(current, other)?;
    let d: Vec<f64> = pairs.iter().map(|&(i, j)| mc[i] - mo[j]).collect();
    let e = ensemble_estimate(&d)?;
    Some((e.mean, e.se, e.df))
}

/// Mean of seed means with the between-seed standard error (df = m - 1).
fn ensemble_estimate(x: &[f64]) -> Option<MeanEstimate> {
    if x.len() < 2 {
        return None;
    }
    let m = x.len() as f64;
    let mean = x.iter().sum::<f64>() / m;
    let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
    Some(MeanEstimate {
        mean,
        se: sd / m.sqrt(),
        df: m - 1.0,
        sd,
    })
}

/// Judge the steady quantities (the comparator's, with its margins, and with `with_extra` the
/// gate's own) on the seed means over [lo, hi] of strain, except those in `skip` (the gate
/// scene's `skip`). Quantities that one side does not measure (NaN columns of a peer) are left
/// out.
#[allow(clippy::too_many_arguments)]
pub fn judge_quantities(
    spec: &GateSpec,
    current: &[Run],
    other: &[Run],
    lo: f64,
    hi: f64,
    with_extra: bool,
    skip: &[String],
) -> Vec<QuantityResult> {
    let mut list: Vec<(String, Margin, &str)> = COMPARATOR_QUANTITIES
        .iter()
        .filter_map(|n| {
            spec.tolerances
                .margin(n)
                .map(|m| (n.to_string(), *m, "comparator"))
        })
        .collect();
    if with_extra {
        list.extend(spec.file.extra.iter().map(|(n, m)| (n.clone(), *m, "gate")));
    }
    let mut out = Vec::new();
    for (name, margin, from) in list {
        if skip.contains(&name) {
            continue;
        }
        let Some(q) = Quantity::from_name(&name) else {
            continue;
        };
        let (mc, mo) = (run_means(current, q, lo, hi), run_means(other, q, lo, hi));
        let (Some(a), Some(b)) = (ensemble_estimate(&mc), ensemble_estimate(&mo)) else {
            continue;
        };
        let m = margin.at(0.5 * (a.mean + b.mean));
        let paired = paired_estimate(current, other, &mc, &mo);
        let e = match paired {
            Some((diff, se, df)) => tost_diff(diff, se, df, m, spec.tolerances.alpha),
            None => tost(&a, &b, m, spec.tolerances.alpha),
        };
        out.push(QuantityResult {
            paired: paired.is_some(),
            quantity: name,
            margin_from: from.into(),
            required: margin.required,
            verdict: e.verdict,
            current: a,
            other: b,
            equivalence: e,
        });
    }
    out
}

/// MSER-5 on the ensemble mean (sample by sample over the common length) of Z and p*.
pub fn ensemble_steady(runs: &[Run], steady_from: f64) -> Vec<SteadyCheck> {
    let n = runs.iter().map(|r| r.samples.len()).min().unwrap_or(0);
    let mut out = Vec::new();
    if runs.is_empty() || n < 20 {
        return out;
    }
    for q in [Quantity::Z, Quantity::P] {
        let x: Vec<f64> = (0..n)
            .map(|k| runs.iter().map(|r| q.of(&r.samples[k])).sum::<f64>() / runs.len() as f64)
            .collect();
        if let Some(m) = mser5(&x) {
            let strain = runs[0].samples[m.truncate.min(n - 1)].strain;
            out.push(SteadyCheck {
                quantity: q.name().into(),
                mser_strain: strain,
                detected: m.detected,
                ok: m.detected && strain <= steady_from + 1e-9,
            });
        }
    }
    out
}

/// Re-shear the stored specimen for the horizon and compare with the baseline series.
pub fn check_trajectory(
    spec: &GateSpec,
    scene: &Scene,
    base_dir: &Path,
    base_samples: &[Sample],
    inject: Option<Injection>,
    perturb: Option<&dyn Fn(&mut Specimen)>,
) -> Result<TrajectoryResult, GateError> {
    check_trajectory_on(spec, scene, base_dir, base_samples, inject, perturb, 1)
}

/// [`check_trajectory`] with the horizon run on `threads` threads.
pub fn check_trajectory_on(
    spec: &GateSpec,
    scene: &Scene,
    base_dir: &Path,
    base_samples: &[Sample],
    inject: Option<Injection>,
    perturb: Option<&dyn Fn(&mut Specimen)>,
    threads: usize,
) -> Result<TrajectoryResult, GateError> {
    let t = &spec.file.trajectory;
    let sp_path = baseline::seed_dir(base_dir, "granshear", t.seed).join("specimen.json");
    let mut sp = Specimen::read(&sp_path)?;
    if let Some(f) = perturb {
        f(&mut sp);
    }
    let mut sc = seed_scene(scene, t.seed, inject);
    let d = sc.derived();
    if d.rate > 0.0 {
        sc.shear.strain = t.steps as f64 * d.rate * d.dt;
    }
    let fail = |note: String| TrajectoryResult {
        seed: t.seed,
        steps: t.steps,
        samples: 0,
        rel_tol: t.rel_tol,
        quantities: Vec::new(),
        pass: false,
        note,
    };
    let samples = match granshear_engine::shear(&sc, &sp, threads.max(1), false) {
        Ok((s, _)) => s,
        Err(e) => return Ok(fail(format!("the horizon run failed: {e}"))),
    };
    let pairs: Vec<(&Sample, &Sample)> = samples
        .iter()
        .filter(|s| s.step <= t.steps)
        .filter_map(|a| {
            base_samples
                .binary_search_by_key(&a.step, |b| b.step)
                .ok()
                .map(|k| (a, &base_samples[k]))
        })
        .collect();
    if pairs.len() < 3 {
        return Ok(fail(format!(
            "only {} samples at common steps within {} steps (the time step or the sampling changed)",
            pairs.len(),
            t.steps
        )));
    }
    let mut qs = Vec::new();
    for name in &t.quantities {
        let Some(q) = Quantity::from_name(name) else {
            continue;
        };
        let scale = pairs
            .iter()
            .map(|(_, b)| q.of(b).abs())
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let mut worst = (0.0f64, 0u64);
        for (a, b) in &pairs {
            let (x, y) = (q.of(a), q.of(b));
            if !x.is_finite() && !y.is_finite() {
                continue;
            }
            let dev = if !(x.is_finite() && y.is_finite()) {
                f64::INFINITY
            } else if scale > 0.0 {
                (x - y).abs() / scale
            } else {
                (x - y).abs()
            };
            if dev > worst.0 || dev.is_nan() {
                worst = (dev, a.step);
            }
        }
        qs.push(TrajectoryQuantity {
            quantity: name.clone(),
            max_rel_dev: worst.0,
            at_step: worst.1,
        });
    }
    let pass = qs.iter().all(|q| q.max_rel_dev <= t.rel_tol);
    Ok(TrajectoryResult {
        seed: t.seed,
        steps: t.steps,
        samples: pairs.len(),
        rel_tol: t.rel_tol,
        quantities: qs,
        pass,
        note: String::new(),
    })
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
    let mut identical = 0;
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Ok(dir) => {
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
            &gs.skip,
        );
        quantity_failures("vs baseline", &steady, &mut failures);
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
    let trajectory =
        check_trajectory_on(spec, scene, &base.dir, &base_traj, inject, None, threads)?;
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
    let mut peers = Vec::new();
    if ok_runs {
        for code in &gs.peers {
            let Some(runs) = base.peers.get(code) else {
                continue;
            };
            let to = common_end(&current, runs);
            let q = judge_quantities(spec, &current, runs, gs.steady_from, to, false, &gs.skip);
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

/// Result of [`accept`]: per scene, what the gate said before the new baseline was stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Accepted {
    pub scene: String,
    pub dir: String,
    pub gate_before: String,
    pub peers: Vec<String>,
}

/// Store the current runs as the new baselines, recording why. `peers`: also run the scenes'
/// peer codes (from the same prepared specimens) and store their ensembles; otherwise stored
/// peer ensembles are kept when the scene is unchanged.
pub fn accept(
    spec: &GateSpec,
    opts: &GateOptions,
    why: &str,
    who: Option<String>,
    peers: bool,
) -> Result<Vec<Accepted>, GateError> {
    let why = why.trim();
    if why.len() < 8 {
        return Err(GateError::Input(format!(
            "--why {why:?}: allowed a reason of at least 8 characters (what changed and why the new physics is right)"
        )));
    }
    if opts.inject.is_some() {
        return Err(GateError::Input(
            "--inject cannot be used with accept: a deliberate fault is never a baseline".into(),
        ));
    }
    let w = workers(spec, opts)?;
    let who = who.unwrap_or_else(baseline::who);
    let commit = granshear_engine::run::git_commit();
    let build = granshear_series::build::build();
    // The tree the binary was built from; the tree now when the build did not record it.
    let dirty = build.git_dirty.unwrap_or_else(baseline::git_dirty);
    let now = baseline::utc_now();
    let mut out = Vec::new();
    for (gs, scene) in spec.file.scene.iter().zip(&spec.scenes) {
        let ts = Instant::now();
        let results = run_ensemble(scene, &gs.seeds, opts, w);
        let mut dirs = Vec::new();
        for (k, r) in results.iter().enumerate() {
            match r {
                Ok(d) => dirs.push((gs.seeds[k], d.clone())),
                Err(e) => {
                    return Err(GateError::Input(format!(
                        "scene {}: {e}; nothing accepted",
                        scene.name
                    )))
                }
            }
        }
        let previous = baseline::load(&spec.baselines, &scene.name)?;
        let gate_before = match &previous {
            None => "no previous baseline".to_string(),
            Some(b) => match stale_check(gs, scene, b) {
                Err(e) => format!("previous baseline not comparable: {e}"),
                Ok(()) => {
                    let r = judge_scene(spec, gs, scene, b, results.clone(), None, ts, 1)?;
                    if r.pass {
                        "pass".into()
                    } else {
                        format!("fail: {}", r.failures.join("; "))
                    }
                }
            },
        };
        let sdir = baseline::scene_dir(&spec.baselines, &scene.name);
        let meta = read_run(&dirs[0].1)?.meta;
        let runs =
            baseline::store_ensemble(&sdir, "granshear", &dirs, Some(spec.file.trajectory.seed))?;
        let gprov = SourceProvenance {
            code: "granshear".into(),
            code_version: meta
                .as_ref()
                .map(|m| m.code_version.clone())
                .unwrap_or_default(),
            git_commit: commit.clone(),
            git_dirty: dirty,
            build: meta.as_ref().and_then(|m| m.build.clone()),
            accepted_at: now.clone(),
            accepted_by: who.clone(),
            why: why.to_string(),
            runs,
        };
        let mut peer_prov = std::collections::BTreeMap::new();
        let mut peer_names = Vec::new();
        for code_name in &gs.peers {
            let code = granshear_peers::Code::from_name(code_name)
                .ok_or_else(|| GateError::Input(format!("unknown peer {code_name:?}")))?;
            if peers {
                let mut pdirs = Vec::new();
                let mut version = String::new();
                for (seed, gdir) in &dirs {
                    let sc = seed_scene(scene, *seed, None);
                    let pout = opts
                        .work
                        .join(&scene.name)
                        .join(format!("{code_name}-seed-{seed}"));
                    let m = granshear_peers::run_external(
                        &sc,
                        code,
                        &pout,
                        &granshear_peers::ExternalOptions {
                            from: granshear_peers::StartFrom::Specimen(gdir.join("specimen.json")),
                            progress: false,
                            threads: None,
                            timeout: None,
                            ranks: 1,
                        },
                    )?;
                    version = m.code_version.clone();
                    if opts.progress {
                        eprintln!("gate: {} {code_name} seed {seed} done", scene.name);
                    }
                    pdirs.push((*seed, pout));
                }
                let runs = baseline::store_ensemble(&sdir, code_name, &pdirs, None)?;
                peer_prov.insert(
                    code_name.clone(),
                    SourceProvenance {
                        code: code_name.clone(),
                        code_version: version,
                        git_commit: commit.clone(),
                        git_dirty: dirty,
                        build: Some(build.clone()),
                        accepted_at: now.clone(),
                        accepted_by: who.clone(),
                        why: why.to_string(),
                        runs,
                    },
                );
                peer_names.push(format!("{code_name} (new)"));
            } else if let Some(prev) = previous
                .as_ref()
                .filter(|b| {
                    b.provenance.scene_hash == scene.hash() && b.provenance.seeds == gs.seeds
                })
                .and_then(|b| b.provenance.peers.get(code_name))
            {
                peer_prov.insert(code_name.clone(), prev.clone());
                peer_names.push(format!("{code_name} (kept from {})", prev.accepted_at));
            }
        }
        let prov = Provenance {
            scene: scene.name.clone(),
            scene_file: gs.file.display().to_string(),
            scene_hash: scene.hash(),
            seeds: gs.seeds.clone(),
            trajectory_seed: spec.file.trajectory.seed,
            granshear: gprov,
            peers: peer_prov,
        };
        baseline::write_provenance(&sdir, &prov)?;
        baseline::append_history(
            &sdir,
            &HistoryEntry {
                accepted_at: now.clone(),
                accepted_by: who.clone(),
                why: why.to_string(),
                code: "granshear".into(),
                git_commit: commit.clone(),
                git_dirty: dirty,
                scene_hash: scene.hash(),
                seeds: gs.seeds.clone(),
                gate_before: gate_before.clone(),
            },
        )?;
        out.push(Accepted {
            scene: scene.name.clone(),
            dir: sdir.display().to_string(),
            gate_before,
            peers: peer_names,
        });
    }
    Ok(out)
}

fn pm(e: &MeanEstimate) -> String {
    format!("{:.5e} +- {:.1e}", e.mean, e.se)
}

fn quantity_rows(s: &mut String, other: &str, q: &[QuantityResult]) {
    let _ = writeln!(
        s,
        "  {:<22} {:<23} {:<23} {:<34} {:>10}  verdict",
        "quantity", "current", other, "diff [90% CI]", "margin"
    );
    for r in q {
        let e = &r.equivalence;
        let _ = writeln!(
            s,
            "  {:<22} {:<23} {:<23} {:<34} {:>10.3e}  {}{}{}",
            format!("{} ({})", r.quantity, r.margin_from),
            pm(&r.current),
            pm(&r.other),
            format!("{:+.3e} [{:+.3e}, {:+.3e}]", e.diff, e.ci_lo, e.ci_hi),
            e.margin,
            r.verdict.name(),
            if r.paired { " (seed-paired)" } else { "" },
            if r.required { "" } else { " (not required)" }
        );
    }
}

impl GateReport {
    /// A readable table of every check and what failed.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "granshear gate {} (engine commit {}){}",
            self.gate,
            &self.git_commit[..self.git_commit.len().min(12)],
            self.injected
                .as_ref()
                .map(|i| format!(", DELIBERATE FAULT INJECTED: {i}"))
                .unwrap_or_default()
        );
        if let Some(b) = &self.build {
            let _ = writeln!(s, "build: {}", b.summary());
        }
        for (k, sc) in self.scenes.iter().enumerate() {
            if k > 0 && self.scenes[k - 1].scene == sc.scene {
                // The same scene on another code path: the baseline was named above.
                let _ = writeln!(
                    s,
                    "\nscene {}{} (same baseline)",
                    sc.scene,
                    sc.path
                        .map(|p| format!(" on {}", p.describe()))
                        .unwrap_or_default()
                );
            } else {
                let _ = writeln!(
                    s,
                    "\nscene {}{} (hash {}, {} seeds) vs baseline accepted {} by {} at commit {}: {:?}",
                    sc.scene,
                    sc.path
                        .map(|p| format!(" on {}", p.describe()))
                        .unwrap_or_default(),
                    sc.scene_hash,
                    sc.seeds.len(),
                    sc.baseline_accepted_at,
                    sc.baseline_accepted_by,
                    &sc.baseline_commit[..sc.baseline_commit.len().min(12)],
                    sc.baseline_why
                );
            }
            let _ = writeln!(
                s,
                "  series byte-identical to the baseline: {}/{}{}",
                sc.identical,
                sc.seeds.len(),
                sc.same_bits_as_widest
                    .map(|k| format!(
                        "; to the widest SIMD level's at this thread count: {k}/{}",
                        sc.seeds.len()
                    ))
                    .unwrap_or_default()
            );
            let checks = sc
                .steady_check
                .iter()
                .map(|c| {
                    format!(
                        "{} {:.3}{}",
                        c.quantity,
                        c.mser_strain,
                        if c.ok { "" } else { " (LATE)" }
                    )
                })
                .collect::<Vec<_>>()
                .join(", ");
            let _ = writeln!(
                s,
                "  steady means over strain [{:.3}, {:.3}]; MSER-5 end of transient of the ensemble mean: {}",
                sc.steady_from, sc.steady_to, checks
            );
            quantity_rows(&mut s, "baseline", &sc.steady);
            if let Some(c) = &sc.comparator {
                let o = &c.onset;
                let _ = writeln!(
                    s,
                    "  onset (Z crosses {}): current {:?}, baseline {:?}: {}",
                    o.zc,
                    o.a.state,
                    o.b.state,
                    o.verdict.name()
                );
                let _ = writeln!(
                    s,
                    "  (comparator's own MSER steady verdicts, information only: {}; steady from strain {:.3}{})",
                    c.steady
                        .iter()
                        .filter(|r| r.required)
                        .map(|r| format!("{} {}", r.quantity, r.verdict.name()))
                        .collect::<Vec<_>>()
                        .join(", "),
                    c.steady_start,
                    if c.steady_detected { "" } else { ", MSER-5 at its search bound in some run" }
                );
            }
            if let Some(e) = &sc.comparator_error {
                let _ = writeln!(s, "  comparator: unusable input: {e}");
            }
            if let Some(t) = &sc.trajectory {
                let devs = t
                    .quantities
                    .iter()
                    .map(|q| format!("{} {:.1e}", q.quantity, q.max_rel_dev))
                    .collect::<Vec<_>>()
                    .join(", ");
                let _ = writeln!(
                    s,
                    "  trajectory: {} steps from the seed-{} specimen, {} samples, max rel. deviation {} (tol {:.0e}): {}{}",
                    t.steps,
                    t.seed,
                    t.samples,
                    if devs.is_empty() { "-".into() } else { devs },
                    t.rel_tol,
                    if t.pass { "reproduced" } else { "DIFFERS" },
                    if t.note.is_empty() { String::new() } else { format!(" ({})", t.note) }
                );
            }
            for p in &sc.peers {
                let _ = writeln!(s, "  vs stored {} ensemble ({} runs):", p.code, p.runs);
                quantity_rows(&mut s, &p.code, &p.steady);
                if let Some(e) = &p.error {
                    let _ = writeln!(s, "  vs {}: {e}", p.code);
                }
            }
            for n in &sc.notes {
                let _ = writeln!(s, "  note: {n}");
            }
            let _ = writeln!(
                s,
                "  scene {}{}: {} ({:.1} s){}",
                sc.scene,
                sc.path
                    .map(|p| format!(" on {}", p.describe()))
                    .unwrap_or_default(),
                if sc.pass { "PASS" } else { "FAIL" },
                sc.wall_s,
                if sc.failures.is_empty() {
                    String::new()
                } else {
                    format!("\n    - {}", sc.failures.join("\n    - "))
                }
            );
        }
        let mut times: Vec<(KernelPath, f64)> = Vec::new();
        for sc in &self.scenes {
            if let Some(p) = sc.path {
                match times.iter_mut().find(|(q, _)| *q == p) {
                    Some((_, t)) => *t += sc.wall_s,
                    None => times.push((p, sc.wall_s)),
                }
            }
        }
        if times.len() > 1 {
            let _ = writeln!(
                s,
                "\ncode paths: {}",
                times
                    .iter()
                    .map(|(p, t)| format!("{} {t:.1} s", p.describe()))
                    .collect::<Vec<_>>()
                    .join("; ")
            );
        }
        let _ = writeln!(
            s,
            "\nGATE: {} ({} scene run(s), {:.1} s)",
            if self.pass { "PASS" } else { "FAIL" },
            self.scenes.len(),
            self.wall_s
        );
        s
    }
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
