//! Steady-state statistics for the suite's own checks (`[[expect]]` bounds, the points of the
//! Z-against-nu sweep): the mean of a quantity over the steady part of a run (strain >=
//! `steady_from` x total strain) with a 95 % confidence interval from the comparator's
//! block-averaged standard error (`granshear_compare::stats`), which accounts for the
//! autocorrelation of consecutive samples; and, for a bound, the same over the seeds of a scene
//! ([`over_seeds`]: the seed is the unit) with its verdict from the interval ([`bound_status`]).
//! Values are dimensionless like the series.

use granshear_compare::stats::{block_average, equivalence::t_quantile, mean_estimate};
use granshear_report::Status;
use granshear_series::{Quantity, Sample};

/// A steady mean with its 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steady {
    pub mean: f64,
    pub lo: f64,
    pub hi: f64,
    /// Samples used.
    pub n: usize,
}

/// The finite values of `q` over the samples with strain >= `steady_from` x the last sample's
/// strain (None without samples).
fn steady_values(samples: &[Sample], q: Quantity, steady_from: f64) -> Option<Vec<f64>> {
    let from = steady_from * samples.last()?.strain;
    Some(
        samples
            .iter()
            .filter(|s| s.strain >= from)
            .map(|s| q.of(s))
            .filter(|v| v.is_finite())
            .collect(),
    )
}

/// Mean of `q` over samples with strain >= `steady_from` x the last sample's strain. None when
/// fewer than 2 finite values are there (quantity not measured, or run too short).
pub fn steady(samples: &[Sample], q: Quantity, steady_from: f64) -> Option<Steady> {
    let xs = steady_values(samples, q, steady_from)?;
    let est = mean_estimate(&xs)?;
    let half = t_quantile(0.975, est.df) * est.se;
    Some(Steady {
        mean: est.mean,
        lo: est.mean - half,
        hi: est.mean + half,
        n: xs.len(),
    })
}

/// The steady mean of a quantity over the seeds of one scene, with its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedsSteady {
    pub mean: f64,
    pub lo: f64,
    pub hi: f64,
    /// Seeds (runs) the value is the mean of.
    pub seeds: usize,
    /// Steady samples used, summed over the seeds.
    pub n: usize,
    /// False when a single run's blocking found no plateau (its standard error is then a lower
    /// bound, so the interval may be too narrow); always true for two or more seeds, whose
    /// spread is the error.
    pub trusted: bool,
    /// With one seed and no plateau: the interval with the sample standard deviation as the
    /// error, the worst case of a mean's error (a FAIL must clear the band by that).
    pub wide: (f64, f64),
}

/// Steady mean of `q` over the seeds `runs` of one scene (the same `steady_from` for each).
/// Two or more seeds: the mean of the per-seed steady means, 95 % interval
/// mean +- t(0.975, m - 1) sd / sqrt(m) of those m means (it resamples the specimens: each seed's
/// mean holds its specimen's offset and its run's own error). One seed: the run's blocked
/// interval (t with blocks - 1 degrees of freedom), which holds no specimen-to-specimen scatter.
/// None when a run has fewer than 2 finite steady values of `q` (not measured, or too short).
pub fn over_seeds(runs: &[&[Sample]], q: Quantity, steady_from: f64) -> Option<SeedsSteady> {
    let mut means = Vec::with_capacity(runs.len());
    let mut n = 0;
    let mut single = None;
    for samples in runs {
        let xs = steady_values(samples, q, steady_from)?;
        let b = block_average(&xs)?;
        n += xs.len();
        means.push(b.mean);
        single = Some(b);
    }
    let m = means.len();
    if m == 0 {
        return None;
    }
    if m == 1 {
        let b = single?;
        let q = t_quantile(0.975, b.df());
        let wide = q * b.se.max(b.variance.sqrt());
        return Some(SeedsSteady {
            mean: b.mean,
            lo: b.mean - q * b.se,
            hi: b.mean + q * b.se,
            seeds: 1,
            n,
            trusted: b.plateau,
            wide: (b.mean - wide, b.mean + wide),
        });
    }
    let mf = m as f64;
    let mean = means.iter().sum::<f64>() / mf;
    let var = means.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (mf - 1.0);
    let half = t_quantile(0.975, mf - 1.0) * (var / mf).sqrt();
    Some(SeedsSteady {
        mean,
        lo: mean - half,
        hi: mean + half,
        seeds: m,
        n,
        trusted: true,
        wide: (mean - half, mean + half),
    })
}

/// Verdict of a bound [min, max] on a steady value from its interval: PASS when the whole
/// interval lies inside the bound (and its error is trusted), FAIL when it lies entirely
/// outside (for an untrusted error, the worst-case interval `wide` too), INCONCLUSIVE
/// otherwise, and whenever the interval has no width (an error of zero is no error estimate)
/// or is not finite.
pub fn bound_status(s: &SeedsSteady, min: f64, max: f64) -> Status {
    let outside = |(lo, hi): (f64, f64)| hi < min || lo > max;
    if !(s.lo.is_finite() && s.hi.is_finite()) || s.hi <= s.lo {
        Status::Inconclusive
    } else if s.lo >= min && s.hi <= max && s.trusted {
        Status::Pass
    } else if outside((s.lo, s.hi)) && (s.trusted || outside(s.wide)) {
        Status::Fail
    } else {
        Status::Inconclusive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_mean_ignores_the_transient_and_brackets_the_value() {
        // Z jumps from 0 to 5 at strain 0.2; uniform pseudo-random fluctuations of +-0.1 after.
        let mut x: u64 = 12345;
        let s: Vec<Sample> = (0..=1000)
            .map(|i| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                let g = i as f64 * 1e-3;
                let z = if g < 0.2 { 0.0 } else { 5.0 + 0.1 * u };
                Sample {
                    strain: g,
                    z,
                    p: 1.0,
                    ..Default::default()
                }
            })
            .collect();
        let st = steady(&s, Quantity::Z, 0.5).unwrap();
        // sd of U(-0.1, 0.1) is 0.0577; se of 501 samples 0.0026; 95 % half-width ~0.005.
        assert!((st.mean - 5.0).abs() < 0.01, "{st:?}");
        assert!(st.lo <= 5.0 && st.hi >= 5.0, "{st:?}");
        assert!(st.hi - st.lo > 0.005 && st.hi - st.lo < 0.03, "{st:?}");
        assert_eq!(st.n, 501);
        assert!(
            steady(&s, Quantity::T, 0.5).is_none(),
            "T is not measured (NaN)"
        );
    }

    /// A run whose Z is `z` plus AR(1) noise (phi 0.5, sd 0.05) over 400 samples of strain 1/400.
    fn z_run(z: f64, noise: u64) -> Vec<Sample> {
        let e = granshear_compare::stats::synth::ar1(400, 0.5, 0.0, 0.05, noise);
        (0..400)
            .map(|i| Sample {
                strain: (i + 1) as f64 / 400.0,
                z: z + e[i],
                p: 1.0,
                ..Default::default()
            })
            .collect()
    }

    fn bound_of(zs: &[f64], noise: u64, min: f64, max: f64) -> (SeedsSteady, Status) {
        let runs: Vec<Vec<Sample>> = zs
            .iter()
            .enumerate()
            .map(|(k, &z)| z_run(z, noise + k as u64))
            .collect();
        let refs: Vec<&[Sample]> = runs.iter().map(|r| r.as_slice()).collect();
        let s = over_seeds(&refs, Quantity::Z, 0.0).unwrap();
        (s, bound_status(&s, min, max))
    }

    /// The bound is decided on the interval over the seeds, not on the mean: a mean inside the
    /// bound whose interval reaches past it is INCONCLUSIVE (the former rule, mean inside the
    /// bound, called it PASS), an interval inside is a PASS, one entirely outside a FAIL.
    #[test]
    fn a_bound_is_decided_on_the_interval_over_the_seeds() {
        // seed means about 4.50, 4.75, 4.95: mean 4.73 inside [4.6, 6], interval [4.2, 5.3]
        let (s, st) = bound_of(&[4.5, 4.75, 4.95], 1, 4.6, 6.0);
        assert_eq!(s.seeds, 3);
        assert!(s.mean > 4.6 && s.lo < 4.6, "{s:?}");
        assert_eq!(st, Status::Inconclusive, "{s:?}");
        let (s, st) = bound_of(&[5.3, 5.35, 5.4, 5.32], 2, 4.6, 6.0);
        assert!(s.lo > 4.6 && s.hi < 6.0, "{s:?}");
        assert_eq!(st, Status::Pass, "{s:?}");
        let (s, st) = bound_of(&[6.5, 6.6, 6.55], 3, 4.6, 6.0);
        assert!(s.lo > 6.0, "{s:?}");
        assert_eq!(st, Status::Fail, "{s:?}");
        // one seed: the run's own blocked interval
        let (s, st) = bound_of(&[5.3], 4, 4.6, 6.0);
        assert_eq!((s.seeds, s.trusted), (1, true), "{s:?}");
        assert_eq!(st, Status::Pass, "{s:?}");
    }

    /// No error estimate, no verdict: a zero-width interval (identical constant series) and a
    /// single run whose blocking found no plateau are not passes.
    #[test]
    fn zero_spread_and_an_untrusted_error_are_not_passes() {
        let flat: Vec<Sample> = (0..100)
            .map(|i| Sample {
                strain: (i + 1) as f64 / 100.0,
                z: 5.0,
                p: 1.0,
                ..Default::default()
            })
            .collect();
        let s = over_seeds(&[&flat, &flat, &flat], Quantity::Z, 0.0).unwrap();
        assert_eq!(bound_status(&s, 4.6, 6.0), Status::Inconclusive, "{s:?}");
        let s = over_seeds(&[&flat], Quantity::Z, 0.0).unwrap();
        assert_eq!(bound_status(&s, 4.6, 6.0), Status::Inconclusive, "{s:?}");
        // a slow drift over 200 samples: blocking finds no plateau
        let drift: Vec<Sample> = (0..200)
            .map(|i| Sample {
                strain: (i + 1) as f64 / 200.0,
                z: 5.0 + 0.3 * (i as f64 / 30.0).sin(),
                p: 1.0,
                ..Default::default()
            })
            .collect();
        let s = over_seeds(&[&drift], Quantity::Z, 0.0).unwrap();
        assert!(!s.trusted, "{s:?}");
        assert!(s.lo > 4.6 && s.hi < 6.0, "{s:?}");
        assert_eq!(bound_status(&s, 4.6, 6.0), Status::Inconclusive, "{s:?}");
        // a worst-case interval still outside: a FAIL
        assert_eq!(bound_status(&s, 6.5, 7.0), Status::Fail, "{s:?}");
        assert!(over_seeds(&[&drift], Quantity::T, 0.0).is_none());
    }

    /// Coverage of the interval over seeds: 1000 ensembles of 4 seeds whose specimens shift the
    /// steady Z (sd 0.1) around a known 5.0, each run with its own correlated noise: the 95 %
    /// interval holds 5.0 in about 95 % of them (binomial sd 0.7 %).
    #[test]
    fn the_interval_over_seeds_covers_the_truth() {
        use granshear_compare::stats::synth::normal;
        let mut rng = granshear_compare::stats::bootstrap::rng(11);
        let reps = 1000;
        let mut held = 0;
        for k in 0..reps {
            let zs: Vec<f64> = (0..4).map(|_| 5.0 + 0.1 * normal(&mut rng)).collect();
            let (s, _) = bound_of(&zs, 1000 + 8 * k, 4.6, 6.0);
            held += (s.lo <= 5.0 && 5.0 <= s.hi) as usize;
        }
        let cov = held as f64 / reps as f64;
        eprintln!("interval over 4 seeds: coverage {cov:.3} of {reps}");
        assert!((0.93..=0.97).contains(&cov), "coverage {cov}");
    }
}
