//! `granshear run` on bad scene input: a clear error naming the field, the value and the allowed
//! range, a non-zero exit, and nothing written. And one tiny successful run.

use assert_cmd::Command;
use std::path::Path;

const GOOD: &str = r#"
name = "cli_tiny"
seed = 5
[particles]
count = 300
[preparation]
nu0 = 0.5
mu0 = 0.0
nu = 0.55
gas_time = 10.0
compression_time = 50.0
max_relax_time = 20.0
[shear]
rate = 1e-2
strain = 0.01
"#;

fn run_scene(text: &str, dir: &Path) -> (assert_cmd::assert::Assert, std::path::PathBuf) {
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    let a = Command::cargo_bin("granshear")
        .unwrap()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .assert();
    (a, out)
}

#[test]
fn bad_scene_input_is_rejected_and_nothing_is_written() {
    let cases: [(&str, String, &[&str]); 6] = [
        (
            "unknown field",
            GOOD.replace("mu0 = 0.0", "mu0 = 0.0\ncolour = 3"),
            &["colour"],
        ),
        (
            "nu outside (0, 0.74)",
            GOOD.replace("nu = 0.55", "nu = 0.8"),
            &["preparation.nu", "0.8", "(0, 0.74)"],
        ),
        (
            "e outside (0, 1]",
            GOOD.replace("[preparation]", "[contact]\nen = 1.5\n[preparation]"),
            &["contact.en", "1.5", "(0, 1]"],
        ),
        (
            "negative stiffness",
            GOOD.replace("[preparation]", "[contact]\nkn = -2.0\n[preparation]"),
            &["contact.kn", "-2", "> 0"],
        ),
        (
            "dt above the stability limit",
            GOOD.replace(
                "[preparation]",
                "[integration]\ndt_over_tc = 0.5\n[preparation]",
            ),
            &["integration.dt_over_tc", "0.5", "0.25"],
        ),
        (
            "box too small for N",
            GOOD.replace("count = 300", "count = 10"),
            &["particles.count", "10", "L >="],
        ),
    ];
    for (what, text, needles) in cases {
        let dir = tempfile::tempdir().unwrap();
        let (a, out) = run_scene(&text, dir.path());
        let a = a.failure().code(2);
        let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        for n in needles {
            assert!(err.contains(n), "{what}: stderr lacks `{n}`: {err}");
        }
        assert!(!out.exists(), "{what}: {} was created", out.display());
    }
}

#[test]
fn tiny_run_writes_series_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let (a, out) = run_scene(GOOD, dir.path());
    a.success();
    for f in ["series.csv", "run.json", "windows.csv", "specimen.json"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(meta["code"], "granshear");
    assert_eq!(meta["complete"], true);
    assert!(meta["git_commit"].as_str().unwrap().len() >= 7);
    // the same run, reused, with --json: one JSON object on stdout, "1 thread" in the text
    let a = Command::cargo_bin("granshear")
        .unwrap()
        .args([
            "run",
            dir.path().join("scene.toml").to_str().unwrap(),
            "--out",
        ])
        .arg(dir.path().join("again"))
        .args([
            "--specimen",
            out.join("specimen.json").to_str().unwrap(),
            "--quiet",
            "--json",
        ])
        .assert()
        .success();
    let j: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    assert_eq!(
        (j["run"]["code"].as_str(), j["run"]["threads"].as_u64()),
        (Some("granshear"), Some(1))
    );
    assert!(j["final"]["Z"].is_number(), "{j}");
    let text = Command::cargo_bin("granshear")
        .unwrap()
        .args([
            "run",
            dir.path().join("scene.toml").to_str().unwrap(),
            "--out",
        ])
        .arg(dir.path().join("third"))
        .args([
            "--specimen",
            out.join("specimen.json").to_str().unwrap(),
            "--quiet",
        ])
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&text.get_output().stdout).into_owned();
    assert!(stdout.contains(" 1 thread, "), "{stdout}");
    // granshear plot overlays the runs in one page; an unreadable run writes nothing
    let page = dir.path().join("plot");
    Command::cargo_bin("granshear")
        .unwrap()
        .arg("plot")
        .arg(&out)
        .arg(dir.path().join("again"))
        .arg("--out")
        .arg(&page)
        .assert()
        .success();
    let html = std::fs::read_to_string(page.join("index.html")).unwrap();
    assert!(
        html.contains("2 run(s)") && html.contains("<img src=\"Z.svg\""),
        "{html}"
    );
    assert!(std::fs::read_to_string(page.join("Z.svg"))
        .unwrap()
        .contains("again (granshear, seed 5)"));
    let bad = dir.path().join("plot-bad");
    Command::cargo_bin("granshear")
        .unwrap()
        .arg("plot")
        .arg(dir.path().join("no-such-run"))
        .arg("--out")
        .arg(&bad)
        .assert()
        .code(2);
    assert!(!bad.exists());
    // --version names the commit
    let v = Command::cargo_bin("granshear")
        .unwrap()
        .arg("--version")
        .assert()
        .success();
    let v = String::from_utf8_lossy(&v.get_output().stdout).into_owned();
    assert!(v.starts_with("granshear ") && v.contains("(commit "), "{v}");
}
