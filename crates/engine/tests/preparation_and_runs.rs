//! Preparation outcomes (packings vs gases, Table 1 of the paper, at N = 500), determinism for a
//! given thread count, the walls driver, and the run outputs.

use granshear_engine::{prepare, run, shear, RunOptions};
use granshear_scene::Scene;
use std::path::Path;

fn deck(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../decks/small")
        .join(format!("{name}.toml"));
    Scene::load(&p).unwrap()
}

#[test]
fn packing_at_062_and_gas_at_062_as_in_table_1() {
    // Table 1(b): nu = 0.62, nu0 = 0.58, mu0 = 0.1 -> Z0 = 5.75, p0* = 2.12e-3 (N = 2000 in the
    // paper; here N = 500 with a 19x faster compression, so only the regime is checked).
    // compression over 1000 t* instead of the deck's 3000 to keep the test short
    let mut sc = deck("small_packing_nu062_r1e-3");
    sc.preparation.compression_time = 1000.0;
    let sp = prepare(&sc, 1, false).unwrap();
    eprintln!(
        "packing 0.62: Z0 = {:.3}, p0* = {:.3e}, KE/N = {:.2e}",
        sp.z0, sp.p0, sp.ke_final
    );
    assert!(sp.z0 > 5.0 && sp.z0 < 6.5, "Z0 {}", sp.z0);
    assert!(sp.p0 > 1e-3 && sp.p0 < 5e-3, "p0 {}", sp.p0);
    assert!(!sp.contacts.is_empty());
    // Table 1(a): same nu, frictionless compression -> athermal gas, Z0 = 0, p0 = 0.
    let mut sc = deck("small_gas_nu062_r1e-3");
    sc.preparation.compression_time = 1000.0;
    let sp = prepare(&sc, 1, false).unwrap();
    eprintln!(
        "gas 0.62: Z0 = {:.3}, p0* = {:.3e}, KE/N = {:.2e}",
        sp.z0, sp.p0, sp.ke_final
    );
    assert!(sp.z0 < 0.05, "Z0 {}", sp.z0);
    assert!(sp.p0.abs() < 1e-6, "p0 {}", sp.p0);
}

#[test]
fn same_seed_and_threads_give_the_same_bits() {
    let mut sc = deck("small_gas_nu059_r1e-3");
    sc.preparation.compression_time = 200.0;
    sc.preparation.max_relax_time = 200.0;
    sc.shear.strain = 0.05;
    sc.shear.rate = 1e-2;
    let run_with = |threads: usize| {
        let sp = prepare(&sc, threads, false).unwrap();
        let (samples, _) = shear(&sc, &sp, threads, false).unwrap();
        (sp, samples)
    };
    let (a_sp, a) = run_with(2);
    let (b_sp, b) = run_with(2);
    assert_eq!(a_sp.pos, b_sp.pos);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.p.to_bits(), y.p.to_bits());
        assert_eq!(x.z.to_bits(), y.z.to_bits());
        assert_eq!(x.temp.to_bits(), y.temp.to_bits());
    }
    // one thread: the same physics (sums in another order, so not bit-identical)
    let (_, c) = run_with(1);
    let (pa, pc) = (a.last().unwrap().p, c.last().unwrap().p);
    eprintln!("p after shear: 2 threads {pa:.6e}, 1 thread {pc:.6e}");
    assert!(pa > 0.0 && pc > 0.0);
}

#[test]
fn walls_driver_runs_and_measures_the_centre() {
    let mut sc = deck("small_gas_nu060_r1e-3_walls");
    sc.preparation.compression_time = 300.0;
    sc.preparation.max_relax_time = 300.0;
    sc.shear.rate = 1e-2;
    sc.shear.strain = 0.3;
    let sp = prepare(&sc, 1, false).unwrap();
    let (samples, meta) = shear(&sc, &sp, 1, false).unwrap();
    assert_eq!(meta.driver, "walls");
    let last = samples.last().unwrap();
    eprintln!(
        "walls: strain {:.3} Z {:.3} p* {:.3e} T* {:.3e} sxz/p {:.3}",
        last.strain,
        last.z,
        last.p,
        last.temp,
        last.sxz / last.p
    );
    assert!(last.p > 0.0 && last.temp > 0.0);
    // the walls drag the sample: shear stress opposes the imposed shear (compression positive)
    let mean_ratio: f64 = samples[samples.len() / 2..]
        .iter()
        .map(|s| s.sxz / s.p)
        .sum::<f64>()
        / (samples.len() - samples.len() / 2) as f64;
    assert!(mean_ratio < -0.05, "sxz/p {mean_ratio}");
}

#[test]
fn run_writes_every_output_and_reuses_a_specimen() {
    let mut sc = deck("small_packing_nu059_r1e-3");
    sc.preparation.compression_time = 200.0;
    sc.preparation.max_relax_time = 200.0;
    sc.shear.strain = 0.02;
    sc.shear.rate = 1e-2;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r1");
    let meta = run(
        &sc,
        &RunOptions {
            out: out.clone(),
            dump: true,
            ..Default::default()
        },
    )
    .unwrap();
    for f in [
        "series.csv",
        "run.json",
        "windows.csv",
        "specimen.json",
        "dump.lammpstrj",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let r = granshear_series::read_run(&out).unwrap();
    let m = r.meta.unwrap();
    assert_eq!(m.code, "granshear");
    assert!(m.complete && m.particle_steps_per_s > 0.0);
    let every = sc.derived().sample_every;
    let expect = meta.steps / every + 1 + u64::from(!meta.steps.is_multiple_of(every));
    assert_eq!(
        r.samples.len() as u64,
        expect,
        "a sample every {every} steps and at the end"
    );
    let dump = std::fs::read_to_string(out.join("dump.lammpstrj")).unwrap();
    assert!(dump.starts_with("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n500\n"));
    // reuse the specimen: same series
    let out2 = dir.path().join("r2");
    run(
        &sc,
        &RunOptions {
            out: out2.clone(),
            specimen: Some(out.join("specimen.json")),
            ..Default::default()
        },
    )
    .unwrap();
    let r2 = granshear_series::read_run(&out2).unwrap();
    assert_eq!(r.samples.len(), r2.samples.len());
    let (a, b) = (r.samples.last().unwrap(), r2.samples.last().unwrap());
    assert!((a.p - b.p).abs() <= 1e-9 * a.p.abs(), "{} vs {}", a.p, b.p);
}

#[test]
fn blow_up_stops_with_step_and_cause_and_writes_partial_series() {
    let mut sc = deck("small_packing_nu062_r1e-3");
    sc.preparation.compression_time = 200.0;
    sc.preparation.max_relax_time = 100.0;
    let sp = prepare(&sc, 1, false).unwrap();
    // an absurd rate crushes the soft spheres within a few samples
    sc.shear.rate = 0.5;
    sc.shear.strain = 5.0;
    let dir = tempfile::tempdir().unwrap();
    let spf = dir.path().join("sp.json");
    sp.write(&spf).unwrap();
    let out = dir.path().join("boom");
    let e = run(
        &sc,
        &RunOptions {
            out: out.clone(),
            specimen: Some(spf),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    eprintln!("{e}");
    assert!(e.contains("blew up") && e.contains("step"), "{e}");
    let r = granshear_series::read_run(&out).unwrap();
    assert!(!r.meta.unwrap().complete);
}
