//! False alarms of the physics gate, measured: for each gate scene, 10 pairs of independent
//! ensembles of the scene's seed count (8 for the dense scene, 16 for the gas: 160 and 320 runs
//! of N = 500, about 1 CPU-second each for the dense scene, 0.3 for the gas) judged by the
//! gate's statistical layer exactly as `granshear gate` judges current against baseline. The
//! share that passes must be at least 9 in 10 per scene (the design value is ~95 %; see
//! decks/gate/gate.toml).
//! Also printed, not asserted: the comparator's own verdict on the same ensemble pairs and on
//! 10 pairs of single seeds (it cannot claim agreement when MSER-5 lands at its search bound).

use granshear_compare::stats::Verdict;
use granshear_compare::{compare_runs, CompareOptions};
use granshear_series::read_run;
use granshear_suite::gate::check::{judge_quantities, run_ensemble};
use granshear_suite::gate::{GateOptions, GateSpec};
use std::path::Path;

#[test]
fn ten_pairs_of_independent_ensembles_mostly_pass_dense() {
    false_alarms(0);
}

#[test]
fn ten_pairs_of_independent_ensembles_mostly_pass_gas() {
    false_alarms(1);
}

fn false_alarms(index: usize) {
    let g = GateSpec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate/gate.toml"))
        .unwrap();
    let gs = &g.file.scene[index];
    let scene = &g.scenes[index];
    println!("gate scene {}", scene.name);
    let m = gs.seeds.len();
    let pairs = 10;
    let seeds: Vec<u64> = (0..(2 * m * pairs) as u64).map(|k| 10_001 + k).collect();
    let work = tempfile::tempdir().unwrap();
    let opts = GateOptions::new(work.path().to_path_buf());
    let t0 = std::time::Instant::now();
    let runs: Vec<_> = run_ensemble(scene, &seeds, &opts, g.file.workers)
        .into_iter()
        .map(|r| read_run(&r.expect("run")).unwrap())
        .collect();
    println!("{} runs in {:.0} s", runs.len(), t0.elapsed().as_secs_f64());
    let end = runs
        .iter()
        .map(|r| r.samples.last().unwrap().strain)
        .fold(f64::INFINITY, f64::min);
    let mut pass = 0;
    let mut per_q: std::collections::BTreeMap<String, usize> = Default::default();
    let mut comparator_agree = 0;
    for k in 0..pairs {
        let a = &runs[2 * m * k..2 * m * k + m];
        let b = &runs[2 * m * k + m..2 * m * (k + 1)];
        let q = judge_quantities(&g, a, b, gs.steady_from, end, true, gs);
        let ok = q.iter().all(|r| !r.required || r.verdict == Verdict::Agree);
        pass += ok as usize;
        for r in &q {
            *per_q.entry(r.quantity.clone()).or_default() += (r.verdict == Verdict::Agree) as usize;
        }
        let c = compare_runs(a, b, &g.tolerances, &CompareOptions::default()).unwrap();
        comparator_agree += c.agree() as usize;
        println!(
            "pair {k}: gate {} ({}); comparator {}",
            if ok { "pass" } else { "FAIL" },
            q.iter()
                .map(|r| format!("{} {}", r.quantity, r.verdict.name()))
                .collect::<Vec<_>>()
                .join(", "),
            c.verdict.name()
        );
    }
    let mut single = 0;
    for k in 0..pairs {
        let c = compare_runs(
            &runs[2 * k..2 * k + 1],
            &runs[2 * k + 1..2 * k + 2],
            &g.tolerances,
            &CompareOptions::default(),
        )
        .unwrap();
        single += c.agree() as usize;
    }
    println!(
        "gate statistical layer: {pass}/{pairs} independent ensemble pairs pass; per quantity agree: {per_q:?}"
    );
    println!(
        "comparator verdict 'agree': {comparator_agree}/{pairs} ensemble pairs, {single}/{pairs} single-seed pairs"
    );
    assert!(
        pass * 10 >= 9 * pairs,
        "false alarms: only {pass}/{pairs} independent pairs passed the gate"
    );
}
