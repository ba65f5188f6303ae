//! The gate's paired transient (`[scene.paired]` in decks/gate/gate.toml): from the baseline's
//! stored specimens, a change of round-off only (every position moved by up to 1e-13 d, two
//! threads instead of one) stays far inside the 0.1 % margin, while the two mutants that the
//! steady means do not catch (no spring rotation, dashpots on m) leave it. Fast: four runs of
//! strain 0.2 per check, N = 500.

use granshear_compare::stats::Verdict;
use granshear_series::{Sample, Specimen};
use granshear_suite::gate::baseline;
use granshear_suite::gate::check::{check_paired, PairedResult, SpecimenChange};
use granshear_suite::gate::{GateSpec, Injection};
use std::path::Path;

fn spec() -> GateSpec {
    GateSpec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate/gate.toml")).unwrap()
}

fn perturb(sp: &mut Specimen, seed: u64) {
    let mut k = seed | 1;
    for v in sp.pos.iter_mut() {
        for c in v.iter_mut() {
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *c += 1e-13 * ((k >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        }
    }
}

fn paired(
    g: &GateSpec,
    scene: &str,
    inject: Option<Injection>,
    p: Option<SpecimenChange>,
    threads: usize,
) -> PairedResult {
    let i = g.scenes.iter().position(|s| s.name == scene).unwrap();
    let sdir = baseline::scene_dir(&g.baselines, scene);
    let gs = &g.file.scene[i];
    let series: Vec<(u64, Vec<Sample>)> = gs
        .paired
        .as_ref()
        .unwrap()
        .seeds
        .iter()
        .map(|&s| {
            let d = baseline::seed_dir(&sdir, "granshear", s);
            (
                s,
                granshear_series::read_series(&d.join("series.csv")).unwrap(),
            )
        })
        .collect();
    let series: Vec<(u64, &[Sample])> = series.iter().map(|(s, x)| (*s, x.as_slice())).collect();
    check_paired(g, gs, &g.scenes[i], &sdir, &series, inject, p, threads)
        .unwrap()
        .expect("the gate scene has a paired transient")
}

/// Largest |diff| + half-width of the 90 % interval, in units of the margin.
fn worst(r: &PairedResult) -> f64 {
    r.quantities
        .iter()
        .map(|q| {
            let e = &q.equivalence;
            e.ci_lo.abs().max(e.ci_hi.abs()) / e.margin
        })
        .fold(0.0, f64::max)
}

#[test]
fn round_off_stays_inside_and_the_weak_mutants_leave_the_paired_transient() {
    let g = spec();
    for scene in ["gate_dense", "gate_gas"] {
        let r = paired(&g, scene, None, Some(&perturb), 2);
        println!(
            "{scene}: positions +-1e-13 d, 2 threads: worst {:.1e} margins",
            worst(&r)
        );
        assert!(r.pass && r.error.is_none(), "{scene}: {r:?}");
        assert!(
            worst(&r) < 1e-3,
            "{scene}: round-off reached {:.1e} margins",
            worst(&r)
        );
    }
    for (scene, inj) in [
        ("gate_dense", Injection::NoTangentProjection),
        ("gate_dense", Injection::WrongEffectiveMass),
        ("gate_gas", Injection::WrongEffectiveMass),
    ] {
        let r = paired(&g, scene, Some(inj), None, 1);
        let failing: Vec<String> = r
            .quantities
            .iter()
            .filter(|q| q.verdict != Verdict::Agree)
            .map(|q| format!("{} {:+.2e}", q.quantity, q.equivalence.diff / q.other.mean))
            .collect();
        println!("{scene}: {}: {}", inj.describe(), failing.join(", "));
        assert!(!r.pass, "{scene}: {} not caught: {r:?}", inj.describe());
    }
}
