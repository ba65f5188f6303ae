//! `granshear validate --executor slurm` on a real Slurm cluster (in CI the single-node cluster of
//! `scripts/slurm-local up`): the suite's series and verdicts are those of the local executor; a
//! task cancelled mid-run is resubmitted and resumes from its checkpoint to the same bits; a
//! driver killed mid-suite is replaced by a new one that attaches to the queued job; SIGTERM to
//! the driver cancels its own jobs and no other. Without Slurm on the machine these tests say so
//! and pass, except under CI (`CI=true`), where Slurm is part of the test environment.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The tests share one small cluster: one at a time, so that their jobs do not queue behind
/// each other's.
static CLUSTER: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn slurm_up() -> bool {
    let ok = Command::new("timeout")
        .args(["20", "srun", "-n1", "-t", "1", "true"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var("CI").is_err(),
            "Slurm is not answering under CI: .ci/run starts it with scripts/slurm-local up"
        );
        eprintln!(
            "skipped: no Slurm cluster answers srun here (scripts/slurm-local up starts one)"
        );
    }
    ok
}

const SCENE: &str = r#"
name = "tiny"
description = "150 spheres at nu = 0.62, fast shear: seconds, for the Slurm executor's tests"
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

/// Two seeds of the tiny scene in granshear and LAMMPS (LAMMPS from its stored reference when it
/// is absent: then only granshear runs go through Slurm).
fn suite(dir: &Path) -> PathBuf {
    std::fs::write(dir.join("tiny.toml"), SCENE).unwrap();
    let f = dir.join("suite.toml");
    std::fs::write(
        &f,
        r#"
name = "tiny"
description = "Slurm executor test suite"
[[scene]]
file = "tiny.toml"
codes = ["granshear", "lammps"]
replicas = 2
[[compare]]
scene = "tiny"
a = "granshear"
b = "lammps"
quantities = ["Z", "p"]
[[expect]]
scene = "tiny"
code = "granshear"
quantity = "Z"
min = 4.6
max = 6.0
"#,
    )
    .unwrap();
    f
}

/// One granshear run that lasts a few seconds, checkpointing every second.
fn long_suite(dir: &Path) -> PathBuf {
    let scene = SCENE
        .replace("count = 150", "count = 400")
        .replace("strain = 1.0", "strain = 40.0");
    std::fs::write(dir.join("tiny.toml"), scene).unwrap();
    let f = dir.join("suite.toml");
    std::fs::write(
        &f,
        "name = \"tiny\"\ndescription = \"Slurm resume test\"\n[[scene]]\nfile = \"tiny.toml\"\ncodes = [\"granshear\"]\n\
         [[expect]]\nscene = \"tiny\"\ncode = \"granshear\"\nquantity = \"Z\"\nmin = 4.6\nmax = 6.0\n",
    )
    .unwrap();
    f
}

fn validate(dir: &Path, suite: &Path, cache: &str, slurm: bool) -> Command {
    validate_jobs(dir, suite, cache, slurm, 2)
}

fn validate_jobs(dir: &Path, suite: &Path, cache: &str, slurm: bool, jobs: usize) -> Command {
    let mut c = Command::new(assert_cmd::cargo::cargo_bin("granshear"));
    c.current_dir(dir)
        .args([
            "validate",
            "--jobs",
            &jobs.to_string(),
            "--checkpoint-every",
            "1",
            "--suite",
        ])
        .arg(suite)
        .arg("--out")
        .arg(dir.join(format!("reports-{cache}")))
        .arg("--cache")
        .arg(dir.join(cache))
        .arg("--repo")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if slurm {
        c.args(["--executor", "slurm"]);
    }
    c
}

/// sha256 of every finished series in a cache, by run directory name.
fn series(cache: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(cache.join("runs"))
        .unwrap()
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| {
            let bytes = std::fs::read(e.path().join("series.csv")).unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                granshear_series::sha256_hex(&bytes),
            )
        })
        .collect();
    v.sort();
    v
}

/// The verdict line without its wall time.
fn verdict(stdout: &[u8]) -> String {
    let s = String::from_utf8_lossy(stdout);
    let first = s.lines().next().unwrap_or_default();
    first.split(" in ").next().unwrap_or_default().to_string()
}

fn wait_for(what: &str, limit: Duration, mut f: impl FnMut() -> Option<String>) -> String {
    let t = Instant::now();
    loop {
        if let Some(x) = f() {
            return x;
        }
        assert!(t.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The Slurm task id recorded for the one granshear run of a cache.
fn run_task(cache: &Path) -> Option<String> {
    let rd = std::fs::read_dir(cache.join("slurm")).ok()?;
    for e in rd.flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        if n.starts_with("tiny-granshear-") {
            return std::fs::read_to_string(e.path().join("job"))
                .ok()
                .map(|s| s.trim().to_string());
        }
    }
    None
}

fn has_checkpoint(cache: &Path) -> bool {
    std::fs::read_dir(cache.join("runs"))
        .into_iter()
        .flatten()
        .flatten()
        .any(|e| {
            e.file_name().to_string_lossy().ends_with("-slurm")
                && e.path().join("checkpoint.bin").is_file()
        })
}

fn squeue_has(task: &str) -> bool {
    let out = Command::new("squeue")
        .args([
            "-h",
            "-r",
            "-o",
            "%i",
            "-j",
            task.split('_').next().unwrap(),
        ])
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .any(|l| l.trim() == task)
}

fn finish(child: Child) -> std::process::Output {
    child.wait_with_output().unwrap()
}

#[test]
fn a_suite_through_slurm_gives_the_local_series_and_verdicts() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !slurm_up() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let s = suite(tmp.path());
    let local = validate(tmp.path(), &s, "local", false).output().unwrap();
    let t = Instant::now();
    let slurm = validate(tmp.path(), &s, "slurm", true).output().unwrap();
    let err = String::from_utf8_lossy(&slurm.stderr);
    eprintln!("{err}");
    assert!(err.contains("submitted tiny-prep: job array"), "{err}");
    assert!(err.contains("submitted tiny-tiny: job array"), "{err}");
    eprintln!("through Slurm in {:.1} s", t.elapsed().as_secs_f64());
    assert_eq!(local.status.code(), slurm.status.code());
    assert_eq!(verdict(&local.stdout), verdict(&slurm.stdout));
    let (a, b) = (
        series(&tmp.path().join("local")),
        series(&tmp.path().join("slurm")),
    );
    assert!(a.len() >= 2, "{a:?}");
    assert_eq!(a, b);
}

/// The long suite run locally, then started through Slurm: the driver, its cache and the Slurm
/// task of its granshear run.
struct LongRun {
    tmp: tempfile::TempDir,
    suite: PathBuf,
    local: std::process::Output,
    cache: PathBuf,
    child: Child,
    task: String,
}

fn start_long_run() -> LongRun {
    let tmp = tempfile::tempdir().unwrap();
    let suite = long_suite(tmp.path());
    let local = validate(tmp.path(), &suite, "local", false)
        .output()
        .unwrap();
    assert!(matches!(local.status.code(), Some(0 | 1)), "{local:?}");
    let cache = tmp.path().join("slurm");
    let child = validate(tmp.path(), &suite, "slurm", true).spawn().unwrap();
    let task = wait_for("the run's Slurm task", Duration::from_secs(60), || {
        run_task(&cache)
    });
    LongRun {
        tmp,
        suite,
        local,
        cache,
        child,
        task,
    }
}

#[test]
fn a_cancelled_task_is_resubmitted_and_resumes_to_the_same_bits() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !slurm_up() {
        return;
    }
    let LongRun {
        tmp,
        local,
        cache,
        child,
        task,
        ..
    } = start_long_run();
    wait_for("a checkpoint", Duration::from_secs(60), || {
        has_checkpoint(&cache).then_some(String::new())
    });
    assert!(Command::new("scancel")
        .arg(&task)
        .status()
        .unwrap()
        .success());
    let out = finish(child);
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    assert_eq!(out.status.code(), local.status.code(), "{err}");
    assert!(err.contains("resubmitting (1 of 2 retries)"), "{err}");
    assert!(err.contains("resumed from the checkpoint at step"), "{err}");
    assert_eq!(series(&tmp.path().join("local")), series(&cache));
}

#[test]
fn a_killed_driver_is_replaced_by_one_that_attaches_to_its_job() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !slurm_up() {
        return;
    }
    let LongRun {
        tmp,
        suite: s,
        local,
        cache,
        mut child,
        task,
    } = start_long_run();
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(squeue_has(&task), "the job outlives its driver");
    let out = validate(tmp.path(), &s, "slurm", true).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    assert_eq!(out.status.code(), local.status.code(), "{err}");
    assert!(
        err.contains(&format!("attached to Slurm task {task}")),
        "{err}"
    );
    assert!(!err.contains("submitted tiny-tiny"), "{err}");
    assert_eq!(series(&tmp.path().join("local")), series(&cache));
}

#[test]
fn sigterm_to_the_driver_cancels_its_jobs_and_no_other() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !slurm_up() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let s = long_suite(tmp.path());
    let other = Command::new("sbatch")
        .args([
            "--parsable",
            "--job-name=not-granshear",
            "--mem=16M",
            "--output=/dev/null",
            "--wrap",
            "sleep 120",
        ])
        .output()
        .unwrap();
    let other = String::from_utf8_lossy(&other.stdout).trim().to_string();
    assert!(!other.is_empty());
    struct Cancel(String);
    impl Drop for Cancel {
        fn drop(&mut self) {
            let _ = Command::new("scancel").arg(&self.0).status();
        }
    }
    let _cancel_other = Cancel(other.clone());
    let cache = tmp.path().join("slurm");
    // One thread per task: the other job holds one of the two CPUs.
    let child = validate_jobs(tmp.path(), &s, "slurm", true, 1)
        .spawn()
        .unwrap();
    let task = wait_for("the run's Slurm task", Duration::from_secs(60), || {
        run_task(&cache)
    });
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let out = finish(child);
    let err = String::from_utf8_lossy(&out.stderr);
    let other_alive = {
        let o = Command::new("squeue")
            .args(["-h", "-o", "%i", "-j", &other])
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout).trim() == other
    };
    use std::os::unix::process::ExitStatusExt;
    assert!(
        out.status.signal() == Some(15) || out.status.code() == Some(143),
        "ended by its SIGTERM: {:?} {err}",
        out.status
    );
    assert!(err.contains("cancelled 1 Slurm task(s)"), "{err}");
    wait_for(
        "the cancelled task to leave the queue",
        Duration::from_secs(30),
        || (!squeue_has(&task)).then_some(String::new()),
    );
    assert!(other_alive, "a job the driver did not submit is left alone");
}
