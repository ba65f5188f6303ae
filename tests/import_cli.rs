//! `granshear import` through the command line: a LAMMPS run made by hand from a generated deck
//! (not through `external`) imported into a run directory whose series equals, bit for bit,
//! `external`'s run of the same scene and seed, and which `compare` accepts; bad inputs (a
//! missing file, an unknown or wrong code, another scene's log, a missing column) exit 2 naming
//! what is wrong, and write nothing.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granshear"))
}

/// N = 500 from the gas, a short preparation and a shear to strain 0.2 (20 windows of 0.01 for
/// `compare`): about 2000 LAMMPS steps in all.
const SCENE: &str = r#"
name = "import-cli"
seed = 7
[particles]
count = 500
[preparation]
nu0 = 0.3
mu0 = 0.0
nu = 0.4
gas_time = 5.0
compression_time = 20.0
max_relax_time = 10.0
[shear]
rate = 1e-2
strain = 0.2
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Run `granshear import` and return (exit code, stderr).
fn import(log: &Path, code: &str, scene: &Path, out: &Path) -> (i32, String) {
    let o = bin()
        .args(["import", "--code", code])
        .arg(log)
        .arg("--scene")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

fn refused(log: &Path, code: &str, scene: &Path, out: &Path, needles: &[&str]) {
    let (rc, err) = import(log, code, scene, out);
    assert_eq!(rc, 2, "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
    assert!(!out.exists(), "{} was written: {err}", out.display());
}

#[test]
fn inputs_refused_without_a_program() {
    let d = tempfile::tempdir().unwrap();
    let scene = write(d.path(), "scene.toml", SCENE);
    let out = d.path().join("out");
    refused(
        &d.path().join("no-such.log"),
        "lammps",
        &scene,
        &out,
        &["no-such.log", "cannot read"],
    );
    // an unknown code: clap lists the registered peers
    refused(
        &d.path().join("no-such.log"),
        "gromacs",
        &scene,
        &out,
        &["gromacs", "lammps", "liggghts"],
    );
    let not_a_log = write(d.path(), "notes.txt", "some notes\n");
    refused(
        &not_a_log,
        "lammps",
        &scene,
        &out,
        &["notes.txt:1", "not a lammps log"],
    );
}

#[test]
fn hand_run_lammps_log_imports_to_the_external_series() {
    if !granshear_peers::run::available_or_skip(granshear_peers::Code::Lammps) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let scene = write(d.path(), "scene.toml", SCENE);
    // the deck, then LAMMPS by hand in its directory, as a user would
    let hand = d.path().join("hand");
    bin()
        .args(["deck", scene.to_str().unwrap(), "--code", "lammps", "--out"])
        .arg(&hand)
        .assert()
        .success();
    let lmp = granshear_peers::run::find_program(granshear_peers::Code::Lammps).unwrap();
    let mut cmd = std::process::Command::new(lmp);
    cmd.current_dir(&hand)
        .args([
            "-in",
            "in.granshear",
            "-log",
            "log.lammps",
            "-screen",
            "none",
        ])
        .stdout(std::process::Stdio::null());
    let ran =
        granshear_peers::launch::launch(&mut cmd, std::time::Duration::from_secs(300), &mut || {})
            .unwrap();
    assert!(ran.success(), "{:?}", ran.status);
    let log = hand.join("log.lammps");

    let imp = d.path().join("imported");
    let (rc, err) = import(&log, "lammps", &scene, &imp);
    assert_eq!(rc, 0, "{err}");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(imp.join("run.json")).unwrap()).unwrap();
    assert_eq!(meta["imported"], true);
    assert_eq!(meta["code"], "lammps");
    assert_eq!(meta["complete"], true);
    let sha = granshear_series::sha256_hex(&std::fs::read(&log).unwrap());
    assert_eq!(meta["source"]["sha256"], sha.as_str());
    assert!(meta["source"]["path"]
        .as_str()
        .unwrap()
        .ends_with("log.lammps"));
    assert!(meta["code_version"].as_str().unwrap().contains("2021"));

    // external's run of the same scene and seed: the same series, bit for bit
    let ext = d.path().join("external");
    bin()
        .args(["external", scene.to_str().unwrap(), "--code", "lammps"])
        .args(["--quiet", "--out"])
        .arg(&ext)
        .assert()
        .success();
    assert_eq!(
        std::fs::read(imp.join("series.csv")).unwrap(),
        std::fs::read(ext.join("series.csv")).unwrap()
    );
    // and compare reads the imported directory as any run of the code
    let o = bin()
        .args(["compare"])
        .arg(&imp)
        .arg(&ext)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    // (one short run a side: its verdicts are inconclusive, exit 1; unusable input would be 2)
    assert!(matches!(o.status.code(), Some(0 | 1)), "{text}");
    assert!(text.contains("imported [1 run(s): lammps]"), "{text}");

    // another seed of the scene: the log's header names another scene hash
    let other = write(
        d.path(),
        "other.toml",
        &SCENE.replace("seed = 7", "seed = 8"),
    );
    let bad = d.path().join("bad");
    refused(
        &log,
        "lammps",
        &other,
        &bad,
        &["log.lammps:", "scene hash", "seed"],
    );
    // the wrong program
    refused(
        &log,
        "liggghts",
        &scene,
        &bad,
        &["log.lammps:1", "not a liggghts log"],
    );
    // a scene with another time step (no generated header to compare hashes with)
    let text = std::fs::read_to_string(&log).unwrap();
    let headless: String = text
        .lines()
        .filter(|l| !l.starts_with("# granshear deck"))
        .map(|l| format!("{l}\n"))
        .collect();
    let headless_log = write(d.path(), "headless.log", &headless);
    let dt2 = write(
        d.path(),
        "dt2.toml",
        &SCENE.replace("[shear]", "[integration]\ndt_over_tc = 0.01\n[shear]"),
    );
    refused(
        &headless_log,
        "lammps",
        &dt2,
        &bad,
        &["headless.log:", "timestep"],
    );
    // a missing column: v_T renamed in the shear run's thermo
    let no_t = write(d.path(), "no_t.log", &text.replace(" v_T ", " v_Tlab "));
    refused(
        &no_t,
        "lammps",
        &scene,
        &bad,
        &["no_t.log:", "`v_T`", "missing"],
    );
    // a truncated log
    let cut = write(
        d.path(),
        "cut.log",
        &text[..text.rfind("Loop time").unwrap()],
    );
    refused(
        &cut,
        "lammps",
        &scene,
        &bad,
        &["cut.log:", "GRANSHEAR_SHEAR_END"],
    );
}

/// N = 256 packing at nu = 0.60 (the Yade test scene's protocol), FrictVisco conventions (no
/// tangential dashpot), sheared to strain 0.1: about 300 Yade steps.
const YADE_SCENE: &str = r#"
name = "import-cli-yade"
seed = 3
[particles]
count = 256
[contact]
tangential_damping = false
[preparation]
nu0 = 0.56
mu0 = 0.5
nu = 0.60
compression_time = 500.0
gas_time = 50.0
max_relax_time = 2000.0
ke_threshold = 1e-10
background_damping = 0.1
[shear]
rate = 1e-2
strain = 0.1
"#;

#[test]
fn hand_run_yade_output_imports_to_the_external_series() {
    if !granshear_peers::run::available_or_skip(granshear_peers::Code::Yade) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let scene = write(d.path(), "scene.toml", YADE_SCENE);
    let spec = d.path().join("specimen.json");
    bin()
        .args(["prepare", scene.to_str().unwrap(), "--out"])
        .arg(&spec)
        .assert()
        .success();
    // the script, then Yade by hand in its directory
    let hand = d.path().join("hand");
    bin()
        .args(["deck", scene.to_str().unwrap(), "--code", "yade"])
        .args(["--from", "specimen", "--specimen"])
        .arg(&spec)
        .arg("--out")
        .arg(&hand)
        .assert()
        .success();
    let yade = granshear_peers::run::find_program(granshear_peers::Code::Yade).unwrap();
    let mut cmd = std::process::Command::new(yade);
    cmd.current_dir(&hand)
        .args(["-j1", "-n", "-x", "in.granshear.py"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    let ran =
        granshear_peers::launch::launch(&mut cmd, std::time::Duration::from_secs(300), &mut || {})
            .unwrap();
    assert!(ran.success(), "{:?}", ran.status);
    let csv = hand.join("yade.csv");

    let imp = d.path().join("imported");
    let (rc, err) = import(&csv, "yade", &scene, &imp);
    assert_eq!(rc, 0, "{err}");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(imp.join("run.json")).unwrap()).unwrap();
    assert_eq!(
        (&meta["imported"], &meta["code"], &meta["complete"]),
        (
            &serde_json::json!(true),
            &serde_json::json!("yade"),
            &serde_json::json!(true)
        )
    );
    assert!(meta["code_version"].as_str().unwrap().contains("2023"));

    // external's run of the same scene from the same specimen: the same series, bit for bit
    let ext = d.path().join("external");
    bin()
        .args(["external", scene.to_str().unwrap(), "--code", "yade"])
        .args(["--from", "specimen", "--specimen"])
        .arg(&spec)
        .args(["--quiet", "--out"])
        .arg(&ext)
        .assert()
        .success();
    assert_eq!(
        std::fs::read(imp.join("series.csv")).unwrap(),
        std::fs::read(ext.join("series.csv")).unwrap()
    );

    let bad = d.path().join("bad");
    // another seed: another scene hash
    let other = write(
        d.path(),
        "other.toml",
        &YADE_SCENE.replace("seed = 3", "seed = 4"),
    );
    refused(
        &csv,
        "yade",
        &other,
        &bad,
        &["yade.csv:", "scene hash", "seed"],
    );
    // a ViscEl run (the law with the periodic-image bug) is refused by name
    let text = std::fs::read_to_string(&csv).unwrap();
    let viscel = write(
        d.path(),
        "viscel.csv",
        &text.replace(" law frictvisco ", " law viscel "),
    );
    refused(
        &viscel,
        "yade",
        &scene,
        &bad,
        &["viscel.csv:2", "law viscel"],
    );
    // a LAMMPS log is not a Yade output, and a Yade output is not a LAMMPS log
    refused(&csv, "lammps", &scene, &bad, &["yade.csv"]);
    let headless = write(
        d.path(),
        "headless.csv",
        &text
            .lines()
            .skip(1)
            .map(|l| format!("{l}\n"))
            .collect::<String>(),
    );
    refused(
        &headless,
        "yade",
        &scene,
        &bad,
        &["headless.csv:1", "GRANSHEAR_YADE_VERSION"],
    );
    // a run that did not finish
    let cut: String = text
        .lines()
        .filter(|l| !l.starts_with("# GRANSHEAR_YADE_DONE"))
        .map(|l| format!("{l}\n"))
        .collect();
    let cut = write(d.path(), "cut.csv", &cut);
    refused(&cut, "yade", &scene, &bad, &["cut.csv", "did not finish"]);
}
