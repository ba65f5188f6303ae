//! Pilot of the specimen-paired gate design (`#[ignore]`d; docs/MUTANTS.md, "Specimen-paired
//! design"): for every gate scene and seed `PILOT_SEED0 + [0, PILOT_SEEDS)` the unmutated engine
//! prepares one specimen, and from that one specimen it shears four runs: the unmutated engine
//! (`base`), the unmutated engine from the specimen with every position moved by up to 1e-13 d
//! (`null`: a stand-in for a change of round-off only, which decorrelates a chaotic run from
//! the baseline's bits), the unmutated engine on two threads (`null2t`: another summation
//! order), and the engine with each injection of `PILOT_MUTANTS` (default
//! `wrong-meff,no-tangent-projection`). The series go to `PILOT_OUT/<scene>/seed-<s>/<run>.csv`
//! for docs/mutants/pilot.py, which measures the paired effects.
//! Run: `PILOT_OUT=/tmp/pilot cargo test --release --test gate_power_pilot -- --ignored --nocapture`.

mod common;

use common::{env_u64, perturb};
use granshear_series::{write_series, Specimen};
use granshear_suite::gate::{GateSpec, Injection};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

#[test]
#[ignore = "a pilot measurement of a few CPU-minutes; docs/MUTANTS.md"]
fn pilot_specimen_paired_effects() {
    let g = GateSpec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate/gate.toml"))
        .unwrap();
    let seed0 = env_u64("PILOT_SEED0", 300_001);
    let n = env_u64("PILOT_SEEDS", 12);
    let workers = env_u64("PILOT_WORKERS", 2) as usize;
    let out = PathBuf::from(std::env::var("PILOT_OUT").expect("PILOT_OUT: a directory"));
    let mutants: Vec<Injection> = std::env::var("PILOT_MUTANTS")
        .unwrap_or_else(|_| "wrong-meff,no-tangent-projection".into())
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let t0 = std::time::Instant::now();
    for scene in &g.scenes {
        let next = AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..workers.max(1) {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, Ordering::SeqCst) as u64;
                    if k >= n {
                        break;
                    }
                    let seed = seed0 + k;
                    let dir = out.join(&scene.name).join(format!("seed-{seed}"));
                    std::fs::create_dir_all(&dir).unwrap();
                    let mut sc = scene.clone();
                    sc.seed = seed;
                    let sp = granshear_engine::prepare(&sc, 1, false).unwrap();
                    let mut runs: Vec<(String, granshear_scene::Scene, Specimen, usize)> =
                        vec![("base".into(), sc.clone(), sp.clone(), 1)];
                    let mut spn = sp.clone();
                    perturb(&mut spn, 1e-13, seed);
                    runs.push(("null".into(), sc.clone(), spn, 1));
                    runs.push(("null2t".into(), sc.clone(), sp.clone(), 2));
                    for m in &mutants {
                        let mut scm = sc.clone();
                        m.apply(&mut scm);
                        runs.push((m.describe(), scm, sp.clone(), 1));
                    }
                    for (name, scr, spr, threads) in runs {
                        match granshear_engine::shear(&scr, &spr, threads, false) {
                            Ok((samples, _)) => {
                                write_series(&dir.join(format!("{name}.csv")), &samples).unwrap()
                            }
                            Err(e) => println!("{} seed {seed} {name}: failed: {e}", scene.name),
                        }
                    }
                    println!(
                        "{} seed {seed} done at {:.0} s",
                        scene.name,
                        t0.elapsed().as_secs_f64()
                    );
                });
            }
        });
    }
}
