//! **Suite files**: what a validation suite runs and checks, as TOML data in `decks/suites/`.
//!
//! ```toml
//! name = "quick"
//! description = "README default: ..."
//! budget_s = 120                        # expected wall time on 2 cores (reported, not enforced)
//! require_live_peers = false            # true: an absent peer program is an error
//! peer_timeout_s = 600                  # optional: wall-time limit of each peer run (default:
//!                                       # the scene's steps at a conservative throughput)
//! threads = 1                           # threads of every granshear preparation and run (default 1)
//!
//! [[scene]]                             # a scene run by several codes
//! file = "../small/le_nu060.toml"       # relative to this suite file
//! codes = ["granshear", "lammps", "liggghts"]
//! steady_from = 0.5                     # steady state = strain >= 0.5 x total strain (default)
//! replicas = 3                          # independent seeds (seed, seed+1, ...) per code: an ensemble
//! ranks = 4                             # MPI ranks of each peer run (mpirun -np 4; default 1)
//!
//! [[compare]]                           # a cross-code comparison of steady means
//! scene = "le_nu060"
//! a = "granshear"
//! b = "lammps"
//! quantities = ["Z", "p", "T"]
//! tolerances = "../tolerances.toml"     # optional; the comparator's defaults otherwise
//!
//! [[expect]]                            # a steady value of one code within bounds (a [[scene]], not a sweep point)
//! scene = "le_nu060"
//! code = "granshear"
//! quantity = "Z"
//! min = 4.0
//! max = 6.5
//!
//! [[sweep]]                             # scenes generated from a base: every nu at every rate
//! name = "nu_sweep"
//! base = "../small/sweep_base.toml"
//! nu = [0.58, 0.59, 0.60, 0.61, 0.62]
//! rates = [1e-3, 1e-4]
//! strains = [1.0, 3.0]                  # optional: the total shear strain of each rate's runs
//!                                       # (same length as `rates`, each in (0, 1000]; default:
//!                                       # the base scene's shear.strain at every rate)
//! codes = ["granshear"]
//! replicas = 3                          # independent seeds per sweep point (default 1); the
//!                                       # critical-point estimator averages them per (nu, rate)
//! critical = true                      # check nu_c, Z_c (default true; needs >= 2 rates)
//! reference = "../../reference/critical.toml"  # optional; the comparator's embedded default otherwise
//!
//! [sweep.refine]                        # optional: an adaptive sweep (crate::adaptive); `nu`
//!                                       # above is then its coarse pass
//! rounds = 3                            # refinement rounds at most after the coarse pass
//! offsets = [-0.5, -0.25, 0.25, 0.5]    # new nu = estimate + offset x coarse spacing / 2^(round-1),
//!                                       # rounded to 4 decimals, inside the coarse range
//! shrink = 0.8                          # another round only while the interval's half-width
//!                                       # fell to <= shrink x that of the round before
//! budget_cpu_s = 2400                   # planned CPU seconds of the whole sweep, every code
//! code = "granshear"                    # whose estimate places the points (default: the first code)
//! replicas = 3                          # seeds per (nu, rate) cell at the refined points
//!                                       # (1 ..= 64; default: the sweep's replicas)
//!
//! [performance]                         # optional: measured after the runs, into the report
//! n = [500, 2000, 8000]                 # throughput against LAMMPS at these N (`granshear bench`)
//! threads = [1, 2]                      # granshear threads = LAMMPS MPI processes
//! steps = 2000                          # shear steps per measurement
//! repeat = 1                            # keep the fastest of this many
//! precision_n = 2000                    # work-precision study at this N (0 or absent: none)
//! ```
//!
//! Names given on the command line (`quick`, `ci`, `critical`, `nightly`, `paper`) resolve to
//! `decks/suites/NAME.toml` of the repository; anything else is read as a path.
//! Every error names the file, the field, the value and what is allowed.

use granshear_scene::Scene;
use granshear_series::Quantity;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A code that can run a scene: the granshear engine or a registered peer
/// ([`granshear_peers::registry`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Code {
    Granshear,
    Peer(granshear_peers::Code),
}

impl Code {
    /// LAMMPS (the peer the performance section measures against).
    #[allow(non_upper_case_globals)]
    pub const Lammps: Code = Code::Peer(granshear_peers::Code::Lammps);

    /// granshear, then every registered peer.
    pub fn all() -> Vec<Code> {
        std::iter::once(Code::Granshear)
            .chain(granshear_peers::Code::all().iter().map(|&p| Code::Peer(p)))
            .collect()
    }
    pub fn name(self) -> &'static str {
        match self {
            Code::Granshear => "granshear",
            Code::Peer(p) => p.name(),
        }
    }
    pub fn from_name(s: &str) -> Option<Code> {
        Code::all().into_iter().find(|c| c.name() == s)
    }
    /// The names a suite may use, comma-separated.
    pub fn names() -> String {
        Code::all()
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", ")
    }
    /// Whether this is an external peer program.
    pub fn is_peer(self) -> bool {
        self != Code::Granshear
    }
    /// The peer program, None for granshear.
    pub fn peer(self) -> Option<granshear_peers::Code> {
        match self {
            Code::Granshear => None,
            Code::Peer(p) => Some(p),
        }
    }
    /// Palette index used for this code in every figure: granshear 0, the peers in registry
    /// order.
    pub fn color(self) -> usize {
        match self {
            Code::Granshear => 0,
            Code::Peer(p) => 1 + p.index(),
        }
    }
}

/// Errors in a suite file.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    #[error("suite {file}: cannot read: {message}")]
    Io { file: String, message: String },
    #[error("suite {file}: {message}")]
    Parse { file: String, message: String },
    #[error("suite {file}: field `{field}` = {value} is invalid: allowed {allowed}")]
    Range {
        file: String,
        field: String,
        value: String,
        allowed: String,
    },
    /// The scene's error is part of the message (not a `source`), so a report of the error
    /// chain does not say it twice.
    #[error("suite {file}: {field}: {error}")]
    Scene {
        file: String,
        field: String,
        error: Box<granshear_scene::SceneError>,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSuite {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    budget_s: Option<f64>,
    #[serde(default)]
    require_live_peers: bool,
    #[serde(default = "one")]
    threads: usize,
    #[serde(default)]
    peer_timeout_s: Option<f64>,
    #[serde(default)]
    scene: Vec<RawScene>,
    #[serde(default)]
    compare: Vec<RawCompare>,
    #[serde(default)]
    expect: Vec<RawExpect>,
    #[serde(default)]
    sweep: Vec<RawSweep>,
    #[serde(default)]
    performance: Option<RawPerformance>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPerformance {
    n: Vec<usize>,
    #[serde(default = "one_two")]
    threads: Vec<usize>,
    #[serde(default = "default_bench_steps")]
    steps: u64,
    #[serde(default = "one")]
    repeat: usize,
    #[serde(default)]
    precision_n: usize,
}

fn one_two() -> Vec<usize> {
    vec![1, 2]
}
fn default_bench_steps() -> u64 {
    2000
}
fn one() -> usize {
    1
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    file: String,
    codes: Vec<String>,
    #[serde(default)]
    steady_from: Option<f64>,
    #[serde(default)]
    replicas: Option<usize>,
    #[serde(default)]
    ranks: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCompare {
    scene: String,
    a: String,
    b: String,
    quantities: Vec<String>,
    #[serde(default)]
    tolerances: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExpect {
    scene: String,
    code: String,
    quantity: String,
    #[serde(default)]
    min: Option<f64>,
    #[serde(default)]
    max: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: String,
    base: String,
    nu: Vec<f64>,
    rates: Vec<f64>,
    #[serde(default)]
    strains: Option<Vec<f64>>,
    #[serde(default = "default_codes")]
    codes: Vec<String>,
    #[serde(default)]
    steady_from: Option<f64>,
    #[serde(default)]
    replicas: Option<usize>,
    #[serde(default = "yes")]
    critical: bool,
    #[serde(default)]
    reference: Option<String>,
    #[serde(default)]
    refine: Option<RawRefine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRefine {
    rounds: usize,
    #[serde(default = "default_offsets")]
    offsets: Vec<f64>,
    #[serde(default = "default_shrink")]
    shrink: f64,
    budget_cpu_s: f64,
    #[serde(default)]
    code: Option<String>,
    #[serde(default)]
    replicas: Option<usize>,
}

fn default_offsets() -> Vec<f64> {
    vec![-0.5, -0.25, 0.25, 0.5]
}
fn default_shrink() -> f64 {
    0.8
}

fn yes() -> bool {
    true
}

fn default_codes() -> Vec<String> {
    vec!["granshear".into()]
}

/// A scene of the suite with the codes that run it.
#[derive(Debug, Clone)]
pub struct SuiteScene {
    pub scene: Scene,
    /// Where the scene came from (file, or base file + sweep point).
    pub origin: String,
    pub codes: Vec<Code>,
    /// Steady state starts at this fraction of the total strain.
    pub steady_from: f64,
    /// Sweep this scene belongs to, if generated by one.
    pub sweep: Option<String>,
    /// Name of the scene as the suite file gives it; replicas (other seeds) share it.
    pub group: String,
    /// The scene as given (its own seed); false for the extra replicas.
    pub primary: bool,
    /// MPI ranks of each peer run of the scene (`mpirun -np`); 1 runs the program itself.
    pub ranks: usize,
}

/// A cross-code comparison.
#[derive(Debug, Clone)]
pub struct CompareSpec {
    pub scene: String,
    pub a: Code,
    pub b: Code,
    pub quantities: Vec<Quantity>,
    pub tolerances: Option<PathBuf>,
}

/// A bound on a steady value.
#[derive(Debug, Clone)]
pub struct ExpectSpec {
    pub scene: String,
    pub code: Code,
    pub quantity: Quantity,
    pub min: f64,
    pub max: f64,
}

/// A sweep over nu and rate, with its critical-point checks.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    pub name: String,
    pub base: Scene,
    pub nu: Vec<f64>,
    pub rates: Vec<f64>,
    /// The total shear strain of each rate's runs (`strains`, parallel to `rates`; the base
    /// scene's strain at every rate when not given).
    pub strains: Vec<f64>,
    pub codes: Vec<Code>,
    /// Check the critical point (nu_c, Z_c) of the sweep.
    pub critical: bool,
    /// Critical reference file (`granshear_compare::CriticalReference`); embedded default if None.
    pub reference: Option<PathBuf>,
    /// Names of the generated scenes, as (nu, rate, scene name): one entry per replica, so a
    /// (nu, rate) pair appears `replicas` times with distinct seeds.
    pub points: Vec<(f64, f64, String)>,
    /// Seeds per (nu, rate) point.
    pub replicas: usize,
    pub steady_from: f64,
    /// The base scene's file, for the origin of generated scenes.
    pub base_file: PathBuf,
    /// The adaptive refinement, when the suite declares one (`[sweep.refine]`).
    pub refine: Option<RefineSpec>,
    /// The refinement rounds done so far (filled by [`crate::adaptive`]).
    pub rounds: Vec<Round>,
}

/// One round of an adaptive sweep: the points it added, the codes that ran them, and the
/// estimate over the whole grid after it, with the decision about the next round.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Round {
    /// 0: the coarse pass.
    pub round: usize,
    /// The volume fractions this round added (the coarse grid for round 0).
    pub added: Vec<f64>,
    /// The codes that ran them.
    pub codes: Vec<String>,
    /// The whole grid after this round, sorted.
    pub grid: Vec<f64>,
    /// The refining code's estimate over the whole grid (NaN when none).
    pub nu_c: f64,
    pub nu_ci: (f64, f64),
    pub z_c: f64,
    pub z_ci: (f64, f64),
    /// max(hw(nu_c) / tol(nu_c), hw(Z_c) / tol(Z_c)); infinite when an interval is unbounded.
    pub width: f64,
    /// Share of bootstrap replicates whose lines do not meet inside the swept range.
    pub miss_share: f64,
    /// Planned CPU seconds of this round (every code that ran it, with the preparations).
    pub planned_cpu_s: f64,
    /// Why the next round was added or not.
    pub decision: String,
}

/// `[sweep.refine]`: refine the sweep's nu grid around the current estimate of nu_c
/// ([`crate::adaptive`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RefineSpec {
    /// Refinement rounds at most after the coarse pass.
    pub rounds: usize,
    /// Offsets of the new points from the estimate, in units of the coarse spacing (halved
    /// each further round).
    pub offsets: Vec<f64>,
    /// Another round only while the half-width fell to <= shrink x the round before's.
    pub shrink: f64,
    /// Planned CPU seconds of the whole sweep (coarse pass and every round, every code).
    pub budget_cpu_s: f64,
    /// The code whose estimate places the points.
    pub code: Code,
    /// Seeds per (nu, rate) cell at the refined points (the coarse pass keeps the sweep's).
    pub replicas: usize,
}

/// A loaded, validated suite.
#[derive(Debug, Clone)]
pub struct Suite {
    pub name: String,
    pub description: String,
    pub budget_s: Option<f64>,
    /// Peers must run live: an absent peer program is an error (not a skip) unless `--no-peers`.
    pub require_live_peers: bool,
    /// Wall-time limit of each peer program run, seconds; None: derived from each scene.
    pub peer_timeout_s: Option<f64>,
    /// Threads of every granshear preparation and run of the suite. The series' bits depend on
    /// the thread count, so it is fixed by the suite (and in the cache keys), never taken from
    /// `--jobs` or from how many runs are left to do.
    pub threads: usize,
    pub file: PathBuf,
    pub scenes: Vec<SuiteScene>,
    pub compares: Vec<CompareSpec>,
    pub expects: Vec<ExpectSpec>,
    pub sweeps: Vec<SweepSpec>,
    /// Measure throughput against LAMMPS and work against precision after the runs.
    pub performance: Option<PerformanceSpec>,
}

/// The suite's `[performance]` table: `granshear_bench` measurements put into the report.
#[derive(Debug, Clone, PartialEq)]
pub struct PerformanceSpec {
    /// Particle counts of the throughput table (the benchmark's N = 2000 nu = 0.60 scene, scaled).
    pub n: Vec<usize>,
    /// granshear thread counts, also the LAMMPS MPI process counts.
    pub threads: Vec<usize>,
    /// Shear steps per throughput measurement.
    pub steps: u64,
    /// Repeats per measurement (the fastest is kept).
    pub repeat: usize,
    /// N of the work-precision study (dt/t_c 1/10 .. 1/200, both codes); 0: not run.
    pub precision_n: usize,
}

impl Suite {
    pub fn scene(&self, name: &str) -> Option<&SuiteScene> {
        self.scenes.iter().find(|s| s.scene.name == name)
    }
}

/// The built-in tiers, in order of cost.
pub const TIERS: [&str; 5] = ["quick", "ci", "critical", "nightly", "paper"];

/// Resolve a `--suite` argument: a tier name maps to `<root>/decks/suites/NAME.toml`, anything
/// else is a path.
pub fn resolve(arg: &str, root: &Path) -> PathBuf {
    if TIERS.contains(&arg) || (!arg.contains('/') && !arg.ends_with(".toml")) {
        root.join("decks/suites").join(format!("{arg}.toml"))
    } else {
        PathBuf::from(arg)
    }
}

/// A name-safe rendering of a number for scene names ("0.596" -> "0p596", "1e-4" -> "1em4").
fn tag(x: f64) -> String {
    format!("{x}").replace('.', "p").replace('-', "m")
}

impl SweepSpec {
    /// The scenes of every rate and seed at the volume fractions `nus` (appended to `points`),
    /// run by `codes`: scene `<sweep>_nu<nu>_r<rate>` with the base's seed, `-seed<s>` for the
    /// further replicas; nu0 lowered to nu where it was above. The same (nu, rate, seed) always
    /// gives the same scene, whether it belongs to the coarse pass or to a refinement.
    pub fn expand(
        &mut self,
        nus: &[f64],
        codes: &[Code],
    ) -> Result<Vec<SuiteScene>, granshear_scene::SceneError> {
        self.expand_seeds(nus, codes, self.replicas)
    }

    /// [`Self::expand`] with `replicas` seeds per (nu, rate) point instead of the sweep's.
    pub fn expand_seeds(
        &mut self,
        nus: &[f64],
        codes: &[Code],
        replicas: usize,
    ) -> Result<Vec<SuiteScene>, granshear_scene::SceneError> {
        let mut out = Vec::new();
        for (ri, &rate) in self.rates.iter().enumerate() {
            for &nu in nus {
                for k in 0..replicas {
                    let mut sc = self.base.clone();
                    sc.preparation.nu = nu;
                    if sc.preparation.nu0 > nu {
                        sc.preparation.nu0 = nu;
                    }
                    sc.shear.rate = rate;
                    sc.shear.strain = self.strains[ri];
                    sc.name = format!("{}_nu{}_r{}", self.name, tag(nu), tag(rate));
                    if k > 0 {
                        sc.seed = self.base.seed.wrapping_add(k as u64);
                        sc.name = format!("{}-seed{}", sc.name, sc.seed);
                    }
                    sc.validate(&format!(
                        "{} (sweep {} point nu = {nu}, rate = {rate}, strain = {})",
                        self.base_file.display(),
                        self.name,
                        sc.shear.strain
                    ))?;
                    self.points.push((nu, rate, sc.name.clone()));
                    let seed = sc.seed;
                    out.push(SuiteScene {
                        group: sc.name.clone(),
                        primary: true,
                        scene: sc,
                        origin: format!(
                            "{} (sweep {}: nu = {nu}, rate = {rate}, strain = {}, seed {})",
                            self.base_file.display(),
                            self.name,
                            self.strains[ri],
                            seed
                        ),
                        codes: codes.to_vec(),
                        steady_from: self.steady_from,
                        sweep: Some(self.name.clone()),
                        ranks: 1,
                    });
                }
            }
        }
        Ok(out)
    }
}

/// The `[sweep.refine]` table of sweep `i`, checked.
fn refine_of(
    i: usize,
    r: &RawRefine,
    nu: &[f64],
    codes: &[Code],
    replicas: usize,
    critical: bool,
    range: &dyn Fn(String, String, &str) -> SpecError,
) -> Result<RefineSpec, SpecError> {
    let field = |f: &str| format!("sweep[{i}].refine.{f}");
    if !critical {
        return Err(range(
            field("rounds"),
            r.rounds.to_string(),
            "a refinement only in a sweep with critical = true (it refines around the estimate of nu_c)",
        ));
    }
    if !(1..=10).contains(&r.rounds) {
        return Err(range(field("rounds"), r.rounds.to_string(), "1 ..= 10"));
    }
    if r.offsets.is_empty()
        || r.offsets
            .iter()
            .any(|o| !(o.is_finite() && *o != 0.0 && o.abs() <= 2.0))
    {
        return Err(range(
            field("offsets"),
            format!("{:?}", r.offsets),
            "a non-empty list of non-zero fractions of the coarse spacing in [-2, 2]",
        ));
    }
    if !(r.shrink.is_finite() && r.shrink > 0.0 && r.shrink < 1.0) {
        return Err(range(field("shrink"), r.shrink.to_string(), "(0, 1)"));
    }
    if !(r.budget_cpu_s.is_finite() && r.budget_cpu_s > 0.0) {
        return Err(range(
            field("budget_cpu_s"),
            r.budget_cpu_s.to_string(),
            "(0, inf) planned CPU seconds",
        ));
    }
    let replicas = r.replicas.unwrap_or(replicas);
    if !(1..=64).contains(&replicas) {
        return Err(range(
            field("replicas"),
            replicas.to_string(),
            "1 ..= 64 (seeds per (nu, rate) cell at the refined points)",
        ));
    }
    let mut sorted = nu.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.dedup();
    if sorted.len() < 3 {
        return Err(range(
            format!("sweep[{i}].nu"),
            format!("{nu:?}"),
            "at least 3 distinct volume fractions in a refined sweep's coarse pass",
        ));
    }
    let code = match &r.code {
        None => codes[0],
        Some(n) => Code::from_name(n)
            .filter(|c| codes.contains(c))
            .ok_or_else(|| {
                range(
                    field("code"),
                    format!("{n:?}"),
                    &format!(
                        "a code of the sweep: {}",
                        codes
                            .iter()
                            .map(|c| c.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?,
    };
    Ok(RefineSpec {
        rounds: r.rounds,
        offsets: r.offsets.clone(),
        shrink: r.shrink,
        budget_cpu_s: r.budget_cpu_s,
        code,
        replicas,
    })
}

/// Read and validate a suite file.
pub fn load(path: &Path) -> Result<Suite, SpecError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SpecError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    // The parser's message and position, without its quote of the offending line: a path
    // given by mistake (a system file) is not echoed.
    let raw: RawSuite = toml::from_str(&text).map_err(|e| {
        let at = e
            .span()
            .map(|sp| {
                let before = &text[..sp.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let col = before.len() - before.rfind('\n').map(|k| k + 1).unwrap_or(0) + 1;
                format!("line {line}, column {col}: ")
            })
            .unwrap_or_default();
        SpecError::Parse {
            file: file.clone(),
            message: format!(
                "not a suite file: {at}{} (a suite is TOML with `name` and [[scene]] / [[sweep]] tables, see crates/suite/src/spec.rs)",
                e.message().trim_end()
            ),
        }
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let range = |field: String, value: String, allowed: &str| SpecError::Range {
        file: file.clone(),
        field,
        value,
        allowed: allowed.to_string(),
    };
    let codes_of = |field: &str, names: &[String]| -> Result<Vec<Code>, SpecError> {
        if names.is_empty() {
            return Err(range(
                field.into(),
                "[]".into(),
                &format!("a non-empty list of {}", Code::names()),
            ));
        }
        let mut out = Vec::new();
        for n in names {
            let c = Code::from_name(n)
                .ok_or_else(|| range(field.into(), format!("{n:?}"), &Code::names()))?;
            if !out.contains(&c) {
                out.push(c);
            }
        }
        Ok(out)
    };
    let frac = |field: String, v: Option<f64>| -> Result<f64, SpecError> {
        let v = v.unwrap_or(0.5);
        if v.is_finite() && (0.0..1.0).contains(&v) {
            Ok(v)
        } else {
            Err(range(
                field,
                v.to_string(),
                "[0, 1) (fraction of the total strain)",
            ))
        }
    };
    // Independent seeds (seed, seed + 1, ...), default 1; `what` says how they are used.
    let replicas_of = |field: String, v: Option<usize>, what: &str| -> Result<usize, SpecError> {
        let v = v.unwrap_or(1);
        if (1..=64).contains(&v) {
            Ok(v)
        } else {
            Err(range(field, v.to_string(), &format!("1 ..= 64 ({what})")))
        }
    };
    let mut scenes: Vec<SuiteScene> = Vec::new();
    for (i, s) in raw.scene.iter().enumerate() {
        let f = dir.join(&s.file);
        let f = f.canonicalize().unwrap_or(f);
        let scene = Scene::load(&f).map_err(|source| SpecError::Scene {
            error: Box::new(source),
            file: file.clone(),
            field: format!("scene[{i}].file"),
        })?;
        if scenes.iter().any(|x| x.scene.name == scene.name) {
            return Err(range(
                format!("scene[{i}].file"),
                format!("{:?} (scene name {:?})", s.file, scene.name),
                "scenes with distinct names",
            ));
        }
        let replicas = replicas_of(
            format!("scene[{i}].replicas"),
            s.replicas,
            "independent seeds per code; the comparator treats them as an ensemble",
        )?;
        let codes = codes_of(&format!("scene[{i}].codes"), &s.codes)?;
        let steady_from = frac(format!("scene[{i}].steady_from"), s.steady_from)?;
        let ranks = s.ranks.unwrap_or(1);
        if !(1..=granshear_peers::run::MAX_RANKS).contains(&ranks) {
            return Err(range(
                format!("scene[{i}].ranks"),
                ranks.to_string(),
                "1 ..= 1024 MPI ranks of each peer run",
            ));
        }
        for k in 0..replicas {
            let mut sc = scene.clone();
            if k > 0 {
                sc.seed = scene.seed.wrapping_add(k as u64);
                sc.name = format!("{}-seed{}", scene.name, sc.seed);
            }
            scenes.push(SuiteScene {
                codes: codes.clone(),
                steady_from,
                origin: if k == 0 {
                    f.display().to_string()
                } else {
                    format!("{} with seed {}", f.display(), sc.seed)
                },
                group: scene.name.clone(),
                primary: k == 0,
                scene: sc,
                sweep: None,
                ranks,
            });
        }
    }
    let mut sweeps = Vec::new();
    for (i, w) in raw.sweep.iter().enumerate() {
        let f = dir.join(&w.base);
        let f = f.canonicalize().unwrap_or(f);
        let base = Scene::load(&f).map_err(|source| SpecError::Scene {
            error: Box::new(source),
            file: file.clone(),
            field: format!("sweep[{i}].base"),
        })?;
        if w.nu.is_empty() || w.rates.is_empty() {
            return Err(range(
                format!("sweep[{i}].nu/rates"),
                format!("{} nu x {} rates", w.nu.len(), w.rates.len()),
                "at least one volume fraction and one rate",
            ));
        }
        let codes = codes_of(&format!("sweep[{i}].codes"), &w.codes)?;
        let steady_from = frac(format!("sweep[{i}].steady_from"), w.steady_from)?;
        let replicas = replicas_of(
            format!("sweep[{i}].replicas"),
            w.replicas,
            "independent seeds per sweep point, averaged per nu and rate",
        )?;
        let strains = match &w.strains {
            None => vec![base.shear.strain; w.rates.len()],
            Some(v) => {
                if v.len() != w.rates.len() {
                    return Err(range(
                        format!("sweep[{i}].strains"),
                        format!("{v:?} ({} values)", v.len()),
                        &format!(
                            "one total shear strain per rate: {} values, as in rates = {:?}",
                            w.rates.len(),
                            w.rates
                        ),
                    ));
                }
                if let Some((k, x)) = v
                    .iter()
                    .enumerate()
                    .find(|(_, x)| !(x.is_finite() && **x > 0.0 && **x <= 1000.0))
                {
                    return Err(range(
                        format!("sweep[{i}].strains[{k}]"),
                        x.to_string(),
                        &format!(
                            "(0, 1000] (the total shear strain of the runs at rate {})",
                            w.rates[k]
                        ),
                    ));
                }
                v.clone()
            }
        };
        let mut sw = SweepSpec {
            name: w.name.clone(),
            base,
            nu: w.nu.clone(),
            rates: w.rates.clone(),
            strains,
            codes: codes.clone(),
            critical: w.critical,
            reference: w.reference.as_ref().map(|r| dir.join(r)),
            points: Vec::new(),
            replicas,
            steady_from,
            base_file: f.clone(),
            refine: None,
            rounds: Vec::new(),
        };
        let new = sw
            .expand(&w.nu, &codes)
            .map_err(|source| SpecError::Scene {
                file: file.clone(),
                field: format!("sweep[{i}]"),
                error: Box::new(source),
            })?;
        scenes.extend(new);
        if w.critical && w.rates.len() < 2 {
            return Err(range(
                format!("sweep[{i}].rates"),
                format!("{:?}", w.rates),
                "at least two rates when critical = true (nu_c is where the Z(nu) curves of different rates cross)",
            ));
        }
        if let Some(r) = &w.refine {
            sw.refine = Some(refine_of(
                i, r, &w.nu, &codes, replicas, w.critical, &range,
            )?);
        }
        sweeps.push(sw);
    }
    // [[compare]] and [[expect]] judge the suite's own [[scene]]s; a sweep's points are judged by
    // the sweep (its critical point), so naming one is refused rather than silently never judged.
    let scene_names: Vec<String> = scenes
        .iter()
        .filter(|s| s.sweep.is_none())
        .map(|s| s.scene.name.clone())
        .collect();
    let find_scene = |field: String, name: &str| -> Result<&SuiteScene, SpecError> {
        scenes
            .iter()
            .find(|s| s.sweep.is_none() && s.scene.name == name)
            .ok_or_else(|| {
                let what = match scenes.iter().find(|s| s.scene.name == name) {
                    Some(s) => format!(
                        "a [[scene]] of the suite ({name:?} is a point of sweep {:?}, judged by the sweep only): {}",
                        s.sweep.as_deref().unwrap_or(""),
                        if scene_names.is_empty() {
                            "the suite has no [[scene]]".to_string()
                        } else {
                            scene_names.join(", ")
                        }
                    ),
                    None => format!("one of the suite's scenes: {}", scene_names.join(", ")),
                };
                range(field, format!("{name:?}"), &what)
            })
    };
    let quantity = |field: String, q: &str| -> Result<Quantity, SpecError> {
        Quantity::from_name(q).ok_or_else(|| {
            range(
                field,
                format!("{q:?}"),
                &Quantity::ALL
                    .iter()
                    .map(|q| q.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            )
        })
    };
    let mut compares = Vec::new();
    for (i, c) in raw.compare.iter().enumerate() {
        let sc = find_scene(format!("compare[{i}].scene"), &c.scene)?;
        let code = |field: &str, n: &str| -> Result<Code, SpecError> {
            let c = Code::from_name(n).ok_or_else(|| {
                range(
                    format!("compare[{i}].{field}"),
                    format!("{n:?}"),
                    &Code::names(),
                )
            })?;
            if !sc.codes.contains(&c) {
                return Err(range(
                    format!("compare[{i}].{field}"),
                    format!("{n:?}"),
                    &format!(
                        "a code that runs scene {:?}: {}",
                        sc.scene.name,
                        sc.codes
                            .iter()
                            .map(|c| c.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
            Ok(c)
        };
        let a = code("a", &c.a)?;
        let b = code("b", &c.b)?;
        if a == b {
            return Err(range(
                format!("compare[{i}].b"),
                format!("{:?}", c.b),
                "a code different from `a`",
            ));
        }
        if c.quantities.is_empty() {
            return Err(range(
                format!("compare[{i}].quantities"),
                "[]".into(),
                "a non-empty list",
            ));
        }
        let quantities = c
            .quantities
            .iter()
            .map(|q| quantity(format!("compare[{i}].quantities"), q))
            .collect::<Result<Vec<_>, _>>()?;
        compares.push(CompareSpec {
            scene: c.scene.clone(),
            a,
            b,
            quantities,
            tolerances: c.tolerances.as_ref().map(|t| dir.join(t)),
        });
    }
    let mut expects = Vec::new();
    for (i, e) in raw.expect.iter().enumerate() {
        let sc = find_scene(format!("expect[{i}].scene"), &e.scene)?;
        let code = Code::from_name(&e.code)
            .filter(|c| sc.codes.contains(c))
            .ok_or_else(|| {
                range(
                    format!("expect[{i}].code"),
                    format!("{:?}", e.code),
                    "a code that runs the scene",
                )
            })?;
        let q = quantity(format!("expect[{i}].quantity"), &e.quantity)?;
        let min = e.min.unwrap_or(f64::NEG_INFINITY);
        let max = e.max.unwrap_or(f64::INFINITY);
        if e.min.is_none() && e.max.is_none() || min.is_nan() || max.is_nan() || min > max {
            return Err(range(
                format!("expect[{i}].min/max"),
                format!("min = {:?}, max = {:?}", e.min, e.max),
                "at least one bound, min <= max",
            ));
        }
        expects.push(ExpectSpec {
            scene: e.scene.clone(),
            code,
            quantity: q,
            min,
            max,
        });
    }
    if raw.name.is_empty()
        || !raw
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(range(
            "name".into(),
            format!("{:?}", raw.name),
            "a non-empty name of letters, digits, '-', '_'",
        ));
    }
    if scenes.is_empty() {
        return Err(range(
            "scene".into(),
            "none".into(),
            "at least one [[scene]] or [[sweep]]",
        ));
    }
    if compares.is_empty() && expects.is_empty() && !sweeps.iter().any(|w| w.critical) {
        return Err(range(
            "compare/expect/sweep".into(),
            "no checks".into(),
            "at least one [[compare]], [[expect]] or [[sweep]] with critical = true: a suite without checks decides nothing",
        ));
    }
    if let Some(t) = raw.peer_timeout_s {
        if !(t.is_finite() && (1.0..=1e7).contains(&t)) {
            return Err(range(
                "peer_timeout_s".into(),
                t.to_string(),
                "1 ..= 1e7 seconds",
            ));
        }
    }
    if !(1..=256).contains(&raw.threads) {
        return Err(range(
            "threads".into(),
            raw.threads.to_string(),
            "1 ..= 256 (threads of every granshear run of the suite)",
        ));
    }
    let performance = match &raw.performance {
        None => None,
        Some(p) => {
            if p.n.is_empty() || p.n.iter().any(|&n| !(2..=1_000_000).contains(&n)) {
                return Err(range(
                    "performance.n".into(),
                    format!("{:?}", p.n),
                    "a non-empty list of particle counts in 2 ..= 1000000",
                ));
            }
            if p.threads.is_empty() || p.threads.iter().any(|&t| !(1..=256).contains(&t)) {
                return Err(range(
                    "performance.threads".into(),
                    format!("{:?}", p.threads),
                    "a non-empty list of thread counts in 1 ..= 256",
                ));
            }
            if !(10..=100_000_000).contains(&p.steps) {
                return Err(range(
                    "performance.steps".into(),
                    p.steps.to_string(),
                    "10 ..= 100000000",
                ));
            }
            if !(1..=20).contains(&p.repeat) {
                return Err(range(
                    "performance.repeat".into(),
                    p.repeat.to_string(),
                    "1 ..= 20",
                ));
            }
            if p.precision_n != 0 && !(2..=1_000_000).contains(&p.precision_n) {
                return Err(range(
                    "performance.precision_n".into(),
                    p.precision_n.to_string(),
                    "0 (no study) or 2 ..= 1000000",
                ));
            }
            Some(PerformanceSpec {
                n: p.n.clone(),
                threads: p.threads.clone(),
                steps: p.steps,
                repeat: p.repeat,
                precision_n: p.precision_n,
            })
        }
    };
    Ok(Suite {
        performance,
        name: raw.name,
        description: raw.description,
        budget_s: raw.budget_s,
        require_live_peers: raw.require_live_peers,
        peer_timeout_s: raw.peer_timeout_s,
        threads: raw.threads,
        file: path.to_path_buf(),
        scenes,
        compares,
        expects,
        sweeps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shipped tier loads: scene files resolve, names are unique, every comparison and
    /// bound names a scene of the suite, and the replicas expand to distinct seeds.
    #[test]
    fn shipped_tiers_load() {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for tier in TIERS {
            let s = load(&resolve(tier, &repo)).unwrap_or_else(|e| panic!("{tier}: {e}"));
            assert!(!s.scenes.is_empty(), "{tier}");
            for c in &s.compares {
                assert!(
                    s.scenes.iter().any(|x| x.scene.name == c.scene),
                    "{tier}: {}",
                    c.scene
                );
            }
            let mut seeds: Vec<(String, u64)> = s
                .scenes
                .iter()
                .map(|x| (x.group.clone(), x.scene.seed))
                .collect();
            let n = seeds.len();
            seeds.sort();
            seeds.dedup();
            assert_eq!(seeds.len(), n, "{tier}: replicas repeat a seed");
        }
    }

    /// A sweep's replicas give every (nu, rate) point the same number of runs, with distinct
    /// seeds and names, and nothing else of the scene changes.
    #[test]
    fn sweep_replicas_expand_per_point() {
        let dir = tempfile::tempdir().unwrap();
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let base = repo.join("decks/suites/scenes/sweep_base_n1000.toml");
        let suite = dir.path().join("s.toml");
        let text = format!(
            "name = \"s\"\n[[sweep]]\nname = \"w\"\nbase = {:?}\nnu = [0.58, 0.6]\nrates = [1e-4, 1e-3]\nreplicas = 3\n",
            base.display().to_string()
        );
        std::fs::write(&suite, &text).unwrap();
        let s = load(&suite).unwrap();
        let w = &s.sweeps[0];
        assert_eq!(w.points.len(), 2 * 2 * 3);
        for &(nu, rate, _) in &w.points {
            let same: Vec<&SuiteScene> = w
                .points
                .iter()
                .filter(|p| p.0 == nu && p.1 == rate)
                .map(|p| s.scene(&p.2).unwrap())
                .collect();
            assert_eq!(same.len(), 3);
            let mut seeds: Vec<u64> = same.iter().map(|x| x.scene.seed).collect();
            seeds.sort();
            seeds.dedup();
            assert_eq!(seeds.len(), 3, "nu {nu} rate {rate}");
            for x in &same {
                assert_eq!(x.scene.preparation.nu, nu);
                assert_eq!(x.scene.shear.rate, rate);
            }
        }
        std::fs::write(&suite, text.replace("replicas = 3", "replicas = 0")).unwrap();
        let e = load(&suite).unwrap_err().to_string();
        assert!(
            e.contains("sweep[0].replicas") && e.contains("1 ..= 64"),
            "{e}"
        );
        // The suite's thread count: 1 unless given, 0 refused by name.
        assert_eq!(s.threads, 1);
        std::fs::write(&suite, format!("threads = 0\n{text}")).unwrap();
        let e = load(&suite).unwrap_err().to_string();
        assert!(
            e.contains("`threads` = 0") && e.contains("1 ..= 256"),
            "{e}"
        );
    }

    /// `strains` gives each rate's runs their total shear strain: the scenes of every nu and
    /// seed at a rate carry it (so the cache key and the planned steps follow), and so does the
    /// LAMMPS deck generated from them; without it every rate keeps the base scene's strain.
    /// A list of the wrong length, or a strain out of (0, 1000], is refused by field and value.
    #[test]
    fn sweep_strains_per_rate() {
        let dir = tempfile::tempdir().unwrap();
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let base = repo.join("decks/suites/scenes/critical_base_n500.toml");
        let suite = dir.path().join("s.toml");
        let text = |strains: &str| {
            format!(
                "name = \"s\"\n[[sweep]]\nname = \"w\"\nbase = {:?}\nnu = [0.58, 0.6, 0.62]\nrates = [3.16e-3, 1e-3, 3.16e-4]\n{strains}replicas = 2\ncodes = [\"granshear\", \"lammps\"]\n[sweep.refine]\nrounds = 1\nbudget_cpu_s = 2400\n",
                base.display().to_string()
            )
        };
        std::fs::write(&suite, text("")).unwrap();
        let s = load(&suite).unwrap();
        assert_eq!(s.sweeps[0].strains, vec![1.0; 3]);
        std::fs::write(&suite, text("strains = [1.0, 3.0, 2.5]\n")).unwrap();
        let s = load(&suite).unwrap();
        let w = &s.sweeps[0];
        assert_eq!(w.strains, vec![1.0, 3.0, 2.5]);
        let want = |rate: f64| [1.0, 3.0, 2.5][w.rates.iter().position(|&r| r == rate).unwrap()];
        for &(_, rate, ref name) in &w.points {
            let sc = &s.scene(name).unwrap().scene;
            assert_eq!(sc.shear.strain, want(rate), "{name}");
        }
        // The refined points too, and the LAMMPS deck of a scene shears to its strain.
        let mut w2 = w.clone();
        let new = w2.expand_seeds(&[0.603], &[Code::Granshear], 3).unwrap();
        assert_eq!(new.len(), 9);
        for x in &new {
            assert_eq!(x.scene.shear.strain, want(x.scene.shear.rate));
            let deck = granshear_peers::deck::input_script(
                &x.scene,
                granshear_peers::Code::Lammps,
                granshear_peers::StartMode::Specimen,
            )
            .unwrap();
            let shear = deck.lines().find(|l| l.starts_with("# Shear:")).unwrap();
            let strain: f64 = shear
                .split("strain ")
                .nth(1)
                .and_then(|t| t.split(',').next())
                .and_then(|t| t.parse().ok())
                .unwrap_or(f64::NAN);
            assert_eq!(strain, want(x.scene.shear.rate), "{shear}");
        }
        let at = |strain: f64| {
            new.iter()
                .find(|x| x.scene.shear.strain == strain)
                .unwrap()
                .scene
                .clone()
        };
        assert_ne!(at(3.0).hash(), at(1.0).hash());
        for (strains, field, value) in [
            (
                "strains = [1.0, 3.0]\n",
                "sweep[0].strains",
                "[1.0, 3.0] (2 values)",
            ),
            ("strains = [1.0, 0.0, 2.0]\n", "sweep[0].strains[1]", "= 0 "),
            (
                "strains = [1.0, 3.0, -1.0]\n",
                "sweep[0].strains[2]",
                "= -1 ",
            ),
            (
                "strains = [1.0, 3.0, 1e4]\n",
                "sweep[0].strains[2]",
                "= 10000 ",
            ),
            (
                "strains = [nan, 3.0, 1.0]\n",
                "sweep[0].strains[0]",
                "= NaN ",
            ),
        ] {
            std::fs::write(&suite, text(strains)).unwrap();
            let e = load(&suite).unwrap_err().to_string();
            assert!(
                e.contains(&format!("`{field}`")) && e.contains(value) && e.contains("allowed"),
                "{strains}: {e}"
            );
            if field != "sweep[0].strains" {
                assert!(e.contains("(0, 1000]"), "{e}");
            } else {
                assert!(e.contains("3 values"), "{e}");
            }
        }
    }
}
