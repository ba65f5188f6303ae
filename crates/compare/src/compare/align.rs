//! Step 1 of the comparison: the runs aligned on strain, cut into windows, checked for use.

use super::*;

/// Value of a named steady quantity in a sample (Z, p, T, mu_eff).
pub(super) fn value(name: &str, s: &Sample) -> f64 {
    Quantity::from_name(name).map_or(f64::NAN, |q| q.of(s))
}

/// Per-window (mean, sd, n) of a quantity over the grid lo + k w, k < nw (finite values only).
pub(super) fn windows(
    samples: &[Sample],
    name: &str,
    lo: f64,
    w: f64,
    nw: usize,
) -> Vec<Option<(f64, f64, usize)>> {
    let mut acc: Vec<Vec<f64>> = vec![Vec::new(); nw];
    for s in samples {
        let k = ((s.strain - lo) / w + 1e-9).floor();
        if k < 0.0 || k >= nw as f64 {
            continue;
        }
        let v = value(name, s);
        if v.is_finite() {
            acc[k as usize].push(v);
        }
    }
    acc.into_iter()
        .map(|v| {
            if v.is_empty() {
                return None;
            }
            let n = v.len();
            let m = v.iter().sum::<f64>() / n as f64;
            let sd = if n > 1 {
                (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt()
            } else {
                0.0
            };
            Some((m, sd, n))
        })
        .collect()
}

pub(super) fn check_runs(
    label: &str,
    runs: &[Run],
    opts: &CompareOptions,
) -> Result<(), CompareError> {
    if runs.is_empty() {
        return Err(CompareError::Input(format!("side {label} has no runs")));
    }
    for r in runs {
        if r.samples.is_empty() {
            return Err(CompareError::Input(format!(
                "{}: the series has no samples",
                r.dir.display()
            )));
        }
        if let Some(m) = &r.meta {
            if !m.complete && !opts.allow_incomplete {
                return Err(CompareError::Input(format!(
                    "{}: run.json says the run is incomplete (complete = false; notes: {}): the series is truncated; pass --allow-incomplete to compare the partial series",
                    r.dir.display(),
                    m.notes.join("; ")
                )));
            }
        }
    }
    Ok(())
}

pub(super) fn run_info(r: &Run, lo: f64, hi: f64) -> RunInfo {
    // MSER-5 on Z and p* inside [lo, hi]; truncation strain = max of the two.
    let idx: Vec<usize> = (0..r.samples.len())
        .filter(|&i| r.samples[i].strain >= lo - 1e-12 && r.samples[i].strain <= hi + 1e-12)
        .collect();
    let mut strain = lo;
    let mut detected = true;
    for name in ["Z", "p"] {
        let x: Vec<f64> = idx.iter().map(|&i| value(name, &r.samples[i])).collect();
        match mser5(&x) {
            Some(m) => {
                detected &= m.detected;
                if m.truncate < idx.len() {
                    strain = strain.max(r.samples[idx[m.truncate]].strain);
                }
            }
            None => detected = false,
        }
    }
    let meta = r.meta.as_ref();
    RunInfo {
        path: r.dir.display().to_string(),
        code: meta.map(|m| m.code.clone()),
        code_version: meta.map(|m| m.code_version.clone()),
        git_commit: meta.map(|m| m.git_commit.clone()),
        scene_hash: meta.map(|m| m.scene_hash.clone()),
        seed: meta.map(|m| m.seed),
        samples: r.samples.len(),
        strain_lo: r.samples[0].strain,
        strain_hi: r.samples[r.samples.len() - 1].strain,
        mser_strain: strain,
        mser_detected: detected,
        steady_from: strain,
    }
}
