//! The gate's short-horizon trajectory layer: from the baseline's stored specimen, a benign
//! change (a round-off-sized perturbation, another thread count) stays far inside the tolerance,
//! while every injected physics error leaves it. Fast: a few hundred steps of N = 500.

mod common;

use granshear_series::Specimen;
use granshear_suite::gate::baseline;
use granshear_suite::gate::check::check_trajectory;
use granshear_suite::gate::{GateSpec, Injection};
use std::path::Path;

fn spec() -> GateSpec {
    GateSpec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate/gate.toml")).unwrap()
}

fn base_samples(g: &GateSpec) -> Vec<granshear_series::Sample> {
    let dir = baseline::seed_dir(
        &baseline::scene_dir(&g.baselines, &g.scenes[0].name),
        "granshear",
        g.file.trajectory.seed,
    );
    granshear_series::read_series(&dir.join("series.csv")).unwrap()
}

/// Perturb every position by up to +-eps/2 (in d), deterministically: a stand-in for a benign
/// change of round-off (another summation order, another compiler).
fn perturb(eps: f64) -> impl Fn(&mut Specimen) {
    move |sp: &mut Specimen| common::perturb_from(sp, eps, 0)
}

fn faults() -> [Injection; 5] {
    [
        Injection::KtScale(1.2),
        Injection::En(0.6),
        Injection::Mu(0.25),
        Injection::NoTangentProjection,
        Injection::NoLeVelocityShift,
    ]
}

#[test]
fn benign_perturbation_stays_inside_and_every_fault_leaves_the_tolerance() {
    let g = spec();
    let b = base_samples(&g);
    let sdir = baseline::scene_dir(&g.baselines, &g.scenes[0].name);
    let tol = g.file.trajectory.rel_tol;
    let max = |r: &granshear_suite::gate::check::TrajectoryResult| {
        r.quantities
            .iter()
            .map(|q| q.max_rel_dev)
            .fold(0.0, f64::max)
    };
    let clean = check_trajectory(&g, &g.scenes[0], &sdir, &b, None, None).unwrap();
    println!(
        "clean: max rel dev {:.2e} over {} samples",
        max(&clean),
        clean.samples
    );
    assert!(clean.pass && clean.samples >= 10, "{clean:?}");
    let p = perturb(1e-13);
    let r = check_trajectory(&g, &g.scenes[0], &sdir, &b, None, Some(&p)).unwrap();
    println!(
        "positions perturbed by 1e-13 d: max rel dev {:.2e} (tol {tol:.0e})",
        max(&r)
    );
    assert!(
        r.pass && max(&r) < tol * 1e-3,
        "benign perturbation grew to {:.2e}",
        max(&r)
    );
    for inj in faults() {
        let r = check_trajectory(&g, &g.scenes[0], &sdir, &b, Some(inj), None).unwrap();
        println!("{:24} max rel dev {:.2e}", inj.describe(), max(&r));
        assert!(
            !r.pass,
            "{} not caught by the trajectory layer: {r:?}",
            inj.describe()
        );
        assert!(
            max(&r) > 10.0 * tol,
            "{}: {:.2e} is too close to the tolerance",
            inj.describe(),
            max(&r)
        );
    }
}

/// The table behind the tolerance in decks/gate/gate.toml (run by hand, a few seconds):
/// `cargo test --release --test gate_trajectory -- --ignored --nocapture`.
#[test]
#[ignore]
fn horizon_growth_table() {
    let mut g = spec();
    let b = base_samples(&g);
    let sdir = baseline::scene_dir(&g.baselines, &g.scenes[0].name);
    for steps in [150u64, 300, 600, 1200, 2400] {
        g.file.trajectory.steps = steps;
        let row = |label: &str, inj: Option<Injection>, p: Option<&dyn Fn(&mut Specimen)>| {
            let r = check_trajectory(&g, &g.scenes[0], &sdir, &b, inj, p).unwrap();
            let m = r
                .quantities
                .iter()
                .map(|q| q.max_rel_dev)
                .fold(0.0, f64::max);
            println!("steps {steps:5} {label:24} max rel dev {m:.2e}");
        };
        let p = perturb(1e-13);
        row("positions +-1e-13 d", None, Some(&p));
        for inj in faults() {
            row(&inj.describe(), Some(inj), None);
        }
    }
}
