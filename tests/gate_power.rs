//! Power of the physics gate, measured: each injected physics error makes `granshear gate`
//! fail against the committed baselines (reference/baselines/gate_dense and gate_gas, 8 and 16
//! seeds of N = 500, about 20 CPU-seconds per gate run), and the failing checks are named. Which
//! layer catches which fault is asserted: the steady statistics catch k_t x 1.2, e_n = 0.6 and
//! mu = 0.25 (the collisional gas scene's sliding fraction, and for mu also the dense scene's
//! sliding fraction, its p* at least not judged equal) and the missing Lees-Edwards velocity
//! shift; the missing tangent projection moves no steady mean beyond what the seeds resolve
//! and is caught by the paired transient (the dense scene's mu_eff among others) and the
//! short-horizon trajectory layer. Every
//! fault also fails the trajectory layer. The clean engine passes (it reproduces the accepted baselines).

use granshear_suite::gate::{run_gate, GateOptions, GateReport, GateSpec, Injection};
use std::path::Path;

fn gate(inject: Option<Injection>) -> GateReport {
    let g = GateSpec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate/gate.toml"))
        .unwrap();
    let work = tempfile::tempdir().unwrap();
    let mut opts = GateOptions::new(work.path().to_path_buf());
    opts.inject = inject;
    let r = run_gate(&g, &opts).unwrap();
    println!("{}", r.render_text());
    r
}

fn failures(r: &GateReport) -> Vec<String> {
    r.scenes.iter().flat_map(|s| s.failures.clone()).collect()
}

fn statistical(r: &GateReport) -> Vec<String> {
    failures(r)
        .into_iter()
        .filter(|f| f.starts_with("vs baseline:"))
        .collect()
}

fn caught(inject: Injection, by_statistics: bool) -> GateReport {
    let r = gate(Some(inject));
    assert!(!r.pass, "{} was not caught", inject.describe());
    let f = failures(&r);
    assert!(
        f.iter().any(|f| f.starts_with("trajectory:")),
        "{}: trajectory layer silent: {f:?}",
        inject.describe()
    );
    if by_statistics {
        assert!(
            !statistical(&r).is_empty(),
            "{}: no steady quantity failed: {f:?}",
            inject.describe()
        );
    }
    r
}

#[test]
fn clean_engine_passes_against_its_accepted_baseline() {
    let r = gate(None);
    assert!(r.pass, "{:?}", failures(&r));
}

#[test]
fn kt_times_1_2_is_caught_by_the_steady_state() {
    let r = caught(Injection::KtScale(1.2), true);
    let s = statistical(&r);
    assert!(s.iter().any(|f| f.contains("sliding differ")), "{s:?}");
}

#[test]
fn en_0_6_is_caught_by_the_steady_state() {
    let r = caught(Injection::En(0.6), true);
    let s = statistical(&r);
    assert!(s.iter().any(|f| f.contains("sliding differ")), "{s:?}");
}

#[test]
fn mu_0_25_is_caught_by_the_steady_state() {
    let r = caught(Injection::Mu(0.25), true);
    let s = statistical(&r);
    // the dense scene's p* moves by about 11-12 %: against the comparator's 10 % margin both
    // "differ" and "inconclusive" were seen (two engine builds); against the scene's own 12 %
    // (decks/gate/gate.toml, [scene.margins]) the committed seeds give -11.2 % with the 90 %
    // interval straddling the margin: not called equal
    assert!(
        s.iter()
            .any(|f| f.contains(" p differ") || f.contains(" p inconclusive")),
        "{s:?}"
    );
    assert!(s.iter().any(|f| f.contains("sliding differ")), "{s:?}");
}

#[test]
fn missing_tangent_projection_is_caught() {
    let r = caught(Injection::NoTangentProjection, false);
    let f = failures(&r);
    assert!(
        f.iter()
            .any(|f| f.starts_with("paired transient:") && f.contains("mu_eff")),
        "the paired transient did not see it: {f:?}"
    );
}

#[test]
fn missing_lees_edwards_velocity_shift_is_caught_by_the_steady_state() {
    caught(Injection::NoLeVelocityShift, true);
}
