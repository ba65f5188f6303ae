//! The critical point of steady homogeneous shear (`granshear critical`): from steady states of
//! runs over the volume fraction nu at two or more shear rates, the point (nu_c, Z_c) where the
//! steady Z(nu) curves of different rates cross (the paper's Fig. 3), with confidence intervals
//! that resample the specimen (seed); each run classed fluid or solid by sigma_p/p and by Z
//! against Z_c; and the Sun & Sundaresan scaling p* = A (Z - Z_c)^2 fitted in the solid regime.
//! Checked against `reference/critical.toml` ([`CriticalReference`]).
//!
//! Per run: nu, rate and mu come from run.json's resolved scene (`scene.preparation.nu`,
//! `scene.shear.rate`, `scene.contact.mu`), the specimen from run.json `seed`; the steady state
//! starts at the larger MSER-5 truncation of Z and p*; the steady mean and standard error are
//! block-averaged (Flyvbjerg-Petersen); sigma_p/p is the mean over steady windows
//! (`scene.shear.window`, default 0.01) of the per-window p standard deviation over its mean, as
//! in the paper.
//!
//! Cells: the runs of one (rate, nu) are a cell, its runs the specimens (seeds) there.
//!
//! Crossing estimator ([`crate::stats::local_linear`]), shown here for the local lines (the
//! former default; the default bracket below differs only in the window): each rate's steady
//! Z(nu) is fitted by a least-squares line through its run means (every run one point) within
//! [`LOCAL_HALF_WIDTH`] of the current estimate; nu_c is where the lines run closest together
//! (for two rates their intersection; for more, the pairwise intersections weighted by their
//! squared slope differences, so two rates whose curves run nearly parallel do not throw it far)
//! and Z_c the mean of the lines there; the window is re-centred until
//! nu_c settles, starting from the piecewise-linear crossing of the cell means. A finer grid adds
//! points to the same fits rather than moving the estimate to another pair of grid points. Every
//! sign change of every pair of piecewise-linear cell-mean curves is also reported as a candidate
//! (`candidates`), with the piecewise-linear estimate in the notes.
//!
//! `[estimator]` of the reference file ([`EstimatorSettings`]) chooses the window for the
//! same lines, the same iteration from the same start and the same interval (default, also
//! when absent: `method = "bracket"` with `[bootstrap] kind = "full-percentile"` below, the
//! pairing whose coverage held on every truth of docs/critical-cost.md; `local-lines` is the
//! above, the former default): per rate the runs at the two grid nu that bracket the estimate,
//! i.e. the piecewise-linear curves of the cell means, crossed where they run closest together.
//! With it the t scaling's df is the fewest over the rates of (runs minus distinct nu in the
//! window): the specimen scatter within the cells, since two nu leave the lines no other
//! residual df.
//!
//! Interval (wild bootstrap, the specimen as the unit): a run's steady mean is its rate's line
//! plus a specimen effect plus the run's own error; its residual about the fitted line holds
//! both. Each replicate moves every run mean in the windows to fitted + t g_u r / (1 - h) (r the
//! residual, h its leverage: the HC3 correction), with one standard normal multiplier g_u per
//! specimen u, shared by the rates at a nu when every rate there holds the same seeds (the
//! suites shear one prepared specimen at every rate, so its effect moves all rates together),
//! and one t = sqrt(df / chi^2(df)) per replicate, df = the fewest distinct nu in a window minus
//! 2 (the specimen scatter changes with nu, so the cells, not the runs, bound what the residuals
//! can tell); the lines are refitted over the same windows and intersected. The interval is the
//! percentile interval of the replicates, counting replicates whose lines do not meet inside the
//! swept range as lying beyond either end. A cell of one run shows no spread at its own nu (the
//! residuals about the lines then mix specimen scatter with any curvature of Z(nu)), so no
//! verdict is given unless every cell holds at least [`MIN_SEEDS_FOR_VERDICT`] seeds (3
//! recommended). The coverage of these intervals is measured in `tests/coverage.rs`.
//!
//! `[bootstrap] kind` ([`BootstrapKind`]) chooses what a replicate re-runs: `fixed-windows`
//! (above); `full-percentile`, a wild cluster bootstrap of the whole procedure: every run's
//! steady mean becomes its cell mean + t g_u (run mean - cell mean) sqrt(n / (n - 1)) (n the
//! cell's runs, g_u per specimen as above, t as above with df the within-cell df of the
//! estimate's windows: runs minus distinct nu, the fewest over the rates), and the whole
//! estimator (start, windows, re-centring, crossing) is re-run on the replicate, percentile
//! interval (the default).
//!
//! Verdict per value ([`check`]): within when the whole interval lies inside reference +-
//! tolerance, outside when it lies entirely outside, otherwise inconclusive; then the seeds per
//! cell that the measured scatter says would decide it, n_needed = max(n + 1, ceil(n f^2)), with
//! n the fewest seeds in a cell and f the factor by which the interval must shrink about the
//! estimate (at a fixed grid it shrinks as 1 / sqrt(n); more nu in a window would also lower the
//! t quantile): for an estimate inside the band the larger of (estimate - lower end) / (estimate -
//! band's lower edge) and (upper end - estimate) / (band's upper edge - estimate), outside it the
//! interval's extent towards the band over the estimate's distance to it. None when the estimate
//! sits on an edge (no number of seeds decides it). When the interval is unbounded (some
//! replicates' lines do not meet), the interval of the replicates whose lines meet stands in, and
//! the figure is a lower bound ("at least"): more seeds must also bring the others inside. All
//! dimensionless.

use crate::stats::local_linear::{self, crossing_by_rule, WindowRule};
use crate::stats::{self, bootstrap, crossings, mser5, synth};
use crate::CompareError;
use granshear_series::{window_stats, Quantity, Run};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The embedded default reference file.
pub const DEFAULT_CRITICAL: &str = include_str!("../../../reference/critical.toml");

/// value(mu) = a + b exp(-k mu).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpFit {
    pub a: f64,
    pub b: f64,
    pub k: f64,
}

impl ExpFit {
    pub fn at(&self, mu: f64) -> f64 {
        self.a + self.b * (-self.k * mu).exp()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperPoint {
    pub mu: f64,
    pub nu_c: f64,
    pub z_c: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fits {
    pub nu_c: ExpFit,
    pub z_c: ExpFit,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriticalTolerance {
    pub nu_c: f64,
    pub z_c: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Classification {
    /// sigma_p/p above this: fluid.
    pub fluid_rel_sigma_p: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BootstrapSettings {
    pub reps: usize,
    pub seed: u64,
    pub confidence: f64,
    /// What a replicate re-runs and which interval it gives ([`BootstrapKind`]); the whole
    /// estimator, percentile interval, when absent.
    #[serde(default)]
    pub kind: BootstrapKind,
}

/// `[bootstrap] kind`: what each bootstrap replicate re-runs (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BootstrapKind {
    /// The lines refitted over the windows of the estimate (held fixed), percentile interval.
    FixedWindows,
    /// Every run's steady mean regenerated about its cell mean and the whole estimator re-run
    /// (start, windows, re-centring, crossing); percentile interval. The default.
    #[default]
    FullPercentile,
}

impl BootstrapKind {
    /// The values `[bootstrap] kind` accepts.
    pub const ALLOWED: [&'static str; 2] = ["fixed-windows", "full-percentile"];

    pub fn name(&self) -> &'static str {
        match self {
            BootstrapKind::FixedWindows => Self::ALLOWED[0],
            BootstrapKind::FullPercentile => Self::ALLOWED[1],
        }
    }

    /// Every replicate re-runs the whole estimator.
    pub fn full(&self) -> bool {
        *self != BootstrapKind::FixedWindows
    }
}

impl<'de> Deserialize<'de> for BootstrapKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = String::deserialize(d)?;
        match v.as_str() {
            "fixed-windows" => Ok(BootstrapKind::FixedWindows),
            "full-percentile" => Ok(BootstrapKind::FullPercentile),
            _ => Err(serde::de::Error::custom(format!(
                "field `bootstrap.kind` = \"{v}\": allowed values are {}",
                BootstrapKind::ALLOWED
                    .iter()
                    .map(|a| format!("\"{a}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }
}

/// Reference values and tolerances of the critical point (`reference/critical.toml`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriticalReference {
    pub paper: PaperPoint,
    pub fit: Fits,
    pub tolerance: CriticalTolerance,
    pub classification: Classification,
    pub bootstrap: BootstrapSettings,
    /// Margins of the code-to-code difference ([`critical_difference`]); defaults when absent.
    #[serde(default)]
    pub code_difference: CodeDifferenceSettings,
    /// The crossing estimator's window ([`EstimatorSettings`]); the bracket when absent.
    #[serde(default)]
    pub estimator: EstimatorSettings,
}

/// Which window the crossing estimator's lines use (`[estimator]` of `reference/critical.toml`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CrossingMethod {
    /// Every point within [`LOCAL_HALF_WIDTH`] of the estimate (the module docs). The former
    /// default, kept because documented figures and stored reports were made with it; replaced
    /// because a line through a window that spans the slow rate's step in Z(nu) crosses above
    /// the step, and its intervals (fixed windows or whole-procedure) under-cover truths shaped
    /// like the real sweeps (docs/critical-cost.md).
    LocalLines,
    /// Per rate the runs at the two grid nu that bracket the estimate: the piecewise-linear
    /// curves of the cell means, crossed where they run closest together. The default: with
    /// `[bootstrap] kind = "full-percentile"` the one candidate whose intervals kept their
    /// coverage on every truth measured (docs/critical-cost.md).
    #[default]
    Bracket,
}

/// `[estimator]`: the crossing estimator (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSettings {
    #[serde(default)]
    pub method: CrossingMethod,
}

impl EstimatorSettings {
    /// The window rule of the estimator's lines.
    pub fn rule(&self) -> WindowRule {
        match self.method {
            CrossingMethod::LocalLines => WindowRule::Fixed(LOCAL_HALF_WIDTH),
            CrossingMethod::Bracket => WindowRule::Bracket,
        }
    }

    /// The window in words, for reports.
    pub fn describe(&self) -> String {
        match self.method {
            CrossingMethod::LocalLines => {
                format!("local lines (half-width {LOCAL_HALF_WIDTH} in nu)")
            }
            CrossingMethod::Bracket => {
                "piecewise-linear cell means (per rate the two grid nu bracketing the estimate)"
                    .into()
            }
        }
    }
}

impl Default for CriticalReference {
    /// The embedded `reference/critical.toml`.
    fn default() -> Self {
        CriticalReference::parse(
            Path::new("reference/critical.toml (embedded)"),
            DEFAULT_CRITICAL,
        )
        .expect("embedded reference/critical.toml is valid (checked by a test)")
    }
}

impl CriticalReference {
    pub fn load(path: &Path) -> Result<CriticalReference, CompareError> {
        let text = std::fs::read_to_string(path).map_err(|e| CompareError::Reference {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        CriticalReference::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<CriticalReference, CompareError> {
        let err = |message: String| CompareError::Reference {
            path: path.to_path_buf(),
            message,
        };
        let r: CriticalReference = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let pos = [
            ("tolerance.nu_c", r.tolerance.nu_c),
            ("tolerance.z_c", r.tolerance.z_c),
            (
                "classification.fluid_rel_sigma_p",
                r.classification.fluid_rel_sigma_p,
            ),
        ];
        for (f, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(format!("field `{f}` = {v}: allowed range is (0, inf)")));
            }
        }
        if !(r.bootstrap.confidence > 0.5 && r.bootstrap.confidence < 1.0) {
            return Err(err(format!(
                "field `bootstrap.confidence` = {}: allowed range is (0.5, 1)",
                r.bootstrap.confidence
            )));
        }
        let d = r.code_difference;
        for (f, v) in [
            ("code_difference.nu_c", d.nu_c),
            ("code_difference.z_c", d.z_c),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(format!("field `{f}` = {v}: allowed range is (0, inf)")));
            }
        }
        if !(d.confidence > 0.5 && d.confidence < 1.0) {
            return Err(err(format!(
                "field `code_difference.confidence` = {}: allowed range is (0.5, 1)",
                d.confidence
            )));
        }
        if !(20..=100_000).contains(&r.bootstrap.reps) {
            return Err(err(format!(
                "field `bootstrap.reps` = {}: allowed range is [20, 100000]",
                r.bootstrap.reps
            )));
        }
        Ok(r)
    }

    /// Reference (nu_c, Z_c) at friction mu: the paper's Fig. 3 values at its mu, else the fits.
    pub fn at(&self, mu: f64) -> (f64, f64, &'static str) {
        if (mu - self.paper.mu).abs() < 1e-9 {
            (self.paper.nu_c, self.paper.z_c, "paper Fig. 3")
        } else {
            (
                self.fit.nu_c.at(mu),
                self.fit.z_c.at(mu),
                "fits nu_c(mu), Z_c(mu) (Sun & Sundaresan)",
            )
        }
    }
}

/// Fluid or solid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    Fluid,
    Solid,
}

/// Steady state of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSteady {
    pub path: String,
    /// run.json `seed`: the specimen.
    #[serde(default)]
    pub seed: u64,
    pub nu: f64,
    pub rate: f64,
    pub mu: f64,
    pub steady_from_strain: f64,
    pub steady_detected: bool,
    pub samples: usize,
    pub z: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub z_se: f64,
    pub p: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub p_se: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub rel_sigma_p: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub rel_sigma_z: f64,
    pub phase_by_fluctuation: Phase,
    pub phase_by_z: Phase,
    /// The two classifications agree.
    pub consistent: bool,
}

/// Fewest seeds (specimens) every cell (rate, nu) must hold for a verdict: a cell of one run
/// cannot show the specimen-to-specimen scatter.
pub const MIN_SEEDS_FOR_VERDICT: usize = 2;

/// A check against the reference (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CheckStatus {
    /// The whole interval lies inside reference +- tolerance.
    Within,
    /// The whole interval lies outside reference +- tolerance.
    Outside,
    /// The interval straddles an edge of the band, is unbounded, or does not include the
    /// specimen scatter (a cell with fewer than [`MIN_SEEDS_FOR_VERDICT`] seeds).
    #[serde(alias = "too-uncertain")]
    Inconclusive,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Check {
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub estimate: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub ci_lo: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub ci_hi: f64,
    pub reference: f64,
    pub tolerance: f64,
    pub status: CheckStatus,
    /// When inconclusive with a measured seed scatter: the seeds per cell that would decide it,
    /// [`seeds_to_decide`] (module docs); `None` otherwise, or when the estimate sits on an edge
    /// of the band (no number of seeds decides it).
    #[serde(default)]
    pub seeds_needed: Option<u64>,
}

/// Sun & Sundaresan fit p* = A (Z - Z_c)^2 in the solid regime.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolidFit {
    pub points: usize,
    /// Free fit sqrt(p*) = sqrt(A) (Z - Z_c): both A and Z_c from the data.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub prefactor: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub z_c: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub r2: f64,
    /// Prefactor with Z_c fixed to the crossing estimate.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub prefactor_at_crossing: f64,
}

/// One cell (rate, nu) of the sweep: its runs are its specimens.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellSummary {
    pub rate: f64,
    pub nu: f64,
    pub seeds: usize,
    /// Mean of the run means.
    pub z: f64,
    /// Standard error of `z`, for reading: the spread of the run means / sqrt(seeds) (floored at
    /// the runs' own errors combined), or the run's own blocked error for one seed.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub z_se: f64,
    /// Standard deviation of the run means (the specimen scatter); NaN for one seed.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub seed_sd: f64,
    /// Drawn together with the cells of the other rates at this nu (same specimens).
    pub shared_specimens: bool,
}

/// Result of [`critical_point`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CriticalResult {
    pub mu: f64,
    pub reference_source: String,
    pub rates: Vec<f64>,
    pub runs: Vec<RunSteady>,
    pub nu_c: Check,
    pub z_c: Check,
    /// The same estimates against the fits nu_c(mu), Z_c(mu) at this mu (informational when the
    /// paper's own values are the reference; identical to `nu_c`, `z_c` otherwise).
    pub fit_nu_c: Check,
    pub fit_z_c: Check,
    /// Every sign change of every pair of piecewise-linear cell-mean curves (the most decisive
    /// per pair starts the local lines).
    pub candidates: Vec<CrossingCandidate>,
    /// Share of bootstrap replicates in which the curves cross.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub bootstrap_cross_share: f64,
    pub bootstrap_reps: usize,
    /// Confidence level of the bootstrap intervals.
    pub confidence: f64,
    pub solid_fit: Option<SolidFit>,
    /// Every cell (rate, nu) with its specimens.
    #[serde(default)]
    pub cells: Vec<CellSummary>,
    /// Fewest seeds in a cell.
    #[serde(default)]
    pub min_seeds: usize,
    /// What the interval resamples, for reports.
    #[serde(default)]
    pub interval_method: String,
    pub notes: Vec<String>,
}

impl CriticalResult {
    /// Both nu_c and Z_c within tolerance (and certain enough).
    pub fn pass(&self) -> bool {
        self.nu_c.status == CheckStatus::Within && self.z_c.status == CheckStatus::Within
    }

    /// PASS when both intervals lie inside the tolerance bands, FAIL when either lies entirely
    /// outside its band, and INCONCLUSIVE otherwise.
    pub fn result_word(&self) -> &'static str {
        let st = [self.nu_c.status, self.z_c.status];
        if self.pass() {
            "PASS"
        } else if st.contains(&CheckStatus::Outside) {
            "FAIL"
        } else {
            "INCONCLUSIVE"
        }
    }

    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "critical point from {} runs, mu = {}, rates {:?}",
            self.runs.len(),
            self.mu,
            self.rates
        );
        let _ = writeln!(
            s,
            "{:<40} {:>7} {:>10} {:>8} {:>8} {:>11} {:>10} {:>8} {:>8}",
            "run", "nu", "rate", "Z", "se Z", "p*", "sig_p/p", "by sig", "by Z"
        );
        for r in &self.runs {
            let _ = writeln!(
                s,
                "{:<40} {:>7.4} {:>10.3e} {:>8.4} {:>8.4} {:>11.4e} {:>10.3e} {:>8} {:>8}{}",
                r.path,
                r.nu,
                r.rate,
                r.z,
                r.z_se,
                r.p,
                r.rel_sigma_p,
                format!("{:?}", r.phase_by_fluctuation).to_lowercase(),
                format!("{:?}", r.phase_by_z).to_lowercase(),
                if r.steady_detected {
                    ""
                } else {
                    "  (no steady state)"
                }
            );
        }
        let _ = writeln!(
            s,
            "{:<10} {:>7} {:>6} {:>8} {:>8} {:>8}",
            "cell rate", "nu", "seeds", "Z", "se Z", "seed sd"
        );
        for c in &self.cells {
            let _ = writeln!(
                s,
                "{:<10.3e} {:>7.4} {:>6} {:>8.4} {:>8.4} {:>8.4}{}",
                c.rate,
                c.nu,
                c.seeds,
                c.z,
                c.z_se,
                c.seed_sd,
                if c.seeds < 2 {
                    "  (one seed: no specimen scatter)"
                } else if c.shared_specimens {
                    "  (specimens shared across rates)"
                } else {
                    ""
                }
            );
        }
        let _ = writeln!(s, "interval: {}", self.interval_method);
        for (name, c) in [("nu_c", &self.nu_c), ("Z_c", &self.z_c)] {
            let _ = writeln!(
                s,
                "{name:<5} = {:.4}  {:.0}% CI [{:.4}, {:.4}]  reference {:.4} +- {}  -> {:?}{}",
                c.estimate,
                100.0 * self.confidence,
                c.ci_lo,
                c.ci_hi,
                c.reference,
                c.tolerance,
                c.status,
                match c.seeds_needed {
                    Some(n) => format!(
                        " (the measured scatter says {}~{n} seeds per cell would decide it; now {})",
                        if c.ci_lo.is_finite() && c.ci_hi.is_finite() { "" } else { "at least " },
                        self.min_seeds
                    ),
                    None => String::new(),
                }
            );
        }
        if !self.candidates.is_empty() {
            let list: Vec<String> = self
                .candidates
                .iter()
                .map(|c| {
                    format!(
                        "rates {}-{}: nu {:.4}, Z {:.3} (strength {:.3})",
                        c.pair.0, c.pair.1, c.nu, c.z, c.strength
                    )
                })
                .collect();
            let _ = writeln!(s, "candidate crossings: {}", list.join("; "));
        }
        let _ = writeln!(
            s,
            "fits at mu = {}: nu_c(mu) = {:.4} -> {:?}, Z_c(mu) = {:.3} -> {:?} (informational)",
            self.mu,
            self.fit_nu_c.reference,
            self.fit_nu_c.status,
            self.fit_z_c.reference,
            self.fit_z_c.status
        );
        let _ = writeln!(
            s,
            "reference: {}; curves cross in {:.1}% of {} bootstrap replicates",
            self.reference_source,
            100.0 * self.bootstrap_cross_share,
            self.bootstrap_reps
        );
        match &self.solid_fit {
            Some(f) => {
                let _ = writeln!(
                    s,
                    "solid regime p* = A (Z - Zc)^2 over {} runs: A = {:.4e}, Zc = {:.3} (R^2 {:.3}); A at the crossing Zc = {:.4e}",
                    f.points, f.prefactor, f.z_c, f.r2, f.prefactor_at_crossing
                );
            }
            None => {
                let _ = writeln!(s, "solid regime fit: fewer than 2 solid runs");
            }
        }
        for n in &self.notes {
            let _ = writeln!(s, "note: {n}");
        }
        let _ = writeln!(s, "RESULT: {}", self.result_word());
        s
    }
}

fn scene_f64(run: &Run, path: &[&str]) -> Result<f64, CompareError> {
    let meta = run.meta.as_ref().ok_or_else(|| {
        CompareError::Input(format!(
            "{}: no run.json; `critical` needs it for nu, shear rate and mu",
            run.dir.display()
        ))
    })?;
    let mut v = &meta.scene;
    for k in path {
        v = v.get(k).ok_or_else(|| {
            CompareError::Input(format!(
                "{}: run.json has no `scene.{}`",
                run.dir.display(),
                path.join(".")
            ))
        })?;
    }
    v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
        CompareError::Input(format!(
            "{}: run.json `scene.{}` = {v} is not a finite number",
            run.dir.display(),
            path.join(".")
        ))
    })
}

fn steady_of(run: &Run, threshold: f64, z_ref: f64) -> Result<RunSteady, CompareError> {
    let nu = scene_f64(run, &["preparation", "nu"])?;
    let rate = scene_f64(run, &["shear", "rate"])?;
    let mu = scene_f64(run, &["contact", "mu"])?;
    let window = scene_f64(run, &["shear", "window"]).unwrap_or(0.01);
    let s = &run.samples;
    let zs: Vec<f64> = s.iter().map(|x| x.z).collect();
    let ps: Vec<f64> = s.iter().map(|x| x.p).collect();
    let (mz, mp) = (mser5(&zs), mser5(&ps));
    let detected = mz.is_some_and(|m| m.detected) && mp.is_some_and(|m| m.detected);
    let cut = mz
        .map_or(0, |m| m.truncate)
        .max(mp.map_or(0, |m| m.truncate))
        .min(s.len() - 1);
    let start = s[cut].strain;
    let z_series = zs[cut..].to_vec();
    let bz = stats::block_average(&z_series).ok_or_else(|| {
        CompareError::Input(format!(
            "{}: fewer than 2 steady samples",
            run.dir.display()
        ))
    })?;
    let bp = stats::block_average(&ps[cut..]).ok_or_else(|| {
        CompareError::Input(format!(
            "{}: fewer than 2 steady samples",
            run.dir.display()
        ))
    })?;
    let rel = |q: Quantity| {
        let w: Vec<f64> = window_stats(&s[cut..], q, window)
            .into_iter()
            .filter(|w| w.n >= 2 && w.rel_sigma.is_finite())
            .map(|w| w.rel_sigma)
            .collect();
        if w.is_empty() {
            f64::NAN
        } else {
            w.iter().sum::<f64>() / w.len() as f64
        }
    };
    let rel_sigma_p = rel(Quantity::P);
    let phase_by_fluctuation = if rel_sigma_p > threshold {
        Phase::Fluid
    } else {
        Phase::Solid
    };
    let phase_by_z = if bz.mean > z_ref {
        Phase::Solid
    } else {
        Phase::Fluid
    };
    Ok(RunSteady {
        path: run.dir.display().to_string(),
        seed: run.meta.as_ref().map_or(0, |m| m.seed),
        nu,
        rate,
        mu,
        steady_from_strain: start,
        steady_detected: detected,
        samples: z_series.len(),
        z: bz.mean,
        z_se: bz.se,
        p: bp.mean,
        p_se: bp.se,
        rel_sigma_p,
        rel_sigma_z: rel(Quantity::Z),
        phase_by_fluctuation,
        phase_by_z,
        consistent: phase_by_fluctuation == phase_by_z,
    })
}

/// Curves per rate: sorted (nu, mean Z over runs with that nu).
fn curves(groups: &[Vec<(f64, f64)>]) -> Vec<(Vec<f64>, Vec<f64>)> {
    groups
        .iter()
        .map(|pts| {
            let mut xs: Vec<f64> = Vec::new();
            let mut ys: Vec<f64> = Vec::new();
            let mut cnt: Vec<f64> = Vec::new();
            for &(nu, z) in pts {
                match xs.iter().position(|&x| (x - nu).abs() < 1e-9) {
                    Some(i) => {
                        ys[i] += z;
                        cnt[i] += 1.0;
                    }
                    None => {
                        xs.push(nu);
                        ys.push(z);
                        cnt.push(1.0);
                    }
                }
            }
            let mut v: Vec<(f64, f64)> = xs
                .into_iter()
                .zip(ys.iter().zip(&cnt).map(|(y, c)| y / c))
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v.into_iter().unzip()
        })
        .collect()
}

/// Every sign change of every pair of rate curves (index pair, nu, Z, strength), for reports:
/// more than one per pair means the curves touch again in noise and the choice matters.
pub fn all_crossings(groups: &[Vec<(f64, f64)>]) -> Vec<CrossingCandidate> {
    let c = curves(groups);
    let mut out = Vec::new();
    for i in 0..c.len() {
        for j in i + 1..c.len() {
            for x in crossings(&c[i].0, &c[i].1, &c[j].0, &c[j].1) {
                out.push(CrossingCandidate {
                    pair: (i, j),
                    nu: x.x,
                    z: x.y,
                    strength: x.strength,
                });
            }
        }
    }
    out
}

/// One candidate crossing of two rate curves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CrossingCandidate {
    /// Indices into `CriticalResult::rates`.
    pub pair: (usize, usize),
    pub nu: f64,
    pub z: f64,
    /// |dZ left| + |dZ right| of the bracketing points: the most decisive is used.
    pub strength: f64,
}

/// Half-width in nu of the window of the local lines (see the module docs).
pub const LOCAL_HALF_WIDTH: f64 = 0.015;

/// The piecewise-linear crossing of the cell means (see the module docs): the start of the
/// local lines, and reported beside them. `None` when no pair of rate curves crosses.
pub fn estimate_crossing(groups: &[Vec<(f64, f64)>]) -> Option<(f64, f64)> {
    let c = curves(groups);
    let mut nus = Vec::new();
    let mut zs = Vec::new();
    for i in 0..c.len() {
        for j in i + 1..c.len() {
            let best = crossings(&c[i].0, &c[i].1, &c[j].0, &c[j].1)
                .into_iter()
                .max_by(|a, b| a.strength.total_cmp(&b.strength));
            if let Some(x) = best {
                let zj = stats::interp(&c[j].0, &c[j].1, x.x).unwrap_or(x.y);
                nus.push(x.x);
                zs.push(0.5 * (x.y + zj));
            }
        }
    }
    if nus.is_empty() {
        return None;
    }
    let n = nus.len() as f64;
    Some((nus.iter().sum::<f64>() / n, zs.iter().sum::<f64>() / n))
}

/// Verdict of one value from its interval (see the module docs): `seeds` is the fewest seeds in
/// a cell; with fewer than [`MIN_SEEDS_FOR_VERDICT`] the interval holds no specimen scatter and
/// the check is inconclusive whatever it says.
pub fn check(est: f64, ci: (f64, f64), reference: f64, tol: f64, seeds: usize) -> Check {
    let (lo, hi) = (reference - tol, reference + tol);
    let finite = est.is_finite() && ci.0.is_finite() && ci.1.is_finite();
    let scatter = seeds >= MIN_SEEDS_FOR_VERDICT;
    let status = if !finite || !scatter {
        CheckStatus::Inconclusive
    } else if ci.0 >= lo && ci.1 <= hi {
        CheckStatus::Within
    } else if ci.1 < lo || ci.0 > hi {
        CheckStatus::Outside
    } else {
        CheckStatus::Inconclusive
    };
    let seeds_needed = if status == CheckStatus::Inconclusive && finite && scatter {
        seeds_to_decide(est, ci, reference, tol, seeds)
    } else {
        None
    };
    Check {
        estimate: est,
        ci_lo: ci.0,
        ci_hi: ci.1,
        reference,
        tolerance: tol,
        status,
        seeds_needed,
    }
}

/// An unbounded interval's seeds per cell (module docs): from `meeting`, the interval of the
/// replicates whose lines meet, a lower bound on what would decide it.
pub fn seeds_from_meeting(mut c: Check, meeting: (f64, f64), seeds: usize) -> Check {
    let unbounded = !(c.ci_lo.is_finite() && c.ci_hi.is_finite());
    if c.status == CheckStatus::Inconclusive
        && c.seeds_needed.is_none()
        && unbounded
        && c.estimate.is_finite()
        && meeting.0.is_finite()
        && meeting.1.is_finite()
        && seeds >= MIN_SEEDS_FOR_VERDICT
    {
        c.seeds_needed = seeds_to_decide(c.estimate, meeting, c.reference, c.tolerance, seeds);
    }
    c
}

/// Seeds per cell that would decide an inconclusive value (module docs): the interval `ci` about
/// `est` shrunk by 1 / sqrt(n_needed / seeds) must clear the band reference +- tol.
pub fn seeds_to_decide(
    est: f64,
    ci: (f64, f64),
    reference: f64,
    tol: f64,
    seeds: usize,
) -> Option<u64> {
    let (lo, hi) = (reference - tol, reference + tol);
    let (below, above) = ((est - ci.0).max(0.0), (ci.1 - est).max(0.0));
    let f = if est > lo && est < hi {
        (below / (est - lo)).max(above / (hi - est))
    } else if est > hi {
        below / (est - hi)
    } else if est < lo {
        above / (lo - est)
    } else {
        return None;
    };
    let n = seeds as f64;
    f.is_finite()
        .then(|| (n * f * f).ceil().max(n + 1.0).min(1e9) as u64)
}

/// At most three names of a list, then how many more.
fn examples(names: &[&str]) -> String {
    let short: Vec<&str> = names
        .iter()
        .take(3)
        .map(|p| p.rsplit('/').next().unwrap_or(p))
        .collect();
    if names.len() > 3 {
        format!("{} and {} more", short.join(", "), names.len() - 3)
    } else {
        short.join(", ")
    }
}

/// Percentile interval of the replicates that cross, counting the `missing` replicates that do
/// not cross as lying beyond either end (conservative): a bound that a missing replicate could
/// occupy is infinite.
fn interval_with_missing(reps: &mut [f64], missing: usize, confidence: f64) -> (f64, f64) {
    if reps.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    reps.sort_by(f64::total_cmp);
    let total = reps.len() + missing;
    let a = 0.5 * (1.0 - confidence);
    let idx = |q: f64| ((q * (total - 1) as f64).round() as usize).min(total - 1);
    let lo = idx(a)
        .checked_sub(missing)
        .map_or(f64::NEG_INFINITY, |i| reps[i]);
    let hi = reps.get(idx(1.0 - a)).copied().unwrap_or(f64::INFINITY);
    (lo, hi)
}

fn fit_solid(runs: &[RunSteady], zc_cross: f64) -> Option<SolidFit> {
    let pts: Vec<(f64, f64)> = runs
        .iter()
        .filter(|r| {
            r.phase_by_fluctuation == Phase::Solid && r.phase_by_z == Phase::Solid && r.p > 0.0
        })
        .map(|r| (r.z, r.p.sqrt()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let a = my - b * mx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    let num: f64 = runs
        .iter()
        .filter(|r| r.phase_by_fluctuation == Phase::Solid && r.phase_by_z == Phase::Solid)
        .map(|r| r.p * (r.z - zc_cross).powi(2))
        .sum();
    let den: f64 = runs
        .iter()
        .filter(|r| r.phase_by_fluctuation == Phase::Solid && r.phase_by_z == Phase::Solid)
        .map(|r| (r.z - zc_cross).powi(4))
        .sum();
    Some(SolidFit {
        points: pts.len(),
        prefactor: b * b,
        z_c: if b != 0.0 { -a / b } else { f64::NAN },
        r2,
        prefactor_at_crossing: if den > 0.0 { num / den } else { f64::NAN },
    })
}

/// Find the critical point of a sweep (see the module docs). Errors (unusable input): runs
/// without run.json or without nu / rate / mu in the scene, runs of different mu, fewer than two
/// rates with at least two volume fractions each.
pub fn critical_point(
    runs: &[Run],
    reference: &CriticalReference,
) -> Result<CriticalResult, CompareError> {
    analyse(runs, reference).map(|(r, _)| r)
}

/// [`critical_point`] with the bootstrap's ingredients, for [`critical_difference`].
fn analyse(
    runs: &[Run],
    reference: &CriticalReference,
) -> Result<(CriticalResult, Option<Resampler>), CompareError> {
    if runs.is_empty() {
        return Err(CompareError::Input("no runs given".into()));
    }
    let mu0 = scene_f64(&runs[0], &["contact", "mu"])?;
    let (nu_ref, z_ref, source) = reference.at(mu0);
    let mut steady = Vec::new();
    for r in runs {
        let s = steady_of(r, reference.classification.fluid_rel_sigma_p, z_ref)?;
        if (s.mu - mu0).abs() > 1e-9 {
            return Err(CompareError::Input(format!(
                "{} has mu = {} but {} has mu = {mu0}: a sweep must share the friction coefficient",
                s.path,
                s.mu,
                runs[0].dir.display()
            )));
        }
        steady.push(s);
    }
    // Deterministic order whatever the argument order.
    steady.sort_by(|a, b| {
        a.rate
            .total_cmp(&b.rate)
            .then(a.nu.total_cmp(&b.nu))
            .then(a.path.cmp(&b.path))
    });
    let mut notes = Vec::new();
    let undetected: Vec<&str> = steady
        .iter()
        .filter(|s| !s.steady_detected)
        .map(|s| s.path.as_str())
        .collect();
    if !undetected.is_empty() {
        notes.push(format!(
            "MSER-5 found no steady state in {} of {} runs, e.g. {} (each used from its truncation bound; run longer; every one is marked in `runs`, steady_detected = false)",
            undetected.len(),
            steady.len(),
            examples(&undetected)
        ));
    }
    let mut rates: Vec<f64> = Vec::new();
    for s in &steady {
        if !rates.iter().any(|&r| ((r - s.rate) / r).abs() < 1e-6) {
            rates.push(s.rate);
        }
    }
    let group_of = |s: &RunSteady| {
        rates
            .iter()
            .position(|&r| ((r - s.rate) / r).abs() < 1e-6)
            .unwrap_or(0)
    };
    let distinct_nu = |g: usize| {
        let mut v: Vec<f64> = steady
            .iter()
            .filter(|s| group_of(s) == g)
            .map(|s| s.nu)
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        v.len()
    };
    let usable: Vec<usize> = (0..rates.len()).filter(|&g| distinct_nu(g) >= 2).collect();
    if usable.len() < 2 {
        return Err(CompareError::Input(format!(
            "need at least two shear rates with at least two volume fractions each; found rates {:?} with {:?} distinct nu",
            rates,
            (0..rates.len()).map(distinct_nu).collect::<Vec<_>>()
        )));
    }
    // Cells (usable rate index, nu) with their runs ordered by seed.
    let mut cells: Vec<(usize, f64, Vec<usize>)> = Vec::new();
    for (i, s) in steady.iter().enumerate() {
        let Some(gi) = usable.iter().position(|&u| u == group_of(s)) else {
            continue;
        };
        match cells
            .iter_mut()
            .find(|c| c.0 == gi && (c.1 - s.nu).abs() < 1e-9)
        {
            Some(c) => c.2.push(i),
            None => cells.push((gi, s.nu, vec![i])),
        }
    }
    for c in &mut cells {
        c.2.sort_by_key(|&i| steady[i].seed);
        if let Some(w) =
            c.2.windows(2)
                .find(|w| steady[w[0]].seed == steady[w[1]].seed)
        {
            return Err(CompareError::Input(format!(
                "{} and {} are the same specimen (seed {}, rate {}, nu {}): a specimen counts once in a cell",
                steady[w[0]].path, steady[w[1]].path, steady[w[0]].seed, rates[usable[c.0]], c.1
            )));
        }
    }
    // Per cell: mean of the run means, the spread of the run means, the standard error used.
    let stats_of = |runs: &[usize]| -> (f64, f64, f64, f64) {
        let m = runs.len() as f64;
        let mean = runs.iter().map(|&i| steady[i].z).sum::<f64>() / m;
        let se_w = runs
            .iter()
            .map(|&i| steady[i].z_se.powi(2))
            .sum::<f64>()
            .sqrt()
            / m;
        if runs.len() < 2 {
            return (mean, se_w, f64::NAN, f64::NAN);
        }
        let sd = (runs
            .iter()
            .map(|&i| (steady[i].z - mean).powi(2))
            .sum::<f64>()
            / (m - 1.0))
            .sqrt();
        let se_b = sd / m.sqrt();
        (mean, se_b.max(se_w), sd, se_b)
    };
    let cell_stats: Vec<(f64, f64, f64, f64)> = cells.iter().map(|c| stats_of(&c.2)).collect();
    // Specimens shared across rates: every rate's cell at a nu holds the same seeds.
    let mut shared = vec![false; cells.len()];
    let mut nus: Vec<f64> = cells.iter().map(|c| c.1).collect();
    nus.sort_by(f64::total_cmp);
    nus.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    for &nu in &nus {
        let at: Vec<usize> = (0..cells.len())
            .filter(|&k| (cells[k].1 - nu).abs() < 1e-9)
            .collect();
        let seeds = |k: usize| -> Vec<u64> { cells[k].2.iter().map(|&i| steady[i].seed).collect() };
        if at.len() > 1 && at.iter().all(|&k| seeds(k) == seeds(at[0])) {
            for &k in &at {
                shared[k] = true;
            }
        }
    }
    let groups_of = |zs: &[f64]| -> Vec<Vec<(f64, f64)>> {
        (0..usable.len())
            .map(|g| {
                cells
                    .iter()
                    .zip(zs)
                    .filter(|(c, _)| c.0 == g)
                    .map(|(c, &z)| (c.1, z))
                    .collect()
            })
            .collect()
    };
    let means: Vec<f64> = cell_stats.iter().map(|c| c.0).collect();
    let grid_point = estimate_crossing(&groups_of(&means));
    let candidates = all_crossings(&groups_of(&means));
    // Run means per rate (every run a point) and the specimen unit of each run: one unit per
    // (nu, seed) where the rates at that nu share their specimens, else one per run.
    let mut curve_runs: Vec<Vec<usize>> = vec![Vec::new(); usable.len()];
    let mut unit_of = vec![usize::MAX; steady.len()];
    let mut unit_keys: Vec<UnitKey> = Vec::new();
    for (k, c) in cells.iter().enumerate() {
        for &i in &c.2 {
            curve_runs[c.0].push(i);
            let key = UnitKey {
                rate: if shared[k] {
                    u64::MAX
                } else {
                    rates[usable[c.0]].to_bits()
                },
                nu: c.1.to_bits(),
                seed: steady[i].seed,
            };
            unit_of[i] = unit_keys.iter().position(|&u| u == key).unwrap_or_else(|| {
                unit_keys.push(key);
                unit_keys.len() - 1
            });
        }
    }
    let curves_of = |ys: &dyn Fn(usize) -> f64| -> Vec<Vec<(f64, f64)>> {
        curve_runs
            .iter()
            .map(|rs| rs.iter().map(|&i| (steady[i].nu, ys(i))).collect())
            .collect()
    };
    let run_curves = curves_of(&|i| steady[i].z);
    let start = grid_point.map_or_else(
        || {
            let (a, b) = nus
                .first()
                .zip(nus.last())
                .map_or((0.0, 0.0), |(a, b)| (*a, *b));
            0.5 * (a + b)
        },
        |p| p.0,
    );
    let est = reference.estimator;
    let fitted = crossing_by_rule(&run_curves, start, est.rule());
    let point = fitted.as_ref().map(|f| f.0);
    if let Some((gn, gz)) = grid_point {
        notes.push(format!(
            "piecewise-linear crossing of the cell means (depends on the grid, for comparison): nu {gn:.4}, Z {gz:.3}"
        ));
    }
    let pairs_with_many = (0..usable.len())
        .flat_map(|i| (i + 1..usable.len()).map(move |j| (i, j)))
        .filter(|&p| candidates.iter().filter(|c| c.pair == p).count() > 1)
        .count();
    if pairs_with_many > 0 {
        notes.push(format!(
            "{pairs_with_many} pair(s) of piecewise-linear rate curves cross more than once (noise where the curves run together): the estimator starts from the most decisive crossing; see `candidates`"
        ));
    }
    if point.is_none() {
        notes.push(
            "the steady Z(nu) curves of different rates do not cross over the swept nu range"
                .into(),
        );
    }
    let min_seeds = cells.iter().map(|c| c.2.len()).min().unwrap_or(0);
    let single = cells.iter().filter(|c| c.2.len() < 2).count();
    if min_seeds < MIN_SEEDS_FOR_VERDICT {
        notes.push(format!(
            "{single} of {} cells (rate, nu) hold one seed: their runs cannot show the specimen-to-specimen scatter at their nu (the residuals about the lines then mix it with any curvature of Z(nu)), so no verdict is given; give every cell >= 3 seeds (`replicas = 3`)",
            cells.len()
        ));
    } else if min_seeds == 2 {
        notes.push(
            "some cells hold 2 seeds: their spread is poorly known; 3 or more seeds per cell are recommended".into(),
        );
    }
    // Wild-bootstrap replicates (module docs): of the local lines over fixed windows, or of the
    // whole estimator from regenerated run means.
    let bs = reference.bootstrap;
    let mut rng = bootstrap::rng(bs.seed);
    let mut rep_nu = Vec::new();
    let mut rep_z = Vec::new();
    let boot = fitted.as_ref().map(|(_, lines)| {
        let fixed = Boot::new(
            run_curves.clone(),
            lines,
            &curve_runs,
            &unit_of,
            unit_keys.clone(),
            est.method != CrossingMethod::LocalLines || bs.kind.full(),
        );
        if !bs.kind.full() {
            return Resampler::Fixed(fixed);
        }
        let mut run_cell = vec![usize::MAX; steady.len()];
        for (k, c) in cells.iter().enumerate() {
            for &i in &c.2 {
                run_cell[i] = k;
            }
        }
        Resampler::Full(FullBoot {
            nu: steady.iter().map(|s| s.nu).collect(),
            z: steady.iter().map(|s| s.z).collect(),
            run_cell,
            cells: cells.iter().map(|c| (c.0, c.1, c.2.len())).collect(),
            cell_mean: means.clone(),
            curve_runs: curve_runs.clone(),
            unit_of: unit_of.clone(),
            units: unit_keys.clone(),
            df: fixed.df,
            est,
            start_fallback: start,
            range: fixed.range,
        })
    });
    let residual_df = boot.as_ref().map_or(0, |b| b.df());
    if let Some(b) = &boot {
        let mut g = vec![0.0; b.units().len()];
        for _ in 0..bs.reps {
            for v in g.iter_mut() {
                *v = synth::normal(&mut rng);
            }
            let t_scale = t_scale(&mut rng, b.df());
            if let Some((n, z)) = b.replicate(&g, t_scale) {
                rep_nu.push(n);
                rep_z.push(z);
            }
        }
    }
    let share = rep_nu.len() as f64 / bs.reps as f64;
    let missing = bs.reps - rep_nu.len();
    let nan2 = (f64::NAN, f64::NAN);
    let (nu_c, z_c) = point.unwrap_or(nan2);
    let ci_nu = bootstrap_interval(&rep_nu, missing, bs.confidence);
    let ci_z = bootstrap_interval(&rep_z, missing, bs.confidence);
    if missing > 0 {
        notes.push(format!(
            "the fitted rate curves do not meet inside the swept nu range in {:.1}% of the replicates: they count as lying beyond either end of the interval{}",
            100.0 * (1.0 - share),
            if ci_nu.0.is_finite() && ci_nu.1.is_finite() { "" } else { ", which is therefore unbounded" }
        ));
    }
    let t = reference.tolerance;
    let meet_nu = bootstrap_interval(&rep_nu, 0, bs.confidence);
    let meet_z = bootstrap_interval(&rep_z, 0, bs.confidence);
    let nu_check = seeds_from_meeting(
        check(nu_c, ci_nu, nu_ref, t.nu_c, min_seeds),
        meet_nu,
        min_seeds,
    );
    let z_check = seeds_from_meeting(check(z_c, ci_z, z_ref, t.z_c, min_seeds), meet_z, min_seeds);
    let fit_nu = seeds_from_meeting(
        check(nu_c, ci_nu, reference.fit.nu_c.at(mu0), t.nu_c, min_seeds),
        meet_nu,
        min_seeds,
    );
    let fit_z = seeds_from_meeting(
        check(z_c, ci_z, reference.fit.z_c.at(mu0), t.z_c, min_seeds),
        meet_z,
        min_seeds,
    );
    let shared_words = if shared.iter().any(|&x| x) {
        " (shared by the rates that sheared it)"
    } else {
        ""
    };
    let interval_method = if bs.kind.full() {
        format!(
            "{:.0}% percentile interval of {} wild cluster bootstrap replicates of the whole estimator ({}: start, windows, re-centring and crossing re-run in every replicate), the specimen (seed) as the unit: every run mean moves to its cell mean plus its deviation from it times sqrt(n / (n - 1)) times a normal multiplier drawn per specimen{shared_words}, scaled by sqrt(df / chi2(df)), df = {residual_df} (runs minus distinct nu in a window of the estimate, the fewest over the rates)",
            100.0 * bs.confidence,
            bs.reps,
            est.describe(),
        )
    } else {
        format!(
            "{:.0}% percentile interval of {} wild-bootstrap replicates of the {}, the specimen (seed) as the unit: every run mean moves by its leverage-corrected residual times a normal multiplier drawn per specimen{shared_words}, scaled by sqrt(df / chi2(df)), df = {residual_df}{}",
            100.0 * bs.confidence,
            bs.reps,
            est.describe(),
            if est.method == CrossingMethod::LocalLines {
                ""
            } else {
                " (runs minus distinct nu in a window, the fewest over the rates)"
            },
        )
    };
    let cell_summaries: Vec<CellSummary> = cells
        .iter()
        .zip(&cell_stats)
        .zip(&shared)
        .map(|((c, st), &sh)| CellSummary {
            rate: rates[usable[c.0]],
            nu: c.1,
            seeds: c.2.len(),
            z: st.0,
            z_se: st.1,
            seed_sd: st.2,
            shared_specimens: sh,
        })
        .collect();
    let inconsistent: Vec<&str> = steady
        .iter()
        .filter(|s| !s.consistent)
        .map(|s| s.path.as_str())
        .collect();
    if !inconsistent.is_empty() {
        notes.push(format!(
            "fluid/solid by sigma_p/p and by Z against Zc = {z_ref} disagree for {} of {} runs, e.g. {} (every one is marked in `runs`, consistent = false)",
            inconsistent.len(),
            steady.len(),
            examples(&inconsistent)
        ));
    }
    let solid_fit = fit_solid(&steady, if z_c.is_finite() { z_c } else { z_ref });
    let result = CriticalResult {
        mu: mu0,
        reference_source: source.into(),
        rates: usable.iter().map(|&g| rates[g]).collect(),
        runs: steady,
        nu_c: nu_check,
        z_c: z_check,
        candidates,
        fit_nu_c: fit_nu,
        fit_z_c: fit_z,
        bootstrap_cross_share: share,
        bootstrap_reps: bs.reps,
        confidence: bs.confidence,
        solid_fit,
        cells: cell_summaries,
        min_seeds,
        interval_method,
        notes,
    };
    Ok((result, boot))
}

/// A specimen of the wild bootstrap: the rates at a nu that sheared the same specimens share
/// one (`rate` = u64::MAX), otherwise each run is its own (`rate` = the rate's bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct UnitKey {
    rate: u64,
    nu: u64,
    seed: u64,
}

/// The fitted local lines of a sweep and what a wild-bootstrap replicate moves (module docs).
struct Boot {
    run_curves: Vec<Vec<(f64, f64)>>,
    lines: Vec<local_linear::Line>,
    /// Per rate: (point index, fitted value, leverage-corrected residual, unit index).
    terms: Vec<Vec<(usize, f64, f64, usize)>>,
    units: Vec<UnitKey>,
    /// Degrees of freedom of the t scaling (module docs).
    df: usize,
    range: Option<(f64, f64)>,
}

impl Boot {
    fn new(
        run_curves: Vec<Vec<(f64, f64)>>,
        lines: &[local_linear::Line],
        curve_runs: &[Vec<usize>],
        unit_of: &[usize],
        units: Vec<UnitKey>,
        pure_error_df: bool,
    ) -> Boot {
        // Per line: its runs, and its distinct nu.
        let counts: Vec<(usize, usize)> = lines
            .iter()
            .enumerate()
            .map(|(g, l)| {
                let mut xs: Vec<u64> = l
                    .idx
                    .iter()
                    .map(|&j| run_curves[g][j].0.to_bits())
                    .collect();
                xs.sort_unstable();
                xs.dedup();
                (l.idx.len(), xs.len())
            })
            .collect();
        let fewest = |f: fn(usize, usize) -> usize| {
            counts
                .iter()
                .map(|&(n, k)| f(n, k))
                .min()
                .unwrap_or(0)
                .max(1)
        };
        let pure = fewest(|n, k| n.saturating_sub(k));
        let df = fewest(|_, k| k.saturating_sub(2));
        let df = if pure_error_df { pure } else { df };
        let terms = lines
            .iter()
            .enumerate()
            .map(|(g, l)| {
                l.idx
                    .iter()
                    .zip(&l.leverage)
                    .map(|(&j, &h)| {
                        let (x, y) = run_curves[g][j];
                        let f = l.a + l.b * x;
                        let e = if h < 1.0 - 1e-9 {
                            (y - f) / (1.0 - h)
                        } else {
                            0.0
                        };
                        (j, f, e, unit_of[curve_runs[g][j]])
                    })
                    .collect()
            })
            .collect();
        Boot {
            range: local_linear::common_range(&run_curves),
            run_curves,
            lines: lines.to_vec(),
            terms,
            units,
            df,
        }
    }

    /// One replicate: every run mean in the windows moved to fitted + t_scale g[unit] residual,
    /// the lines refitted and intersected; `None` when they do not meet inside the swept range.
    fn replicate(&self, g: &[f64], t_scale: f64) -> Option<(f64, f64)> {
        let rep_lines: Option<Vec<local_linear::Line>> = self
            .terms
            .iter()
            .enumerate()
            .map(|(k, tt)| {
                let mut pts = self.run_curves[k].clone();
                for &(j, f, e, u) in tt {
                    pts[j].1 = f + t_scale * g[u] * e;
                }
                local_linear::fit(&pts, self.lines[k].idx.clone())
            })
            .collect();
        rep_lines
            .as_deref()
            .and_then(local_linear::intersect)
            .filter(|p| self.range.is_some_and(|(lo, hi)| p.0 >= lo && p.0 <= hi))
    }
}

/// The whole estimator re-run on regenerated run means (`[bootstrap] kind = "full-..."`,
/// module docs).
struct FullBoot {
    /// Per run (the order of the steady states): nu, steady mean, its cell.
    nu: Vec<f64>,
    z: Vec<f64>,
    run_cell: Vec<usize>,
    /// Per cell: (rate index, nu, runs).
    cells: Vec<(usize, f64, usize)>,
    cell_mean: Vec<f64>,
    curve_runs: Vec<Vec<usize>>,
    unit_of: Vec<usize>,
    units: Vec<UnitKey>,
    df: usize,
    est: EstimatorSettings,
    /// The estimator's start when the cell means' curves do not cross.
    start_fallback: f64,
    range: Option<(f64, f64)>,
}

impl FullBoot {
    fn replicate(&self, g: &[f64], t_scale: f64) -> Option<(f64, f64)> {
        let zr: Vec<f64> = (0..self.z.len())
            .map(|i| {
                let c = self.run_cell[i];
                if c == usize::MAX {
                    return self.z[i];
                }
                let n = self.cells[c].2 as f64;
                let scale = if n > 1.0 { (n / (n - 1.0)).sqrt() } else { 0.0 };
                let m = self.cell_mean[c];
                m + t_scale * g[self.unit_of[i]] * (self.z[i] - m) * scale
            })
            .collect();
        let mut sums = vec![0.0; self.cells.len()];
        for (i, &c) in self.run_cell.iter().enumerate() {
            if c != usize::MAX {
                sums[c] += zr[i];
            }
        }
        let groups: Vec<Vec<(f64, f64)>> = (0..self.curve_runs.len())
            .map(|gi| {
                self.cells
                    .iter()
                    .zip(&sums)
                    .filter(|(c, _)| c.0 == gi)
                    .map(|(c, s)| (c.1, s / c.2 as f64))
                    .collect()
            })
            .collect();
        let start = estimate_crossing(&groups).map_or(self.start_fallback, |p| p.0);
        let curves: Vec<Vec<(f64, f64)>> = self
            .curve_runs
            .iter()
            .map(|rs| rs.iter().map(|&i| (self.nu[i], zr[i])).collect())
            .collect();
        crossing_by_rule(&curves, start, self.est.rule())
            .map(|f| f.0)
            .filter(|p| self.range.is_some_and(|(lo, hi)| p.0 >= lo && p.0 <= hi))
    }
}

/// A sweep's bootstrap: the fixed windows or the whole estimator (`[bootstrap] kind`).
enum Resampler {
    Fixed(Boot),
    Full(FullBoot),
}

impl Resampler {
    fn units(&self) -> &[UnitKey] {
        match self {
            Resampler::Fixed(b) => &b.units,
            Resampler::Full(b) => &b.units,
        }
    }

    fn df(&self) -> usize {
        match self {
            Resampler::Fixed(b) => b.df,
            Resampler::Full(b) => b.df,
        }
    }

    fn replicate(&self, g: &[f64], t_scale: f64) -> Option<(f64, f64)> {
        match self {
            Resampler::Fixed(b) => b.replicate(g, t_scale),
            Resampler::Full(b) => b.replicate(g, t_scale),
        }
    }
}

/// The percentile interval of `reps` (`missing` replicates beyond either end).
fn bootstrap_interval(reps: &[f64], missing: usize, confidence: f64) -> (f64, f64) {
    interval_with_missing(&mut reps.to_vec(), missing, confidence)
}

/// sqrt(df / chi^2(df)) from `df` standard normals.
fn t_scale<R: rand::Rng>(rng: &mut R, df: usize) -> f64 {
    let chi2: f64 = (0..df).map(|_| synth::normal(rng).powi(2)).sum();
    (df as f64 / chi2).sqrt()
}

/// Margins and confidence of the code-to-code difference of the critical point
/// (`[code_difference]` of `reference/critical.toml`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CodeDifferenceSettings {
    /// |nu_c(a) - nu_c(b)| the codes may differ by.
    pub nu_c: f64,
    /// |Z_c(a) - Z_c(b)| the codes may differ by.
    pub z_c: f64,
    /// Confidence of the interval of the difference (0.95: two one-sided tests at a nominal
    /// 2.5 % each, which the percentile interval's short tails bring to at most 5 %, measured in
    /// tests/coverage.rs).
    pub confidence: f64,
}

impl Default for CodeDifferenceSettings {
    fn default() -> Self {
        CodeDifferenceSettings {
            nu_c: 0.004,
            z_c: 0.1,
            confidence: 0.95,
        }
    }
}

/// The code-to-code difference a - b of the critical point ([`critical_difference`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CriticalDifference {
    pub a: CriticalResult,
    pub b: CriticalResult,
    /// nu_c(a) - nu_c(b) against 0 +- the margin: within = the codes agree.
    pub nu_c: Check,
    /// Z_c(a) - Z_c(b) against 0 +- the margin.
    pub z_c: Check,
    /// The two codes sheared the same specimens (the same (nu, seed) units): one bootstrap
    /// multiplier per specimen moves both codes' runs of it.
    pub paired: bool,
    pub confidence: f64,
    pub bootstrap_reps: usize,
    /// Share of the replicates in which both codes' lines meet inside the swept range.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub bootstrap_cross_share: f64,
    pub interval_method: String,
    pub notes: Vec<String>,
}

impl CriticalDifference {
    /// PASS when both differences lie inside their margins (the codes agree), FAIL when either
    /// lies entirely outside, INCONCLUSIVE otherwise.
    pub fn result_word(&self) -> &'static str {
        let st = [self.nu_c.status, self.z_c.status];
        if st.iter().all(|&s| s == CheckStatus::Within) {
            "PASS"
        } else if st.contains(&CheckStatus::Outside) {
            "FAIL"
        } else {
            "INCONCLUSIVE"
        }
    }

    pub fn render_text(&self, a: &str, b: &str) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "code-to-code difference of the critical point, {a} - {b} ({}):",
            if self.paired {
                "paired by specimen"
            } else {
                "unpaired"
            }
        );
        for (name, c, ea, eb) in [
            ("nu_c", &self.nu_c, self.a.nu_c, self.b.nu_c),
            ("Z_c", &self.z_c, self.a.z_c, self.b.z_c),
        ] {
            let _ = writeln!(
                s,
                "  {name:<5} {a} {:.4} [{:.4}, {:.4}]  {b} {:.4} [{:.4}, {:.4}]  difference {:+.4}  {:.0}% CI [{:+.4}, {:+.4}]  margin +-{}  -> {:?}{}",
                ea.estimate,
                ea.ci_lo,
                ea.ci_hi,
                eb.estimate,
                eb.ci_lo,
                eb.ci_hi,
                c.estimate,
                100.0 * self.confidence,
                c.ci_lo,
                c.ci_hi,
                c.tolerance,
                c.status,
                match c.seeds_needed {
                    Some(n) => format!(
                        " ({}~{n} seeds per cell would decide it)",
                        if c.ci_lo.is_finite() && c.ci_hi.is_finite() { "" } else { "at least " }
                    ),
                    None => String::new(),
                }
            );
        }
        let _ = writeln!(s, "  interval: {}", self.interval_method);
        for n in &self.notes {
            let _ = writeln!(s, "  note: {n}");
        }
        let _ = writeln!(s, "  RESULT (code difference): {}", self.result_word());
        s
    }
}

/// The critical point of two codes' sweeps and their difference a - b (nu_c and Z_c), with a
/// wild-bootstrap interval that resamples the specimen. When both sweeps hold the same specimen
/// units ((nu, seed), shared by the rates, or (rate, nu, seed)), each replicate draws one
/// multiplier per specimen and moves both codes' runs of it with it (paired by specimen);
/// otherwise the codes draw independently. One t scaling per replicate, with the smaller of the
/// two codes' degrees of freedom. A replicate in which either code's lines do not meet inside
/// its swept range counts as lying beyond either end of the interval. The verdict is that of
/// [`check`] against 0 +- the margin of `settings` (within: the codes agree).
pub fn critical_difference(
    a: &[Run],
    b: &[Run],
    reference: &CriticalReference,
    settings: &CodeDifferenceSettings,
) -> Result<CriticalDifference, CompareError> {
    let (ra, ba) = analyse(a, reference)?;
    let (rb, bb) = analyse(b, reference)?;
    let mut notes = Vec::new();
    if (ra.mu - rb.mu).abs() > 1e-9 {
        return Err(CompareError::Input(format!(
            "the two sweeps have mu = {} and {}: a difference of critical points needs one friction",
            ra.mu, rb.mu
        )));
    }
    let paired = match (&ba, &bb) {
        (Some(x), Some(y)) => {
            x.units().len() == y.units().len() && x.units().iter().all(|u| y.units().contains(u))
        }
        _ => false,
    };
    let bs = reference.bootstrap;
    let mut rng = bootstrap::rng(bs.seed ^ 0x5eed_d1ff);
    let (mut d_nu, mut d_z) = (Vec::new(), Vec::new());
    if let (Some(x), Some(y)) = (&ba, &bb) {
        let map_y: Vec<usize> = y
            .units()
            .iter()
            .map(|u| x.units().iter().position(|v| v == u).unwrap_or(usize::MAX))
            .collect();
        let df = x.df().min(y.df());
        let mut gx = vec![0.0; x.units().len()];
        let mut gy = vec![0.0; y.units().len()];
        for _ in 0..bs.reps {
            for v in gx.iter_mut() {
                *v = synth::normal(&mut rng);
            }
            for (k, v) in gy.iter_mut().enumerate() {
                *v = if paired {
                    gx[map_y[k]]
                } else {
                    synth::normal(&mut rng)
                };
            }
            let t = t_scale(&mut rng, df);
            if let (Some(p), Some(q)) = (x.replicate(&gx, t), y.replicate(&gy, t)) {
                d_nu.push(p.0 - q.0);
                d_z.push(p.1 - q.1);
            }
        }
    }
    let share = d_nu.len() as f64 / bs.reps as f64;
    let missing = bs.reps - d_nu.len();
    let (est_nu, est_z) = (
        ra.nu_c.estimate - rb.nu_c.estimate,
        ra.z_c.estimate - rb.z_c.estimate,
    );
    let ci_nu = bootstrap_interval(&d_nu, missing, settings.confidence);
    let ci_z = bootstrap_interval(&d_z, missing, settings.confidence);
    if missing > 0 {
        notes.push(format!(
            "in {:.1}% of the replicates the fitted curves of one code do not meet inside its swept range: they count as lying beyond either end of the interval",
            100.0 * (1.0 - share)
        ));
    }
    if !paired {
        notes.push(
            "the sweeps do not hold the same specimens (nu, seed): the codes are resampled independently (unpaired)".into(),
        );
    }
    let seeds = ra.min_seeds.min(rb.min_seeds);
    let meet_nu = bootstrap_interval(&d_nu, 0, settings.confidence);
    let meet_z = bootstrap_interval(&d_z, 0, settings.confidence);
    let nu_c = seeds_from_meeting(
        check(est_nu, ci_nu, 0.0, settings.nu_c, seeds),
        meet_nu,
        seeds,
    );
    let z_c = seeds_from_meeting(check(est_z, ci_z, 0.0, settings.z_c, seeds), meet_z, seeds);
    let interval_method = format!(
        "{:.0}% percentile interval of {} wild-bootstrap replicates of both codes' {}, the specimen as the unit{}",
        100.0 * settings.confidence,
        bs.reps,
        if bs.kind.full() {
            "whole estimators (run means regenerated about their cell means, the estimator re-run)"
        } else {
            "local lines over fixed windows"
        },
        if paired {
            ": one multiplier per specimen moves both codes' runs of it (paired)"
        } else {
            ", drawn independently per code (unpaired)"
        }
    );
    Ok(CriticalDifference {
        a: ra,
        b: rb,
        nu_c,
        z_c,
        paired,
        confidence: settings.confidence,
        bootstrap_reps: bs.reps,
        bootstrap_cross_share: share,
        interval_method,
        notes,
    })
}

#[cfg(test)]
mod result_word_tests {
    use super::*;

    /// The seeds that would decide a value: the interval shrinks as 1 / sqrt(n) about the
    /// estimate until it clears the band on the side that straddles it; always more than now.
    #[test]
    fn seeds_to_decide_by_the_straddling_side() {
        // Band [4.4, 4.8]; estimate 5.0, interval [4.7, 5.2]: 0.3 towards the band, 0.2 away
        // from its edge: 3 (0.3 / 0.2)^2 = 6.75 -> 7.
        assert_eq!(seeds_to_decide(5.0, (4.7, 5.2), 4.6, 0.2, 3), Some(7));
        // Inside: [4.55, 4.85] about 4.7, the upper side 0.15 against 0.1 of room: 6.75 -> 7.
        assert_eq!(seeds_to_decide(4.7, (4.55, 4.85), 4.6, 0.2, 3), Some(7));
        // Barely straddling: at least one more seed.
        assert_eq!(seeds_to_decide(5.0, (4.799, 5.1), 4.6, 0.2, 3), Some(4));
        // On the edge: no number of seeds decides it.
        assert_eq!(seeds_to_decide(4.8, (4.7, 4.9), 4.6, 0.2, 3), None);
        let c = super::check(5.0, (4.7, 5.2), 4.6, 0.2, 3);
        assert_eq!(
            (c.status, c.seeds_needed),
            (CheckStatus::Inconclusive, Some(7))
        );
        // An unbounded interval takes its figure from the replicates whose lines meet.
        let u = seeds_from_meeting(
            super::check(5.0, (f64::NEG_INFINITY, 5.2), 4.6, 0.2, 3),
            (4.7, 5.2),
            3,
        );
        assert_eq!(u.seeds_needed, Some(7));
    }

    #[test]
    fn estimator_setting_parses_and_is_checked() {
        let p = Path::new("x.toml");
        let d = CriticalReference::default();
        assert_eq!(d.estimator.method, CrossingMethod::Bracket);
        let with =
            |extra: &str| CriticalReference::parse(p, &format!("{DEFAULT_CRITICAL}\n{extra}"));
        let b = with("[estimator]\nmethod = \"bracket\"\n").unwrap();
        assert_eq!(b.estimator.method, CrossingMethod::Bracket);
        let l = with("[estimator]\nmethod = \"local-lines\"\n").unwrap();
        assert_eq!(l.estimator.method, CrossingMethod::LocalLines);
        let e = with("[estimator]\nmethod = \"narrowing-lines\"\n").unwrap_err();
        assert!(e.to_string().contains("narrowing-lines"), "{e}");
        assert!(with("[estimator]\nmethod = \"bracket\"\nmin_nu = 4\n").is_err());
        assert!(with("[estimator]\nmethod = \"spline\"\n").is_err());
    }

    #[test]
    fn bootstrap_kind_parses_and_is_refused_by_name() {
        let p = Path::new("x.toml");
        assert_eq!(
            CriticalReference::default().bootstrap.kind,
            BootstrapKind::FullPercentile
        );
        let with = |kind: &str| {
            // The first `confidence` is [bootstrap]'s.
            let text = DEFAULT_CRITICAL.replacen(
                "confidence = 0.95\n",
                &format!("confidence = 0.95\nkind = \"{kind}\"\n"),
                1,
            );
            CriticalReference::parse(p, &text)
        };
        for (name, k) in [
            ("fixed-windows", BootstrapKind::FixedWindows),
            ("full-percentile", BootstrapKind::FullPercentile),
        ] {
            assert_eq!(with(name).unwrap().bootstrap.kind, k);
            assert_eq!(k.name(), name);
        }
        let e = with("jackknife").unwrap_err().to_string();
        assert!(
            e.contains("bootstrap.kind")
                && e.contains("jackknife")
                && e.contains("full-percentile"),
            "{e}"
        );
        assert!(with("full-basic").is_err());
    }

    fn check(status: CheckStatus) -> Check {
        Check {
            estimate: 0.6,
            ci_lo: 0.59,
            ci_hi: 0.61,
            reference: 0.596,
            tolerance: 0.008,
            status,
            seeds_needed: None,
        }
    }

    #[test]
    fn inconclusive_is_not_fail() {
        use CheckStatus::*;
        let mut r = CriticalResult {
            mu: 0.3,
            reference_source: String::new(),
            rates: vec![],
            runs: vec![],
            nu_c: check(Within),
            z_c: check(Within),
            fit_nu_c: check(Within),
            fit_z_c: check(Within),
            candidates: vec![],
            bootstrap_cross_share: 1.0,
            bootstrap_reps: 0,
            confidence: 0.95,
            solid_fit: None,
            cells: vec![],
            min_seeds: 3,
            interval_method: String::new(),
            notes: vec![],
        };
        assert_eq!(r.result_word(), "PASS");
        r.z_c.status = Inconclusive;
        assert_eq!(r.result_word(), "INCONCLUSIVE");
        r.nu_c.status = Outside;
        assert_eq!(r.result_word(), "FAIL");
        assert!(r.render_text().contains("RESULT: FAIL"));
    }
}
