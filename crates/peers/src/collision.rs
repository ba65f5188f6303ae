//! The **two-sphere head-on collision** check of the conversions: a deck with the scene's contact
//! law and time step and two spheres approaching head-on, run on a peer, its per-step thermo read
//! back, and the restitution and contact duration measured. With d = rho_p = k_n = 1 and e = 0.7
//! the analytic values are e = 0.7 and t_c = 1.6178; any error in the unit or damping conversion
//! shows up at once (a per-mass damping given as absolute, or the wrong effective mass, moves e by
//! tens of percent).
//!
//! Contact start and end are located by linear interpolation of the centre distance across r = d
//! between steps, so the duration is resolved far below one time step.

use crate::data::{data_file, num, BoxShape};
use crate::deck::{DATA_NAME, INPUT_NAME};
use crate::run::find_program;
use crate::units::dimless;
use crate::{Code, PeerError};
use granshear_scene::Scene;
use granshear_series::Specimen;
use std::path::Path;
use std::process::Stdio;

/// Box edge, initial gap and approach speed of the collision (dimensionless).
pub const BOX: f64 = 10.0;
pub const GAP: f64 = 0.1;
pub const SPEED: f64 = 0.01;

/// What a collision gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Normal restitution -(v2 - v1)_after / (v2 - v1)_before.
    pub e: f64,
    /// Contact duration (t*), interpolated.
    pub tc: f64,
    /// Steps with a contact counted by `compute contact/atom`.
    pub contact_steps: usize,
}

/// Steps to run: approach, contact and a margin.
pub fn steps(scene: &Scene) -> u64 {
    let dl = dimless(scene);
    ((GAP / (2.0 * SPEED) + 3.0 * dl.tc) / dl.dt).ceil() as u64
}

/// The collision input script for `code` (mu and damping from the scene).
pub fn script(scene: &Scene, code: Code) -> Result<String, PeerError> {
    if crate::deck::Dialect::of(code).is_none() {
        return Err(PeerError::Input(format!(
            "the collision deck is written for the LAMMPS family; {code} is not of it"
        )));
    }
    let dl = dimless(scene);
    let full = crate::deck::input_script(scene, code, crate::deck::StartMode::Specimen)?;
    // Reuse the head of the shear deck (units, pair style, contact law) up to the measurements.
    let head = full
        .split("# ---- measurements")
        .next()
        .unwrap_or_default()
        .replace("boundary p p f", "boundary p p p");
    let mut s = head;
    s.push_str("# ---- two-sphere head-on collision (crates/peers/src/collision.rs)\n");
    s.push_str("fix gs_nve all nve/sphere\n");
    s.push_str("compute gs_c all contact/atom\n");
    s.push_str("compute gs_cs all reduce sum c_gs_c\n");
    s.push_str("variable x1 equal x[1]\nvariable x2 equal x[2]\nvariable v1 equal vx[1]\nvariable v2 equal vx[2]\n");
    s.push_str("thermo_style custom step v_x1 v_x2 v_v1 v_v2 c_gs_cs\n");
    s.push_str("thermo_modify norm no format float %.17g\nthermo 1\n");
    s.push_str(&format!("print \"{}\"\n", crate::deck::SHEAR_MARKER));
    s.push_str(&format!("run {}\n", steps(scene)));
    let _ = num(dl.dt);
    Ok(s)
}

/// Read the per-step rows (step, x1, x2, v1, v2, contacts) of a collision log.
pub fn rows(text: &str) -> Vec<[f64; 6]> {
    let mut out = Vec::new();
    let mut on = false;
    for l in text.lines() {
        let t = l.trim();
        if t.starts_with("Step") {
            on = true;
            continue;
        }
        if t.starts_with("Loop time") {
            on = false;
        }
        if !on {
            continue;
        }
        let v: Vec<f64> = t
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        if v.len() == 6 {
            out.push([v[0], v[1], v[2], v[3], v[4], v[5]]);
        }
    }
    out
}

/// Restitution and duration from the rows; `dt` and `d` dimensionless.
pub fn analyse(rows: &[[f64; 6]], dt: f64, d: f64) -> Option<Collision> {
    let first = rows.first()?;
    let last = rows.last()?;
    let mut cross = Vec::new();
    for w in rows.windows(2) {
        let (ra, rb) = (w[0][2] - w[0][1], w[1][2] - w[1][1]);
        if (ra - d) * (rb - d) < 0.0 {
            cross.push(w[0][0] + (d - ra) / (rb - ra) * (w[1][0] - w[0][0]));
        }
    }
    if cross.len() != 2 {
        return None;
    }
    let before = first[4] - first[3];
    let after = last[4] - last[3];
    Some(Collision {
        e: -after / before,
        tc: (cross[1] - cross[0]) * dt,
        contact_steps: rows.iter().filter(|r| r[5] > 0.0).count(),
    })
}

/// Run the collision on `code` in `dir` and measure it.
pub fn run(scene: &Scene, code: Code, dir: &Path) -> Result<Collision, PeerError> {
    let program = find_program(code)?;
    let sp = specimen(scene);
    let io = |path: &Path, e: std::io::Error| PeerError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let data = data_file(scene, &sp, BoxShape::Orthogonal, "two spheres head-on");
    granshear_series::atomic_write(&dir.join(DATA_NAME), data.as_bytes())?;
    granshear_series::atomic_write(&dir.join(INPUT_NAME), script(scene, code)?.as_bytes())?;
    let mut cmd = code.command(&program, 1);
    cmd.current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    // a few thousand steps of two particles: seconds, bounded like any peer run
    let limit = std::time::Duration::from_secs_f64(
        crate::run::STARTUP_S
            + 2.0 * steps(scene) as f64 / crate::run::CONSERVATIVE_PARTICLE_STEPS_PER_S,
    );
    let outcome =
        crate::launch::launch(&mut cmd, limit, &mut || {}).map_err(|e| io(&program, e))?;
    let status = outcome.status;
    let log = dir.join(code.log_name());
    let text = match std::fs::read_to_string(&log) {
        Ok(t) => t,
        Err(e) if outcome.success() => return Err(io(&log, e)),
        Err(_) => String::new(),
    };
    if !outcome.success() {
        let err = text
            .lines()
            .enumerate()
            .find(|(_, l)| l.starts_with("ERROR"))
            .map(|(i, l)| format!("{}:{}: {l}", log.display(), i + 1))
            .unwrap_or_else(|| match outcome.stopped {
                Some(why) => format!("{} {why}", program.display()),
                None => format!("{} exited with {status}", program.display()),
            });
        return Err(PeerError::Run {
            code,
            problem: err,
            rows: 0,
            dir: dir.to_path_buf(),
            tail: crate::launch::tail(&log, 8)
                .map(|t| format!("\nlast lines of {}:\n{t}", log.display()))
                .unwrap_or_default(),
        });
    }
    let dl = dimless(scene);
    analyse(&rows(&text), dl.dt, dl.d).ok_or_else(|| PeerError::Run {
        code,
        problem: format!(
            "{}: the two spheres did not make exactly one contact",
            log.display()
        ),
        rows: 0,
        dir: dir.to_path_buf(),
        tail: String::new(),
    })
}

/// The two spheres of the collision, as a specimen (what [`run`] writes to the data file).
pub fn specimen(scene: &Scene) -> Specimen {
    crate::specimens::two_spheres(
        scene,
        BOX * scene.particles.diameter,
        GAP * scene.particles.diameter,
        SPEED * scene.scales().velocity,
    )
}

/// The same collision run in process by a code that starts from [`specimen`] (the granshear
/// engine, in `granshear_bench::precision` and the peers' real-run tests), measured the same way:
/// `state(k)` advances the code to step k (k = 0: the start, then 1, 2, ... [`steps`]) and
/// returns the x positions and x velocities of the two spheres, in scene units.
pub fn measure_in_process(
    scene: &Scene,
    mut state: impl FnMut(u64) -> Result<([f64; 2], [f64; 2]), PeerError>,
) -> Result<Collision, PeerError> {
    let sc = scene.scales();
    let d = scene.particles.diameter;
    let mut rows = Vec::new();
    for k in 0..=steps(scene) {
        let (x, v) = state(k)?;
        let r = (x[1] - x[0]) / sc.length;
        let touching = if r < d / sc.length { 2.0 } else { 0.0 };
        rows.push([
            k as f64,
            x[0] / sc.length,
            x[0] / sc.length + r,
            v[0] / sc.velocity,
            v[1] / sc.velocity,
            touching,
        ]);
    }
    let dl = dimless(scene);
    analyse(&rows, dl.dt, dl.d).ok_or_else(|| {
        PeerError::Input(
            "in-process collision: the spheres did not make exactly one contact".into(),
        )
    })
}
