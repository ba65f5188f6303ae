//! Equivalence of two means by two one-sided tests (TOST; Schuirmann, J. Pharmacokin. Biopharm.
//! 15, 657, 1987) with a stated margin, Welch-Satterthwaite degrees of freedom built from each
//! side's degrees of freedom (for a blocked series, the number of blocks at the chosen level
//! minus one, so that autocorrelation widens the test, not only the standard errors).
//!
//! Three-way verdict from the (1 - 2 alpha) confidence interval of the difference a - b, which is
//! the TOST decision at level alpha:
//! * **agree**: the interval lies inside (-margin, +margin) (both one-sided nulls rejected);
//! * **differ**: the interval lies entirely outside [-margin, +margin] (the difference exceeds the
//!   margin, significantly);
//! * **inconclusive**: otherwise (the data cannot tell; more samples or seeds are needed).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// A mean with its autocorrelation-aware standard error and degrees of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanEstimate {
    pub mean: f64,
    pub se: f64,
    /// Degrees of freedom of `se` (for one series: blocks at the chosen blocking level - 1).
    pub df: f64,
    /// Sample standard deviation of the underlying values (for effect sizes).
    pub sd: f64,
}

/// Verdict of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Agree,
    Differ,
    Inconclusive,
    /// The quantity is not measured by one side (empty columns): not judged.
    NotMeasured,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Agree => "agree",
            Verdict::Differ => "differ",
            Verdict::Inconclusive => "inconclusive",
            Verdict::NotMeasured => "not measured",
        }
    }
}

/// Outcome of [`tost`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Equivalence {
    /// a - b.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub diff: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub se: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub df: f64,
    pub margin: f64,
    pub alpha: f64,
    /// max of the two one-sided p-values: equivalence shown at level alpha when < alpha.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub p_value: f64,
    /// (1 - 2 alpha) confidence interval of the difference.
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub ci_lo: f64,
    #[serde(deserialize_with = "crate::nan_serde::de")]
    pub ci_hi: f64,
    pub verdict: Verdict,
}

/// Welch-Satterthwaite degrees of freedom of a difference of two means.
pub fn welch_df(a: &MeanEstimate, b: &MeanEstimate) -> f64 {
    let va = a.se * a.se;
    let vb = b.se * b.se;
    let num = (va + vb).powi(2);
    let den = va * va / a.df.max(1.0) + vb * vb / b.df.max(1.0);
    if den > 0.0 {
        (num / den).max(1.0)
    } else {
        a.df.max(1.0) + b.df.max(1.0)
    }
}

/// Above this many degrees of freedom the t distribution is taken as the normal one: the
/// quantiles differ by less than 2e-5 relative there, and statrs's t inverse is wrong from about
/// 2e6 degrees of freedom on (0.95 quantile 1.624 at 5e6, 1.386 at 1e7) and does not return at
/// 2e7 (`tests::huge_degrees_of_freedom_are_the_normal_limit`).
const NORMAL_DF: f64 = 1e5;

/// Student-t quantile with `df` degrees of freedom (at least 1; the normal quantile above
/// [`NORMAL_DF`] and for infinite df).
pub fn t_quantile(p: f64, df: f64) -> f64 {
    if df.is_nan() {
        return f64::NAN;
    }
    if df > NORMAL_DF {
        return Normal::standard().inverse_cdf(p);
    }
    StudentsT::new(0.0, 1.0, df.max(1.0))
        .map(|t| t.inverse_cdf(p))
        .unwrap_or(f64::NAN)
}

fn t_cdf(x: f64, df: f64) -> f64 {
    if df.is_nan() {
        return f64::NAN;
    }
    if df > NORMAL_DF {
        return Normal::standard().cdf(x);
    }
    StudentsT::new(0.0, 1.0, df.max(1.0))
        .map(|t| t.cdf(x))
        .unwrap_or(f64::NAN)
}

/// Three-way decision of a difference `diff` with standard error `se`, `df` degrees of freedom,
/// against an equivalence margin (> 0) at level `alpha` (0 < alpha < 0.5).
pub fn tost_diff(diff: f64, se: f64, df: f64, margin: f64, alpha: f64) -> Equivalence {
    let (ci_lo, ci_hi, p_value) = if se > 0.0 {
        let q = t_quantile(1.0 - alpha, df);
        let p_lo = 1.0 - t_cdf((diff + margin) / se, df);
        let p_hi = t_cdf((diff - margin) / se, df);
        (diff - q * se, diff + q * se, p_lo.max(p_hi))
    } else {
        (diff, diff, if diff.abs() < margin { 0.0 } else { 1.0 })
    };
    let verdict = if !(diff.is_finite() && se.is_finite()) {
        Verdict::Inconclusive
    } else if ci_lo > -margin && ci_hi < margin {
        Verdict::Agree
    } else if ci_lo > margin || ci_hi < -margin {
        Verdict::Differ
    } else {
        Verdict::Inconclusive
    };
    Equivalence {
        diff,
        se,
        df,
        margin,
        alpha,
        p_value,
        ci_lo,
        ci_hi,
        verdict,
    }
}

/// TOST of the means of `a` and `b` with the given margin.
pub fn tost(a: &MeanEstimate, b: &MeanEstimate, margin: f64, alpha: f64) -> Equivalence {
    let se = (a.se * a.se + b.se * b.se).sqrt();
    tost_diff(a.mean - b.mean, se, welch_df(a, b), margin, alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_degrees_of_freedom_are_the_normal_limit() {
        let z = 1.6448536269514722;
        for df in [1e5 + 1.0, 2e6, 1e7, 2e7, 1e9, f64::INFINITY] {
            let q = t_quantile(0.95, df);
            assert!((q - z).abs() < 1e-9, "df {df}: {q}");
            assert!((t_cdf(z, df) - 0.95).abs() < 1e-9, "df {df}");
        }
        // below the switch, statrs's t (which differs from the normal by < 2e-5 at 1e5)
        let q = t_quantile(0.95, 1e5);
        assert!((q - z).abs() < 2e-5 * z && q > z, "df 1e5: {q}");
        assert!((t_quantile(0.95, 2.0) - 2.919985580355516).abs() < 1e-9);
        assert!(t_quantile(0.95, f64::NAN).is_nan());
    }
}
