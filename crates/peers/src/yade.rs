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
//!   [`generate`] only to show its periodic-cell bug (PEERS.md);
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
use crate::deck::DATA_NAME;
use crate::units::{dimless, stages, yade_contact, yade_frame_boost, YadeLaw};
use crate::PeerError;
use granshear_scene::{CoulombNormal, Driver, Scene, ShearStart};
use granshear_series::{RunMeta, Sample, Specimen, FORMAT_VERSION};
use std::path::{Path, PathBuf};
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
/// Yade's standard output and error.
pub const LOG_NAME: &str = "log.yade";
/// Environment variable naming the executable; else `yade` on PATH.
pub const ENV_VAR: &str = "GRANSHEAR_YADE";
pub const DEFAULT_BINARY: &str = "yade";
pub const INSTALL_HINT: &str = "apt-get install -y yade";
/// Particle-steps per second assumed when the time limit is derived: Yade with the script's
/// Python sampling runs about 2e5 on this project's loaded 2-core machine, a tenth of that is
/// the floor.
pub const CONSERVATIVE_PARTICLE_STEPS_PER_S: f64 = 2e4;

fn refuse(field: &str, value: String, allowed: &str) -> PeerError {
    PeerError::Input(format!(
        "yade cannot run this scene: field `{field}` = {value}; yade supports {allowed}"
    ))
}

/// The Yade law for a scene, from what the laws can do: `FrictVisco` when the scene has no
/// tangential dashpot; otherwise the scene is refused (with why).
pub fn law_for(scene: &Scene) -> Result<YadeLaw, PeerError> {
    check_conventions(scene, YadeLaw::FrictVisco)?;
    Ok(YadeLaw::FrictVisco)
}

/// Refuse what `law` cannot reproduce, naming the field and the value.
pub fn check_conventions(scene: &Scene, law: YadeLaw) -> Result<(), PeerError> {
    if scene.shear.driver != Driver::LeesEdwards {
        return Err(refuse(
            "shear.driver",
            "\"walls\"".into(),
            "\"lees-edwards\" (a periodic cell sheared by velGrad)",
        ));
    }
    if scene.particles.distribution != granshear_scene::Distribution::Mono {
        return Err(refuse(
            "particles.distribution",
            format!("{:?}", scene.particles.distribution),
            "\"mono\"",
        ));
    }
    if !scene.faults.is_none() {
        return Err(refuse(
            "faults",
            "an injected fault".into(),
            "no faults (peers run the correct physics only)",
        ));
    }
    if law == YadeLaw::FrictVisco {
        if scene.contact.tangential_damping {
            return Err(refuse(
                "contact.tangential_damping",
                "true".into(),
                "false only: Law2_ScGeom_FrictViscoPhys_CundallStrackVisco has no tangential dashpot, and Law2_ScGeom_ViscElPhys_Basic, which has one, adds the periodic image's velocity with the wrong sign in a sheared cell (crates/peers/PEERS.md); compare with the tangential dashpot off on both sides",
            ));
        }
        if scene.contact.coulomb_normal != CoulombNormal::Total {
            return Err(refuse(
                "contact.coulomb_normal",
                "\"elastic\"".into(),
                "\"total\" (CundallStrackVisco caps the spring with the spring-plus-dashpot normal force)",
            ));
        }
    }
    Ok(())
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
    check_conventions(scene, law)?;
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

/// A generated Yade run: script and data file.
#[derive(Debug, Clone, PartialEq)]
pub struct YadeDeck {
    pub law: YadeLaw,
    pub script: String,
    pub data: String,
}

impl YadeDeck {
    /// SHA-256 of the script and data file together (recorded in run.json notes).
    pub fn hash(&self) -> String {
        let mut b = self.script.as_bytes().to_vec();
        b.extend_from_slice(self.data.as_bytes());
        granshear_series::sha256_hex(&b)[..16].to_string()
    }

    /// Write `DIR/in.granshear.py` and `DIR/data.granshear` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), PeerError> {
        granshear_series::atomic_write(&dir.join(SCRIPT_NAME), self.script.as_bytes())?;
        granshear_series::atomic_write(&dir.join(DATA_NAME), self.data.as_bytes())?;
        Ok(())
    }
}

/// Generate the script and data file for `scene` with `law`, starting from `specimen`.
pub fn generate(scene: &Scene, law: YadeLaw, specimen: &Specimen) -> Result<YadeDeck, PeerError> {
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
    Ok(YadeDeck { law, script, data })
}

fn search_path(name: &Path) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|c| c.is_file())
}

/// The executable: `$GRANSHEAR_YADE` if set, else `yade` on PATH.
pub fn find_yade() -> Result<PathBuf, PeerError> {
    let missing = |binary: String| {
        PeerError::Input(format!(
            "yade is not installed: no `{binary}` found (looked at ${ENV_VAR} and on PATH); install it with `{INSTALL_HINT}` or set {ENV_VAR} to the executable"
        ))
    };
    if let Some(p) = std::env::var_os(ENV_VAR).filter(|v| !v.is_empty()) {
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
    search_path(Path::new(DEFAULT_BINARY)).ok_or_else(|| missing(DEFAULT_BINARY.into()))
}

/// The policy of the tests that run Yade, as [`crate::run::available_or_skip`]: under CI a
/// missing Yade panics with its install command; elsewhere the test skips with a message.
pub fn available_or_skip() -> bool {
    if find_yade().is_ok() {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!("CI is set but yade is missing: install it with `{INSTALL_HINT}`");
    }
    eprintln!("skipping: yade not installed ({INSTALL_HINT})");
    false
}

/// What a Yade run's output holds beyond the series.
#[derive(Debug, Clone, PartialEq)]
pub struct YadeOutput {
    pub samples: Vec<Sample>,
    /// Per sample: the slope of the mean v_x(z) inside the cell over the imposed rate.
    pub slope: Vec<f64>,
}

/// Parse `yade.csv` (header then rows; see the module docs). `dt` and `rate` are dimensionless.
pub fn parse_output(text: &str, dt: f64, rate: f64) -> Result<YadeOutput, String> {
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = match lines.next() {
        Some((_, h)) => h.split(',').collect(),
        None => return Err("empty (no header)".into()),
    };
    let want = [
        "step", "Z", "C", "p", "T", "sxx", "syy", "szz", "sxy", "sxz", "syz", "ekin", "ovl",
        "slope",
    ];
    if header != want {
        return Err(format!(
            "line 1: header {header:?}, expected {}",
            want.join(",")
        ));
    }
    let mut out = YadeOutput {
        samples: Vec::new(),
        slope: Vec::new(),
    };
    for (i, l) in lines {
        let v: Vec<&str> = l.split(',').collect();
        if v.len() != want.len() {
            // a row cut by a kill or crash ends the series
            if i + 1 == text.lines().count() && !text.ends_with('\n') {
                break;
            }
            return Err(format!(
                "line {}: {} fields, expected {}",
                i + 1,
                v.len(),
                want.len()
            ));
        }
        let step: u64 = v[0]
            .parse()
            .map_err(|_| format!("line {}: step `{}` is not an integer", i + 1, v[0]))?;
        let mut x = [0.0f64; 13];
        for (k, f) in v[1..].iter().enumerate() {
            x[k] = f
                .parse()
                .map_err(|_| format!("line {}: `{f}` is not a number", i + 1))?;
        }
        let t = step as f64 * dt;
        out.samples.push(Sample {
            step,
            t,
            strain: rate * t,
            z: x[0],
            contacts: x[1],
            p: x[2],
            temp: x[3],
            sxx: x[4],
            syy: x[5],
            szz: x[6],
            sxy: x[7],
            sxz: x[8],
            syz: x[9],
            ekin: x[10],
            max_overlap: x[11],
            ..Sample::default()
        });
        out.slope.push(x[12]);
    }
    Ok(out)
}

/// Version printed by the script (`GRANSHEAR_YADE_VERSION 2023.02a`).
pub fn version_in(log: &str) -> Option<String> {
    log.lines()
        .find_map(|l| l.strip_prefix("GRANSHEAR_YADE_VERSION "))
        .map(|v| v.trim().to_string())
}

/// Default wall-time limit of a run: 60 s plus the shear's particle-steps at
/// [`CONSERVATIVE_PARTICLE_STEPS_PER_S`].
pub fn time_limit(scene: &Scene) -> Duration {
    let work = scene.derived().shear_steps as f64 * scene.particles.count as f64;
    Duration::from_secs_f64((60.0 + work / CONSERVATIVE_PARTICLE_STEPS_PER_S).min(1e9))
}

/// A finished Yade run.
#[derive(Debug, Clone)]
pub struct YadeRun {
    pub meta: RunMeta,
    pub output: YadeOutput,
}

/// Run `scene` with `law` on Yade from `specimen` (springs are not transferable: they start at
/// zero) into `out`: script, data file, `log.yade`, `yade.csv`, `series.csv`, `run.json`. Yade
/// runs through [`crate::launch::launch`] (own process group, time limit `timeout` or
/// [`time_limit`]); a failure keeps the partial series with `complete = false` and says why,
/// with the last lines of the log.
pub fn run(
    scene: &Scene,
    law: YadeLaw,
    specimen: &Specimen,
    start_note: &str,
    out: &Path,
    timeout: Option<Duration>,
) -> Result<YadeRun, PeerError> {
    let program = find_yade()?;
    let deck = generate(scene, law, specimen)?;
    let io = |path: &Path, e: std::io::Error| PeerError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    deck.write(out)?;
    let log_path = out.join(LOG_NAME);
    let out_path = out.join(OUTPUT_NAME);
    let _ = std::fs::remove_file(&out_path);
    let log = std::fs::File::create(&log_path).map_err(|e| io(&log_path, e))?;
    let mut cmd = Command::new(&program);
    cmd.current_dir(out)
        .args(["-j1", "-n", "-x", SCRIPT_NAME])
        .env("OMP_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(log.try_clone().map_err(|e| io(&log_path, e))?)
        .stderr(log);
    let limit = timeout.unwrap_or_else(|| time_limit(scene));
    let outcome =
        crate::launch::launch(&mut cmd, limit, &mut || {}).map_err(|e| io(&program, e))?;
    let text = std::fs::read_to_string(&log_path).unwrap_or_default();
    let dl = dimless(scene);
    let der = scene.derived();
    let csv = std::fs::read_to_string(&out_path).unwrap_or_default();
    let (output, mut problem) = match parse_output(&csv, dl.dt, dl.rate) {
        Ok(o) => (o, None),
        Err(e) if csv.is_empty() => (
            YadeOutput {
                samples: Vec::new(),
                slope: Vec::new(),
            },
            Some(format!("{}: {e}", out_path.display())),
        ),
        Err(e) => return Err(PeerError::Input(format!("{}: {e}", out_path.display()))),
    };
    let done = text.lines().any(|l| l.starts_with("GRANSHEAR_YADE_DONE"));
    if !outcome.success() || !done {
        let why = match outcome.stopped {
            Some(s) => format!("{} {s}", program.display()),
            None if !outcome.status.success() => {
                format!("{} exited with {}", program.display(), outcome.status)
            }
            None => format!("{} ended without finishing the shear", program.display()),
        };
        let err = text
            .lines()
            .enumerate()
            .find(|(_, l)| l.contains("Error") || l.contains("GRANSHEAR_YADE_ERROR"))
            .map(|(i, l)| format!("; {}:{}: {}", log_path.display(), i + 1, l.trim()))
            .unwrap_or_default();
        problem = Some(format!("{why}{err}"));
    }
    let last = output.samples.last().map(|s| s.step).unwrap_or(0);
    if problem.is_none() && last != der.shear_steps {
        problem = Some(format!(
            "{}: the series ends at step {last}, the shear has {} steps",
            out_path.display(),
            der.shear_steps
        ));
    }
    let wall = outcome.wall.as_secs_f64();
    let mut notes = vec![
        format!(
            "script sha256 {} ({SCRIPT_NAME} + {DATA_NAME})",
            deck.hash()
        ),
        format!("yade law {}", law.name()),
        start_note.to_string(),
        "not measured by this peer (empty columns): Z_nr, eel, sliding".into(),
        format!("velocity-profile slope over the rate per sample: {OUTPUT_NAME}, column slope"),
    ];
    if law == YadeLaw::ViscEl {
        notes.push("Law2_ScGeom_ViscElPhys_Basic: wrong image velocity in a sheared periodic cell (crates/peers/PEERS.md); not a faithful peer".into());
    }
    if let Some(p) = &problem {
        notes.push(format!("incomplete: {p}"));
    }
    let steps = last;
    let sps = if wall > 0.0 { steps as f64 / wall } else { 0.0 };
    let meta = RunMeta {
        format_version: FORMAT_VERSION,
        code: "yade".into(),
        code_version: version_in(&text).unwrap_or_else(|| "unknown".into()),
        git_commit: granshear_series::build::build().git_commit,
        scene_name: scene.name.clone(),
        scene_hash: scene.hash(),
        scene: serde_json::to_value(scene).unwrap_or(serde_json::Value::Null),
        driver: "lees-edwards".into(),
        seed: scene.seed,
        dt: dl.dt,
        threads: 1,
        particles: scene.particles.count,
        steps,
        wall_time_s: wall,
        shear_wall_time_s: wall,
        steps_per_s: sps,
        particle_steps_per_s: sps * scene.particles.count as f64,
        complete: problem.is_none(),
        notes,
        build: Some(granshear_series::build::build()),
    };
    granshear_series::write_series(&out.join("series.csv"), &output.samples)?;
    granshear_series::write_meta(&out.join("run.json"), &meta)?;
    if let Some(p) = problem {
        let tail = crate::launch::tail(&log_path, 8)
            .map(|t| format!("\nlast lines of {}:\n{t}", log_path.display()))
            .unwrap_or_default();
        return Err(PeerError::Input(format!(
            "yade run failed: {p} (partial series with {} rows written to {}, marked complete = false){tail}",
            output.samples.len(),
            out.display()
        )));
    }
    Ok(YadeRun { meta, output })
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
    let program = find_yade()?;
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
    let series = parse_output(&read(OUTPUT_NAME)?, dl.dt, 0.0)
        .map_err(|e| PeerError::Input(format!("{}: {e}", dir.join(OUTPUT_NAME).display())))?;
    let fin = parse_final(&read(FINAL_NAME)?)
        .map_err(|e| PeerError::Input(format!("{}: {e}", dir.join(FINAL_NAME).display())))?;
    Ok((series, fin))
}
