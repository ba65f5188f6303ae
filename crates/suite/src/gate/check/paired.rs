//! The paired transient ([`check_paired`]): the baseline's stored specimens of a scene's
//! `paired.seeds` re-sheared by the current engine over a short strain window, the window means
//! judged seed by seed against the baseline series (`[scene.paired]` in the gate file).

use super::judge::{ensemble_estimate, window_mean};
use super::*;
use crate::gate::spec::PairedSpec;

/// The paired transient of one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairedResult {
    pub seeds: Vec<u64>,
    /// Strain window of the means.
    pub from: f64,
    pub to: f64,
    /// Relative margin.
    pub rel: f64,
    /// One verdict per quantity (seed-paired: `paired` is true).
    pub quantities: Vec<QuantityResult>,
    /// Why the check could not be made (a run that failed); it then fails.
    pub error: Option<String>,
    pub pass: bool,
}

/// A change made to each specimen (given its seed) before it is sheared.
pub type SpecimenChange<'a> = &'a dyn Fn(&mut Specimen, u64);

/// Shear the specimens `<base_dir>/granshear/seed-<s>/specimen.json` of the scene's paired seeds
/// with the current engine (with `inject`; `perturb` changes each specimen first, given its seed)
/// to strain `paired.to` on `threads` threads, and judge the window means against the series
/// `base_series` (seed, samples) of the baseline. None when the scene has no `[scene.paired]`.
#[allow(clippy::too_many_arguments)] // the scene, its baseline and how the runs are made
pub fn check_paired(
    spec: &GateSpec,
    gs: &GateScene,
    scene: &Scene,
    base_dir: &Path,
    base_series: &[(u64, &[Sample])],
    inject: Option<Injection>,
    perturb: Option<SpecimenChange>,
    threads: usize,
) -> Result<Option<PairedResult>, GateError> {
    let Some(pd) = &gs.paired else {
        return Ok(None);
    };
    let mut base = Vec::new();
    for &seed in &pd.seeds {
        let sp_path = baseline::seed_dir(base_dir, "granshear", seed).join("specimen.json");
        if !sp_path.is_file() {
            return Err(GateError::Baseline {
                path: sp_path,
                message: format!(
                    "the paired transient of {} needs the stored specimen of seed {seed}; run `granshear gate accept --why \"...\"` to store it",
                    scene.name
                ),
            });
        }
        let samples = base_series
            .iter()
            .find(|(s, _)| *s == seed)
            .map(|(_, x)| *x)
            .ok_or_else(|| GateError::Baseline {
                path: base_dir.to_path_buf(),
                message: format!("no baseline series of paired seed {seed}"),
            })?;
        base.push((seed, Specimen::read(&sp_path)?, samples));
    }
    let mut current = Vec::new();
    let mut error = None;
    for (seed, sp, _) in &base {
        let mut sp = sp.clone();
        if let Some(f) = perturb {
            f(&mut sp, *seed);
        }
        let mut sc = seed_scene(scene, *seed, inject);
        sc.shear.strain = pd.to;
        match granshear_engine::shear(&sc, &sp, threads.max(1), false) {
            Ok((s, _)) => current.push(s),
            Err(e) => {
                error = Some(format!("seed {seed}: the paired run failed: {e}"));
                break;
            }
        }
    }
    let quantities = if error.is_none() {
        judge_paired(spec, pd, &current, &base, &mut error)
    } else {
        Vec::new()
    };
    let pass = error.is_none()
        && quantities
            .iter()
            .all(|q| !q.required || q.verdict == Verdict::Agree);
    Ok(Some(PairedResult {
        seeds: pd.seeds.clone(),
        from: pd.from,
        to: pd.to,
        rel: pd.rel,
        quantities,
        error,
        pass,
    }))
}

fn judge_paired(
    spec: &GateSpec,
    pd: &PairedSpec,
    current: &[Vec<Sample>],
    base: &[(u64, Specimen, &[Sample])],
    error: &mut Option<String>,
) -> Vec<QuantityResult> {
    let mut out = Vec::new();
    for name in &pd.quantities {
        let Some(q) = Quantity::from_name(name) else {
            continue;
        };
        let mc: Option<Vec<f64>> = current
            .iter()
            .map(|s| window_mean(s, q, pd.from, pd.to))
            .collect();
        let mo: Option<Vec<f64>> = base
            .iter()
            .map(|(_, _, s)| window_mean(s, q, pd.from, pd.to))
            .collect();
        let (Some(mc), Some(mo)) = (mc, mo) else {
            *error = Some(format!(
                "no samples of {name} in strain [{}, {}]",
                pd.from, pd.to
            ));
            continue;
        };
        let d: Vec<f64> = mc.iter().zip(&mo).map(|(a, b)| a - b).collect();
        let (Some(a), Some(b), Some(e)) = (
            ensemble_estimate(&mc),
            ensemble_estimate(&mo),
            ensemble_estimate(&d),
        ) else {
            continue;
        };
        let margin = pd.rel * b.mean.abs();
        let eq = tost_diff(e.mean, e.se, e.df, margin, spec.tolerances.alpha);
        out.push(QuantityResult {
            quantity: name.clone(),
            margin_from: "paired".into(),
            required: true,
            verdict: eq.verdict,
            current: a,
            other: b,
            equivalence: eq,
            paired: true,
        });
    }
    out
}
