//! Coverage of the comparator's solidification-onset interval. The truth: two sides of one
//! scene, Z relaxing from 3 to 5 with strain constant g0 (the crossing of Z_c = 4.6 at 1.61 g0),
//! each seed's specimen moving g0 by a sd of 30 % (onset sd about 0.05 in strain, the default
//! margin), its run adding AR(1) noise; the true difference of the onsets is 0. The interval is
//! the comparator's 90 % one (`onset.rs`): each side the mean of its runs' crossings, the seed
//! the unit (the between-run spread with runs - 1 degrees of freedom when larger than the runs'
//! own uncertainties), Welch between independent sides, the per-seed differences when both sides
//! shear the same >= 3 specimens; one run per side is INCONCLUSIVE.
//!
//! `onset_coverage_probe` (`#[ignore]`d, about 35 CPU-s) is the exploratory study (stream 5):
//! `cargo test --release -p granshear-compare --test onset_coverage -- --ignored --nocapture`.
//! `onset_interval_covers` is the confirmatory check in CI on a fresh stream (11, noise seeds from
//! 10^6), its rule fixed before it was first run: 200 replicates for each of 3 and 10 independent
//! seeds per side and 3 shared specimens, coverage >= 0.85 each (a nominal 0.90 interval whose
//! coverage is 0.90 fails this with probability < 1 %), and one run per side gives no interval.
//! Before the seed became the unit here (normal quantile, specimens never paired) the probe
//! measured 0.220 (one seed per side), 0.818 (3), 0.868 (10) and 1.000 (3 shared specimens);
//! since (2026-12-21), 400 replicates each: no interval from one seed per side, 0.910 (2 seeds),
//! 0.905 (3), 0.882 (10), 0.983 (3 shared specimens), 0.990 (10 shared); the CI check printed
//! 0.890, 0.885 and 0.990.

use granshear_compare::stats::synth::{ar1, normal};
use granshear_compare::{compare_runs, CompareOptions, Tolerances};
use granshear_series::{Run, RunMeta, Sample, FORMAT_VERSION};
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
    let meta = RunMeta {
        format_version: FORMAT_VERSION,
        code: "s".into(),
        code_version: "s".into(),
        git_commit: "u".into(),
        scene_name: "s".into(),
        scene_hash: "h".into(),
        scene: serde_json::json!({}),
        driver: "lees-edwards".into(),
        seed,
        dt: 0.02,
        threads: 1,
        particles: 1000,
        steps: 0,
        wall_time_s: 0.0,
        shear_wall_time_s: 0.0,
        steps_per_s: 0.0,
        particle_steps_per_s: 0.0,
        complete: true,
        notes: vec![],
        build: None,
    };
    Run {
        dir: PathBuf::from(format!("p/{seed}-{noise}")),
        samples,
        meta: Some(meta),
    }
}

/// Coverage of the true difference 0 over `reps` replicates with `m` seeds per side (`paired`:
/// both sides shear the same specimens), the replicates' noise streams from `base`; returns
/// (covered, intervals, replicates).
fn coverage(
    rng: &mut rand_chacha::ChaCha8Rng,
    m: u64,
    paired: bool,
    reps: u64,
    base: u64,
) -> (usize, usize, u64) {
    let tol = Tolerances::default();
    let (mut cover, mut n) = (0, 0);
    for k in 0..reps {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for s in 0..m {
            let ga = 0.1 * (1.0 + 0.3 * normal(rng)).max(0.3);
            let gb = if paired {
                ga
            } else {
                0.1 * (1.0 + 0.3 * normal(rng)).max(0.3)
            };
            let (sa, sb) = if paired { (s, s) } else { (s, 100 + s) };
            a.push(run(sa, ga, base + k * 100 + 2 * s));
            b.push(run(sb, gb, base + k * 100 + 2 * s + 1));
        }
        let c = compare_runs(&a, &b, &tol, &CompareOptions::default()).unwrap();
        if let Some(e) = c.onset.equivalence {
            n += 1;
            cover += (e.ci_lo <= 0.0 && 0.0 <= e.ci_hi) as usize;
        }
    }
    (cover, n, reps)
}

#[test]
#[ignore]
fn onset_coverage_probe() {
    let mut rng = granshear_compare::stats::bootstrap::rng(5);
    for (m, paired) in [
        (1, false),
        (2, false),
        (3, false),
        (10, false),
        (3, true),
        (10, true),
    ] {
        let (cover, n, reps) = coverage(&mut rng, m, paired, 400, 0);
        eprintln!(
            "onset 90% interval, {m} seeds per side, paired {paired}: {n} of {reps} replicates give an interval, which covers the true difference 0 in {cover} ({:.3})",
            cover as f64 / n.max(1) as f64
        );
    }
}

#[test]
fn onset_interval_covers() {
    let mut rng = granshear_compare::stats::bootstrap::rng(11);
    let (_, n, _) = coverage(&mut rng, 1, false, 20, 1_000_000);
    assert_eq!(n, 0, "one run per side must give no onset interval");
    for (m, paired) in [(3, false), (10, false), (3, true)] {
        let (cover, n, reps) = coverage(&mut rng, m, paired, 200, 2_000_000 + 100_000 * m);
        let c = cover as f64 / n as f64;
        eprintln!("onset 90% interval, {m} seeds per side, paired {paired}: {n} of {reps} intervals, coverage {c:.3}");
        assert!(
            n as u64 == reps,
            "every replicate gives an interval: {n} of {reps}"
        );
        assert!(
            c >= 0.85,
            "{m} seeds, paired {paired}: coverage {c:.3} < 0.85"
        );
    }
}
