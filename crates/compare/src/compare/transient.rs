//! Step 2 of the comparison: pointwise bands of each side over the windows.

use super::*;

/// Bands of one side on every window for a quantity.
pub(super) fn side_bands(
    runs: &[Run],
    name: &str,
    grid: (f64, f64, f64, usize),
    band_sigmas: f64,
    starts: &[f64],
) -> Vec<Option<Band>> {
    let (lo, _, w, nw) = grid;
    let per: Vec<Vec<Option<(f64, f64, usize)>>> = runs
        .iter()
        .map(|r| windows(&r.samples, name, lo, w, nw))
        .collect();
    // Single run: spread of its steady window means (the slow fluctuations one seed cannot
    // average out), added in quadrature to each window's own spread.
    let slow: Vec<f64> = per
        .iter()
        .zip(starts)
        .map(|(p, &start)| {
            let k0 = ((start - lo) / w - 1e-9).ceil().max(0.0) as usize;
            let m: Vec<f64> = p.iter().skip(k0).flatten().map(|v| v.0).collect();
            if m.len() < 2 {
                return 0.0;
            }
            let c = m.iter().sum::<f64>() / m.len() as f64;
            (m.iter().map(|x| (x - c).powi(2)).sum::<f64>() / (m.len() as f64 - 1.0)).sqrt()
        })
        .collect();
    (0..nw)
        .map(|k| {
            let vals: Vec<(f64, f64, usize)> = per.iter().filter_map(|p| p[k]).collect();
            if vals.len() < per.len() || vals.is_empty() {
                return None;
            }
            if vals.len() == 1 {
                return Some(Band {
                    mean: vals[0].0,
                    half: band_sigmas * vals[0].1.hypot(slow[0]),
                });
            }
            let m = vals.len() as f64;
            let mean = vals.iter().map(|v| v.0).sum::<f64>() / m;
            let sd = (vals.iter().map(|v| (v.0 - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
            Some(Band {
                mean,
                half: t_quantile(0.975, m - 1.0) * sd / m.sqrt(),
            })
        })
        .collect()
}
