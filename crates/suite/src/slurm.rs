//! **Slurm executor** (`granshear validate --executor slurm`): every work item of a suite
//! (specimen preparations, then granshear, LAMMPS and LIGGGHTS runs) becomes a task of a Slurm
//! job array, one array per scene group and phase, submitted with `sbatch` and run as
//! `granshear suite-work FILE` on the allocated node. Results land in the same cache as local
//! runs, through the same code ([`crate::work::Work::execute`]), so series and verdicts do not
//! depend on the executor.
//!
//! Layout, all under the cache root (which must be on a file system the nodes share):
//! `slurm/<item>/work.json` (the item), `result.json` (written by the job when it ends, with the
//! outcome), `job` (the Slurm job id `ARRAY_TASK` of its latest submission) and `slurm-*.out`
//! (the job's output). A granshear run writes into a scratch directory of a fixed name,
//! `.partial-<run>-slurm`, so a driver that exits and is started again (the same command, or
//! `--attach`) finds the jobs it submitted and waits for them instead of submitting again.
//!
//! Failures: a task that ends without a result (node failure, time limit, preemption,
//! `scancel`) is resubmitted, up to `retries` times; a granshear run resumes from the checkpoint
//! in its scratch directory, peers rerun. Then the item is an ERROR with the tail of its job log.
//! SIGINT or SIGTERM to the driver cancels the jobs it submitted (`scancel`), nothing else
//! (a hook of `granshear_peers::launch`'s signal forwarding, which then ends the process).
//!
//! Resources per array: `--cpus-per-task` = the items' thread count, `--mem` from the particle
//! count, and `--time` = 3 times the expected CPU time from `reference/perf/plan.toml`
//! ([`crate::work::Throughputs`]) plus five minutes.

use crate::work::{Throughputs, Work, WorkResult, RESULT};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Options of the Slurm executor.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    pub account: Option<String>,
    pub qos: Option<String>,
    /// Extra `sbatch` arguments, passed as given.
    pub extra: Vec<String>,
    /// Resubmissions of a task that ended without a result.
    pub retries: u32,
    /// Seconds between polls of `squeue`.
    pub poll_s: f64,
    /// Only wait for jobs already submitted (`--attach`); submit nothing new.
    pub attach_only: bool,
}

impl Default for SlurmOptions {
    fn default() -> Self {
        SlurmOptions {
            partition: None,
            account: None,
            qos: None,
            extra: Vec::new(),
            retries: 2,
            poll_s: 2.0,
            attach_only: false,
        }
    }
}

/// A work item with its bookkeeping directory.
struct Item {
    work: Work,
    /// `cache/slurm/<name>/`.
    dir: PathBuf,
    /// Group label (scene group and phase): items of one group go in one array.
    group: String,
    attempts: u32,
    /// Current Slurm id (`ARRAY_TASK`), if submitted and not yet finished.
    job: Option<String>,
    outcome: Option<Result<Option<u64>, String>>,
}

/// Wall-time limit of one Slurm client command (`squeue`, `sacct`, `scontrol`, `sbatch`,
/// `scancel`): they answer in a second or so; one that hangs on an unresponsive controller is
/// ended with its process group and reported, so the driver never waits on it for ever.
pub const SLURM_COMMAND_LIMIT: Duration = Duration::from_secs(60);

/// Run a Slurm client command in a process group of its own, at most `limit` of wall time
/// (`granshear_peers::launch::launch`, which kills the group past it): its stdout, or an error
/// with its stderr and status. Its output goes through two scratch files in the temporary
/// directory (removed after), so no pipe can fill and stall it.
fn run_cmd(cmd: &mut Command, what: &str, limit: Duration) -> Result<String, String> {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let scratch = |k: &str| {
        std::env::temp_dir().join(format!("granshear-{}-{n}-{what}.{k}", std::process::id()))
    };
    let (out_path, err_path) = (scratch("out"), scratch("err"));
    let file =
        |p: &Path| std::fs::File::create(p).map_err(|e| format!("{what}: {}: {e}", p.display()));
    cmd.stdin(Stdio::null())
        .stdout(file(&out_path)?)
        .stderr(file(&err_path)?);
    let outcome = granshear_peers::launch::launch(cmd, limit, &mut || {});
    let read = |p: &Path| {
        let text = std::fs::read_to_string(p).unwrap_or_default();
        let _ = std::fs::remove_file(p);
        text
    };
    let (out, err) = (read(&out_path), read(&err_path));
    let outcome =
        outcome.map_err(|e| format!("{what}: cannot start ({e}); is Slurm installed?"))?;
    if let Some(why) = outcome.stopped {
        return Err(format!("{what}: {why}"));
    }
    if !outcome.status.success() {
        return Err(format!("{what}: {} ({})", err.trim(), outcome.status));
    }
    Ok(out)
}

/// Ids (`JOB_TASK` or `JOB`) of the given jobs that Slurm still has pending or running.
fn active(ids: &[String]) -> Result<std::collections::BTreeSet<String>, String> {
    let mut set = std::collections::BTreeSet::new();
    if ids.is_empty() {
        return Ok(set);
    }
    let arrays: std::collections::BTreeSet<&str> = ids
        .iter()
        .map(|i| i.split('_').next().unwrap_or(i))
        .collect();
    let list = arrays.into_iter().collect::<Vec<_>>().join(",");
    // -r: one line per array task; states that will still produce a result.
    let text = run_cmd(
        Command::new("squeue").args(["-h", "-r", "-o", "%i %T", "-j", &list]),
        "squeue",
        SLURM_COMMAND_LIMIT,
    )
    .or_else(|e| {
        // squeue fails for job ids it has already forgotten: none of them is active then.
        if e.contains("Invalid job id") {
            Ok(String::new())
        } else {
            Err(e)
        }
    })?;
    for line in text.lines() {
        let mut it = line.split_whitespace();
        let (Some(id), Some(state)) = (it.next(), it.next()) else {
            continue;
        };
        if matches!(
            state,
            "PENDING"
                | "RUNNING"
                | "CONFIGURING"
                | "COMPLETING"
                | "REQUEUED"
                | "RESIZING"
                | "SUSPENDED"
        ) {
            set.insert(id.to_string());
        }
    }
    Ok(set)
}

/// How Slurm ended a task, when it still remembers (`sacct`, else `scontrol`).
fn end_state(id: &str) -> String {
    if let Ok(t) = run_cmd(
        Command::new("sacct").args(["-n", "-X", "-P", "-o", "State,ExitCode", "-j", id]),
        "sacct",
        SLURM_COMMAND_LIMIT,
    ) {
        if let Some(l) = t.lines().find(|l| !l.trim().is_empty()) {
            return l.trim().replace('|', " exit ");
        }
    }
    if let Ok(t) = run_cmd(
        Command::new("scontrol").args(["show", "job", id]),
        "scontrol",
        SLURM_COMMAND_LIMIT,
    ) {
        let field = |k: &str| {
            t.split_whitespace()
                .find_map(|w| w.strip_prefix(k))
                .map(str::to_string)
        };
        if let Some(s) = field("JobState=") {
            return format!(
                "{s}{}",
                field("Reason=")
                    .filter(|r| r != "None")
                    .map(|r| format!(" ({r})"))
                    .unwrap_or_default()
            );
        }
    }
    "state no longer known to Slurm".into()
}

fn tail(path: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let v: Vec<&str> = text.lines().collect();
    v[v.len().saturating_sub(lines)..].join("\n")
}

/// Memory per task in MB: a generous bound from the particle count (neighbour lists, contact
/// history, the peers' own arrays).
fn mem_mb(w: &Work) -> u64 {
    512 + (w.scene().particles.count as u64 * 64) / 1024
}

/// `--time` in minutes for a group.
fn time_limit_min(items: &[&Item], t: &Throughputs) -> u64 {
    let s = items
        .iter()
        .map(|i| t.cpu_seconds(&i.work) / i.work.threads().max(1) as f64)
        .fold(0.0, f64::max);
    ((3.0 * s + 300.0) / 60.0).ceil() as u64
}

/// Submit the given items (all of one group) as one job array; records each task's id.
fn submit(
    items: &mut [&mut Item],
    group: &str,
    root: &Path,
    exe: &Path,
    opts: &SlurmOptions,
    t: &Throughputs,
) -> Result<(), String> {
    let adir = root.join("arrays");
    std::fs::create_dir_all(&adir).map_err(|e| format!("{}: {e}", adir.display()))?;
    let stamp = format!(
        "{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0)
    );
    let list = adir.join(format!("{group}-{stamp}.list"));
    let mut text = String::new();
    for it in items.iter() {
        text.push_str(&it.dir.join("work.json").to_string_lossy());
        text.push('\n');
    }
    granshear_series::atomic_write(&list, text.as_bytes()).map_err(|e| e.to_string())?;
    let refs: Vec<&Item> = items.iter().map(|i| &**i).collect();
    let threads = refs.iter().map(|i| i.work.threads()).max().unwrap_or(1);
    let mem = refs.iter().map(|i| mem_mb(&i.work)).max().unwrap_or(512);
    let minutes = time_limit_min(&refs, t);
    // Each task runs the work file on line SLURM_ARRAY_TASK_ID + 1 of the list, with its
    // output beside the work file.
    let script = format!(
        "#!/bin/sh\nwork=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" '{list}')\n\
         exec '{exe}' suite-work \"$work\" >\"$(dirname \"$work\")/slurm-${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}.out\" 2>&1\n",
        list = list.display(),
        exe = exe.display()
    );
    // the batch script as a file beside the list (sbatch reads it from its last argument)
    let script_file = adir.join(format!("{group}-{stamp}.sh"));
    granshear_series::atomic_write(&script_file, script.as_bytes()).map_err(|e| e.to_string())?;
    let mut cmd = Command::new("sbatch");
    cmd.arg("--parsable")
        .arg(format!("--job-name=gs-{group}"))
        .arg(format!("--array=0-{}", items.len() - 1))
        .arg(format!("--cpus-per-task={threads}"))
        .arg(format!("--mem={mem}M"))
        .arg(format!("--time={minutes}"))
        .arg(format!("--output={}", adir.join("%x-%A_%a.out").display()))
        .arg("--requeue");
    for (flag, v) in [
        ("--partition", &opts.partition),
        ("--account", &opts.account),
        ("--qos", &opts.qos),
    ] {
        if let Some(v) = v {
            cmd.arg(format!("{flag}={v}"));
        }
    }
    cmd.args(&opts.extra).arg(&script_file);
    let out = run_cmd(&mut cmd, "sbatch", SLURM_COMMAND_LIMIT)
        .map_err(|e| format!("sbatch refused the {group} array: {e}"))?;
    let id = out.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(format!("sbatch printed no job id: {out:?}"));
    }
    for (k, it) in items.iter_mut().enumerate() {
        let task = format!("{id}_{k}");
        let _ = std::fs::remove_file(it.dir.join(RESULT));
        granshear_series::atomic_write(&it.dir.join("job"), task.as_bytes())
            .map_err(|e| e.to_string())?;
        it.job = Some(task);
        it.attempts += 1;
    }
    eprintln!(
        "submitted {group}: job array {id} ({} tasks, {threads} cpu, {mem} MB, {minutes} min)",
        items.len()
    );
    Ok(())
}

/// Cancel the given jobs.
fn cancel(ids: &[String]) {
    if ids.is_empty() {
        return;
    }
    match wait_bounded(
        Command::new("scancel").args(ids).stdin(Stdio::null()),
        SLURM_COMMAND_LIMIT,
    ) {
        Ok(_) => eprintln!("cancelled {} Slurm task(s): {}", ids.len(), ids.join(" ")),
        Err(e) => eprintln!(
            "scancel of {} Slurm task(s) ({}): {e}",
            ids.len(),
            ids.join(" ")
        ),
    }
}

/// Run `cmd` to its end or at most `limit`, then kill it. For `scancel`, which the signal
/// hook runs while granshear is ending (when `granshear_peers::launch` no longer starts
/// programs).
fn wait_bounded(cmd: &mut Command, limit: Duration) -> Result<std::process::ExitStatus, String> {
    let mut child = cmd.spawn().map_err(|e| format!("cannot start ({e})"))?;
    let t0 = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(st)) => return Ok(st),
            Ok(None) if t0.elapsed() < limit => std::thread::sleep(Duration::from_millis(20)),
            Ok(None) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!(
                    "stopped after its time limit of {:.0} s",
                    limit.as_secs_f64()
                ));
            }
            Err(e) => return Err(e.to_string()),
        }
    }
}

/// Whether an item whose job ended while no driver watched left a usable result: a successful
/// `result.json` and its output still in place.
fn finished_ok(w: &Work, dir: &Path) -> bool {
    let ok = std::fs::read_to_string(dir.join(RESULT))
        .ok()
        .and_then(|t| serde_json::from_str::<WorkResult>(&t).ok())
        .is_some_and(|r| r.outcome.is_ok());
    ok && match w {
        Work::Prepare { file, .. } => file.is_file(),
        Work::Run { out, .. } => out.join("run.json").is_file(),
    }
}

/// The name of an item's bookkeeping directory: its group and a hash of the work.
fn item_name(w: &Work) -> String {
    let json = serde_json::to_string(w).unwrap_or_default();
    let h = crate::cache::key(&[&json]);
    match w {
        Work::Prepare { scene, .. } => format!("prep-{}-{h}", scene.name),
        Work::Run { scene, code, .. } => format!("{}-{code}-{h}", scene.name),
    }
}

/// Run every work item through Slurm and return their outcomes in order. `group_of` names the
/// array each item joins. Items whose job is still queued or running from an earlier driver
/// are waited for, not submitted again.
pub fn run_all(
    works: Vec<(Work, String)>,
    cache_root: &Path,
    opts: &SlurmOptions,
) -> Vec<Result<Option<u64>, String>> {
    let root = cache_root.join("slurm");
    let t = Throughputs::embedded();
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            let msg = format!("cannot find this program's path for the Slurm jobs: {e}");
            return works.iter().map(|_| Err(msg.clone())).collect();
        }
    };
    // On SIGINT/SIGTERM (granshear_peers::launch forwards them): cancel what is queued or
    // running; finished runs are already in the cache and the rest resumes on the next start.
    let submitted: Arc<Mutex<Vec<String>>> = Arc::default();
    let hook = {
        let submitted = Arc::clone(&submitted);
        granshear_peers::launch::on_signal(move || {
            let ids = submitted.lock().unwrap_or_else(|e| e.into_inner()).clone();
            cancel(&ids);
            eprintln!("interrupted: the driver cancelled its Slurm jobs and stops");
        })
    };
    let mut items: Vec<Item> = Vec::new();
    for (work, group) in works {
        let dir = root.join(item_name(&work));
        let mut it = Item {
            work,
            dir,
            group,
            attempts: 0,
            job: None,
            outcome: None,
        };
        if let Err(e) = std::fs::create_dir_all(&it.dir)
            .map_err(|e| format!("{}: {e}", it.dir.display()))
            .and_then(|()| it.work.write(&it.dir.join("work.json")))
        {
            it.outcome = Some(Err(e));
        } else if let Ok(job) = std::fs::read_to_string(it.dir.join("job")) {
            it.job = Some(job.trim().to_string());
            it.attempts = 1;
        }
        items.push(it);
    }
    // Jobs of an earlier driver: still active ones are adopted, finished ones are read.
    let known: Vec<String> = items.iter().filter_map(|i| i.job.clone()).collect();
    let live = match active(&known) {
        Ok(l) => l,
        Err(e) => {
            return items
                .iter()
                .map(|_| Err(format!("cannot query Slurm: {e}")))
                .collect();
        }
    };
    for it in items.iter_mut().filter(|i| i.outcome.is_none()) {
        let Some(j) = it.job.clone() else { continue };
        if live.contains(&j) {
            eprintln!("attached to Slurm task {j} ({})", it.work.label());
        } else if !finished_ok(&it.work, &it.dir) {
            // Ended while no driver watched, without a usable result: submitted again below
            // (a granshear run resumes from its checkpoint).
            let _ = std::fs::remove_file(it.dir.join(RESULT));
            it.job = None;
            it.attempts = 0;
        }
    }
    let mut start_groups = true;
    let t0 = Instant::now();
    loop {
        // Read results of tasks that left the queue.
        let ids: Vec<String> = items
            .iter()
            .filter(|i| i.outcome.is_none())
            .filter_map(|i| i.job.clone())
            .collect();
        let live = match active(&ids) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("squeue failed ({e}); retrying");
                std::thread::sleep(Duration::from_secs_f64(opts.poll_s));
                continue;
            }
        };
        for it in items.iter_mut().filter(|i| i.outcome.is_none()) {
            let Some(job) = it.job.clone() else { continue };
            if live.contains(&job) {
                continue;
            }
            let res = std::fs::read_to_string(it.dir.join(RESULT))
                .ok()
                .and_then(|t| serde_json::from_str::<WorkResult>(&t).ok());
            match res {
                Some(r) => {
                    eprintln!(
                        "[{:>7.1} s] {} finished in job {job} ({:.1} s): {}",
                        t0.elapsed().as_secs_f64(),
                        it.work.label(),
                        r.seconds,
                        if r.outcome.is_ok() { "ok" } else { "FAILED" }
                    );
                    it.outcome = Some(r.outcome);
                    it.job = None;
                }
                None => {
                    let state = end_state(&job);
                    let log = it.dir.join(format!("slurm-{job}.out"));
                    if it.attempts > opts.retries || opts.attach_only {
                        it.outcome = Some(Err(format!(
                            "Slurm task {job} ended without a result ({state}) after {} attempt(s); last lines of {}:\n{}",
                            it.attempts,
                            log.display(),
                            tail(&log, 15)
                        )));
                    } else {
                        eprintln!(
                            "{} (task {job}) ended without a result ({state}); resubmitting ({} of {} retries)",
                            it.work.label(),
                            it.attempts,
                            opts.retries
                        );
                    }
                    it.job = None;
                }
            }
        }
        *submitted.lock().unwrap_or_else(|e| e.into_inner()) =
            items.iter().filter_map(|i| i.job.clone()).collect();
        if granshear_peers::launch::signalled().is_some() {
            // The signal's hook cancelled the jobs; the process is ending.
            std::thread::sleep(Duration::from_secs(5));
            continue;
        }
        // Submit what has neither a job nor an outcome, one array per group.
        if !opts.attach_only || start_groups {
            let mut groups: Vec<String> = items
                .iter()
                .filter(|i| i.outcome.is_none() && i.job.is_none())
                .map(|i| i.group.clone())
                .collect();
            groups.sort();
            groups.dedup();
            for g in groups {
                if opts.attach_only {
                    for it in items
                        .iter_mut()
                        .filter(|i| i.group == g && i.outcome.is_none() && i.job.is_none())
                    {
                        it.outcome = Some(Err(
                            "--attach: no Slurm job was submitted for this run".into()
                        ));
                    }
                    continue;
                }
                let mut batch: Vec<&mut Item> = items
                    .iter_mut()
                    .filter(|i| i.group == g && i.outcome.is_none() && i.job.is_none())
                    .collect();
                if let Err(e) = submit(&mut batch, &g, &root, &exe, opts, &t) {
                    for it in batch {
                        it.outcome = Some(Err(e.clone()));
                    }
                }
            }
        }
        start_groups = false;
        let ids: Vec<String> = items.iter().filter_map(|i| i.job.clone()).collect();
        if granshear_peers::launch::signalled().is_some() {
            // A signal came while submitting: its hook may have missed the new arrays.
            cancel(&ids);
        }
        *submitted.lock().unwrap_or_else(|e| e.into_inner()) = ids;
        if items.iter().all(|i| i.outcome.is_some()) {
            break;
        }
        std::thread::sleep(Duration::from_secs_f64(opts.poll_s));
    }
    granshear_peers::launch::remove_on_signal(hook);
    items
        .into_iter()
        .map(|i| i.outcome.unwrap_or_else(|| Err("not run".into())))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Slurm client that hangs (an unresponsive controller) is ended at its limit and
    /// reported; one that answers gives its stdout, or its stderr on failure.
    #[test]
    fn slurm_commands_are_bounded_in_time() {
        let t0 = Instant::now();
        let e = run_cmd(
            Command::new("sh").args(["-c", "sleep 300"]),
            "squeue",
            Duration::from_millis(300),
        )
        .unwrap_err();
        assert!(e.starts_with("squeue: stopped after its time limit"), "{e}");
        let st = wait_bounded(
            Command::new("sh").args(["-c", "sleep 300"]),
            Duration::from_millis(300),
        );
        assert!(st.unwrap_err().contains("time limit"));
        assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
        let out = run_cmd(
            Command::new("sh").args(["-c", "echo 42"]),
            "sbatch",
            SLURM_COMMAND_LIMIT,
        );
        assert_eq!(out.as_deref(), Ok("42\n"));
        let e = run_cmd(
            Command::new("sh").args(["-c", "echo Invalid job id >&2; exit 1"]),
            "squeue",
            SLURM_COMMAND_LIMIT,
        )
        .unwrap_err();
        assert!(e.contains("Invalid job id"), "{e}");
    }
}
