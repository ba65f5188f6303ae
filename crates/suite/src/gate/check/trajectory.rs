//! The trajectory layer: the baseline's specimen re-sheared and compared sample by sample
//! with the baseline series ([`check_trajectory`]).

use super::*;

/// Re-shear the stored specimen for the horizon and compare with the baseline series.
pub fn check_trajectory(
    spec: &GateSpec,
    scene: &Scene,
    base_dir: &Path,
    base_samples: &[Sample],
    inject: Option<Injection>,
    perturb: Option<&dyn Fn(&mut Specimen)>,
) -> Result<TrajectoryResult, GateError> {
    check_trajectory_on(spec, scene, base_dir, base_samples, inject, perturb, 1)
}

/// [`check_trajectory`] with the horizon run on `threads` threads.
pub fn check_trajectory_on(
    spec: &GateSpec,
    scene: &Scene,
    base_dir: &Path,
    base_samples: &[Sample],
    inject: Option<Injection>,
    perturb: Option<&dyn Fn(&mut Specimen)>,
    threads: usize,
) -> Result<TrajectoryResult, GateError> {
    let t = &spec.file.trajectory;
    let sp_path = baseline::seed_dir(base_dir, "granshear", t.seed).join("specimen.json");
    let mut sp = Specimen::read(&sp_path)?;
    if let Some(f) = perturb {
        f(&mut sp);
    }
    let mut sc = seed_scene(scene, t.seed, inject);
    let d = sc.derived();
    if d.rate > 0.0 {
        sc.shear.strain = t.steps as f64 * d.rate * d.dt;
    }
    let fail = |note: String| TrajectoryResult {
        seed: t.seed,
        steps: t.steps,
        samples: 0,
        rel_tol: t.rel_tol,
        quantities: Vec::new(),
        pass: false,
        note,
    };
    let samples = match granshear_engine::shear(&sc, &sp, threads.max(1), false) {
        Ok((s, _)) => s,
        Err(e) => return Ok(fail(format!("the horizon run failed: {e}"))),
    };
    let pairs: Vec<(&Sample, &Sample)> = samples
        .iter()
        .filter(|s| s.step <= t.steps)
        .filter_map(|a| {
            base_samples
                .binary_search_by_key(&a.step, |b| b.step)
                .ok()
                .map(|k| (a, &base_samples[k]))
        })
        .collect();
    if pairs.len() < 3 {
        return Ok(fail(format!(
            "only {} samples at common steps within {} steps (the time step or the sampling changed)",
            pairs.len(),
            t.steps
        )));
    }
    let mut qs = Vec::new();
    for name in &t.quantities {
        let Some(q) = Quantity::from_name(name) else {
            continue;
        };
        let scale = pairs
            .iter()
            .map(|(_, b)| q.of(b).abs())
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let mut worst = (0.0f64, 0u64);
        for (a, b) in &pairs {
            let (x, y) = (q.of(a), q.of(b));
            if !x.is_finite() && !y.is_finite() {
                continue;
            }
            let dev = if !(x.is_finite() && y.is_finite()) {
                f64::INFINITY
            } else if scale > 0.0 {
                (x - y).abs() / scale
            } else {
                (x - y).abs()
            };
            if dev > worst.0 || dev.is_nan() {
                worst = (dev, a.step);
            }
        }
        qs.push(TrajectoryQuantity {
            quantity: name.clone(),
            max_rel_dev: worst.0,
            at_step: worst.1,
        });
    }
    let pass = qs.iter().all(|q| q.max_rel_dev <= t.rel_tol);
    Ok(TrajectoryResult {
        seed: t.seed,
        steps: t.steps,
        samples: pairs.len(),
        rel_tol: t.rel_tol,
        quantities: qs,
        pass,
        note: String::new(),
    })
}
