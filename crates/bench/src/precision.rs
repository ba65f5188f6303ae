//! Work against precision: run time and error against dt/t_c (1/10 .. 1/200) and the Verlet skin,
//! for granshear and LAMMPS. Errors (all dimensionless, relative):
//! * two-sphere head-on restitution against the analytic e_n of the scene (both codes, via
//!   `granshear_peers::collision`);
//! * energy error of an elastic frictionless gas (e = 1, mu = 0, nu = 0.3, N = 500) over a fixed
//!   time of 2000 t*: max |E(t)/E(0) - 1| (granshear only: LAMMPS granular pair styles do not
//!   tally the contact energy, so its total energy is not available from the log);
//! * steady p* and Z of the sheared nu = 0.60, mu = 0.3 packing (N from `--n`, rate 1e-2,
//!   strain 2, means over strain 0.5 .. 2) against the finest dt of the same code, and against
//!   granshear's finest dt; the noise floor is the standard error of the mean from window means.
//!
//! Cost: CPU seconds (granshear: the calling thread's CPU time around the run; LAMMPS: the
//! shear runs' `Loop time` x `% CPU use`), because the machine is shared and wall time mostly
//! measures the other processes. The restitution runs are too short to time (cost not shown).

use crate::common::{
    lammps_cpu_seconds, load_average, quick_preparation, specimen, thread_cpu_seconds, write_text,
};
use anyhow::{Context, Result};
use granshear_peers::Code;
use granshear_scene::Scene;
use granshear_series::Sample;
use std::fmt::Write as _;
use std::path::Path;

/// dt / t_c values of the study.
pub const DTS: [f64; 6] = [0.1, 0.05, 0.02, 0.01, 0.007, 0.005];
/// Skins (in d) of the study.
pub const SKINS: [f64; 5] = [0.05, 0.1, 0.2, 0.3, 0.5];

/// One row of the table.
#[derive(Debug, Clone)]
pub struct Point {
    pub test: &'static str,
    pub code: &'static str,
    pub dt_over_tc: f64,
    pub skin: f64,
    /// CPU seconds of the run (granshear: the calling thread; LAMMPS: loop time x % CPU use);
    /// the machine is shared, so CPU time is the cost measure, wall time is noise-dominated.
    pub seconds: f64,
    pub value: f64,
    pub reference: f64,
    /// |value / reference - 1| (or |value - reference| for Z, in contacts per particle).
    pub error: f64,
    /// Standard error of the mean of `value` (steady shear), NaN otherwise: relative to
    /// `reference` for the p* tests (like `error`), absolute (contacts per particle) for Z.
    pub noise: f64,
}

fn steady(samples: &[Sample], from: f64, f: impl Fn(&Sample) -> f64) -> (f64, f64) {
    let v: Vec<&Sample> = samples.iter().filter(|s| s.strain >= from).collect();
    let m = v.iter().map(|s| f(s)).sum::<f64>() / v.len() as f64;
    // standard error from 10 blocks
    let nb = 10.min(v.len());
    let bl = v.len() / nb;
    let means: Vec<f64> = (0..nb)
        .map(|b| v[b * bl..(b + 1) * bl].iter().map(|s| f(s)).sum::<f64>() / bl as f64)
        .collect();
    let var = means.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (nb as f64 - 1.0);
    (m, (var / nb as f64).sqrt())
}

/// (code, dt/t_c, skin, CPU s, (mean p*, s.e.m.), (mean Z, s.e.m.)) of one steady-shear run.
type ShearRun = (&'static str, f64, f64, f64, (f64, f64), (f64, f64));

fn shear_scene(base: &Scene, n: usize, dt_over_tc: f64, skin: f64, strain: f64) -> Scene {
    let mut s = base.clone();
    s.name = format!("wp_n{n}_dt{dt_over_tc}_skin{skin}");
    s.particles.count = n;
    quick_preparation(&mut s);
    s.integration.dt_over_tc = dt_over_tc;
    s.integration.skin = skin;
    s.shear.rate = 1e-2;
    s.shear.strain = strain;
    s.shear.window = 0.05;
    s.shear.sample_interval = Some(0.005);
    s
}

/// Run the whole study; rows printed as they come.
pub fn measure(
    base: &Scene,
    n: usize,
    lammps: bool,
    cache: &Path,
    work: &Path,
) -> Result<Vec<Point>> {
    let mut out = Vec::new();
    let push = |out: &mut Vec<Point>, p: Point| {
        eprintln!(
            "  {:<12} {:<9} dt/tc {:<6} skin {:<4} {:>8.3} s value {:.6e} ref {:.6e} error {:.3e} (noise {:.1e}, load {:.1})",
            p.test, p.code, p.dt_over_tc, p.skin, p.seconds, p.value, p.reference, p.error, p.noise, load_average()
        );
        out.push(p);
    };
    // (1) two-sphere restitution
    for &dt in &DTS {
        let mut s = base.clone();
        s.integration.dt_over_tc = dt;
        s.contact.mu = 0.0;
        let e = s.contact.en;
        let c0 = thread_cpu_seconds();
        let g = granshear_collision(&s)?;
        let tg = thread_cpu_seconds() - c0;
        push(
            &mut out,
            Point {
                test: "restitution",
                code: "granshear",
                dt_over_tc: dt,
                skin: s.integration.skin,
                seconds: tg,
                value: g.e,
                reference: e,
                error: (g.e / e - 1.0).abs(),
                noise: f64::NAN,
            },
        );
        if lammps {
            let dir = work.join(format!("collision-dt{dt}"));
            let l = granshear_peers::collision::run(&s, Code::Lammps, &dir)?;
            // the collision deck has no shear marker: whole-run wall time of the process
            let tl = f64::NAN;
            let _ = dir;
            push(
                &mut out,
                Point {
                    test: "restitution",
                    code: "lammps",
                    dt_over_tc: dt,
                    skin: s.integration.skin,
                    seconds: tl,
                    value: l.e,
                    reference: e,
                    error: (l.e / e - 1.0).abs(),
                    noise: f64::NAN,
                },
            );
        }
    }
    // (2) elastic gas energy, granshear
    for &dt in &DTS {
        let mut s = base.clone();
        s.particles.count = 500;
        s.contact.en = 1.0;
        s.contact.et = Some(1.0);
        s.contact.mu = 0.0;
        s.preparation.mu0 = 0.0;
        s.preparation.nu0 = 0.3;
        s.preparation.nu = 0.3;
        s.preparation.gas_temperature = 1e-3;
        s.integration.dt_over_tc = dt;
        s.validate("elastic gas").context("elastic gas scene")?;
        let gas = granshear_engine::random_gas(&s)?;
        let mut sim = granshear_engine::prepare::sim_from_specimen(&s, &gas, 0.0, 1)?;
        let energy = |sim: &granshear_engine::sim::Sim| {
            sim.kinetic_energy() + sim.elastic_energy_and_max_overlap().0
        };
        let e0 = energy(&sim);
        let steps = (2000.0 / (s.derived().dt / s.scales().time)).ceil() as u64;
        let mut worst = 0.0f64;
        let c0 = thread_cpu_seconds();
        for k in 1..=steps {
            sim.step(false);
            if k % 20 == 0 {
                worst = worst.max((energy(&sim) / e0 - 1.0).abs());
            }
        }
        let t = thread_cpu_seconds() - c0;
        push(
            &mut out,
            Point {
                test: "elastic_gas",
                code: "granshear",
                dt_over_tc: dt,
                skin: s.integration.skin,
                seconds: t,
                value: worst,
                reference: 0.0,
                error: worst,
                noise: f64::NAN,
            },
        );
    }
    // (3) steady shear against the finest dt, and (4) the skin
    let strain = 2.0;
    let from = 0.5;
    let mut runs: Vec<ShearRun> = Vec::new();
    let (sp, _) = specimen(&shear_scene(base, n, 0.02, 0.2, strain), cache)?;
    let configs: Vec<(f64, f64)> = DTS
        .iter()
        .map(|&d| (d, 0.2))
        .chain(SKINS.iter().filter(|&&k| k != 0.2).map(|&k| (0.02, k)))
        .collect();
    for &(dt, skin) in &configs {
        let sc = shear_scene(base, n, dt, skin, strain);
        let c0 = thread_cpu_seconds();
        let (samples, _) = granshear_engine::shear(&sc, &sp, 1, false)?;
        let cpu = thread_cpu_seconds() - c0;
        runs.push((
            "granshear",
            dt,
            skin,
            cpu,
            steady(&samples, from, |s| s.p),
            steady(&samples, from, |s| s.z),
        ));
        eprintln!(
            "  shear granshear dt/tc {dt} skin {skin}: {cpu:.2} CPU s, p* {:.5e}",
            runs.last().unwrap().4 .0
        );
        if lammps {
            let dir = work.join(format!("wp-lammps-dt{dt}-skin{skin}"));
            let deck = granshear_peers::generate(
                &sc,
                Code::Lammps,
                granshear_peers::Start::Specimen(&sp),
            )?;
            granshear_peers::run::run_deck(
                &sc,
                Code::Lammps,
                &deck,
                "work-precision",
                &dir,
                false,
                None,
            )?;
            let ls = granshear_series::read_series(&dir.join("series.csv"))?;
            let log = std::fs::read_to_string(dir.join("log.lammps")).unwrap_or_default();
            let cpu = lammps_cpu_seconds(&log).unwrap_or(f64::NAN);
            runs.push((
                "lammps",
                dt,
                skin,
                cpu,
                steady(&ls, from, |s| s.p),
                steady(&ls, from, |s| s.z),
            ));
            eprintln!(
                "  shear lammps    dt/tc {dt} skin {skin}: {cpu:.2} CPU s, p* {:.5e}",
                runs.last().unwrap().4 .0
            );
        }
    }
    let fine = DTS[DTS.len() - 1];
    let reference = |code: &str| {
        runs.iter()
            .find(|r| r.0 == code && r.1 == fine && r.2 == 0.2)
            .map(|r| (r.4 .0, r.5 .0))
    };
    let gref = reference("granshear").expect("granshear reference run");
    for r in &runs {
        let own = reference(r.0).unwrap_or(gref);
        let test_p = if r.2 == 0.2 { "steady_p" } else { "skin_p" };
        let test_z = if r.2 == 0.2 { "steady_z" } else { "skin_z" };
        push(
            &mut out,
            Point {
                test: test_p,
                code: r.0,
                dt_over_tc: r.1,
                skin: r.2,
                seconds: r.3,
                value: r.4 .0,
                reference: own.0,
                error: (r.4 .0 / own.0 - 1.0).abs(),
                noise: r.4 .1 / own.0,
            },
        );
        push(
            &mut out,
            Point {
                test: test_z,
                code: r.0,
                dt_over_tc: r.1,
                skin: r.2,
                seconds: r.3,
                value: r.5 .0,
                reference: own.1,
                error: (r.5 .0 - own.1).abs(),
                noise: r.5 .1,
            },
        );
        if r.0 == "lammps" && r.2 == 0.2 {
            push(
                &mut out,
                Point {
                    test: "steady_p_vs_gs",
                    code: r.0,
                    dt_over_tc: r.1,
                    skin: r.2,
                    seconds: r.3,
                    value: r.4 .0,
                    reference: gref.0,
                    error: (r.4 .0 / gref.0 - 1.0).abs(),
                    noise: r.4 .1 / gref.0,
                },
            );
        }
    }
    Ok(out)
}

pub fn to_csv(points: &[Point]) -> String {
    let mut s = String::from("test,code,dt_over_tc,skin,cpu_seconds,value,reference,error,noise\n");
    for p in points {
        let _ = writeln!(
            s,
            "{},{},{},{},{:.6},{:.8e},{:.8e},{:.4e},{:.3e}",
            p.test, p.code, p.dt_over_tc, p.skin, p.seconds, p.value, p.reference, p.error, p.noise
        );
    }
    s
}

pub fn to_markdown(points: &[Point]) -> String {
    let mut s = String::from("| test | code | dt/t_c | skin (d) | CPU s | value | reference | error | noise (s.e.m.) |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for p in points {
        let noise = if p.noise.is_finite() {
            format!("{:.1e}", p.noise)
        } else {
            "-".into()
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} | {:.5e} | {:.5e} | {:.2e} | {} |",
            p.test, p.code, p.dt_over_tc, p.skin, p.seconds, p.value, p.reference, p.error, noise
        );
    }
    s
}

/// The work-precision figures (SVG, with `granshear_report`'s XY plot): steady p* error against
/// shear wall time for both codes plus the elastic-gas energy error of granshear; and the
/// restitution error against dt/t_c for both codes.
pub fn write_plots(points: &[Point], dir: &Path) -> Result<()> {
    use granshear_report::figures::{work_precision_figure, WorkPoint};
    let wp: Vec<WorkPoint> = points
        .iter()
        .filter(|p| {
            (p.test == "steady_p" || p.test == "elastic_gas") && p.error > 0.0 && p.seconds > 0.0
        })
        .map(|p| WorkPoint {
            label: format!(
                "{} {}",
                p.code,
                if p.test == "steady_p" {
                    "steady p* (vs own dt/tc=1/200)"
                } else {
                    "elastic gas |dE/E|"
                }
            ),
            runtime: p.seconds,
            error: p.error,
        })
        .collect();
    let mut plot = work_precision_figure(
        "Work-precision: dt/t_c from 1/10 to 1/200 (N as in the table)",
        &wp,
        "relative error (Z: absolute)",
    );
    plot.y_label = "CPU time (s)".into();
    plot.write_svg(&dir.join("work_precision.svg"))?;
    use granshear_report::plot::{Curve, Style, XyPlot};
    let mut rp = XyPlot::new(
        "Two-sphere restitution error against dt/t_c",
        "dt / t_c",
        "|e / e_analytic - 1|",
    )
    .log_x(true)
    .log_y(true);
    for (i, code) in ["granshear", "lammps"].iter().enumerate() {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.test == "restitution" && p.code == *code && p.error > 0.0)
            .map(|p| (p.dt_over_tc, p.error))
            .collect();
        if !pts.is_empty() {
            rp = rp.curve(Curve::new(*code, pts, Style::LinePoints, i));
        }
    }
    rp.write_svg(&dir.join("restitution_vs_dt.svg"))?;
    Ok(())
}

/// Write CSV, Markdown and the plots into `dir`.
pub fn write_all(points: &[Point], dir: &Path) -> Result<()> {
    write_text(&dir.join("work_precision.csv"), &to_csv(points))?;
    write_text(&dir.join("work_precision.md"), &to_markdown(points))?;
    write_plots(points, dir)
}

/// The two-sphere collision of `granshear_peers::collision` run in the granshear engine, measured
/// the same way as the peers' runs of it.
pub fn granshear_collision(scene: &Scene) -> Result<granshear_peers::collision::Collision> {
    use granshear_peers::{collision, PeerError};
    let sp = collision::specimen(scene);
    let mut sim = granshear_engine::prepare::sim_from_specimen(scene, &sp, scene.contact.mu, 1)?;
    Ok(collision::measure_in_process(scene, |k| {
        if k > 0 {
            sim.step(false);
        }
        let (p, v) = (&sim.st.pos, &sim.st.vel);
        Ok::<_, PeerError>(([p[0][0], p[1][0]], [v[0][0], v[1][0]]))
    })?)
}
