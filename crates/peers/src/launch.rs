//! **Launching an external program**, bounded in time and never orphaned. Every program granshear
//! starts (LAMMPS, LIGGGHTS, `mpirun`, their `-h` version probe) goes through [`launch`] or
//! [`capture_stdout`]:
//!
//! - the program runs in a process group of its own (`process_group(0)`), so that it and
//!   whatever it starts (an MPI launcher's ranks) can be ended together with `killpg`;
//! - a time limit: past it the group gets SIGTERM, then SIGKILL after [`GRACE`], and the outcome
//!   says [`Stopped::Timeout`];
//! - after [`install_signal_forwarding`] (done once by the `granshear` binary), SIGINT, SIGTERM
//!   or SIGHUP to granshear end every running group the same way; the launches report
//!   [`Stopped::Signal`] and the process then ends as the signal asks. Without a running program
//!   a signal ends granshear at once, as it would without the forwarding. Work outside this
//!   process (batch jobs) registers its own cleanup with [`on_signal`].
//!
//! A Yade or MPI launcher reuses the same function: configure a `Command`, call [`launch`].

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Time between SIGTERM and SIGKILL of a program's group.
pub const GRACE: Duration = Duration::from_secs(2);

/// How often a running program is checked (exit, time limit, signal) and `poll` is called.
const TICK: Duration = Duration::from_millis(100);

/// Process groups of the programs running now (their leaders' pids).
static RUNNING: Mutex<Vec<i32>> = Mutex::new(Vec::new());

/// The signal granshear received (0: none).
static SIGNALLED: AtomicI32 = AtomicI32::new(0);

/// A cleanup action registered with [`on_signal`].
type Hook = Box<dyn Fn() + Send>;

/// Actions to run on SIGINT, SIGTERM or SIGHUP before granshear ends, by id.
static HOOKS: Mutex<Vec<(u64, Hook)>> = Mutex::new(Vec::new());

/// Register `f` to run when granshear receives SIGINT, SIGTERM or SIGHUP (with the forwarding
/// installed), before the process ends: for work that lives outside this process and its
/// groups, such as the batch jobs the Slurm executor submitted. Returns an id for
/// [`remove_on_signal`].
pub fn on_signal(f: impl Fn() + Send + 'static) -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    let id = NEXT.fetch_add(1, Ordering::SeqCst);
    HOOKS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push((id, Box::new(f)));
    id
}

/// Remove an action registered with [`on_signal`].
pub fn remove_on_signal(id: u64) {
    HOOKS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|(i, _)| *i != id);
}

/// Why a program was ended by granshear.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stopped {
    /// It ran past its time limit.
    Timeout(Duration),
    /// granshear received this signal (SIGINT, SIGTERM or SIGHUP).
    Signal(i32),
}

impl std::fmt::Display for Stopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stopped::Timeout(d) => write!(
                f,
                "stopped after its time limit of {:.0} s (its whole process group was killed)",
                d.as_secs_f64()
            ),
            Stopped::Signal(s) => write!(
                f,
                "stopped because granshear received {} (its whole process group was killed)",
                signal_name(*s)
            ),
        }
    }
}

/// How a launched program ended.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Its exit status (after a kill: the status of the kill).
    pub status: ExitStatus,
    /// Set when granshear ended it.
    pub stopped: Option<Stopped>,
    /// Wall time from start to end.
    pub wall: Duration,
}

impl Outcome {
    /// Whether it exited by itself with status 0.
    pub fn success(&self) -> bool {
        self.stopped.is_none() && self.status.success()
    }
}

fn signal_name(s: i32) -> &'static str {
    match s {
        libc::SIGINT => "SIGINT (Ctrl-C)",
        libc::SIGTERM => "SIGTERM",
        libc::SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

/// The signal granshear received, if any (the forwarding must be installed).
pub fn signalled() -> Option<i32> {
    match SIGNALLED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

fn running() -> std::sync::MutexGuard<'static, Vec<i32>> {
    RUNNING.lock().unwrap_or_else(|e| e.into_inner())
}

fn killpg(pgid: i32, sig: i32) {
    // SAFETY: killpg only sends a signal; a group that is gone gives ESRCH, which is ignored.
    unsafe {
        libc::killpg(pgid, sig);
    }
}

/// Forward SIGINT, SIGTERM and SIGHUP to the process groups of running programs: each gets
/// SIGTERM (its launch then kills it and reports [`Stopped::Signal`]); once none is left, or
/// after [`GRACE`] and a second more, and half a second for the caller to report, the process
/// ends as the signal's default action says (at once when no program was running). Call once,
/// early in `main`.
pub fn install_signal_forwarding() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("signal-forwarding".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                SIGNALLED.store(sig, Ordering::SeqCst);
                for (_, f) in HOOKS.lock().unwrap_or_else(|e| e.into_inner()).iter() {
                    f();
                }
                let had_programs = !running().is_empty();
                for &g in running().iter() {
                    killpg(g, libc::SIGTERM);
                }
                if had_programs {
                    let t0 = Instant::now();
                    // The launches kill and reap their groups; give the caller a moment to
                    // report the run as stopped.
                    while !running().is_empty() && t0.elapsed() < GRACE + Duration::from_secs(1) {
                        std::thread::sleep(Duration::from_millis(20));
                    }
                    for &g in running().iter() {
                        killpg(g, libc::SIGKILL);
                    }
                    std::thread::sleep(Duration::from_millis(500));
                }
                let _ = signal_hook::low_level::emulate_default_handler(sig);
                std::process::exit(128 + sig);
            }
        })?;
    Ok(())
}

/// Start `cmd` in a process group of its own and register the group.
fn spawn_in_group(cmd: &mut Command) -> std::io::Result<Child> {
    cmd.process_group(0);
    let child = cmd.spawn()?;
    running().push(child.id() as i32);
    Ok(child)
}

fn unregister(pgid: i32) {
    running().retain(|&g| g != pgid);
}

/// Wait for `child` (a group leader) to end, calling `poll` every tick; end its group on time
/// limit or signal. The group is killed after the leader exits in every case, so nothing it
/// started outlives it.
fn supervise(
    mut child: Child,
    limit: Duration,
    poll: &mut dyn FnMut(),
) -> std::io::Result<Outcome> {
    let pgid = child.id() as i32;
    let t0 = Instant::now();
    let result = (|| loop {
        if let Some(status) = child.try_wait()? {
            // ended by the SIGTERM the signal forwarding sent to its group
            let stopped = signalled()
                .filter(|_| !status.success())
                .map(Stopped::Signal);
            return Ok(Outcome {
                status,
                stopped,
                wall: t0.elapsed(),
            });
        }
        let why = match signalled() {
            Some(s) => Some(Stopped::Signal(s)),
            None if t0.elapsed() > limit => Some(Stopped::Timeout(limit)),
            None => None,
        };
        if let Some(why) = why {
            killpg(pgid, libc::SIGTERM);
            let t1 = Instant::now();
            let status = loop {
                if let Some(st) = child.try_wait()? {
                    break st;
                }
                if t1.elapsed() > GRACE {
                    killpg(pgid, libc::SIGKILL);
                    break child.wait()?;
                }
                std::thread::sleep(Duration::from_millis(20));
            };
            return Ok(Outcome {
                status,
                stopped: Some(why),
                wall: t0.elapsed(),
            });
        }
        std::thread::sleep(TICK);
        poll();
    })();
    if result.is_err() {
        let _ = child.kill();
        let _ = child.wait();
    }
    // members left behind by the leader (none for a well-behaved program)
    killpg(pgid, libc::SIGKILL);
    unregister(pgid);
    result
}

/// Run `cmd` (stdin, stdout, stderr and working directory as the caller set them) in its own
/// process group, at most `limit` of wall time, calling `poll` about every 100 ms while it runs
/// (progress bars). A signal to granshear received before the start refuses to start it.
pub fn launch(
    cmd: &mut Command,
    limit: Duration,
    poll: &mut dyn FnMut(),
) -> std::io::Result<Outcome> {
    if let Some(s) = signalled() {
        return Err(std::io::Error::other(format!(
            "not started: granshear received {}",
            signal_name(s)
        )));
    }
    let child = spawn_in_group(cmd)?;
    supervise(child, limit, poll)
}

/// [`launch`] with stdout captured (stdin and stderr closed): for short probes such as `lmp -h`.
pub fn capture_stdout(cmd: &mut Command, limit: Duration) -> std::io::Result<(Outcome, String)> {
    if let Some(s) = signalled() {
        return Err(std::io::Error::other(format!(
            "not started: granshear received {}",
            signal_name(s)
        )));
    }
    cmd.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null());
    let mut child = spawn_in_group(cmd)?;
    let mut out = child.stdout.take();
    let reader = std::thread::spawn(move || {
        let mut buf = Vec::new();
        if let Some(o) = out.as_mut() {
            let _ = o.read_to_end(&mut buf);
        }
        buf
    });
    let outcome = supervise(child, limit, &mut || {})?;
    let text = String::from_utf8_lossy(&reader.join().unwrap_or_default()).into_owned();
    Ok((outcome, text))
}

/// The last `n` non-empty lines of a text file, each prefixed with "  | ", or None when the
/// file is missing or empty.
pub fn tail(path: &Path, n: usize) -> Option<String> {
    let bytes = std::fs::read(path).ok()?;
    let text = String::from_utf8_lossy(&bytes);
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.is_empty() {
        return None;
    }
    let start = lines.len().saturating_sub(n);
    Some(
        lines[start..]
            .iter()
            .map(|l| format!("  | {l}"))
            .collect::<Vec<_>>()
            .join("\n"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_program_past_its_limit_is_killed_with_its_children() {
        let dir = std::env::temp_dir().join(format!("granshear-launch-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pidfile = dir.join("child.pid");
        // the shell starts a child that would outlive it, then waits
        let mut cmd = Command::new("sh");
        cmd.arg("-c")
            .arg(format!("sleep 300 & echo $! > {}; wait", pidfile.display()))
            .stdin(Stdio::null());
        let t0 = Instant::now();
        let o = launch(&mut cmd, Duration::from_millis(500), &mut || {}).unwrap();
        assert_eq!(
            o.stopped,
            Some(Stopped::Timeout(Duration::from_millis(500)))
        );
        assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
        let child: i32 = std::fs::read_to_string(&pidfile)
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
        // gone, or a zombie waiting for its new parent to reap it
        let alive = std::fs::read_to_string(format!("/proc/{child}/stat"))
            .map(|st| {
                let state = st.rsplit(')').next().unwrap_or("").trim_start();
                !state.starts_with('Z') && !state.starts_with('X')
            })
            .unwrap_or(false);
        assert!(!alive, "the grandchild {child} outlived the kill");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn exit_status_and_stdout_are_reported() {
        let mut cmd = Command::new("sh");
        cmd.arg("-c").arg("echo hello; exit 3");
        let (o, text) = capture_stdout(&mut cmd, Duration::from_secs(10)).unwrap();
        assert!(!o.success());
        assert_eq!(o.status.code(), Some(3));
        assert_eq!(o.stopped, None);
        assert_eq!(text, "hello\n");
    }
}
