//! The comparator behind `granshear compare`: do two codes (or two runs, or two ensembles of
//! seeds) agree on a scene, where do they not, and how sure is that?
//!
//! Procedure ([`compare_runs`]):
//! 1. **Align** every run on accumulated strain and keep the common range [max first strain,
//!    min last strain]; cut it into windows of `window` strain (default 0.01, the paper's
//!    Delta gamma) starting at the lower end. No common range, or fewer than
//!    `min_windows` windows, is unusable input.
//! 2. **Transient** on the windows (Z, p*, T*, mu_eff = sxz/p): pointwise bands per side (a single
//!    run: window mean +- `band_sigmas` window standard deviations, the window spread; several
//!    runs: mean of the run means +- t(0.975, m-1) sd/sqrt(m), the seed ensemble); for a single
//!    run the window spread is combined in quadrature with the spread of that run's steady
//!    window means, the slow fluctuations a single seed cannot average out; a window is
//!    "within" when the two means differ by less than both half-widths plus the steady margin. The
//!    **solidification onset** is the strain where the window-mean Z first crosses Z_c from
//!    below, interpolated between window centres; its standard uncertainty is half the strain
//!    between the first crossings of Z_c by (window mean + window sd) and (window mean - window
//!    sd), combined in quadrature with the window quantisation w/sqrt(12) (and with the seed
//!    spread for ensembles).
//!    Informational **events** ([`EventResult`]): the strain where window sigma_p/p first falls
//!    below the fluid/solid threshold (`onset.fluid_rel_sigma_p`), compared like the onset.
//! 3. **Steady state**: where it starts is [`SteadyStart`]: by default (`per-run`) each run from
//!    its own MSER-5 truncation strain (the larger of Z's and p*'s), so one slow seed of an
//!    ensemble does not shorten every other run; `common`: the largest truncation over all runs,
//!    both sides over the same strain range; `from X`: a declared strain X (the suites' `steady_from`),
//!    with MSER-5 run on the part after X only as a check that it is steady. A run whose MSER-5
//!    minimum sits at its search bound is "not detected"; the steady verdicts cannot be "agree"
//!    when that happens to a single run, or to a majority of an ensemble (>= 3 seeds) or of a
//!    side under a declared start. Per run: block-averaged (Flyvbjerg-Petersen)
//!    mean and standard error, df = blocks at the chosen blocking level - 1. Per side: the
//!    average of the run means (the seed is the unit), standard error from the runs' errors,
//!    replaced by the between-run spread of the run means / sqrt(runs), df = runs - 1, when that
//!    is larger and there are at least 2 runs (the spread of the run means holds both the
//!    specimen-to-specimen scatter and each run's own error). Fluctuation levels sigma/mean are the per-window values over
//!    the steady windows, treated the same way.
//! 4. **Decision** per quantity by TOST at the tolerances' alpha with margin
//!    max(abs, rel * |mean of the two means|) (see [`crate::stats::equivalence`]). When both
//!    sides are ensembles of the same >= 3 seeds (run.json `seed`), the runs are **paired** by
//!    seed (the suites shear every code from the same prepared specimen of a seed, and a
//!    specimen's structure can outlive the transient): the difference is the mean of the per-seed
//!    differences, its standard error the larger of the within-run errors combined and the
//!    spread of the differences / sqrt(m), with df = m - 1 when the spread sets it. "agree" is
//!    downgraded to "inconclusive" when a blocking estimate found no plateau (the standard error
//!    is then not trustworthy), and so is "differ" unless the difference still exceeds the margin
//!    with each side's standard error replaced by its worst case, the sample standard deviation
//!    / sqrt(runs) (the error of a mean never exceeds the spread of the values it averages): an
//!    underestimated error must not turn slow noise into a failure. The overall verdict: "differ" if any required quantity differs,
//!    else "inconclusive" if any required quantity is inconclusive or not measured by a side
//!    (empty column: not shown is not agreement), else "agree".
//!
//! Effect sizes: `rel_diff` = (a - b) / |mean of the means|; `effect_size` = (a - b) / pooled
//! sample standard deviation (Cohen's d: how many fluctuation widths apart the means are).

use crate::stats::{
    self, crossing::first_upward_crossing, equivalence::t_quantile, mser5, tost, tost_diff,
    Equivalence, MeanEstimate, Verdict,
};
use crate::tolerances::{Margin, Tolerances, CONTACT_QUANTITIES, STEADY_QUANTITIES};
use crate::CompareError;
use granshear_series::{Quantity, Run, Sample};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

mod align;
mod onset;
mod render;
mod steady;
mod transient;

use align::*;
use onset::*;
use steady::*;
pub use steady::{pairs_by_seed, seed_pairs};
use transient::*;

/// Where the steady state starts (see the module docs, step 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SteadyStart {
    /// Each run from its own MSER-5 truncation strain.
    #[default]
    PerRun,
    /// Every run from the largest MSER-5 truncation strain over all runs of both sides.
    Common,
    /// Every run from this accumulated strain (dimensionless); MSER-5 checks the rest is steady.
    From(f64),
}

impl SteadyStart {
    /// Short description for reports.
    pub fn describe(&self) -> String {
        match self {
            SteadyStart::PerRun => "per run, MSER-5".into(),
            SteadyStart::Common => "common, largest MSER-5 truncation".into(),
            SteadyStart::From(x) => format!("declared, strain >= {x}"),
        }
    }
}

/// Options of a comparison (the tolerances are passed separately).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompareOptions {
    /// Strain window for resampling (> 0; default 0.01).
    pub window: f64,
    /// Z_c for the onset; `None` takes the tolerances' `onset.zc`.
    pub zc: Option<f64>,
    /// Accept runs whose run.json says `complete = false` (partial series).
    pub allow_incomplete: bool,
    /// Fewest common windows for a usable comparison (default 10).
    pub min_windows: usize,
    /// Labels of the two sides in reports (default "A", "B").
    pub label_a: String,
    pub label_b: String,
    /// Where the steady state starts.
    #[serde(default)]
    pub steady_start: SteadyStart,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            window: 0.01,
            zc: None,
            allow_incomplete: false,
            min_windows: 10,
            label_a: "A".into(),
            label_b: "B".into(),
            steady_start: SteadyStart::PerRun,
        }
    }
}

/// Provenance of one input run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    pub path: String,
    pub code: Option<String>,
    pub code_version: Option<String>,
    pub git_commit: Option<String>,
    pub scene_hash: Option<String>,
    pub seed: Option<u64>,
    pub samples: usize,
    pub strain_lo: f64,
    pub strain_hi: f64,
    /// Strain where MSER-5 put the end of the transient, max over Z and p* (searched after the
    /// declared start under [`SteadyStart::From`]).
    pub mser_strain: f64,
    pub mser_detected: bool,
    /// Strain from which this run's steady values were taken.
    #[serde(default)]
    pub steady_from: f64,
}

/// One side's steady estimate of a quantity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SideEstimate {
    pub mean: f64,
    pub se: f64,
    pub df: f64,
    /// Sample standard deviation (root mean square over runs).
    pub sd: f64,
    /// Values used (samples, or windows for fluctuation levels), summed over runs.
    pub n: usize,
    /// Effective sample size, summed over runs.
    pub ess: f64,
    pub runs: usize,
    /// True when every run's blocking reached its plateau, or the side has at least 3 runs.
    pub plateau: bool,
    /// True when the between-run spread set the standard error.
    pub between_runs: bool,
}

/// Steady-state comparison of one quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SteadyResult {
    pub quantity: String,
    pub required: bool,
    pub verdict: Verdict,
    pub a: Option<SideEstimate>,
    pub b: Option<SideEstimate>,
    pub equivalence: Option<Equivalence>,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub rel_diff: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub effect_size: f64,
    /// True when the decision used seed-paired differences (see the module docs, step 4).
    #[serde(default)]
    pub paired: bool,
    pub notes: Vec<String>,
}

/// Onset state of one run or side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnsetState {
    /// Z crosses Z_c from below inside the common range.
    Crosses,
    /// Z stays below Z_c over the common range (fluid throughout).
    Never,
    /// Z is at or above Z_c in the first window (solid from the start).
    FromStart,
    /// Runs of one side disagree among themselves.
    Mixed,
}

/// One side's solidification onset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OnsetSide {
    pub state: OnsetState,
    /// Onset strain (side mean) when `state` is `Crosses`.
    pub strain: Option<f64>,
    /// Its standard uncertainty.
    pub se: Option<f64>,
    pub per_run: Vec<Option<f64>>,
}

/// Solidification-onset comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OnsetResult {
    pub zc: f64,
    pub required: bool,
    pub a: OnsetSide,
    pub b: OnsetSide,
    pub verdict: Verdict,
    pub equivalence: Option<Equivalence>,
    pub note: String,
}

/// Another transient event (informational): the strain at which a window curve first crosses a
/// level, compared like the onset. Today: "p_fluctuation_drop", window sigma_p/p first falling
/// below the fluid/solid threshold (the paper's signature of solidification, 1e-1 -> 1e-3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventResult {
    pub name: String,
    pub level: f64,
    pub a: OnsetSide,
    pub b: OnsetSide,
    pub verdict: Verdict,
    pub equivalence: Option<Equivalence>,
    pub note: String,
}

/// Transient comparison of one quantity over the common windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransientResult {
    pub quantity: String,
    pub required: bool,
    pub verdict: Verdict,
    pub windows: usize,
    pub within: usize,
    pub share_within: f64,
    /// Strain intervals [lo, hi) where the bands do not overlap (merged, first 20).
    pub outside: Vec<(f64, f64)>,
    /// Largest |a - b| / (half_a + half_b + margin) and the window centre where it occurs.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub worst_ratio: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub worst_strain: f64,
}

/// Band of one side on one window: centre, half-width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Band {
    pub mean: f64,
    pub half: f64,
}

/// Full result of a comparison (serialisable; `render_text` for people).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub label_a: String,
    pub label_b: String,
    pub runs_a: Vec<RunInfo>,
    pub runs_b: Vec<RunInfo>,
    pub strain_lo: f64,
    pub strain_hi: f64,
    pub window: f64,
    pub n_windows: usize,
    /// Latest strain from which a run's steady values were taken (all runs from here on
    /// under `common` and `from`; see `runs_*[i].steady_from` under `per-run`).
    pub steady_start: f64,
    /// How the steady start was chosen ([`SteadyStart::describe`]).
    #[serde(default)]
    pub steady_mode: String,
    pub steady_detected: bool,
    pub alpha: f64,
    pub steady: Vec<SteadyResult>,
    pub onset: OnsetResult,
    /// Other transient events (informational, never in the verdict).
    #[serde(default)]
    pub events: Vec<EventResult>,
    pub transient: Vec<TransientResult>,
    /// Window centres and bands of Z for both sides (for plots).
    pub z_curve: Vec<(f64, Option<Band>, Option<Band>)>,
    pub verdict: Verdict,
    pub notes: Vec<String>,
}

impl Comparison {
    /// True when every required quantity agrees.
    pub fn agree(&self) -> bool {
        self.verdict == Verdict::Agree
    }

    /// Verdict of a steady quantity by name.
    pub fn steady_verdict(&self, quantity: &str) -> Option<Verdict> {
        self.steady
            .iter()
            .find(|s| s.quantity == quantity)
            .map(|s| s.verdict)
    }

    /// Required quantities that did not agree ("Z", "p", "onset", ...), not measured ones too.
    pub fn failures(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .steady
            .iter()
            .filter(|s| {
                s.required
                    && matches!(
                        s.verdict,
                        Verdict::Differ | Verdict::Inconclusive | Verdict::NotMeasured
                    )
            })
            .map(|s| format!("{} ({})", s.quantity, s.verdict.name()))
            .collect();
        if self.onset.required
            && matches!(self.onset.verdict, Verdict::Differ | Verdict::Inconclusive)
        {
            out.push(format!("onset ({})", self.onset.verdict.name()));
        }
        for t in &self.transient {
            if t.required && t.verdict == Verdict::Differ {
                out.push(format!("transient {} (differ)", t.quantity));
            }
        }
        out
    }
}

/// Compare two sides (each one run or an ensemble of runs of the same scene). Errors are unusable
/// input (exit code 2 in the CLI): empty sides, incomplete runs, no common strain range, too few
/// common windows, a bad window.
pub fn compare_runs(
    a: &[Run],
    b: &[Run],
    tol: &Tolerances,
    opts: &CompareOptions,
) -> Result<Comparison, CompareError> {
    if !(opts.window.is_finite() && opts.window > 0.0) {
        return Err(CompareError::Input(format!(
            "window = {}: allowed range is (0, inf) in strain",
            opts.window
        )));
    }
    check_runs(&opts.label_a, a, opts)?;
    check_runs(&opts.label_b, b, opts)?;
    let all: Vec<&Run> = a.iter().chain(b).collect();
    let lo = all
        .iter()
        .map(|r| r.samples[0].strain)
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = all
        .iter()
        .map(|r| r.samples[r.samples.len() - 1].strain)
        .fold(f64::INFINITY, f64::min);
    let ranges = || {
        all.iter()
            .map(|r| {
                format!(
                    "{} covers [{}, {}]",
                    r.dir.display(),
                    r.samples[0].strain,
                    r.samples[r.samples.len() - 1].strain
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return Err(CompareError::NoOverlap { detail: ranges() });
    }
    let w = opts.window;
    let nw = ((hi - lo) / w + 1e-9).floor() as usize;
    if nw < opts.min_windows.max(1) {
        return Err(CompareError::Input(format!(
            "the common strain range [{lo}, {hi}] holds only {nw} windows of {w}; at least {} are needed ({})",
            opts.min_windows.max(1),
            ranges()
        )));
    }
    let grid = (lo, hi, w, nw);
    let mut notes = Vec::new();
    let from = match opts.steady_start {
        SteadyStart::From(x) => {
            if !(x.is_finite() && x >= 0.0 && x < hi) {
                return Err(CompareError::Input(format!(
                    "steady start = {x}: allowed range is [0, {hi}) in strain (before the end of the common range)"
                )));
            }
            x.max(lo)
        }
        _ => lo,
    };
    let infos =
        |runs: &[Run]| -> Vec<RunInfo> { runs.iter().map(|r| run_info(r, from, hi)).collect() };
    let mut runs_a = infos(a);
    let mut runs_b = infos(b);
    let common = runs_a
        .iter()
        .chain(&runs_b)
        .map(|r| r.mser_strain)
        .fold(lo, f64::max);
    for r in runs_a.iter_mut().chain(runs_b.iter_mut()) {
        r.steady_from = match opts.steady_start {
            SteadyStart::PerRun => r.mser_strain,
            SteadyStart::Common => common,
            SteadyStart::From(_) => from,
        };
    }
    let starts_a: Vec<f64> = runs_a.iter().map(|r| r.steady_from).collect();
    let starts_b: Vec<f64> = runs_b.iter().map(|r| r.steady_from).collect();
    let steady_start = starts_a.iter().chain(&starts_b).copied().fold(lo, f64::max);
    let steady_detected = runs_a.iter().chain(&runs_b).all(|r| r.mser_detected);
    // Under a declared start MSER-5 is a check, and an ensemble of >= 3 seeds may lose a run or
    // so to a slow fluctuation at the end without the steady state being in doubt: a side whose
    // majority fails is not steady. A side of one or two runs without a declared start needs
    // every run to pass.
    let failing = |runs: &[RunInfo]| runs.iter().filter(|r| !r.mser_detected).count();
    let side_ok = |runs: &[RunInfo]| match (opts.steady_start, runs.len()) {
        (SteadyStart::From(_), _) | (_, 3..) => 2 * failing(runs) <= runs.len(),
        _ => failing(runs) == 0,
    };
    let steady_ok = side_ok(&runs_a) && side_ok(&runs_b);
    if !steady_detected && steady_ok {
        notes.push(format!(
            "MSER-5 found no steady state in {} of {} runs (A) and {} of {} (B): a minority of an ensemble, reported only",
            failing(&runs_a),
            runs_a.len(),
            failing(&runs_b),
            runs_b.len()
        ));
    } else if !steady_ok {
        notes.push("MSER-5 found no steady state in at least one run (truncation at the search bound): steady verdicts cannot be 'agree'".into());
    }
    // Seeds change the scene hash: compare the sets of hashes of the two sides.
    let hash_set = |runs: &[RunInfo]| -> Vec<String> {
        let mut h: Vec<String> = runs.iter().filter_map(|r| r.scene_hash.clone()).collect();
        h.sort();
        h.dedup();
        h
    };
    let (ha, hb) = (hash_set(&runs_a), hash_set(&runs_b));
    if !ha.is_empty() && !hb.is_empty() && ha != hb {
        notes.push("the two sides come from different scene hashes (deliberate for fault injection; otherwise check the inputs)".into());
    }
    let pairs = seed_pairs(a, b);

    // Steady state.
    let mut steady = Vec::new();
    for name in STEADY_QUANTITIES.into_iter().chain(CONTACT_QUANTITIES) {
        let Some(margin) = tol.margin(name) else {
            continue;
        };
        let mut qnotes = Vec::new();
        let ea = run_estimates(a, name, &starts_a, grid, &opts.label_a, &mut qnotes);
        let eb = run_estimates(b, name, &starts_b, grid, &opts.label_b, &mut qnotes);
        let (sa, sb) = (ea.as_deref().map(combine), eb.as_deref().map(combine));
        let paired = match (&pairs, &ea, &eb) {
            (Some(p), Some(ea), Some(eb)) => Some(paired_diff(ea, eb, p)),
            _ => None,
        };
        let mut r = judge_steady(name, margin, sa, sb, tol.alpha, paired, qnotes);
        if !steady_ok && r.verdict == Verdict::Agree {
            r.verdict = Verdict::Inconclusive;
        }
        steady.push(r);
    }

    // Transient.
    let mut transient = Vec::new();
    let mut z_curve = Vec::new();
    for name in ["Z", "p", "T", "mu_eff"] {
        let ba = side_bands(a, name, grid, tol.transient.band_sigmas, &starts_a);
        let bb = side_bands(b, name, grid, tol.transient.band_sigmas, &starts_b);
        if name == "Z" {
            z_curve = (0..nw)
                .map(|k| (lo + (k as f64 + 0.5) * w, ba[k], bb[k]))
                .collect();
        }
        let margin = tol.margin(name).copied().unwrap_or(Margin {
            rel: 0.0,
            abs: 0.0,
            required: false,
        });
        let mut windows_n = 0;
        let mut within = 0;
        let mut outside: Vec<(f64, f64)> = Vec::new();
        let mut worst = (0.0f64, f64::NAN);
        for k in 0..nw {
            let (Some(x), Some(y)) = (ba[k], bb[k]) else {
                continue;
            };
            windows_n += 1;
            let allow = x.half + y.half + margin.at(0.5 * (x.mean + y.mean));
            let dev = (x.mean - y.mean).abs();
            let ratio = if allow > 0.0 {
                dev / allow
            } else if dev > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            if ratio > worst.0 || worst.1.is_nan() {
                worst = (ratio, lo + (k as f64 + 0.5) * w);
            }
            if ratio <= 1.0 {
                within += 1;
            } else {
                let (s0, s1) = (lo + k as f64 * w, lo + (k + 1) as f64 * w);
                match outside.last_mut() {
                    Some(last) if (last.1 - s0).abs() < 1e-9 * w => last.1 = s1,
                    _ => outside.push((s0, s1)),
                }
            }
        }
        if windows_n == 0 {
            continue; // not measured by one side
        }
        outside.truncate(20);
        let share = within as f64 / windows_n as f64;
        transient.push(TransientResult {
            quantity: name.into(),
            required: tol.transient.required,
            verdict: if share >= tol.transient.min_share {
                Verdict::Agree
            } else {
                Verdict::Differ
            },
            windows: windows_n,
            within,
            share_within: share,
            outside,
            worst_ratio: worst.0,
            worst_strain: worst.1,
        });
    }

    // Onset.
    let zc = opts.zc.unwrap_or(tol.onset.zc);
    let oa = onset_side(a, zc, grid);
    let ob = onset_side(b, zc, grid);
    let onset = judge_onset(oa, ob, zc, tol, lo, hi, w);
    let thr = tol.onset.fluid_rel_sigma_p;
    let da = event_side(a, -thr, grid, &|r: &Run| neg_rel_sigma_p(r, grid));
    let db = event_side(b, -thr, grid, &|r: &Run| neg_rel_sigma_p(r, grid));
    let d = judge_onset(da, db, -thr, tol, lo, hi, w);
    let events = vec![EventResult {
        name: "p_fluctuation_drop".into(),
        level: thr,
        a: d.a,
        b: d.b,
        verdict: d.verdict,
        equivalence: d.equivalence,
        note: d
            .note
            .replace("reaches Zc", "falls below the threshold")
            .replace("crosses Zc", "falls below the threshold")
            .replace(
                "below Zc throughout",
                "above the threshold throughout (fluid)",
            )
            .replace(
                "above Zc from the start",
                "below the threshold from the start (solid)",
            )
            .replace("at or above Zc", "below the threshold"),
    }];

    let mut required: Vec<Verdict> = steady
        .iter()
        .filter(|s| s.required)
        .map(|s| s.verdict)
        .collect();
    if onset.required {
        required.push(onset.verdict);
    }
    required.extend(transient.iter().filter(|t| t.required).map(|t| t.verdict));
    // A required quantity that one side does not measure is not shown to agree.
    let verdict = if required.contains(&Verdict::Differ) {
        Verdict::Differ
    } else if required
        .iter()
        .any(|v| matches!(v, Verdict::Inconclusive | Verdict::NotMeasured))
    {
        Verdict::Inconclusive
    } else {
        Verdict::Agree
    };
    Ok(Comparison {
        label_a: opts.label_a.clone(),
        label_b: opts.label_b.clone(),
        runs_a,
        runs_b,
        strain_lo: lo,
        strain_hi: hi,
        window: w,
        n_windows: nw,
        steady_start,
        steady_mode: opts.steady_start.describe(),
        steady_detected,
        alpha: tol.alpha,
        steady,
        onset,
        events,
        transient,
        z_curve,
        verdict,
        notes,
    })
}

/// Outcome of [`agreement_study`]: how often independent pairs of one scene are judged "agree".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgreementStudy {
    pub pairs: usize,
    pub agree: usize,
    pub differ: usize,
    pub inconclusive: usize,
    /// agree / pairs: one minus the false-alarm rate when the pairs are truly equivalent.
    pub share_agree: f64,
    /// For every pair that did not agree: its index and the failing quantities.
    pub failures: Vec<(usize, Vec<String>)>,
}

/// Compare many independent pairs (e.g. 10 seed pairs of one scene) and count the verdicts: the
/// false-alarm measurement of the gate. Errors on the first unusable pair.
pub fn agreement_study(
    pairs: &[(Vec<Run>, Vec<Run>)],
    tol: &Tolerances,
    opts: &CompareOptions,
) -> Result<AgreementStudy, CompareError> {
    let mut s = AgreementStudy {
        pairs: pairs.len(),
        agree: 0,
        differ: 0,
        inconclusive: 0,
        share_agree: f64::NAN,
        failures: Vec::new(),
    };
    for (k, (a, b)) in pairs.iter().enumerate() {
        let c = compare_runs(a, b, tol, opts)?;
        match c.verdict {
            Verdict::Agree => s.agree += 1,
            Verdict::Differ => s.differ += 1,
            _ => s.inconclusive += 1,
        }
        if !c.agree() {
            s.failures.push((k, c.failures()));
        }
    }
    if !pairs.is_empty() {
        s.share_agree = s.agree as f64 / pairs.len() as f64;
    }
    Ok(s)
}
