//! The prepared-state layer ([`judge_prepared`]): the current engine's prepared specimens of a
//! scene's seeds (stages (i)-(iii), re-run by every gate run) against the baseline's.
//!
//! Exact checks, which a correct engine passes whatever its seeds and bits:
//! * the packing fraction of every current specimen (sum of pi d^3 / 6 over the box volume) is
//!   the scene's `preparation.nu` to [`NU_REL_TOL`];
//! * stages (i) and (ii) last what the baseline's same seed lasted (the schedule the scene
//!   fixes), to [`STAGE_REL_TOL`];
//! * the relaxation ends by its `ke_threshold` (before `max_relax_time`) in more than half the
//!   seeds whose baseline relaxation did (a correct engine's dense packing now and then keeps
//!   moving past `max_relax_time`: one seed is a note, not a failure).
//!
//! Statistical checks (the scene's `[scene.prepared]` margins): Z0, p0* and the relaxation time
//! per seed, TOST at the comparator's alpha as the steady means (seed-paired when both sides
//! hold the same seeds, else Welch; "inconclusive" fails).

use super::judge::ensemble_estimate;
use super::*;
use crate::gate::baseline::PreparedState;
use granshear_compare::stats::welch_df;

/// Largest accepted |nu reached / preparation.nu - 1| (round-off of the box length is ~1e-16).
pub const NU_REL_TOL: f64 = 1e-9;
/// Largest accepted relative difference of the stage (i) and (ii) durations from the baseline's.
pub const STAGE_REL_TOL: f64 = 1e-9;

/// The prepared-state layer of one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreparedResult {
    /// Seeds of the current side.
    pub seeds: Vec<u64>,
    /// Where the baseline's prepared states were read from (PROVENANCE.json, specimen.json,
    /// run.json notes), with the count of each.
    pub baseline_source: String,
    /// Exact checks that failed (empty when all hold).
    pub exact_failures: Vec<String>,
    /// How many exact checks were made.
    pub exact_checks: usize,
    /// Observations that do not fail the layer (a single seed whose relaxation ran to
    /// max_relax_time).
    #[serde(default)]
    pub notes: Vec<String>,
    /// One verdict per quantity of `[scene.prepared]`.
    pub quantities: Vec<QuantityResult>,
    pub pass: bool,
}

fn value(p: &PreparedState, q: &str) -> f64 {
    match q {
        "z0" => p.z0,
        "p0" => p.p0,
        "relax_time" => p.stage_times[2],
        _ => f64::NAN,
    }
}

/// Whether the relaxation of `p` ended by the scene's `ke_threshold`: before `max_relax_time`
/// and, when the final kinetic energy is recorded, below the threshold.
pub fn relaxed_by_threshold(scene: &Scene, p: &PreparedState) -> bool {
    let pr = &scene.preparation;
    p.stage_times[2] < pr.max_relax_time * (1.0 - 1e-12)
        && p.ke_final.is_none_or(|ke| ke < pr.ke_threshold)
}

/// Judge the prepared states `current` (the current engine's, of `scene` as the gate file
/// gives it: no injection) against `base` (the baseline's).
pub fn judge_prepared(
    spec: &GateSpec,
    gs: &GateScene,
    scene: &Scene,
    current: &[PreparedState],
    base: &[PreparedState],
    baseline_source: String,
) -> PreparedResult {
    let mut exact_failures = Vec::new();
    let mut exact_checks = 0;
    let mut notes = Vec::new();
    let (mut relaxed_before, mut not_relaxed) = (0, Vec::new());
    let nu = scene.preparation.nu;
    for c in current {
        let by_seed = base.iter().find(|b| b.seed == c.seed);
        exact_checks += 1;
        match c.nu {
            Some(v) if ((v - nu) / nu).abs() <= NU_REL_TOL => {}
            Some(v) => exact_failures.push(format!(
                "seed {}: packing fraction reached {v:.9} is not the scene's preparation.nu = {nu} (allowed relative difference {NU_REL_TOL:.0e})",
                c.seed
            )),
            None => exact_failures.push(format!(
                "seed {}: the packing fraction reached is not known",
                c.seed
            )),
        }
        let Some(b) = by_seed else { continue };
        for (k, stage) in ["(i)", "(ii)"].iter().enumerate() {
            exact_checks += 1;
            let (x, y) = (c.stage_times[k], b.stage_times[k]);
            let close = ((x - y) / y).abs() <= STAGE_REL_TOL;
            if !close {
                exact_failures.push(format!(
                    "seed {}: stage {stage} lasted t* = {x}, the baseline's {y} (allowed relative difference {STAGE_REL_TOL:.0e})",
                    c.seed
                ));
            }
        }
        if relaxed_by_threshold(scene, b) {
            relaxed_before += 1;
            if !relaxed_by_threshold(scene, c) {
                not_relaxed.push(format!(
                    "seed {}: the relaxation did not end by ke_threshold = {:e} (t* = {}, final KE/N = {}), the baseline's did (t* = {})",
                    c.seed,
                    scene.preparation.ke_threshold,
                    c.stage_times[2],
                    c.ke_final.map(|k| format!("{k:.3e}")).unwrap_or_else(|| "?".into()),
                    b.stage_times[2]
                ));
            }
        }
    }
    // A correct engine's dense packing now and then keeps moving past max_relax_time (one
    // seed in 288 two-thread preparations, docs/MUTANTS.md): one such seed is a note; a
    // relaxation that does not end by its threshold in half the seeds or more fails.
    if relaxed_before > 0 {
        exact_checks += 1;
        if 2 * not_relaxed.len() >= relaxed_before {
            exact_failures.push(format!(
                "the relaxation did not end by ke_threshold in {} of the {relaxed_before} seeds whose baseline relaxation did (allowed fewer than half): {}",
                not_relaxed.len(),
                not_relaxed.join("; ")
            ));
        } else {
            notes.extend(not_relaxed);
        }
    }
    let mut quantities = Vec::new();
    for (name, margin) in &gs.prepared {
        let mc: Vec<f64> = current.iter().map(|p| value(p, name)).collect();
        let mo: Vec<f64> = base.iter().map(|p| value(p, name)).collect();
        let (Some(a), Some(b)) = (ensemble_estimate(&mc), ensemble_estimate(&mo)) else {
            continue;
        };
        let m = margin.at(0.5 * (a.mean + b.mean));
        let pairs = seed_pairs(current, base);
        let e = match &pairs {
            Some(pairs) => {
                let d: Vec<f64> = pairs.iter().map(|&(i, j)| mc[i] - mo[j]).collect();
                match ensemble_estimate(&d) {
                    Some(e) => tost_diff(e.mean, e.se, e.df, m, spec.tolerances.alpha),
                    None => tost(&a, &b, m, spec.tolerances.alpha),
                }
            }
            None => {
                let se = (a.se * a.se + b.se * b.se).sqrt();
                tost_diff(
                    a.mean - b.mean,
                    se,
                    welch_df(&a, &b),
                    m,
                    spec.tolerances.alpha,
                )
            }
        };
        quantities.push(QuantityResult {
            quantity: name.clone(),
            margin_from: "prepared".into(),
            required: margin.required,
            verdict: e.verdict,
            current: a,
            other: b,
            equivalence: e,
            paired: pairs.is_some(),
        });
    }
    let pass = exact_failures.is_empty()
        && quantities
            .iter()
            .all(|q| !q.required || q.verdict == Verdict::Agree);
    PreparedResult {
        seeds: current.iter().map(|p| p.seed).collect(),
        baseline_source,
        exact_failures,
        exact_checks,
        notes,
        quantities,
        pass,
    }
}

/// Index pairs (current, base) of the same seed, when both sides hold the same >= 3 distinct
/// seeds (the comparator's rule, [`granshear_compare::pairs_by_seed`]).
fn seed_pairs(a: &[PreparedState], b: &[PreparedState]) -> Option<Vec<(usize, usize)>> {
    let seeds = |s: &[PreparedState]| s.iter().map(|p| p.seed).collect::<Vec<_>>();
    granshear_compare::pairs_by_seed(&seeds(a), &seeds(b))
}

/// The prepared state of each current run directory (its `specimen.json`, which `granshear
/// run` writes beside the series).
pub fn current_prepared(dirs: &[(u64, PathBuf)]) -> Result<Vec<PreparedState>, GateError> {
    dirs.iter()
        .map(|(seed, d)| {
            let sp = Specimen::read(&d.join("specimen.json"))?;
            let mut p = PreparedState::of_specimen(&sp);
            p.seed = *seed;
            Ok(p)
        })
        .collect()
}

/// The prepared-state layer of a scene: the current runs' specimens against the baseline's
/// prepared states ([`Baseline::prepared`]).
pub fn check_prepared(
    spec: &GateSpec,
    gs: &GateScene,
    scene: &Scene,
    base: &Baseline,
    dirs: &[(u64, PathBuf)],
) -> Result<PreparedResult, GateError> {
    let current = current_prepared(dirs)?;
    let b = base.prepared()?;
    let (mut prov, mut spec_files, mut notes) = (0, 0, 0);
    for r in &base.provenance.granshear.runs {
        if r.prepared.is_some() {
            prov += 1;
        } else if baseline::seed_dir(&base.dir, "granshear", r.seed)
            .join("specimen.json")
            .is_file()
        {
            spec_files += 1;
        } else {
            notes += 1;
        }
    }
    let source = [
        (prov, "PROVENANCE.json"),
        (spec_files, "specimen.json"),
        (notes, "run.json notes"),
    ]
    .iter()
    .filter(|(n, _)| *n > 0)
    .map(|(n, s)| format!("{s} ({n})"))
    .collect::<Vec<_>>()
    .join(", ");
    Ok(judge_prepared(spec, gs, scene, &current, &b, source))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn states(v: &[(f64, f64, f64)], seed0: u64) -> Vec<PreparedState> {
        v.iter()
            .enumerate()
            .map(|(k, &(z0, p0, t3))| PreparedState {
                seed: seed0 + k as u64,
                z0,
                p0,
                ke_final: Some(5e-13),
                stage_times: [20.0, 300.0, t3],
                nu: Some(0.62),
            })
            .collect()
    }

    #[test]
    fn exact_checks_and_margins() {
        let spec = GateSpec::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../decks/gate/gate.toml"),
        )
        .unwrap();
        let (gs, scene) = (&spec.file.scene[0], &spec.scenes[0]);
        assert!(gs.prepared.contains_key("z0"), "{:?}", gs.prepared);
        let base = states(
            &[
                (5.70, 0.0120, 120.0),
                (5.75, 0.0115, 125.0),
                (5.80, 0.0125, 130.0),
                (5.72, 0.0118, 118.0),
            ],
            1,
        );
        let same = judge_prepared(&spec, gs, scene, &base, &base, String::new());
        assert!(same.pass, "{same:?}");
        assert!(same.quantities.iter().all(|q| q.paired));
        // Z0 20 % high in every seed: far outside its margin
        let mut high = base.clone();
        for p in &mut high {
            p.z0 *= 1.2;
        }
        let r = judge_prepared(&spec, gs, scene, &high, &base, String::new());
        let z = r.quantities.iter().find(|q| q.quantity == "z0").unwrap();
        assert_eq!(z.verdict, Verdict::Differ, "{z:?}");
        assert!(!r.pass && r.exact_failures.is_empty());
        // a packing fraction off by 1e-6, a stage (ii) of another length: each an exact
        // failure; one relaxation that ran to max_relax_time: a note
        let mut off = base.clone();
        off[0].nu = Some(0.62 * (1.0 + 1e-6));
        off[1].stage_times[1] = 299.0;
        off[2].ke_final = Some(2e-12);
        off[2].stage_times[2] = scene.preparation.max_relax_time;
        let r = judge_prepared(&spec, gs, scene, &off, &base, String::new());
        assert_eq!(r.exact_failures.len(), 2, "{:?}", r.exact_failures);
        assert!(r.exact_failures[0].contains("packing fraction reached"));
        assert!(r.exact_failures[1].contains("stage (ii) lasted"));
        assert!(r.notes.len() == 1 && r.notes[0].contains("did not end by ke_threshold"));
        assert!(!r.pass);
        // two of four: a failure
        let mut slow = base.clone();
        for p in &mut slow[..2] {
            p.stage_times[2] = scene.preparation.max_relax_time;
        }
        let r = judge_prepared(&spec, gs, scene, &slow, &base, String::new());
        assert_eq!(r.exact_failures.len(), 1, "{:?}", r.exact_failures);
        assert!(r.exact_failures[0].contains("in 2 of the 4 seeds"));
        // other seeds: Welch
        let other = states(
            &[
                (5.71, 0.0121, 121.0),
                (5.76, 0.0116, 124.0),
                (5.79, 0.0124, 131.0),
                (5.73, 0.0119, 119.0),
            ],
            101,
        );
        let r = judge_prepared(&spec, gs, scene, &other, &base, String::new());
        assert!(r.quantities.iter().all(|q| !q.paired), "{r:?}");
    }

    #[test]
    fn notes_of_a_run_json_parse() {
        let n = vec![
            "neighbour list builds: 83".to_string(),
            "prepared in 0.3 s: Z0 = 5.8880, p0* = 1.3046e-2, stage times t* = [20.027923551042683, 300.03058980423066, 127.80338938064394]".to_string(),
        ];
        let p = PreparedState::from_notes(1, &n).unwrap();
        assert_eq!((p.z0, p.p0), (5.888, 1.3046e-2));
        assert_eq!(p.stage_times[2], 127.80338938064394);
        assert!(p.ke_final.is_none() && p.nu.is_none());
        assert!(PreparedState::from_notes(1, &n[..1]).is_none());
    }
}
