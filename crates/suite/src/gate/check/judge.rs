//! Judging the steady means: per-run means, the seed-paired or Welch estimate, TOST with the
//! margins ([`judge_quantities`]), and the ensemble-mean steady check ([`ensemble_steady`]).

use super::*;

/// Steady means of a quantity per run over [lo, hi] of strain.
pub(super) fn run_means(runs: &[Run], q: Quantity, lo: f64, hi: f64) -> Vec<f64> {
    runs.iter()
        .filter_map(|r| window_mean(&r.samples, q, lo, hi))
        .collect()
}

/// Mean of `q` over the samples with strain in [lo, hi], its non-finite values left out (None
/// if none is left).
pub(super) fn window_mean(samples: &[Sample], q: Quantity, lo: f64, hi: f64) -> Option<f64> {
    let v: Vec<f64> = samples
        .iter()
        .filter(|s| s.strain >= lo - 1e-12 && s.strain <= hi + 1e-12)
        .map(|s| q.of(s))
        .filter(|v| v.is_finite())
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Seed-paired differences current - other of the per-run means `mc`, `mo` (one per run, in
/// run order): mean, standard error from their spread, df = pairs - 1. None unless both sides
/// hold the same >= 3 distinct seeds ([`granshear_compare::seed_pairs`]) and every run has a mean.
pub(super) fn paired_estimate(
    current: &[Run],
    other: &[Run],
    mc: &[f64],
    mo: &[f64],
) -> Option<(f64, f64, f64)> {
    if mc.len() != current.len() || mo.len() != other.len() {
        return None;
    }
    let pairs = granshear_compare::seed_pairs(current, other)?;
    let d: Vec<f64> = pairs.iter().map(|&(i, j)| mc[i] - mo[j]).collect();
    let e = ensemble_estimate(&d)?;
    Some((e.mean, e.se, e.df))
}

/// Mean of seed means with the between-seed standard error (df = m - 1).
pub(super) fn ensemble_estimate(x: &[f64]) -> Option<MeanEstimate> {
    if x.len() < 2 {
        return None;
    }
    let m = x.len() as f64;
    let mean = x.iter().sum::<f64>() / m;
    let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt();
    Some(MeanEstimate {
        mean,
        se: sd / m.sqrt(),
        df: m - 1.0,
        sd,
    })
}

/// Judge the steady quantities (the comparator's, with its margins, and with `with_extra` the
/// gate's own) on the seed means over [lo, hi] of strain, except those in the gate scene's
/// `skip`, with the scene's own `margins` where it sets one. Quantities that one side does not
/// measure (NaN columns of a peer) are left out.
#[allow(clippy::too_many_arguments)]
pub fn judge_quantities(
    spec: &GateSpec,
    current: &[Run],
    other: &[Run],
    lo: f64,
    hi: f64,
    with_extra: bool,
    gs: &GateScene,
) -> Vec<QuantityResult> {
    let mut list: Vec<(String, Margin, &str)> = COMPARATOR_QUANTITIES
        .iter()
        .filter_map(|n| {
            spec.tolerances
                .margin(n)
                .map(|m| (n.to_string(), *m, "comparator"))
        })
        .collect();
    if with_extra {
        list.extend(spec.file.extra.iter().map(|(n, m)| (n.clone(), *m, "gate")));
    }
    let mut out = Vec::new();
    for (name, margin, from) in list {
        if gs.skip.contains(&name) {
            continue;
        }
        let (margin, from) = match gs.margins.get(&name) {
            Some(m) => (*m, "scene"),
            None => (margin, from),
        };
        let Some(q) = Quantity::from_name(&name) else {
            continue;
        };
        let (mc, mo) = (run_means(current, q, lo, hi), run_means(other, q, lo, hi));
        let (Some(a), Some(b)) = (ensemble_estimate(&mc), ensemble_estimate(&mo)) else {
            continue;
        };
        let m = margin.at(0.5 * (a.mean + b.mean));
        let paired = paired_estimate(current, other, &mc, &mo);
        let e = match paired {
            Some((diff, se, df)) => tost_diff(diff, se, df, m, spec.tolerances.alpha),
            None => tost(&a, &b, m, spec.tolerances.alpha),
        };
        out.push(QuantityResult {
            paired: paired.is_some(),
            quantity: name,
            margin_from: from.into(),
            required: margin.required,
            verdict: e.verdict,
            current: a,
            other: b,
            equivalence: e,
        });
    }
    out
}

/// MSER-5 on the ensemble mean (sample by sample over the common length) of Z and p*.
pub fn ensemble_steady(runs: &[Run], steady_from: f64) -> Vec<SteadyCheck> {
    let n = runs.iter().map(|r| r.samples.len()).min().unwrap_or(0);
    let mut out = Vec::new();
    if runs.is_empty() || n < 20 {
        return out;
    }
    for q in [Quantity::Z, Quantity::P] {
        let x: Vec<f64> = (0..n)
            .map(|k| runs.iter().map(|r| q.of(&r.samples[k])).sum::<f64>() / runs.len() as f64)
            .collect();
        if let Some(m) = mser5(&x) {
            let strain = runs[0].samples[m.truncate.min(n - 1)].strain;
            out.push(SteadyCheck {
                quantity: q.name().into(),
                mser_strain: strain,
                detected: m.detected,
                ok: m.detected && strain <= steady_from + 1e-9,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ensemble(p: &[f64]) -> Vec<Run> {
        p.iter()
            .map(|&p| Run {
                dir: PathBuf::new(),
                samples: (0..20)
                    .map(|k| Sample {
                        strain: 0.1 * k as f64,
                        p,
                        ..Sample::default()
                    })
                    .collect(),
                meta: None,
            })
            .collect()
    }

    #[test]
    fn a_scene_margin_replaces_the_comparators() {
        let spec = GateSpec::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../decks/gate/gate.toml"),
        )
        .unwrap();
        let mut gs = spec.file.scene[1].clone();
        let rel = gs.margins["p"].rel;
        assert!(rel > 0.10, "the gas scene's p margin {rel}");
        // p 11 % apart, spread 0.1 %: inside the scene's margin, outside the comparator's 10 %
        let a = ensemble(&[1.0, 1.001, 0.999, 1.0005]);
        let b = ensemble(&[1.11, 1.111, 1.109, 1.1105]);
        let p = |gs: &GateScene| {
            judge_quantities(&spec, &a, &b, 0.5, 1.9, false, gs)
                .into_iter()
                .find(|r| r.quantity == "p")
                .unwrap()
        };
        let with = p(&gs);
        assert_eq!(
            (with.verdict, with.margin_from.as_str()),
            (Verdict::Agree, "scene")
        );
        assert!(
            (with.equivalence.margin - rel * 1.055125).abs() < 1e-12,
            "{with:?}"
        );
        gs.margins.clear();
        let without = p(&gs);
        assert_eq!(
            (without.verdict, without.margin_from.as_str()),
            (Verdict::Differ, "comparator")
        );
        gs.skip.push("p".into());
        assert!(judge_quantities(&spec, &a, &b, 0.5, 1.9, false, &gs)
            .iter()
            .all(|r| r.quantity != "p"));
    }
}
