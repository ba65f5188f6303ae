//! The fluid branch (nu = 0.58 < nu_c, mu = 0.3) of granshear against LAMMPS, Lees-Edwards.
//!
//! Last session's ci tier found granshear's steady Z 18.5 % and p* 54 % above LAMMPS's on one
//! specimen (scene `ci_le_nu058`, N = 1000, strain 2). The investigation (crates/peers/PEERS.md,
//! section "The fluid at nu = 0.58") found no physics difference: the observables agree on one
//! identical state, the velocity profiles agree, and over seed ensembles the gap is within the
//! run-to-run scatter of a near-critical fluid whose Z and p* wander between clusters. This file
//! keeps the two checks that need no long runs in CI and the ensemble as a by-hand test:
//! * [`identical_mid_shear_fluid_state_measures_the_same`] (CI): a fluid state taken mid-shear
//!   (many contacts, some across the sheared boundary, Lees-Edwards offset past L/2) measured
//!   by both codes: Z, contacts, p*, T*, kinetic energy to rounding. It also covers the deck fix
//!   this investigation found: LAMMPS refused such a specimen ("Triclinic box skew is too large").
//! * [`fluid_seed_ensemble_agrees`] (by hand): seeds of the ci scene, steady means per code
//!   and the ensemble difference in units of its standard error.
//!
//! All quantities are dimensionless (d = rho_p = k_n = 1, series format scaling).

use granshear_peers::run::available_or_skip as have;
use granshear_peers::{Code, ExternalOptions, StartFrom};
use granshear_scene::Scene;
use granshear_series::{Sample, Specimen};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Shear `sp` in LAMMPS from the specimen and return its samples.
fn lammps_samples(scene: &Scene, sp: &Specimen, dir: &Path) -> Vec<Sample> {
    let spec = dir.join("specimen.json");
    sp.write(&spec).unwrap();
    let opts = ExternalOptions {
        from: StartFrom::Specimen(spec),
        progress: false,
        threads: None,
        timeout: None,
        ranks: 1,
    };
    granshear_peers::run_external(scene, Code::Lammps, &dir.join("lammps"), &opts).unwrap();
    granshear_series::read_run(&dir.join("lammps"))
        .unwrap()
        .samples
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// N = 500 at nu = 0.58 from an athermal gas, sheared by granshear to strain 0.7 (offset 0.7 L,
/// past L/2); that state, without springs (not transferable), is the start of a short run in
/// both codes. The step-0 samples are the same state seen by each code's observables.
#[test]
fn identical_mid_shear_fluid_state_measures_the_same() {
    if !have(Code::Lammps) {
        return;
    }
    let text = r#"
name = "fluid-same-state"
seed = 58
[particles]
count = 500
[preparation]
nu0 = 0.50
mu0 = 0.0
nu = 0.58
gas_time = 50.0
compression_time = 500.0
max_relax_time = 1000.0
ke_threshold = 1e-10
[shear]
rate = 1e-3
strain = 0.002
"#;
    let scene = Scene::from_toml_str(text, "fluid-same-state.toml").unwrap();
    let d = scene.derived();
    let prepared = granshear_engine::prepare(&scene, 1, false).unwrap();
    let mut sim =
        granshear_engine::prepare::sim_from_specimen(&scene, &prepared, scene.contact.mu, 1)
            .unwrap();
    sim.set_shear_rate(d.rate);
    let steps = (0.7 / (d.rate * d.dt)).round() as u64;
    for _ in 0..steps {
        sim.step(false);
    }
    let mut mid = granshear_engine::prepare::specimen_from_sim(&scene, &mut sim);
    // end-of-preparation figures (information only; NaN does not survive JSON)
    (mid.z0, mid.p0, mid.ke_final) = (0.0, 0.0, 0.0);
    let l = mid.lx;
    assert!(
        mid.le_offset > 0.5 * l && mid.le_offset < l,
        "offset {} should be past L/2 = {}",
        mid.le_offset,
        0.5 * l
    );
    let boundary = mid.contacts.iter().filter(|c| c.image[2] != 0).count();
    eprintln!(
        "mid-shear state: {} contacts ({} across the sheared boundary), offset {:.4} = {:.3} L",
        mid.contacts.len(),
        boundary,
        mid.le_offset,
        mid.le_offset / l
    );
    assert!(boundary > 0, "no contact across the sheared boundary");
    let sp = granshear_peers::data::without_history(&mid);
    let (gs, _) = granshear_engine::shear(&scene, &sp, 1, false).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let lmp = lammps_samples(&scene, &sp, dir.path());
    let (a, b) = (gs[0], lmp[0]);
    eprintln!(
        "step 0: granshear Z {} C {} p {:.12e} T {:.12e} | lammps Z {} C {} p {:.12e} T {:.12e}",
        a.z, a.contacts, a.p, a.temp, b.z, b.contacts, b.p, b.temp
    );
    // a dense fluid state, not a gas: about one contact per particle or more
    assert!(a.z > 1.0, "Z = {}: not a fluid with contacts", a.z);
    assert_eq!(a.z, b.z, "Z");
    assert_eq!(a.contacts, b.contacts, "contacts");
    assert!(rel(a.p, b.p) < 1e-9, "p: {} vs {}", a.p, b.p);
    assert!(rel(a.temp, b.temp) < 1e-9, "T: {} vs {}", a.temp, b.temp);
    assert!(rel(a.ekin, b.ekin) < 1e-9, "ekin: {} vs {}", a.ekin, b.ekin);
    for (k, (x, y)) in [(a.sxx, b.sxx), (a.syy, b.syy), (a.szz, b.szz)]
        .into_iter()
        .enumerate()
    {
        // diagonal stresses see the tangential forces, whose springs granshear's set-up force
        // evaluation already advances (LAMMPS's does not): equal to a few 1e-3 only
        assert!(rel(x, y) < 2e-2, "normal stress {k}: {x} vs {y}");
    }
}

/// One column of a sample.
type Observable = fn(&Sample) -> f64;

/// Mean of `f` over the samples at strain >= `from`.
fn steady_mean(s: &[Sample], from: f64, f: Observable) -> f64 {
    let v: Vec<f64> = s.iter().filter(|q| q.strain >= from).map(f).collect();
    v.iter().sum::<f64>() / v.len() as f64
}

fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// By hand (about 40 s per seed): seeds of `decks/suites/scenes/ci_le_nu058.toml` (N = 1000,
/// strain 2), each prepared by granshear and sheared by both codes from the same specimen
/// without springs; steady means over strain >= 0.5. GRANSHEAR_FLUID_SEEDS = number of seeds
/// (default 6, seeds 1..). The ensemble difference must be within 3 of its standard errors.
/// Run on 2026-12-13 (6 seeds, 108 s): Z +2.8 % (0.6 se), p* +5.0 % (0.4 se), T* +3.4 % (1.3 se).
/// More in PEERS.md: 11 seeds to strain 2, Z +4.8 % (1.4 se), p* +10 % (1.1 se); 8 seeds to
/// strain 10, Z -0.8 % (-0.6 se), p* -1.6 % (-0.4 se).
#[test]
#[ignore]
fn fluid_seed_ensemble_agrees() {
    if !have(Code::Lammps) {
        return;
    }
    let seeds: u64 = std::env::var("GRANSHEAR_FLUID_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(6);
    let base = Scene::load(&repo().join("decks/suites/scenes/ci_le_nu058.toml")).unwrap();
    let quantities: [(&str, Observable); 3] = [("Z", |q| q.z), ("p", |q| q.p), ("T", |q| q.temp)];
    let mut per: Vec<[Vec<f64>; 2]> = vec![[Vec::new(), Vec::new()]; quantities.len()];
    for seed in 1..=seeds {
        let mut s = base.clone();
        s.seed = seed;
        let sp = granshear_peers::data::without_history(
            &granshear_engine::prepare(&s, 1, false).unwrap(),
        );
        let (gs, _) = granshear_engine::shear(&s, &sp, 1, false).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let lmp = lammps_samples(&s, &sp, dir.path());
        let mut line = format!("seed {seed}:");
        for (k, (name, f)) in quantities.iter().enumerate() {
            let (a, b) = (steady_mean(&gs, 0.5, *f), steady_mean(&lmp, 0.5, *f));
            per[k][0].push(a);
            per[k][1].push(b);
            line += &format!(" {name} {a:.4e} / {b:.4e}");
        }
        eprintln!("{line}  (granshear / lammps)");
    }
    for (k, (name, _)) in quantities.iter().enumerate() {
        let (ma, ea) = mean_se(&per[k][0]);
        let (mb, eb) = mean_se(&per[k][1]);
        let z = (ma - mb) / (ea * ea + eb * eb).sqrt();
        eprintln!(
            "{name}: granshear {ma:.4e} +- {ea:.1e}, lammps {mb:.4e} +- {eb:.1e} ({seeds} seeds): {:+.1} %, {z:+.2} se",
            100.0 * (ma / mb - 1.0)
        );
        assert!(z.abs() < 3.0, "{name}: {z} standard errors apart");
    }
}
