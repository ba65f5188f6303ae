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
//!    else "inconclusive" if any required quantity is inconclusive, else "agree".
//!
//! Effect sizes: `rel_diff` = (a - b) / |mean of the means|; `effect_size` = (a - b) / pooled
//! sample standard deviation (Cohen's d: how many fluctuation widths apart the means are).

use crate::stats::{
    self, crossing::first_upward_crossing, equivalence::t_quantile, mser5, tost, tost_diff,
    Equivalence, MeanEstimate, Verdict,
};
use crate::tolerances::{Margin, Tolerances, STEADY_QUANTITIES};
use crate::CompareError;
use granshear_series::{Quantity, Run, Sample};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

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

    /// Required quantities that did not agree ("Z", "p", "onset", ...).
    pub fn failures(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .steady
            .iter()
            .filter(|s| s.required && matches!(s.verdict, Verdict::Differ | Verdict::Inconclusive))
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

    /// A text table for people.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let side = |runs: &[RunInfo]| {
            let codes: Vec<String> = runs
                .iter()
                .map(|r| r.code.clone().unwrap_or_else(|| "?".into()))
                .collect();
            format!("{} run(s): {}", runs.len(), codes.join(","))
        };
        let _ = writeln!(
            s,
            "granshear compare: {} [{}] vs {} [{}]",
            self.label_a,
            side(&self.runs_a),
            self.label_b,
            side(&self.runs_b)
        );
        let _ = writeln!(
            s,
            "common strain [{:.4}, {:.4}], {} windows of {}; steady state from strain {} ({}{}); TOST alpha {} ({}% CI)",
            self.strain_lo,
            self.strain_hi,
            self.n_windows,
            self.window,
            {
                let all: Vec<f64> = self.runs_a.iter().chain(&self.runs_b).map(|r| r.steady_from).collect();
                let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
                if (self.steady_start - lo).abs() > 1e-9 {
                    format!("{lo:.4} .. {:.4}", self.steady_start)
                } else {
                    format!("{:.4}", self.steady_start)
                }
            },
            self.steady_mode,
            if self.steady_detected { "" } else { ", NOT detected in every run" },
            self.alpha,
            ((1.0 - 2.0 * self.alpha) * 100.0).round()
        );
        let _ = writeln!(
            s,
            "{:<12} {:>12} {:>10} {:>12} {:>10} {:>8} {:>7} {:>25} {:>10}  verdict",
            "steady", "mean A", "se A", "mean B", "se B", "rel diff", "d", "CI of A-B", "margin"
        );
        for r in &self.steady {
            match (&r.a, &r.b, &r.equivalence) {
                (Some(a), Some(b), Some(e)) => {
                    let _ = writeln!(
                        s,
                        "{:<12} {:>12.5e} {:>10.2e} {:>12.5e} {:>10.2e} {:>+8.3} {:>+7.2} {:>25} {:>10.3e}  {}{}",
                        r.quantity,
                        a.mean,
                        a.se,
                        b.mean,
                        b.se,
                        r.rel_diff,
                        r.effect_size,
                        format!("[{:+.3e}, {:+.3e}]", e.ci_lo, e.ci_hi),
                        e.margin,
                        r.verdict.name(),
                        if r.required { "" } else { " (info)" }
                    );
                }
                _ => {
                    let _ = writeln!(s, "{:<12} {:>101}  {}", r.quantity, "", r.verdict.name());
                }
            }
            for n in &r.notes {
                let _ = writeln!(s, "    note: {n}");
            }
        }
        let o = &self.onset;
        let fmt_side = |x: &OnsetSide| match (x.state, x.strain, x.se) {
            (OnsetState::Crosses, Some(v), Some(u)) => format!("{v:.4} +- {u:.4}"),
            (OnsetState::Never, _, _) => "never".into(),
            (OnsetState::FromStart, _, _) => "from the start".into(),
            (OnsetState::Mixed, _, _) => "mixed over runs".into(),
            (OnsetState::Crosses, _, _) => "crosses (no estimate)".into(),
        };
        let _ = writeln!(
            s,
            "onset (Z first crosses Zc = {}): A {}, B {}{}  {}{}",
            o.zc,
            fmt_side(&o.a),
            fmt_side(&o.b),
            o.equivalence
                .map(|e| format!(
                    "; A-B in [{:+.4}, {:+.4}], margin {}",
                    e.ci_lo, e.ci_hi, e.margin
                ))
                .unwrap_or_default(),
            o.verdict.name(),
            if o.required { "" } else { " (info)" }
        );
        if !o.note.is_empty() {
            let _ = writeln!(s, "    note: {}", o.note);
        }
        for ev in &self.events {
            let _ = writeln!(
                s,
                "event {} (window sigma_p/p first below {}): A {}, B {}{}  {} (info)",
                ev.name,
                ev.level,
                fmt_side(&ev.a),
                fmt_side(&ev.b),
                ev.equivalence
                    .map(|e| format!(
                        "; A-B in [{:+.4}, {:+.4}], margin {}",
                        e.ci_lo, e.ci_hi, e.margin
                    ))
                    .unwrap_or_default(),
                ev.verdict.name()
            );
            if !ev.note.is_empty() {
                let _ = writeln!(s, "    note: {}", ev.note);
            }
        }
        for t in &self.transient {
            let _ = writeln!(
                s,
                "transient {:<7} {}/{} windows within bands ({:.1}%), worst {:.2}x at strain {:.3}{}  {}{}",
                t.quantity,
                t.within,
                t.windows,
                100.0 * t.share_within,
                t.worst_ratio,
                t.worst_strain,
                if t.outside.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; outside: {}",
                        t.outside
                            .iter()
                            .take(5)
                            .map(|(a, b)| format!("[{a:.3},{b:.3})"))
                            .collect::<Vec<_>>()
                            .join(" ")
                    )
                },
                t.verdict.name(),
                if t.required { "" } else { " (info)" }
            );
        }
        for n in &self.notes {
            let _ = writeln!(s, "note: {n}");
        }
        let _ = writeln!(
            s,
            "VERDICT: {}{}",
            self.verdict.name().to_uppercase(),
            if self.agree() {
                String::new()
            } else {
                format!(" ({})", self.failures().join(", "))
            }
        );
        s
    }
}

/// Value of a named steady quantity in a sample (Z, p, T, mu_eff).
fn value(name: &str, s: &Sample) -> f64 {
    Quantity::from_name(name).map_or(f64::NAN, |q| q.of(s))
}

/// Per-window (mean, sd, n) of a quantity over the grid lo + k w, k < nw (finite values only).
fn windows(
    samples: &[Sample],
    name: &str,
    lo: f64,
    w: f64,
    nw: usize,
) -> Vec<Option<(f64, f64, usize)>> {
    let mut acc: Vec<Vec<f64>> = vec![Vec::new(); nw];
    for s in samples {
        let k = ((s.strain - lo) / w + 1e-9).floor();
        if k < 0.0 || k >= nw as f64 {
            continue;
        }
        let v = value(name, s);
        if v.is_finite() {
            acc[k as usize].push(v);
        }
    }
    acc.into_iter()
        .map(|v| {
            if v.is_empty() {
                return None;
            }
            let n = v.len();
            let m = v.iter().sum::<f64>() / n as f64;
            let sd = if n > 1 {
                (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt()
            } else {
                0.0
            };
            Some((m, sd, n))
        })
        .collect()
}

struct RunEst {
    est: MeanEstimate,
    n: usize,
    ess: f64,
    plateau: bool,
}

fn run_estimate(x: &[f64]) -> Option<RunEst> {
    let b = stats::block_average(x)?;
    Some(RunEst {
        est: MeanEstimate {
            mean: b.mean,
            se: b.se,
            df: b.df(),
            sd: b.variance.sqrt(),
        },
        n: b.n,
        ess: b.ess,
        plateau: b.plateau,
    })
}

/// Combine per-run estimates of one side (see the module docs).
fn combine(runs: &[RunEst]) -> SideEstimate {
    let m = runs.len() as f64;
    let mean = runs.iter().map(|r| r.est.mean).sum::<f64>() / m;
    let sum_v: f64 = runs.iter().map(|r| r.est.se * r.est.se).sum();
    let den: f64 = runs
        .iter()
        .map(|r| (r.est.se * r.est.se).powi(2) / r.est.df)
        .sum();
    let mut se = sum_v.sqrt() / m;
    let mut df = if den > 0.0 {
        sum_v * sum_v / den
    } else {
        runs.iter().map(|r| r.est.df).sum()
    };
    let mut between_runs = false;
    if runs.len() >= 2 {
        let var_means = runs
            .iter()
            .map(|r| (r.est.mean - mean).powi(2))
            .sum::<f64>()
            / (m - 1.0);
        let se_b = (var_means / m).sqrt();
        if se_b > se {
            se = se_b;
            df = m - 1.0;
            between_runs = true;
        }
    }
    SideEstimate {
        mean,
        se,
        df,
        sd: (runs.iter().map(|r| r.est.sd * r.est.sd).sum::<f64>() / m).sqrt(),
        n: runs.iter().map(|r| r.n).sum(),
        ess: runs.iter().map(|r| r.ess).sum(),
        runs: runs.len(),
        // Three or more independent runs give their own check of the error (the between-run
        // spread, used when larger), whether or not each run's blocking converged.
        plateau: runs.len() >= 3 || runs.iter().all(|r| r.plateau),
        between_runs,
    }
}

fn check_runs(label: &str, runs: &[Run], opts: &CompareOptions) -> Result<(), CompareError> {
    if runs.is_empty() {
        return Err(CompareError::Input(format!("side {label} has no runs")));
    }
    for r in runs {
        if r.samples.is_empty() {
            return Err(CompareError::Input(format!(
                "{}: the series has no samples",
                r.dir.display()
            )));
        }
        if let Some(m) = &r.meta {
            if !m.complete && !opts.allow_incomplete {
                return Err(CompareError::Input(format!(
                    "{}: run.json says the run is incomplete (complete = false; notes: {}): the series is truncated; pass --allow-incomplete to compare the partial series",
                    r.dir.display(),
                    m.notes.join("; ")
                )));
            }
        }
    }
    Ok(())
}

fn run_info(r: &Run, lo: f64, hi: f64) -> RunInfo {
    // MSER-5 on Z and p* inside [lo, hi]; truncation strain = max of the two.
    let idx: Vec<usize> = (0..r.samples.len())
        .filter(|&i| r.samples[i].strain >= lo - 1e-12 && r.samples[i].strain <= hi + 1e-12)
        .collect();
    let mut strain = lo;
    let mut detected = true;
    for name in ["Z", "p"] {
        let x: Vec<f64> = idx.iter().map(|&i| value(name, &r.samples[i])).collect();
        match mser5(&x) {
            Some(m) => {
                detected &= m.detected;
                if m.truncate < idx.len() {
                    strain = strain.max(r.samples[idx[m.truncate]].strain);
                }
            }
            None => detected = false,
        }
    }
    let meta = r.meta.as_ref();
    RunInfo {
        path: r.dir.display().to_string(),
        code: meta.map(|m| m.code.clone()),
        code_version: meta.map(|m| m.code_version.clone()),
        git_commit: meta.map(|m| m.git_commit.clone()),
        scene_hash: meta.map(|m| m.scene_hash.clone()),
        seed: meta.map(|m| m.seed),
        samples: r.samples.len(),
        strain_lo: r.samples[0].strain,
        strain_hi: r.samples[r.samples.len() - 1].strain,
        mser_strain: strain,
        mser_detected: detected,
        steady_from: strain,
    }
}

/// Steady values of one quantity for one run: samples (or window sigma/mean for `*_rel_sigma`)
/// from `start` to `hi`.
fn steady_values(r: &Run, name: &str, start: f64, lo: f64, hi: f64, w: f64, nw: usize) -> Vec<f64> {
    if let Some(base) = name.strip_suffix("_rel_sigma") {
        let k0 = ((start - lo) / w - 1e-9).ceil().max(0.0) as usize;
        windows(&r.samples, base, lo, w, nw)
            .into_iter()
            .skip(k0)
            .flatten()
            .filter(|&(m, _, n)| n >= 2 && m != 0.0)
            .map(|(m, sd, _)| sd / m.abs())
            .collect()
    } else {
        r.samples
            .iter()
            .filter(|s| s.strain >= start - 1e-12 && s.strain <= hi + 1e-12)
            .map(|s| value(name, s))
            .filter(|v| v.is_finite())
            .collect()
    }
}

/// Per-run steady estimates of one side (None, with a note, when a run has too few values).
fn run_estimates(
    runs: &[Run],
    name: &str,
    starts: &[f64],
    grid: (f64, f64, f64, usize),
    label: &str,
    notes: &mut Vec<String>,
) -> Option<Vec<RunEst>> {
    let (lo, hi, w, nw) = grid;
    let mut ests = Vec::new();
    for (r, &start) in runs.iter().zip(starts) {
        let x = steady_values(r, name, start, lo, hi, w, nw);
        match run_estimate(&x) {
            Some(e) => ests.push(e),
            None => {
                notes.push(format!(
                    "{label}: {} has {} usable steady values of {name}",
                    r.dir.display(),
                    x.len()
                ));
                return None;
            }
        }
    }
    Some(ests)
}

fn judge_steady(
    name: &str,
    margin: &Margin,
    a: Option<SideEstimate>,
    b: Option<SideEstimate>,
    alpha: f64,
    paired: Option<PairedDiff>,
    mut notes: Vec<String>,
) -> SteadyResult {
    let (Some(sa), Some(sb)) = (a, b) else {
        return SteadyResult {
            quantity: name.into(),
            required: margin.required,
            verdict: Verdict::NotMeasured,
            a,
            b,
            equivalence: None,
            rel_diff: f64::NAN,
            effect_size: f64::NAN,
            paired: false,
            notes,
        };
    };
    let ma = MeanEstimate {
        mean: sa.mean,
        se: sa.se,
        df: sa.df,
        sd: sa.sd,
    };
    let mb = MeanEstimate {
        mean: sb.mean,
        se: sb.se,
        df: sb.df,
        sd: sb.sd,
    };
    let centre = 0.5 * (sa.mean + sb.mean);
    let e = match &paired {
        Some(p) => {
            notes.push(format!(
                "paired by seed ({} pairs from the same specimens): difference of the per-seed means {:+.4e}, se {:.3e} from {} (df {:.1})",
                p.pairs,
                p.diff,
                p.se,
                if p.between { "their spread" } else { "the runs' own errors" },
                p.df
            ));
            tost_diff(p.diff, p.se, p.df, margin.at(centre), alpha)
        }
        None => tost(&ma, &mb, margin.at(centre), alpha),
    };
    let mut verdict = e.verdict;
    // Paired ensembles (>= 3 pairs) carry their own check of the error: the spread of the
    // differences, used when larger.
    let trusted = paired.is_some() || (sa.plateau && sb.plateau);
    if !trusted {
        if verdict == Verdict::Differ {
            let worst = |m: &MeanEstimate, runs: usize| MeanEstimate {
                se: m.se.max(m.sd / (runs as f64).sqrt()),
                ..*m
            };
            let wide = tost(
                &worst(&ma, sa.runs),
                &worst(&mb, sb.runs),
                margin.at(centre),
                alpha,
            );
            if wide.verdict != Verdict::Differ {
                verdict = Verdict::Inconclusive;
                notes.push(format!(
                    "the difference ({:+.3e}) does not exceed the margin once the untrusted standard errors are replaced by their worst case, the sample sd / sqrt(runs) ({:.3e}, {:.3e}): not called a difference",
                    e.diff,
                    ma.sd / (sa.runs as f64).sqrt(),
                    mb.sd / (sb.runs as f64).sqrt()
                ));
            }
        }
        let sides: Vec<String> = [("A", &sa), ("B", &sb)]
            .iter()
            .filter(|x| !x.1.plateau)
            .map(|(name, e)| {
                // tau_int >= n / (2 ESS) per run; 8 blocks at the Lee criterion need ~64 tau_int.
                let per_run = e.n as f64 / e.runs as f64;
                let tau = per_run / (2.0 * e.ess / e.runs as f64);
                format!(
                    "{name} ({per_run:.0} steady values per run, tau_int >= {tau:.1}: needs >= ~{:.0})",
                    64.0 * tau
                )
            })
            .collect();
        notes.push(format!(
            "side {}: blocking found no plateau with >= 8 blocks (series short for its correlation time; run longer or give >= 3 seeds): standard error not trusted, agreement not claimed",
            sides.join(", ")
        ));
        if verdict == Verdict::Agree {
            verdict = Verdict::Inconclusive;
        }
    }
    let pooled = (0.5 * (sa.sd * sa.sd + sb.sd * sb.sd)).sqrt();
    SteadyResult {
        quantity: name.into(),
        required: margin.required,
        verdict,
        a,
        b,
        equivalence: Some(e),
        rel_diff: if centre != 0.0 {
            e.diff / centre.abs()
        } else {
            f64::NAN
        },
        effect_size: if pooled > 0.0 {
            e.diff / pooled
        } else {
            f64::NAN
        },
        paired: paired.is_some(),
        notes,
    }
}

/// Seed-paired difference of a steady quantity (module docs, step 4).
#[derive(Debug, Clone, Copy)]
struct PairedDiff {
    pairs: usize,
    diff: f64,
    se: f64,
    df: f64,
    between: bool,
}

/// Pairs (index in A, index in B) by seed (run.json `seed`) when both sides hold the same >= 3
/// distinct seeds; None otherwise.
pub fn seed_pairs(a: &[Run], b: &[Run]) -> Option<Vec<(usize, usize)>> {
    if a.len() != b.len() || a.len() < 3 {
        return None;
    }
    let seeds = |runs: &[Run]| -> Option<Vec<u64>> {
        runs.iter()
            .map(|r| r.meta.as_ref().map(|m| m.seed))
            .collect()
    };
    let (sa, sb) = (seeds(a)?, seeds(b)?);
    let mut u = sa.clone();
    u.sort_unstable();
    u.dedup();
    if u.len() != sa.len() {
        return None;
    }
    sa.iter()
        .enumerate()
        .map(|(i, s)| sb.iter().position(|x| x == s).map(|j| (i, j)))
        .collect()
}

/// The paired difference over `pairs` of the per-run estimates of the two sides.
fn paired_diff(ests_a: &[RunEst], ests_b: &[RunEst], pairs: &[(usize, usize)]) -> PairedDiff {
    let mut d = Vec::with_capacity(pairs.len());
    let mut var_within = 0.0;
    let mut den = 0.0;
    for &(i, j) in pairs {
        let (ea, eb) = (&ests_a[i], &ests_b[j]);
        d.push(ea.est.mean - eb.est.mean);
        let (va, vb) = (ea.est.se * ea.est.se, eb.est.se * eb.est.se);
        var_within += va + vb;
        den += va * va / ea.est.df + vb * vb / eb.est.df;
    }
    let m = d.len() as f64;
    let diff = d.iter().sum::<f64>() / m;
    let se_w = var_within.sqrt() / m;
    let df_w = if den > 0.0 {
        var_within * var_within / den
    } else {
        m - 1.0
    };
    let se_b = (d.iter().map(|x| (x - diff).powi(2)).sum::<f64>() / (m - 1.0) / m).sqrt();
    let between = se_b > se_w;
    PairedDiff {
        pairs: d.len(),
        diff,
        se: se_w.max(se_b),
        df: if between { m - 1.0 } else { df_w },
        between,
    }
}

/// Bands of one side on every window for a quantity.
fn side_bands(
    runs: &[Run],
    name: &str,
    grid: (f64, f64, f64, usize),
    band_sigmas: f64,
    starts: &[f64],
) -> Vec<Option<Band>> {
    let (lo, _, w, nw) = grid;
    let per: Vec<Vec<Option<(f64, f64, usize)>>> = runs
        .iter()
        .map(|r| windows(&r.samples, name, lo, w, nw))
        .collect();
    // Single run: spread of its steady window means (the slow fluctuations one seed cannot
    // average out), added in quadrature to each window's own spread.
    let slow: Vec<f64> = per
        .iter()
        .zip(starts)
        .map(|(p, &start)| {
            let k0 = ((start - lo) / w - 1e-9).ceil().max(0.0) as usize;
            let m: Vec<f64> = p.iter().skip(k0).flatten().map(|v| v.0).collect();
            if m.len() < 2 {
                return 0.0;
            }
            let c = m.iter().sum::<f64>() / m.len() as f64;
            (m.iter().map(|x| (x - c).powi(2)).sum::<f64>() / (m.len() as f64 - 1.0)).sqrt()
        })
        .collect();
    (0..nw)
        .map(|k| {
            let vals: Vec<(f64, f64, usize)> = per.iter().filter_map(|p| p[k]).collect();
            if vals.len() < per.len() || vals.is_empty() {
                return None;
            }
            if vals.len() == 1 {
                return Some(Band {
                    mean: vals[0].0,
                    half: band_sigmas * vals[0].1.hypot(slow[0]),
                });
            }
            let m = vals.len() as f64;
            let mean = vals.iter().map(|v| v.0).sum::<f64>() / m;
            let sd = (vals.iter().map(|v| (v.0 - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
            Some(Band {
                mean,
                half: t_quantile(0.975, m - 1.0) * sd / m.sqrt(),
            })
        })
        .collect()
}

/// Per-window (value, spread) curve of one run for an event.
type EventCurve<'a> = &'a dyn Fn(&Run) -> Vec<Option<(f64, f64, usize)>>;

fn onset_side(runs: &[Run], zc: f64, grid: (f64, f64, f64, usize)) -> OnsetSide {
    let (lo, _, w, nw) = grid;
    event_side(runs, zc, grid, &|r: &Run| {
        windows(&r.samples, "Z", lo, w, nw)
    })
}

/// Window sigma_p/p, negated so that its fall below a threshold is an upward crossing.
fn neg_rel_sigma_p(r: &Run, grid: (f64, f64, f64, usize)) -> Vec<Option<(f64, f64, usize)>> {
    let (lo, _, w, nw) = grid;
    windows(&r.samples, "p", lo, w, nw)
        .into_iter()
        .map(|v| {
            v.filter(|x| x.2 >= 2 && x.0 != 0.0)
                .map(|(m, sd, n)| (-sd / m.abs(), 0.0, n))
        })
        .collect()
}

/// First upward crossing of `level` by each run's window curve (see the module docs).
fn event_side(
    runs: &[Run],
    zc: f64,
    grid: (f64, f64, f64, usize),
    curve: EventCurve<'_>,
) -> OnsetSide {
    let (lo, hi, w, _) = grid;
    let mut states = Vec::new();
    let mut xs_u = Vec::new();
    let mut per_run = Vec::new();
    for r in runs {
        let win = curve(r);
        let mut xs = Vec::new();
        let mut m = Vec::new();
        let mut up = Vec::new();
        let mut dn = Vec::new();
        for (k, v) in win.iter().enumerate() {
            if let Some((mean, sd, _)) = v {
                xs.push(lo + (k as f64 + 0.5) * w);
                m.push(*mean);
                up.push(mean + sd);
                dn.push(mean - sd);
            }
        }
        if m.first().is_some_and(|&z| z >= zc) {
            states.push(OnsetState::FromStart);
            per_run.push(None);
            continue;
        }
        match first_upward_crossing(&xs, &m, zc) {
            None => {
                states.push(OnsetState::Never);
                per_run.push(None);
            }
            Some(x) => {
                let early = if up.first().is_some_and(|&z| z >= zc) {
                    xs[0]
                } else {
                    first_upward_crossing(&xs, &up, zc).unwrap_or(x).min(x)
                };
                let late = first_upward_crossing(&xs, &dn, zc).unwrap_or(hi).max(x);
                let u = ((0.5 * (late - early)).powi(2) + w * w / 12.0).sqrt();
                states.push(OnsetState::Crosses);
                xs_u.push((x, u));
                per_run.push(Some(x));
            }
        }
    }
    let state = if states.iter().all(|&s| s == states[0]) {
        states[0]
    } else {
        OnsetState::Mixed
    };
    let (strain, se) = if state == OnsetState::Crosses {
        let m = xs_u.len() as f64;
        let mean = xs_u.iter().map(|p| p.0).sum::<f64>() / m;
        let within = xs_u.iter().map(|p| p.1 * p.1).sum::<f64>() / m;
        let between = if xs_u.len() > 1 {
            xs_u.iter().map(|p| (p.0 - mean).powi(2)).sum::<f64>() / (m - 1.0)
        } else {
            0.0
        };
        (Some(mean), Some(((within + between) / m).sqrt()))
    } else {
        (None, None)
    };
    OnsetSide {
        state,
        strain,
        se,
        per_run,
    }
}

fn judge_onset(
    a: OnsetSide,
    b: OnsetSide,
    zc: f64,
    tol: &Tolerances,
    lo: f64,
    hi: f64,
    w: f64,
) -> OnsetResult {
    use OnsetState::*;
    let margin = tol.onset.abs;
    let mut equivalence = None;
    let (verdict, note) = match (a.state, b.state) {
        (Mixed, _) | (_, Mixed) => (
            Verdict::Inconclusive,
            "the runs of one side disagree on whether Z crosses Zc".to_string(),
        ),
        (Crosses, Crosses) => {
            let (xa, ua, xb, ub) = (
                a.strain.unwrap_or(f64::NAN),
                a.se.unwrap_or(f64::NAN),
                b.strain.unwrap_or(f64::NAN),
                b.se.unwrap_or(f64::NAN),
            );
            let e = tost_diff(xa - xb, (ua * ua + ub * ub).sqrt(), 1e6, margin, tol.alpha);
            equivalence = Some(e);
            (e.verdict, String::new())
        }
        (Never, Never) => (
            Verdict::Agree,
            "neither side reaches Zc in the common range (fluid throughout)".into(),
        ),
        (FromStart, FromStart) => (
            Verdict::Agree,
            "both sides start at or above Zc (solid from the start)".into(),
        ),
        (Never, FromStart) | (FromStart, Never) => (
            Verdict::Differ,
            "one side is solid from the start, the other never reaches Zc".into(),
        ),
        (Crosses, other) | (other, Crosses) => {
            let s = if a.state == Crosses { &a } else { &b };
            let x = s.strain.unwrap_or(f64::NAN);
            let u = s.se.unwrap_or(f64::NAN);
            let clear = match other {
                Never => x + 2.0 * u < hi,
                _ => x - 2.0 * u > lo + w,
            };
            (
                if clear {
                    Verdict::Differ
                } else {
                    Verdict::Inconclusive
                },
                format!(
                    "one side crosses Zc at strain {x:.4} +- {u:.4}, the other is {}",
                    if other == Never {
                        "below Zc throughout"
                    } else {
                        "above Zc from the start"
                    }
                ),
            )
        }
    };
    OnsetResult {
        zc,
        required: tol.onset.required,
        a,
        b,
        verdict,
        equivalence,
        note,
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
    for name in STEADY_QUANTITIES {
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
    let verdict = if required.contains(&Verdict::Differ) {
        Verdict::Differ
    } else if required.contains(&Verdict::Inconclusive) {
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
