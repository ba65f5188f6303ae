//! Steady-state detection by MSER-5 (White, "An effective truncation heuristic for bias reduction in
//! simulation output", Simulation 69, 323, 1997; White, Cobb & Spratt, WSC 2000): the series is
//! cut into batch means of 5 samples, Y_1..Y_k, and the truncation d* minimises
//! MSER(d) = sum_{j>d} (Y_j - mean_{j>d} Y)^2 / (k - d)^2, i.e. the squared standard error of the
//! remaining mean. The search is restricted to d <= k/2, the usual rule; a minimum at that bound
//! means the series is too short to show its steady state and is reported as not detected.

/// MSER batch size.
pub const MSER_BATCH: usize = 5;

/// Result of [`mser5`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mser {
    /// Samples to discard at the start (a multiple of [`MSER_BATCH`]).
    pub truncate: usize,
    /// False when the minimum sits at the search bound (no steady state detected).
    pub detected: bool,
    /// The minimal MSER statistic.
    pub statistic: f64,
}

/// MSER-5 truncation point of `x`. `None` for fewer than 4 batches (20 samples) or non-finite
/// values. A trailing partial batch is ignored.
pub fn mser5(x: &[f64]) -> Option<Mser> {
    if x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let y: Vec<f64> = x
        .chunks_exact(MSER_BATCH)
        .map(|c| c.iter().sum::<f64>() / MSER_BATCH as f64)
        .collect();
    let k = y.len();
    if k < 4 {
        return None;
    }
    // Suffix sums for O(k).
    let mut s1 = vec![0.0; k + 1];
    let mut s2 = vec![0.0; k + 1];
    for j in (0..k).rev() {
        s1[j] = s1[j + 1] + y[j];
        s2[j] = s2[j + 1] + y[j] * y[j];
    }
    let dmax = k / 2;
    let mut best = (0usize, f64::INFINITY);
    for d in 0..=dmax {
        let m = (k - d) as f64;
        let mean = s1[d] / m;
        let ss = (s2[d] - m * mean * mean).max(0.0);
        let stat = ss / (m * m);
        if stat < best.1 {
            best = (d, stat);
        }
    }
    Some(Mser {
        truncate: best.0 * MSER_BATCH,
        detected: best.0 < dmax,
        statistic: best.1,
    })
}
