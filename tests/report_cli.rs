//! `granshear report RUN... --out DIR`: the suite's report page from existing run directories.
//! Runs of two codes on one scene hash are compared (their steady means, by the comparator of
//! `granshear compare`) and the page says what was compared; runs of one code are only plotted;
//! bad input exits 2 and writes nothing. Synthetic series are written with the series crate.

use assert_cmd::Command;
use granshear_compare::stats::synth::ar1;
use granshear_series::{write_meta, write_series, RunMeta, Sample, FORMAT_VERSION};
use std::path::{Path, PathBuf};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granshear"))
}

fn meta(code: &str, seed: u64) -> RunMeta {
    RunMeta {
        format_version: FORMAT_VERSION,
        code: code.into(),
        code_version: "test".into(),
        git_commit: "unknown".into(),
        scene_name: "synth".into(),
        // as granshear writes it: the scene hash covers the seed
        scene_hash: format!("h{seed}"),
        scene: serde_json::json!({
            "seed": seed,
            "preparation": {"nu": 0.6},
            "shear": {"rate": 1e-4, "window": 0.01},
            "contact": {"mu": 0.3},
        }),
        driver: "lees-edwards".into(),
        seed,
        dt: 0.02,
        threads: 1,
        particles: 1000,
        steps: 20000,
        wall_time_s: 1.0,
        shear_wall_time_s: 1.0,
        steps_per_s: 2e4,
        particle_steps_per_s: 2e7,
        complete: true,
        notes: vec![],
        build: None,
    }
}

/// Z relaxing from 3 to `z_ss`, p* = 1e-2 (Z - 4)^2, T*, sxz = 0.3 p; strain steps of 1e-3.
fn samples(seed: u64, z_ss: f64, n: usize) -> Vec<Sample> {
    let nz = ar1(n, 0.8, 0.0, 0.03, seed * 3);
    let np = ar1(n, 0.8, 0.0, 0.02, seed * 3 + 1);
    let nt = ar1(n, 0.5, 0.0, 0.1, seed * 3 + 2);
    (0..n)
        .map(|i| {
            let g = i as f64 * 1e-3;
            let z = z_ss + (3.0 - z_ss) * (-g / 0.1).exp() + nz[i];
            let p = 1e-2 * (z - 4.0).max(0.05).powi(2) * (1.0 + np[i]);
            Sample {
                step: i as u64 * 10,
                t: g * 1e4,
                strain: g,
                z,
                p,
                temp: 1e-6 * (1.0 + nt[i]),
                sxz: 0.3 * p,
                ..Sample::default()
            }
        })
        .collect()
}

fn write_run(dir: &Path, name: &str, code: &str, seed: u64) -> PathBuf {
    let d = dir.join(name);
    write_series(&d.join("series.csv"), &samples(seed, 5.0, 2000)).unwrap();
    write_meta(&d.join("run.json"), &meta(code, seed)).unwrap();
    d
}

#[test]
fn report_of_runs_compares_two_codes_and_rejects_bad_input() {
    let t = tempfile::tempdir().unwrap();
    let a1 = write_run(t.path(), "a1", "code-a", 1);
    let a2 = write_run(t.path(), "a2", "code-a", 3);
    let b1 = write_run(t.path(), "b1", "code-b", 2);
    let b2 = write_run(t.path(), "b2", "code-b", 4);
    let out = t.path().join("rep");
    let o = bin()
        .arg("report")
        .args([&a1, &a2, &b1, &b2])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains("Compared code-a against code-b")
            && html.contains("steady means of Z, p*, T* and the onset strain")
            && html.contains("banner pass"),
        "{html}"
    );
    for f in [
        "synth-Z.svg",
        "synth-p.svg",
        "synth-T.svg",
        "synth-code-a-code-b-compare.txt",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(j["status"], "pass", "{j}");
    // Z, p, T and the onset strain
    assert_eq!(j["counts"]["pass"], 4, "{j}");
    assert_eq!(j["provenance"].as_array().unwrap().len(), 4);
    assert!(out.join("junit.xml").exists());

    // the seeds of one scene are pooled (four runs, one section); a run at another rate is a
    // scene of its own, not compared with the first
    let other = t.path().join("c1");
    write_series(&other.join("series.csv"), &samples(7, 5.0, 2000)).unwrap();
    let mut m = meta("code-b", 7);
    m.scene["shear"]["rate"] = serde_json::json!(3e-4);
    write_meta(&other.join("run.json"), &m).unwrap();
    let two = t.path().join("two");
    let o = bin()
        .arg("report")
        .args([&a1, &a2, &b1, &b2, &other])
        .arg("--out")
        .arg(&two)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(two.join("report.json")).unwrap()).unwrap();
    assert_eq!(j["counts"]["pass"], 4, "{j}");
    let html = std::fs::read_to_string(two.join("index.html")).unwrap();
    assert_eq!(
        html.matches("Compared code-a against code-b").count(),
        1,
        "{html}"
    );
    assert!(html.contains("Not compared"), "{html}");

    // one code only: figures and provenance, no verdict, exit 0
    let solo = t.path().join("solo");
    bin()
        .arg("report")
        .args([&a1, &a2])
        .arg("--out")
        .arg(&solo)
        .assert()
        .success();
    let html = std::fs::read_to_string(solo.join("index.html")).unwrap();
    assert!(
        html.contains("NO CHECKS")
            && html.contains("Not compared")
            && solo.join("synth-Z.svg").exists(),
        "{html}"
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(solo.join("report.json")).unwrap()).unwrap();
    assert_eq!(
        (j["status"].as_str(), j["exit_code"].as_u64()),
        (Some("pass"), Some(0)),
        "{j}"
    );

    // bad input: exit 2 naming it, nothing written
    let bare = t.path().join("bare");
    write_series(&bare.join("series.csv"), &samples(5, 5.0, 2000)).unwrap();
    let copy = write_run(t.path(), "a1-copy", "code-a", 1);
    let cases: [(&str, Vec<PathBuf>, &str); 4] = [
        (
            "missing run",
            vec![a1.clone(), t.path().join("nope")],
            "nope",
        ),
        ("no run.json", vec![a1.clone(), bare.clone()], "run.json"),
        (
            "the same run twice",
            vec![a1.clone(), a1.clone(), b1.clone()],
            "a1",
        ),
        (
            "one seed twice in a code's ensemble",
            vec![a1.clone(), copy.clone(), b1.clone()],
            "seed",
        ),
    ];
    for (what, runs, needle) in cases {
        let bad = t.path().join("bad");
        let o = bin()
            .arg("report")
            .args(&runs)
            .arg("--out")
            .arg(&bad)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(needle), "{what}: stderr lacks {needle}: {err}");
        assert!(!bad.exists(), "{what}: {} was written", bad.display());
    }
}

/// A run as `granshear import` writes it (its own writer): run.json with `imported: true` and
/// the `source` of the file.
fn write_imported(dir: &Path, name: &str, code: &str, seed: u64) -> PathBuf {
    let d = dir.join(name);
    // named as a suite's replica: still one ensemble with the other seeds of the scene
    let mut m = meta(code, seed);
    m.scene_name = format!("synth-seed{seed}");
    m.scene["name"] = serde_json::json!(m.scene_name);
    let imp = granshear_peers::import::Imported {
        meta: m,
        source: granshear_peers::import::Source {
            path: dir.join(format!("{name}.log")),
            sha256: format!("{seed:02}").repeat(32),
            code: code.into(),
            code_version: "29 Sep 2021".into(),
        },
        samples: samples(seed, 5.0, 2000),
    };
    granshear_peers::import::write(&imp, &d).unwrap();
    d
}

#[test]
fn report_of_runs_marks_imported_runs() {
    let t = tempfile::tempdir().unwrap();
    let a1 = write_run(t.path(), "a1", "code-a", 1);
    let a2 = write_run(t.path(), "a2", "code-a", 3);
    let b1 = write_imported(t.path(), "b1", "code-b", 2);
    let b2 = write_imported(t.path(), "b2", "code-b", 4);
    let out = t.path().join("rep");
    let o = bin()
        .arg("report")
        .args([&a1, &a2, &b1, &b2])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let b1_log = t.path().join("b1.log").display().to_string();
    for needle in [
        "2 imported run(s)",
        "<span class=\"imp\">imported</span>",
        &format!("imported from {b1_log} (sha256 020202020202..., code-b version 29 Sep 2021)"),
        "code-a vs code-b (imported)",
        "2 of the 4 runs were imported",
    ] {
        assert!(html.contains(needle), "`{needle}` not in {html}");
    }
    // the runs granshear ran are not marked
    assert_eq!(
        html.matches("<span class=\"imp\">imported</span>").count(),
        3
    );
    // the figures' legends say it too
    let z = std::fs::read_to_string(out.join("synth-Z.svg")).unwrap();
    assert!(z.contains("code-b (imported"), "{z}");
    assert!(!z.contains("code-a (imported"));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(j["imported_runs"], 2, "{j}");
    let prov = j["provenance"].as_array().unwrap();
    let marked: Vec<&serde_json::Value> = prov
        .iter()
        .filter(|p| p.get("imported").is_some())
        .collect();
    assert_eq!(marked.len(), 2, "{j}");
    for p in &marked {
        assert_eq!(p["code"], "code-b");
        assert_eq!(p["imported"]["code_version"], "29 Sep 2021");
        assert!(p["imported"]["path"].as_str().unwrap().ends_with(".log"));
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.matches("code-b (imported)").count() >= 2, "{md}");
}

/// A required quantity that one code's runs do not measure (an empty `T` column) is not shown
/// to agree: `report` marks it SKIPPED and exits 1, `compare` says INCONCLUSIVE and exits 1;
/// the same runs with T measured agree (exit 0).
#[test]
fn an_unmeasured_required_quantity_is_not_an_agreement() {
    let t = tempfile::tempdir().unwrap();
    let a: Vec<PathBuf> = [1, 3]
        .iter()
        .map(|&s| write_run(t.path(), &format!("a{s}"), "code-a", s))
        .collect();
    let b: Vec<PathBuf> = [2, 4]
        .iter()
        .map(|&s| {
            let d = t.path().join(format!("b{s}"));
            let mut x = samples(s, 5.0, 2000);
            for q in &mut x {
                q.temp = f64::NAN;
            }
            write_series(&d.join("series.csv"), &x).unwrap();
            write_meta(&d.join("run.json"), &meta("code-b", s)).unwrap();
            d
        })
        .collect();
    let out = t.path().join("rep");
    let o = bin()
        .arg("report")
        .args(a.iter().chain(&b))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(o.status.code(), Some(1), "{j}");
    assert_eq!(
        (
            j["counts"]["pass"].as_u64(),
            j["counts"]["skipped"].as_u64()
        ),
        (Some(3), Some(1)),
        "{j}"
    );
    let o = bin()
        .arg("compare")
        .arg("--a")
        .args(&a)
        .arg("--b")
        .args(&b)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("VERDICT: INCONCLUSIVE") && text.contains("T (not measured)"),
        "{text}"
    );
    // with T measured on both sides the same runs agree
    let b2: Vec<PathBuf> = [2, 4]
        .iter()
        .map(|&s| write_run(t.path(), &format!("c{s}"), "code-b", s))
        .collect();
    let o = bin()
        .arg("compare")
        .arg("--a")
        .args(&a)
        .arg("--b")
        .args(&b2)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}
