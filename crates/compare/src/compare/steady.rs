//! Step 3 and 4 of the comparison: per-run and per-side steady estimates, the seed-paired
//! difference, and the TOST decision per quantity.

use super::*;

pub(super) struct RunEst {
    pub(super) est: MeanEstimate,
    pub(super) n: usize,
    pub(super) ess: f64,
    pub(super) plateau: bool,
}

pub(super) fn run_estimate(x: &[f64]) -> Option<RunEst> {
    let b = stats::block_average(x)?;
    Some(RunEst {
        est: MeanEstimate {
            mean: b.mean,
            se: b.se,
            df: b.df(),
            sd: b.variance.sqrt(),
        },
        n: b.n,
        ess: b.ess,
        plateau: b.plateau,
    })
}

/// Combine per-run estimates of one side (see the module docs).
pub(super) fn combine(runs: &[RunEst]) -> SideEstimate {
    let m = runs.len() as f64;
    let mean = runs.iter().map(|r| r.est.mean).sum::<f64>() / m;
    let sum_v: f64 = runs.iter().map(|r| r.est.se * r.est.se).sum();
    let den: f64 = runs
        .iter()
        .map(|r| (r.est.se * r.est.se).powi(2) / r.est.df)
        .sum();
    let mut se = sum_v.sqrt() / m;
    let mut df = if den > 0.0 {
        sum_v * sum_v / den
    } else {
        runs.iter().map(|r| r.est.df).sum()
    };
    let mut between_runs = false;
    if runs.len() >= 2 {
        let var_means = runs
            .iter()
            .map(|r| (r.est.mean - mean).powi(2))
            .sum::<f64>()
            / (m - 1.0);
        let se_b = (var_means / m).sqrt();
        if se_b > se {
            se = se_b;
            df = m - 1.0;
            between_runs = true;
        }
    }
    SideEstimate {
        mean,
        se,
        df,
        sd: (runs.iter().map(|r| r.est.sd * r.est.sd).sum::<f64>() / m).sqrt(),
        n: runs.iter().map(|r| r.n).sum(),
        ess: runs.iter().map(|r| r.ess).sum(),
        runs: runs.len(),
        // Three or more independent runs give their own check of the error (the between-run
        // spread, used when larger), whether or not each run's blocking converged.
        plateau: runs.len() >= 3 || runs.iter().all(|r| r.plateau),
        between_runs,
    }
}

/// Steady values of one quantity for one run: samples (or window sigma/mean for `*_rel_sigma`)
/// from `start` to `hi`.
pub(super) fn steady_values(
    r: &Run,
    name: &str,
    start: f64,
    lo: f64,
    hi: f64,
    w: f64,
    nw: usize,
) -> Vec<f64> {
    if let Some(base) = name.strip_suffix("_rel_sigma") {
        let k0 = ((start - lo) / w - 1e-9).ceil().max(0.0) as usize;
        windows(&r.samples, base, lo, w, nw)
            .into_iter()
            .skip(k0)
            .flatten()
            .filter(|&(m, _, n)| n >= 2 && m != 0.0)
            .map(|(m, sd, _)| sd / m.abs())
            .collect()
    } else {
        r.samples
            .iter()
            .filter(|s| s.strain >= start - 1e-12 && s.strain <= hi + 1e-12)
            .map(|s| value(name, s))
            .filter(|v| v.is_finite())
            .collect()
    }
}

/// Per-run steady estimates of one side (None, with a note, when a run has too few values).
pub(super) fn run_estimates(
    runs: &[Run],
    name: &str,
    starts: &[f64],
    grid: (f64, f64, f64, usize),
    label: &str,
    notes: &mut Vec<String>,
) -> Option<Vec<RunEst>> {
    let (lo, hi, w, nw) = grid;
    let mut ests = Vec::new();
    for (r, &start) in runs.iter().zip(starts) {
        let x = steady_values(r, name, start, lo, hi, w, nw);
        match run_estimate(&x) {
            Some(e) => ests.push(e),
            None => {
                notes.push(format!(
                    "{label}: {} has {} usable steady values of {name}",
                    r.dir.display(),
                    x.len()
                ));
                return None;
            }
        }
    }
    Some(ests)
}

pub(super) fn judge_steady(
    name: &str,
    margin: &Margin,
    a: Option<SideEstimate>,
    b: Option<SideEstimate>,
    alpha: f64,
    paired: Option<PairedDiff>,
    mut notes: Vec<String>,
) -> SteadyResult {
    let (Some(sa), Some(sb)) = (a, b) else {
        return SteadyResult {
            quantity: name.into(),
            required: margin.required,
            verdict: Verdict::NotMeasured,
            a,
            b,
            equivalence: None,
            rel_diff: f64::NAN,
            effect_size: f64::NAN,
            paired: false,
            notes,
        };
    };
    let ma = MeanEstimate {
        mean: sa.mean,
        se: sa.se,
        df: sa.df,
        sd: sa.sd,
    };
    let mb = MeanEstimate {
        mean: sb.mean,
        se: sb.se,
        df: sb.df,
        sd: sb.sd,
    };
    let centre = 0.5 * (sa.mean + sb.mean);
    let e = match &paired {
        Some(p) => {
            notes.push(format!(
                "paired by seed ({} pairs from the same specimens): difference of the per-seed means {:+.4e}, se {:.3e} from {} (df {:.1})",
                p.pairs,
                p.diff,
                p.se,
                if p.between { "their spread" } else { "the runs' own errors" },
                p.df
            ));
            tost_diff(p.diff, p.se, p.df, margin.at(centre), alpha)
        }
        None => tost(&ma, &mb, margin.at(centre), alpha),
    };
    let mut verdict = e.verdict;
    // Paired ensembles (>= 3 pairs) carry their own check of the error: the spread of the
    // differences, used when larger.
    let trusted = paired.is_some() || (sa.plateau && sb.plateau);
    if !trusted {
        if verdict == Verdict::Differ {
            let worst = |m: &MeanEstimate, runs: usize| MeanEstimate {
                se: m.se.max(m.sd / (runs as f64).sqrt()),
                ..*m
            };
            let wide = tost(
                &worst(&ma, sa.runs),
                &worst(&mb, sb.runs),
                margin.at(centre),
                alpha,
            );
            if wide.verdict != Verdict::Differ {
                verdict = Verdict::Inconclusive;
                notes.push(format!(
                    "the difference ({:+.3e}) does not exceed the margin once the untrusted standard errors are replaced by their worst case, the sample sd / sqrt(runs) ({:.3e}, {:.3e}): not called a difference",
                    e.diff,
                    ma.sd / (sa.runs as f64).sqrt(),
                    mb.sd / (sb.runs as f64).sqrt()
                ));
            }
        }
        let sides: Vec<String> = [("A", &sa), ("B", &sb)]
            .iter()
            .filter(|x| !x.1.plateau)
            .map(|(name, e)| {
                // tau_int >= n / (2 ESS) per run; 8 blocks at the Lee criterion need ~64 tau_int.
                let per_run = e.n as f64 / e.runs as f64;
                let tau = per_run / (2.0 * e.ess / e.runs as f64);
                format!(
                    "{name} ({per_run:.0} steady values per run, tau_int >= {tau:.1}: needs >= ~{:.0})",
                    64.0 * tau
                )
            })
            .collect();
        notes.push(format!(
            "side {}: blocking found no plateau with >= 8 blocks (series short for its correlation time; run longer or give >= 3 seeds): standard error not trusted, agreement not claimed",
            sides.join(", ")
        ));
        if verdict == Verdict::Agree {
            verdict = Verdict::Inconclusive;
        }
    }
    let pooled = (0.5 * (sa.sd * sa.sd + sb.sd * sb.sd)).sqrt();
    SteadyResult {
        quantity: name.into(),
        required: margin.required,
        verdict,
        a,
        b,
        equivalence: Some(e),
        rel_diff: if centre != 0.0 {
            e.diff / centre.abs()
        } else {
            f64::NAN
        },
        effect_size: if pooled > 0.0 {
            e.diff / pooled
        } else {
            f64::NAN
        },
        paired: paired.is_some(),
        notes,
    }
}

/// Seed-paired difference of a steady quantity (module docs, step 4).
#[derive(Debug, Clone, Copy)]
pub(super) struct PairedDiff {
    pub(super) pairs: usize,
    pub(super) diff: f64,
    pub(super) se: f64,
    pub(super) df: f64,
    pub(super) between: bool,
}

/// Pairs (index in A, index in B) by seed (run.json `seed`) when both sides hold the same >= 3
/// distinct seeds; None otherwise.
pub fn seed_pairs(a: &[Run], b: &[Run]) -> Option<Vec<(usize, usize)>> {
    let seeds = |runs: &[Run]| -> Option<Vec<u64>> {
        runs.iter()
            .map(|r| r.meta.as_ref().map(|m| m.seed))
            .collect()
    };
    pairs_by_seed(&seeds(a)?, &seeds(b)?)
}

/// [`seed_pairs`] on the seeds themselves: (index in A, index in B) of each seed when both
/// sides hold the same >= 3 distinct seeds; None otherwise.
pub fn pairs_by_seed(sa: &[u64], sb: &[u64]) -> Option<Vec<(usize, usize)>> {
    if sa.len() != sb.len() || sa.len() < 3 {
        return None;
    }
    let mut u = sa.to_vec();
    u.sort_unstable();
    u.dedup();
    if u.len() != sa.len() {
        return None;
    }
    sa.iter()
        .enumerate()
        .map(|(i, s)| sb.iter().position(|x| x == s).map(|j| (i, j)))
        .collect()
}

/// The paired difference over `pairs` of the per-run estimates of the two sides.
pub(super) fn paired_diff(
    ests_a: &[RunEst],
    ests_b: &[RunEst],
    pairs: &[(usize, usize)],
) -> PairedDiff {
    let mut d = Vec::with_capacity(pairs.len());
    let mut var_within = 0.0;
    let mut den = 0.0;
    for &(i, j) in pairs {
        let (ea, eb) = (&ests_a[i], &ests_b[j]);
        d.push(ea.est.mean - eb.est.mean);
        let (va, vb) = (ea.est.se * ea.est.se, eb.est.se * eb.est.se);
        var_within += va + vb;
        den += va * va / ea.est.df + vb * vb / eb.est.df;
    }
    let m = d.len() as f64;
    let diff = d.iter().sum::<f64>() / m;
    let se_w = var_within.sqrt() / m;
    let df_w = if den > 0.0 {
        var_within * var_within / den
    } else {
        m - 1.0
    };
    let se_b = (d.iter().map(|x| (x - diff).powi(2)).sum::<f64>() / (m - 1.0) / m).sqrt();
    let between = se_b > se_w;
    PairedDiff {
        pairs: d.len(),
        diff,
        se: se_w.max(se_b),
        df: if between { m - 1.0 } else { df_w },
        between,
    }
}
