//! **Log parsing**: read what LAMMPS or LIGGGHTS printed (`log.lammps`, `log.liggghts`) into the
//! series format. Only the thermo block of the shear run is read: the one after the line
//! [`crate::deck::SHEAR_MARKER`] that the deck prints. Column names are matched with or without the
//! `v_`/`c_` prefix (LAMMPS prints `v_Z`, LIGGGHTS 3.8.0 prints `Z`).
//!
//! A log that stops before the run's `Loop time` line (crash, kill, truncated file) still yields
//! the rows read so far, with a [`LogProblem`] naming the file and line; an `ERROR` line is
//! reported with its text.

use granshear_series::Sample;
use std::path::{Path, PathBuf};

use crate::deck::{END_MARKER, SHEAR_MARKER};
use crate::units::dimless;
use crate::PeerError;
use granshear_scene::{Driver, Scene};

/// What was read from a log.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedLog {
    /// Program banner version (first line), e.g. "29 Sep 2021 - Update 2" or "LIGGGHTS-PUBLIC 3.8.0".
    pub version: Option<String>,
    /// Samples of the shear run, in the series format (t and strain from the step counter).
    pub samples: Vec<Sample>,
    /// `Loop time` of the shear run in seconds, and its step count, if the run finished.
    pub loop_time_s: Option<f64>,
    pub loop_steps: Option<u64>,
    /// Whether the shear marker was seen.
    pub shear_started: bool,
    /// Why the series is incomplete, if it is.
    pub problem: Option<LogProblem>,
}

/// A crash or truncation, located in the log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogProblem {
    pub path: PathBuf,
    pub line: usize,
    pub message: String,
}

impl std::fmt::Display for LogProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: {}", self.path.display(), self.line, self.message)
    }
}

/// Banner version of a LAMMPS or LIGGGHTS log's first line.
pub fn banner_version(first_line: &str) -> Option<String> {
    let l = first_line.trim();
    if let Some(rest) = l.strip_prefix("LIGGGHTS (Version ") {
        return rest.split(',').next().map(|s| s.trim().to_string());
    }
    if let Some(rest) = l.strip_prefix("LAMMPS (") {
        return rest.strip_suffix(')').map(|s| s.trim().to_string());
    }
    None
}

fn strip_prefix(name: &str) -> &str {
    name.strip_prefix("v_")
        .or_else(|| name.strip_prefix("c_"))
        .unwrap_or(name)
}

/// Parse log text. `dt` and `rate` are dimensionless (t = step dt, strain = rate t); `final_run`
/// tells whether the program has exited (otherwise a missing `Loop time` is not a problem yet).
pub fn parse_log(path: &Path, text: &str, dt: f64, rate: f64, finished: bool) -> ParsedLog {
    // While the program runs, its last line may be half written: read complete lines only.
    let text = if finished {
        text
    } else {
        &text[..text.rfind('\n').map(|k| k + 1).unwrap_or(0)]
    };
    let mut out = ParsedLog {
        version: text.lines().next().and_then(banner_version),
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
    let mut header: Option<Vec<String>> = None;
    let mut last_line = 0;
    let mut ended = false;
    let mut in_block = false;
    for (i, raw) in text.lines().enumerate() {
        let lineno = i + 1;
        last_line = lineno;
        let l = raw.trim();
        if l.starts_with("ERROR") {
            out.problem = Some(problem(lineno, format!("the program stopped: {l}")));
            return out;
        }
        if !out.shear_started {
            if l == SHEAR_MARKER {
                out.shear_started = true;
            }
            continue;
        }
        if l == END_MARKER {
            ended = true;
            break;
        }
        if !in_block {
            let toks: Vec<&str> = l.split_whitespace().collect();
            if toks.first() == Some(&"Step") {
                header = Some(toks.iter().map(|t| strip_prefix(t).to_string()).collect());
                in_block = true;
            }
            continue;
        }
        if l.starts_with("Loop time of") {
            // "Loop time of 1.234 on 1 procs for 500 steps with 2000 atoms"; the shear may be
            // split into several runs (a zero-step run for the step-0 sample): sum them.
            let toks: Vec<&str> = l.split_whitespace().collect();
            let t: Option<f64> = toks.get(3).and_then(|t| t.parse().ok());
            let n: Option<u64> = toks
                .iter()
                .position(|t| *t == "for")
                .and_then(|k| toks.get(k + 1))
                .and_then(|t| t.parse().ok());
            if let (Some(t), Some(n)) = (t, n) {
                out.loop_time_s = Some(out.loop_time_s.unwrap_or(0.0) + t);
                out.loop_steps = Some(out.loop_steps.unwrap_or(0) + n);
            }
            in_block = false;
            continue;
        }
        let Some(h) = header.as_ref() else { continue };
        let toks: Vec<&str> = l.split_whitespace().collect();
        if toks.is_empty() || toks[0].parse::<u64>().is_err() {
            // WARNING lines and the like inside a thermo block
            continue;
        }
        if toks.len() != h.len() {
            out.problem = Some(problem(
                lineno,
                format!(
                    "truncated thermo row: {} fields, the header has {}",
                    toks.len(),
                    h.len()
                ),
            ));
            return out;
        }
        let mut vals = Vec::with_capacity(toks.len());
        for (t, name) in toks.iter().zip(h) {
            match t.parse::<f64>() {
                Ok(v) => vals.push(v),
                Err(_) => {
                    out.problem = Some(problem(
                        lineno,
                        format!("thermo column `{name}`: `{t}` is not a number"),
                    ));
                    return out;
                }
            }
        }
        let get = |name: &str| -> f64 {
            h.iter()
                .position(|c| c == name)
                .map(|k| vals[k])
                .unwrap_or(f64::NAN)
        };
        let step = toks[0].parse::<u64>().unwrap_or(0);
        if out.samples.last().is_some_and(|s| s.step >= step) {
            // a later run's first row repeats the step the previous run ended on
            continue;
        }
        let t = step as f64 * dt;
        out.samples.push(Sample {
            step,
            t,
            strain: rate * t,
            z: get("Z"),
            z_nr: f64::NAN,
            p: get("p"),
            temp: get("T"),
            sxx: get("sxx"),
            syy: get("syy"),
            szz: get("szz"),
            sxy: get("sxy"),
            sxz: get("sxz"),
            syz: get("syz"),
            ekin: get("ekin"),
            eel: f64::NAN,
            sliding: f64::NAN,
            max_overlap: get("ovl"),
            contacts: get("C"),
            erot_frac: erot_fraction(get("erot"), get("etr")),
            // from the contact dump ([`crate::contacts`])
            ft_fn: f64::NAN,
        });
    }
    if finished && !ended {
        let why = if !out.shear_started {
            "the log ends before the shear run started (crashed or truncated during preparation)"
        } else {
            "the shear run did not reach its end (no `GRANSHEAR_SHEAR_END` line): the program crashed or the log is truncated"
        };
        out.problem = Some(problem(last_line, why.to_string()));
    }
    out
}

/// The series' `erot_frac` from the decks' `v_erot` (rotational energy) and `v_etr`
/// (translational energy about the streaming profile) of the measured particles: erot / (etr +
/// erot), NaN when either is missing or there is no kinetic energy.
pub fn erot_fraction(erot: f64, etr: f64) -> f64 {
    let total = erot + etr;
    if total > 0.0 {
        erot / total
    } else {
        f64::NAN
    }
}

/// Thermo columns of the shear run an imported log must have (names without `v_`), as the
/// generated decks print them: Z, contacts, pressure, T*, the six stress components, kinetic
/// energy and largest overlap ([`crate::deck`] defines each).
pub const SHEAR_COLUMNS: [&str; 12] = [
    "Z", "C", "p", "T", "sxx", "syy", "szz", "sxy", "sxz", "syz", "ekin", "ovl",
];

/// What a LAMMPS-family log says about the deck that ran it, from its echo of the input script
/// (LAMMPS and LIGGGHTS echo every input line, comments included, into the log) and its run
/// summaries. Each setting comes with its 1-based line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EchoedDeck {
    /// First line (the program banner).
    pub banner: String,
    /// `units STYLE`.
    pub units: Option<(usize, String)>,
    /// Last `timestep DT` before the shear marker.
    pub timestep: Option<(usize, f64)>,
    /// Scene name and hash from a generated deck's header comment.
    pub scene: Option<(usize, String, String)>,
    /// `fix ... deform ... xz erate RATE` (the Lees-Edwards shear rate).
    pub erate: Option<(usize, f64)>,
    /// Line of the shear marker ([`SHEAR_MARKER`]).
    pub shear_marker: Option<usize>,
    /// The first thermo header after the shear marker, names without `v_`/`c_`.
    pub shear_header: Option<(usize, Vec<String>)>,
    /// Atoms of the last run summary (`Loop time ... with N atoms`) after the shear marker.
    pub shear_atoms: Option<usize>,
}

/// Read the [`EchoedDeck`] of a LAMMPS-family log.
pub fn echoed_deck(text: &str) -> EchoedDeck {
    let mut e = EchoedDeck {
        banner: text.lines().next().unwrap_or_default().trim().to_string(),
        ..Default::default()
    };
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let l = raw.trim();
        let toks: Vec<&str> = l.split_whitespace().collect();
        if l == SHEAR_MARKER && e.shear_marker.is_none() {
            e.shear_marker = Some(n);
            continue;
        }
        match toks.as_slice() {
            ["units", style, ..] => e.units = Some((n, style.to_string())),
            ["timestep", dt, ..] if e.shear_marker.is_none() => {
                if let Ok(v) = dt.parse() {
                    e.timestep = Some((n, v));
                }
            }
            ["fix", _, _, "deform", ..] => {
                if let Some(k) = toks.iter().position(|t| *t == "erate") {
                    if toks.get(k - 1) == Some(&"xz") {
                        if let Some(v) = toks.get(k + 1).and_then(|t| t.parse().ok()) {
                            e.erate = Some((n, v));
                        }
                    }
                }
            }
            ["Step", ..] if e.shear_marker.is_some() && e.shear_header.is_none() => {
                e.shear_header = Some((
                    n,
                    toks.iter().map(|t| strip_prefix(t).to_string()).collect(),
                ));
            }
            ["Loop", "time", ..] if e.shear_marker.is_some() => {
                if let Some(k) = toks.iter().position(|t| *t == "with") {
                    if let Some(v) = toks.get(k + 1).and_then(|t| t.parse().ok()) {
                        e.shear_atoms = Some(v);
                    }
                }
            }
            _ => {}
        }
        if e.scene.is_none() && l.starts_with("# granshear deck for") {
            let name = l.split('`').nth(1);
            let hash = l
                .split("(scene hash ")
                .nth(1)
                .and_then(|r| r.split(')').next());
            if let (Some(name), Some(hash)) = (name, hash) {
                e.scene = Some((n, name.to_string(), hash.to_string()));
            }
        }
    }
    e
}

/// The conventions an imported LAMMPS-family log (`granshear import`) must follow to be read as
/// a run of `scene`, checked against what the log echoes of its deck ([`EchoedDeck`]); each
/// refusal names the file, the line and the setting:
/// * written by the peer called `code` (its banner on line 1 starts with `banner`);
/// * `units lj` with d = rho_p = k_n = 1, so every printed number is already in the series'
///   scaling (the decks' units, see the module notes);
/// * the shear run between the lines `GRANSHEAR_SHEAR_BEGIN` and `GRANSHEAR_SHEAR_END`, its
///   step counter reset to 0 at its start (t = step dt, strain = rate t);
/// * if the log carries a generated deck's header, the scene hash of `scene`;
/// * the scene's time step and (Lees-Edwards) shear rate, its particle count;
/// * the thermo columns [`SHEAR_COLUMNS`] with the decks' definitions; in particular `v_T` is
///   T* = <|v - u(z)|^2> / 3 over the particles (per unit mass, no k_B, no degrees of freedom
///   removed), about the streaming profile u(z) = rate (z - L/2) e_x centred on the box
///   middle (walls driver: the particles of the central region, its mean over them), not LAMMPS's
///   `compute temp` (2 KE / (3 N - 3), about zero) nor `temp/deform` (about rate z e_x).
pub fn check_lammps_family_import(
    scene: &Scene,
    code: &str,
    banner: &str,
    path: &Path,
    e: &EchoedDeck,
) -> Result<(), PeerError> {
    let at =
        |line: usize, msg: String| PeerError::Input(format!("{}:{line}: {msg}", path.display()));
    if !e.banner.starts_with(banner) {
        return Err(at(
            1,
            format!(
                "--code {code}: this is not a {code} log (line 1 is `{}`; a {code} log starts with `{banner}`)",
                e.banner
            ),
        ));
    }
    let dl = dimless(scene);
    match &e.units {
        Some((_, u)) if u == "lj" => {}
        Some((n, u)) => {
            return Err(at(
                *n,
                format!("units = {u}: an imported log must use `units lj` with d = rho_p = k_n = 1, as the generated decks do"),
            ))
        }
        None => return Err(at(1, "no `units` command echoed: an imported log must use `units lj` (the echo of the input must be on, the default)".into())),
    }
    let Some(marker) = e.shear_marker else {
        return Err(at(
            1,
            format!("no line `{SHEAR_MARKER}`: the deck must `print \"{SHEAR_MARKER}\"` just before the shear run (and `print \"{END_MARKER}\"` after it), as generated decks do"),
        ));
    };
    if let Some((n, name, hash)) = &e.scene {
        if *hash != scene.hash() {
            return Err(at(
                *n,
                format!(
                    "scene hash {hash} (scene `{name}`): the log is a run of another scene or seed than --scene `{}` (scene hash {})",
                    scene.name,
                    scene.hash()
                ),
            ));
        }
    }
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    match e.timestep {
        Some((_, dt)) if close(dt, dl.dt) => {}
        Some((n, dt)) => {
            return Err(at(
                n,
                format!(
                    "timestep = {dt}: scene `{}` has dt = {} (dimensionless)",
                    scene.name, dl.dt
                ),
            ))
        }
        None => return Err(at(marker, "no `timestep` before the shear run".into())),
    }
    if scene.shear.driver == Driver::LeesEdwards {
        match e.erate {
            Some((_, r)) if close(r, dl.rate) => {}
            Some((n, r)) => {
                return Err(at(
                    n,
                    format!("fix deform xz erate = {r}: scene `{}` has shear.rate = {}", scene.name, dl.rate),
                ))
            }
            None => {
                return Err(at(
                    marker,
                    "no `fix ... deform ... xz erate RATE`: the Lees-Edwards shear of the scene is not in the log".into(),
                ))
            }
        }
    }
    if let Some(n) = e.shear_atoms {
        if n != scene.particles.count {
            return Err(at(
                marker,
                format!(
                    "{n} atoms in the shear run: scene `{}` has particles.count = {}",
                    scene.name, scene.particles.count
                ),
            ));
        }
    }
    let Some((hline, header)) = &e.shear_header else {
        return Err(at(
            marker,
            "no thermo header (`Step ...`) after the shear marker".into(),
        ));
    };
    let missing: Vec<&str> = SHEAR_COLUMNS
        .iter()
        .copied()
        .filter(|c| !header.iter().any(|h| h == c))
        .collect();
    if !missing.is_empty() {
        return Err(at(
            *hline,
            format!(
                "thermo column(s) {} missing (need v_{} as generated decks print them; T is <|v - u|^2>/3 about u(z) = rate (z - L/2) e_x, see `granshear import --help`)",
                missing.iter().map(|m| format!("`v_{m}`")).collect::<Vec<_>>().join(", "),
                SHEAR_COLUMNS.join(" v_")
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOG: &str = "LAMMPS (29 Sep 2021 - Update 2)\nunits lj\nprint \"GRANSHEAR_SHEAR_BEGIN\"\nGRANSHEAR_SHEAR_BEGIN\nrun 20\nPer MPI rank memory\nStep v_Z v_C v_p v_T v_sxx v_syy v_szz v_sxy v_sxz v_syz v_ekin v_ovl v_kep \n       0 4.5 1125 0.002 1e-7 0.002 0.002 0.002 0 -0.0001 0 1e-7 0.003 1e-7 \nWARNING: something harmless (src/x.cpp:1)\n      10 4.6 1150 0.0021 2e-7 0.002 0.002 0.002 0 -0.0002 0 2e-7 0.003 2e-7 \nLoop time of 0.5 on 1 procs for 20 steps with 500 atoms\nprint \"GRANSHEAR_SHEAR_END\"\nGRANSHEAR_SHEAR_END\n";

    #[test]
    fn parses_shear_block() {
        let p = parse_log(Path::new("log.lammps"), LOG, 0.5, 1e-3, true);
        assert_eq!(p.version.as_deref(), Some("29 Sep 2021 - Update 2"));
        assert!(p.problem.is_none(), "{:?}", p.problem);
        assert_eq!(p.samples.len(), 2);
        let s = p.samples[1];
        assert_eq!(s.step, 10);
        assert!((s.t - 5.0).abs() < 1e-15 && (s.strain - 5e-3).abs() < 1e-15);
        assert_eq!((s.z, s.contacts, s.sxz), (4.6, 1150.0, -0.0002));
        assert!(s.eel.is_nan() && s.z_nr.is_nan());
        assert_eq!(p.loop_time_s, Some(0.5));
        assert_eq!(p.loop_steps, Some(20));
    }

    #[test]
    fn truncated_and_crashed_logs_name_file_and_line() {
        let cut = &LOG[..LOG.find("WARNING").unwrap() + 60];
        let p = parse_log(Path::new("log.lammps"), cut, 0.5, 1e-3, true);
        assert_eq!(p.samples.len(), 1);
        let e = p.problem.unwrap().to_string();
        assert!(e.starts_with("log.lammps:10:"), "{e}");
        let crashed = LOG.replace(
            "Loop time",
            "ERROR: Lost atoms: original 500 current 499\nLoop",
        );
        let p = parse_log(Path::new("log.x"), &crashed, 0.5, 1e-3, true);
        let e = p.problem.unwrap().to_string();
        assert!(e.contains("log.x:11") && e.contains("Lost atoms"), "{e}");
        assert_eq!(p.samples.len(), 2);
        // still running: the half-written last line is not read yet, and no problem is reported
        let p = parse_log(Path::new("log.lammps"), cut, 0.5, 1e-3, false);
        assert!(p.problem.is_none());
        assert_eq!(p.samples.len(), 1);
    }

    #[test]
    fn liggghts_banner_and_unprefixed_header() {
        assert_eq!(
            banner_version("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2022-01-26 by buildd, git commit unknown)").as_deref(),
            Some("LIGGGHTS-PUBLIC 3.8.0")
        );
        let log = LOG.replace("v_", "").replace(
            "LAMMPS (29 Sep 2021 - Update 2)",
            "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled x)",
        );
        let p = parse_log(Path::new("log.liggghts"), &log, 0.5, 1e-3, true);
        assert_eq!(p.samples.len(), 2);
        assert_eq!(p.samples[0].z, 4.5);
    }
}
