//! `granshear deck` and `granshear external` through the command line: decks written for both
//! programs, conventions a program cannot do refused with the field named and nothing written, a
//! missing program reported with its install command, and (when LAMMPS is installed, always under
//! CI) a real external run producing series.csv and run.json.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granshear"))
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const SCENE: &str = r#"
name = "cli-peers"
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
strain = 0.02
"#;

fn write_scene(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn deck_from_gas_for_lammps() {
    let d = tempfile::tempdir().unwrap();
    let scene = write_scene(d.path(), SCENE);
    let out = d.path().join("deck");
    let a = bin()
        .args(["deck", scene.to_str().unwrap(), "--code", "lammps", "--out"])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&a.get_output().stdout).to_string();
    assert!(stdout.contains("in.granshear"), "{stdout}");
    let input = std::fs::read_to_string(out.join("in.granshear")).unwrap();
    assert!(input.contains("pair_style gran/hooke/history"));
    assert!(input.contains("fix gs_le all deform 1 xz erate ${rate} remap v"));
    assert!(input.contains("\nvariable rate index 0.01 "));
    let data = std::fs::read_to_string(out.join("data.granshear")).unwrap();
    assert!(data.contains("500 atoms") && data.contains("xy xz yz") && data.contains("Velocities"));
    assert_eq!(
        data.lines()
            .filter(|l| l.split_whitespace().count() == 7)
            .count(),
        2 * 500
    );
}

#[test]
fn liggghts_refuses_lees_edwards_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let scene = write_scene(d.path(), SCENE);
    let out = d.path().join("deck");
    let a = bin()
        .args([
            "deck",
            scene.to_str().unwrap(),
            "--code",
            "liggghts",
            "--out",
        ])
        .arg(&out)
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(
        err.contains("contact.sliding") && err.contains("spring-only"),
        "{err}"
    );
    assert!(!out.exists());
    let spring_only = SCENE.replace(
        "[preparation]",
        "[contact]\nsliding = \"spring-only\"\n[preparation]",
    );
    let scene = write_scene(d.path(), &spring_only);
    let a = bin()
        .args([
            "deck",
            scene.to_str().unwrap(),
            "--code",
            "liggghts",
            "--out",
        ])
        .arg(&out)
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(
        err.contains("shear.driver") && err.contains("walls"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn specimen_mode_needs_a_specimen() {
    let d = tempfile::tempdir().unwrap();
    let scene = write_scene(d.path(), SCENE);
    let a = bin()
        .args([
            "deck",
            scene.to_str().unwrap(),
            "--code",
            "lammps",
            "--from",
            "specimen",
            "--out",
        ])
        .arg(d.path().join("x"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(err.contains("--specimen"), "{err}");
}

#[test]
fn missing_program_gives_the_install_command() {
    let d = tempfile::tempdir().unwrap();
    let scene = write_scene(d.path(), SCENE);
    let a = bin()
        .env("GRANSHEAR_LAMMPS", d.path().join("no-such-lmp"))
        .args([
            "external",
            scene.to_str().unwrap(),
            "--code",
            "lammps",
            "--quiet",
            "--out",
        ])
        .arg(d.path().join("run"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
    assert!(
        err.contains("apt-get install -y lammps") && err.contains("GRANSHEAR_LAMMPS"),
        "{err}"
    );
    assert!(!d.path().join("run").exists());
}

#[test]
fn external_lammps_run_writes_a_series() {
    if !granshear_peers::run::available_or_skip(granshear_peers::Code::Lammps) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let scene = write_scene(d.path(), SCENE);
    let run = d.path().join("run");
    bin()
        .args([
            "external",
            scene.to_str().unwrap(),
            "--code",
            "lammps",
            "--quiet",
            "--out",
        ])
        .arg(&run)
        .assert()
        .success();
    let r = granshear_series::read_run(&run).unwrap();
    let meta = r.meta.unwrap();
    assert!(meta.complete && meta.code == "lammps" && meta.steps_per_s > 0.0);
    assert!(meta.notes.iter().any(|n| n.starts_with("deck sha256")));
    assert!(r.samples.len() > 5);
    // a truncated log: the parser names the file and line
    let log = std::fs::read_to_string(run.join("log.lammps")).unwrap();
    let cut = &log[..log.find("Loop time").unwrap() - 30];
    let p = granshear_peers::log::parse_log(&run.join("log.lammps"), cut, 0.03, 1e-2, true);
    let e = p.problem.unwrap().to_string();
    assert!(e.contains("log.lammps:"), "{e}");
    let _ = repo();
}

/// The same deck on two MPI ranks (`--ranks 2`: `mpirun -np 2 lmp`): the run completes with the
/// same sampling, run.json records the ranks, and the stress agrees closely at first (MPI only
/// changes the order of floating-point sums, which a granular flow then amplifies). The contact
/// count is not compared: see crates/peers/PEERS.md, "contact/atom on one process".
#[test]
fn external_lammps_runs_unchanged_on_two_mpi_ranks() {
    if !granshear_peers::run::available_or_skip(granshear_peers::Code::Lammps) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let scene = write_scene(d.path(), SCENE);
    let spec = d.path().join("specimen.json");
    bin()
        .args(["prepare", scene.to_str().unwrap(), "--out"])
        .arg(&spec)
        .assert()
        .success();
    let run = |ranks: &str| {
        let out = d.path().join(format!("ranks{ranks}"));
        bin()
            .args([
                "external",
                scene.to_str().unwrap(),
                "--code",
                "lammps",
                "--from",
                "specimen",
                "--specimen",
                spec.to_str().unwrap(),
                "--ranks",
                ranks,
                "--quiet",
                "--out",
            ])
            .arg(&out)
            .assert()
            .success();
        granshear_series::read_run(&out).unwrap()
    };
    let (one, two) = (run("1"), run("2"));
    let (m1, m2) = (one.meta.unwrap(), two.meta.unwrap());
    assert!(m1.complete && m2.complete);
    assert_eq!((m1.threads, m2.threads), (1, 2));
    assert!(
        m2.notes.iter().any(|n| n.contains("MPI: mpirun -np 2")),
        "{:?}",
        m2.notes
    );
    assert_eq!(one.samples.len(), two.samples.len());
    let (a, b) = (&one.samples[1], &two.samples[1]);
    assert_eq!(a.step, b.step);
    let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(1e-300);
    assert!(rel(a.p, b.p) < 1e-6, "p* {} vs {}", a.p, b.p);
    bin()
        .args([
            "external",
            scene.to_str().unwrap(),
            "--code",
            "lammps",
            "--ranks",
            "0",
            "--out",
        ])
        .arg(d.path().join("bad"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains(
            "--ranks 0 is invalid: allowed 1 ..= 1024",
        ));
}
