//! What a decisive critical-point verdict costs: the 95 % interval half-width of Z_c (and nu_c)
//! against seeds per cell and the number of rates, with the CPU-hours of each design per code.
//!
//! ```sh
//! cargo run --release -p granshear-compare --example cost_table -- cache/runs critical_sweep_
//! ```
//!
//! Reads every run directory under RUNS-ROOT whose name starts with PREFIX (a sweep's runs, any
//! number of codes: grouped by run.json `code`). Per code it prints
//! * **measured**: `critical_point` on subsets of the real runs, the first k seeds of every cell
//!   (k = 2 .. all) and every subset of two or more rates;
//! * **model**: synthetic sweeps calibrated to that code's runs
//!   (`granshear_compare::critical_model::ModelTruth`: each rate's truth the piecewise-linear
//!   curve of its cell means; each cell's specimen sd its measured seed sd, floored at 0.02;
//!   AR(1) noise sd 0.02 within a run), on the same nu grid, at k = 3, 6, 12,
//!   24 seeds and the slowest + fastest rate or all rates: the median half-width over 40
//!   replicates;
//! * the CPU-hours of each design: the particle-steps of its runs (run.json particles x steps,
//!   per rate) over the shear throughput of `reference/perf/plan.toml` for that code (the
//!   granshear preparation of the specimens, shared by the codes, is not counted).

use granshear_compare::critical_model::ModelTruth;
use granshear_compare::{critical_point, runs_by_code, CriticalReference};
use granshear_series::Run;
use std::path::Path;

fn half(lo: f64, hi: f64) -> f64 {
    0.5 * (hi - lo)
}

fn rate_of(r: &Run) -> f64 {
    r.meta.as_ref().unwrap().scene["shear"]["rate"]
        .as_f64()
        .unwrap()
}

fn nu_of(r: &Run) -> f64 {
    r.meta.as_ref().unwrap().scene["preparation"]["nu"]
        .as_f64()
        .unwrap()
}

fn same(a: f64, b: f64) -> bool {
    ((a - b) / b).abs() < 1e-6
}

/// Median of the finite values (NaN when none).
fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [root, prefix] = args.as_slice() else {
        anyhow::bail!("usage: cost_table RUNS-ROOT PREFIX (e.g. cache/runs critical_sweep_)");
    };
    let by_code = runs_by_code(Path::new(root), prefix)?;
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let plan: toml::Value = toml::from_str(&std::fs::read_to_string(
        repo.join("reference/perf/plan.toml"),
    )?)?;
    let mut reference = CriticalReference::default();
    reference.bootstrap.reps = 399;
    println!("runs from {root}/{prefix}*; 95% intervals; CPU-hours at the reference/perf/plan.toml shear throughput");
    for (code, runs) in &by_code {
        let tput = plan["shear"][code.as_str()]
            .as_float()
            .ok_or_else(|| anyhow::anyhow!("reference/perf/plan.toml has no [shear] {code}"))?;
        let mut rates: Vec<f64> = Vec::new();
        let mut nus: Vec<f64> = Vec::new();
        let mut seeds: Vec<u64> = Vec::new();
        for r in runs {
            if !rates.iter().any(|&x| same(x, rate_of(r))) {
                rates.push(rate_of(r));
            }
            if !nus.iter().any(|&x| same(x, nu_of(r))) {
                nus.push(nu_of(r));
            }
            let s = r.meta.as_ref().unwrap().seed;
            if !seeds.contains(&s) {
                seeds.push(s);
            }
        }
        rates.sort_by(f64::total_cmp);
        nus.sort_by(f64::total_cmp);
        seeds.sort_unstable();
        // Particle-steps of one run per rate.
        let work: Vec<f64> = rates
            .iter()
            .map(|&q| {
                let w: Vec<f64> = runs
                    .iter()
                    .filter(|r| same(rate_of(r), q))
                    .map(|r| {
                        let m = r.meta.as_ref().unwrap();
                        m.particles as f64 * m.steps as f64
                    })
                    .collect();
                w.iter().sum::<f64>() / w.len() as f64
            })
            .collect();
        let cpu_h = |k: usize, rs: &[usize]| -> f64 {
            rs.iter().map(|&i| work[i]).sum::<f64>() * nus.len() as f64 * k as f64 / tput / 3600.0
        };
        println!(
            "\n== {code}: {} runs, rates {:?}, {} nu ({:.3} .. {:.3}), seeds {:?}; throughput {tput:.2e} particle-steps per CPU-s",
            runs.len(),
            rates,
            nus.len(),
            nus[0],
            nus[nus.len() - 1],
            seeds
        );
        let subsets: Vec<Vec<usize>> = (1u32..(1 << rates.len()))
            .map(|m| {
                (0..rates.len())
                    .filter(|i| m & (1 << i) != 0)
                    .collect::<Vec<_>>()
            })
            .filter(|v| v.len() >= 2)
            .collect();
        println!("measured (subsets of these runs):");
        println!(
            "{:>6} {:<28} {:>9} {:>22} {:>9} {:>20} {:>10}",
            "seeds", "rates", "nu_c", "95% CI", "hw Z_c", "Z_c [95% CI]", "CPU-h"
        );
        for k in 2..=seeds.len() {
            for rs in &subsets {
                let sub: Vec<Run> = runs
                    .iter()
                    .filter(|r| {
                        rs.iter().any(|&i| same(rate_of(r), rates[i]))
                            && seeds[..k].contains(&r.meta.as_ref().unwrap().seed)
                    })
                    .cloned()
                    .collect();
                match critical_point(&sub, &reference) {
                    Ok(c) => println!(
                        "{k:>6} {:<28} {:>9.4} [{:>9.4}, {:>9.4}] {:>9.3} {:>6.3} [{:.3}, {:.3}] {:>10.4}",
                        format!("{:?}", rs.iter().map(|&i| rates[i]).collect::<Vec<_>>()),
                        c.nu_c.estimate,
                        c.nu_c.ci_lo,
                        c.nu_c.ci_hi,
                        half(c.z_c.ci_lo, c.z_c.ci_hi),
                        c.z_c.estimate,
                        c.z_c.ci_lo,
                        c.z_c.ci_hi,
                        cpu_h(k, rs)
                    ),
                    Err(e) => println!("{k:>6} {rs:?}: {e}"),
                }
            }
        }
        // The model: cell means and seed sd per (rate, nu) (granshear_compare::critical_model).
        let full = critical_point(runs, &reference)?;
        let truth = ModelTruth::from_cells(&full.cells);
        let sd_list: Vec<String> = nus
            .iter()
            .map(|&nu| {
                let v: Vec<f64> = rates.iter().map(|&q| truth.sd(q, nu)).collect();
                format!(
                    "{nu:.3}: {:.2}",
                    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
                )
            })
            .collect();
        println!(
            "model: truth = the cell means of all {} runs, specimen sd per cell as measured (rms over rates per nu: {})",
            runs.len(),
            sd_list.join(", ")
        );
        println!(
            "{:>6} {:<28} {:>12} {:>12} {:>10}",
            "seeds", "rates", "hw nu_c", "hw Z_c", "CPU-h"
        );
        let ends = vec![0, rates.len() - 1];
        let all: Vec<usize> = (0..rates.len()).collect();
        let designs: Vec<&Vec<usize>> = if rates.len() > 2 {
            vec![&ends, &all]
        } else {
            vec![&all]
        };
        let mut model_ref = CriticalReference::default();
        model_ref.bootstrap.reps = 199;
        for k in [3usize, 6, 12, 24] {
            for rs in &designs {
                let (mut hn, mut hz) = (Vec::new(), Vec::new());
                for rep in 0..40u64 {
                    let design: Vec<f64> = rs.iter().map(|&i| rates[i]).collect();
                    let sweep = truth.runs(
                        &design,
                        &nus,
                        k as u64,
                        1000 * k as u64 + rep,
                        rep * 1_000_003,
                        runs[0].meta.as_ref().unwrap(),
                        "model",
                    );
                    model_ref.bootstrap.seed = rep;
                    if let Ok(c) = critical_point(&sweep, &model_ref) {
                        hn.push(half(c.nu_c.ci_lo, c.nu_c.ci_hi));
                        hz.push(half(c.z_c.ci_lo, c.z_c.ci_hi));
                    }
                }
                println!(
                    "{k:>6} {:<28} {:>12.4} {:>12.3} {:>10.4}",
                    format!("{:?}", rs.iter().map(|&i| rates[i]).collect::<Vec<_>>()),
                    median(hn),
                    median(hz),
                    cpu_h(k, rs)
                );
            }
        }
    }
    Ok(())
}
