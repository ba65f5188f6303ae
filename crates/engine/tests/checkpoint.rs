//! Checkpoint and resume (issue #5): a run stopped after K shear steps and resumed from its
//! checkpoint writes the same series.csv, windows.csv, specimen.json and dump byte for byte as
//! the uninterrupted run, and the same run.json except its wall-clock fields; a checkpoint of
//! another run is refused with an error naming the field that differs.

use granshear_engine::checkpoint::{self, RunCheckpoint, Stage};
use granshear_engine::{
    prepare, run, run_resumable, CheckpointOptions, Resume, RunOptions, RunStatus,
};
use granshear_scene::Scene;
use std::path::{Path, PathBuf};

fn deck(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../decks/small")
        .join(format!("{name}.toml"));
    Scene::load(&p).unwrap()
}

/// A small packing (N = 500) with a short preparation, sheared fast enough that the run has
/// several neighbour-list rebuilds and samples on either side of the interruption.
fn small(name: &str) -> Scene {
    let mut sc = deck(name);
    sc.preparation.compression_time = 200.0;
    sc.preparation.max_relax_time = 100.0;
    sc.shear.rate = 1e-2;
    sc.shear.strain = 0.6;
    sc
}

fn specimen_file(sc: &Scene, dir: &Path, threads: usize) -> PathBuf {
    let f = dir.join("specimen-in.json");
    prepare(sc, threads, false).unwrap().write(&f).unwrap();
    f
}

fn opts(out: &Path, specimen: Option<&Path>, threads: usize, dump: bool) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        specimen: specimen.map(Path::to_path_buf),
        threads: Some(threads),
        progress: false,
        dump,
    }
}

fn stop_at(k: u64) -> CheckpointOptions {
    CheckpointOptions {
        every_s: None,
        every_steps: None,
        resume: Resume::Auto,
        stop_after: Some(k),
        stop_in_preparation: None,
    }
}

/// run.json with the fields that legitimately differ between sessions removed: wall-clock and
/// speed fields, the CPU-time note, the resume note, the seconds in the preparation note, and
/// git_commit (read at the end of each run, so a commit landing between the two runs would
/// change it).
fn comparable_meta(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("run.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in [
        "wall_time_s",
        "shear_wall_time_s",
        "steps_per_s",
        "particle_steps_per_s",
        "git_commit",
    ] {
        assert!(o.remove(k).is_some(), "run.json has {k}");
    }
    let notes = o["notes"].as_array().unwrap().clone();
    o["notes"] = notes
        .into_iter()
        .map(|n| n.as_str().unwrap().to_string())
        .filter(|s| {
            !(s.starts_with("shear CPU time") || s.starts_with("resumed from a checkpoint"))
        })
        // "prepared in 1.7 s: Z0 = ...": the preparation time differs when both runs prepared
        .map(|s| match (s.strip_prefix("prepared in "), s.find(" s: ")) {
            (Some(_), Some(i)) => format!("prepared in _{}", &s[i..]),
            _ => s,
        })
        .map(serde_json::Value::String)
        .collect();
    v
}

/// specimen.json without its wall-clock field (wall_time_s of the preparation, which differs
/// when each run prepared its own specimen).
fn comparable_specimen(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("specimen.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v.as_object_mut().unwrap().remove("wall_time_s").is_some());
    v
}

fn assert_same_outputs(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    assert_eq!(comparable_meta(a), comparable_meta(b));
    assert!(
        !b.join("checkpoint.bin").exists(),
        "a finished run deletes its checkpoint"
    );
}

fn samples_in(dir: &Path) -> usize {
    granshear_series::read_series(&dir.join("series.csv"))
        .unwrap()
        .len()
}

#[test]
fn lees_edwards_shear_resumes_to_the_same_bytes_two_threads() {
    let sc = small("small_packing_nu059_r1e-3");
    let d = sc.derived();
    let tmp = tempfile::tempdir().unwrap();
    let sp = specimen_file(&sc, tmp.path(), 2);
    let whole = tmp.path().join("whole");
    let meta = run(&sc, &opts(&whole, Some(&sp), 2, false)).unwrap();
    assert!(meta.complete);
    assert!(
        meta.notes[0].contains("neighbour list builds"),
        "{:?}",
        meta.notes
    );
    // stop twice, at steps that are neither sample steps nor the end, then finish
    let parts = tmp.path().join("parts");
    let (k1, k2) = (3 * d.sample_every + 7, d.shear_steps / 2 + 3);
    assert!(k2 < d.shear_steps && k1 < k2, "{k1} {k2} {}", d.shear_steps);
    for k in [k1, k2] {
        match run_resumable(&sc, &opts(&parts, Some(&sp), 2, false), &stop_at(k)).unwrap() {
            RunStatus::Stopped { step, .. } => assert_eq!(step, k),
            s => panic!("expected a stop at {k}, got {s:?}"),
        }
        // the partial series is readable and holds the samples up to step k
        assert_eq!(samples_in(&parts) as u64, k / d.sample_every + 1);
        let m = granshear_series::read_meta(&parts.join("run.json")).unwrap();
        assert!(!m.complete && m.steps == k);
        let c: RunCheckpoint = checkpoint::read(&parts.join("checkpoint.bin")).unwrap();
        let Stage::Shear(s) = &c.stage else {
            panic!("a shear checkpoint expected")
        };
        assert_eq!((s.done, c.threads, c.resumes), (k, 2, u32::from(k == k2)));
    }
    let resumed = CheckpointOptions {
        resume: Resume::Require,
        ..CheckpointOptions::disabled()
    };
    match run_resumable(&sc, &opts(&parts, Some(&sp), 2, false), &resumed).unwrap() {
        RunStatus::Complete { resumed_from, meta } => {
            assert_eq!(resumed_from, Some(k2));
            assert!(
                meta.notes.iter().any(|n| n.contains("resume 2")),
                "{:?}",
                meta.notes
            );
        }
        s => panic!("{s:?}"),
    }
    assert_same_outputs(
        &whole,
        &parts,
        &["series.csv", "windows.csv", "specimen.json"],
    );
    // the samples are not trivially equal: the run sheared the packing
    let r = granshear_series::read_series(&whole.join("series.csv")).unwrap();
    let last = r.last().unwrap();
    assert!(r.len() > 50 && last.p > 0.0 && last.sxz.abs() > 0.0);
}

#[test]
fn walls_driver_with_dump_and_own_preparation_resumes_to_the_same_bytes() {
    // no --specimen: the run prepares, and the checkpoint carries the prepared specimen
    let mut sc = small("small_packing_nu060_r1e-3_walls");
    sc.shear.strain = 0.3;
    let d = sc.derived();
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    run(&sc, &opts(&whole, None, 1, true)).unwrap();
    let parts = tmp.path().join("parts");
    let k = d.shear_steps / 3 + 1;
    let st = run_resumable(&sc, &opts(&parts, None, 1, true), &stop_at(k)).unwrap();
    assert!(matches!(st, RunStatus::Stopped { step, .. } if step == k));
    // the specimen is on disk before the first step, and a resume does not prepare again
    assert!(parts.join("specimen.json").exists());
    let t = std::time::Instant::now();
    let st = run_resumable(
        &sc,
        &opts(&parts, None, 1, true),
        &CheckpointOptions::every(60.0),
    )
    .unwrap();
    assert!(matches!(st, RunStatus::Complete { resumed_from: Some(r), .. } if r == k));
    eprintln!(
        "resumed {} of {} steps in {:.2} s",
        d.shear_steps - k,
        d.shear_steps,
        t.elapsed().as_secs_f64()
    );
    assert_same_outputs(
        &whole,
        &parts,
        &["series.csv", "windows.csv", "dump.lammpstrj"],
    );
    // both runs prepared: the same specimen except the preparation's wall time
    assert_eq!(comparable_specimen(&whole), comparable_specimen(&parts));
}

#[test]
fn a_checkpoint_of_another_run_is_refused_naming_the_field() {
    let mut sc = small("small_packing_nu059_r1e-3");
    sc.shear.strain = 0.1;
    let tmp = tempfile::tempdir().unwrap();
    let sp = specimen_file(&sc, tmp.path(), 1);
    let dir = tmp.path().join("r");
    let o = opts(&dir, Some(&sp), 1, false);
    // nothing to resume
    let e = run_resumable(
        &sc,
        &o,
        &CheckpointOptions {
            resume: Resume::Require,
            ..CheckpointOptions::disabled()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("--resume = ") && e.contains("no such file"),
        "{e}"
    );
    run_resumable(&sc, &o, &stop_at(50)).unwrap();
    let auto = CheckpointOptions::every(60.0);
    // another scene (a different rate changes the scene hash)
    let mut other = sc.clone();
    other.shear.rate = 2e-2;
    let e = run_resumable(&other, &o, &auto).unwrap_err().to_string();
    assert!(
        e.contains("scene_hash") && e.contains(&sc.hash()) && e.contains("--fresh"),
        "{e}"
    );
    // another thread count
    let e = run_resumable(&sc, &opts(&dir, Some(&sp), 2, false), &auto)
        .unwrap_err()
        .to_string();
    assert!(e.contains("threads = 1") && e.contains("allowed 2"), "{e}");
    // dump asked for now but not then
    let e = run_resumable(&sc, &opts(&dir, Some(&sp), 1, true), &auto)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("checkpoint") && e.contains("dump = no dump"),
        "{e}"
    );
    // prepared by the run instead of the reused specimen
    let e = run_resumable(&sc, &opts(&dir, None, 1, false), &auto)
        .unwrap_err()
        .to_string();
    assert!(e.contains("specimen = --specimen"), "{e}");
    // a different specimen file: same path, other bytes
    let sp2 = tmp.path().join("copy.json");
    let mut s = granshear_series::Specimen::read(&sp).unwrap();
    s.vel[0][0] += 1e-9;
    s.write(&sp2).unwrap();
    let e = run_resumable(&sc, &opts(&dir, Some(&sp2), 1, false), &auto)
        .unwrap_err()
        .to_string();
    assert!(e.contains("specimen") && e.contains("sha256"), "{e}");
    // a corrupt checkpoint is refused, not resumed and not overwritten
    let ck = dir.join("checkpoint.bin");
    let good = std::fs::read(&ck).unwrap();
    let mut bad = good.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    std::fs::write(&ck, &bad).unwrap();
    let e = run_resumable(&sc, &o, &auto).unwrap_err().to_string();
    assert!(e.contains("checksum"), "{e}");
    assert_eq!(std::fs::read(&ck).unwrap(), bad);
    // --fresh discards it and runs to the end
    let st = run_resumable(
        &sc,
        &o,
        &CheckpointOptions {
            resume: Resume::Fresh,
            ..CheckpointOptions::every(60.0)
        },
    )
    .unwrap();
    assert!(matches!(
        st,
        RunStatus::Complete {
            resumed_from: None,
            ..
        }
    ));
    assert!(!ck.exists());
}

#[test]
fn the_runs_own_preparation_resumes_in_every_stage_to_the_same_outputs() {
    let mut sc = small("small_packing_nu059_r1e-3");
    sc.shear.strain = 0.1;
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    run(&sc, &opts(&whole, None, 1, false)).unwrap();
    // preparation steps: stage (i) 1546, (ii) 6182, (iii) in blocks of 50
    let t = sc.scales().time;
    let dt = sc.derived().dt;
    let s1 = (sc.preparation.gas_time * t / dt).ceil() as u64;
    let s2 = (sc.preparation.compression_time * t / dt).ceil() as u64;
    let parts = tmp.path().join("parts");
    for g in [s1 / 2 + 1, s1 + s2 / 2 + 3, s1 + s2 + 100] {
        let ck = CheckpointOptions {
            stop_in_preparation: Some(g),
            ..CheckpointOptions::every(60.0)
        };
        match run_resumable(&sc, &opts(&parts, None, 1, false), &ck).unwrap() {
            RunStatus::Stopped { stage, step, .. } => assert_eq!((stage, step), ("preparation", g)),
            s => panic!("expected a stop at preparation step {g}, got {s:?}"),
        }
        let c: RunCheckpoint = checkpoint::read(&parts.join("checkpoint.bin")).unwrap();
        assert!(matches!(c.stage, Stage::Prepare(_)) && c.specimen.is_none());
    }
    let st = run_resumable(&sc, &opts(&parts, None, 1, false), &stop_at(40)).unwrap();
    assert!(matches!(
        st,
        RunStatus::Stopped {
            stage: "shear",
            step: 40,
            ..
        }
    ));
    let st = run_resumable(
        &sc,
        &opts(&parts, None, 1, false),
        &CheckpointOptions::every(60.0),
    )
    .unwrap();
    assert!(matches!(
        st,
        RunStatus::Complete {
            resumed_from: Some(40),
            ..
        }
    ));
    assert_same_outputs(&whole, &parts, &["series.csv", "windows.csv"]);
    assert_eq!(comparable_specimen(&whole), comparable_specimen(&parts));
}

#[test]
fn granshear_prepare_resumes_to_the_same_specimen_and_refuses_another_preparation() {
    use granshear_engine::prepare::{prepare_checkpoint_path, prepare_resumable, PrepareStatus};
    let sc = small("small_packing_nu059_r1e-3");
    let tmp = tempfile::tempdir().unwrap();
    let mut whole = prepare(&sc, 1, false).unwrap();
    let out = tmp.path().join("sp.json");
    let k = 4000; // in the compression
    let st = prepare_resumable(
        &sc,
        1,
        false,
        &out,
        &CheckpointOptions {
            stop_after: Some(k),
            ..CheckpointOptions::every(60.0)
        },
    )
    .unwrap();
    assert!(matches!(st, PrepareStatus::Stopped { step, .. } if step == k));
    let ck = prepare_checkpoint_path(&out);
    assert_eq!(ck, tmp.path().join("sp.json.checkpoint.bin"));
    assert!(ck.exists() && !out.exists());
    // another preparation (mu0) is refused naming the field; another shear rate is the same
    // preparation
    let mut other = sc.clone();
    other.preparation.mu0 = 0.4;
    let e = prepare_resumable(&other, 1, false, &out, &CheckpointOptions::every(60.0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("preparation_hash") && e.contains("--fresh"),
        "{e}"
    );
    let e = prepare_resumable(&sc, 2, false, &out, &CheckpointOptions::every(60.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("threads = 1"), "{e}");
    let mut faster = sc.clone();
    faster.shear.rate = 0.1;
    let st = prepare_resumable(&faster, 1, false, &out, &CheckpointOptions::every(60.0)).unwrap();
    let PrepareStatus::Complete {
        specimen: mut resumed,
        resumed_from,
    } = st
    else {
        panic!("{st:?}")
    };
    assert_eq!(resumed_from, Some(k));
    assert!(!ck.exists());
    // the file holds it (to the last digit or so: serde_json's float parsing is not
    // correctly rounded, so the text does not read back bit for bit)
    let on_disk = granshear_series::Specimen::read(&out).unwrap();
    let worst = on_disk
        .pos
        .iter()
        .zip(&resumed.pos)
        .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0f64, f64::max);
    assert!(worst <= 1e-14, "specimen file vs memory: {worst:e}");
    whole.wall_time_s = 0.0;
    resumed.wall_time_s = 0.0;
    assert!(whole == resumed, "the resumed preparation differs");
    assert!(whole.z0 > 0.0 || whole.p0 >= 0.0);
}
