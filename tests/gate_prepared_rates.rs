//! Power and false alarms of the gate's prepared-state layer over independent tries (`#[ignore]`d;
//! the design, the commands and the figures are in docs/MUTANTS.md, "Prepared-state layer").
//!
//! The layer needs the preparations only (stages (i)-(iii), no shear), so a try prepares the
//! specimens of every gate scene's seeds: side a = `SEED0 + 1000 k + [0, m)`, side b = `SEED0 +
//! 1000 k + 500 + [0, m)` (m = the scene's seed count in decks/gate/gate.toml: 8 dense, 16 gas),
//! one thread, unmutated.
//! - **False alarm, independent seeds** (pair k): side b judged against side a by
//!   [`judge_prepared`] with the gate file's margins (Welch: the seeds differ).
//! - **False alarm, same seeds on two threads** (pair k < the thread pairs): side a's seeds prepared on two
//!   threads (other bits, so other specimens: the gate's two-thread paths, or any
//!   change of round-off) judged against side a seed-paired, as the gate judges current against
//!   baseline.
//!   A pair alarms when any check (exact or statistical) of any scene fails.
//! - **Catch** of a mutant at try k: side a's seeds prepared with the preparation-only
//!   injection and judged against side a, seed-paired, as the gate does; caught when any scene's
//!   prepared-state layer fails. A scene the injection does not change (the same scene hash:
//!   `prep-mu0-as-mu` where mu0 = mu already, `prep-nu0=V` where nu0 = V) is not prepared again:
//!   its preparations are side a's bits, and it passes.
//!
//! Environment: `PREP_RATES_TRIES` (mutant tries, default 36), `PREP_RATES_PAIRS` (independent
//! false-alarm pairs, default 60), `PREP_RATES_THREAD_PAIRS` (two-thread false-alarm pairs,
//! default 36), `PREP_RATES_SEED0` (default 1000001), `PREP_RATES_MUTANTS` (comma list of
//! `--inject` names, default prep-mu0-as-mu and prep-nu0=0.45: the two whose catch depends on
//! the seeds; the exact checks' catches do not), `PREP_RATES_OUT` (a file for one
//! JSON line per try and per pair with every check's numbers).
//! Run: `PREP_RATES_OUT=/tmp/pr.jsonl cargo test --release --test gate_prepared_rates -- --ignored --nocapture`.

mod common;

use common::env_u64;
use granshear_scene::Scene;
use granshear_suite::gate::baseline::PreparedState;
use granshear_suite::gate::check::{judge_prepared, PreparedResult};
use granshear_suite::gate::{GateSpec, Injection};
use std::io::Write as _;
use std::path::Path;

const MUTANTS: &str = "prep-mu0-as-mu,prep-nu0=0.45";

fn seeds(seed0: u64, k: u64, side: u64, m: usize) -> Vec<u64> {
    (0..m as u64)
        .map(|j| seed0 + 1000 * k + 500 * side + j)
        .collect()
}

fn prepare(
    scene: &Scene,
    seeds: &[u64],
    inject: Option<Injection>,
    threads: usize,
) -> Vec<PreparedState> {
    seeds
        .iter()
        .map(|&s| {
            let mut sc = scene.clone();
            sc.seed = s;
            if let Some(i) = inject {
                i.apply(&mut sc);
            }
            let sp = granshear_engine::prepare(&sc, threads, false).expect("preparation");
            PreparedState::of_specimen(&sp)
        })
        .collect()
}

fn record(r: &PreparedResult) -> serde_json::Value {
    serde_json::json!({
        "pass": r.pass,
        "exact_failures": r.exact_failures,
        "quantities": r.quantities.iter().map(|q| serde_json::json!({
            "quantity": q.quantity,
            "verdict": q.verdict.name(),
            "paired": q.paired,
            "diff": q.equivalence.diff,
            "ci_lo": q.equivalence.ci_lo,
            "ci_hi": q.equivalence.ci_hi,
            "margin": q.equivalence.margin,
            "base_mean": q.other.mean,
        })).collect::<Vec<_>>(),
    })
}

#[test]
#[ignore]
fn prepared_layer_catch_rates_and_false_alarms() {
    let g = GateSpec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate/gate.toml"))
        .unwrap();
    let tries = env_u64("PREP_RATES_TRIES", 36);
    let pairs = env_u64("PREP_RATES_PAIRS", 60);
    let thread_pairs = env_u64("PREP_RATES_THREAD_PAIRS", 36);
    let seed0 = env_u64("PREP_RATES_SEED0", 1_000_001);
    let mutants: Vec<Injection> = std::env::var("PREP_RATES_MUTANTS")
        .unwrap_or_else(|_| MUTANTS.into())
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    assert!(mutants.iter().all(|m| m.preparation_only()));
    let mut out = std::env::var("PREP_RATES_OUT").ok().map(|p| {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(p)
            .unwrap()
    });
    let t0 = std::time::Instant::now();
    let mut caught = vec![0usize; mutants.len()];
    let (mut fa_welch, mut fa_threads) = (0usize, 0usize);
    for k in 0..tries.max(pairs).max(thread_pairs) {
        let mut line = serde_json::json!({ "k": k });
        let mut side_a = Vec::new();
        for (gs, scene) in g.file.scene.iter().zip(&g.scenes) {
            side_a.push(prepare(scene, &seeds(seed0, k, 0, gs.seeds.len()), None, 1));
        }
        if k < pairs {
            let mut ok = true;
            for (i, (gs, scene)) in g.file.scene.iter().zip(&g.scenes).enumerate() {
                let b = prepare(scene, &seeds(seed0, k, 1, gs.seeds.len()), None, 1);
                let r = judge_prepared(&g, gs, scene, &b, &side_a[i], String::new());
                ok &= r.pass;
                line[format!("welch_{}", scene.name)] = record(&r);
            }
            fa_welch += !ok as usize;
            line["welch_pass"] = ok.into();
        }
        if k < thread_pairs {
            let mut ok = true;
            for (i, (gs, scene)) in g.file.scene.iter().zip(&g.scenes).enumerate() {
                let a2 = prepare(scene, &seeds(seed0, k, 0, gs.seeds.len()), None, 2);
                let r = judge_prepared(&g, gs, scene, &a2, &side_a[i], String::new());
                ok &= r.pass;
                line[format!("threads_{}", scene.name)] = record(&r);
            }
            fa_threads += !ok as usize;
            line["threads_pass"] = ok.into();
        }
        if k < tries {
            for (j, m) in mutants.iter().enumerate() {
                let mut ok = true;
                for (i, (gs, scene)) in g.file.scene.iter().zip(&g.scenes).enumerate() {
                    let mut changed = scene.clone();
                    m.apply(&mut changed);
                    let c = if changed.hash() == scene.hash() {
                        side_a[i].clone()
                    } else {
                        prepare(scene, &seeds(seed0, k, 0, gs.seeds.len()), Some(*m), 1)
                    };
                    let r = judge_prepared(&g, gs, scene, &c, &side_a[i], String::new());
                    ok &= r.pass;
                    line[format!("{}_{}", m.describe(), scene.name)] = record(&r);
                }
                caught[j] += !ok as usize;
                line[format!("{}_caught", m.describe())] = (!ok).into();
            }
        }
        println!(
            "k {k}: {:.0} s; false alarms so far: independent {fa_welch}/{}, two threads {fa_threads}/{}; caught so far: {}",
            t0.elapsed().as_secs_f64(),
            (k + 1).min(pairs),
            (k + 1).min(thread_pairs),
            mutants
                .iter()
                .zip(&caught)
                .map(|(m, c)| format!("{} {c}/{}", m.describe(), (k + 1).min(tries)))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if let Some(f) = &mut out {
            writeln!(f, "{line}").unwrap();
        }
    }
}
