//! Statistics of correlated time series used by the comparator and the critical-point analysis.
//! Everything here is dimensionless and works on plain `f64` slices; nothing knows about DEM.
//!
//! * [`blocking`]: Flyvbjerg-Petersen block averaging (standard error of a correlated mean);
//! * [`autocorr`]: integrated autocorrelation time and effective sample size (Sokal window);
//! * [`mser`]: MSER-5 steady-state detection (White 1997);
//! * [`equivalence`]: TOST equivalence with Welch-Satterthwaite degrees of freedom;
//! * [`bootstrap`]: seeded moving-block bootstrap;
//! * [`crossing`]: crossings of piecewise-linear curves;
//! * [`local_linear`]: crossings of curves by local least-squares lines (grid-free);
//! * [`synth`]: seeded synthetic AR(1) series with known statistics (tests, power studies).

pub mod autocorr;
pub mod blocking;
pub mod bootstrap;
pub mod crossing;
pub mod equivalence;
pub mod local_linear;
pub mod mser;

pub use autocorr::{integrated_autocorr, Autocorr};
pub use blocking::{block_average, Blocking};
pub use crossing::{crossings, first_upward_crossing, interp, Crossing};
pub use equivalence::{tost, tost_diff, welch_df, Equivalence, MeanEstimate, Verdict};
pub use mser::{mser5, Mser};

/// Mean estimate of a series for [`tost`]: block-averaged mean, its standard error, df = number
/// of blocks at the chosen blocking level - 1 ([`Blocking::df`]). `None` for fewer than 2
/// (finite) samples.
pub fn mean_estimate(x: &[f64]) -> Option<MeanEstimate> {
    let b = block_average(x)?;
    Some(MeanEstimate {
        mean: b.mean,
        se: b.se,
        df: b.df(),
        sd: b.variance.sqrt(),
    })
}

/// Synthetic series with known statistics, for tests and power studies (also by the gate).
pub mod synth {
    use rand::Rng;

    /// A standard normal deviate by Box-Muller (deterministic given the generator).
    pub fn normal<R: Rng>(rng: &mut R) -> f64 {
        let u1: f64 = 1.0 - rng.gen::<f64>();
        let u2: f64 = rng.gen::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// Stationary AR(1): x_t = mean + sd * y_t, y_t = phi y_{t-1} + sqrt(1 - phi^2) e_t, y_0 drawn
    /// from the stationary law. Marginal standard deviation `sd`; the standard error of the mean of
    /// n samples is sd sqrt((1 + phi) / ((1 - phi) n)) for large n; tau_int = (1+phi)/(2(1-phi)).
    pub fn ar1(n: usize, phi: f64, mean: f64, sd: f64, seed: u64) -> Vec<f64> {
        let mut rng = super::bootstrap::rng(seed);
        let s = (1.0 - phi * phi).sqrt();
        let mut y = normal(&mut rng);
        (0..n)
            .map(|_| {
                let v = mean + sd * y;
                y = phi * y + s * normal(&mut rng);
                v
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::synth::ar1;
    use super::*;

    /// Analytic standard error of the mean of AR(1), large n.
    fn ar1_se(n: usize, phi: f64, sd: f64) -> f64 {
        sd * ((1.0 + phi) / ((1.0 - phi) * n as f64)).sqrt()
    }

    #[test]
    fn blocking_matches_ar1_analytic_standard_error() {
        // 24 independent realisations per phi; the blocking estimate has ~10 % scatter per
        // realisation, so the average ratio is known to ~2-3 %.
        for (phi, tol) in [(0.0, 0.05), (0.5, 0.06), (0.9, 0.08), (0.97, 0.12)] {
            let n = 1 << 15;
            let mut ratios = Vec::new();
            for seed in 0..24 {
                let x = ar1(n, phi, 3.0, 2.0, 1000 + seed);
                let b = block_average(&x).unwrap();
                assert!(b.plateau, "phi={phi}: no plateau");
                ratios.push(b.se / ar1_se(n, phi, 2.0));
            }
            let m = ratios.iter().sum::<f64>() / ratios.len() as f64;
            assert!((m - 1.0).abs() < tol, "phi={phi}: mean SE ratio {m}");
        }
    }

    #[test]
    fn naive_standard_error_would_be_wrong() {
        // The level-0 (independent-sample) estimate is off by sqrt((1+phi)/(1-phi)) = 4.36 at
        // phi = 0.9: blocking must not return it.
        let x = ar1(1 << 14, 0.9, 0.0, 1.0, 7);
        let b = block_average(&x).unwrap();
        assert!(b.se / b.levels[0].se > 3.5, "{}", b.se / b.levels[0].se);
        let ess = b.ess;
        let expect = (1 << 14) as f64 * 0.1 / 1.9;
        assert!((ess / expect - 1.0).abs() < 0.3, "ess {ess} vs {expect}");
    }

    #[test]
    fn plateau_is_never_a_level_of_few_blocks() {
        // n ~ 10^4 with tau_int ~ 200 samples (a real small DEM run): the bare Lee criterion can
        // be met at 4 blocks by chance; such a level must not be called a plateau.
        for seed in 0..20 {
            let x = ar1(10_000, 0.995, 0.0, 1.0, 500 + seed);
            let b = block_average(&x).unwrap();
            if b.plateau {
                assert!(b.levels[b.level].n_blocks >= blocking::MIN_BLOCKS_OPTIMAL);
            } else {
                assert!(b.levels[b.level].n_blocks >= blocking::MIN_BLOCKS_FALLBACK);
            }
        }
    }

    #[test]
    fn autocorrelation_time_of_ar1() {
        for phi in [0.0, 0.5, 0.8, 0.95] {
            let x = ar1(1 << 16, phi, 0.0, 1.0, 11);
            let a = integrated_autocorr(&x).unwrap();
            let expect = (1.0 + phi) / (2.0 * (1.0 - phi));
            assert!(
                (a.tau_int / expect - 1.0).abs() < 0.12,
                "phi={phi}: tau {} vs {expect}",
                a.tau_int
            );
        }
    }

    #[test]
    fn short_series_fall_back_conservatively() {
        // 200 samples of tau_int ~ 32: no plateau; the fallback is flagged (the comparator then
        // refuses to call the quantity "agree").
        let x = ar1(200, 0.97, 0.0, 1.0, 0);
        let b = block_average(&x).unwrap();
        assert!(!b.plateau);
        assert!(b.se >= b.levels[0].se);
        assert!(block_average(&[1.0]).is_none());
        assert!(block_average(&[1.0, f64::NAN, 2.0]).is_none());
    }

    #[test]
    fn mser_finds_a_known_transient() {
        // Exponential transient of amplitude 10 sd and decay length 60 samples on a steady AR(1):
        // it falls below 0.1 sd after ~ 60 ln(100) = 276 samples.
        for seed in 0..10 {
            let mut x = ar1(3000, 0.5, 0.0, 1.0, 300 + seed);
            for (i, v) in x.iter_mut().enumerate() {
                *v += 10.0 * (-(i as f64) / 60.0).exp();
            }
            let m = mser5(&x).unwrap();
            assert!(m.detected);
            assert!(
                (80..=450).contains(&m.truncate),
                "seed {seed}: truncate {}",
                m.truncate
            );
            // What MSER promises: the bias left in the truncated mean is small against its
            // standard error (sqrt(3 / n) for phi = 0.5).
            let kept = 3000 - m.truncate;
            let bias = (m.truncate..3000)
                .map(|i| 10.0 * (-(i as f64) / 60.0).exp())
                .sum::<f64>()
                / kept as f64;
            assert!(
                bias < (3.0 / kept as f64).sqrt(),
                "seed {seed}: bias {bias}"
            );
        }
        // A step: 200 samples at +5, then steady.
        let mut x = ar1(2000, 0.0, 0.0, 1.0, 9);
        for v in &mut x[..200] {
            *v += 5.0;
        }
        let m = mser5(&x).unwrap();
        assert!((195..=240).contains(&m.truncate), "{}", m.truncate);
        // A steady series needs (almost) no truncation.
        let m = mser5(&ar1(2000, 0.3, 1.0, 1.0, 10)).unwrap();
        assert!(m.truncate < 400, "{}", m.truncate);
        // A pure ramp never settles: not detected.
        let ramp: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        assert!(!mser5(&ramp).unwrap().detected);
    }

    #[test]
    fn tost_accepts_and_rejects_known_shifts() {
        let a = MeanEstimate {
            mean: 1.0,
            se: 0.01,
            df: 100.0,
            sd: 0.1,
        };
        let b = |mean| MeanEstimate { mean, ..a };
        // Equal means, margin 5 se_diff: agree.
        assert_eq!(tost(&a, &b(1.0), 0.07, 0.05).verdict, Verdict::Agree);
        // Shift 0.2 (14 se_diff) with margin 0.07: differ.
        let e = tost(&a, &b(1.2), 0.07, 0.05);
        assert_eq!(e.verdict, Verdict::Differ);
        assert!(e.ci_hi < -0.07 && e.p_value > 0.5);
        // Shift equal to the margin: neither.
        assert_eq!(
            tost(&a, &b(1.07), 0.07, 0.05).verdict,
            Verdict::Inconclusive
        );
        // Tiny margin: cannot show equivalence even with equal means.
        assert_eq!(tost(&a, &b(1.0), 0.01, 0.05).verdict, Verdict::Inconclusive);
        // Known t statistics: diff 0, margin 0.0283 = 2 se_diff, df = 200:
        // p = P(T > 2) = 0.0234 for 200 df.
        let e = tost(&a, &b(1.0), 2.0 * 0.02f64.sqrt() * 0.1, 0.05);
        assert!((e.df - 200.0).abs() < 1e-9);
        assert!((e.p_value - 0.0234).abs() < 5e-4, "{}", e.p_value);
    }

    #[test]
    fn welch_df_known_values() {
        let a = MeanEstimate {
            mean: 0.0,
            se: 1.0,
            df: 9.0,
            sd: 1.0,
        };
        // Equal variances and df: 2 df.
        assert!((welch_df(&a, &a) - 18.0).abs() < 1e-12);
        // One side negligible: that side's df.
        let b = MeanEstimate {
            se: 1e-6,
            df: 1000.0,
            ..a
        };
        assert!((welch_df(&a, &b) - 9.0).abs() < 1e-6);
    }

    #[test]
    fn crossing_of_known_curves() {
        // y = 1 + 2x and y = 3 - x cross at x = 2/3, y = 7/3.
        let x1 = [0.0, 0.25, 0.5, 1.0];
        let y1: Vec<f64> = x1.iter().map(|x| 1.0 + 2.0 * x).collect();
        let x2 = [0.1, 0.4, 0.9, 1.2];
        let y2: Vec<f64> = x2.iter().map(|x| 3.0 - x).collect();
        let c = crossings(&x1, &y1, &x2, &y2);
        assert_eq!(c.len(), 1);
        assert!((c[0].x - 2.0 / 3.0).abs() < 1e-12 && (c[0].y - 7.0 / 3.0).abs() < 1e-12);
        assert!(crossings(&x1, &y1, &[2.0, 3.0], &[0.0, 1.0]).is_empty());
        let xs = [0.0, 1.0, 2.0, 3.0];
        let ys = [1.0, 3.0, 5.0, 6.0];
        assert_eq!(first_upward_crossing(&xs, &ys, 4.0), Some(1.5));
        assert_eq!(first_upward_crossing(&xs, &ys, 0.5), None);
        assert_eq!(first_upward_crossing(&xs, &ys, 9.0), None);
    }

    #[test]
    fn block_bootstrap_standard_error_of_ar1() {
        let n = 8000;
        let phi = 0.8;
        let x = ar1(n, phi, 0.0, 1.0, 21);
        let tau = integrated_autocorr(&x).unwrap().tau_int;
        let b = bootstrap::block_length(n, 5.0 * tau);
        let (se, (lo, hi)) = bootstrap::bootstrap_mean(&x, b, 2000, 3, 0.95).unwrap();
        let expect = ar1_se(n, phi, 1.0);
        assert!((se / expect - 1.0).abs() < 0.25, "{se} vs {expect}");
        assert!(lo < hi);
        // Deterministic: same seed, same bits.
        let again = bootstrap::bootstrap_mean(&x, b, 2000, 3, 0.95).unwrap();
        assert_eq!(se.to_bits(), again.0.to_bits());
    }
}
