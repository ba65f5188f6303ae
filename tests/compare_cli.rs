//! `granshear compare` and `granshear critical` through the command line: exit 0 when runs agree
//! (or the critical point is within tolerance), 1 when they do not, 2 with a clear message for
//! unusable input (different schemas, non-overlapping strain ranges, NaN rows, empty or
//! truncated files, bad arguments). Synthetic series are written with the series crate.

use assert_cmd::Command;
use granshear_compare::stats::synth::ar1;
use granshear_series::{write_meta, write_series, RunMeta, Sample, FORMAT_VERSION};
use std::path::{Path, PathBuf};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granshear"))
}

fn meta(seed: u64, nu: f64, rate: f64) -> RunMeta {
    RunMeta {
        format_version: FORMAT_VERSION,
        code: "synthetic".into(),
        code_version: "test".into(),
        git_commit: "unknown".into(),
        scene_name: "cli".into(),
        scene_hash: "h".into(),
        scene: serde_json::json!({
            "preparation": {"nu": nu},
            "shear": {"rate": rate, "window": 0.01},
            "contact": {"mu": 0.3},
        }),
        driver: "lees-edwards".into(),
        seed,
        dt: 0.02,
        threads: 1,
        particles: 1000,
        steps: 0,
        wall_time_s: 0.0,
        shear_wall_time_s: 0.0,
        steps_per_s: 0.0,
        particle_steps_per_s: 0.0,
        complete: true,
        notes: vec![],
        build: None,
    }
}

/// Z relaxing from 3 to `z_ss` (crossing 4.6), p* = 1e-2 (Z - 4)^2, T*, sxz = 0.3 p; strain from
/// `g_start` in steps of 1e-3.
fn samples(seed: u64, z_ss: f64, g_start: f64, n: usize) -> Vec<Sample> {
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
                strain: g_start + g,
                z,
                p,
                temp: 1e-6 * (1.0 + nt[i]),
                sxz: 0.3 * p,
                ..Sample::default()
            }
        })
        .collect()
}

fn write_run(dir: &Path, name: &str, s: &[Sample], m: &RunMeta) -> PathBuf {
    let d = dir.join(name);
    write_series(&d.join("series.csv"), s).unwrap();
    write_meta(&d.join("run.json"), m).unwrap();
    d
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn agreeing_runs_exit_0_with_a_table_and_json() {
    let t = tempfile::tempdir().unwrap();
    let a = write_run(
        t.path(),
        "a",
        &samples(1, 5.0, 0.0, 2000),
        &meta(1, 0.6, 1e-4),
    );
    let b = write_run(
        t.path(),
        "b",
        &samples(2, 5.0, 0.0, 2000),
        &meta(2, 0.6, 1e-4),
    );
    let out = bin().args(["compare"]).arg(&a).arg(&b).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr_of(&out));
    assert!(
        text.contains("VERDICT: AGREE") && text.contains("mu_eff"),
        "{text}"
    );
    // series.csv paths work too, and --json is machine-readable.
    let out = bin()
        .args(["compare", "--json"])
        .arg(a.join("series.csv"))
        .arg(b.join("series.csv"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["verdict"], "agree");
    assert!(v["steady"].as_array().unwrap().len() >= 4);
    // Ensembles by --a/--b.
    let c = write_run(
        t.path(),
        "c",
        &samples(3, 5.0, 0.0, 2000),
        &meta(3, 0.6, 1e-4),
    );
    let out = bin()
        .args(["compare", "--a"])
        .arg(&a)
        .arg(&c)
        .arg("--b")
        .arg(&b)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
}

#[test]
fn differing_runs_exit_1() {
    let t = tempfile::tempdir().unwrap();
    let a = write_run(
        t.path(),
        "a",
        &samples(1, 5.0, 0.0, 2000),
        &meta(1, 0.6, 1e-4),
    );
    let b = write_run(
        t.path(),
        "b",
        &samples(2, 5.25, 0.0, 2000),
        &meta(2, 0.6, 1e-4),
    );
    let out = bin().args(["compare"]).arg(&a).arg(&b).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("VERDICT: DIFFER") && text.contains("Z (differ)"),
        "{text}"
    );
}

/// Run `compare good bad` and return (exit code, stderr).
fn compare_bad(bad: &Path) -> (Option<i32>, String) {
    let t = tempfile::tempdir().unwrap();
    let a = write_run(
        t.path(),
        "a",
        &samples(1, 5.0, 0.0, 2000),
        &meta(1, 0.6, 1e-4),
    );
    let out = bin().args(["compare"]).arg(&a).arg(bad).output().unwrap();
    (out.status.code(), stderr_of(&out))
}

#[test]
fn different_schema_exits_2() {
    let t = tempfile::tempdir().unwrap();
    let csv = granshear_series::series_to_csv(&samples(2, 5.0, 0.0, 100))
        .replacen("Z,Z_nr,", "Z,", 1)
        .lines()
        .map(|l| l.to_string())
        .collect::<Vec<_>>()
        .join("\n");
    let f = t.path().join("other.csv");
    std::fs::write(&f, csv).unwrap();
    let (code, err) = compare_bad(&f);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("header does not match") && err.contains("other.csv"),
        "{err}"
    );
    // A run.json of another format version is another schema too.
    let d = write_run(
        t.path(),
        "v2",
        &samples(2, 5.0, 0.0, 2000),
        &meta(2, 0.6, 1e-4),
    );
    let j = std::fs::read_to_string(d.join("run.json"))
        .unwrap()
        .replace(
            &format!("\"format_version\": {}", granshear_series::FORMAT_VERSION),
            "\"format_version\": 99",
        );
    std::fs::write(d.join("run.json"), j).unwrap();
    let (code, err) = compare_bad(&d);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("format_version 99"), "{err}");
}

#[test]
fn non_overlapping_strain_ranges_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let b = write_run(
        t.path(),
        "late",
        &samples(2, 5.0, 10.0, 2000),
        &meta(2, 0.6, 1e-4),
    );
    let (code, err) = compare_bad(&b);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("do not overlap") && err.contains("late"),
        "{err}"
    );
}

#[test]
fn nan_rows_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let mut s = samples(2, 5.0, 0.0, 2000);
    s[500].z = f64::NAN;
    let d = write_run(t.path(), "nan", &s, &meta(2, 0.6, 1e-4));
    let (code, err) = compare_bad(&d);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("series.csv:502") && err.contains("`Z`"),
        "{err}"
    );
    // A literal NaN in a required column, too.
    let text = std::fs::read_to_string(d.join("series.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut f: Vec<String> = lines[10].split(',').map(String::from).collect();
    f[5] = "NaN".into();
    lines[10] = f.join(",");
    std::fs::write(d.join("series.csv"), lines.join("\n") + "\n").unwrap();
    let (code, err) = compare_bad(&d);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("`p`"), "{err}");
}

#[test]
fn empty_and_truncated_files_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("empty");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("series.csv"), "").unwrap();
    let (code, err) = compare_bad(&d);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("empty"), "{err}");
    // Header only.
    std::fs::write(
        d.join("series.csv"),
        granshear_series::COLUMNS.join(",") + "\n",
    )
    .unwrap();
    let (code, err) = compare_bad(&d);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no data rows"), "{err}");
    // Cut in the middle of a row.
    let tr = write_run(
        t.path(),
        "trunc",
        &samples(2, 5.0, 0.0, 2000),
        &meta(2, 0.6, 1e-4),
    );
    let text = std::fs::read_to_string(tr.join("series.csv")).unwrap();
    std::fs::write(tr.join("series.csv"), &text[..text.len() - 40]).unwrap();
    let (code, err) = compare_bad(&tr);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("truncated"), "{err}");
    // Cut on a row boundary: only run.json can tell (complete = false).
    let mut m = meta(2, 0.6, 1e-4);
    m.complete = false;
    m.notes.push("killed at step 9000".into());
    let inc = write_run(t.path(), "incomplete", &samples(2, 5.0, 0.0, 900), &m);
    let (code, err) = compare_bad(&inc);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("incomplete") && err.contains("killed"),
        "{err}"
    );
    // Missing input.
    let (code, err) = compare_bad(&t.path().join("nowhere"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("nowhere"), "{err}");
}

#[test]
fn bad_arguments_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let a = write_run(
        t.path(),
        "a",
        &samples(1, 5.0, 0.0, 2000),
        &meta(1, 0.6, 1e-4),
    );
    let b = write_run(
        t.path(),
        "b",
        &samples(2, 5.0, 0.0, 2000),
        &meta(2, 0.6, 1e-4),
    );
    let out = bin().args(["compare"]).arg(&a).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr_of(&out).contains("exactly two inputs"));
    let out = bin()
        .args(["compare", "--window", "0"])
        .arg(&a)
        .arg(&b)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr_of(&out).contains("window = 0"),
        "{}",
        stderr_of(&out)
    );
    let tol = t.path().join("tol.toml");
    std::fs::write(&tol, "alpha = 0.9\n").unwrap();
    let out = bin()
        .args(["compare", "--tolerances"])
        .arg(&tol)
        .arg(&a)
        .arg(&b)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr_of(&out).contains("tol.toml"), "{}", stderr_of(&out));
    // --steady-start: a strain inside the range works, one beyond it and a word are refused.
    let out = bin()
        .args(["compare", "--steady-start", "0.8"])
        .arg(&a)
        .arg(&b)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("declared, strain >= 0.8"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    for (bad, says) in [("9", "steady start = 9"), ("soon", "--steady-start")] {
        let out = bin()
            .args(["compare", "--steady-start", bad])
            .arg(&a)
            .arg(&b)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}");
        assert!(stderr_of(&out).contains(says), "{bad}: {}", stderr_of(&out));
    }
}

/// Steady sweep with a known crossing at (nu_c, 4.6): slopes 60 and 110 for two rates, 3 seeds
/// per (rate, nu) (a critical verdict needs the specimen scatter).
fn sweep(dir: &Path, nu_c: f64, rates: &[f64]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut seed = 1;
    for (&rate, slope) in rates.iter().zip([60.0, 110.0]) {
        for nu in [0.58, 0.59, 0.60, 0.61, 0.62] {
            for _ in 0..3 {
                let z_ss = 4.6 + slope * (nu - nu_c);
                let solid = z_ss > 4.6;
                let nz = ar1(1500, 0.7, 0.0, if solid { 0.005 } else { 0.05 }, seed * 2);
                let np = ar1(1500, 0.3, 0.0, if solid { 1e-3 } else { 0.3 }, seed * 2 + 1);
                let s: Vec<Sample> = (0..1500)
                    .map(|i| Sample {
                        step: i as u64,
                        t: i as f64 * 1e-3 / rate,
                        strain: i as f64 * 1e-3,
                        z: z_ss + nz[i],
                        p: if solid {
                            0.02 * (z_ss - 4.6).powi(2) * (1.0 + np[i])
                        } else {
                            1e-6 * (1.0 + np[i])
                        },
                        ..Sample::default()
                    })
                    .collect();
                out.push(write_run(
                    dir,
                    &format!("nu{nu}_r{rate}_s{seed}"),
                    &s,
                    &meta(seed, nu, rate),
                ));
                seed += 1;
            }
        }
    }
    out
}

#[test]
fn critical_exit_codes() {
    let t = tempfile::tempdir().unwrap();
    let good = sweep(&t.path().join("good"), 0.596, &[1e-5, 1e-4]);
    let out = bin().arg("critical").args(&good).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr_of(&out));
    assert!(
        text.contains("RESULT: PASS") && text.contains("nu_c"),
        "{text}"
    );
    let out = bin()
        .args(["critical", "--json"])
        .args(&good)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["nu_c"]["estimate"].as_f64().unwrap() - 0.596).abs() < 0.003);
    let off = sweep(&t.path().join("off"), 0.615, &[1e-5, 1e-4]);
    let out = bin().arg("critical").args(&off).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let out = bin().arg("critical").args(&good[..5]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr_of(&out).contains("two shear rates"),
        "{}",
        stderr_of(&out)
    );
    // --vs: a second code's sweep of the same specimens; the same data agree (exit 0), a
    // crossing 0.019 away differs (exit 1), both paired by specimen.
    let twin = sweep(&t.path().join("twin"), 0.596, &[1e-5, 1e-4]);
    let out = bin()
        .arg("critical")
        .args(&good)
        .arg("--vs")
        .args(&twin)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr_of(&out));
    assert!(
        text.contains("(paired by specimen)") && text.contains("RESULT (code difference): PASS"),
        "{text}"
    );
    let out = bin()
        .arg("critical")
        .args(&good)
        .arg("--vs")
        .args(&off)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}{}", stderr_of(&out));
    assert!(text.contains("RESULT (code difference): FAIL"), "{text}");
}

/// Inputs that would fake independent seeds are refused with exit 2 naming the paths: one run
/// given twice (also as its series.csv), a copy of a run (same scene hash and seed), and a
/// byte-identical series under other metadata; a copy on the other side is only noted.
#[test]
fn duplicated_inputs_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let run = |name: &str, seed: u64| {
        write_run(
            t.path(),
            name,
            &samples(seed, 5.0, 0.0, 2000),
            &meta(seed, 0.6, 1e-4),
        )
    };
    let (g1, g2, l1, l2) = (run("g1", 1), run("g2", 2), run("l1", 11), run("l2", 12));
    let code_err = |args: &[&Path]| {
        let mut c = bin();
        c.arg("compare");
        let out = c.args(args).output().unwrap();
        (out.status.code(), stderr_of(&out), out)
    };
    let (a, b) = (Path::new("--a"), Path::new("--b"));
    // The same directory six times on each side.
    let (code, err, _) = code_err(&[a, &g1, &g1, &g1, b, &l1, &l1, &l1]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("seed 1") && err.contains("g1") && err.contains("not independent"),
        "{err}"
    );
    // One run as a directory and as its series.csv, on two sides.
    let g1csv = g1.join("series.csv");
    let (code, err, _) = code_err(&[&g1, &g1csv]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("more than once") && err.contains("g1"),
        "{err}"
    );
    // A copied run directory.
    let copy = t.path().join("g1copy");
    std::fs::create_dir_all(&copy).unwrap();
    for f in ["series.csv", "run.json"] {
        std::fs::copy(g1.join(f), copy.join(f)).unwrap();
    }
    let (code, err, _) = code_err(&[a, &g1, &g2, &copy, b, &l1, &l2]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("g1copy") && err.contains("seed 1"), "{err}");
    // The same series bytes under another seed in run.json.
    write_meta(&copy.join("run.json"), &meta(7, 0.6, 1e-4)).unwrap();
    let (code, err, _) = code_err(&[a, &g1, &g2, &copy, b, &l1, &l2]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("byte-identical") && err.contains("g1copy"),
        "{err}"
    );
    // Distinct runs pass; a copy on the other side is only a note.
    let (code, err, out) = code_err(&[&g1, &copy]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(code, Some(0), "{err}{text}");
    assert!(text.contains("byte-identical"), "{text}");
    // critical: a run twice in the sweep.
    let sw = sweep(&t.path().join("sweep"), 0.596, &[1e-5, 1e-4]);
    let out = bin()
        .arg("critical")
        .args(&sw)
        .arg(&sw[3])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    assert!(stderr_of(&out).contains("seed 4"), "{}", stderr_of(&out));
}

/// Incomplete runs and series without run.json are refused with exit 2 unless
/// `--allow-incomplete`, which names each of them in a note.
#[test]
fn incomplete_or_anonymous_runs_need_a_flag() {
    let t = tempfile::tempdir().unwrap();
    let a = write_run(
        t.path(),
        "a",
        &samples(1, 5.0, 0.0, 2000),
        &meta(1, 0.6, 1e-4),
    );
    let bare = t.path().join("bare");
    write_series(&bare.join("series.csv"), &samples(2, 5.0, 0.0, 2000)).unwrap();
    let out = bin().arg("compare").arg(&a).arg(&bare).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    assert!(
        stderr_of(&out).contains("no run.json") && stderr_of(&out).contains("bare"),
        "{}",
        stderr_of(&out)
    );
    let out = bin()
        .args(["compare", "--allow-incomplete"])
        .arg(&a)
        .arg(&bare)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr_of(&out));
    assert!(
        text.contains("used by --allow-incomplete") && text.contains("bare"),
        "{text}"
    );
    // critical: one run of the sweep killed before the end.
    let sw = sweep(&t.path().join("sweep"), 0.596, &[1e-5, 1e-4]);
    let mut m: RunMeta =
        serde_json::from_str(&std::fs::read_to_string(sw[2].join("run.json")).unwrap()).unwrap();
    m.complete = false;
    m.notes.push("killed at step 900".into());
    write_meta(&sw[2].join("run.json"), &m).unwrap();
    let out = bin().arg("critical").args(&sw).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr_of(&out));
    assert!(
        stderr_of(&out).contains("incomplete") && stderr_of(&out).contains("killed"),
        "{}",
        stderr_of(&out)
    );
    let out = bin()
        .args(["critical", "--allow-incomplete"])
        .args(&sw)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}{}", stderr_of(&out));
    assert!(text.contains("used by --allow-incomplete"), "{text}");
}
