//! Helpers shared by the studies: scene variants (N, steps, shortened preparation), the
//! prepared-specimen cache keyed by `Scene::preparation_hash`, running LAMMPS on a
//! `granshear_peers` deck (serial or `mpirun -np P`) and reading its `Loop time`, machine load,
//! and writing tables atomically.

use anyhow::{bail, Context, Result};
use granshear_peers::{Code, Start};
use granshear_scene::Scene;
use granshear_series::{atomic_write, Specimen};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The base scene of the throughput benchmark: N = 2000, nu = 0.60, mu = 0.3, Lees-Edwards
/// shear at gamma_dot* = 1e-3 (the paper's Table 1(b) packing, `decks/paper/packing_nu060_r1e-3.toml`).
pub const BASE_SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../decks/paper/packing_nu060_r1e-3.toml"
);

/// Default cache of prepared specimens.
pub fn default_cache() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../target/bench-specimens"
    ))
}

/// Friction during the quick preparation's compression. 0.5 jams the nu = 0.60 packing within
/// the shortened stages (Z0 = 3.6-4.0, p0* ~ 3e-4..7e-4 for N = 500..32000); the deck's
/// mu0 = 0.25 (chosen for the paper's p0* with the full protocol) leaves it unjammed with the
/// short one (Z0 = 0.10-0.17, p0* ~ 3e-7), a different benchmark
/// (`reference/perf/THROUGHPUT.md`, "The bench's specimen").
pub const QUICK_MU0: f64 = 0.5;

/// Shorten the preparation so that N = 32000 prepares in about a minute: the benchmark needs a
/// dense frictional packing at the scene's nu, not the paper's slow protocol (t* = 1.9e4).
/// Times in t* (dimensionless with sqrt(rho_p d^3 / k_n)); the compression friction is
/// [`QUICK_MU0`].
pub fn quick_preparation(scene: &mut Scene) {
    let p = &mut scene.preparation;
    p.mu0 = QUICK_MU0;
    p.gas_time = p.gas_time.min(20.0);
    p.compression_time = p.compression_time.min(300.0);
    p.max_relax_time = p.max_relax_time.min(300.0);
    p.ke_threshold = p.ke_threshold.max(1e-8);
}

/// Set the shear stage to exactly `steps` steps (strain = steps rate dt, up to rounding).
pub fn set_steps(scene: &mut Scene, steps: u64) {
    let d = scene.derived();
    let rate_dt = scene.shear.rate * (d.dt / scene.scales().time);
    scene.shear.strain = (steps as f64 - 0.5) * rate_dt;
    // Keep the window no longer than the run and the sample interval within the window
    // (validation); the sampling is unchanged unless the run is shorter than one interval.
    if scene.shear.window > scene.shear.strain {
        let si = scene.derived().sample_interval;
        scene.shear.window = scene.shear.strain;
        scene.shear.sample_interval = Some(si.min(scene.shear.strain));
    }
}

/// A prepared specimen for `scene` (serial preparation), from `cache` when present.
pub fn specimen(scene: &Scene, cache: &Path) -> Result<(Specimen, PathBuf)> {
    let mut s = scene.clone();
    s.integration.threads = 1;
    let file = cache.join(format!(
        "specimen-n{}-{}.json",
        s.particles.count,
        s.preparation_hash()
    ));
    if file.is_file() {
        if let Ok(sp) = Specimen::read(&file) {
            return Ok((sp, file));
        }
    }
    std::fs::create_dir_all(cache).with_context(|| format!("creating {}", cache.display()))?;
    eprintln!(
        "preparing N = {} (nu = {}) into {} ...",
        s.particles.count,
        s.preparation.nu,
        file.display()
    );
    let sp = granshear_engine::prepare(&s, 1, false)
        .with_context(|| format!("preparing N = {}", s.particles.count))?;
    sp.write(&file)?;
    eprintln!(
        "  prepared in {:.1} s: Z0 = {:.3}, p0* = {:.3e}",
        sp.wall_time_s, sp.z0, sp.p0
    );
    Ok((sp, file))
}

/// The throughput scene (`BASE_SCENE` with `n` particles and the shortened preparation) as a
/// sheared simulation on `threads` threads, 200 steps in (so that tangential history has
/// developed), with the scene: the state the micro-benchmarks time (the criterion benches,
/// `examples/batches.rs`).
pub fn sheared_sim(n: usize, threads: usize) -> Result<(granshear_engine::sim::Sim, Scene)> {
    let mut scene = Scene::load(Path::new(BASE_SCENE))?;
    scene.particles.count = n;
    quick_preparation(&mut scene);
    let (sp, _) = specimen(&scene, &default_cache())?;
    let mut sim =
        granshear_engine::prepare::sim_from_specimen(&scene, &sp, scene.contact.mu, threads)?;
    sim.set_shear_rate(scene.shear.rate / scene.scales().time);
    for _ in 0..200 {
        sim.step(false);
    }
    Ok((sim, scene))
}

/// One LAMMPS measurement: shear-stage loop time, its CPU time and steps.
#[derive(Debug, Clone, Copy)]
pub struct LammpsTiming {
    pub loop_time_s: f64,
    /// CPU seconds of the shear runs, all processes: sum of `Loop time` x `% CPU use` x procs.
    pub cpu_s: f64,
    pub steps: u64,
}

/// CPU seconds used by the runs after the shear marker of a LAMMPS log: each `Loop time of T on
/// P procs` is followed by `X% CPU use with P MPI tasks`; CPU = T X/100 P.
pub fn lammps_cpu_seconds(text: &str) -> Option<f64> {
    let after = &text[text.rfind(granshear_peers::deck::SHEAR_MARKER)?..];
    let mut total = 0.0;
    let mut pending: Option<(f64, f64)> = None;
    let mut found = false;
    for l in after.lines().map(str::trim) {
        if l.starts_with("Loop time of") {
            let t: Vec<&str> = l.split_whitespace().collect();
            let time: f64 = t.get(3)?.parse().ok()?;
            let procs: f64 = t.get(5)?.parse().ok()?;
            pending = Some((time, procs));
        } else if let (Some((time, procs)), true) = (pending, l.contains("% CPU use with")) {
            let pct: f64 = l.split('%').next()?.trim().parse().ok()?;
            total += time * pct / 100.0 * procs;
            pending = None;
            found = true;
        }
    }
    found.then_some(total)
}

/// CPU seconds of the calling thread (from /proc/thread-self/schedstat, nanoseconds), NaN when
/// unavailable.
pub fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .next()
                .and_then(|t| t.parse::<f64>().ok())
        })
        .map(|ns| ns * 1e-9)
        .unwrap_or(f64::NAN)
}

/// CPU seconds (user + system) of the whole process, all threads (from /proc/self/stat, clock
/// ticks of 10 ms), NaN when unavailable.
pub fn process_cpu_seconds() -> f64 {
    let s = match std::fs::read_to_string("/proc/self/stat") {
        Ok(s) => s,
        Err(_) => return f64::NAN,
    };
    let rest = match s.rfind(')') {
        Some(k) => &s[k + 2..],
        None => return f64::NAN,
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    // fields 14 and 15 of stat (utime, stime) are 12 and 13 after the command name
    match (
        f.get(11).and_then(|x| x.parse::<f64>().ok()),
        f.get(12).and_then(|x| x.parse::<f64>().ok()),
    ) {
        (Some(u), Some(k)) => (u + k) / 100.0,
        _ => f64::NAN,
    }
}

/// Which observation the LAMMPS deck of a throughput run makes. Both decks are the same
/// `granshear_peers` deck (same data file, pair style, integration, `fix deform`, dt, steps and
/// sampling interval); only the computes printed by `thermo` at each sampling step differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LammpsDeck {
    /// The validation deck's observation: the full stress tensor (pair virial, the torques'
    /// half, the kinetic part), Z, C, T, both kinetic energies and the largest overlap
    /// (`compute pair/local`) at every sampling step.
    Full,
    /// What a LAMMPS user would sample: Z (`compute contact/atom`, summed), `press` and `ke` at
    /// every sampling step ([`lean_lammps_input`]).
    Lean,
}

/// First and last line of the measurement block of a `granshear_peers` LAMMPS input script.
const MEASURE_BEGIN: &str = "# ---- measurements";
const MEASURE_END: &str = "thermo_modify norm no format float %.17g";

/// The lean variant of a `granshear_peers` LAMMPS input script for `n` particles: its
/// measurement block (from the `# ---- measurements` line to `thermo_modify`) replaced by a
/// `thermo` line of Z, pressure and kinetic energy; every other line is kept as it is.
pub fn lean_lammps_input(full: &str, n: usize) -> Result<String> {
    let lines: Vec<&str> = full.lines().collect();
    let begin = lines
        .iter()
        .position(|l| l.starts_with(MEASURE_BEGIN))
        .with_context(|| format!("LAMMPS deck: no `{MEASURE_BEGIN}` line"))?;
    let end = begin
        + lines[begin..]
            .iter()
            .position(|l| *l == MEASURE_END)
            .with_context(|| format!("LAMMPS deck: no `{MEASURE_END}` after `{MEASURE_BEGIN}`"))?;
    let lean = [
        "# ---- measurements (lean, written by granshear bench): Z, pressure and kinetic energy"
            .to_string(),
        "variable gs_rate equal 0.0".to_string(),
        "compute gs_c all contact/atom".to_string(),
        "compute gs_csum all reduce sum c_gs_c".to_string(),
        format!("variable Z equal c_gs_csum/{n}"),
        "thermo_style custom step v_Z press ke".to_string(),
        MEASURE_END.to_string(),
    ];
    let mut out: Vec<String> = lines[..begin].iter().map(|l| l.to_string()).collect();
    out.extend(lean);
    out.extend(lines[end + 1..].iter().map(|l| l.to_string()));
    let mut s = out.join("\n");
    s.push('\n');
    Ok(s)
}

/// A `granshear_peers` LAMMPS input script without its per-contact dump (the `dump gs_cfd`
/// file of every contact's forces, which the validation run reduces into `ft_fn` and
/// `sliding`): a throughput measurement times the shear, not granshear's post-processing
/// written out as text by LAMMPS, and the lean deck has no `compute gs_cf` for it to read.
pub fn without_contact_dump(input: &str) -> String {
    let mut out: String = input
        .lines()
        .filter(|l| !l.starts_with("dump gs_cfd ") && !l.starts_with("dump_modify gs_cfd "))
        .collect::<Vec<_>>()
        .join("\n");
    out.push('\n');
    out
}

/// Run `scene` on LAMMPS from `specimen` (the granshear-prepared state, tangential springs at
/// zero) with `procs` MPI processes in `dir`, with the observation of `kind`; returns the shear
/// run's `Loop time`. The deck stays in `dir` (`in.granshear`, `data.granshear`, `log.lammps`).
pub fn run_lammps(
    scene: &Scene,
    specimen: &Specimen,
    procs: usize,
    dir: &Path,
    kind: LammpsDeck,
) -> Result<LammpsTiming> {
    let program = granshear_peers::run::find_program(Code::Lammps)?;
    let mut deck = granshear_peers::generate(scene, Code::Lammps, Start::Specimen(specimen))?;
    deck.input = without_contact_dump(&deck.input);
    if kind == LammpsDeck::Lean {
        deck.input = lean_lammps_input(&deck.input, scene.particles.count)?;
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    deck.write(dir)?;
    let log = dir.join("log.lammps");
    let _ = std::fs::remove_file(&log);
    let mut cmd = if procs > 1 {
        let mut c = Command::new("mpirun");
        c.args([
            "--allow-run-as-root",
            "--oversubscribe",
            "--bind-to",
            "none",
            "-np",
        ])
        .arg(procs.to_string())
        .arg(&program);
        c
    } else {
        Command::new(&program)
    };
    cmd.current_dir(dir)
        .args([
            "-in",
            granshear_peers::deck::INPUT_NAME,
            "-log",
            "log.lammps",
            "-screen",
            "none",
        ])
        .env("OMP_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(
            std::fs::File::create(dir.join("stderr.txt"))
                .with_context(|| format!("creating {}", dir.join("stderr.txt").display()))?,
        );
    let limit = granshear_peers::run::time_limit(scene, granshear_peers::StartMode::Specimen);
    let outcome = granshear_peers::launch::launch(&mut cmd, limit, &mut || {})
        .with_context(|| format!("starting {}", program.display()))?;
    if let Some(why) = outcome.stopped {
        bail!("LAMMPS ({procs} procs) {why}");
    }
    let stderr = std::fs::read_to_string(dir.join("stderr.txt")).unwrap_or_default();
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    let dl = granshear_peers::units::dimless(scene);
    let parsed = granshear_peers::log::parse_log(&log, &text, dl.dt, dl.rate, true);
    if let Some(p) = parsed.problem {
        bail!(
            "LAMMPS ({procs} procs) failed: {p}; stderr: {}",
            stderr.trim()
        );
    }
    match (parsed.loop_time_s, parsed.loop_steps) {
        (Some(t), Some(n)) if n > 0 => Ok(LammpsTiming {
            loop_time_s: t,
            cpu_s: lammps_cpu_seconds(&text).unwrap_or(f64::NAN),
            steps: n,
        }),
        _ => bail!("{}: no `Loop time` of the shear run", log.display()),
    }
}

/// The 1-minute load average (from /proc/loadavg), NaN when unavailable.
pub fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|t| t.parse().ok()))
        .unwrap_or(f64::NAN)
}

/// Write `text` atomically, creating the parent directory.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    atomic_write(path, text.as_bytes())?;
    Ok(())
}

/// Parse a comma-separated list of positive integers for option `name`.
pub fn parse_list(name: &str, s: &str, lo: usize, hi: usize) -> Result<Vec<usize>> {
    let mut v = Vec::new();
    for t in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let x: usize = t
            .parse()
            .map_err(|_| anyhow::anyhow!("{name} = `{t}`: allowed integers {lo} ..= {hi}"))?;
        if x < lo || x > hi {
            bail!("{name} = {x}: allowed {lo} ..= {hi}");
        }
        v.push(x);
    }
    if v.is_empty() {
        bail!("{name} = `{s}`: give at least one value ({lo} ..= {hi})");
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lammps_cpu_time_sums_the_shear_runs_only() {
        let m = granshear_peers::deck::SHEAR_MARKER;
        let log = format!(
            "Loop time of 9.0 on 1 procs for 100 steps with 10 atoms\n\n50.0% CPU use with 1 MPI tasks x 1 OpenMP threads\n\
             print \"{m}\"\n{m}\nLoop time of 1e-06 on 2 procs for 0 steps with 10 atoms\n\n0.0% CPU use with 2 MPI tasks x 1 OpenMP threads\n\
             Loop time of 2.0 on 2 procs for 100 steps with 10 atoms\n\nPerformance: 1 tau/day, 50 timesteps/s\n25.0% CPU use with 2 MPI tasks x 1 OpenMP threads\n"
        );
        let c = lammps_cpu_seconds(&log).unwrap();
        assert!((c - 1.0).abs() < 1e-12, "{c}");
        assert_eq!(lammps_cpu_seconds("no marker"), None);
    }

    /// The lean deck differs from the full one in the measurement block only: every line before
    /// and after it (data file, pair style, integration, deform, timestep, thermo interval, runs)
    /// is the same, and its thermo samples Z, pressure and kinetic energy.
    #[test]
    fn lean_deck_changes_only_the_observation() {
        let mut scene = Scene::load(Path::new(BASE_SCENE)).unwrap();
        quick_preparation(&mut scene);
        set_steps(&mut scene, 2000);
        let full = granshear_peers::deck::input_script(
            &scene,
            Code::Lammps,
            granshear_peers::StartMode::Specimen,
        )
        .unwrap();
        assert!(full.contains("dump gs_cfd "), "{full}");
        let full = without_contact_dump(&full);
        assert!(!full.contains("gs_cfd") && full.contains("compute gs_cf "));
        let lean = lean_lammps_input(&full, scene.particles.count).unwrap();
        assert!(!lean.contains("gs_cf"), "{lean}");
        let fl: Vec<&str> = full.lines().collect();
        let ll: Vec<&str> = lean.lines().collect();
        let b = fl
            .iter()
            .position(|l| l.starts_with(MEASURE_BEGIN))
            .unwrap();
        let e = fl.iter().position(|l| *l == MEASURE_END).unwrap();
        let tail = fl.len() - e - 1;
        assert_eq!(fl[..b], ll[..b]);
        assert_eq!(fl[e + 1..], ll[ll.len() - tail..]);
        assert!(tail > 5 && fl[e + 1..].iter().any(|l| l.starts_with("run ")));
        let block = ll[b..ll.len() - tail].join("\n");
        assert!(
            block.contains("thermo_style custom step v_Z press ke"),
            "{block}"
        );
        assert!(block.contains(&format!(
            "variable Z equal c_gs_csum/{}",
            scene.particles.count
        )));
        assert!(
            !lean.contains("pair/local") && !lean.contains("c_gs_vir"),
            "{lean}"
        );
        assert!(lean_lammps_input("units lj\n", 10)
            .unwrap_err()
            .to_string()
            .contains(MEASURE_BEGIN));
    }

    #[test]
    fn lists_name_the_option_and_range() {
        assert_eq!(
            parse_list("--n", "500, 2000", 2, 10)
                .err()
                .unwrap()
                .to_string(),
            "--n = 500: allowed 2 ..= 10"
        );
        assert_eq!(parse_list("--n", "2,3", 2, 10).unwrap(), vec![2, 3]);
        assert!(parse_list("--threads", "x", 1, 256)
            .unwrap_err()
            .to_string()
            .contains("--threads = `x`"));
        assert!(parse_list("--threads", "", 1, 256).is_err());
    }

    #[test]
    fn set_steps_gives_exactly_that_many_steps_and_keeps_sampling() {
        let base = Scene::load(Path::new(BASE_SCENE)).unwrap();
        let every = base.derived().sample_every;
        for k in [10u64, 100, 1000, 2000, 12345] {
            let mut s = base.clone();
            set_steps(&mut s, k);
            assert_eq!(s.derived().shear_steps, k);
            s.validate("t").unwrap();
            if k >= 1000 {
                assert_eq!(s.derived().sample_every, every);
            }
        }
    }
}
