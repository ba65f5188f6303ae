//! **Running a peer**: generate the deck into the run directory, start the program (from PATH or
//! `GRANSHEAR_LAMMPS` / `GRANSHEAR_LIGGGHTS`), follow its log with a progress bar, and write
//! `DIR/series.csv` and `DIR/run.json` in granshear's format (code, banner version, deck hash in
//! the notes, wall time, steps/s). A crash or truncated log keeps the partial series with
//! `complete = false` and returns an error naming the log file and line, the program's exit
//! status and the last lines of its log and screen output.
//!
//! The program runs through [`crate::launch::launch`]: in a process group of its own, bounded by
//! [`time_limit`] (the expected steps at a conservative throughput, or the caller's limit), and
//! ended with its whole group on timeout or on a signal to granshear.

use crate::deck::{generate, Start, INPUT_NAME};
use crate::log::ParsedLog;
use crate::units::dimless;
use crate::{Code, PeerError};
use granshear_scene::{Driver, Scene};
use granshear_series::{RunMeta, Sample, Specimen, FORMAT_VERSION};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

/// Particle-steps per second a peer is assumed to reach at least when its time limit is derived:
/// about 30 times below what LAMMPS and LIGGGHTS run at on this project's 2-core machine with
/// every core busy (`reference/perf/THROUGHPUT.md`), so a loaded host does not trip it.
pub const CONSERVATIVE_PARTICLE_STEPS_PER_S: f64 = 1e5;

/// Seconds added to every derived time limit (program start, reading the data file, the
/// neighbour lists of the first step).
pub const STARTUP_S: f64 = 60.0;

/// Where a peer run starts.
#[derive(Debug, Clone, PartialEq)]
pub enum StartFrom {
    /// The random gas of stage (i), made by the caller (the granshear binary passes
    /// `granshear_engine::random_gas`, so that granshear and the peer start from the same state);
    /// the peer runs the whole preparation from it.
    Gas(Box<Specimen>),
    /// A granshear-prepared specimen file (`specimen.json`); the peer only shears.
    Specimen(PathBuf),
}

/// Options of [`run_external`].
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalOptions {
    pub from: StartFrom,
    /// Progress bar on stderr (forced off when stderr is not a terminal).
    pub progress: bool,
    /// Threads asked for. The peers always run serially (the Debian LAMMPS has no OPENMP package
    /// and both programs parallelise with MPI, which granshear does not drive); a request for more
    /// is recorded in run.json's notes.
    pub threads: Option<usize>,
    /// Wall-time limit of the program; None: [`time_limit`] of the scene.
    pub timeout: Option<Duration>,
    /// MPI ranks: 1 runs the program itself; more run the same deck under
    /// `mpirun -np RANKS` (see [`mpi_command`]). The series' bits depend on it.
    pub ranks: usize,
}

/// Most MPI ranks a peer run may ask for.
pub const MAX_RANKS: usize = 1024;

/// The command that starts `program` on `ranks` MPI ranks: the program itself for one rank,
/// else Open MPI's `mpirun -np RANKS` (as root, oversubscribed and unbound, so it also runs on a
/// machine or a Slurm allocation with fewer cores than ranks). The deck is the same either way.
pub fn mpi_command(program: &Path, ranks: usize) -> Command {
    if ranks <= 1 {
        return Command::new(program);
    }
    let mut c = Command::new("mpirun");
    c.args([
        "--allow-run-as-root",
        "--oversubscribe",
        "--bind-to",
        "none",
        "-np",
    ])
    .arg(ranks.to_string())
    .arg(program);
    c
}

/// The command running a LAMMPS-family deck (`in.granshear` in the current directory) on `ranks`
/// MPI ranks, writing its log to `log` and nothing to the screen.
pub fn lammps_family_command(program: &Path, ranks: usize, log: &str) -> Command {
    let mut c = mpi_command(program, ranks);
    c.args(["-in", INPUT_NAME, "-log", log, "-screen", "none"]);
    c
}

/// Wall-time limit of a version probe.
pub const PROBE_LIMIT: Duration = Duration::from_secs(10);

/// Version banner of a LAMMPS-family program from its `-h` output, None when it does not
/// answer within [`PROBE_LIMIT`]. With `-log none`: LIGGGHTS otherwise writes `log.liggghts`
/// into the working directory even for `-h`.
pub fn lammps_family_version(program: &Path) -> Option<String> {
    let mut cmd = Command::new(program);
    cmd.args(["-log", "none", "-h"]);
    // bounded like every peer launch: a program that hangs on `-h` is taken as absent
    let (outcome, text) = crate::launch::capture_stdout(&mut cmd, PROBE_LIMIT).ok()?;
    if outcome.stopped.is_some() {
        eprintln!(
            "warning: {} -h {}; taken as not installed",
            program.display(),
            outcome.stopped?
        );
        return None;
    }
    let line = text
        .lines()
        .map(str::trim)
        .find(|l| l.contains("LAMMPS") || l.contains("LIGGGHTS") || l.contains("Simulator"))?
        .to_string();
    let v = crate::log::banner_version(&line)
        .or_else(|| {
            line.rsplit(" - ")
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .skip(1)
                .map(str::to_string)
                .reduce(|a, b| format!("{a} - {b}"))
        })
        .unwrap_or(line);
    Some(v)
}

/// Steps the deck of `scene` runs from `mode`: the shear, and from the gas also the stages of
/// the preparation at their longest.
pub fn expected_steps(scene: &Scene, mode: crate::StartMode) -> u64 {
    let dl = dimless(scene);
    let shear = scene.derived().shear_steps;
    match mode {
        crate::StartMode::Specimen => shear,
        crate::StartMode::Gas => {
            let p = &scene.preparation;
            let prep = (p.gas_time + p.compression_time + p.max_relax_time) / dl.dt;
            shear.saturating_add(prep.ceil().min(u64::MAX as f64) as u64)
        }
    }
}

/// Default wall-time limit of a peer run: [`STARTUP_S`] plus the expected particle-steps at
/// [`CONSERVATIVE_PARTICLE_STEPS_PER_S`].
pub fn time_limit(scene: &Scene, mode: crate::StartMode) -> Duration {
    time_limit_at(scene, mode, CONSERVATIVE_PARTICLE_STEPS_PER_S)
}

/// [`time_limit`] at another conservative throughput (a peer's
/// [`crate::Peer::conservative_particle_steps_per_s`]).
pub fn time_limit_at(scene: &Scene, mode: crate::StartMode, particle_steps_per_s: f64) -> Duration {
    let work = expected_steps(scene, mode) as f64 * scene.particles.count as f64;
    Duration::from_secs_f64((STARTUP_S + work / particle_steps_per_s).min(1e9))
}

/// The time limit as said in a message: where it came from.
fn limit_origin(
    scene: &Scene,
    code: Code,
    mode: crate::StartMode,
    given: Option<Duration>,
) -> String {
    match given {
        Some(_) => "the limit given (--peer-timeout or the suite's peer_timeout_s)".into(),
        None => format!(
            "the limit derived from {} steps of {} particles at a conservative {:.0e} particle-steps/s plus {STARTUP_S:.0} s; --peer-timeout SECONDS sets another",
            expected_steps(scene, mode),
            scene.particles.count,
            code.conservative_particle_steps_per_s()
        ),
    }
}

/// Find the program: `$GRANSHEAR_LAMMPS` / `$GRANSHEAR_LIGGGHTS` if set, else `lmp` / `liggghts`
/// on PATH.
pub fn find_program(code: Code) -> Result<PathBuf, PeerError> {
    let missing = |binary: String| PeerError::Missing {
        code,
        binary,
        env: code.env_var(),
        hint: code.install_hint(),
    };
    if let Some(p) = std::env::var_os(code.env_var()).filter(|v| !v.is_empty()) {
        let p = PathBuf::from(p);
        if p.is_file() {
            return Ok(p);
        }
        if p.components().count() == 1 {
            if let Some(found) = search_path(&p) {
                return Ok(found);
            }
        }
        return Err(missing(p.display().to_string()));
    }
    search_path(Path::new(code.default_binary()))
        .ok_or_else(|| missing(code.default_binary().to_string()))
}

fn search_path(name: &Path) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|c| c.is_file())
}

/// Whether a program is available (for tests that skip outside CI).
pub fn available(code: Code) -> bool {
    find_program(code).is_ok()
}

/// The policy of every test that drives a real program: true when `code` is installed; under CI
/// (env `CI` set) a missing program panics with its install command, so CI never skips silently;
/// elsewhere it prints why and returns false so the test can skip.
pub fn available_or_skip(code: Code) -> bool {
    if available(code) {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!(
            "CI is set but {code} is missing: install it with `{}`",
            code.install_hint()
        );
    }
    eprintln!("skipping: {code} not installed ({})", code.install_hint());
    false
}

/// The granshear commit that generated the deck, embedded at build time.
fn git_commit() -> String {
    granshear_series::build::build().git_commit
}

/// The starting state for `from`.
pub fn start_state(from: &StartFrom) -> Result<Specimen, PeerError> {
    match from {
        StartFrom::Specimen(p) => Ok(Specimen::read(p)?),
        StartFrom::Gas(gas) => Ok((**gas).clone()),
    }
}

/// Run `scene` on `code` into `out` (created): deck, program run, `series.csv`, `run.json`.
pub fn run_external(
    scene: &Scene,
    code: Code,
    out: &Path,
    opts: &ExternalOptions,
) -> Result<RunMeta, PeerError> {
    find_program(code)?;
    let state = start_state(&opts.from)?;
    let start = match opts.from {
        StartFrom::Gas(_) => Start::Gas(&state),
        StartFrom::Specimen(_) => Start::Specimen(&state),
    };
    let deck = generate(scene, code, start)?;
    let note = match &opts.from {
        StartFrom::Gas(_) => "start: random gas; the program ran the whole preparation".to_string(),
        StartFrom::Specimen(f) => format!(
            "start: prepared specimen {} (tangential springs not transferable, started at zero)",
            f.display()
        ),
    };
    let program = find_program(code)?;
    if !(1..=MAX_RANKS).contains(&opts.ranks) {
        return Err(PeerError::Input(format!(
            "ranks = {}: allowed 1 ..= {MAX_RANKS} MPI ranks",
            opts.ranks
        )));
    }
    run_deck_ranks(
        &program,
        scene,
        code,
        &deck,
        &note,
        out,
        opts.progress,
        opts.threads,
        opts.timeout,
        opts.ranks,
    )
}

/// Run an already generated deck in `out` (see [`run_external`]); `start_note` goes into the
/// run.json notes.
pub fn run_deck(
    scene: &Scene,
    code: Code,
    deck: &crate::Deck,
    start_note: &str,
    out: &Path,
    progress: bool,
    threads: Option<usize>,
) -> Result<RunMeta, PeerError> {
    let program = find_program(code)?;
    run_deck_with(
        &program, scene, code, deck, start_note, out, progress, threads,
    )
}

/// [`run_deck`] with an explicit executable.
#[allow(clippy::too_many_arguments)]
pub fn run_deck_with(
    program: &Path,
    scene: &Scene,
    code: Code,
    deck: &crate::Deck,
    start_note: &str,
    out: &Path,
    progress: bool,
    threads: Option<usize>,
) -> Result<RunMeta, PeerError> {
    run_deck_ranks(
        program, scene, code, deck, start_note, out, progress, threads, None, 1,
    )
}

/// [`run_deck_with`] with a time limit (None: [`time_limit`]) on `ranks` MPI ranks
/// ([`mpi_command`]).
#[allow(clippy::too_many_arguments)]
pub fn run_deck_ranks(
    program: &Path,
    scene: &Scene,
    code: Code,
    deck: &crate::Deck,
    start_note: &str,
    out: &Path,
    progress: bool,
    threads: Option<usize>,
    timeout: Option<Duration>,
    ranks: usize,
) -> Result<RunMeta, PeerError> {
    let program = program.to_path_buf();
    if ranks > 1 && !code.capabilities().mpi {
        return Err(PeerError::Input(format!(
            "ranks = {ranks}: {code} runs on one rank only (no MPI)"
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| PeerError::Io {
        path: out.to_path_buf(),
        message: e.to_string(),
    })?;
    deck.write(out)?;
    // The Debian LAMMPS 29 Sep 2021 has no OPENMP package (`lmp -h`: no */omp styles): threads
    // are not used; parallel runs are MPI ranks (`ranks`), and run.json says which.
    let asked = threads.unwrap_or(1);
    let threads = ranks.max(1);
    let mut start_note = start_note.to_string();
    if asked != 1 {
        start_note.push_str(&format!(
            "; {asked} threads were requested, the peer ran on {threads} MPI rank(s) of one thread (no OPENMP package in this build)"
        ));
    }
    if ranks > 1 {
        start_note.push_str(&format!("; MPI: mpirun -np {ranks}"));
    }
    let log_path = out.join(code.log_name());
    let _ = std::fs::remove_file(&log_path);
    let _ = std::fs::remove_file(out.join(crate::deck::CONTACTS_NAME));
    let _ = std::fs::remove_file(out.join(crate::deck::CONTACT_ATOMS_NAME));
    let screen = std::fs::File::create(out.join("screen.txt")).map_err(|e| PeerError::Io {
        path: out.join("screen.txt"),
        message: e.to_string(),
    })?;
    let mut cmd = code.command(&program, ranks);
    cmd.current_dir(out)
        .env("OMP_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(screen.try_clone().map_err(|e| PeerError::Io {
            path: out.join("screen.txt"),
            message: e.to_string(),
        })?)
        .stderr(screen);
    let der = scene.derived();
    let dl = dimless(scene);
    let limit = timeout.unwrap_or_else(|| {
        time_limit_at(scene, deck.mode, code.conservative_particle_steps_per_s())
    });
    let bar = progress_bar(progress, der.shear_steps, code);
    let mut poll = || {
        if let Some(b) = &bar {
            if let Ok(text) = std::fs::read_to_string(&log_path) {
                let p = code.parse_output(&log_path, &text, dl.dt, dl.rate, false);
                if p.shear_started {
                    b.set_position(p.samples.last().map(|s| s.step).unwrap_or(0));
                    b.set_message("shear");
                } else {
                    b.set_message("preparation");
                }
            }
        }
    };
    let outcome = crate::launch::launch(&mut cmd, limit, &mut poll).map_err(|e| PeerError::Io {
        path: program.clone(),
        message: format!("cannot start: {e}"),
    })?;
    let wall = outcome.wall.as_secs_f64();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let text = std::fs::read_to_string(&log_path).unwrap_or_default();
    let mut parsed = code.parse_output(&log_path, &text, dl.dt, dl.rate, true);
    // Keep granshear's sampling: every `sample_every` steps plus the run's last step.
    parsed
        .samples
        .retain(|s| s.step % der.sample_every == 0 || s.step == der.shear_steps);
    if let Err(e) = crate::contacts::reduce_run_dir(out, code, scene, &mut parsed.samples) {
        if parsed.problem.is_none() {
            parsed.problem = Some(crate::log::LogProblem {
                path: out.join(crate::deck::CONTACTS_NAME),
                line: 0,
                message: e,
            });
        }
    }
    if !outcome.success() {
        // what granshear saw first, then what the log says, then the program's last words
        let mut message = match outcome.stopped {
            Some(why @ crate::launch::Stopped::Timeout(_)) => format!(
                "{} {why}; {}",
                program.display(),
                limit_origin(scene, code, deck.mode, timeout)
            ),
            Some(why) => format!("{} {why}", program.display()),
            None => format!("{} exited with {}", program.display(), outcome.status),
        };
        let line = match &parsed.problem {
            Some(p) => {
                message.push_str(&format!("; {}", p.message));
                p.line
            }
            None => text.lines().count(),
        };
        parsed.problem = Some(crate::log::LogProblem {
            path: log_path.clone(),
            line,
            message,
        });
    }
    let meta = meta_for(
        scene,
        code,
        &deck.hash(),
        &parsed,
        wall,
        threads,
        &start_note,
    );
    granshear_series::write_series(&out.join("series.csv"), &parsed.samples)?;
    granshear_series::write_meta(&out.join("run.json"), &meta)?;
    if let Some(p) = parsed.problem {
        return Err(PeerError::Run {
            code,
            problem: p.to_string(),
            rows: parsed.samples.len(),
            dir: out.to_path_buf(),
            tail: output_tails(out, &log_path),
        });
    }
    if parsed.samples.is_empty() {
        return Err(PeerError::Run {
            code,
            problem: format!(
                "{}: no thermo rows after the shear marker",
                log_path.display()
            ),
            rows: 0,
            dir: out.to_path_buf(),
            tail: output_tails(out, &log_path),
        });
    }
    Ok(meta)
}

/// The last lines of the program's log and screen output, for an error message.
fn output_tails(out: &Path, log_path: &Path) -> String {
    let mut t = String::new();
    for f in [log_path.to_path_buf(), out.join("screen.txt")] {
        match crate::launch::tail(&f, 8) {
            Some(lines) => t.push_str(&format!("\nlast lines of {}:\n{lines}", f.display())),
            None => t.push_str(&format!("\n{}: empty or missing", f.display())),
        }
    }
    t
}

/// The optional columns that no sample of a peer's series fills (all NaN).
fn empty_columns(samples: &[Sample]) -> Vec<&'static str> {
    type Column = (&'static str, fn(&Sample) -> f64);
    let columns: [Column; 5] = [
        ("Z_nr", |s| s.z_nr),
        ("eel", |s| s.eel),
        ("sliding", |s| s.sliding),
        ("erot_frac", |s| s.erot_frac),
        ("ft_fn", |s| s.ft_fn),
    ];
    columns
        .iter()
        .filter(|(_, get)| !samples.is_empty() && samples.iter().all(|s| get(s).is_nan()))
        .map(|(name, _)| *name)
        .collect()
}

pub(crate) fn meta_for(
    scene: &Scene,
    code: Code,
    deck_hash: &str,
    p: &ParsedLog,
    wall: f64,
    threads: usize,
    start_note: &str,
) -> RunMeta {
    let dl = dimless(scene);
    let steps = p
        .loop_steps
        .or_else(|| p.samples.last().map(|s| s.step))
        .unwrap_or(0);
    // run.json holds no NaN (JSON has none): an unfinished shear run counts its whole wall time.
    let shear_wall = p.loop_time_s.unwrap_or(wall);
    let sps = if shear_wall > 0.0 {
        steps as f64 / shear_wall
    } else {
        0.0
    };
    let mut notes = vec![
        format!(
            "deck sha256 {deck_hash} ({} + {})",
            code.input_name(),
            code.data_name()
        ),
        start_note.to_string(),
    ];
    let empty = empty_columns(&p.samples);
    if !empty.is_empty() {
        notes.push(format!(
            "not measured by this peer (empty columns): {}",
            empty.join(", ")
        ));
    }
    if scene.shear.driver == Driver::Walls {
        notes.push(
            "walls driver: Z, p, T, stresses over the central region; contacts = half the contact count of particles in it"
                .into(),
        );
    }
    if let Some(pr) = &p.problem {
        notes.push(format!("incomplete: {pr}"));
    }
    RunMeta {
        format_version: FORMAT_VERSION,
        code: code.name().into(),
        code_version: p.version.clone().unwrap_or_else(|| "unknown".into()),
        git_commit: git_commit(),
        scene_name: scene.name.clone(),
        scene_hash: scene.hash(),
        scene: serde_json::to_value(scene).unwrap_or(serde_json::Value::Null),
        driver: match scene.shear.driver {
            Driver::LeesEdwards => "lees-edwards".into(),
            Driver::Walls => "walls".into(),
        },
        seed: scene.seed,
        dt: dl.dt,
        threads,
        particles: scene.particles.count,
        steps,
        wall_time_s: wall,
        shear_wall_time_s: shear_wall,
        steps_per_s: sps,
        particle_steps_per_s: sps * scene.particles.count as f64,
        complete: p.problem.is_none() && !p.samples.is_empty(),
        notes,
        // The granshear build that generated the deck (the peer's own version is code_version).
        build: Some(granshear_series::build::build()),
    }
}

/// A progress bar over the shear steps, or None when off or stderr is not a terminal.
fn progress_bar(on: bool, steps: u64, code: Code) -> Option<indicatif::ProgressBar> {
    if !on || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return None;
    }
    let b = indicatif::ProgressBar::new(steps);
    let style = indicatif::ProgressStyle::with_template(&format!(
        "{code} {{msg}} [{{bar:40}}] {{pos}}/{{len}} steps, {{per_sec}}, eta {{eta}}"
    ))
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    b.set_style(style);
    Some(b)
}
