//! The N = 2000 checks against the paper, too long for CI (minutes each in release): run by hand
//! with `cargo test -p granshear-engine --release --test paper_by_hand -- --ignored --nocapture`.
//! The figures they printed are quoted in the engine's report.

use granshear_engine::{prepare, shear};
use granshear_scene::Scene;
use granshear_series::{window_stats, Quantity};
use std::path::Path;

fn deck(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../decks/paper")
        .join(format!("{name}.toml"));
    Scene::load(&p).unwrap()
}

#[test]
#[ignore]
fn table_1_specimens_n2000() {
    for (name, paper) in [
        ("packing_nu059_r1e-3", Some((4.54, 1.85e-3))),
        ("packing_nu060_r1e-3", Some((4.73, 2.05e-3))),
        ("packing_nu062_r1e-3", Some((5.75, 2.12e-3))),
        ("gas_nu059_r1e-3", None),
        ("gas_nu060_r1e-3", None),
        ("gas_nu062_r1e-3", None),
    ] {
        let sp = prepare(&deck(name), 1, false).unwrap();
        eprintln!(
            "{name}: Z0 = {:.3}, p0* = {:.3e} (paper {paper:?}), KE/N = {:.1e}, {:.0} s",
            sp.z0, sp.p0, sp.ke_final, sp.wall_time_s
        );
        match paper {
            // The decks use the paper's mu0; with it this preparation gives p0* 1.7-2.6 times
            // the table and Z0 0.15-0.5 above it at N = 2000 (PROTOCOL.md), as LAMMPS does from
            // the same gas (reference/table1b/README.md): p0* within a factor 3 of the table and
            // Z0 within 0.6 of it.
            Some((z0, p0)) => assert!(
                sp.p0 > 0.5 * p0 && sp.p0 < 3.0 * p0 && (sp.z0 - z0).abs() < 0.6,
                "{name}: Z0 {}, p0* {:.3e} not near the table ({z0}, {p0:.3e})",
                sp.z0,
                sp.p0
            ),
            None => assert!(sp.z0 < 0.1 && sp.p0.abs() < 1e-6, "{name} is not a gas"),
        }
    }
}

/// Median over steady windows (strain >= 0.3) of sigma_p / p.
fn steady_rel_sigma_p(name: &str) -> f64 {
    let sc = deck(name);
    let sp = prepare(&sc, 1, false).unwrap();
    let (samples, _) = shear(&sc, &sp, 1, false).unwrap();
    let mut v: Vec<f64> = window_stats(&samples, Quantity::P, sc.shear.window)
        .into_iter()
        .filter(|w| w.strain_lo >= 0.3 && w.rel_sigma.is_finite())
        .map(|w| w.rel_sigma)
        .collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

#[test]
#[ignore]
fn solid_and_fluid_fluctuations_section_3_2_1() {
    let solid = steady_rel_sigma_p("gas_nu062_r1e-3");
    let fluid = steady_rel_sigma_p("gas_nu059_r1e-3");
    eprintln!(
        "sigma_p/p: nu = 0.62 {solid:.3e}, nu = 0.59 {fluid:.3e}, ratio {:.1}",
        fluid / solid
    );
    assert!(fluid / solid > 10.0);
}
