//! Whether a sweep's runs reached a steady state, per code, rate and nu: how many runs MSER-5
//! finds no steady state in (as `critical_point` applies it: MSER-5 of Z and of p*, the larger
//! truncation; none when it lies at half the series), the seed sd of the steady Z per cell, and
//! how Z still drifts at the end of the run: the mean Z over the last quarter of the strain
//! minus the mean over the quarter before (mean over the cell's seeds, and its range).
//!
//! ```sh
//! cargo run --release -p granshear-compare --example steady_drift -- cache/runs critical_sweep_
//! ```
//!
//! Reads every run directory under RUNS-ROOT whose name starts with PREFIX, grouped by run.json
//! `code`.

use granshear_compare::{critical_point, runs_by_code, CriticalReference};
use granshear_series::Run;
use std::collections::BTreeMap;
use std::path::Path;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// Mean Z over the last quarter of the run's strain minus the mean over the quarter before.
fn drift(r: &Run) -> f64 {
    let total = r.samples.last().map_or(0.0, |s| s.strain);
    let q = |lo: f64, hi: f64| {
        let v: Vec<f64> = r
            .samples
            .iter()
            .filter(|s| s.strain >= lo * total && (s.strain < hi * total || hi >= 1.0))
            .map(|s| s.z)
            .collect();
        mean(&v)
    };
    q(0.75, 1.0) - q(0.5, 0.75)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [root, prefix] = args.as_slice() else {
        anyhow::bail!("usage: steady_drift RUNS-ROOT PREFIX (e.g. cache/runs critical_sweep_)");
    };
    let by_code = runs_by_code(Path::new(root), prefix)?;
    for (code, runs) in &by_code {
        let res = critical_point(runs, &CriticalReference::default())?;
        let drifts: BTreeMap<String, f64> = runs
            .iter()
            .map(|r| (r.dir.display().to_string(), drift(r)))
            .collect();
        let none = res.runs.iter().filter(|x| !x.steady_detected).count();
        println!(
            "== {code}: {} runs, {none} without an MSER-5 steady state",
            res.runs.len()
        );
        let mut rates: Vec<f64> = res.runs.iter().map(|x| x.rate).collect();
        rates.sort_by(f64::total_cmp);
        rates.dedup();
        for rate in rates {
            let at: Vec<_> = res.runs.iter().filter(|x| x.rate == rate).collect();
            let strain = runs
                .iter()
                .find(|r| r.meta.as_ref().unwrap().scene["shear"]["rate"].as_f64() == Some(rate))
                .and_then(|r| r.samples.last())
                .map_or(f64::NAN, |s| s.strain);
            println!(
                " rate {rate}, strain {strain:.2}: {} of {} runs without a steady state",
                at.iter().filter(|x| !x.steady_detected).count(),
                at.len()
            );
            println!("   nu      seeds no-ss  steady Z  seed sd   drift Z(Q4)-Z(Q3) mean [min, max]  steady from (median strain)");
            let mut nus: Vec<f64> = at.iter().map(|x| x.nu).collect();
            nus.sort_by(f64::total_cmp);
            nus.dedup();
            for nu in nus {
                let cell: Vec<_> = at.iter().filter(|x| x.nu == nu).collect();
                let z: Vec<f64> = cell.iter().map(|x| x.z).collect();
                let d: Vec<f64> = cell.iter().map(|x| drifts[&x.path]).collect();
                let mut from: Vec<f64> = cell.iter().map(|x| x.steady_from_strain).collect();
                from.sort_by(f64::total_cmp);
                println!(
                    "   {nu:.4} {:5} {:5}  {:8.3}  {:7.3}   {:+7.3} [{:+.3}, {:+.3}]              {:.3}",
                    cell.len(),
                    cell.iter().filter(|x| !x.steady_detected).count(),
                    mean(&z),
                    sd(&z),
                    mean(&d),
                    d.iter().copied().fold(f64::INFINITY, f64::min),
                    d.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    from[from.len() / 2]
                );
            }
        }
    }
    Ok(())
}
