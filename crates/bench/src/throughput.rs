//! Throughput: granshear against LAMMPS on the same prepared specimen and the same deck, in one
//! invocation. For each N the base scene (nu = 0.60, mu = 0.3, Lees-Edwards shear at
//! gamma_dot* = 1e-3) is prepared once (cached), then sheared for K steps by granshear at each
//! thread count and by LAMMPS (`peers` deck from the same specimen) at each process count (MPI:
//! the Debian LAMMPS has no OPENMP package). Both sample the observables at the same steps.
//! Reported: shear-stage wall time (granshear: the step loop; LAMMPS: `Loop time`), steps/s,
//! particle-steps/s, and the ratios granshear/LAMMPS(1 process) and granshear/LAMMPS(same count).
//! The best of `repeat` runs is kept, the repeats being separate passes over the whole table
//! (host load here comes in bursts of seconds; the load average is recorded). Each pass also
//! gives a paired ratio, granshear's run against the LAMMPS 1-process run of the same N that
//! follows it within seconds: their median and range are reported beside the best-of ratio
//! (two best-of figures can come from different states of the host), and the same pairing of
//! steps per CPU second (the time a run waits for a core on a loaded host drops out).
//! With [`Settings::lammps_lean`], LAMMPS also runs a lean deck (the same deck with only Z,
//! pressure and kinetic energy sampled, [`crate::common::lean_lammps_input`]) right after the
//! full one, and granshear's ratio against it (best-of and paired) is reported beside: the
//! figure a LAMMPS user who samples only those would measure.

use crate::common::{
    load_average, process_cpu_seconds, run_lammps, set_steps, specimen, thread_cpu_seconds,
    LammpsDeck,
};
use anyhow::{Context, Result};
use granshear_scene::Scene;
use std::fmt::Write as _;
use std::path::Path;

/// One measured configuration.
#[derive(Debug, Clone)]
pub struct Row {
    pub n: usize,
    /// `granshear`, `lammps` (the full-observation deck) or `lammps-lean`.
    pub code: &'static str,
    /// Threads (granshear) or MPI processes (LAMMPS).
    pub workers: usize,
    pub steps: u64,
    pub seconds: f64,
    /// CPU seconds of the run, all workers (granshear: the calling thread for 1 thread, the
    /// process otherwise, including the few-ms setup; LAMMPS: loop time x % CPU use x procs).
    pub cpu_s: f64,
    pub load: f64,
    /// Coordination number at the end of the run (granshear rows), NaN otherwise.
    pub z_end: f64,
    /// granshear rows: per pass, its steps/s over LAMMPS's 1-process steps/s in the same pass
    /// (empty for LAMMPS rows and without LAMMPS).
    pub pass_ratios: Vec<f64>,
    /// The same against the lean LAMMPS deck's 1-process run of the pass.
    pub pass_ratios_lean: Vec<f64>,
    /// The per-pass ratios of steps per CPU second (granshear's CPU seconds against LAMMPS's,
    /// [`Row::cpu_s`]), full and lean deck: on a loaded host the time a run waits for a core
    /// drops out of them.
    pub pass_cpu_ratios: Vec<f64>,
    pub pass_cpu_ratios_lean: Vec<f64>,
}

impl Row {
    pub fn steps_per_s(&self) -> f64 {
        self.steps as f64 / self.seconds
    }
    pub fn particle_steps_per_s(&self) -> f64 {
        self.steps_per_s() * self.n as f64
    }
    /// Steps per CPU second (all workers together): what the code does per core-second,
    /// independent of how much of the machine other processes took.
    pub fn steps_per_cpu_s(&self) -> f64 {
        self.steps as f64 / self.cpu_s
    }
    /// Median, smallest and largest of [`Row::pass_ratios`] (None without any).
    pub fn pass_ratio_summary(&self) -> Option<(f64, f64, f64)> {
        median_range(&self.pass_ratios)
    }
    /// Median, smallest and largest of [`Row::pass_ratios_lean`] (None without any).
    pub fn pass_ratio_lean_summary(&self) -> Option<(f64, f64, f64)> {
        median_range(&self.pass_ratios_lean)
    }
    /// Median, smallest and largest of [`Row::pass_cpu_ratios`] (None without any).
    pub fn pass_cpu_ratio_summary(&self) -> Option<(f64, f64, f64)> {
        median_range(&self.pass_cpu_ratios)
    }
    /// Median, smallest and largest of [`Row::pass_cpu_ratios_lean`] (None without any).
    pub fn pass_cpu_ratio_lean_summary(&self) -> Option<(f64, f64, f64)> {
        median_range(&self.pass_cpu_ratios_lean)
    }
}

fn median_range(x: &[f64]) -> Option<(f64, f64, f64)> {
    let mut v = x.to_vec();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len();
    let median = if m % 2 == 1 {
        v[m / 2]
    } else {
        0.5 * (v[m / 2 - 1] + v[m / 2])
    };
    Some((median, v[0], v[m - 1]))
}

/// Settings of a throughput run.
pub struct Settings<'a> {
    pub base: &'a Scene,
    pub ns: &'a [usize],
    pub threads: &'a [usize],
    /// LAMMPS MPI process counts.
    pub procs: &'a [usize],
    pub steps: u64,
    pub repeat: usize,
    pub lammps: bool,
    /// With `lammps`: also run the lean LAMMPS deck at each process count, after the full one.
    pub lammps_lean: bool,
    pub cache: &'a Path,
    pub work: &'a Path,
}

/// Measure every configuration. The repeats are whole passes over the table (every N, thread
/// count and process count once per pass, granshear and LAMMPS alternating within each N), so
/// that a burst of load from the host, which lasts seconds here, cannot take all the repeats
/// of one configuration; the fastest of a configuration's repeats is kept. Every measurement
/// is printed as it comes.
pub fn measure(s: &Settings) -> Result<Vec<Row>> {
    // the scenes and specimens once (prepared, or from the cache)
    let mut scenes = Vec::new();
    for &n in s.ns {
        let mut scene = s.base.clone();
        scene.name = format!("bench_n{n}");
        scene.particles.count = n;
        crate::common::quick_preparation(&mut scene);
        set_steps(&mut scene, s.steps);
        scene
            .validate("bench scene")
            .with_context(|| format!("bench scene for N = {n}"))?;
        let (sp, _) = specimen(&scene, s.cache)?;
        scenes.push((n, scene, sp));
    }
    let mut rows: Vec<Row> = Vec::new();
    let mut keep = |r: Row| {
        print_row(&r);
        match rows
            .iter_mut()
            .find(|b| (b.n, b.code, b.workers) == (r.n, r.code, r.workers))
        {
            Some(b) if r.seconds < b.seconds => *b = r,
            Some(_) => {}
            None => rows.push(r),
        }
    };
    // (N, threads, steps/s) of this pass's granshear runs, paired with LAMMPS 1 process below
    // and its steps per CPU second, paired likewise
    let mut paired: Vec<((usize, usize), f64)> = Vec::new();
    let mut paired_lean: Vec<((usize, usize), f64)> = Vec::new();
    let mut paired_cpu: Vec<((usize, usize), f64)> = Vec::new();
    let mut paired_cpu_lean: Vec<((usize, usize), f64)> = Vec::new();
    let repeat = s.repeat.max(1);
    for pass in 0..repeat {
        if repeat > 1 {
            eprintln!("pass {} of {repeat}", pass + 1);
        }
        for (n, scene, sp) in &scenes {
            let n = *n;
            let mut this_pass: Vec<(usize, f64, f64)> = Vec::new();
            for &t in s.threads {
                let load = load_average();
                let cpu = |t: usize| {
                    if t == 1 {
                        thread_cpu_seconds()
                    } else {
                        process_cpu_seconds()
                    }
                };
                let c0 = cpu(t);
                let (samples, meta) = granshear_engine::shear(scene, sp, t, false)
                    .with_context(|| format!("granshear shear, N = {n}, {t} threads"))?;
                let cpu_s = cpu(t) - c0;
                this_pass.push((
                    t,
                    meta.steps as f64 / meta.shear_wall_time_s,
                    meta.steps as f64 / cpu_s,
                ));
                keep(Row {
                    n,
                    code: "granshear",
                    workers: t,
                    steps: meta.steps,
                    seconds: meta.shear_wall_time_s,
                    cpu_s,
                    load,
                    z_end: samples.last().map(|x| x.z).unwrap_or(f64::NAN),
                    pass_ratios: Vec::new(),
                    pass_ratios_lean: Vec::new(),
                    pass_cpu_ratios: Vec::new(),
                    pass_cpu_ratios_lean: Vec::new(),
                });
            }
            if s.lammps {
                let kinds: &[LammpsDeck] = if s.lammps_lean {
                    &[LammpsDeck::Full, LammpsDeck::Lean]
                } else {
                    &[LammpsDeck::Full]
                };
                for &p in s.procs {
                    for &kind in kinds {
                        let load = load_average();
                        let (code, sub) = match kind {
                            LammpsDeck::Full => ("lammps", ""),
                            LammpsDeck::Lean => ("lammps-lean", "-lean"),
                        };
                        let dir = s.work.join(format!("lammps-n{n}-np{p}{sub}"));
                        let lt = run_lammps(scene, sp, p, &dir, kind)?;
                        if p == 1 {
                            let l1 = lt.steps as f64 / lt.loop_time_s;
                            let c1 = lt.steps as f64 / lt.cpu_s;
                            let (to, to_cpu) = match kind {
                                LammpsDeck::Full => (&mut paired, &mut paired_cpu),
                                LammpsDeck::Lean => (&mut paired_lean, &mut paired_cpu_lean),
                            };
                            for &(t, g, gc) in &this_pass {
                                to.push(((n, t), g / l1));
                                if (gc / c1).is_finite() {
                                    to_cpu.push(((n, t), gc / c1));
                                }
                            }
                        }
                        keep(Row {
                            n,
                            code,
                            workers: p,
                            steps: lt.steps,
                            seconds: lt.loop_time_s,
                            cpu_s: lt.cpu_s,
                            load,
                            z_end: f64::NAN,
                            pass_ratios: Vec::new(),
                            pass_ratios_lean: Vec::new(),
                            pass_cpu_ratios: Vec::new(),
                            pass_cpu_ratios_lean: Vec::new(),
                        });
                    }
                }
            }
        }
    }
    for r in rows.iter_mut().filter(|r| r.code == "granshear") {
        let of = |v: &[((usize, usize), f64)]| -> Vec<f64> {
            v.iter()
                .filter(|(key, _)| *key == (r.n, r.workers))
                .map(|&(_, x)| x)
                .collect()
        };
        r.pass_ratios = of(&paired);
        r.pass_ratios_lean = of(&paired_lean);
        r.pass_cpu_ratios = of(&paired_cpu);
        r.pass_cpu_ratios_lean = of(&paired_cpu_lean);
    }
    Ok(rows)
}

fn print_row(r: &Row) {
    eprintln!(
        "  N {:>6} {:<9} x{} {:>6} steps {:>8.3} s {:>9.0} steps/s {:>9.3e} particle-steps/s, CPU {:.3} s = {:.0} steps per CPU s (load {:.2})",
        r.n,
        r.code,
        r.workers,
        r.steps,
        r.seconds,
        r.steps_per_s(),
        r.particle_steps_per_s(),
        r.cpu_s,
        r.steps_per_cpu_s(),
        r.load
    );
}

fn lammps_rate(rows: &[Row], n: usize, p: usize) -> Option<f64> {
    code_rate(rows, "lammps", n, p)
}

fn code_rate(rows: &[Row], code: &str, n: usize, p: usize) -> Option<f64> {
    rows.iter()
        .find(|r| r.n == n && r.code == code && r.workers == p)
        .map(Row::steps_per_s)
}

/// granshear (row `r`) / the lean LAMMPS deck on 1 process, best-of steps/s.
fn lean_ratio(rows: &[Row], r: &Row) -> Option<f64> {
    if r.code != "granshear" {
        return None;
    }
    code_rate(rows, "lammps-lean", r.n, 1).map(|l| r.steps_per_s() / l)
}

/// CSV of the rows with the ratios (granshear rows only; empty for LAMMPS rows).
pub fn to_csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "n,code,workers,steps,seconds,steps_per_s,particle_steps_per_s,ratio_vs_lammps_1,ratio_vs_lammps_same,cpu_s,steps_per_cpu_s,cpu_ratio_same,load1,z_end,pass_ratio_median,pass_ratio_min,pass_ratio_max,ratio_vs_lammps_lean_1,pass_ratio_lean_median,pass_ratio_lean_min,pass_ratio_lean_max,pass_cpu_ratio_median,pass_cpu_ratio_min,pass_cpu_ratio_max,pass_cpu_ratio_lean_median,pass_cpu_ratio_lean_min,pass_cpu_ratio_lean_max\n",
    );
    let three = |x: Option<(f64, f64, f64)>| {
        x.map(|(m, lo, hi)| format!("{m:.3},{lo:.3},{hi:.3}"))
            .unwrap_or_else(|| ",,".into())
    };
    for r in rows {
        let (a, b) = ratios(rows, r);
        let _ = writeln!(
            s,
            "{},{},{},{},{:.6},{:.2},{:.6e},{},{},{:.4},{:.1},{},{:.2},{},{},{},{},{},{}",
            r.n,
            r.code,
            r.workers,
            r.steps,
            r.seconds,
            r.steps_per_s(),
            r.particle_steps_per_s(),
            a.map(|x| format!("{x:.3}")).unwrap_or_default(),
            b.map(|x| format!("{x:.3}")).unwrap_or_default(),
            r.cpu_s,
            r.steps_per_cpu_s(),
            cpu_ratio(rows, r)
                .map(|x| format!("{x:.3}"))
                .unwrap_or_default(),
            r.load,
            if r.z_end.is_finite() {
                format!("{:.3}", r.z_end)
            } else {
                String::new()
            },
            r.pass_ratio_summary()
                .map(|(m, lo, hi)| format!("{m:.3},{lo:.3},{hi:.3}"))
                .unwrap_or_else(|| ",,".into()),
            lean_ratio(rows, r)
                .map(|x| format!("{x:.3}"))
                .unwrap_or_default(),
            three(r.pass_ratio_lean_summary()),
            three(r.pass_cpu_ratio_summary()),
            three(r.pass_cpu_ratio_lean_summary()),
        );
    }
    s
}

/// granshear / LAMMPS in steps per CPU second at the same worker count.
fn cpu_ratio(rows: &[Row], r: &Row) -> Option<f64> {
    if r.code != "granshear" {
        return None;
    }
    rows.iter()
        .find(|x| x.n == r.n && x.code == "lammps" && x.workers == r.workers)
        .map(|l| r.steps_per_cpu_s() / l.steps_per_cpu_s())
}

fn ratios(rows: &[Row], r: &Row) -> (Option<f64>, Option<f64>) {
    if r.code != "granshear" {
        return (None, None);
    }
    let g = r.steps_per_s();
    (
        lammps_rate(rows, r.n, 1).map(|l| g / l),
        lammps_rate(rows, r.n, r.workers).map(|l| g / l),
    )
}

/// Markdown table: one line per (N, workers), granshear and LAMMPS side by side; with lean
/// LAMMPS rows, three more columns (the lean deck's 1-process steps/s and granshear's best-of
/// and paired ratios against it) after the full deck's paired ratio.
pub fn to_markdown(rows: &[Row]) -> String {
    let lean = rows.iter().any(|r| r.code == "lammps-lean");
    let (lh, ls) = if lean {
        (
            " LAMMPS lean deck steps/s (1 proc) | ratio vs lean 1 proc | paired per pass vs lean 1 proc: median (range) | paired steps per CPU s vs lean 1 proc: median (range) |",
            "---:|---:|---:|---:|",
        )
    } else {
        ("", "")
    };
    let mut s = format!(
        "| N | threads / procs | granshear steps/s | granshear particle-steps/s | LAMMPS steps/s | ratio vs LAMMPS same count | ratio vs LAMMPS 1 proc | paired per pass vs 1 proc: median (range) | paired steps per CPU s vs 1 proc: median (range) |{lh} granshear / LAMMPS steps per CPU s | load |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|{ls}---:|---:|\n",
    );
    let summary = |x: Option<(f64, f64, f64)>| {
        x.map(|(m, lo, hi)| format!("{m:.2} ({lo:.2}-{hi:.2})"))
            .unwrap_or("-".into())
    };
    for r in rows.iter().filter(|r| r.code == "granshear") {
        let l = lammps_rate(rows, r.n, r.workers);
        let (a, b) = ratios(rows, r);
        let f = |x: Option<f64>, p: usize| x.map(|v| format!("{v:.*}", p)).unwrap_or("-".into());
        let lean_cols = if lean {
            format!(
                " {} | {} | {} | {} |",
                f(code_rate(rows, "lammps-lean", r.n, 1), 0),
                f(lean_ratio(rows, r), 2),
                summary(r.pass_ratio_lean_summary()),
                summary(r.pass_cpu_ratio_lean_summary())
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.0} | {:.3e} | {} | {} | {} | {} | {} |{lean_cols} {} | {:.2} |",
            r.n,
            r.workers,
            r.steps_per_s(),
            r.particle_steps_per_s(),
            f(l, 0),
            f(b, 2),
            f(a, 2),
            summary(r.pass_ratio_summary()),
            summary(r.pass_cpu_ratio_summary()),
            f(cpu_ratio(rows, r), 2),
            r.load
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(code: &'static str, workers: usize, seconds: f64, pass_ratios: Vec<f64>) -> Row {
        Row {
            n: 2000,
            code,
            workers,
            steps: 1000,
            seconds,
            cpu_s: seconds,
            load: 0.5,
            z_end: f64::NAN,
            pass_ratios,
            pass_ratios_lean: Vec::new(),
            pass_cpu_ratios: Vec::new(),
            pass_cpu_ratios_lean: Vec::new(),
        }
    }

    /// The paired ratios' median and range, odd and even counts, and in both outputs.
    #[test]
    fn paired_pass_ratios_are_summarised() {
        let g = row("granshear", 1, 0.1, vec![5.5, 4.5, 6.0]);
        assert_eq!(g.pass_ratio_summary(), Some((5.5, 4.5, 6.0)));
        let even = row("granshear", 1, 0.1, vec![5.0, 4.0, 6.0, 4.5]);
        assert_eq!(even.pass_ratio_summary(), Some((4.75, 4.0, 6.0)));
        assert_eq!(row("lammps", 1, 0.5, Vec::new()).pass_ratio_summary(), None);
        let rows = vec![g, row("lammps", 1, 0.5, Vec::new())];
        let md = to_markdown(&rows);
        assert!(md.contains("| 5.00 | 5.50 (4.50-6.00) | - |"), "{md}");
        assert!(!md.contains("lean"), "{md}");
        let csv = to_csv(&rows);
        let line = csv.lines().nth(1).unwrap();
        assert!(
            line.starts_with("2000,granshear,1,") && line.ends_with(",5.500,4.500,6.000,,,,,,,,,,"),
            "{line}"
        );
        assert!(
            csv.lines().nth(2).unwrap().ends_with(",,,,,,,,,,,,,"),
            "{csv}"
        );
    }

    /// With lean LAMMPS rows, both ratios and both paired summaries are printed, each against
    /// its own deck.
    #[test]
    fn lean_deck_ratios_are_reported_beside_the_full_ones() {
        let mut g = row("granshear", 1, 0.1, vec![5.5, 4.5, 6.0]);
        g.pass_ratios_lean = vec![4.0, 3.5, 4.25];
        g.pass_cpu_ratios = vec![5.25];
        g.pass_cpu_ratios_lean = vec![3.0, 5.0];
        let rows = vec![
            g,
            row("lammps", 1, 0.5, Vec::new()),
            row("lammps-lean", 1, 0.4, Vec::new()),
        ];
        let md = to_markdown(&rows);
        assert!(
            md.contains("| 5.00 | 5.50 (4.50-6.00) | 5.25 (5.25-5.25) | 2500 | 4.00 | 4.00 (3.50-4.25) | 4.00 (3.00-5.00) | 5.00 |"),
            "{md}"
        );
        assert_eq!(
            md.lines().next().unwrap().split('|').count(),
            md.lines().nth(1).unwrap().split('|').count()
        );
        let line = to_csv(&rows).lines().nth(1).unwrap().to_string();
        assert!(
            line.ends_with(
                ",5.500,4.500,6.000,4.000,4.000,3.500,4.250,5.250,5.250,5.250,4.000,3.000,5.000"
            ),
            "{line}"
        );
    }
}
