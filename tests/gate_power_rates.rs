//! Power and false alarms of the physics gate over independent tries (`#[ignore]`d: about 30
//! CPU-minutes with the defaults; the command and the table it printed are in docs/MUTANTS.md).
//!
//! A try k uses fresh seeds for every gate scene: side a = `SEED0 + 1000 k + [0, m)`, side b =
//! `SEED0 + 1000 k + 500 + [0, m)` (m = the scene's seed count in decks/gate/gate.toml: 8 dense,
//! 16 gas). The unmutated engine runs both sides (one thread, the baselines' path).
//! - **False alarm** of pair k: side b judged against side a as the gate judges current against
//!   baseline (steady means of the required quantities by TOST with the gate's margins, and the
//!   comparator's onset), two independent ensembles of the unmutated code; a pair fails when
//!   any scene fails. The trajectory layer is not part of this figure (the same code reproduces
//!   its own specimen's horizon to round-off: tests/gate_trajectory.rs).
//! - **Catch** of a mutant at try k: the mutant runs side a's seeds (the whole pipeline,
//!   preparation and shear, as `granshear gate` does) and is judged against the unmutated side
//!   a, seed-paired, as the gate judges it against its baseline. The statistical layer catches it
//!   when any scene's steady mean or onset is not "agree" (the scenes are judged gas first; once
//!   one scene fails, the other's ensemble is not run: the layer's verdict is already known).
//!   The paired transient (`[scene.paired]`) is part of the statistical layer: the mutant
//!   re-shears side a's own specimens of the try's seeds at the positions of the scene's
//!   paired seeds (the first four) and is judged against side a's series of those specimens,
//!   both scenes always; the layer catches the mutant when the steady means, the onset or the
//!   paired transient fail. For the false alarms of pair k the paired transient re-shears side
//!   a's specimens unmutated on two threads with every position moved by up to 1e-13 d (a
//!   stand-in for a change of round-off only) against side a.
//!   The trajectory layer re-shears the unmutated side's specimen of the first seed of the try
//!   with the mutant for the gate's horizon and compares it with that unmutated run's series
//!   (every scene). The whole gate catches it when either layer does (or a run fails).
//!
//! Environment: `GATE_POWER_TRIES` (default 20), `GATE_POWER_PAIRS` (default 40),
//! `GATE_POWER_SEED0` (default 400001; the first study, docs/MUTANTS.md, used 200001), `GATE_POWER_MUTANTS` (comma list of `--inject` names;
//! default every injection below), `GATE_POWER_WORKERS` (runs at the same time; default the gate
//! file's `workers`: the numbers do not depend on it), `GATE_POWER_OUT` (a file for one JSON line
//! per try: the failing checks, and for every required steady check judged the difference, its
//! standard error, df, margin and the base side's mean, under `false_alarm_steady` for the pair
//! and `steady` for each mutant).
//! Run: `GATE_POWER_OUT=/tmp/gp.jsonl cargo test --release --test gate_power_rates -- --ignored --nocapture`.

mod common;

use common::{env_u64, perturb};
use granshear_compare::stats::Verdict;
use granshear_compare::{compare_runs, CompareOptions};
use granshear_scene::Scene;
use granshear_series::{read_run, Run, Specimen};
use granshear_suite::gate::check::{
    check_paired, check_trajectory, judge_quantities, run_ensemble,
};
use granshear_suite::gate::spec::GateScene;
use granshear_suite::gate::{GateOptions, GateSpec, Injection};
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};

const MUTANTS: &str = "kt-scale=1.2,en=0.6,mu=0.25,no-tangent-projection,no-le-velocity-shift,wrong-meff,dashpot-wrong-mass,cap-spring-only,torque-j-sign,kt-default-1-3,le-offset-late,sxz-sign";

fn side_seeds(seed0: u64, k: u64, side: u64, m: usize) -> Vec<u64> {
    (0..m as u64)
        .map(|j| seed0 + 1000 * k + 500 * side + j)
        .collect()
}

/// Runs of one ensemble into `work`; Err with the failures when a run failed.
fn ensemble(
    scene: &Scene,
    seeds: &[u64],
    work: &Path,
    inject: Option<Injection>,
    workers: usize,
) -> Result<Vec<Run>, Vec<String>> {
    let mut opts = GateOptions::new(work.to_path_buf());
    opts.inject = inject;
    let mut runs = Vec::new();
    let mut failed = Vec::new();
    for r in run_ensemble(scene, seeds, &opts, workers) {
        match r {
            Ok(d) => runs.push(read_run(&d).expect("a finished run reads back")),
            Err(e) => failed.push(e),
        }
    }
    if failed.is_empty() {
        Ok(runs)
    } else {
        Err(failed)
    }
}

/// The gate's statistical verdict on `current` against `base` (its `judge_scene` without the
/// trajectory): the failing checks, empty when the scene passes, and the numbers behind every
/// required steady check, `"<scene> <quantity>"` -> [difference current - base, its standard
/// error, df, margin, mean of the base side] (what the false-alarm rate of a check depends on).
fn statistical_failures(
    g: &GateSpec,
    gs: &GateScene,
    scene: &str,
    current: &[Run],
    base: &[Run],
    numbers: &mut serde_json::Map<String, serde_json::Value>,
) -> Vec<String> {
    let to = current
        .iter()
        .chain(base)
        .filter_map(|r| r.samples.last().map(|s| s.strain))
        .fold(f64::INFINITY, f64::min);
    let q = judge_quantities(g, current, base, gs.steady_from, to, true, gs);
    for r in q.iter().filter(|r| r.required) {
        let e = &r.equivalence;
        numbers.insert(
            format!("{scene} {}", r.quantity),
            serde_json::json!([e.diff, e.se, e.df, e.margin, r.other.mean]),
        );
    }
    let mut f: Vec<String> = q
        .into_iter()
        .filter(|r| r.required && r.verdict != Verdict::Agree)
        .map(|r| format!("{} {}", r.quantity, r.verdict.name()))
        .collect();
    let opts = CompareOptions {
        label_a: "current".into(),
        label_b: "baseline".into(),
        ..CompareOptions::default()
    };
    match compare_runs(current, base, &g.tolerances, &opts) {
        Ok(c) if c.onset.required && c.onset.verdict != Verdict::Agree => {
            f.push(format!("onset {}", c.onset.verdict.name()))
        }
        Ok(_) => {}
        Err(e) => f.push(format!("comparator unusable: {e}")),
    }
    f
}

/// The trajectory layer for a mutant from the unmutated run of `seed` in `work/<scene>/`.
fn trajectory_caught(
    g: &GateSpec,
    scene: &Scene,
    work: &Path,
    base: &Run,
    seed: u64,
    inject: Injection,
) -> bool {
    let mut spec = g.clone();
    spec.file.trajectory.seed = seed;
    // the layout check_trajectory reads: <dir>/granshear/seed-<s>/specimen.json
    let dir = work.join(format!("traj-{}", scene.name));
    std::fs::create_dir_all(&dir).unwrap();
    let link = dir.join("granshear");
    if !link.exists() {
        std::os::unix::fs::symlink(work.join(&scene.name), &link).unwrap();
    }
    let t = check_trajectory(&spec, scene, &dir, &base.samples, Some(inject), None).unwrap();
    !t.pass
}

/// The paired transient's failing checks for the runs of side a (`work/<scene>/seed-<s>/`,
/// their specimens and series) re-sheared with `inject` (or, with `null`, unmutated on two
/// threads from specimens moved by 1e-13 d). The scene's paired seeds are replaced by the seeds
/// of side a at the same positions of the scene's seed list.
#[allow(clippy::too_many_arguments)] // the scene, side a and how the runs are made
fn paired_failures(
    g: &GateSpec,
    gs: &GateScene,
    scene: &Scene,
    work: &Path,
    seeds: &[u64],
    side_a: &[Run],
    inject: Option<Injection>,
    null: bool,
) -> Vec<String> {
    let Some(pd) = &gs.paired else {
        return Vec::new();
    };
    let mut gs = gs.clone();
    let mut pd = pd.clone();
    pd.seeds = pd
        .seeds
        .iter()
        .map(|s| seeds[gs.seeds.iter().position(|x| x == s).unwrap()])
        .collect();
    gs.paired = Some(pd);
    let dir = work.join(format!("paired-{}", scene.name));
    std::fs::create_dir_all(&dir).unwrap();
    let link = dir.join("granshear");
    if !link.exists() {
        std::os::unix::fs::symlink(work.join(&scene.name), &link).unwrap();
    }
    let series: Vec<(u64, &[granshear_series::Sample])> = seeds
        .iter()
        .zip(side_a)
        .map(|(s, r)| (*s, r.samples.as_slice()))
        .collect();
    let f = |sp: &mut Specimen, seed: u64| perturb(sp, 1e-13, seed);
    let r = check_paired(
        g,
        &gs,
        scene,
        &dir,
        &series,
        inject,
        if null { Some(&f) } else { None },
        if null { 2 } else { 1 },
    )
    .unwrap()
    .unwrap();
    let mut out: Vec<String> = r
        .quantities
        .iter()
        .filter(|q| q.verdict != Verdict::Agree)
        .map(|q| format!("{} paired {} {}", scene.name, q.quantity, q.verdict.name()))
        .collect();
    if let Some(e) = r.error {
        out.push(format!("{} paired: {e}", scene.name));
    }
    out
}

#[derive(Default)]
struct Tally {
    tries: usize,
    stat: usize,
    paired: usize,
    traj: usize,
    whole: usize,
    run_failed: usize,
    checks: BTreeMap<String, usize>,
}

#[test]
#[ignore = "a measurement of about 20 CPU-minutes; docs/MUTANTS.md"]
fn catch_rates_and_false_alarms_over_independent_tries() {
    let g = GateSpec::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate/gate.toml"))
        .unwrap();
    let tries = env_u64("GATE_POWER_TRIES", 20);
    let pairs = env_u64("GATE_POWER_PAIRS", 40);
    let seed0 = env_u64("GATE_POWER_SEED0", 400_001);
    let mutants: Vec<Injection> = std::env::var("GATE_POWER_MUTANTS")
        .unwrap_or_else(|_| MUTANTS.into())
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let mut out = std::env::var("GATE_POWER_OUT")
        .ok()
        .map(|p| std::fs::File::create(p).unwrap());
    let workers = env_u64("GATE_POWER_WORKERS", g.file.workers as u64) as usize;
    // gas first: its statistics catch most mutants, and the dense ensemble is then not needed
    let mut order: Vec<usize> = (0..g.scenes.len()).collect();
    order.sort_by_key(|&i| (g.scenes[i].name != "gate_gas") as u8);
    let root = tempfile::tempdir().unwrap();
    let t0 = std::time::Instant::now();
    let mut fa_fail = 0usize;
    let mut fa_done = 0usize;
    let mut fa_checks: BTreeMap<String, usize> = BTreeMap::new();
    let mut tally: Vec<Tally> = mutants.iter().map(|_| Tally::default()).collect();
    for k in 0..tries.max(pairs) {
        let wk: PathBuf = root.path().join(format!("try-{k}"));
        let mut line = serde_json::json!({ "try": k });
        // side a of every scene (the baseline side of this try)
        let mut side_a: Vec<Vec<Run>> = Vec::new();
        for (gs, scene) in g.file.scene.iter().zip(&g.scenes) {
            let seeds = side_seeds(seed0, k, 0, gs.seeds.len());
            side_a.push(
                ensemble(scene, &seeds, &wk.join("a"), None, workers)
                    .unwrap_or_else(|e| panic!("unmutated run failed: {e:?}")),
            );
        }
        if k < pairs {
            let mut fails = Vec::new();
            let mut numbers = serde_json::Map::new();
            for (i, (gs, scene)) in g.file.scene.iter().zip(&g.scenes).enumerate() {
                let seeds = side_seeds(seed0, k, 1, gs.seeds.len());
                let b = ensemble(scene, &seeds, &wk.join("b"), None, workers)
                    .unwrap_or_else(|e| panic!("unmutated run failed: {e:?}"));
                for f in statistical_failures(&g, gs, &scene.name, &b, &side_a[i], &mut numbers) {
                    *fa_checks.entry(format!("{} {f}", scene.name)).or_default() += 1;
                    fails.push(format!("{} {f}", scene.name));
                }
                let seeds_a = side_seeds(seed0, k, 0, gs.seeds.len());
                for f in paired_failures(
                    &g,
                    gs,
                    scene,
                    &wk.join("a"),
                    &seeds_a,
                    &side_a[i],
                    None,
                    true,
                ) {
                    *fa_checks.entry(f.clone()).or_default() += 1;
                    fails.push(f);
                }
            }
            fa_done += 1;
            fa_fail += (!fails.is_empty()) as usize;
            println!(
                "try {k}: unmutated pair {}{}",
                if fails.is_empty() {
                    "pass"
                } else {
                    "FALSE ALARM: "
                },
                fails.join("; ")
            );
            line["false_alarm"] = serde_json::json!(fails);
            line["false_alarm_steady"] = serde_json::Value::Object(numbers);
        }
        if k < tries {
            let mut rows = serde_json::Map::new();
            for (mi, inj) in mutants.iter().enumerate() {
                let name = inj.describe();
                let wm = wk.join(format!("m{mi}"));
                let mut stat = Vec::new();
                let mut numbers = serde_json::Map::new();
                let mut failed = Vec::new();
                for &i in &order {
                    if !stat.is_empty() || !failed.is_empty() {
                        break;
                    }
                    let (gs, scene) = (&g.file.scene[i], &g.scenes[i]);
                    let seeds = side_seeds(seed0, k, 0, gs.seeds.len());
                    match ensemble(scene, &seeds, &wm, Some(*inj), workers) {
                        Ok(cur) => stat.extend(
                            statistical_failures(
                                &g,
                                gs,
                                &scene.name,
                                &cur,
                                &side_a[i],
                                &mut numbers,
                            )
                            .into_iter()
                            .map(|f| format!("{} {f}", scene.name)),
                        ),
                        Err(e) => failed.extend(e),
                    }
                }
                let mut paired = Vec::new();
                for (i, (gs, scene)) in g.file.scene.iter().zip(&g.scenes).enumerate() {
                    let seeds = side_seeds(seed0, k, 0, gs.seeds.len());
                    paired.extend(paired_failures(
                        &g,
                        gs,
                        scene,
                        &wk.join("a"),
                        &seeds,
                        &side_a[i],
                        Some(*inj),
                        false,
                    ));
                }
                let traj =
                    g.file
                        .scene
                        .iter()
                        .zip(&g.scenes)
                        .enumerate()
                        .any(|(i, (gs, scene))| {
                            let seed = side_seeds(seed0, k, 0, gs.seeds.len())[0];
                            trajectory_caught(&g, scene, &wk.join("a"), &side_a[i][0], seed, *inj)
                        });
                let t = &mut tally[mi];
                t.tries += 1;
                t.stat += (!stat.is_empty() || !paired.is_empty()) as usize;
                t.paired += (!paired.is_empty()) as usize;
                t.traj += traj as usize;
                t.run_failed += (!failed.is_empty()) as usize;
                t.whole +=
                    (!stat.is_empty() || !paired.is_empty() || traj || !failed.is_empty()) as usize;
                for f in stat.iter().chain(&paired) {
                    *t.checks.entry(f.clone()).or_default() += 1;
                }
                println!(
                    "try {k}: {name}: steady {}; paired transient {}; trajectory {}{}",
                    if stat.is_empty() {
                        "not caught".into()
                    } else {
                        stat.join(", ")
                    },
                    if paired.is_empty() {
                        "not caught".into()
                    } else {
                        paired.join(", ")
                    },
                    if traj { "caught" } else { "not caught" },
                    if failed.is_empty() {
                        String::new()
                    } else {
                        format!("; runs failed: {failed:?}")
                    }
                );
                rows.insert(
                    name,
                    serde_json::json!({ "statistical": stat, "steady": numbers, "paired": paired, "trajectory": traj, "run_failed": failed }),
                );
                let _ = std::fs::remove_dir_all(&wm);
            }
            line["mutants"] = serde_json::Value::Object(rows);
        }
        let _ = std::fs::remove_dir_all(&wk);
        line["elapsed_s"] = serde_json::json!(t0.elapsed().as_secs_f64());
        if let Some(f) = out.as_mut() {
            writeln!(f, "{line}").unwrap();
        }
    }
    println!(
        "\nseeds from {seed0}; {} s\n\n| mutant | statistical layer | of it, paired transient | trajectory layer | whole gate | checks failing (tries) |\n|---|---|---|---|---|---|",
        t0.elapsed().as_secs()
    );
    for (inj, t) in mutants.iter().zip(&tally) {
        println!(
            "| {} | {}/{} | {}/{} | {}/{} | {}/{}{} | {} |",
            inj.describe(),
            t.stat,
            t.tries,
            t.paired,
            t.tries,
            t.traj,
            t.tries,
            t.whole,
            t.tries,
            if t.run_failed > 0 {
                format!(" ({} with a failed run)", t.run_failed)
            } else {
                String::new()
            },
            t.checks
                .iter()
                .map(|(c, n)| format!("{c} {n}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    println!(
        "\nfalse alarms of the unmutated engine: {fa_fail}/{fa_done} independent pairs ({})",
        fa_checks
            .iter()
            .map(|(c, n)| format!("{c} {n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
