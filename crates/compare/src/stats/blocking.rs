//! Block averaging after Flyvbjerg & Petersen (J. Chem. Phys. 91, 461, 1989): the standard error of
//! the mean of a correlated series from the variance of block means, blocks doubling in size level
//! by level until the estimate stops growing (the plateau).
//!
//! Plateau detection (documented choice): the optimal level is the smallest block size `B` (in
//! samples) with `B^3 > 2 n (SE_B / SE_1)^4` among levels with at least [`MIN_BLOCKS_OPTIMAL`]
//! blocks. This is the criterion of Lee, Needs & Foulkes (Phys. Rev. E 83, 066706, 2011), also used by
//! the `pyblock` package: since `(SE_B/SE_1)^2 ~ 2 tau_int`, it asks for blocks a few times longer
//! than the correlation time while keeping enough blocks for a stable variance. If no level
//! satisfies it (series too short for its correlation time) the estimate is flagged
//! `plateau = false` and the largest standard error over levels with at least
//! [`MIN_BLOCKS_FALLBACK`] blocks is returned (conservative: never smaller than a plateau would
//! give, in expectation).
//!
//! Works on any dimensionless series; the standard error has the units of the series.

use serde::{Deserialize, Serialize};

/// Fewest blocks a level may have to be chosen as the plateau: with 8 blocks the standard error
/// itself is known to 1/sqrt(2 * 7) = 27 %; the bare criterion allows 4 (41 %), and on a real DEM
/// series (tau_int ~ 200 samples, n ~ 10^4) such a level was seen to halve the estimate by
/// chance. 8 blocks need about 64 tau_int samples (16 blocks would need ~180 tau_int).
pub const MIN_BLOCKS_OPTIMAL: usize = 8;
/// Fewest blocks a level may have to enter the conservative fallback.
pub const MIN_BLOCKS_FALLBACK: usize = 8;

/// One blocking level: block means of `block_size` consecutive samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BlockingLevel {
    pub block_size: usize,
    pub n_blocks: usize,
    /// Standard error of the mean estimated at this level.
    pub se: f64,
    /// Standard error of that estimate, se / sqrt(2 (n_blocks - 1)).
    pub se_err: f64,
}

/// Result of [`block_average`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Blocking {
    pub n: usize,
    pub mean: f64,
    /// Sample variance of the series (n - 1 denominator).
    pub variance: f64,
    /// Standard error of the mean accounting for autocorrelation.
    pub se: f64,
    pub se_err: f64,
    /// Index into `levels` of the chosen level.
    pub level: usize,
    /// True when the plateau criterion was met; false for the conservative fallback.
    pub plateau: bool,
    /// Effective sample size variance / se^2, clamped to [1, n].
    pub ess: f64,
    pub levels: Vec<BlockingLevel>,
}

impl Blocking {
    /// Degrees of freedom of `se`: the number of blocks at the chosen level minus one (the
    /// variance of the block means is estimated from that many independent blocks).
    pub fn df(&self) -> f64 {
        (self.levels[self.level].n_blocks as f64 - 1.0).max(1.0)
    }
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = if x.len() > 1 {
        x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, v)
}

/// Block-average `x` (all values must be finite; returns `None` for fewer than 2 samples or any
/// non-finite value).
pub fn block_average(x: &[f64]) -> Option<Blocking> {
    if x.len() < 2 || x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let n = x.len();
    let (mean, variance) = mean_var(x);
    let mut levels = Vec::new();
    let mut cur: Vec<f64> = x.to_vec();
    let mut size = 1usize;
    while cur.len() >= 2 {
        let (_, v) = mean_var(&cur);
        let nb = cur.len();
        let se = (v / nb as f64).sqrt();
        levels.push(BlockingLevel {
            block_size: size,
            n_blocks: nb,
            se,
            se_err: se / (2.0 * (nb as f64 - 1.0)).sqrt(),
        });
        // Halve: pairwise means, dropping an odd last element.
        cur = cur.chunks_exact(2).map(|c| 0.5 * (c[0] + c[1])).collect();
        size *= 2;
    }
    let se1 = levels[0].se;
    let chosen = if se1 > 0.0 {
        levels.iter().position(|l| {
            l.n_blocks >= MIN_BLOCKS_OPTIMAL
                && (l.block_size as f64).powi(3) > 2.0 * n as f64 * (l.se / se1).powi(4)
        })
    } else {
        Some(0)
    };
    let (level, plateau) = match chosen {
        Some(k) => (k, true),
        None => {
            let k = levels
                .iter()
                .enumerate()
                .filter(|(_, l)| l.n_blocks >= MIN_BLOCKS_FALLBACK)
                .max_by(|a, b| a.1.se.total_cmp(&b.1.se))
                .map(|(k, _)| k)
                .unwrap_or(0);
            (k, false)
        }
    };
    let se = levels[level].se;
    let ess = if se > 0.0 {
        (variance / (se * se)).clamp(1.0, n as f64)
    } else {
        n as f64
    };
    Some(Blocking {
        n,
        mean,
        variance,
        se,
        se_err: levels[level].se_err,
        level,
        plateau,
        ess,
        levels,
    })
}
