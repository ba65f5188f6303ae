//! Steady-state statistics of one run for the suite's own checks (`[[expect]]` bounds, the
//! points of the Z-against-nu sweep): the mean of a quantity over the steady part of the run
//! (strain >= `steady_from` x total strain) with a 95 % confidence interval from the comparator's
//! block-averaged standard error (`granshear_compare::stats`), which accounts for the
//! autocorrelation of consecutive samples. Values are dimensionless like the series.

use granshear_compare::stats::{equivalence::t_quantile, mean_estimate};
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

/// Mean of `q` over samples with strain >= `steady_from` x the last sample's strain. None when
/// fewer than 2 finite values are there (quantity not measured, or run too short).
pub fn steady(samples: &[Sample], q: Quantity, steady_from: f64) -> Option<Steady> {
    let last = samples.last()?.strain;
    let from = steady_from * last;
    let xs: Vec<f64> = samples
        .iter()
        .filter(|s| s.strain >= from)
        .map(|s| q.of(s))
        .filter(|v| v.is_finite())
        .collect();
    let est = mean_estimate(&xs)?;
    let half = t_quantile(0.975, est.df) * est.se;
    Some(Steady {
        mean: est.mean,
        lo: est.mean - half,
        hi: est.mean + half,
        n: xs.len(),
    })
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
}
