//! **Performance section** of a suite report (the suite's `[performance]` table, issue 6): after
//! the physics runs, with the machine otherwise idle, `granshear_bench` measures
//! * throughput: steps/s of granshear and LAMMPS on the same prepared specimen and deck
//!   (`granshear_bench::throughput`), N and thread counts from the suite, with the ratios;
//! * work against precision (`granshear_bench::precision`): dt/t_c from 1/10 to 1/200 for both
//!   codes, with the plots. Its accuracy figures at the scene's default dt/t_c become verdicts:
//!   two-sphere restitution within [`RESTITUTION_TOL`] of the analytic e (each code), elastic-gas
//!   energy error below [`ENERGY_TOL`] over 2000 t*, and steady p* at the default dt within
//!   [`NOISE_FACTOR`] combined standard errors of the same code's dt/t_c = 1/200 run;
//!
//! and the stored stress-test outcomes (`reference/perf/STRESS.md`, from
//! `cargo test -p granshear-engine --release --test stress`) are shown as a table, labelled as
//! stored. Timings are never verdicts (they depend on the machine's load, which is printed).
//! All physical quantities are dimensionless (d, rho_p, k_n); times are seconds on this machine.

use crate::spec::PerformanceSpec;
use crate::validate::row;
use granshear_bench::{precision, throughput};
use granshear_report::{Figure, Section, Status, Table, VerdictRow};
use granshear_scene::Scene;
use std::path::Path;

/// Largest accepted |e / e_analytic - 1| of the two-sphere collision at the default dt.
pub const RESTITUTION_TOL: f64 = 0.005;
/// Largest accepted max |dE/E| of the elastic frictionless gas over 2000 t* at the default dt.
pub const ENERGY_TOL: f64 = 1e-3;
/// Steady p* at the default dt against the 1/200 run: within this many combined standard errors.
pub const NOISE_FACTOR: f64 = 3.0;

/// Where the suite runs the measurements.
pub struct Where<'a> {
    pub repo: &'a Path,
    pub cache: &'a Path,
    /// The report directory being built (figures are written into it).
    pub report_dir: &'a Path,
    /// Run LAMMPS (installed and not `--no-peers`).
    pub lammps: bool,
}

/// An ERROR row: a measurement that could not be made.
fn error_row(check: &str, quantity: &str, detail: String) -> VerdictRow {
    row(check, "work-precision", quantity, Status::Error, detail)
}

/// PASS when `value <= limit` (a NaN on either side fails), with the value and the bound shown.
fn bound_row(
    check: &str,
    quantity: &str,
    value: f64,
    limit: f64,
    expected: String,
    detail: String,
) -> VerdictRow {
    let status = if value <= limit {
        Status::Pass
    } else {
        Status::Fail
    };
    let mut r = row(check, "work-precision", quantity, status, detail);
    r.value = value;
    r.expected = expected;
    r
}

/// Measure and build the section. Errors of a measurement become ERROR verdicts, never a panic.
pub fn section(spec: &PerformanceSpec, at: &Where) -> Section {
    let mut sec = Section {
        title: "Performance: throughput against LAMMPS, work against precision, stress".into(),
        ..Default::default()
    };
    let scene_file = at.repo.join("decks/paper/packing_nu060_r1e-3.toml");
    let base = match Scene::load(&scene_file) {
        Ok(s) => s,
        Err(e) => {
            sec.verdicts
                .push(error_row("performance", "scene", e.to_string()));
            return sec;
        }
    };
    let cache = at.cache.join("bench-specimens");
    let work = at.cache.join("bench-work");
    let load0 = granshear_bench::load_average();
    sec.text.push(format!(
        "Scene {} (N scaled, nu = {}, mu = {}, Lees-Edwards shear at gamma_dot* = {}), shortened preparation, {} shear steps per measurement, best of {}; LAMMPS {}. Load average {load0:.2} at the start. Timings are wall-clock on this machine and are not verdicts.",
        base.name,
        base.preparation.nu,
        base.contact.mu,
        base.shear.rate,
        spec.steps,
        spec.repeat,
        if at.lammps { "live, same specimen and deck" } else { "not run (absent or --no-peers)" }
    ));
    let settings = throughput::Settings {
        base: &base,
        ns: &spec.n,
        threads: &spec.threads,
        procs: &spec.threads,
        steps: spec.steps,
        repeat: spec.repeat,
        lammps: at.lammps,
        lammps_lean: false,
        cache: &cache,
        work: &work,
    };
    eprintln!(
        "performance: throughput at N = {:?}, threads {:?}",
        spec.n, spec.threads
    );
    match throughput::measure(&settings) {
        Ok(rows) => {
            let md = throughput::to_markdown(&rows);
            if let Some(t) = Table::from_markdown(
                "Throughput (granshear bench --study throughput): ratio > 1 means granshear is faster; issue 6 targets >= 5 on one thread.",
                &md,
            ) {
                sec.tables.push(t);
            }
            let one = |code: &str| {
                rows.iter()
                    .find(|r| r.n == 2000 && r.workers == 1 && r.code == code)
                    .map(|r| r.steps_per_s())
            };
            if let (Some(g), Some(l)) = (one("granshear"), one("lammps")) {
                sec.text.push(format!(
                    "N = 2000, one thread: granshear {g:.0} steps/s ({:.2e} particle-steps/s), LAMMPS {l:.0} steps/s: ratio {:.2}.",
                    g * 2000.0,
                    g / l
                ));
            }
        }
        Err(e) => sec
            .verdicts
            .push(error_row("throughput", "steps/s", format!("{e:#}"))),
    }
    if spec.precision_n > 0 {
        eprintln!(
            "performance: work-precision study at N = {}",
            spec.precision_n
        );
        match precision::measure(&base, spec.precision_n, at.lammps, &cache, &work) {
            Ok(points) => precision_part(&mut sec, &base, &points, at.report_dir),
            Err(e) => sec
                .verdicts
                .push(error_row("work-precision", "study", format!("{e:#}"))),
        }
    }
    let stress = at.repo.join("reference/perf/STRESS.md");
    match std::fs::read_to_string(&stress) {
        Ok(md) => match Table::from_markdown(
            "Stability under stress (stored outcomes, reference/perf/STRESS.md, from `cargo test -p granshear-engine --release --test stress` and its ignored long runs; not re-run by this suite).",
            &md,
        ) {
            Some(t) => sec.tables.push(t),
            None => sec.text.push(format!("{} has no outcome table.", stress.display())),
        },
        Err(e) => sec.text.push(format!("stress outcomes: {}: {e}", stress.display())),
    }
    sec
}

fn precision_part(sec: &mut Section, base: &Scene, points: &[precision::Point], dir: &Path) {
    let dt0 = base.integration.dt_over_tc;
    let at = |test: &str, code: &str| {
        points
            .iter()
            .find(|p| p.test == test && p.code == code && (p.dt_over_tc - dt0).abs() < 1e-12)
    };
    for code in ["granshear", "lammps"] {
        if let Some(p) = at("restitution", code) {
            sec.verdicts.push(bound_row(
                &format!("two-sphere restitution ({code})"),
                "|e/e_analytic - 1|",
                p.error,
                RESTITUTION_TOL,
                format!("<= {RESTITUTION_TOL} at dt/t_c = {dt0}"),
                format!("e = {:.6} against {:.6}", p.value, p.reference),
            ));
        }
        if let Some(p) = at("steady_p", code) {
            // `noise` of a steady_p point is already relative (s.e.m. / reference); both runs
            // carry it, so the difference has sqrt(2) times that error.
            let rel_noise = std::f64::consts::SQRT_2 * p.noise;
            sec.verdicts.push(bound_row(
                &format!("steady p* against dt/t_c = 1/200 ({code})"),
                "|p*/p*_ref - 1|",
                p.error,
                NOISE_FACTOR * rel_noise,
                format!(
                    "<= {NOISE_FACTOR} combined standard errors ({:.2e})",
                    NOISE_FACTOR * rel_noise
                ),
                format!(
                    "p* = {:.5e} against {:.5e} at dt/t_c = {dt0}",
                    p.value, p.reference
                ),
            ));
        }
    }
    if let Some(p) = at("elastic_gas", "granshear") {
        sec.verdicts.push(bound_row(
            "elastic frictionless gas energy (granshear)",
            "max |dE/E| over 2000 t*",
            p.error,
            ENERGY_TOL,
            format!("<= {ENERGY_TOL} at dt/t_c = {dt0}"),
            String::new(),
        ));
    }
    if let Some(t) = Table::from_markdown(
        "Work against precision (granshear bench --study precision): CPU seconds and error per dt/t_c and skin, both codes.",
        &precision::to_markdown(points),
    ) {
        sec.tables.push(t);
    }
    match precision::write_plots(points, dir) {
        Ok(()) => {
            sec.figures.push(Figure {
                file: "work_precision.svg".into(),
                caption: "Work-precision: CPU time against error for dt/t_c from 1/10 to 1/200, granshear and LAMMPS (steady p* against each code's 1/200 run; granshear's elastic-gas energy error).".into(),
            });
            sec.figures.push(Figure {
                file: "restitution_vs_dt.svg".into(),
                caption: "Two-sphere restitution error against dt/t_c, both codes.".into(),
            });
        }
        Err(e) => sec
            .text
            .push(format!("work-precision plots not written: {e:#}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(
        test: &'static str,
        code: &'static str,
        dt: f64,
        error: f64,
        noise: f64,
    ) -> precision::Point {
        precision::Point {
            test,
            code,
            dt_over_tc: dt,
            skin: 0.2,
            seconds: 1.0,
            value: 1.0 + error,
            reference: 1.0,
            error,
            noise,
        }
    }

    /// The accuracy verdicts at the default dt/t_c can fail: each tolerance is crossed once.
    #[test]
    fn precision_verdicts_pass_and_fail() {
        let dir = tempfile::tempdir().unwrap();
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let base = Scene::load(&repo.join("decks/paper/packing_nu060_r1e-3.toml")).unwrap();
        let dt = base.integration.dt_over_tc;
        let verdicts = |pts: Vec<precision::Point>| {
            let mut sec = Section::default();
            precision_part(&mut sec, &base, &pts, dir.path());
            sec.verdicts.iter().map(|v| v.status).collect::<Vec<_>>()
        };
        let good = vec![
            point("restitution", "granshear", dt, 0.004, f64::NAN),
            point("steady_p", "granshear", dt, 0.03, 0.02),
            point("elastic_gas", "granshear", dt, 5e-4, f64::NAN),
            point("restitution", "granshear", 0.1, 0.05, f64::NAN),
        ];
        assert_eq!(verdicts(good), vec![Status::Pass; 3]);
        let bad = vec![
            point("restitution", "granshear", dt, 0.006, f64::NAN),
            // 3 sqrt(2) x 2 % = 8.5 %: a 9 % gap fails
            point("steady_p", "granshear", dt, 0.09, 0.02),
            point("elastic_gas", "granshear", dt, 2e-3, f64::NAN),
        ];
        assert_eq!(verdicts(bad), vec![Status::Fail; 3]);
    }
}
