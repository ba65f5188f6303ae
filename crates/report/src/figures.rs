//! The report's figures, in the style of the paper (Vescovi, Berzi & di Prisco): series against
//! strain with every code overlaid (Figs. 4, 5, 7-13), scaled standard deviation sigma/mean
//! against strain on a log axis (Figs. 5, 9, 10-12b), steady Z against nu with the crossing at nu_c
//! (Fig. 3), the phase diagram of nu and Z against mu0 with the fits of Sun & Sundaresan (Fig. 6),
//! p* against Z with the (Z - Z_c)^2 scaling of the solid regime (Fig. 14a), and a generic
//! work-precision plot. Each function returns an [`XyPlot`]; callers write it where they want.
//!
//! All axes are dimensionless, scaled by the particle diameter d, density rho_p and normal
//! stiffness k_n: strain gamma is a pure number, p* = p d / k_n, T* = T d rho_p / k_n, nu and Z are
//! pure numbers, mu0 is a friction coefficient.

use crate::plot::{Curve, LegendPos, Style, XyPlot};
use granshear_series::{window_stats, Quantity, Sample};

/// Fit of the critical volume fraction against friction in steady simple shear (paper eq. 2,
/// from Sun & Sundaresan): nu_c(mu) = 0.582 + 0.058 exp(-5 mu). Dimensionless.
pub fn nu_c_fit(mu: f64) -> f64 {
    0.582 + 0.058 * (-5.0 * mu).exp()
}

/// Fit of the critical coordination number against friction (paper eq. 3):
/// Z_c(mu) = 4.15 + 1.85 exp(-5 mu). Dimensionless.
pub fn z_c_fit(mu: f64) -> f64 {
    4.15 + 1.85 * (-5.0 * mu).exp()
}

/// One code's series for overlaid plots.
#[derive(Debug, Clone, Copy)]
pub struct Trace<'a> {
    /// Legend label, e.g. "granshear", "lammps (stored reference)".
    pub label: &'a str,
    /// Palette index: keep one colour per code across the report.
    pub color: usize,
    pub samples: &'a [Sample],
}

/// Quantity `q` against strain for every trace. With `window`, each point is the mean over a
/// strain window (the paper: 10 measurements over Delta gamma = 0.01); otherwise raw samples.
/// `z_c` draws the critical coordination number as a dashed line (for Z plots).
pub fn strain_figure(
    title: &str,
    traces: &[Trace],
    q: Quantity,
    window: Option<f64>,
    log_y: bool,
    z_c: Option<f64>,
) -> XyPlot {
    let mut plot = XyPlot::new(title, "shear strain gamma (dimensionless)", q.label())
        .log_y(log_y)
        .legend(LegendPos::LowerRight);
    for t in traces {
        let pts: Vec<(f64, f64)> = match window {
            Some(w) if w > 0.0 => window_stats(t.samples, q, w)
                .into_iter()
                .map(|s| (s.strain, s.mean))
                .collect(),
            _ => t.samples.iter().map(|s| (s.strain, q.of(s))).collect(),
        };
        let pts: Vec<(f64, f64)> = pts.into_iter().filter(|p| p.1.is_finite()).collect();
        if pts.is_empty() {
            continue;
        }
        plot = plot.curve(Curve::new(t.label, pts, Style::Line, t.color));
    }
    if let Some(zc) = z_c {
        plot = plot.hline(zc, format!("Z_c = {zc:.2}"));
    }
    plot
}

/// One code's seeds (independent runs of the same scene) for [`ensemble_figure`].
#[derive(Debug, Clone)]
pub struct Ensemble<'a> {
    /// Legend label of the code, e.g. "granshear", "lammps (stored reference)".
    pub label: &'a str,
    pub color: usize,
    /// One series per seed.
    pub runs: Vec<&'a [Sample]>,
}

/// Window mean of `q` against strain per ensemble: the mean over its seeds of each window's
/// mean (windows matched by index: the seeds share the scene, so the strain grid), with the
/// range over the seeds shaded; `steady_from` (strain) marks where the steady state starts,
/// `z_c` draws Z_c. A single seed is drawn as its own curve, without a band.
pub fn ensemble_figure(
    title: &str,
    ensembles: &[Ensemble],
    q: Quantity,
    window: f64,
    log_y: bool,
    z_c: Option<f64>,
    steady_from: Option<f64>,
) -> XyPlot {
    let mut plot = XyPlot::new(title, "shear strain gamma (dimensionless)", q.label())
        .log_y(log_y)
        .legend(LegendPos::LowerRight);
    for e in ensembles {
        let per_seed: Vec<Vec<(f64, f64)>> = e
            .runs
            .iter()
            .map(|r| {
                window_stats(r, q, window)
                    .into_iter()
                    .map(|s| (s.strain, s.mean))
                    .collect()
            })
            .collect();
        let len = per_seed.iter().map(|v| v.len()).min().unwrap_or(0);
        let mut pts = Vec::new();
        let mut band = Vec::new();
        for k in 0..len {
            let vals: Vec<f64> = per_seed
                .iter()
                .map(|v| v[k].1)
                .filter(|y| y.is_finite())
                .collect();
            if vals.is_empty() {
                continue;
            }
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            pts.push((per_seed[0][k].0, mean));
            band.push((lo, hi));
        }
        if pts.is_empty() {
            continue;
        }
        let n = e.runs.len();
        let curve = if n > 1 {
            Curve::new(
                format!("{} (mean of {n} seeds, band: their range)", e.label),
                pts,
                Style::Line,
                e.color,
            )
            .with_band(band)
        } else {
            Curve::new(e.label, pts, Style::Line, e.color)
        };
        plot = plot.curve(curve);
    }
    if let Some(zc) = z_c {
        plot = plot.hline(zc, format!("Z_c = {zc:.2}"));
    }
    if let Some(s) = steady_from.filter(|s| *s > 0.0) {
        plot = plot.vline(s, "steady from here");
    }
    plot
}

/// Scaled standard deviation sigma/|mean| of `q` over strain windows of `window`, log y axis
/// (the paper's Figs. 5 and 9).
pub fn rel_sigma_figure(title: &str, traces: &[Trace], q: Quantity, window: f64) -> XyPlot {
    let mut plot = XyPlot::new(
        title,
        "shear strain gamma (dimensionless)",
        format!("sigma/mean of {} (dimensionless)", q.name()),
    )
    .log_y(true);
    for t in traces {
        let pts: Vec<(f64, f64)> = window_stats(t.samples, q, window)
            .into_iter()
            .map(|s| (s.strain, s.rel_sigma))
            .filter(|p| p.1.is_finite() && p.1 > 0.0)
            .collect();
        if !pts.is_empty() {
            plot = plot.curve(Curve::new(t.label, pts, Style::Line, t.color));
        }
    }
    plot
}

/// A steady-state point of one run: its volume fraction, rate and steady means with their
/// confidence intervals (all dimensionless).
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyPoint {
    /// Series label, e.g. "granshear, rate 1e-3" (points with the same label form one curve).
    pub label: String,
    pub color: usize,
    pub nu: f64,
    /// Dimensionless shear rate gamma_dot*.
    pub rate: f64,
    pub z: f64,
    pub z_ci: (f64, f64),
    /// p* = p d / k_n.
    pub p: f64,
    pub p_ci: (f64, f64),
}

/// A measured critical point with confidence intervals (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalMark {
    pub nu_c: f64,
    pub nu_ci: (f64, f64),
    pub z_c: f64,
    pub z_ci: (f64, f64),
}

fn group(points: &[SteadyPoint]) -> Vec<(&str, usize, Vec<&SteadyPoint>)> {
    let mut out: Vec<(&str, usize, Vec<&SteadyPoint>)> = Vec::new();
    for p in points {
        match out.iter_mut().find(|g| g.0 == p.label) {
            Some(g) => g.2.push(p),
            None => out.push((&p.label, p.color, vec![p])),
        }
    }
    out
}

/// Steady coordination number against volume fraction, one curve per label (code and rate), with
/// the measured crossing (nu_c, Z_c) and the paper's values nu_c = 0.596, Z_c = 4.6 (Fig. 3).
pub fn z_vs_nu_figure(points: &[SteadyPoint], measured: Option<CriticalMark>) -> XyPlot {
    let mut plot = XyPlot::new(
        "Steady Z against nu (paper Fig. 3)",
        "volume fraction nu (dimensionless)",
        Quantity::Z.label(),
    )
    .legend(LegendPos::LowerRight);
    for (label, color, mut pts) in group(points) {
        pts.sort_by(|a, b| a.nu.total_cmp(&b.nu));
        let xy = pts.iter().map(|p| (p.nu, p.z)).collect();
        let err = pts.iter().map(|p| p.z_ci).collect();
        plot = plot.curve(Curve::new(label, xy, Style::LinePoints, color).with_errors(err));
    }
    plot = plot
        .vline(0.596, "paper nu_c = 0.596")
        .hline(4.6, "paper Z_c = 4.6");
    if let Some(m) = measured {
        plot = plot.curve(
            Curve::new(
                format!("measured crossing ({:.4}, {:.2})", m.nu_c, m.z_c),
                vec![(m.nu_c, m.z_c)],
                Style::Diamonds,
                7,
            )
            .with_errors(vec![m.z_ci]),
        );
    }
    plot
}

/// Which panel of the phase diagram (paper Fig. 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhasePanel {
    /// (a) volume fraction against mu0, with nu_c(mu) of eq. 2.
    Nu,
    /// (b) coordination number against mu0, with Z_c(mu) of eq. 3.
    Z,
}

/// A prepared specimen in the phase diagram: its preparation friction mu0, volume fraction and
/// initial coordination number, and whether it came out a gas (Z0 = 0) or a packing.
#[derive(Debug, Clone, PartialEq)]
pub struct PhasePoint {
    pub mu0: f64,
    pub nu: f64,
    pub z0: f64,
    pub packing: bool,
}

/// Phase diagram of the prepared specimens against mu0 with the fit of the critical line, and the
/// measured critical point (at the shear friction `mu`) when there is one (paper Fig. 6).
pub fn phase_figure(
    panel: PhasePanel,
    points: &[PhasePoint],
    mu: f64,
    measured: Option<CriticalMark>,
) -> XyPlot {
    let (title, ylabel, fit): (&str, &str, fn(f64) -> f64) = match panel {
        PhasePanel::Nu => (
            "Phase diagram: nu against mu0 (paper Fig. 6a)",
            "volume fraction nu (dimensionless)",
            nu_c_fit,
        ),
        PhasePanel::Z => (
            "Phase diagram: Z against mu0 (paper Fig. 6b)",
            "Z0, Z_c (coordination number)",
            z_c_fit,
        ),
    };
    let mut plot = XyPlot::new(title, "friction coefficient mu0 (dimensionless)", ylabel);
    if panel == PhasePanel::Z {
        plot = plot.legend(LegendPos::LowerRight);
    }
    let line: Vec<(f64, f64)> = (0..=100)
        .map(|i| i as f64 / 100.0)
        .map(|m| (m, fit(m)))
        .collect();
    let fit_label = match panel {
        PhasePanel::Nu => "nu_c = 0.582 + 0.058 exp(-5 mu)",
        PhasePanel::Z => "Z_c = 4.15 + 1.85 exp(-5 mu)",
    };
    plot = plot.curve(Curve::new(fit_label, line, Style::Line, 7));
    let val = |p: &PhasePoint| match panel {
        PhasePanel::Nu => p.nu,
        PhasePanel::Z => p.z0,
    };
    let gas: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| !p.packing)
        .map(|p| (p.mu0, val(p)))
        .collect();
    let pack: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.packing)
        .map(|p| (p.mu0, val(p)))
        .collect();
    if !gas.is_empty() {
        plot = plot.curve(Curve::new(
            "prepared: athermal gas (Z0 = 0)",
            gas,
            Style::Points,
            0,
        ));
    }
    if !pack.is_empty() {
        plot = plot.curve(Curve::new(
            "prepared: random packing",
            pack,
            Style::Points,
            1,
        ));
    }
    plot = plot.curve(Curve::new(
        "paper critical point (0.596, 4.6)",
        vec![(
            mu,
            match panel {
                PhasePanel::Nu => 0.596,
                PhasePanel::Z => 4.6,
            },
        )],
        Style::Diamonds,
        6,
    ));
    if let Some(m) = measured {
        let (v, ci) = match panel {
            PhasePanel::Nu => (m.nu_c, m.nu_ci),
            PhasePanel::Z => (m.z_c, m.z_ci),
        };
        plot = plot.curve(
            Curve::new("measured critical point", vec![(mu, v)], Style::Diamonds, 2)
                .with_errors(vec![ci]),
        );
    }
    plot.x_range = Some((0.0, 1.0));
    plot
}

/// Prefactor A of the solid-regime scaling p* = A (Z - Z_c)^2 (Sun & Sundaresan), fitted as the
/// geometric mean of p*/(Z - Z_c)^2 over points with Z >= Z_c + `margin`. None without such points.
pub fn fit_solid_scaling(points: &[SteadyPoint], z_c: f64, margin: f64) -> Option<f64> {
    let logs: Vec<f64> = points
        .iter()
        .filter(|p| p.z >= z_c + margin && p.p > 0.0)
        .map(|p| (p.p / (p.z - z_c).powi(2)).ln())
        .collect();
    if logs.is_empty() {
        return None;
    }
    Some((logs.iter().sum::<f64>() / logs.len() as f64).exp())
}

/// Steady p* against Z, log y, with the scaling p* = A (Z - Z_c)^2 of the solid regime drawn
/// for Z > Z_c (paper Fig. 14a). Returns the plot and the fitted prefactor A.
pub fn p_vs_z_figure(points: &[SteadyPoint], z_c: f64) -> (XyPlot, Option<f64>) {
    let mut plot = XyPlot::new(
        "Steady p* against Z (paper Fig. 14a)",
        Quantity::Z.label(),
        Quantity::P.label(),
    )
    .log_y(true)
    .legend(LegendPos::UpperLeft);
    for (label, color, mut pts) in group(points) {
        pts.sort_by(|a, b| a.z.total_cmp(&b.z));
        let xy = pts.iter().map(|p| (p.z, p.p)).collect();
        let err = pts.iter().map(|p| p.p_ci).collect();
        plot = plot.curve(Curve::new(label, xy, Style::Points, color).with_errors(err));
    }
    let a = fit_solid_scaling(points, z_c, 0.3);
    if let Some(a) = a {
        let zmax = points.iter().map(|p| p.z).fold(z_c + 1.0, f64::max);
        let line: Vec<(f64, f64)> = (1..=60)
            .map(|i| z_c + (zmax - z_c) * i as f64 / 60.0)
            .map(|z| (z, a * (z - z_c).powi(2)))
            .collect();
        plot = plot.curve(Curve::new(
            format!("p* = {a:.2e} (Z - {z_c:.2})^2"),
            line,
            Style::Dashed,
            7,
        ));
    }
    plot = plot.vline(z_c, format!("Z_c = {z_c:.2}"));
    (plot, a)
}

/// One point of a work-precision study: which method or setting, its cost and its error.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkPoint {
    /// Curve label (points with the same label are joined).
    pub label: String,
    /// Wall-clock seconds (or any cost), > 0.
    pub runtime: f64,
    /// Error against the reference, > 0 (relative, dimensionless).
    pub error: f64,
}

/// Runtime against error, log-log, one curve per label.
pub fn work_precision_figure(title: &str, points: &[WorkPoint], error_label: &str) -> XyPlot {
    let mut plot = XyPlot::new(title, error_label, "wall time (s)")
        .log_x(true)
        .log_y(true);
    let mut labels: Vec<&str> = Vec::new();
    for p in points {
        if !labels.contains(&p.label.as_str()) {
            labels.push(&p.label);
        }
    }
    for (i, l) in labels.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.label == *l)
            .map(|p| (p.error, p.runtime))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        plot = plot.curve(Curve::new(*l, pts, Style::LinePoints, i));
    }
    plot
}
