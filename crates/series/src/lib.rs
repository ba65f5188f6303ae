//! The **series format**: the one contract between every producer of measurements (the granshear
//! engine, the LAMMPS and LIGGGHTS log parsers) and every consumer (the comparator, the gate, the
//! report). Nothing in here knows how a series was produced.
//!
//! A run directory `DIR/` holds:
//!
//! * `DIR/series.csv`: one row per sample, columns exactly [`COLUMNS`] in that order, header row
//!   first. Rows are in increasing `strain` (the accumulated shear strain gamma = rate * t).
//! * `DIR/run.json`: a [`RunMeta`]: who produced the series, from which scene, how fast, and whether
//!   the run completed.
//! * optionally `DIR/windows.csv`: per-window statistics ([`WindowStat`]), a derived product that can
//!   always be recomputed from `series.csv` with [`window_stats`].
//!
//! ## Units and conventions (all columns are dimensionless)
//! Scales are the particle diameter d, the particle density rho_p and the normal stiffness k_n, as in
//! the paper (Vescovi, Berzi, di Prisco, section 2):
//!
//! | column | meaning | scaling |
//! |---|---|---|
//! | `step` | integration steps since the start of shear (integer) | - |
//! | `t` | time since the start of shear, t* = t sqrt(k_n / (rho_p d^3)) | time |
//! | `strain` | accumulated shear strain gamma = rate * t | - |
//! | `Z` | coordination number 2 C / N, all particles counted (floaters and rattlers included, as in the paper) | - |
//! | `Z_nr` | rattler-free coordination number: 2 C' / N', particles with fewer than 2 contacts removed recursively | - |
//! | `p` | pressure p* = tr(sigma)/3 * d / k_n, compression positive, kinetic + contact virial | stress * d / k_n |
//! | `T` | granular temperature T* = <|v - u(z)|^2>/3 * d rho_p / k_n, about the streaming profile u(z) = rate * (z - L/2) e_x | velocity^2 * d rho_p / k_n |
//! | `sxx`..`syz` | stress tensor components (compression positive), same scaling as `p`; x flow, z gradient, y vorticity | stress * d / k_n |
//! | `ekin` | fluctuating kinetic energy per particle (translational about u(z) plus rotational) / (k_n d^2) | energy / (k_n d^2) |
//! | `eel` | elastic energy stored in contact springs (normal + tangential) per particle / (k_n d^2) | energy / (k_n d^2) |
//! | `sliding` | fraction of contacts at the Coulomb limit | - |
//! | `max_overlap` | largest normal overlap / d | length / d |
//! | `contacts` | number of contacts C (integer) | - |
//! | `erot_frac` | rotational share of the fluctuating kinetic energy, E_rot / (E_trans' + E_rot): E_rot = sum 1/2 I_i \|omega_i\|^2 (I = m d^2 / 10, spins not taken about any mean), E_trans' = sum 1/2 m_i \|v_i - u(z_i)\|^2 about the streaming profile of `T`, over the measured particles | - |
//! | `ft_fn` | mean over the contacts (positive overlap, \|F_n\| > 0) of \|F_t\| / \|F_n\|, F_n and F_t the normal and tangential parts of the total contact force (spring plus dashpot), contacts weighted as in `contacts` | - |
//!
//! Quantities that a code cannot measure are written as empty fields and read back as NaN: a
//! peer that prints no energies still writes a valid series. `step`, `t`, `strain`, `Z` and `p`
//! are required in every row.
//!
//! Format v2 added the columns `erot_frac` and `ft_fn` after `contacts`. A v1 `series.csv` (the
//! first 18 columns, [`COLUMNS_V1`]) still reads, with those two NaN; a v1 `run.json` reads too.
//!
//! Files are written atomically ([`atomic_write`]): a temporary file in the same directory, then a
//! rename, so a reader never sees half a file and an interrupted write loses nothing already there.

pub mod build;
pub mod outdir;
pub mod specimen;
pub use build::BuildInfo;
pub use specimen::{ContactHistory, Specimen};

use serde::{Deserialize, Serialize};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Column names of `series.csv`, in order. Changing this is a format change: bump [`FORMAT_VERSION`].
pub const COLUMNS: [&str; 20] = [
    "step",
    "t",
    "strain",
    "Z",
    "Z_nr",
    "p",
    "T",
    "sxx",
    "syy",
    "szz",
    "sxy",
    "sxz",
    "syz",
    "ekin",
    "eel",
    "sliding",
    "max_overlap",
    "contacts",
    "erot_frac",
    "ft_fn",
];

/// The columns of series format v1: [`COLUMNS`] without the last two.
pub const COLUMNS_V1: &[&str] = COLUMNS.split_at(18).0;

/// Version of the series format (columns and meaning); recorded in every `run.json`.
pub const FORMAT_VERSION: u32 = 2;

/// The oldest format version [`read_meta`] and [`read_series`] accept.
pub const OLDEST_FORMAT_VERSION: u32 = 1;

/// Errors reading or writing a series. Every variant names the file (and where it applies the
/// line) so a user can open it and look.
#[derive(Debug, thiserror::Error)]
pub enum SeriesError {
    /// The I/O error is part of the message (not a `source`), so a report of the error chain
    /// does not say it twice.
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: the file is empty (no header, no rows)")]
    Empty { path: PathBuf },
    #[error("{path}: header does not match the series format v{FORMAT_VERSION}: expected columns {expected}, found {found}")]
    Schema {
        path: PathBuf,
        expected: String,
        found: String,
    },
    #[error("{path}:{line}: {message}")]
    Row {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{path}: has a header but no data rows")]
    NoRows { path: PathBuf },
    #[error("{path}: invalid run metadata: {message}")]
    Meta { path: PathBuf, message: String },
    #[error("{path}: invalid specimen file: {message}")]
    Specimen { path: PathBuf, message: String },
}

/// One sample of the measured state, all dimensionless (see the crate docs for each column).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub step: u64,
    pub t: f64,
    pub strain: f64,
    #[serde(rename = "Z")]
    pub z: f64,
    #[serde(rename = "Z_nr")]
    pub z_nr: f64,
    pub p: f64,
    #[serde(rename = "T")]
    pub temp: f64,
    pub sxx: f64,
    pub syy: f64,
    pub szz: f64,
    pub sxy: f64,
    pub sxz: f64,
    pub syz: f64,
    pub ekin: f64,
    pub eel: f64,
    pub sliding: f64,
    pub max_overlap: f64,
    pub contacts: f64,
    pub erot_frac: f64,
    pub ft_fn: f64,
}

impl Default for Sample {
    /// Every measurable quantity NaN ("not measured"), counters zero.
    fn default() -> Self {
        Sample {
            step: 0,
            t: 0.0,
            strain: 0.0,
            z: f64::NAN,
            z_nr: f64::NAN,
            p: f64::NAN,
            temp: f64::NAN,
            sxx: f64::NAN,
            syy: f64::NAN,
            szz: f64::NAN,
            sxy: f64::NAN,
            sxz: f64::NAN,
            syz: f64::NAN,
            ekin: f64::NAN,
            eel: f64::NAN,
            sliding: f64::NAN,
            max_overlap: f64::NAN,
            contacts: f64::NAN,
            erot_frac: f64::NAN,
            ft_fn: f64::NAN,
        }
    }
}

/// A quantity of a [`Sample`] by name, for code that works on any column (comparator, plots).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Quantity {
    #[serde(rename = "Z")]
    Z,
    #[serde(rename = "Z_nr")]
    ZNr,
    #[serde(rename = "p")]
    P,
    #[serde(rename = "T")]
    T,
    #[serde(rename = "sxz")]
    Sxz,
    /// Stress ratio sxz / p (the macroscopic friction).
    #[serde(rename = "mu_eff")]
    StressRatio,
    #[serde(rename = "ekin")]
    Ekin,
    #[serde(rename = "eel")]
    Eel,
    #[serde(rename = "sliding")]
    Sliding,
    #[serde(rename = "erot_frac")]
    ErotFrac,
    #[serde(rename = "ft_fn")]
    FtFn,
}

impl Quantity {
    pub const ALL: [Quantity; 11] = [
        Quantity::Z,
        Quantity::ZNr,
        Quantity::P,
        Quantity::T,
        Quantity::Sxz,
        Quantity::StressRatio,
        Quantity::Ekin,
        Quantity::Eel,
        Quantity::Sliding,
        Quantity::ErotFrac,
        Quantity::FtFn,
    ];
    /// Short name as used in column headers, tolerance files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Z => "Z",
            Quantity::ZNr => "Z_nr",
            Quantity::P => "p",
            Quantity::T => "T",
            Quantity::Sxz => "sxz",
            Quantity::StressRatio => "mu_eff",
            Quantity::Ekin => "ekin",
            Quantity::Eel => "eel",
            Quantity::Sliding => "sliding",
            Quantity::ErotFrac => "erot_frac",
            Quantity::FtFn => "ft_fn",
        }
    }
    /// Human label with its scaling, for plot axes.
    pub fn label(self) -> &'static str {
        match self {
            Quantity::Z => "Z (coordination number)",
            Quantity::ZNr => "Z' (rattler-free coordination number)",
            Quantity::P => "p* = p d / k_n",
            Quantity::T => "T* = T d rho_p / k_n",
            Quantity::Sxz => "sigma_xz* = sigma_xz d / k_n",
            Quantity::StressRatio => "sigma_xz / p",
            Quantity::Ekin => "E_kin / (N k_n d^2)",
            Quantity::Eel => "E_el / (N k_n d^2)",
            Quantity::Sliding => "sliding fraction",
            Quantity::ErotFrac => "E_rot / (E_trans' + E_rot)",
            Quantity::FtFn => "mean |F_t| / |F_n| over contacts",
        }
    }
    pub fn from_name(s: &str) -> Option<Quantity> {
        Quantity::ALL.into_iter().find(|q| q.name() == s)
    }
    /// The value of this quantity in a sample (NaN when not measured).
    pub fn of(self, s: &Sample) -> f64 {
        match self {
            Quantity::Z => s.z,
            Quantity::ZNr => s.z_nr,
            Quantity::P => s.p,
            Quantity::T => s.temp,
            Quantity::Sxz => s.sxz,
            Quantity::StressRatio => {
                if s.p.abs() > 0.0 {
                    s.sxz / s.p
                } else {
                    f64::NAN
                }
            }
            Quantity::Ekin => s.ekin,
            Quantity::Eel => s.eel,
            Quantity::Sliding => s.sliding,
            Quantity::ErotFrac => s.erot_frac,
            Quantity::FtFn => s.ft_fn,
        }
    }
}

/// Provenance and performance of one run, written as `DIR/run.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMeta {
    /// Series format version ([`FORMAT_VERSION`]).
    pub format_version: u32,
    /// Producing code: "granshear", "lammps", "liggghts", ...
    pub code: String,
    /// Version of the producing code (crate version, or the banner a peer printed).
    pub code_version: String,
    /// git commit of granshear that produced (or generated the deck for) the run, "unknown" if none.
    pub git_commit: String,
    /// Scene name.
    pub scene_name: String,
    /// Hash of the resolved scene (see `granshear_scene::Scene::hash`).
    pub scene_hash: String,
    /// The resolved scene, as JSON (every default filled in).
    pub scene: serde_json::Value,
    /// Shear driver actually used: "lees-edwards" or "walls".
    pub driver: String,
    pub seed: u64,
    /// Time step, dimensionless (t*).
    pub dt: f64,
    pub threads: usize,
    pub particles: usize,
    /// Integration steps of the shear stage.
    pub steps: u64,
    /// Wall-clock seconds of the whole run (preparation included unless reused).
    pub wall_time_s: f64,
    /// Wall-clock seconds of the shear stage alone.
    pub shear_wall_time_s: f64,
    /// Shear steps per wall-clock second.
    pub steps_per_s: f64,
    /// Particle-steps per wall-clock second in the shear stage.
    pub particle_steps_per_s: f64,
    /// False when the run stopped early (crash, truncated log, interruption): the series is partial.
    pub complete: bool,
    /// Free-form notes (deck hash for peers, reasons for incompleteness, reused specimen, ...).
    #[serde(default)]
    pub notes: Vec<String>,
    /// How the granshear binary was built and which SIMD level it ran (absent in older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub build: Option<BuildInfo>,
}

/// Write `bytes` to `path` atomically: write a temporary file beside it, flush and sync it, then
/// rename over the target. Parent directories are created. On error the target is untouched.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), SeriesError> {
    let io = |error| SeriesError::Io {
        path: path.to_path_buf(),
        error,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(io)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{}.{}.tmp", name, std::process::id()));
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(io)
}

fn fmt_f(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        // Shortest representation that round-trips: the CSV is exact.
        format!("{x:?}")
    }
}

/// Render samples as CSV text in the series format (header plus one line per sample).
pub fn series_to_csv(samples: &[Sample]) -> String {
    let mut out = String::with_capacity(64 + samples.len() * 200);
    out.push_str(&COLUMNS.join(","));
    out.push('\n');
    for s in samples {
        let vals = [
            s.t,
            s.strain,
            s.z,
            s.z_nr,
            s.p,
            s.temp,
            s.sxx,
            s.syy,
            s.szz,
            s.sxy,
            s.sxz,
            s.syz,
            s.ekin,
            s.eel,
            s.sliding,
            s.max_overlap,
        ];
        out.push_str(&s.step.to_string());
        for v in vals {
            out.push(',');
            out.push_str(&fmt_f(v));
        }
        out.push(',');
        if s.contacts.is_nan() {
        } else {
            out.push_str(&format!("{}", s.contacts));
        }
        for v in [s.erot_frac, s.ft_fn] {
            out.push(',');
            out.push_str(&fmt_f(v));
        }
        out.push('\n');
    }
    out
}

/// Write `DIR/series.csv` atomically.
pub fn write_series(path: &Path, samples: &[Sample]) -> Result<(), SeriesError> {
    atomic_write(path, series_to_csv(samples).as_bytes())
}

/// Read a `series.csv`, checking the header against [`COLUMNS`] (or the v1 columns
/// [`COLUMNS_V1`], whose rows read with the later columns NaN), that every row parses, that the
/// required columns (`step`, `t`, `strain`, `Z`, `p`) are finite, and that strain does not decrease.
pub fn read_series(path: &Path) -> Result<Vec<Sample>, SeriesError> {
    let text = fs::read_to_string(path).map_err(|error| SeriesError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    parse_series(path, &text)
}

/// Parse series CSV text; `path` is only used in error messages.
pub fn parse_series(path: &Path, text: &str) -> Result<Vec<Sample>, SeriesError> {
    let p = || path.to_path_buf();
    if text.trim().is_empty() {
        return Err(SeriesError::Empty { path: p() });
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .from_reader(text.as_bytes());
    let header = rdr
        .headers()
        .map_err(|e| SeriesError::Row {
            path: p(),
            line: 1,
            message: e.to_string(),
        })?
        .clone();
    let found: Vec<&str> = header.iter().collect();
    let v1 = found == COLUMNS_V1;
    if found != COLUMNS && !v1 {
        return Err(SeriesError::Schema {
            path: p(),
            expected: COLUMNS.join(","),
            found: found.join(","),
        });
    }
    let mut out = Vec::new();
    let mut last_strain = f64::NEG_INFINITY;
    for rec in rdr.records() {
        let rec = rec.map_err(|e| SeriesError::Row {
            path: p(),
            line: e.position().map(|q| q.line()).unwrap_or(0),
            message: format!("malformed or truncated row: {e}"),
        })?;
        let line = rec.position().map(|q| q.line()).unwrap_or(0);
        let row_err = |message: String| SeriesError::Row {
            path: p(),
            line,
            message,
        };
        let num = |i: usize| -> Result<f64, SeriesError> {
            let f = rec.get(i).unwrap_or("").trim();
            if f.is_empty() {
                return Ok(f64::NAN);
            }
            f.parse::<f64>()
                .map_err(|_| row_err(format!("column `{}`: `{f}` is not a number", COLUMNS[i])))
        };
        let step_field = rec.get(0).unwrap_or("").trim();
        let step = step_field.parse::<u64>().map_err(|_| {
            row_err(format!(
                "column `step`: `{step_field}` is not a non-negative integer"
            ))
        })?;
        let s = Sample {
            step,
            t: num(1)?,
            strain: num(2)?,
            z: num(3)?,
            z_nr: num(4)?,
            p: num(5)?,
            temp: num(6)?,
            sxx: num(7)?,
            syy: num(8)?,
            szz: num(9)?,
            sxy: num(10)?,
            sxz: num(11)?,
            syz: num(12)?,
            ekin: num(13)?,
            eel: num(14)?,
            sliding: num(15)?,
            max_overlap: num(16)?,
            contacts: num(17)?,
            erot_frac: if v1 { f64::NAN } else { num(18)? },
            ft_fn: if v1 { f64::NAN } else { num(19)? },
        };
        for (name, v) in [("t", s.t), ("strain", s.strain), ("Z", s.z), ("p", s.p)] {
            if !v.is_finite() {
                return Err(row_err(format!(
                    "required column `{name}` is missing, NaN or infinite"
                )));
            }
        }
        if s.strain < last_strain {
            return Err(row_err(format!(
                "strain decreases ({} after {last_strain}): rows must be in increasing strain",
                s.strain
            )));
        }
        last_strain = s.strain;
        out.push(s);
    }
    if out.is_empty() {
        return Err(SeriesError::NoRows { path: p() });
    }
    Ok(out)
}

/// Write `DIR/run.json` atomically (pretty-printed).
pub fn write_meta(path: &Path, meta: &RunMeta) -> Result<(), SeriesError> {
    let text = serde_json::to_string_pretty(meta).map_err(|e| SeriesError::Meta {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    atomic_write(path, text.as_bytes())
}

/// Read and check `DIR/run.json`.
pub fn read_meta(path: &Path) -> Result<RunMeta, SeriesError> {
    let text = fs::read_to_string(path).map_err(|error| SeriesError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let meta: RunMeta = serde_json::from_str(&text).map_err(|e| SeriesError::Meta {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&meta.format_version) {
        return Err(SeriesError::Meta {
            path: path.to_path_buf(),
            message: format!(
                "format_version {} is not a supported one ({OLDEST_FORMAT_VERSION} to {FORMAT_VERSION})",
                meta.format_version
            ),
        });
    }
    Ok(meta)
}

/// A run directory read back: its samples and (if present) its metadata.
#[derive(Debug, Clone)]
pub struct Run {
    pub dir: PathBuf,
    pub samples: Vec<Sample>,
    pub meta: Option<RunMeta>,
}

/// Read a run: `path` may be a run directory (reads `series.csv` and `run.json` if present) or a
/// `series.csv` file directly (then a sibling `run.json` is read if present).
pub fn read_run(path: &Path) -> Result<Run, SeriesError> {
    let (dir, csv_path) = if path.is_dir() {
        (path.to_path_buf(), path.join("series.csv"))
    } else {
        (
            path.parent().unwrap_or(Path::new(".")).to_path_buf(),
            path.to_path_buf(),
        )
    };
    let samples = read_series(&csv_path)?;
    let meta_path = dir.join("run.json");
    let meta = if meta_path.exists() {
        Some(read_meta(&meta_path)?)
    } else {
        None
    };
    Ok(Run { dir, samples, meta })
}

/// Where an imported run came from (`granshear import`): the `source` key its `run.json` has
/// beside `"imported": true`, keys that [`RunMeta`] does not read.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImportSource {
    /// The imported file.
    pub path: String,
    /// SHA-256 of its bytes.
    pub sha256: String,
    /// The program that wrote it.
    pub code: String,
    /// The program's version from the file ("unknown" when it does not say).
    pub code_version: String,
}

impl ImportSource {
    /// "imported from PATH (sha256 0123456789ab..., lammps version V)".
    pub fn describe(&self) -> String {
        format!(
            "imported from {} (sha256 {}..., {} version {})",
            self.path,
            &self.sha256[..self.sha256.len().min(12)],
            self.code,
            self.code_version
        )
    }
}

impl Run {
    /// Where the run was imported from, when its `run.json` says `"imported": true` (None for a
    /// run granshear ran or drove, and for a series without run.json). A `source` key that is
    /// missing or unreadable gives "unknown" fields: the run is still marked imported.
    pub fn imported(&self) -> Option<ImportSource> {
        let text = fs::read_to_string(self.dir.join("run.json")).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        if v["imported"] != serde_json::Value::Bool(true) {
            return None;
        }
        let field = |k: &str| v["source"][k].as_str().unwrap_or("unknown").to_string();
        Some(ImportSource {
            path: field("path"),
            sha256: field("sha256"),
            code: field("code"),
            code_version: field("code_version"),
        })
    }
}

/// Statistics of one quantity over one strain window: the paper's "average of 10 measurements
/// over a window of amplitude Delta gamma" and its scaled standard deviation sigma/mean.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindowStat {
    /// Window bounds in strain, [lo, hi).
    pub strain_lo: f64,
    pub strain_hi: f64,
    /// Window centre in strain.
    pub strain: f64,
    /// Number of finite samples in the window.
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n - 1 in the denominator); NaN for n < 2.
    pub sigma: f64,
    /// sigma / |mean|; NaN when the mean is zero.
    pub rel_sigma: f64,
}

/// Per-window statistics of `q` over consecutive windows of `window` strain starting at the first
/// sample's strain rounded down to a multiple of `window`. Windows with no finite sample are
/// omitted.
pub fn window_stats(samples: &[Sample], q: Quantity, window: f64) -> Vec<WindowStat> {
    assert!(window > 0.0, "window must be positive");
    let mut out = Vec::new();
    let Some(first) = samples.first() else {
        return out;
    };
    let start = (first.strain / window).floor() * window;
    let mut k = 0usize;
    let mut i = 0usize;
    while i < samples.len() {
        let lo = start + k as f64 * window;
        let hi = lo + window;
        let mut vals = Vec::new();
        while i < samples.len() && samples[i].strain < hi - 1e-12 * window {
            let v = q.of(&samples[i]);
            if v.is_finite() {
                vals.push(v);
            }
            i += 1;
        }
        if !vals.is_empty() {
            let n = vals.len();
            let mean = vals.iter().sum::<f64>() / n as f64;
            let sigma = if n > 1 {
                (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt()
            } else {
                f64::NAN
            };
            let rel_sigma = if mean != 0.0 {
                sigma / mean.abs()
            } else {
                f64::NAN
            };
            out.push(WindowStat {
                strain_lo: lo,
                strain_hi: hi,
                strain: 0.5 * (lo + hi),
                n,
                mean,
                sigma,
                rel_sigma,
            });
        }
        k += 1;
    }
    out
}

/// Render per-window statistics for Z, p and T as `windows.csv`.
pub fn windows_to_csv(samples: &[Sample], window: f64) -> String {
    let qs = [Quantity::Z, Quantity::P, Quantity::T];
    let stats: Vec<Vec<WindowStat>> = qs
        .iter()
        .map(|&q| window_stats(samples, q, window))
        .collect();
    let mut out = String::from("strain_lo,strain_hi,n,Z_mean,Z_sigma,Z_rel_sigma,p_mean,p_sigma,p_rel_sigma,T_mean,T_sigma,T_rel_sigma\n");
    for (k, w) in stats[0].iter().enumerate() {
        out.push_str(&format!("{:?},{:?},{}", w.strain_lo, w.strain_hi, w.n));
        for st in &stats {
            match st
                .iter()
                .find(|x| (x.strain_lo - w.strain_lo).abs() < 1e-9 * window)
            {
                Some(x) => out.push_str(&format!(
                    ",{},{},{}",
                    fmt_f(x.mean),
                    fmt_f(x.sigma),
                    fmt_f(x.rel_sigma)
                )),
                None => out.push_str(",,,"),
            }
        }
        let _ = k;
        out.push('\n');
    }
    out
}

/// Hex SHA-256 of some bytes (scene hashes, deck hashes).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(i: u64) -> Sample {
        Sample {
            step: i * 10,
            t: i as f64 * 0.5,
            strain: i as f64 * 1e-3,
            z: 4.0 + i as f64 * 0.01,
            p: 1e-3 * (1.0 + i as f64),
            ..Sample::default()
        }
    }

    #[test]
    fn csv_round_trip_is_exact_and_keeps_nan() {
        let v: Vec<Sample> = (0..50).map(sample).collect();
        let text = series_to_csv(&v);
        let back = parse_series(Path::new("mem.csv"), &text).unwrap();
        assert_eq!(back.len(), v.len());
        for (a, b) in v.iter().zip(&back) {
            assert_eq!(a.strain.to_bits(), b.strain.to_bits());
            assert_eq!(a.p.to_bits(), b.p.to_bits());
            assert!(b.temp.is_nan());
        }
    }

    /// A series written in format v1 (18 columns, before `erot_frac` and `ft_fn`) reads, the
    /// later columns NaN; its run.json (format_version 1) reads too.
    #[test]
    fn v1_series_reads_with_the_new_columns_nan() {
        let v: Vec<Sample> = (0..3).map(sample).collect();
        let text = series_to_csv(&v);
        let v1: String = text
            .lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                format!("{}\n", f[..18].join(","))
            })
            .collect();
        assert!(v1.starts_with(&COLUMNS_V1.join(",")));
        let back = parse_series(Path::new("v1.csv"), &v1).unwrap();
        assert_eq!(back.len(), 3);
        assert_eq!(back[2].p.to_bits(), v[2].p.to_bits());
        assert!(back[2].erot_frac.is_nan() && back[2].ft_fn.is_nan());
        let mut w = v[1];
        w.erot_frac = 0.25;
        w.ft_fn = 0.125;
        let back = parse_series(Path::new("v2.csv"), &series_to_csv(&[w])).unwrap();
        assert_eq!((back[0].erot_frac, back[0].ft_fn), (0.25, 0.125));
    }

    #[test]
    fn bad_inputs_name_file_and_line() {
        let p = Path::new("x.csv");
        assert!(matches!(
            parse_series(p, ""),
            Err(SeriesError::Empty { .. })
        ));
        assert!(matches!(
            parse_series(p, "a,b\n1,2\n"),
            Err(SeriesError::Schema { .. })
        ));
        let header = COLUMNS.join(",");
        assert!(matches!(
            parse_series(p, &format!("{header}\n")),
            Err(SeriesError::NoRows { .. })
        ));
        let mut text = series_to_csv(&[sample(1), sample(2)]);
        text = text.replacen("0.002,", "NaN,", 1);
        let e = parse_series(p, &text).unwrap_err().to_string();
        assert!(e.contains("x.csv:2") && e.contains("`p`"), "{e}");
        let trunc = series_to_csv(&[sample(1), sample(2)]);
        let cut = &trunc[..trunc.len() - 20];
        assert!(parse_series(p, cut).is_err());
    }

    #[test]
    fn window_stats_known_values() {
        let v: Vec<Sample> = (0..20)
            .map(|i| Sample {
                strain: i as f64 * 0.001,
                z: if i % 2 == 0 { 4.0 } else { 6.0 },
                p: 1.0,
                ..Sample::default()
            })
            .collect();
        let w = window_stats(&v, Quantity::Z, 0.01);
        assert_eq!(w.len(), 2);
        assert_eq!(w[0].n, 10);
        assert!((w[0].mean - 5.0).abs() < 1e-12);
        let expect = (10.0f64 / 9.0).sqrt();
        assert!((w[0].sigma - expect).abs() < 1e-12);
        assert!((w[0].rel_sigma - expect / 5.0).abs() < 1e-12);
    }

    /// run.json written before `build` was recorded reads back (build = None), and a build
    /// round-trips.
    #[test]
    fn run_json_without_build_reads() {
        let d = tempfile::tempdir().unwrap();
        let old = r#"{"format_version": 1, "code": "granshear", "code_version": "0.1.0",
            "git_commit": "abc", "scene_name": "s", "scene_hash": "h", "scene": {},
            "driver": "lees-edwards", "seed": 1, "dt": 0.02, "threads": 1, "particles": 10,
            "steps": 5, "wall_time_s": 1.0, "shear_wall_time_s": 1.0, "steps_per_s": 5.0,
            "particle_steps_per_s": 50.0, "complete": true}"#;
        let f = d.path().join("run.json");
        fs::write(&f, old).unwrap();
        let mut m = read_meta(&f).unwrap();
        assert_eq!(m.build, None);
        m.build = Some(BuildInfo {
            git_dirty: Some(true),
            simd: Some("avx2".into()),
            ..BuildInfo::default()
        });
        write_meta(&f, &m).unwrap();
        assert_eq!(read_meta(&f).unwrap(), m);
    }

    #[test]
    fn atomic_write_replaces_whole_file() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("sub/run.json");
        atomic_write(&f, b"first").unwrap();
        atomic_write(&f, b"second").unwrap();
        assert_eq!(fs::read_to_string(&f).unwrap(), "second");
        let leftovers: Vec<_> = fs::read_dir(d.path().join("sub")).unwrap().collect();
        assert_eq!(leftovers.len(), 1);
    }
}
