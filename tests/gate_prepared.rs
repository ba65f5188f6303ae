//! The gate's prepared-state layer on the committed baselines (reference/baselines/gate_dense,
//! gate_gas): the current engine's preparations of the baselines' seeds pass against them (on
//! one thread they are the baselines' bits), and preparations with a preparation-only error
//! fail: the shear's friction in stage (ii) of the gas (its relaxation time), a compression
//! target 0.8 % low (the packing fraction, exactly), a relaxation that ignores its kinetic-energy
//! threshold (the relaxation's end in every seed). Preparations only, no shear: about
//! 10 CPU-seconds.

use granshear_compare::stats::Verdict;
use granshear_suite::gate::baseline::{self, PreparedState};
use granshear_suite::gate::check::{judge_prepared, PreparedResult};
use granshear_suite::gate::{GateSpec, Injection};
use std::path::Path;

fn spec() -> GateSpec {
    GateSpec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate/gate.toml")).unwrap()
}

/// The prepared layer of scene `i`: the current engine's preparations of the baseline's seeds
/// (with `inject`) against the baseline.
fn layer(g: &GateSpec, i: usize, inject: Option<Injection>) -> PreparedResult {
    let (gs, scene) = (&g.file.scene[i], &g.scenes[i]);
    let base = baseline::load(&g.baselines, &scene.name).unwrap().unwrap();
    let b = base.prepared().unwrap();
    let current: Vec<PreparedState> = gs
        .seeds
        .iter()
        .map(|&s| {
            let mut sc = scene.clone();
            sc.seed = s;
            if let Some(i) = inject {
                i.apply(&mut sc);
            }
            PreparedState::of_specimen(&granshear_engine::prepare(&sc, 1, false).unwrap())
        })
        .collect();
    let r = judge_prepared(g, gs, scene, &current, &b, String::new());
    println!("{} {:?}: {r:?}", scene.name, inject.map(|i| i.describe()));
    r
}

fn verdict(r: &PreparedResult, q: &str) -> Verdict {
    r.quantities
        .iter()
        .find(|x| x.quantity == q)
        .unwrap_or_else(|| panic!("{q} not judged: {r:?}"))
        .verdict
}

#[test]
fn baseline_prepared_states_are_read_from_every_source() {
    let g = spec();
    for (gs, scene) in g.file.scene.iter().zip(&g.scenes) {
        let base = baseline::load(&g.baselines, &scene.name).unwrap().unwrap();
        let b = base.prepared().unwrap();
        assert_eq!(b.len(), gs.seeds.len());
        // seeds 1-4 keep their specimen.json (exact), the others their run.json note
        assert!(b[..4]
            .iter()
            .all(|p| p.ke_final.is_some() && p.nu.is_some()));
        assert!(b[4..].iter().all(|p| p.ke_final.is_none()));
        // judged against itself: every statistical verdict agrees; as the current side, a
        // state read from a note lacks the packing fraction, which the exact check needs
        let own = judge_prepared(&g, gs, scene, &b, &b, String::new());
        assert!(
            own.quantities.iter().all(|q| q.verdict == Verdict::Agree),
            "{own:?}"
        );
        assert_eq!(own.exact_failures.len(), gs.seeds.len() - 4, "{own:?}");
        assert!(own
            .exact_failures
            .iter()
            .all(|f| f.contains("packing fraction reached is not known")));
    }
}

#[test]
fn the_current_engine_passes_and_the_gas_compressed_with_friction_fails() {
    let g = spec();
    let clean = layer(&g, 1, None);
    assert!(clean.pass, "{clean:?}");
    let r = layer(&g, 1, Some(Injection::PrepMu0AsMu));
    assert!(!r.pass);
    assert!(r.exact_failures.is_empty(), "{r:?}");
    assert_eq!(verdict(&r, "relax_time"), Verdict::Differ);
}

#[test]
fn the_dense_scene_passes_and_exact_checks_catch_a_wrong_target_and_an_ignored_threshold() {
    let g = spec();
    let clean = layer(&g, 0, None);
    assert!(clean.pass, "{clean:?}");
    let r = layer(&g, 0, Some(Injection::PrepNuScale(0.992)));
    assert!(!r.pass);
    assert_eq!(r.exact_failures.len(), 8, "{r:?}");
    assert!(r
        .exact_failures
        .iter()
        .all(|f| f.contains("packing fraction reached")));
    let r = layer(&g, 0, Some(Injection::PrepNoRelaxThreshold));
    assert_eq!(r.exact_failures.len(), 1, "{r:?}");
    assert!(r.exact_failures[0].contains("did not end by ke_threshold in 8 of the 8 seeds"));
}
