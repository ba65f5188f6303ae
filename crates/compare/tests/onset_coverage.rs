//! Coverage of the comparator's solidification-onset interval (a study, `#[ignore]`d: about
//! 30 CPU-s): `cargo test --release -p granshear-compare --test onset_coverage -- --ignored
//! --nocapture`. Two sides of the same truth, Z relaxing from 3 to 5 with strain constant g0 (the
//! crossing of Z_c = 4.6 at 1.61 g0), each seed's specimen moving g0 by a sd of 30 % (onset sd
//! about 0.05 in strain, the default margin), its run adding AR(1) noise; the true difference of
//! the onsets is 0. The interval is the comparator's 90 % one (`onset.rs`: normal quantile, the
//! runs' crossing spreads and the seeds' spread). 2026-12-21, 400 replicates each: one seed per
//! side 0.220, 3 seeds 0.818, 10 seeds 0.868 unpaired; 1.000 with both sides on the same
//! specimens (the onset is not paired by seed, so the shared specimen spread stays in the
//! interval). The study measures; it asserts nothing about the design.
mod common;

use granshear_compare::stats::synth::{ar1, normal};
use granshear_compare::{compare_runs, CompareOptions, Tolerances};
use granshear_series::{Run, Sample};
use std::path::PathBuf;

fn run(seed: u64, g0: f64, noise: u64) -> Run {
    let n = 2000;
    let nz = ar1(n, 0.8, 0.0, 0.03, noise * 3 + 1);
    let np = ar1(n, 0.8, 0.0, 0.02, noise * 3 + 2);
    let samples = (0..n)
        .map(|i| {
            let g = i as f64 * 0.001;
            let z = 5.0 + (3.0 - 5.0) * (-g / g0).exp() + nz[i];
            let p = 1e-2 * (z - 4.0).max(0.05).powi(2) * (1.0 + np[i]);
            Sample {
                step: i as u64 * 100,
                t: g / 1e-4,
                strain: g,
                z,
                p,
                temp: 1e-6,
                sxz: 0.3 * p,
                ..Sample::default()
            }
        })
        .collect();
    let meta = common::meta("s", seed, serde_json::json!({}));
    Run {
        dir: PathBuf::from(format!("p/{seed}-{noise}")),
        samples,
        meta: Some(meta),
    }
}

#[test]
#[ignore]
fn onset_coverage_probe() {
    let tol = Tolerances::default();
    let mut rng = granshear_compare::stats::bootstrap::rng(5);
    for m in [1u64, 3, 10] {
        for paired in [false, true] {
            if m < 3 && paired {
                continue;
            }
            let reps = 400;
            let (mut cover, mut n) = (0, 0);
            for k in 0..reps {
                let mut a = Vec::new();
                let mut b = Vec::new();
                for s in 0..m {
                    let ga = 0.1 * (1.0 + 0.3 * normal(&mut rng)).max(0.3);
                    let gb = if paired {
                        ga
                    } else {
                        0.1 * (1.0 + 0.3 * normal(&mut rng)).max(0.3)
                    };
                    let (sa, sb) = if paired { (s, s) } else { (s, 100 + s) };
                    a.push(run(sa, ga, k * 100 + 2 * s));
                    b.push(run(sb, gb, k * 100 + 2 * s + 1));
                }
                let c = compare_runs(&a, &b, &tol, &CompareOptions::default()).unwrap();
                if let Some(e) = c.onset.equivalence {
                    n += 1;
                    cover += (e.ci_lo <= 0.0 && 0.0 <= e.ci_hi) as usize;
                }
            }
            eprintln!("onset 90% interval, {m} seeds per side, paired {paired}: covers the true difference 0 in {cover} of {n} ({:.3})", cover as f64 / n as f64);
        }
    }
}
