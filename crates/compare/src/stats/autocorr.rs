//! Integrated autocorrelation time and effective sample size, with Sokal's automatic window
//! (A. D. Sokal, "Monte Carlo methods in statistical mechanics", 1996 lecture notes): the sum of
//! normalised autocorrelations is cut at the smallest lag M with M >= C tau_int(M), C = 5.
//!
//! Convention: var(mean) = 2 tau_int sigma^2 / n, so an uncorrelated series has tau_int = 1/2 and
//! an AR(1) series with coefficient phi has tau_int = (1 + phi) / (2 (1 - phi)). tau_int is
//! measured in samples (dimensionless).

/// Sokal's window constant.
pub const SOKAL_C: f64 = 5.0;

/// Integrated autocorrelation time (in samples) and effective sample size n / (2 tau_int).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Autocorr {
    pub tau_int: f64,
    pub ess: f64,
    /// The window M where the sum was cut.
    pub window: usize,
}

/// Estimate the integrated autocorrelation time of `x`. `None` for fewer than 4 samples, any
/// non-finite value, or a constant series.
pub fn integrated_autocorr(x: &[f64]) -> Option<Autocorr> {
    let n = x.len();
    if n < 4 || x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = x.iter().map(|v| v - m).collect();
    let c0 = d.iter().map(|v| v * v).sum::<f64>() / n as f64;
    if c0 <= 0.0 {
        return None;
    }
    let mut tau = 0.5;
    let mut window = 0;
    for t in 1..n / 2 {
        let ct = d[..n - t]
            .iter()
            .zip(&d[t..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / n as f64;
        tau += ct / c0;
        window = t;
        if t as f64 >= SOKAL_C * tau {
            break;
        }
    }
    let tau = tau.max(0.5);
    Some(Autocorr {
        tau_int: tau,
        ess: (n as f64 / (2.0 * tau)).clamp(1.0, n as f64),
        window,
    })
}
