//! `granshear gate` and `granshear gate accept` from the command line, on a copy of the gate
//! with 5 seeds in a temporary directory (about 25 CPU-seconds; 5 seeds are the fewest for which identical ensembles show p within its margin: with 3, t(0.95, 2) = 2.9 leaves it inconclusive): exit 2 for unusable input (no
//! baseline, stale scene, bad --inject, empty --why), accept records provenance and history,
//! exit 0 against the fresh baseline, exit 1 with a named failure under an injected fault.

use assert_cmd::Command;
use predicates::prelude::PredicateBooleanExt;
use predicates::str::contains;
use std::path::Path;

fn gate_copy(dir: &Path) -> std::path::PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("decks/gate");
    for scene in ["gate_dense.toml", "gate_gas.toml"] {
        std::fs::copy(src.join(scene), dir.join(scene)).unwrap();
    }
    let g = std::fs::read_to_string(src.join("gate.toml"))
        .unwrap()
        .replace("../../reference/baselines", "baselines")
        .replace(
            "seeds = [1, 2, 3, 4, 5, 6, 7, 8]",
            "seeds = [1, 2, 3, 4, 5]",
        )
        .replace("peers = [\"lammps\"]", "peers = []");
    let p = dir.join("gate.toml");
    std::fs::write(&p, g).unwrap();
    p
}

fn granshear() -> Command {
    Command::cargo_bin("granshear").unwrap()
}

#[test]
fn gate_cli_exit_codes_accept_and_history() {
    let t = tempfile::tempdir().unwrap();
    let gate = gate_copy(t.path());
    let work = t.path().join("work");
    let args = |extra: &[&str]| {
        let mut v = vec![
            "gate".to_string(),
            "--gate".into(),
            gate.display().to_string(),
            "--work".into(),
            work.display().to_string(),
            "--quiet".into(),
        ];
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    // no baseline yet: unusable, exit 2, says how to make one
    granshear()
        .args(args(&[]))
        .assert()
        .code(2)
        .stderr(contains("no baseline").and(contains("gate accept")));
    granshear()
        .args(args(&["--inject", "kt=2"]))
        .assert()
        .code(2)
        .stderr(contains("--inject").and(contains("allowed")));
    granshear()
        .args(args(&["accept", "--why", " "]))
        .assert()
        .code(2)
        .stderr(contains("--why"));
    granshear()
        .args(args(&[
            "accept",
            "--why",
            "first baseline of the test copy",
            "--who",
            "tester",
        ]))
        .assert()
        .code(0)
        .stdout(contains("no previous baseline"));
    let sdir = t.path().join("baselines/gate_dense");
    let prov: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sdir.join("PROVENANCE.json")).unwrap())
            .unwrap();
    assert_eq!(prov["granshear"]["accepted_by"], "tester");
    assert_eq!(prov["granshear"]["why"], "first baseline of the test copy");
    assert_eq!(prov["seeds"], serde_json::json!([1, 2, 3, 4, 5]));
    assert_eq!(prov["granshear"]["runs"].as_array().unwrap().len(), 5);
    // every run's prepared state, for the prepared-state layer, in a structured field
    for r in prov["granshear"]["runs"].as_array().unwrap() {
        let p = &r["prepared"];
        assert!(p["z0"].as_f64().unwrap() > 0.0, "{r}");
        assert_eq!(p["stage_times"].as_array().unwrap().len(), 3, "{r}");
        assert!(
            p["nu"].as_f64().is_some() && p["ke_final"].as_f64().is_some(),
            "{r}"
        );
    }
    assert!(prov["granshear"]["git_commit"].as_str().unwrap().len() >= 7);
    // The build's provenance, embedded at build time, with the SIMD level the runs used.
    let build = &prov["granshear"]["build"];
    assert_eq!(build["git_commit"], prov["granshear"]["git_commit"]);
    assert!(build["git_dirty"].is_boolean(), "{build}");
    assert!(
        build["rustc"].as_str().unwrap().starts_with("rustc "),
        "{build}"
    );
    assert!(
        build["target_features"].as_str().unwrap().contains("sse2"),
        "{build}"
    );
    assert!(
        ["scalar", "avx2", "avx512"].contains(&build["simd"].as_str().unwrap()),
        "{build}"
    );
    assert!(sdir.join("granshear/seed-1/specimen.json").is_file());
    // the same engine passes against it on every SIMD level this CPU has (one thread: the
    // baseline's bits; two threads, a new realisation, are judged statistically by the
    // default gate and left out here, where 5 seeds would make that a coin toss); the narrower
    // levels give the widest one's bits
    let junit = t.path().join("gate.xml");
    let junit_arg = junit.display().to_string();
    let out = granshear()
        .args(args(&["--threads", "1", "--junit", &junit_arg]))
        .assert()
        .code(0);
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(
        text.contains("GATE: PASS") && text.contains("byte-identical to the baseline: 5/5"),
        "{text}"
    );
    assert!(
        text.contains("scene gate_dense on scalar, 1 thread: PASS"),
        "{text}"
    );
    assert!(
        text.contains("prepared state: the 5 specimens prepared now against the baseline's (from PROVENANCE.json (5))"),
        "{text}"
    );
    if text.contains("on avx2, 1 thread") {
        assert!(
            text.contains("to the widest SIMD level's at this thread count: 5/5"),
            "{text}"
        );
    }
    if text.contains("on avx512, 1 thread") || text.contains("on avx2, 1 thread") {
        assert!(text.contains("code paths: "), "{text}");
    }
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("failures=\"0\" errors=\"0\"") && xml.contains("name=\"gate verdict\""),
        "{xml}"
    );
    granshear()
        .args(args(&["--simd", "avx1024"]))
        .assert()
        .code(2)
        .stderr(contains("--simd").and(contains("scalar, avx2, avx512")));
    // a deliberate fault fails, and the table and the JUnit file name what failed
    granshear()
        .args(args(&[
            "--inject",
            "no-le-velocity-shift",
            "--junit",
            &junit_arg,
            "--simd",
            "widest",
            "--threads",
            "1",
        ]))
        .assert()
        .code(1)
        .stdout(contains("GATE: FAIL").and(contains("vs baseline: T differ")));
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("name=\"steady T vs baseline\" time=\"0.000\"><failure type=\"FAIL\" message=\"T: differ vs baseline"),
        "{xml}"
    );
    // a second acceptance appends to the history and records what the gate said before
    granshear()
        .args(args(&[
            "accept",
            "--why",
            "second acceptance, same engine",
            "--who",
            "tester",
        ]))
        .assert()
        .code(0)
        .stdout(contains("the gate said before: pass"));
    let hist = std::fs::read_to_string(sdir.join("HISTORY.jsonl")).unwrap();
    assert_eq!(hist.lines().count(), 2, "{hist}");
    assert!(hist.contains("\"gate_before\":\"pass\""), "{hist}");
    // a changed scene makes the baseline stale: exit 2, not a physics verdict
    let sc = t.path().join("gate_dense.toml");
    let text = std::fs::read_to_string(&sc)
        .unwrap()
        .replace("mu = 0.3", "mu = 0.31");
    std::fs::write(&sc, text).unwrap();
    granshear()
        .args(args(&[]))
        .assert()
        .code(2)
        .stderr(contains("the scene changed"));
}
