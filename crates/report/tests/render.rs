//! Renders every figure and a whole report from synthetic series with the shapes of the paper's
//! (Z rising from 0 to a steady value with a strain scale of a few percent, p* following roughly
//! (Z - Z_c)^2 in the solid regime, fluctuations decaying) and checks what a reader relies on: the
//! files exist, the figures carry their legends and dimensionless axis labels, log axes survive
//! non-positive values, the verdict tables and the overall status are right.

use granshear_report::figures::*;
use granshear_report::*;
use granshear_series::{Quantity, Sample};

/// Deterministic pseudo-noise in [-1, 1].
fn noise(i: u64, salt: u64) -> f64 {
    let mut x = i
        .wrapping_mul(6364136223846793005)
        .wrapping_add(salt.wrapping_mul(1442695040888963407));
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51afd7ed558ccd);
    x ^= x >> 33;
    (x as f64 / u64::MAX as f64) * 2.0 - 1.0
}

fn synthetic(z_ss: f64, salt: u64) -> Vec<Sample> {
    (0..400)
        .map(|i| {
            let g = i as f64 * 0.001;
            let z = z_ss * (1.0 - (-g / 0.03).exp()) + 0.15 * noise(i, salt);
            let p = if z > 4.6 {
                2e-3 * (z - 4.6).powi(2)
            } else {
                1e-6
            } * (1.0 + 0.1 * noise(i, salt + 7));
            Sample {
                step: i * 100,
                t: g / 1e-3,
                strain: g,
                z,
                p,
                temp: 1e-7 * (1.0 + 0.2 * noise(i, salt + 3)),
                ..Default::default()
            }
        })
        .collect()
}

#[test]
fn figures_render_with_labels_and_legends() {
    let a = synthetic(5.0, 1);
    let b = synthetic(5.05, 2);
    let traces = [
        Trace {
            label: "granshear",
            color: 0,
            samples: &a,
        },
        Trace {
            label: "lammps",
            color: 1,
            samples: &b,
        },
    ];
    let z = strain_figure(
        "Z against strain",
        &traces,
        Quantity::Z,
        Some(0.01),
        false,
        Some(4.6),
    );
    let svg = z.to_svg().unwrap();
    assert!(svg.starts_with("<svg"), "not an SVG");
    for needle in [
        "granshear",
        "lammps",
        "shear strain gamma (dimensionless)",
        "coordination number",
        "Z_c = 4.60",
    ] {
        assert!(svg.contains(needle), "Z plot lacks `{needle}`");
    }
    // 40 windows of 0.01 per trace: one point per window, not per sample.
    assert_eq!(z.curves[0].points.len(), 40);

    // p* has values of 1e-6 and ~1e-3: log axis; sigma/mean also log.
    let p = strain_figure("p*", &traces, Quantity::P, Some(0.01), true, None);
    assert!(p.to_svg().unwrap().contains("p* = p d / k_n"));
    let rs = rel_sigma_figure("sigma/mean of Z", &traces, Quantity::Z, 0.01);
    assert!(rs.log_y && rs.has_data());
    rs.to_svg().unwrap();

    // A log axis with a zero value drops it instead of failing.
    let with_zero = XyPlot::new("t", "x", "y").log_y(true).curve(Curve::new(
        "c",
        vec![(0.0, 0.0), (1.0, 1e-3), (2.0, 1e-2)],
        Style::LinePoints,
        0,
    ));
    assert_eq!(with_zero.dropped_points(), 1);
    with_zero.to_svg().unwrap();
}

fn steady_points() -> Vec<SteadyPoint> {
    let mut pts = Vec::new();
    for (k, rate) in [1e-3, 1e-4].into_iter().enumerate() {
        for nu in [0.58, 0.59, 0.60, 0.61, 0.62] {
            // Curves at different rates cross at (0.596, 4.6): slope grows as the rate drops.
            let slope: f64 = if k == 0 { 40.0 } else { 60.0 };
            let z: f64 = 4.6 + slope * (nu - 0.596);
            let p = if z > 4.6 {
                3e-3 * (z - 4.6).powi(2)
            } else {
                1e-5 * rate / 1e-3
            };
            pts.push(SteadyPoint {
                label: format!("granshear, rate {rate:.0e}"),
                color: k,
                nu,
                rate,
                z,
                z_ci: (z - 0.05, z + 0.05),
                p,
                p_ci: (0.9 * p, 1.1 * p),
            });
        }
    }
    pts
}

#[test]
fn critical_figures_and_scaling_fit() {
    assert!((nu_c_fit(0.3) - 0.5949).abs() < 1e-3);
    assert!((z_c_fit(0.3) - 4.563).abs() < 1e-2);
    let pts = steady_points();
    let mark = CriticalMark {
        nu_c: 0.596,
        nu_ci: (0.594, 0.598),
        z_c: 4.6,
        z_ci: (4.5, 4.7),
    };
    let f = z_vs_nu_figure(&pts, Some(mark));
    let svg = f.to_svg().unwrap();
    assert!(svg.contains("paper nu_c = 0.596") && svg.contains("measured crossing"));
    let (pz, a) = p_vs_z_figure(&pts, 4.6);
    // The synthetic solid branch is exactly 3e-3 (Z - Z_c)^2: the fit must recover it.
    let a = a.expect("points above Z_c");
    assert!((a - 3e-3).abs() < 1e-9, "A = {a}");
    assert!(pz.to_svg().unwrap().contains("(Z - 4.60)^2"));
    let phase = [
        PhasePoint {
            mu0: 0.0,
            nu: 0.59,
            z0: 0.0,
            packing: false,
        },
        PhasePoint {
            mu0: 0.5,
            nu: 0.59,
            z0: 4.9,
            packing: true,
        },
    ];
    for panel in [PhasePanel::Nu, PhasePanel::Z] {
        let svg = phase_figure(panel, &phase, 0.3, Some(mark))
            .to_svg()
            .unwrap();
        assert!(svg.contains("exp(-5 mu)") && svg.contains("random packing"));
    }
    let wp = work_precision_figure(
        "work-precision",
        &[
            WorkPoint {
                label: "granshear".into(),
                runtime: 3.0,
                error: 0.02,
            },
            WorkPoint {
                label: "granshear".into(),
                runtime: 12.0,
                error: 0.005,
            },
            WorkPoint {
                label: "lammps".into(),
                runtime: 20.0,
                error: 0.005,
            },
        ],
        "relative error of steady Z (dimensionless)",
    );
    assert!(wp.log_x && wp.log_y);
    assert!(wp.to_svg().unwrap().contains("wall time (s)"));
}

fn row(status: Status, q: &str) -> VerdictRow {
    VerdictRow {
        check: "granshear vs lammps".into(),
        subject: "le_small".into(),
        quantity: q.into(),
        value: 0.012,
        ci: Some((-0.01, 0.034)),
        expected: "|rel diff| <= 0.05".into(),
        status,
        detail: String::new(),
        margin: None,
        margin_rel: None,
        value_rel: None,
    }
}

#[test]
fn report_writes_html_markdown_json_with_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let a = synthetic(5.0, 1);
    let traces = [Trace {
        label: "granshear",
        color: 0,
        samples: &a,
    }];
    strain_figure("Z", &traces, Quantity::Z, Some(0.01), false, None)
        .write_svg(&dir.path().join("z.svg"))
        .unwrap();
    strain_figure("Z", &traces, Quantity::Z, Some(0.01), false, None)
        .write_png(&dir.path().join("z.png"))
        .unwrap();
    let png = std::fs::read(dir.path().join("z.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let mut r = Report {
        suite: "unit".into(),
        title: "granshear validate: unit".into(),
        generated: "2026-12-13 15:00:00 UTC".into(),
        wall_time_s: 1.5,
        summary: vec!["2 cores".into()],
        sections: vec![Section {
            title: "le_small".into(),
            text: vec!["<script>alert(1)</script>".into()],
            verdicts: vec![row(Status::Pass, "Z"), row(Status::Pass, "p")],
            tables: vec![granshear_report::Table {
                caption: "throughput <measured>".into(),
                header: vec!["N".into(), "steps/s".into()],
                rows: vec![vec!["2000".into(), "4134".into()]],
            }],
            figures: vec![Figure {
                file: "z.svg".into(),
                caption: "Z against strain".into(),
            }],
        }],
        provenance: vec![],
        skips_fail: false,
        no_checks_pass: false,
    };
    assert_eq!(r.overall(), Status::Pass);
    write_report(dir.path(), &r).unwrap();
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(html.contains("banner pass") && html.contains("<img src=\"z.svg\""));
    assert!(html.contains("[-0.01000, 0.03400]"), "CI missing");
    assert!(!html.contains("<script>"), "text must be escaped");
    assert!(
        html.contains("throughput &lt;measured&gt;") && html.contains("<td>4134</td>"),
        "section table missing or unescaped"
    );
    r.sections[0].verdicts.push(row(Status::Inconclusive, "T"));
    assert_eq!(r.overall(), Status::Inconclusive);
    write_report(dir.path(), &r).unwrap();
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(html.contains("banner inconclusive") && html.contains("none is outside tolerance"));
    r.sections[0].verdicts.push(row(Status::Fail, "T"));
    assert_eq!(r.overall(), Status::Fail);
    write_report(dir.path(), &r).unwrap();
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(
        html.contains("banner fail")
            && html
                .contains("1 check(s) outside tolerance, the physics is off; 1 more inconclusive")
    );
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(md.contains("**Overall: FAIL**") && md.contains("| **FAIL** |"));
    assert!(
        md.contains("| N | steps/s |\n|---|---|\n| 2000 | 4134 |"),
        "{md}"
    );
    let back: Report =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap())
            .unwrap();
    assert_eq!(back, r);
    // Unmeasured values (NaN, written as null) read back as NaN.
    let mut nan_row = row(Status::Error, "Z");
    nan_row.value = f64::NAN;
    nan_row.ci = Some((f64::NAN, 1.0));
    let back: VerdictRow = serde_json::from_str(&serde_json::to_string(&nan_row).unwrap()).unwrap();
    assert!(back.value.is_nan() && back.ci.unwrap().0.is_nan() && back.ci.unwrap().1 == 1.0);
    // A report with nothing evaluated proves nothing.
    assert_eq!(Report::default().overall(), Status::Error);
    if let Ok(keep) = std::env::var("GRANSHEAR_KEEP_REPORT") {
        let _ = std::fs::remove_dir_all(&keep);
        std::fs::create_dir_all(&keep).unwrap();
        for f in ["index.html", "report.md", "z.svg", "z.png"] {
            std::fs::copy(dir.path().join(f), std::path::Path::new(&keep).join(f)).unwrap();
        }
    }
}

/// The ensemble figure draws one curve per code: the mean over its seeds of each window mean,
/// with the seeds' range as its band, and marks the start of the steady state.
#[test]
fn ensemble_figure_is_the_seed_mean_with_the_range_as_band() {
    let (a, b) = (synthetic(5.0, 1), synthetic(5.4, 2));
    let e = [Ensemble {
        label: "granshear",
        color: 0,
        runs: vec![&a, &b],
    }];
    let f = ensemble_figure("Z", &e, Quantity::Z, 0.01, false, Some(4.6), Some(0.1));
    assert_eq!(f.curves.len(), 1);
    let c = &f.curves[0];
    assert!(c.label.contains("mean of 2 seeds"), "{}", c.label);
    let band = c.band.as_ref().unwrap();
    let wa = granshear_series::window_stats(&a, Quantity::Z, 0.01);
    let wb = granshear_series::window_stats(&b, Quantity::Z, 0.01);
    assert_eq!(c.points.len(), wa.len());
    for (k, (&(x, y), &(lo, hi))) in c.points.iter().zip(band).enumerate() {
        assert_eq!(x, wa[k].strain);
        assert!((y - 0.5 * (wa[k].mean + wb[k].mean)).abs() < 1e-12);
        assert_eq!(
            (lo, hi),
            (wa[k].mean.min(wb[k].mean), wa[k].mean.max(wb[k].mean))
        );
    }
    assert!(f
        .ref_lines
        .iter()
        .any(|r| matches!(r, RefLine::Vertical { x, .. } if *x == 0.1)));
    assert!(f.to_svg().unwrap().contains("steady from here"));
    // one seed: its own curve, no band
    let one = [Ensemble {
        label: "lammps",
        color: 1,
        runs: vec![&a],
    }];
    let f = ensemble_figure("Z", &one, Quantity::Z, 0.01, false, None, None);
    assert_eq!(
        (f.curves[0].label.as_str(), f.curves[0].band.is_none()),
        ("lammps", true)
    );
}
