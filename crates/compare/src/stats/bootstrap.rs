//! Deterministic moving-block bootstrap (Kuensch, Ann. Stat. 17, 1217, 1989) for correlated
//! series: resamples are built from overlapping blocks of `block_len` consecutive samples drawn
//! with replacement, so the short-range correlation survives inside each block. The generator is
//! ChaCha8 seeded from a `u64`: the same seed gives the same resamples on every machine.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded generator for bootstraps.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Block length for a series of `n` samples with integrated autocorrelation time `tau_int`:
/// max(n^(1/3), 2 tau_int), rounded up, at most n / 2 and at least 1.
pub fn block_length(n: usize, tau_int: f64) -> usize {
    let b = (n as f64).cbrt().max(2.0 * tau_int).ceil() as usize;
    b.clamp(1, (n / 2).max(1))
}

/// Mean of one moving-block resample of `x` (length rounded up to whole blocks, then cut to n).
pub fn resample_mean<R: Rng>(x: &[f64], block_len: usize, rng: &mut R) -> f64 {
    let n = x.len();
    let b = block_len.clamp(1, n);
    let starts = n - b + 1;
    let mut sum = 0.0;
    let mut taken = 0usize;
    while taken < n {
        let s = rng.gen_range(0..starts);
        let k = b.min(n - taken);
        sum += x[s..s + k].iter().sum::<f64>();
        taken += k;
    }
    sum / n as f64
}

/// Percentile interval at `confidence` of a sorted set of bootstrap replicates (finite values).
pub fn percentile_interval(reps: &mut [f64], confidence: f64) -> Option<(f64, f64)> {
    if reps.is_empty() {
        return None;
    }
    reps.sort_by(f64::total_cmp);
    let a = 0.5 * (1.0 - confidence);
    let idx = |q: f64| ((q * (reps.len() - 1) as f64).round() as usize).min(reps.len() - 1);
    Some((reps[idx(a)], reps[idx(1.0 - a)]))
}

/// Moving-block bootstrap of the mean: `reps` replicates, standard deviation of the replicates
/// (the bootstrap standard error) and the percentile interval at `confidence`.
pub fn bootstrap_mean(
    x: &[f64],
    block_len: usize,
    reps: usize,
    seed: u64,
    confidence: f64,
) -> Option<(f64, (f64, f64))> {
    if x.len() < 2 || reps < 2 || x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut r = rng(seed);
    let mut v: Vec<f64> = (0..reps)
        .map(|_| resample_mean(x, block_len, &mut r))
        .collect();
    let m = v.iter().sum::<f64>() / reps as f64;
    let sd = (v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (reps as f64 - 1.0)).sqrt();
    let ci = percentile_interval(&mut v, confidence)?;
    Some((sd, ci))
}
