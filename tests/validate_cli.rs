//! `granshear validate` end to end on a tiny suite (a 150-sphere specimen sheared for a few
//! hundred steps: about a second): it writes a report with the figures and the verdict tables,
//! reuses its cache on a second run, exits 1 when a deliberately broken expectation fails, and
//! exits 2 naming the field for a bad suite file.

use assert_cmd::Command;
use std::path::Path;

const SCENE: &str = r#"
name = "tiny"
description = "150 spheres at nu = 0.62 (solid branch), fast shear: seconds, for the CLI test"
seed = 5
[particles]
count = 150
[preparation]
nu0 = 0.5
mu0 = 0.0
nu = 0.62
gas_time = 20.0
compression_time = 100.0
max_relax_time = 200.0
ke_threshold = 1e-10
[shear]
rate = 1e-2
strain = 1.0
"#;

/// A suite with one scene on 3 seeds run by granshear and LAMMPS (not run: `--no-peers`, so the
/// comparison is skipped) and a steady bound on Z: nu = 0.62 is above nu_c, so the steady Z lies
/// above Z_c = 4.6 and below the isostatic value of frictionless spheres, 6 (the bound is
/// decided on the interval over the seeds: one run of this short scene finds no blocking
/// plateau, so its own error could not earn a pass).
fn suite(dir: &Path, zmin: f64, zmax: f64) -> std::path::PathBuf {
    std::fs::write(dir.join("tiny.toml"), SCENE).unwrap();
    let text = format!(
        r#"
name = "tiny"
description = "CLI test suite"
[[scene]]
file = "tiny.toml"
codes = ["granshear", "lammps"]
replicas = 3
[[compare]]
scene = "tiny"
a = "granshear"
b = "lammps"
quantities = ["Z", "p"]
[[expect]]
scene = "tiny"
code = "granshear"
quantity = "Z"
min = {zmin}
max = {zmax}
"#
    );
    let f = dir.join("suite.toml");
    std::fs::write(&f, text).unwrap();
    f
}

/// `tiny.toml` (the scene above) and a suite file of `text` in `dir`: the suite's path.
fn tiny_suite(dir: &Path, text: &str) -> std::path::PathBuf {
    std::fs::write(dir.join("tiny.toml"), SCENE).unwrap();
    let f = dir.join("suite.toml");
    std::fs::write(&f, text).unwrap();
    f
}

fn validate(dir: &Path, suite: &Path) -> assert_cmd::assert::Assert {
    Command::cargo_bin("granshear")
        .unwrap()
        .current_dir(dir)
        .args([
            "validate",
            "--no-peers",
            "--allow-skips",
            "--jobs",
            "2",
            "--suite",
        ])
        .arg(suite)
        .arg("--out")
        .arg(dir.join("reports"))
        .arg("--cache")
        .arg(dir.join("cache"))
        .arg("--repo")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .assert()
}

/// The latest report directory, through the `tiny-latest` link.
fn report_dir(dir: &Path) -> std::path::PathBuf {
    let reports = dir.join("reports");
    let name = std::fs::read_link(reports.join("tiny-latest")).unwrap();
    let name = name.to_string_lossy().into_owned();
    assert!(
        name.starts_with("tiny-20") && name.contains('T') && name.ends_with('Z'),
        "report directory named <suite>-<date>T<time>Z: {name}"
    );
    reports.join(name)
}

/// The report directories under DIR/reports (not the link, the index or the trends).
fn report_dirs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join("reports"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_type().unwrap().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("tiny-20"))
        .collect();
    v.sort();
    v
}

#[test]
fn tiny_suite_passes_writes_report_and_reuses_cache() {
    let tmp = tempfile::tempdir().unwrap();
    let s = suite(tmp.path(), 4.6, 6.0);
    let out = validate(tmp.path(), &s).code(0);
    let stdout = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(
        stdout.starts_with("PASS: suite tiny - 1 passed, 0 failed"),
        "{stdout}"
    );
    let rep = report_dir(tmp.path());
    let html = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(html.contains("banner pass"), "green banner");
    assert!(html.contains("All verdicts") && html.contains("steady bound (granshear)"));
    assert!(
        html.contains("SKIPPED") && html.contains("--no-peers"),
        "skipped comparison says why"
    );
    for fig in [
        "tiny-Z.svg",
        "tiny-p.svg",
        "tiny-T.svg",
        "tiny-Z-sigma.svg",
        "tiny-p-sigma.svg",
    ] {
        assert!(
            html.contains(&format!("<img src=\"{fig}\"")),
            "{fig} in the page"
        );
        let svg = std::fs::read_to_string(rep.join(fig)).unwrap();
        assert!(
            svg.contains("shear strain gamma (dimensionless)"),
            "{fig} axis label"
        );
    }
    assert!(html.contains("Provenance") && html.contains("granshear"));
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        md.contains("**Overall: PASS**") && md.contains("| **PASS** | steady bound (granshear)")
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["suite"], "tiny");
    assert_eq!(
        (json["status"].as_str(), json["exit_code"].as_u64()),
        (Some("pass"), Some(0))
    );
    assert_eq!(json["counts"]["skipped"], 2);
    let xml = std::fs::read_to_string(rep.join("junit.xml")).unwrap();
    assert!(
        xml.contains("tests=\"3\" failures=\"0\" errors=\"0\" skipped=\"2\""),
        "{xml}"
    );

    // Second run: everything comes from the cache, same verdicts, in a new directory that says
    // nothing changed; the index lists both.
    let first = rep.file_name().unwrap().to_owned();
    std::thread::sleep(std::time::Duration::from_millis(1100));
    let again = validate(tmp.path(), &s).code(0);
    let stderr = String::from_utf8_lossy(&again.get_output().stderr).into_owned();
    assert!(
        stderr.contains("3 runs planned, 3 found in the cache, 0 to run"),
        "{stderr}"
    );
    let dirs = report_dirs(tmp.path());
    assert_eq!(dirs.len(), 2, "{dirs:?}");
    let rep2 = report_dir(tmp.path());
    assert_ne!(rep2.file_name().unwrap(), first);
    let md = std::fs::read_to_string(rep2.join("report.md")).unwrap();
    assert!(
        md.contains("## Changed since the last run")
            && md.contains("0 check(s) changed status, 0 changed value only, 3 unchanged"),
        "{md}"
    );
    let index = std::fs::read_to_string(tmp.path().join("reports/index.html")).unwrap();
    for d in &dirs {
        assert!(
            index.contains(&format!("{d}/index.html")),
            "{d} in the index"
        );
    }
    assert!(
        index.contains("0 status change(s)")
            && index.contains("trends/tiny-tiny-steady_bound_granshear_-Z.svg"),
        "{index}"
    );
    // --json: report.json on stdout, --quiet: nothing on stderr
    let out = Command::cargo_bin("granshear")
        .unwrap()
        .current_dir(tmp.path())
        .args([
            "validate",
            "--no-peers",
            "--allow-skips",
            "--json",
            "--quiet",
            "--workers",
            "1",
            "--suite",
        ])
        .arg(&s)
        .arg("--out")
        .arg(tmp.path().join("reports"))
        .arg("--cache")
        .arg(tmp.path().join("cache"))
        .arg("--repo")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .assert()
        .code(0);
    let o = out.get_output();
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (j["schema_version"].as_u64(), j["status"].as_str()),
        (Some(2), Some("pass"))
    );
}

/// The tiny suite's LAMMPS comparison is SKIPPED under `--no-peers` (no stored reference):
/// without `--allow-skips` that is not a pass, and the output says how to show it.
#[test]
fn a_skipped_check_exits_1_unless_allowed() {
    let tmp = tempfile::tempdir().unwrap();
    let s = suite(tmp.path(), 4.6, 6.0);
    let out = Command::cargo_bin("granshear")
        .unwrap()
        .current_dir(tmp.path())
        .args(["validate", "--no-peers", "--jobs", "2", "--suite"])
        .arg(&s)
        .arg("--out")
        .arg(tmp.path().join("reports"))
        .arg("--cache")
        .arg(tmp.path().join("cache"))
        .arg("--repo")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .assert()
        .code(1);
    let stdout = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(
        stdout.starts_with("SKIPPED: suite tiny - 1 passed, 0 failed")
            && stdout.contains("SKIPPED granshear vs lammps [tiny] Z")
            && stdout.contains("not shown is not a pass")
            && stdout.contains("apt-get install -y lammps liggghts")
            && stdout.contains("--write-references")
            && stdout.contains("--allow-skips"),
        "{stdout}"
    );
    let md = std::fs::read_to_string(report_dir(tmp.path()).join("report.md")).unwrap();
    assert!(md.contains("not shown is not a pass"), "{md}");
}

#[test]
fn broken_expectation_exits_1() {
    let tmp = tempfile::tempdir().unwrap();
    // Z between 6.5 and 7 at nu = 0.62 with friction would be wrong physics: the check must fail.
    let s = suite(tmp.path(), 6.5, 7.0);
    let out = validate(tmp.path(), &s).code(1);
    let stdout = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(
        stdout.starts_with("FAIL: suite tiny - 0 passed, 1 failed"),
        "{stdout}"
    );
    assert!(
        stdout.contains("FAIL steady bound (granshear) [tiny] Z"),
        "{stdout}"
    );
    let html = std::fs::read_to_string(report_dir(tmp.path()).join("index.html")).unwrap();
    assert!(html.contains("banner fail") && html.contains("in [6.5, 7]"));
}

#[test]
fn bad_suite_exits_2_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let s = suite(tmp.path(), 4.6, 6.0);
    let text = std::fs::read_to_string(&s).unwrap().replace(
        "codes = [\"granshear\", \"lammps\"]",
        "codes = [\"granshear\", \"gromacs\"]",
    );
    std::fs::write(&s, text).unwrap();
    let out = validate(tmp.path(), &s).code(2);
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(
        stderr.contains("scene[0].codes")
            && stderr.contains("gromacs")
            && stderr.contains("granshear, lammps, liggghts"),
        "{stderr}"
    );
    let out = Command::cargo_bin("granshear")
        .unwrap()
        .args(["validate", "--suite", "no-such-tier"])
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(
        stderr.contains("no-such-tier") && stderr.contains("quick, ci, critical, nightly, paper"),
        "{stderr}"
    );
}

/// A suite whose one granshear run lasts well past its first checkpoint (0.2 s): 400 spheres
/// sheared to strain 8 (strain 3 ended within 0.1 s of it once the lists lasted longer).
fn long_suite(dir: &Path) -> std::path::PathBuf {
    let scene = SCENE
        .replace("count = 150", "count = 400")
        .replace("strain = 1.0", "strain = 8.0");
    std::fs::write(dir.join("tiny.toml"), scene).unwrap();
    let f = dir.join("suite.toml");
    std::fs::write(
        &f,
        "name = \"tiny\"\ndescription = \"resume test\"\n[[scene]]\nfile = \"tiny.toml\"\ncodes = [\"granshear\"]\n\
         [[expect]]\nscene = \"tiny\"\ncode = \"granshear\"\nquantity = \"Z\"\nmin = 4.6\nmax = 6.0\n",
    )
    .unwrap();
    f
}

fn validate_cmd(dir: &Path, suite: &Path, cache: &str) -> std::process::Command {
    validate_jobs(dir, suite, cache, 1)
}

fn validate_jobs(dir: &Path, suite: &Path, cache: &str, jobs: usize) -> std::process::Command {
    let mut c = std::process::Command::new(assert_cmd::cargo::cargo_bin("granshear"));
    c.current_dir(dir)
        .args([
            "validate",
            "--no-peers",
            "--jobs",
            &jobs.to_string(),
            "--checkpoint-every",
            "0.2",
            "--suite",
        ])
        .arg(suite)
        .arg("--out")
        .arg(dir.join("reports"))
        .arg("--cache")
        .arg(dir.join(cache))
        .arg("--repo")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    c
}

/// The one finished granshear series of a cache.
fn cached_series(cache: &Path) -> Vec<u8> {
    let runs: Vec<_> = std::fs::read_dir(cache.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .collect();
    assert_eq!(runs.len(), 1, "{runs:?}");
    std::fs::read(runs[0].join("series.csv")).unwrap()
}

/// Kill -9 a suite (`--jobs 1`) in the middle of its granshear run, after a checkpoint was
/// written; the next `validate`, with `--jobs 2`, adopts the interrupted run, resumes it from the
/// checkpoint and caches the series an uninterrupted suite writes, byte for byte.
#[test]
fn an_interrupted_suite_resumes_its_run_from_the_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let s = long_suite(tmp.path());
    // Reference: uninterrupted.
    let out = validate_cmd(tmp.path(), &s, "cache-ref").output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let want = cached_series(&tmp.path().join("cache-ref"));
    // Interrupted: wait for a checkpoint of the shear stage in the scratch directory, then kill.
    let mut child = validate_cmd(tmp.path(), &s, "cache").spawn().unwrap();
    let runs = tmp.path().join("cache/runs");
    let t0 = std::time::Instant::now();
    let mut killed = false;
    while t0.elapsed().as_secs() < 120 {
        let ck = std::fs::read_dir(&runs).ok().and_then(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .find(|p| p.join("checkpoint.bin").is_file() && p.join("series.csv").is_file())
        });
        if ck.is_some() {
            std::thread::sleep(std::time::Duration::from_millis(100));
            child.kill().unwrap();
            killed = true;
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.wait();
    assert!(
        killed,
        "the run finished before a shear checkpoint appeared"
    );
    // Resume, with another --jobs.
    let out = validate_jobs(tmp.path(), &s, "cache", 2).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    assert!(err.contains("resumed from the checkpoint at step"), "{err}");
    assert_eq!(cached_series(&tmp.path().join("cache")), want);
}

/// Every finished granshear series of a cache, by run directory name.
fn all_series(cache: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(cache.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(p.join("series.csv")).unwrap(),
            )
        })
        .collect()
}

/// The series and verdicts of a suite do not depend on `--jobs` or on the cache's state: two
/// seeds of the tiny scene run with `--jobs 2` (two specimens prepared at once), with `--jobs 1`,
/// and with `--jobs 2` after one seed's specimen and run were deleted from the cache (so its
/// specimen is the only one to prepare) give the same bytes and the same summary.
#[test]
fn series_do_not_depend_on_jobs_or_the_cache_state() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("tiny.toml"), SCENE).unwrap();
    let s = tmp.path().join("suite.toml");
    std::fs::write(
        &s,
        "name = \"tiny\"\ndescription = \"jobs test\"\n[[scene]]\nfile = \"tiny.toml\"\ncodes = [\"granshear\"]\nreplicas = 2\n\
         [[expect]]\nscene = \"tiny\"\ncode = \"granshear\"\nquantity = \"Z\"\nmin = 4.6\nmax = 6.5\n",
    )
    .unwrap();
    let summary = |out: &std::process::Output| {
        assert!(
            out.status.success(),
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        // The verdict line without its wall time.
        text.lines()
            .next()
            .unwrap()
            .split(" in ")
            .next()
            .unwrap()
            .to_string()
    };
    let want_line = summary(
        &validate_jobs(tmp.path(), &s, "cache-ref", 2)
            .output()
            .unwrap(),
    );
    let want = all_series(&tmp.path().join("cache-ref"));
    assert_eq!(want.len(), 2, "{want:?}");
    let line = summary(&validate_jobs(tmp.path(), &s, "cache", 1).output().unwrap());
    assert_eq!(line, want_line);
    assert!(all_series(&tmp.path().join("cache")) == want, "--jobs 1");
    // Delete one seed's specimen and run: the rerun prepares that specimen alone.
    let cache = tmp.path().join("cache");
    let victim = want.keys().next().unwrap().clone();
    std::fs::remove_dir_all(cache.join("runs").join(&victim)).unwrap();
    let scene = victim.split("-granshear-").next().unwrap().to_string();
    let spec: Vec<_> = std::fs::read_dir(cache.join("specimens"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            n.strip_prefix(&scene)
                .is_some_and(|rest| rest.starts_with('-') && !rest[1..].contains('-'))
        })
        .collect();
    assert_eq!(spec.len(), 1, "{scene}: {spec:?}");
    std::fs::remove_dir_all(&spec[0]).unwrap();
    let out = validate_jobs(tmp.path(), &s, "cache", 2).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(err.contains("1 found in the cache, 1 to run"), "{err}");
    assert_eq!(summary(&out), want_line);
    assert!(all_series(&cache) == want, "resumed with --jobs 2");
}

/// A suite's `[performance]` table puts the throughput table (granshear only under
/// `--no-peers`) and the stored stress outcomes into the report; a bad value is refused by name.
#[test]
fn performance_section_is_measured_into_the_report() {
    let tmp = tempfile::tempdir().unwrap();
    let s = suite(tmp.path(), 4.6, 6.0);
    let base = std::fs::read_to_string(&s).unwrap();
    std::fs::write(
        &s,
        format!("{base}\n[performance]\nn = [200]\nthreads = [1]\nsteps = 100\n"),
    )
    .unwrap();
    validate(tmp.path(), &s).code(0);
    let rep = report_dir(tmp.path());
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        md.contains("## Performance: throughput against LAMMPS"),
        "{md}"
    );
    let table = md
        .lines()
        .find(|l| l.starts_with("| 200 | 1 |"))
        .unwrap_or_else(|| panic!("no N = 200 throughput row:\n{md}"));
    let steps_per_s: f64 = table.split('|').nth(3).unwrap().trim().parse().unwrap();
    assert!(steps_per_s > 0.0, "{table}");
    assert!(
        md.contains("Stability under stress (stored outcomes"),
        "{md}"
    );
    assert!(
        md.contains("dt/t_c = 0.3 (above the accepted 0.25)"),
        "{md}"
    );

    std::fs::write(
        &s,
        format!("{base}\n[performance]\nn = [200]\nthreads = [0]\n"),
    )
    .unwrap();
    let out = validate(tmp.path(), &s).code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(
        err.contains("performance.threads") && err.contains("1 ..= 256"),
        "{err}"
    );
}

/// A sweep's `strains` reach the runs: each rate's granshear run shears to its own strain (the
/// last sample of its series), and the run's resolved scene says so (the LAMMPS deck of such a
/// scene: `spec::tests::sweep_strains_per_rate`).
#[test]
fn sweep_strains_reach_the_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let f = tiny_suite(
        dir,
        "name = \"tiny\"\ndescription = \"per-rate strains\"\n[[sweep]]\nname = \"w\"\nbase = \"tiny.toml\"\n\
         nu = [0.62]\nrates = [1e-2, 2e-2]\nstrains = [0.1, 0.25]\ncodes = [\"granshear\"]\ncritical = false\n\
         [[scene]]\nfile = \"tiny.toml\"\ncodes = [\"granshear\"]\n\
         [[expect]]\nscene = \"tiny\"\ncode = \"granshear\"\nquantity = \"Z\"\nmin = 0\nmax = 12\n",
    );
    // Only the sweep's runs are looked at here, not the suite's verdict.
    let _ = validate(dir, &f);
    let mut seen = Vec::new();
    for e in std::fs::read_dir(dir.join("cache/runs"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with("w_"))
    {
        let meta: serde_json::Value =
            serde_json::from_slice(&std::fs::read(e.path().join("run.json")).unwrap()).unwrap();
        let rate = meta["scene"]["shear"]["rate"].as_f64().unwrap();
        let strain = meta["scene"]["shear"]["strain"].as_f64().unwrap();
        let want = if rate == 1e-2 { 0.1 } else { 0.25 };
        assert_eq!(strain, want, "rate {rate}");
        let series = std::fs::read_to_string(e.path().join("series.csv")).unwrap();
        let mut lines = series.lines();
        let col = lines
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == "strain")
            .unwrap();
        let last: f64 = lines
            .last()
            .unwrap()
            .split(',')
            .nth(col)
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (last - want).abs() < 0.01,
            "rate {rate}: last sample at strain {last}"
        );
        seen.push(rate);
    }
    seen.sort_by(f64::total_cmp);
    assert_eq!(seen, vec![1e-2, 2e-2]);
}

/// A `[[expect]]` or `[[compare]]` naming a sweep's point is refused before any run (the sweep
/// judges its points), with the field, the value and the scenes it may name.
#[test]
fn an_expect_on_a_sweep_point_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let f = tiny_suite(
        dir,
        "name = \"tiny\"\ndescription = \"expect on a sweep point\"\n[[sweep]]\nname = \"w\"\nbase = \"tiny.toml\"\n\
         nu = [0.62]\nrates = [1e-2, 2e-2]\ncodes = [\"granshear\"]\ncritical = false\n\
         [[expect]]\nscene = \"w_nu0p62_r0p01\"\ncode = \"granshear\"\nquantity = \"Z\"\nmin = 0\nmax = 12\n",
    );
    validate(dir, &f)
        .code(2)
        .stderr(predicates::str::contains("expect[0].scene"))
        .stderr(predicates::str::contains("point of sweep \"w\""))
        .stderr(predicates::str::contains("the suite has no [[scene]]"));
    assert!(
        !dir.join("cache/runs").exists(),
        "no run before the refusal"
    );
}
