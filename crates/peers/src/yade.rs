//! **Yade** (Debian `yade` 2023.02a) as a peer: a generated Python script that shears the
//! granshear-prepared specimen in a periodic cell, run headless as `yade -j1 -n -x SCRIPT`, and
//! its output parsed into the series format.
//!
//! The script (`in.granshear.py`) is a block of parameters `P = {...}` written here followed by
//! the fixed body [`SCRIPT_BODY`] (`src/yade_script.py`). It reads the same data file as the
//! LAMMPS deck ([`crate::data::data_file`], prism box: the Lees-Edwards offset is the cell's xz
//! tilt), so positions, velocities, radii, masses and spins are the specimen's bits.
//!
//! Protocol: `O.periodic`, the cell sheared by `O.cell.velGrad[0,2] = rate` (flow x, gradient z,
//! as granshear's Lees-Edwards driver; the image above moves at +rate L along x),
//! `NewtonIntegrator(damping=0)` (Yade's default is Cundall's non-viscous damping 0.2), the cell
//! flipped (`flipCell`) whenever its tilt passes L/2. Conventions converted (all numbers in
//! [`crate::units`]):
//! * velocities: Yade streams about the cell origin, granshear about z = L/2; every velocity is
//!   boosted by rate L / 2 ([`crate::units::yade_frame_boost`]), and the kinetic stress and T*
//!   are taken about Yade's affine field rate z e_x, which is granshear's u(z) in that frame;
//! * a new `velGrad` acts from the next step, and Yade gives every particle the velocity
//!   `velGrad * x` at the step it acts (`homoDeform = 2`): the script spends one step of
//!   negligible length with `homoDeform = 0` to activate it, starting one step of tilt short, so
//!   sample k has the image offset, positions and velocities of granshear's step k;
//! * the law per scene ([`law_for`]): `FrictVisco` (linear spring-dashpot normal, tangential
//!   spring capped at mu |F_n|, no tangential dashpot) for scenes with
//!   `contact.tangential_damping = false`; a scene with a tangential dashpot is refused, since no
//!   correct Yade law here has one. `ViscEl` (with a tangential dashpot) is available to
//!   [`script`], [`generate`] and [`run`] only to show its periodic-cell bug (PEERS.md);
//! * `Ig2_Sphere_Sphere_ScGeom.avoidGranularRatcheting = False`: the tangential increment is
//!   taken from the plain relative velocity at the contact point (the default scales it by
//!   (R1 + R2) / distance). `CundallStrackVisco` asks for the scaled velocity for its normal
//!   dashpot whatever the setting: its dashpot is c_n (R1 + R2) / (R1 + R2 - overlap), larger by
//!   overlap / d (about 1e-3 in the dense scenes; e_n 0.6963 instead of 0.6972 at dt = t_c/50,
//!   [`crate::units::LeapfrogPair::ratchet_scaling`]);
//! * Z counts real interactions with `penetrationDepth > 0` (Yade's list also holds pairs whose
//!   bounding boxes merely overlap); the stress is the symmetric part of minus
//!   `utils.getStress()` (tension positive in Yade) plus m (v - u)(v - u) / V, compression
//!   positive; velocities at sample k are moved from k - 1/2 to k by half a kick (Yade's
//!   leapfrog keeps half-step velocities).
//!
//! The script writes `yade.csv` (one row per sample: step, Z, C, p, T, the six stresses, ekin,
//! largest overlap, and `slope`: the least-squares slope of v_x against z inside the cell over
//! the rate, 1 for an affine profile), which [`parse_output`] reads.

use crate::data::{data_file, num, BoxShape};
use crate::deck::{Deck, Start, StartMode, DATA_NAME};
use crate::log::{LogProblem, ParsedLog};
use crate::peer::{Capabilities, Peer};
use crate::units::{dimless, stages, yade_contact, yade_conventions, yade_frame_boost, YadeLaw};
use crate::{Code, PeerError};
use granshear_scene::{CoulombNormal, Driver, Scene, ShearStart, SlidingRule};
use granshear_series::{RunMeta, Sample, Specimen};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// The fixed part of every script.
pub const SCRIPT_BODY: &str = include_str!("yade_script.py");
/// Name of the script in a run directory.
pub const SCRIPT_NAME: &str = "in.granshear.py";
/// The series the script writes.
pub const OUTPUT_NAME: &str = "yade.csv";
/// Velocities and spins of every particle at the end (Yade's frame), written by the script.
pub const FINAL_NAME: &str = "final.csv";
/// Yade's standard output and error in a collision run ([`run_collision`]; shear runs write
/// them to `screen.txt` through the shared runner).
pub const LOG_NAME: &str = "log.yade";
/// Particle-steps per second assumed when the time limit of a Yade run is derived: Yade with
/// the script's Python sampling ran 4.7e4-1.4e5 on this project's loaded 2-core machine; a
/// fifth of the lower figure is the floor.
pub const CONSERVATIVE_PARTICLE_STEPS_PER_S: f64 = 1e4;

/// The Yade peer ([`Peer`]): its law per scene is [`law_for`].
#[derive(Debug, Clone, Copy)]
pub struct Yade;

impl Peer for Yade {
    fn name(&self) -> &'static str {
        "yade"
    }
    fn default_binary(&self) -> &'static str {
        "yade"
    }
    fn env_var(&self) -> &'static str {
        "GRANSHEAR_YADE"
    }
    fn install_hint(&self) -> &'static str {
        "apt-get install -y yade"
    }
    fn probe_version(&self, program: &Path) -> Option<String> {
        // `yade --version` prints "Yade version: 2023.02a" among other lines
        let mut cmd = Command::new(program);
        cmd.arg("--version");
        let (_, text) = crate::launch::capture_stdout(&mut cmd, Duration::from_secs(60)).ok()?;
        text.lines()
            .find_map(|l| l.trim().strip_prefix("Yade version:"))
            .map(|v| v.trim().to_string())
    }
    fn capabilities(&self) -> Capabilities {
        Capabilities {
            drivers: &[Driver::LeesEdwards],
            // no tangential dashpot: the two sliding rules coincide
            sliding: &[SlidingRule::SpringAndDashpot, SlidingRule::SpringOnly],
            coulomb_normal: &[CoulombNormal::Total],
            tangential_dashpot: false,
            mpi: false,
        }
    }
    fn check_scene(&self, scene: &Scene) -> Result<(), PeerError> {
        yade_conventions(scene, YadeLaw::FrictVisco)
    }
    fn input_script(&self, scene: &Scene, mode: StartMode) -> Result<String, PeerError> {
        refuse_gas(mode)?;
        script(scene, law_for(scene)?)
    }
    fn deck(&self, scene: &Scene, start: Start<'_>) -> Result<Deck, PeerError> {
        refuse_gas(start.mode())?;
        generate(scene, law_for(scene)?, start.specimen())
    }
    fn input_name(&self) -> &'static str {
        SCRIPT_NAME
    }
    fn log_name(&self) -> &'static str {
        OUTPUT_NAME
    }
    fn conservative_particle_steps_per_s(&self) -> f64 {
        CONSERVATIVE_PARTICLE_STEPS_PER_S
    }
    fn command(&self, program: &Path, _ranks: usize) -> Command {
        let mut c = Command::new(program);
        c.args(["-j1", "-n", "-x", SCRIPT_NAME]);
        c
    }
    fn parse_output(
        &self,
        path: &Path,
        text: &str,
        dt: f64,
        rate: f64,
        finished: bool,
    ) -> ParsedLog {
        parse_output(path, text, dt, rate, finished)
    }
    fn check_import(&self, scene: &Scene, path: &Path, text: &str) -> Result<(), PeerError> {
        check_import(scene, path, text)
    }
}

/// The script does not run the preparation: a start from the gas is refused.
fn refuse_gas(mode: StartMode) -> Result<(), PeerError> {
    match mode {
        StartMode::Specimen => Ok(()),
        StartMode::Gas => Err(PeerError::Convention {
            code: Code::Yade,
            field: "--from".into(),
            value: "gas".into(),
            allowed: "specimen only (--from specimen --specimen FILE: the script shears a granshear-prepared specimen and does not run the preparation)".into(),
        }),
    }
}

/// The Yade law for a scene, from what the laws can do: `FrictVisco` when the scene has no
/// tangential dashpot; otherwise the scene is refused, saying why
/// ([`crate::units::yade_conventions`]).
pub fn law_for(scene: &Scene) -> Result<YadeLaw, PeerError> {
    yade_conventions(scene, YadeLaw::FrictVisco)?;
    Ok(YadeLaw::FrictVisco)
}

/// The parameters of the script for `scene`, as (name, Python literal).
fn params(scene: &Scene, law: YadeLaw) -> Vec<(&'static str, String)> {
    let dl = dimless(scene);
    let der = scene.derived();
    let c = yade_contact(scene, stages(scene).shear);
    let start = match scene.shear.start {
        ShearStart::Rest => "rest",
        ShearStart::Affine => "affine",
    };
    vec![
        ("law", format!("\"{}\"", law.name())),
        ("scene_hash", format!("\"{}\"", scene.hash())),
        ("n", scene.particles.count.to_string()),
        ("data", format!("\"{DATA_NAME}\"")),
        ("out", format!("\"{OUTPUT_NAME}\"")),
        ("final", format!("\"{FINAL_NAME}\"")),
        ("dt", num(dl.dt)),
        ("rate", num(dl.rate)),
        ("steps", der.shear_steps.to_string()),
        ("every", der.sample_every.to_string()),
        ("start", format!("\"{start}\"")),
        ("boost", num(yade_frame_boost(dl.rate, dl.l))),
        ("skin", num(dl.skin * dl.d)),
        ("young", num(c.young)),
        ("poisson", num(c.poisson)),
        ("betan", num(c.betan)),
        ("viscel_kn", num(c.viscel_kn)),
        ("viscel_ks", num(c.viscel_ks)),
        ("viscel_cn", num(c.viscel_cn)),
        ("viscel_cs", num(c.viscel_cs)),
        ("friction_angle", num(c.friction_angle)),
    ]
}

fn render(head: String, params: &[(&str, String)]) -> String {
    let mut s = head;
    s.push_str("P = dict(\n");
    for (k, v) in params {
        s.push_str(&format!("    {k}={v},\n"));
    }
    s.push_str(")\n");
    s.push_str(SCRIPT_BODY);
    s
}

/// The script alone (depends on the scene and the law only).
pub fn script(scene: &Scene, law: YadeLaw) -> Result<String, PeerError> {
    yade_conventions(scene, law)?;
    let dl = dimless(scene);
    let c = yade_contact(scene, stages(scene).shear);
    let head = format!(
        "# granshear script for Yade (tested: 2023.02a, Debian): scene `{}` (scene hash {}), law {},\n\
         # start from the granshear-prepared specimen (tangential springs start at zero).\n\
         # Generated by granshear-peers (`granshear deck --code yade`); do not edit, regenerate.\n\
         # Units d = rho_p = k_n = 1; contact kn = {}, kt = {}, normal dashpot {} (e_n = {}), mu = {}; dt = {}.\n\
         # Run: yade -j1 -n -x {SCRIPT_NAME}\n",
        scene.name,
        scene.hash(),
        law.name(),
        num(dl.kn),
        num(dl.kt * dl.kn),
        num(dl.gamma_n_abs),
        num(scene.contact.en),
        num(c.friction_angle.tan()),
        num(dl.dt),
    );
    Ok(render(head, &params(scene, law)))
}

/// The script of a binary collision with the scene's contact law and time step: the same body
/// in a cell that is not sheared (rate 0, no boost), [`crate::collision::steps`] steps, a sample
/// every step.
pub fn collision_script(scene: &Scene, law: YadeLaw) -> Result<String, PeerError> {
    let mut p = params(scene, law);
    for (k, v) in p.iter_mut() {
        match *k {
            "rate" | "boost" => *v = num(0.0),
            "steps" => *v = crate::collision::steps(scene).to_string(),
            "every" => *v = "1".into(),
            "n" => *v = "2".into(),
            _ => {}
        }
    }
    Ok(render(
        format!(
            "# granshear two-sphere collision for Yade: scene `{}`, law {}\n",
            scene.name,
            law.name()
        ),
        &p,
    ))
}

/// Generate the script and data file for `scene` with `law`, starting from `specimen`.
pub fn generate(scene: &Scene, law: YadeLaw, specimen: &Specimen) -> Result<Deck, PeerError> {
    if specimen.len() != scene.particles.count {
        return Err(PeerError::Input(format!(
            "the specimen has {} particles but the scene `{}` asks for particles.count = {}",
            specimen.len(),
            scene.name,
            scene.particles.count
        )));
    }
    let script = script(scene, law)?;
    let data = data_file(
        scene,
        specimen,
        BoxShape::Prism,
        &format!(
            "granshear specimen state of scene {} (scene hash {}), dimensionless units d = rho_p = k_n = 1",
            scene.name,
            scene.hash()
        ),
    );
    Ok(Deck {
        code: Code::Yade,
        mode: StartMode::Specimen,
        input: script,
        data,
    })
}

/// What a Yade run's output holds beyond the series.
#[derive(Debug, Clone, PartialEq)]
pub struct YadeOutput {
    pub samples: Vec<Sample>,
    /// Per sample: the slope of the mean v_x(z) inside the cell over the imposed rate.
    pub slope: Vec<f64>,
}

/// The velocity-profile column of `yade.csv` (see the module docs): per sample, the slope of
/// v_x(z) inside the cell over the rate.
pub fn parse_slope(text: &str) -> Vec<f64> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("step"))
        .filter_map(|l| l.split(',').nth(13).and_then(|x| x.parse().ok()))
        .collect()
}

const COLUMNS: [&str; 14] = [
    "step", "Z", "C", "p", "T", "sxx", "syy", "szz", "sxy", "sxz", "syz", "ekin", "ovl", "slope",
];

/// Parse `yade.csv` into the series format: a `# GRANSHEAR_YADE_VERSION` line, the header, one
/// row per sample, and `# GRANSHEAR_YADE_DONE steps N wall S` when the shear finished. `dt` and
/// `rate` are dimensionless. While Yade runs (`finished` false) a half-written last line is
/// skipped; a finished file without the DONE line, or a bad row, is a [`LogProblem`] naming
/// the line.
pub fn parse_output(path: &Path, text: &str, dt: f64, rate: f64, finished: bool) -> ParsedLog {
    let text = if finished {
        text
    } else {
        &text[..text.rfind('\n').map(|k| k + 1).unwrap_or(0)]
    };
    let mut out = ParsedLog {
        version: None,
        samples: Vec::new(),
        loop_time_s: None,
        loop_steps: None,
        shear_started: false,
        problem: None,
    };
    let problem = |line: usize, message: String| LogProblem {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut done = false;
    let mut last = 0;
    for (i, l) in text.lines().enumerate() {
        let lineno = i + 1;
        last = lineno;
        if let Some(v) = l.strip_prefix("# GRANSHEAR_YADE_VERSION ") {
            out.version = Some(v.trim().to_string());
            continue;
        }
        if let Some(rest) = l.strip_prefix("# GRANSHEAR_YADE_DONE ") {
            let t: Vec<&str> = rest.split_whitespace().collect();
            out.loop_steps = t.get(1).and_then(|x| x.parse().ok());
            out.loop_time_s = t.get(3).and_then(|x| x.parse().ok());
            done = true;
            break;
        }
        if l.starts_with('#') {
            continue;
        }
        if !out.shear_started {
            if l.split(',').collect::<Vec<_>>() != COLUMNS {
                out.problem = Some(problem(
                    lineno,
                    format!("header `{l}`, expected `{}`", COLUMNS.join(",")),
                ));
                return out;
            }
            out.shear_started = true;
            continue;
        }
        let v: Vec<&str> = l.split(',').collect();
        let parsed: Option<Vec<f64>> = v.iter().map(|x| x.parse::<f64>().ok()).collect();
        let step = v[0].parse::<u64>().ok();
        let (Some(x), Some(step), true) = (parsed, step, v.len() == COLUMNS.len()) else {
            out.problem = Some(problem(
                lineno,
                format!("row `{l}`: expected {} numbers", COLUMNS.len()),
            ));
            return out;
        };
        let t = step as f64 * dt;
        out.samples.push(Sample {
            step,
            t,
            strain: rate * t,
            z: x[1],
            contacts: x[2],
            p: x[3],
            temp: x[4],
            sxx: x[5],
            syy: x[6],
            szz: x[7],
            sxy: x[8],
            sxz: x[9],
            syz: x[10],
            ekin: x[11],
            max_overlap: x[12],
            ..Sample::default()
        });
    }
    if finished && !done {
        out.problem = Some(problem(
            last,
            "the shear did not finish (no `# GRANSHEAR_YADE_DONE` line): see screen.txt for Yade's own output".into(),
        ));
    }
    out
}

/// What `granshear import --code yade` requires of a `yade.csv` before parsing it: the output
/// of a script from `granshear deck --code yade` (first line `# GRANSHEAR_YADE_VERSION`), whose
/// `# GRANSHEAR_YADE_RUN` line gives the scene hash of `scene` (so its scene and seed), the
/// FrictVisco law (the ViscEl law is wrong in a sheared periodic cell: crates/peers/PEERS.md),
/// and the scene's particle count, dimensionless time step and shear rate. Each refusal names
/// the file, the line and the setting; the columns, the run length and the end marker are the
/// parser's and the importer's checks.
pub fn check_import(scene: &Scene, path: &Path, text: &str) -> Result<(), PeerError> {
    let at =
        |line: usize, msg: String| PeerError::Input(format!("{}:{line}: {msg}", path.display()));
    if !text.starts_with("# GRANSHEAR_YADE_VERSION ") {
        return Err(at(
            1,
            "not a granshear Yade output: the `yade.csv` of a script from `granshear deck --code yade` starts with `# GRANSHEAR_YADE_VERSION`".into(),
        ));
    }
    let Some((line, run)) = text
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.strip_prefix("# GRANSHEAR_YADE_RUN ").map(|r| (i + 1, r)))
    else {
        return Err(at(
            1,
            "no `# GRANSHEAR_YADE_RUN` line (scene hash, law, N, dt, rate), which the scripts of `granshear deck --code yade` write: regenerate the script".into(),
        ));
    };
    let words: Vec<&str> = run.split_whitespace().collect();
    let get = |k: &str| {
        words
            .windows(2)
            .find(|w| w[0] == k)
            .map(|w| w[1])
            .unwrap_or("(missing)")
    };
    let hash = scene.hash();
    if get("scene_hash") != hash {
        return Err(at(
            line,
            format!(
                "scene hash {} in the file, but scene `{}` (seed {}) has scene hash {hash}: the run is of another scene or seed",
                get("scene_hash"),
                scene.name,
                scene.seed
            ),
        ));
    }
    if get("law") != YadeLaw::FrictVisco.name() {
        return Err(at(
            line,
            format!(
                "law {}: only {} runs import (Law2_ScGeom_ViscElPhys_Basic adds the periodic image's velocity with the wrong sign in a sheared cell: crates/peers/PEERS.md)",
                get("law"),
                YadeLaw::FrictVisco.name()
            ),
        ));
    }
    let dl = dimless(scene);
    let checks = [
        ("n", scene.particles.count as f64, "particles.count"),
        ("dt", dl.dt, "the dimensionless time step"),
        ("rate", dl.rate, "the dimensionless shear rate"),
    ];
    for (key, want, what) in checks {
        if get(key).parse::<f64>().ok() != Some(want) {
            return Err(at(
                line,
                format!(
                    "{key} {} in the file, scene `{}` has {what} {want:?}",
                    get(key),
                    scene.name
                ),
            ));
        }
    }
    Ok(())
}

/// A finished Yade run.
#[derive(Debug, Clone)]
pub struct YadeRun {
    pub meta: RunMeta,
    pub output: YadeOutput,
}

/// Run `scene` with `law` on Yade from `specimen` (springs are not transferable: they start at
/// zero) into `out` through the shared runner ([`crate::run::run_deck_ranks`]: own process
/// group, time limit `timeout` or the one derived at [`CONSERVATIVE_PARTICLE_STEPS_PER_S`],
/// partial series kept on failure): script, data
/// file, `yade.csv`, `screen.txt`, `series.csv`, `run.json`, and the profile slopes.
pub fn run(
    scene: &Scene,
    law: YadeLaw,
    specimen: &Specimen,
    start_note: &str,
    out: &Path,
    timeout: Option<Duration>,
) -> Result<YadeRun, PeerError> {
    let program = crate::run::find_program(Code::Yade)?;
    let deck = generate(scene, law, specimen)?;
    let mut note = format!("{start_note}; yade law {}", law.name());
    if law == YadeLaw::ViscEl {
        note.push_str(" (Law2_ScGeom_ViscElPhys_Basic: wrong image velocity in a sheared periodic cell, crates/peers/PEERS.md; not a faithful peer)");
    }
    let meta = crate::run::run_deck_ranks(
        &program,
        scene,
        Code::Yade,
        &deck,
        &note,
        out,
        false,
        None,
        timeout,
        1,
    )?;
    let dl = dimless(scene);
    let text = std::fs::read_to_string(out.join(OUTPUT_NAME)).map_err(|e| PeerError::Io {
        path: out.join(OUTPUT_NAME),
        message: e.to_string(),
    })?;
    let samples = parse_output(&out.join(OUTPUT_NAME), &text, dl.dt, dl.rate, true).samples;
    Ok(YadeRun {
        meta,
        output: YadeOutput {
            samples,
            slope: parse_slope(&text),
        },
    })
}

/// Read `final.csv`: per particle (in id order) vx, vy, vz, wx, wy, wz.
pub fn parse_final(text: &str) -> Result<Vec<[f64; 6]>, String> {
    let mut out = Vec::new();
    for (i, l) in text.lines().enumerate().skip(1) {
        let v: Vec<f64> = l
            .split(',')
            .skip(1)
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("line {}: {e}", i + 1))?;
        if v.len() != 6 {
            return Err(format!("line {}: {} values, expected 6", i + 1, v.len()));
        }
        out.push([v[0], v[1], v[2], v[3], v[4], v[5]]);
    }
    Ok(out)
}

/// Run the two-body `specimen` (scene units) through [`collision_script`] in `dir`: the
/// per-step series and the final velocities and spins.
pub fn run_collision(
    scene: &Scene,
    law: YadeLaw,
    specimen: &Specimen,
    dir: &Path,
) -> Result<(YadeOutput, Vec<[f64; 6]>), PeerError> {
    let program = crate::run::find_program(Code::Yade)?;
    let io = |path: &Path, e: std::io::Error| PeerError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let data = data_file(scene, specimen, BoxShape::Prism, "two spheres");
    granshear_series::atomic_write(&dir.join(DATA_NAME), data.as_bytes())?;
    granshear_series::atomic_write(
        &dir.join(SCRIPT_NAME),
        collision_script(scene, law)?.as_bytes(),
    )?;
    let log_path = dir.join(LOG_NAME);
    let log = std::fs::File::create(&log_path).map_err(|e| io(&log_path, e))?;
    let mut cmd = Command::new(&program);
    cmd.current_dir(dir)
        .args(["-j1", "-n", "-x", SCRIPT_NAME])
        .env("OMP_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(log.try_clone().map_err(|e| io(&log_path, e))?)
        .stderr(log);
    let limit = Duration::from_secs(120);
    let outcome =
        crate::launch::launch(&mut cmd, limit, &mut || {}).map_err(|e| io(&program, e))?;
    let text = std::fs::read_to_string(&log_path).unwrap_or_default();
    if !outcome.success() || !text.contains("GRANSHEAR_YADE_DONE") {
        return Err(PeerError::Input(format!(
            "yade collision run in {} failed ({}){}",
            dir.display(),
            outcome
                .stopped
                .map(|s| s.to_string())
                .unwrap_or_else(|| format!("exit {}", outcome.status)),
            crate::launch::tail(&log_path, 8)
                .map(|t| format!("\nlast lines of {}:\n{t}", log_path.display()))
                .unwrap_or_default()
        )));
    }
    let dl = dimless(scene);
    let read =
        |name: &str| std::fs::read_to_string(dir.join(name)).map_err(|e| io(&dir.join(name), e));
    let parsed = parse_output(
        &dir.join(OUTPUT_NAME),
        &read(OUTPUT_NAME)?,
        dl.dt,
        0.0,
        true,
    );
    if let Some(p) = parsed.problem {
        return Err(PeerError::Input(p.to_string()));
    }
    let series = YadeOutput {
        samples: parsed.samples,
        slope: Vec::new(),
    };
    let fin = parse_final(&read(FINAL_NAME)?)
        .map_err(|e| PeerError::Input(format!("{}: {e}", dir.join(FINAL_NAME).display())))?;
    Ok((series, fin))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROW0: &str = "0,4.0,500.0,1e-3,1e-5,1e-3,1e-3,1e-3,0.0,-1e-4,0.0,1e-5,0.004,0.01";
    const ROW1: &str = "10,4.1,512.0,2e-3,2e-5,2e-3,2e-3,2e-3,0.0,-2e-4,0.0,2e-5,0.005,0.9";

    fn file(rows: &[&str], done: bool) -> String {
        let mut t = format!("# GRANSHEAR_YADE_VERSION 2023.02a\n{}\n", COLUMNS.join(","));
        for r in rows {
            t.push_str(r);
            t.push('\n');
        }
        if done {
            t.push_str("# GRANSHEAR_YADE_DONE steps 10 wall 1.5\n");
        }
        t
    }

    #[test]
    fn output_parses_into_the_series_format() {
        let p = parse_output(
            Path::new("yade.csv"),
            &file(&[ROW0, ROW1], true),
            0.5,
            0.01,
            true,
        );
        assert!(p.problem.is_none(), "{:?}", p.problem);
        assert_eq!(p.version.as_deref(), Some("2023.02a"));
        assert_eq!((p.loop_steps, p.loop_time_s), (Some(10), Some(1.5)));
        let s = p.samples[1];
        assert_eq!(
            (s.step, s.t, s.z, s.contacts, s.p),
            (10, 5.0, 4.1, 512.0, 2e-3)
        );
        assert!((s.strain - 0.05).abs() < 1e-15);
        assert_eq!(
            (s.sxz, s.temp, s.ekin, s.max_overlap),
            (-2e-4, 2e-5, 2e-5, 0.005)
        );
        assert!(s.z_nr.is_nan() && s.eel.is_nan() && s.sliding.is_nan());
        assert_eq!(parse_slope(&file(&[ROW0, ROW1], true)), vec![0.01, 0.9]);
    }

    #[test]
    fn unfinished_and_bad_output_is_a_located_problem() {
        // still running: a half-written last line is skipped, no problem yet
        let mut t = file(&[ROW0], false);
        t.push_str("10,4.1,5");
        let p = parse_output(Path::new("yade.csv"), &t, 0.5, 0.01, false);
        assert!(p.problem.is_none() && p.samples.len() == 1);
        // ended without the DONE line: the rows so far and the reason
        let p = parse_output(
            Path::new("yade.csv"),
            &file(&[ROW0], false),
            0.5,
            0.01,
            true,
        );
        assert_eq!(p.samples.len(), 1);
        let e = p.problem.unwrap().to_string();
        assert!(
            e.contains("yade.csv:3") && e.contains("did not finish"),
            "{e}"
        );
        // a bad row and a foreign header name their line
        let p = parse_output(
            Path::new("y.csv"),
            &file(&[ROW0, "10,x"], true),
            0.5,
            0.01,
            true,
        );
        assert!(p
            .problem
            .unwrap()
            .to_string()
            .starts_with("y.csv:4: row `10,x`"));
        let p = parse_output(Path::new("y.csv"), "step,Z\n0,1\n", 0.5, 0.01, true);
        assert!(p
            .problem
            .unwrap()
            .to_string()
            .starts_with("y.csv:1: header"));
    }

    #[test]
    fn scenes_yade_cannot_run_are_refused_with_the_reason() {
        let text = |extra: &str| {
            format!(
                "name = \"y\"\n[particles]\ncount = 256\n[contact]\n{extra}\n[preparation]\nnu0 = 0.5\nmu0 = 0.3\nnu = 0.6\n[shear]\nrate = 1e-2\nstrain = 0.1\n"
            )
        };
        let ok = Scene::from_toml_str(&text("tangential_damping = false"), "y.toml").unwrap();
        assert_eq!(law_for(&ok).unwrap(), YadeLaw::FrictVisco);
        assert!(Yade.input_script(&ok, StartMode::Specimen).is_ok());
        let e = Yade
            .input_script(&ok, StartMode::Gas)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--from") && e.contains("specimen only"), "{e}");
        let damped = Scene::from_toml_str(&text(""), "y.toml").unwrap();
        let e = law_for(&damped).unwrap_err().to_string();
        assert!(
            e.contains("contact.tangential_damping") && e.contains("ViscElPhys_Basic"),
            "{e}"
        );
        // the ViscEl law (for the bug test) takes the dashpot
        assert!(script(&damped, YadeLaw::ViscEl).is_ok());
        let mut walls = ok.clone();
        walls.shear.driver = Driver::Walls;
        assert!(law_for(&walls)
            .unwrap_err()
            .to_string()
            .contains("shear.driver"));
    }
}
