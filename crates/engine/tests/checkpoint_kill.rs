//! `kill -9` in the middle of `granshear run` (the engine's CLI code, argument parsing
//! included) leaves a checkpoint that decodes and a partial series.csv that parses, at any
//! moment; running the same command again resumes and ends with the outputs of an
//! uninterrupted run. The child process is this test binary re-executed on the helper below
//! (the engine crate has no binary of its own to spawn).

use clap::Parser;
use granshear_engine::checkpoint::{self, RunCheckpoint, Stage};
use granshear_engine::{prepare, run, RunOptions};
use granshear_scene::Scene;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CHILD_ENV: &str = "GRANSHEAR_CKPT_CHILD_ARGS";

#[derive(Parser)]
enum Cli {
    Run(granshear_engine::cli::RunArgs),
    Prepare(granshear_engine::cli::PrepareArgs),
}

/// The child process: `granshear run` or `granshear prepare` with the arguments in `CHILD_ENV`. Not a test by itself
/// (ignored; without the variable it returns at once).
#[test]
#[ignore = "helper process of kill_9_at_any_moment_then_resume_gives_the_uninterrupted_outputs"]
fn child_granshear_run() {
    let Ok(args) = std::env::var(CHILD_ENV) else {
        return;
    };
    let argv =
        std::iter::once("granshear-run".to_string()).chain(args.split('\u{1f}').map(String::from));
    let r = match Cli::parse_from(argv) {
        Cli::Run(a) => granshear_engine::cli::main(a),
        Cli::Prepare(a) => granshear_engine::cli::prepare_main(a),
    };
    match r {
        Ok(_) => std::process::exit(0),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(2)
        }
    }
}

fn spawn(args: &[String]) -> std::process::Child {
    Command::new(std::env::current_exe().unwrap())
        .args(["child_granshear_run", "--exact", "--ignored", "--nocapture"])
        .env(CHILD_ENV, args.join("\u{1f}"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn checkpoint_step(dir: &Path) -> Option<u64> {
    let c: RunCheckpoint = checkpoint::read(&dir.join("checkpoint.bin")).ok()?;
    match c.stage {
        Stage::Shear(s) => Some(s.done),
        Stage::Prepare(_) => None,
    }
}

#[test]
fn kill_9_at_any_moment_then_resume_gives_the_uninterrupted_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    // the small packing deck with a short preparation, sheared long enough (~2e4 steps) that
    // the kills land mid-run
    let deck = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../decks/small/small_packing_nu059_r1e-3.toml");
    let text = std::fs::read_to_string(&deck).unwrap();
    let text = text
        .replace("compression_time = 3000.0", "compression_time = 200.0")
        .replace("max_relax_time = 2000.0", "max_relax_time = 100.0")
        .replace("strain = 0.3", "strain = 0.6");
    assert!(text.contains("compression_time = 200.0") && text.contains("strain = 0.6"));
    let scene_file = tmp.path().join("scene.toml");
    std::fs::write(&scene_file, &text).unwrap();
    let sc = Scene::load(&scene_file).unwrap();
    let steps = sc.derived().shear_steps;
    let sp = tmp.path().join("sp.json");
    prepare(&sc, 1, false).unwrap().write(&sp).unwrap();
    // the uninterrupted run
    let whole = tmp.path().join("whole");
    let t = Instant::now();
    run(
        &sc,
        &RunOptions {
            out: whole.clone(),
            specimen: Some(sp.clone()),
            threads: Some(1),
            progress: false,
            dump: false,
        },
    )
    .unwrap();
    eprintln!(
        "uninterrupted: {steps} steps in {:.2} s",
        t.elapsed().as_secs_f64()
    );
    let dir = tmp.path().join("killed");
    let args: Vec<String> = [
        "run",
        scene_file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--specimen",
        sp.to_str().unwrap(),
        "--threads",
        "1",
        "--quiet",
        "--checkpoint-every",
        "0.03",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    // kill five times, each time some milliseconds after a newer checkpoint appeared (so some
    // kills land while the next checkpoint or series is being written)
    let mut last = 0;
    for delay_ms in [0u64, 9, 23, 4, 37] {
        let mut child = spawn(&args);
        let t = Instant::now();
        loop {
            if let Some(k) = checkpoint_step(&dir) {
                if k > last {
                    last = k;
                    break;
                }
            }
            if let Some(status) = child.try_wait().unwrap() {
                let out = child.wait_with_output().unwrap();
                panic!(
                    "the run ended ({status}) before it was killed: {}{}",
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                );
            }
            assert!(
                t.elapsed() < Duration::from_secs(60),
                "no checkpoint within 60 s"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        std::thread::sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(9), "{status}");
        // whatever the moment: a checkpoint that decodes, a series that parses
        let k = checkpoint_step(&dir).expect("a valid checkpoint after kill -9");
        assert!(
            k >= last && k < steps,
            "checkpoint at {k}, last seen {last}"
        );
        let partial = granshear_series::read_series(&dir.join("series.csv")).unwrap();
        assert!(partial.len() as u64 > k / sc.derived().sample_every);
        eprintln!("killed {delay_ms} ms after the checkpoint at step {last}; checkpoint now at step {k} of {steps}");
    }
    // the same command again: resumes and finishes
    let out = spawn(&args).wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("resumed from the checkpoint at shear step"),
        "{stdout}"
    );
    for f in ["series.csv", "windows.csv", "specimen.json"] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(dir.join(f)).unwrap(),
            "{f} differs from the uninterrupted run's"
        );
    }
    let (a, b) = (
        granshear_series::read_meta(&whole.join("run.json")).unwrap(),
        granshear_series::read_meta(&dir.join("run.json")).unwrap(),
    );
    assert!(b.complete && a.steps == b.steps && a.notes[0] == b.notes[0]);
    assert!(!dir.join("checkpoint.bin").exists());
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn kill_9_during_granshear_prepare_then_resume_gives_the_same_specimen() {
    let tmp = tempfile::tempdir().unwrap();
    let deck = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../decks/small/small_packing_nu059_r1e-3.toml");
    let text = std::fs::read_to_string(&deck)
        .unwrap()
        .replace("compression_time = 3000.0", "compression_time = 1000.0")
        .replace("max_relax_time = 2000.0", "max_relax_time = 100.0");
    assert!(text.contains("compression_time = 1000.0"));
    let scene_file = tmp.path().join("scene.toml");
    std::fs::write(&scene_file, &text).unwrap();
    let sc = Scene::load(&scene_file).unwrap();
    let t = Instant::now();
    let whole = tmp.path().join("whole.json");
    prepare(&sc, 1, false).unwrap().write(&whole).unwrap();
    eprintln!(
        "uninterrupted preparation: {:.2} s",
        t.elapsed().as_secs_f64()
    );
    let out = tmp.path().join("sp.json");
    let ck = granshear_engine::prepare::prepare_checkpoint_path(&out);
    let args: Vec<String> = [
        "prepare",
        scene_file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
        "--quiet",
        "--checkpoint-every",
        "0.05",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let step_of = |p: &Path| {
        checkpoint::read::<checkpoint::PrepareFileCheckpoint>(p)
            .ok()
            .map(|c| (c.prep.stage, c.prep.k))
    };
    let mut last = (0, 0);
    // the last kill waits for the compression (stage 2)
    for (delay_ms, stage) in [(0u64, 1u8), (17, 1), (5, 2)] {
        let mut child = spawn(&args);
        let t = Instant::now();
        loop {
            if let Some(at) = step_of(&ck) {
                if at > last && at.0 >= stage {
                    last = at;
                    break;
                }
            }
            if let Some(status) = child.try_wait().unwrap() {
                panic!("the preparation ended ({status}) before it was killed");
            }
            assert!(
                t.elapsed() < Duration::from_secs(60),
                "no checkpoint within 60 s"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        std::thread::sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap();
        assert_eq!(child.wait().unwrap().signal(), Some(9));
        let now = step_of(&ck).expect("a valid checkpoint after kill -9");
        assert!(now >= last && !out.exists());
        eprintln!(
            "killed {delay_ms} ms after the checkpoint at stage {} step {}",
            last.0, last.1
        );
    }
    let done = spawn(&args).wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(
        done.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&done.stderr)
    );
    assert!(
        stdout.contains("resumed from the checkpoint at preparation step"),
        "{stdout}"
    );
    assert!(!ck.exists());
    // the same specimen file except the preparation's wall time
    let read = |p: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("wall_time_s");
        v
    };
    assert!(read(&whole) == read(&out), "the resumed specimen differs");
}
