//! **Scenes**: what to simulate. A scene file (TOML) names the particles, the contact law, the
//! integration settings, the three-step preparation and the shear protocol of the paper
//! (Vescovi, Berzi & di Prisco, "Fluid-solid transition in unsteady, homogeneous, granular shear
//! flows", section 2). This crate parses it, rejects bad input with an error naming the field, the
//! value and the allowed range ([`SceneError`]), fills in defaults, and derives the quantities every
//! code needs ([`Derived`]: masses, dashpots, tangential stiffness, contact duration, time step, box).
//!
//! ## Units
//! Every number in a scene is in one consistent unit system; the shipped scenes use the paper's
//! dimensionless units d = rho_p = k_n = 1, so that times are t* = t sqrt(k_n/(rho_p d^3)), rates
//! gamma_dot* = gamma_dot sqrt(rho_p d^3 / k_n), pressures p* = p d / k_n. [`Scales`] converts any
//! scene to those units; the series format is always dimensionless.
//!
//! ## Conventions
//! Dashpots in a scene are *absolute* (force = gamma * v, units mass/time), as in the paper and
//! MercuryDPM. Peers that use other conventions (LAMMPS: per effective mass) convert in
//! `granshear_peers::units`, nowhere else.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

/// A scene input error: which field, what value, and what would have been allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    #[error("scene {file}: field `{field}` = {value} is invalid: allowed {allowed}")]
    Range {
        file: String,
        field: String,
        value: String,
        allowed: String,
    },
    #[error("scene {file}: {message}")]
    Parse { file: String, message: String },
    #[error("scene {file}: cannot read: {message}")]
    Io { file: String, message: String },
}

impl SceneError {
    /// The offending field, when the error is about one field.
    pub fn field(&self) -> Option<&str> {
        match self {
            SceneError::Range { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// A complete scene. Every section but `particles` has defaults (the paper's values).
///
/// Its parts are types of their own, each validating its own fields: what the particles are
/// ([`Particles`]), how two of them interact ([`Contact`], the contact law: MercuryDPM's species,
/// a LAMMPS pair style with its sub-models), how the equations are integrated
/// ([`Integration`]), the protocol (the three-step [`Preparation`], then the [`Shear`] with its
/// [`Driver`]) and the outputs ([`Output`]). Deliberate physics errors ([`Faults`]) are not part
/// of what a scene file can say: they are set on a loaded scene by
/// [`Scene::inject_faults`] (the gate's `--inject` and tests) and read by the engine through
/// [`Scene::faults`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short identifier, used in file names and reports.
    pub name: String,
    /// Free text: what this scene is for, which table or figure of the paper it reproduces.
    #[serde(default)]
    pub description: String,
    /// Seed of every random choice (positions and velocities of the initial gas).
    #[serde(default = "default_seed")]
    pub seed: u64,
    pub particles: Particles,
    #[serde(default)]
    pub contact: Contact,
    #[serde(default)]
    pub integration: Integration,
    pub preparation: Preparation,
    pub shear: Shear,
    #[serde(default)]
    pub output: Output,
    /// Deliberate physics errors, used only to prove that the gate catches them: never read
    /// from a file (a scene file with a `[faults]` section is refused), set only by
    /// [`Scene::inject_faults`]. Serialised when set, so a faulted scene has a hash of its own
    /// (run directories, checkpoints and caches never take it for the correct one).
    #[serde(skip_deserializing, skip_serializing_if = "Faults::is_none")]
    faults: Faults,
}

fn default_seed() -> u64 {
    1
}

/// Particle population. Equal spheres now; `size_ratio` leaves room for a size distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Particles {
    /// Number of particles N (the paper: 2000).
    pub count: usize,
    /// Diameter d (length unit of the paper's scaling).
    #[serde(default = "one")]
    pub diameter: f64,
    /// Particle density rho_p (mass per volume).
    #[serde(default = "one")]
    pub density: f64,
    /// Size distribution. Only "mono" (identical spheres, as in the paper) is implemented.
    #[serde(default)]
    pub distribution: Distribution,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Distribution {
    #[default]
    Mono,
}

fn one() -> f64 {
    1.0
}

/// Which normal force the Coulomb cap |f_t| <= mu |f_n| uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CoulombNormal {
    /// Spring plus dashpot normal force (LAMMPS gran/hooke/history, LIGGGHTS, MercuryDPM).
    #[default]
    Total,
    /// Spring part only, k_n delta_n.
    Elastic,
}

/// What happens to the tangential spring when the Coulomb cap is hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SlidingRule {
    /// The spring is rescaled so that spring plus dashpot force equals the cap
    /// (LAMMPS gran/hooke/history, MercuryDPM sliding friction).
    #[default]
    SpringAndDashpot,
    /// The spring alone is truncated to |k_t delta_t| = mu |f_n| and the dashpot is dropped while
    /// sliding (LIGGGHTS tangential history, Cundall-Strack).
    SpringOnly,
}

/// The elastic normal force of the contact law (`contact.normal`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum NormalForce {
    /// The linear spring k_n delta_n (the paper's).
    #[default]
    Linear,
    /// The Hertzian spring k_n delta_n^(3/2), k_n in force/length^(3/2) (the pair's
    /// 4/3 E* sqrt(R*)). Undamped (`contact.en` = 1): a constant dashpot on it would give a
    /// restitution that depends on the impact speed, not e_n. Where the derived quantities need
    /// a linear stiffness (t_c, dt, k_t, the unit scales) they use k_n d^(1/2), the Hertzian
    /// spring's secant stiffness at an overlap of one diameter, stiffer than at any overlap a
    /// run reaches, so dt = dt_over_tc t_c is on the safe side.
    Hertz,
}

impl NormalForce {
    /// Every value, as a scene file writes it.
    pub const NAMES: [&'static str; 2] = ["linear", "hertz"];

    /// The default, which the resolved scene leaves out (so that scenes written before the
    /// field existed keep their hashes).
    pub fn is_linear(&self) -> bool {
        *self == NormalForce::Linear
    }
}

impl<'de> Deserialize<'de> for NormalForce {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = String::deserialize(d)?;
        match v.as_str() {
            "linear" => Ok(NormalForce::Linear),
            "hertz" => Ok(NormalForce::Hertz),
            _ => Err(serde::de::Error::custom(format!(
                "field `contact.normal` = {v:?} is invalid: allowed \"linear\" (k_n delta_n, the default) or \"hertz\" (k_n delta_n^(3/2))"
            ))),
        }
    }
}

/// The contact law (paper, section 2): a normal spring ([`NormalForce`]: linear, or Hertzian)
/// with a normal dashpot, a tangential spring with history and dashpot, and a Coulomb cap.
/// Give either `et` or `kt_over_kn`; the other follows from the paper's relation
/// k_t = (2/7) k_n (pi^2 + ln^2 e_t) / (pi^2 + ln^2 e_n). [`Contact::validate`] checks its
/// coefficients.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// The elastic normal force: "linear" (default) or "hertz".
    #[serde(default, skip_serializing_if = "NormalForce::is_linear")]
    pub normal: NormalForce,
    /// Normal spring stiffness k_n (force/length; the paper's stiffness unit; force/length^(3/2)
    /// for the Hertzian spring).
    #[serde(default = "one")]
    pub kn: f64,
    /// Normal coefficient of restitution e_n in (0, 1]; 1 means no normal dashpot.
    #[serde(default = "e07")]
    pub en: f64,
    /// Tangential coefficient of restitution e_t in (0, 1]; defaults to e_n.
    #[serde(default)]
    pub et: Option<f64>,
    /// k_t / k_n; defaults from e_t by the paper's relation (2/7 when e_t = e_n).
    #[serde(default)]
    pub kt_over_kn: Option<f64>,
    /// Interparticle friction coefficient during shear (the paper: 0.3). 0 = frictionless.
    #[serde(default = "mu03")]
    pub mu: f64,
    /// Tangential dashpot on (the paper's gamma_t) or off.
    #[serde(default = "yes")]
    pub tangential_damping: bool,
    #[serde(default)]
    pub coulomb_normal: CoulombNormal,
    #[serde(default)]
    pub sliding: SlidingRule,
}

fn e07() -> f64 {
    0.7
}
fn mu03() -> f64 {
    0.3
}
fn yes() -> bool {
    true
}

impl Default for Contact {
    fn default() -> Self {
        Contact {
            normal: NormalForce::Linear,
            kn: 1.0,
            en: 0.7,
            et: None,
            kt_over_kn: None,
            mu: 0.3,
            tangential_damping: true,
            coulomb_normal: CoulombNormal::Total,
            sliding: SlidingRule::SpringAndDashpot,
        }
    }
}

/// Time integration and neighbour search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Integration {
    /// Time step as a fraction of the binary contact duration t_c (default 1/50, the paper's
    /// customary choice). Allowed (0, 0.25]: velocity Verlet on the pair oscillator is stable for
    /// dt < (2/pi) t_c = 0.64 t_c, and modes of a dense contact network are up to about 2.5 times
    /// faster than the pair mode.
    #[serde(default = "dt50")]
    pub dt_over_tc: f64,
    /// Verlet skin as a fraction of d (neighbour lists rebuilt when a particle has moved skin/2).
    #[serde(default = "skin")]
    pub skin: f64,
    /// Worker threads for the force loop (1 = serial). Results are bit-for-bit reproducible for a
    /// given thread count.
    #[serde(default = "one_usize")]
    pub threads: usize,
}

fn dt50() -> f64 {
    0.02
}
fn skin() -> f64 {
    0.2
}
fn one_usize() -> usize {
    1
}

impl Default for Integration {
    fn default() -> Self {
        Integration {
            dt_over_tc: 0.02,
            skin: 0.2,
            threads: 1,
        }
    }
}

/// The three-step preparation of section 2.1: (i) a frictionless random gas at `nu0` left to
/// randomise; (ii) friction `mu0` and isotropic compression `nu0 -> nu` by affine box shrink;
/// (iii) relaxation at constant `nu` with a background viscous force until the kinetic energy is
/// below `ke_threshold`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preparation {
    /// Volume fraction of the initial random gas, stage (i). Dense gases (the paper goes to 0.58,
    /// far above random sequential placement) are reached by growing the particles from a dilute
    /// random placement during stage (i), frictionless.
    pub nu0: f64,
    /// Friction coefficient during compression and relaxation, stages (ii)-(iii).
    pub mu0: f64,
    /// Target volume fraction of the specimen (kept constant during shear).
    pub nu: f64,
    /// Initial granular temperature of the random gas (T*, velocity^2 scale), stage (i).
    #[serde(default = "t0")]
    pub gas_temperature: f64,
    /// Duration of stage (i), in t*.
    #[serde(default = "gas_time")]
    pub gas_time: f64,
    /// Duration of the compression, stage (ii), in t* (the paper: 1.9e4 for 0.53 -> 0.59).
    #[serde(default = "comp_time")]
    pub compression_time: f64,
    /// Background viscous force per unit mass, f = -b m v, during stage (iii); b in 1/t*.
    #[serde(default = "bdamp")]
    pub background_damping: f64,
    /// Stage (iii) ends when the kinetic energy per particle falls below this (in k_n d^2)...
    #[serde(default = "ke_thr")]
    pub ke_threshold: f64,
    /// ... or after this long (t*), whichever comes first.
    #[serde(default = "relax_max")]
    pub max_relax_time: f64,
}

fn t0() -> f64 {
    1e-4
}
fn gas_time() -> f64 {
    200.0
}
fn comp_time() -> f64 {
    2000.0
}
fn bdamp() -> f64 {
    0.05
}
fn ke_thr() -> f64 {
    1e-12
}
fn relax_max() -> f64 {
    5000.0
}

/// How the shear is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Driver {
    /// Lees-Edwards periodic boundaries in z (flow x, gradient z, vorticity y), periodic in x, y.
    #[default]
    LeesEdwards,
    /// Two rough walls of frozen particles at the bottom and top in z moving at -V and +V along x,
    /// periodic in x and y; measured over the central region `wall_exclusion` d from the walls.
    Walls,
}

/// How the velocity field starts when shear is switched on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShearStart {
    /// Specimen at rest: the boundary moves instantly and the profile develops (the paper).
    #[default]
    Rest,
    /// Every particle given the affine streaming velocity u(z) = rate (z - L/2) e_x.
    Affine,
}

/// Constant-volume shear at constant rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shear {
    #[serde(default)]
    pub driver: Driver,
    /// Dimensionless shear rate gamma_dot* = gamma_dot sqrt(rho_p d^3 / k_n) (the paper: 3.16e-5).
    pub rate: f64,
    /// Total accumulated strain to run.
    pub strain: f64,
    /// Strain window for the per-window statistics (the paper: 0.01).
    #[serde(default = "win")]
    pub window: f64,
    /// Strain between samples; default window / 10 (the paper's 10 measurements per window).
    #[serde(default)]
    pub sample_interval: Option<f64>,
    #[serde(default)]
    pub start: ShearStart,
    /// Walls driver only: thickness of each frozen rough wall, in d.
    #[serde(default = "wall_thick")]
    pub wall_thickness: f64,
    /// Walls driver only: measurement region excludes this distance from each wall, in d.
    #[serde(default = "wall_excl")]
    pub wall_exclusion: f64,
}

fn win() -> f64 {
    0.01
}
fn wall_thick() -> f64 {
    1.5
}
fn wall_excl() -> f64 {
    3.0
}

/// Optional outputs.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Write particle snapshots in the LAMMPS dump format every this much strain (0 = never).
    #[serde(default)]
    pub dump_interval: f64,
}

/// Deliberate physics errors, injected to prove that the gate catches them
/// ([`Scene::inject_faults`]); no scene file can set them and no peer runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Faults {
    /// Do not rotate the stored tangential spring into the current tangent plane.
    pub no_tangent_projection: bool,
    /// Omit the Lees-Edwards velocity shift for images across the sheared boundary.
    pub no_le_velocity_shift: bool,
    /// Add the contact torque to particle j instead of subtracting it (the wrong sign of the
    /// torque on j), in every pair loop.
    pub torque_j_sign: bool,
    /// Derive the default k_t (`contact.kt_over_kn` unset) with 1/3 instead of 2/7.
    pub kt_default_one_third: bool,
    /// Advance the Lees-Edwards image offset after each step's force evaluation instead of
    /// before it: the forces of every shear step see the previous step's offset.
    pub le_offset_late: bool,
    /// Flip the sign of sigma_xz in the observables of the shear.
    pub sxz_sign: bool,
}

impl Faults {
    pub fn is_none(&self) -> bool {
        *self == Faults::default()
    }
}

/// Largest volume fraction accepted: below the densest packing of equal spheres (0.7405).
pub const NU_MAX: f64 = 0.74;
/// Largest accepted dt / t_c (see [`Integration::dt_over_tc`]).
pub const DT_OVER_TC_MAX: f64 = 0.25;

/// Quantities derived from a scene that every code uses. All in the scene's own units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Derived {
    /// Particle mass m = rho_p pi d^3 / 6.
    pub mass: f64,
    /// Moment of inertia of a solid sphere, I = m d^2 / 10.
    pub inertia: f64,
    /// Effective mass of a pair of equal spheres, m_eff = m / 2. The paper writes m_p in the
    /// damping formulas; it must be the pair's effective mass for e_n to come out as requested.
    pub meff: f64,
    /// Tangential stiffness k_t.
    pub kt: f64,
    /// Absolute normal dashpot gamma_n = sqrt(4 m_eff k_n ln^2 e_n / (pi^2 + ln^2 e_n)).
    pub gamma_n: f64,
    /// Absolute tangential dashpot gamma_t = sqrt((2/7) 4 m_eff k_t ln^2 e_t / (pi^2 + ln^2 e_t)).
    pub gamma_t: f64,
    /// Binary contact duration t_c = sqrt(m_eff (pi^2 + ln^2 e_n) / k_n) (for the Hertzian
    /// spring, with [`Contact::linear_stiffness`] for k_n).
    pub tc: f64,
    /// Time step dt = dt_over_tc * t_c.
    pub dt: f64,
    /// Box edge at the initial gas, L0 = (N pi d^3 / (6 nu0))^(1/3).
    pub l0: f64,
    /// Box edge of the specimen, L = (N pi d^3 / (6 nu))^(1/3).
    pub l: f64,
    /// Shear rate in the scene's units (1/time).
    pub rate: f64,
    /// Strain between samples.
    pub sample_interval: f64,
    /// Integration steps of the shear stage (rounded up).
    pub shear_steps: u64,
    /// Steps between samples (at least 1).
    pub sample_every: u64,
}

/// Unit scales of the paper's dimensionless variables for a scene (multiply a dimensionless value
/// by the scale to get the scene's units; divide to go the other way).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scales {
    pub length: f64,
    pub time: f64,
    pub mass: f64,
    pub velocity: f64,
    pub stress: f64,
    /// Granular temperature (velocity^2) scale k_n / (rho_p d).
    pub temperature: f64,
    pub energy: f64,
}

/// The paper's restitution-to-dashpot relation (Silbert et al. 2001): absolute dashpot for a
/// linear oscillator of mass `m` and stiffness `k` that rebounds with restitution `e`.
pub fn dashpot_for_restitution(m: f64, k: f64, e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let l = e.ln();
    (4.0 * m * k * l * l / (PI * PI + l * l)).sqrt()
}

/// Contact duration of a damped linear oscillator of mass `m`, stiffness `k`, restitution `e`.
pub fn contact_duration(m: f64, k: f64, e: f64) -> f64 {
    let l = if e >= 1.0 { 0.0 } else { e.ln() };
    (m * (PI * PI + l * l) / k).sqrt()
}

/// Most integration steps of one stage (each preparation stage, the shear): 1e9, days of a
/// small packing on one core; more is a typo (a rate of 1e-300), not a run.
pub const MAX_STAGE_STEPS: u64 = 1_000_000_000;

/// Most samples of a series (rows of `series.csv`).
pub const MAX_SAMPLES: u64 = 10_000_000;

/// Most particle rows of a dump (frames times particles), held in memory until written.
pub const MAX_DUMP_ROWS: u64 = 100_000_000;

/// A number as an error message shows it: shortest round-trip form, with an exponent when very
/// large or small (`1e-300`, not 300 zeros).
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn range(file: &str, field: &str, value: impl std::fmt::Display, allowed: &str) -> SceneError {
    SceneError::Range {
        file: file.to_string(),
        field: field.to_string(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

fn pos(file: &str, field: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(range(file, field, num(v), "a finite number > 0"))
    }
}

fn nonneg(file: &str, field: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(range(file, field, num(v), "a finite number >= 0"))
    }
}

/// A friction coefficient, [0, 10].
fn friction(file: &str, field: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() && (0.0..=10.0).contains(&v) {
        Ok(())
    } else {
        Err(range(file, field, num(v), "[0, 10]"))
    }
}

/// A volume fraction, (0, [`NU_MAX`]).
fn volume_fraction(file: &str, field: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() && v > 0.0 && v < NU_MAX {
        Ok(())
    } else {
        Err(range(file, field, num(v), &format!("(0, {NU_MAX})")))
    }
}

impl Particles {
    /// Check the count, diameter and density.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        if self.count < 2 || self.count > 10_000_000 {
            return Err(range(file, "particles.count", self.count, "2 ..= 10000000"));
        }
        pos(file, "particles.diameter", self.diameter)?;
        pos(file, "particles.density", self.density)
    }
}

impl Contact {
    /// Check the law's coefficients: each sub-model its own (normal spring and dashpot,
    /// tangential spring and dashpot, friction).
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        pos(file, "contact.kn", self.kn)?;
        let unit = |field: &str, v: f64| -> Result<(), SceneError> {
            if v.is_finite() && v > 0.0 && v <= 1.0 {
                Ok(())
            } else {
                Err(range(file, field, num(v), "(0, 1]"))
            }
        };
        unit("contact.en", self.en)?;
        if let Some(et) = self.et {
            unit("contact.et", et)?;
        }
        if let Some(r) = self.kt_over_kn {
            if !(r.is_finite() && (0.0..=10.0).contains(&r)) {
                return Err(range(file, "contact.kt_over_kn", r, "[0, 10]"));
            }
        }
        friction(file, "contact.mu", self.mu)?;
        if self.normal == NormalForce::Hertz && self.en != 1.0 {
            return Err(range(
                file,
                "contact.en",
                num(self.en),
                "1 with contact.normal = \"hertz\" (the Hertzian spring is undamped: a constant dashpot on it gives a restitution that depends on the impact speed, not e_n)",
            ));
        }
        Ok(())
    }

    /// The stiffness of a linear spring that the derived quantities use (t_c, dt, the default
    /// k_t, the unit scales): k_n for the linear spring, k_n d^(1/2) for the Hertzian one
    /// ([`NormalForce::Hertz`]) of particles of diameter `d`.
    pub fn linear_stiffness(&self, d: f64) -> f64 {
        match self.normal {
            NormalForce::Linear => self.kn,
            NormalForce::Hertz => self.kn * d.sqrt(),
        }
    }
}

impl Integration {
    /// Check the time step, the skin and the thread count.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        if !(self.dt_over_tc.is_finite()
            && self.dt_over_tc > 0.0
            && self.dt_over_tc <= DT_OVER_TC_MAX)
        {
            return Err(range(
                file,
                "integration.dt_over_tc",
                self.dt_over_tc,
                &format!(
                    "(0, {DT_OVER_TC_MAX}] (stability limit of velocity Verlet for a dense contact network; the pair oscillator alone is unstable above 2/pi = 0.64)"
                ),
            ));
        }
        if !(self.skin.is_finite() && self.skin > 0.0 && self.skin <= 2.0) {
            return Err(range(file, "integration.skin", self.skin, "(0, 2] (in d)"));
        }
        if self.threads == 0 || self.threads > 256 {
            return Err(range(
                file,
                "integration.threads",
                self.threads,
                "1 ..= 256",
            ));
        }
        Ok(())
    }
}

impl Preparation {
    /// Check the volume fractions (the preparation compresses), the friction and the stages'
    /// durations and thresholds.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        volume_fraction(file, "preparation.nu0", self.nu0)?;
        volume_fraction(file, "preparation.nu", self.nu)?;
        if self.nu0 > self.nu {
            return Err(range(
                file,
                "preparation.nu0",
                self.nu0,
                &format!(
                    "<= preparation.nu = {} (the preparation compresses)",
                    self.nu
                ),
            ));
        }
        friction(file, "preparation.mu0", self.mu0)?;
        nonneg(file, "preparation.gas_temperature", self.gas_temperature)?;
        nonneg(file, "preparation.gas_time", self.gas_time)?;
        nonneg(file, "preparation.compression_time", self.compression_time)?;
        nonneg(
            file,
            "preparation.background_damping",
            self.background_damping,
        )?;
        pos(file, "preparation.ke_threshold", self.ke_threshold)?;
        nonneg(file, "preparation.max_relax_time", self.max_relax_time)
    }
}

impl Shear {
    /// Check the rate, the strain, the windows and sampling, and the walls' sizes.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        if !(self.rate.is_finite() && self.rate >= 0.0 && self.rate <= 1.0) {
            return Err(range(
                file,
                "shear.rate",
                num(self.rate),
                "[0, 1] (dimensionless gamma_dot*)",
            ));
        }
        if !(self.strain.is_finite() && self.strain >= 0.0 && self.strain <= 1000.0) {
            return Err(range(file, "shear.strain", num(self.strain), "[0, 1000]"));
        }
        pos(file, "shear.window", self.window)?;
        if let Some(si) = self.sample_interval {
            if !(si.is_finite() && si > 0.0 && si <= self.window) {
                return Err(range(
                    file,
                    "shear.sample_interval",
                    si,
                    &format!("(0, shear.window = {}]", self.window),
                ));
            }
        }
        pos(file, "shear.wall_thickness", self.wall_thickness)?;
        nonneg(file, "shear.wall_exclusion", self.wall_exclusion)
    }
}

impl Output {
    /// Check the dump interval.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        nonneg(file, "output.dump_interval", self.dump_interval)
    }
}

/// The refusal of a scene file that sets deliberate faults.
fn faults_refused(file: &str) -> SceneError {
    range(
        file,
        "faults",
        "a [faults] section",
        "no such section: deliberate physics errors are injected only by `granshear gate --inject` and by tests, never from a scene file",
    )
}

impl Scene {
    /// Read, parse and validate a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Scene::from_toml_str(&text, &file)
    }

    /// Parse and validate scene TOML; `file` is only used in error messages. A `[faults]`
    /// section is refused ([`Scene::inject_faults`] is the only way to set them).
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scene, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let has_faults = toml::from_str::<toml::Table>(text)
                .map(|t| t.contains_key("faults"))
                .unwrap_or(false);
            if has_faults {
                faults_refused(file)
            } else {
                SceneError::Parse {
                    file: file.to_string(),
                    message: e.to_string().trim_end().to_string(),
                }
            }
        })?;
        scene.validate(file)?;
        Ok(scene)
    }

    /// The deliberate physics errors set on this scene (none unless
    /// [`Scene::inject_faults`] set them).
    pub fn faults(&self) -> Faults {
        self.faults
    }

    /// Set deliberate physics errors, to prove that the gate catches them: for the gate's
    /// `--inject` and for tests only. The scene then hashes differently from the correct one,
    /// its runs say so in a note of `run.json`, and no peer runs it.
    pub fn inject_faults(&mut self, faults: Faults) {
        self.faults = faults;
    }

    /// Check every field against its allowed range: each part ([`Particles`], [`Contact`],
    /// [`Integration`], [`Preparation`], [`Shear`], [`Output`]) its own fields, then what
    /// depends on several parts (the box against the count, the stages' step counts, the walls).
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
        {
            return Err(range(
                file,
                "name",
                format!("{:?}", self.name),
                "a non-empty name of letters, digits, '_', '-', '.'",
            ));
        }
        self.particles.validate(file)?;
        self.contact.validate(file)?;
        self.integration.validate(file)?;
        self.preparation.validate(file)?;
        self.shear.validate(file)?;
        self.output.validate(file)?;
        let (i, p, s) = (&self.integration, &self.preparation, &self.shear);
        // Box large enough for N: a cell list needs at least 3 cells of edge >= d + skin along
        // every axis, so that no particle interacts with two images of the same particle.
        let d = self.particles.diameter;
        let l = self.box_edge(p.nu);
        let need = 3.0 * d * (1.0 + i.skin);
        if l < need {
            return Err(range(
                file,
                "particles.count",
                self.particles.count,
                &format!(
                    "a count that gives a box edge L >= 3 (d + skin) = {need:.3} at nu = {}; this count gives L = {l:.3}",
                    p.nu
                ),
            ));
        }
        self.validate_step_counts(file)?;
        if s.driver == Driver::Walls {
            let need_w = 2.0 * (s.wall_thickness + s.wall_exclusion) * d + d;
            if l < need_w {
                return Err(range(
                    file,
                    "particles.count",
                    self.particles.count,
                    &format!("a count that gives L >= 2 (wall_thickness + wall_exclusion) d + d = {need_w:.3} for the walls driver; this count gives L = {l:.3}"),
                ));
            }
        }
        Ok(())
    }

    /// Every stage must end in at most [`MAX_STAGE_STEPS`] steps, and the series and dump must
    /// fit in memory ([`MAX_SAMPLES`], [`MAX_DUMP_ROWS`]): a scene that passes finishes.
    fn validate_step_counts(&self, file: &str) -> Result<(), SceneError> {
        let d = self.derived();
        let t = self.scales().time;
        let max = MAX_STAGE_STEPS as f64;
        let s = &self.shear;
        let p = &self.preparation;
        let steps_of = |duration: f64| duration * t / d.dt;
        for (field, v) in [
            ("preparation.gas_time", p.gas_time),
            ("preparation.compression_time", p.compression_time),
            ("preparation.max_relax_time", p.max_relax_time),
        ] {
            let n = steps_of(v);
            if n.is_nan() || n > max {
                return Err(range(
                    file,
                    field,
                    num(v),
                    &format!(
                        "[0, {:.4e}] t* (at most {MAX_STAGE_STEPS:.0e} steps per stage at dt = {:.4e} t*; this value gives {n:.3e} steps)",
                        max * d.dt / t,
                        d.dt / t
                    ),
                ));
            }
        }
        let shear_steps = if d.rate > 0.0 {
            s.strain / (d.rate * d.dt)
        } else {
            s.strain * 1e3
        };
        if shear_steps.is_nan() || shear_steps > max {
            return Err(range(
                file,
                "shear.rate",
                num(s.rate),
                &format!(
                    "[{:.4e}, 1] with shear.strain = {} (at most {MAX_STAGE_STEPS:.0e} shear steps at dt = {:.4e} t*; this rate gives {shear_steps:.3e} steps)",
                    s.strain / (max * d.dt / t),
                    s.strain,
                    d.dt / t
                ),
            ));
        }
        let samples = d.shear_steps as f64 / d.sample_every as f64;
        if samples > MAX_SAMPLES as f64 {
            return Err(range(
                file,
                "shear.sample_interval",
                num(d.sample_interval),
                &format!(
                    "a sample interval that gives at most {MAX_SAMPLES:.0e} samples over shear.strain = {}; this one gives {samples:.3e}",
                    s.strain
                ),
            ));
        }
        let dump = self.output.dump_interval;
        if dump > 0.0 {
            let rows = (s.strain / dump).ceil() * self.particles.count as f64;
            if rows > MAX_DUMP_ROWS as f64 {
                return Err(range(
                    file,
                    "output.dump_interval",
                    num(dump),
                    &format!(
                        "0 (no dump) or an interval that gives at most {MAX_DUMP_ROWS:.0e} particle rows ({} particles) over shear.strain = {}; this one gives {rows:.3e}",
                        self.particles.count, s.strain
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Box edge for volume fraction `nu`: L = (N pi d^3 / (6 nu))^(1/3).
    pub fn box_edge(&self, nu: f64) -> f64 {
        let d = self.particles.diameter;
        (self.particles.count as f64 * PI * d * d * d / (6.0 * nu)).cbrt()
    }

    /// Tangential restitution in use (defaults to e_n).
    pub fn et(&self) -> f64 {
        self.contact.et.unwrap_or(self.contact.en)
    }

    /// The paper's unit scales for this scene.
    pub fn scales(&self) -> Scales {
        let d = self.particles.diameter;
        let rho = self.particles.density;
        let kn = self.contact.linear_stiffness(d);
        let time = (rho * d * d * d / kn).sqrt();
        Scales {
            length: d,
            time,
            mass: rho * d * d * d,
            velocity: d / time,
            stress: kn / d,
            temperature: kn / (rho * d),
            energy: kn * d * d,
        }
    }

    /// Derived parameters (paper, eq. 1 and section 2).
    pub fn derived(&self) -> Derived {
        let d = self.particles.diameter;
        let mass = self.particles.density * PI * d * d * d / 6.0;
        let meff = 0.5 * mass;
        // the linear spring's k_n (for the Hertzian spring, its stiffness at an overlap of d)
        let kn = self.contact.linear_stiffness(d);
        let en = self.contact.en;
        let et = self.et();
        let ln2 = |e: f64| if e >= 1.0 { 0.0 } else { e.ln().powi(2) };
        let kt = match self.contact.kt_over_kn {
            Some(r) => r * kn,
            None => {
                let ratio = if self.faults.kt_default_one_third {
                    1.0 / 3.0
                } else {
                    2.0 / 7.0
                };
                ratio * kn * (PI * PI + ln2(et)) / (PI * PI + ln2(en))
            }
        };
        let gamma_n = dashpot_for_restitution(meff, kn, en);
        // Tangential oscillator of a sticking contact between solid spheres has mass (2/7) m_eff.
        let gamma_t = if self.contact.tangential_damping {
            dashpot_for_restitution(2.0 / 7.0 * meff, kt, et)
        } else {
            0.0
        };
        let tc = contact_duration(meff, kn, en);
        let dt = self.integration.dt_over_tc * tc;
        let scales = self.scales();
        let rate = self.shear.rate / scales.time;
        let sample_interval = self
            .shear
            .sample_interval
            .unwrap_or(self.shear.window / 10.0);
        let (shear_steps, sample_every) = if rate > 0.0 {
            let steps = (self.shear.strain / (rate * dt)).ceil() as u64;
            let every = ((sample_interval / (rate * dt)).round() as u64).max(1);
            (steps, every)
        } else {
            // No shear: `strain` is read as a duration in units of the sample interval.
            let steps = (self.shear.strain * 1e3).ceil() as u64;
            (steps, ((sample_interval * 1e3).round() as u64).max(1))
        };
        Derived {
            mass,
            inertia: mass * d * d / 10.0,
            meff,
            kt,
            gamma_n,
            gamma_t,
            tc,
            dt,
            l0: self.box_edge(self.preparation.nu0),
            l: self.box_edge(self.preparation.nu),
            rate,
            sample_interval,
            shear_steps,
            sample_every,
        }
    }

    /// Canonical TOML of the resolved scene (all defaults filled in).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene always serialises")
    }

    /// Hash of the resolved scene (SHA-256 of its canonical JSON), first 16 hex digits.
    pub fn hash(&self) -> String {
        let json = serde_json::to_vec(self).expect("a scene always serialises");
        granshear_series::sha256_hex(&json)[..16].to_string()
    }

    /// Hash of only what determines the prepared specimen (particles, contact law, integration,
    /// preparation, seed): shear runs at different rates share a prepared specimen.
    pub fn preparation_hash(&self) -> String {
        let key = serde_json::json!({
            "seed": self.seed,
            "particles": self.particles,
            "contact": self.contact,
            "integration": self.integration,
            "preparation": self.preparation,
            "faults": self.faults,
        });
        granshear_series::sha256_hex(key.to_string().as_bytes())[..16].to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = r#"
name = "t"
[particles]
count = 500
[preparation]
nu0 = 0.5
mu0 = 0.0
nu = 0.6
[shear]
rate = 1e-3
strain = 0.1
"#;

    #[test]
    fn paper_numbers() {
        let s = Scene::from_toml_str(MIN, "t.toml").unwrap();
        let d = s.derived();
        // values worked out by hand in ../shared/notes/peers.md (d = rho = kn = 1, e = 0.7)
        assert!((d.meff - PI / 12.0).abs() < 1e-15);
        assert!((d.tc - 1.6178).abs() < 1e-4, "tc {}", d.tc);
        assert!((d.gamma_n - 0.11544).abs() < 1e-5, "gn {}", d.gamma_n);
        assert!((d.kt - 2.0 / 7.0).abs() < 1e-15);
        assert!((d.gamma_t - 0.032983).abs() < 1e-6, "gt {}", d.gamma_t);
        assert!((d.dt - 0.032356).abs() < 1e-5);
    }

    fn err_of(text: &str) -> SceneError {
        Scene::from_toml_str(text, "bad.toml").unwrap_err()
    }

    #[test]
    fn bad_input_names_field_value_and_range() {
        let e = err_of(&MIN.replace("nu = 0.6", "nu = 0.8"));
        assert_eq!(e.field(), Some("preparation.nu"));
        assert!(e.to_string().contains("0.8") && e.to_string().contains("(0, 0.74)"));
        let e = err_of(&MIN.replace("[shear]", "[contact]\nen = 1.5\n[shear]"));
        assert_eq!(e.field(), Some("contact.en"));
        let e = err_of(&MIN.replace("[shear]", "[contact]\nkn = -1\n[shear]"));
        assert_eq!(e.field(), Some("contact.kn"));
        let e = err_of(&MIN.replace("[shear]", "[integration]\ndt_over_tc = 0.5\n[shear]"));
        assert_eq!(e.field(), Some("integration.dt_over_tc"));
        let e = err_of(&MIN.replace("count = 500", "count = 10"));
        assert_eq!(e.field(), Some("particles.count"));
        let e = err_of(&MIN.replace("mu0 = 0.0", "mu0 = 0.0\ncolour = 3"));
        assert!(e.to_string().contains("colour"), "{e}");
    }

    /// A scene whose stages cannot finish is refused with the field, the value and the range.
    #[test]
    fn stages_that_cannot_finish_are_refused() {
        let e = err_of(&MIN.replace("rate = 1e-3", "rate = 1e-300"));
        assert_eq!(e.field(), Some("shear.rate"), "{e}");
        let t = e.to_string();
        assert!(
            t.contains("1e-300") && t.contains("at most 1e9 shear steps"),
            "{t}"
        );
        let e = err_of(&MIN.replace("mu0 = 0.0", "mu0 = 0.0\ngas_time = 1e300"));
        assert_eq!(e.field(), Some("preparation.gas_time"), "{e}");
        assert!(e.to_string().contains("1e300"), "{e}");
        let e = err_of(&MIN.replace("mu0 = 0.0", "mu0 = 0.0\ncompression_time = 1e12"));
        assert_eq!(e.field(), Some("preparation.compression_time"), "{e}");
        let e = err_of(&MIN.replace("[shear]", "[output]\ndump_interval = 1e-9\n[shear]"));
        assert_eq!(e.field(), Some("output.dump_interval"), "{e}");
    }

    /// Faults come from no file: a `[faults]` section is refused naming it, and a serialised
    /// faulted scene does not read back. Set by `inject_faults`, they change both hashes.
    #[test]
    fn faults_are_injected_never_read() {
        let e = err_of(&format!("{MIN}[faults]\nno_tangent_projection = true\n"));
        assert_eq!(e.field(), Some("faults"), "{e}");
        assert!(e.to_string().contains("--inject"), "{e}");
        let clean = Scene::from_toml_str(MIN, "t").unwrap();
        assert!(clean.faults().is_none());
        assert!(!serde_json::to_string(&clean).unwrap().contains("faults"));
        let mut bad = clean.clone();
        bad.inject_faults(Faults {
            no_le_velocity_shift: true,
            ..bad.faults()
        });
        assert!(bad.faults().no_le_velocity_shift && !bad.faults().no_tangent_projection);
        assert_ne!(bad.hash(), clean.hash());
        assert_ne!(bad.preparation_hash(), clean.preparation_hash());
        let json = serde_json::to_string(&bad).unwrap();
        assert!(json.contains("\"faults\""), "{json}");
        let back = serde_json::from_str::<Scene>(&json)
            .unwrap_err()
            .to_string();
        assert!(back.contains("faults"), "{back}");
        assert!(toml::from_str::<Scene>(&bad.to_toml()).is_err());
        // the correct scene reads back as it was
        let back: Scene = serde_json::from_str(&serde_json::to_string(&clean).unwrap()).unwrap();
        assert_eq!(back, clean);
        // the k_t default 1/3 instead of 2/7, where kt_over_kn is unset only
        let mut third = clean.clone();
        third.inject_faults(Faults {
            kt_default_one_third: true,
            ..third.faults()
        });
        let (kt, kt3) = (clean.derived().kt, third.derived().kt);
        assert!((kt3 / kt - 7.0 / 6.0).abs() < 1e-15, "{kt} {kt3}");
        third.contact.kt_over_kn = Some(0.25);
        assert_eq!(third.derived().kt, 0.25 * third.contact.kn);
    }

    /// `contact.normal`: "linear" is the default and leaves the resolved scene (and its hash)
    /// as before; "hertz" is in the resolved scene, changes the hash, and needs e_n = 1; any
    /// other value is refused naming the field, the value and the allowed ones.
    #[test]
    fn normal_force_field() {
        let with = |line: &str| MIN.replace("[shear]", &format!("[contact]\n{line}\n[shear]"));
        let base = Scene::from_toml_str(MIN, "t").unwrap();
        let lin = Scene::from_toml_str(&with("normal = \"linear\""), "t").unwrap();
        assert_eq!(lin, base);
        assert_eq!(lin.hash(), base.hash());
        assert!(!lin.to_toml().contains("\nnormal ="));
        let hz = Scene::from_toml_str(&with("normal = \"hertz\"\nen = 1.0"), "t").unwrap();
        assert_eq!(hz.contact.normal, NormalForce::Hertz);
        assert!(serde_json::to_string(&hz)
            .unwrap()
            .contains("\"normal\":\"hertz\""));
        assert_eq!(Scene::from_toml_str(&hz.to_toml(), "t").unwrap(), hz);
        let el = Scene::from_toml_str(&with("en = 1.0"), "t").unwrap();
        assert_ne!(hz.hash(), el.hash());
        assert_ne!(hz.preparation_hash(), el.preparation_hash());
        // d = 1: the derived quantities are the linear spring's of the same k_n
        assert_eq!(hz.derived(), el.derived());
        let e = err_of(&with("normal = \"hertz\""));
        assert_eq!(e.field(), Some("contact.en"), "{e}");
        assert!(
            e.to_string().contains("0.7") && e.to_string().contains("hertz"),
            "{e}"
        );
        let e = err_of(&with("normal = \"hertzian\"")).to_string();
        for frag in ["contact.normal", "\"hertzian\"", "\"linear\"", "\"hertz\""] {
            assert!(e.contains(frag), "{frag}: {e}");
        }
        // with d = 2, the linear stiffness is k_n sqrt(2)
        let big = Scene::from_toml_str(
            &with("normal = \"hertz\"\nen = 1.0")
                .replace("count = 500", "count = 500\ndiameter = 2.0"),
            "t",
        )
        .unwrap();
        assert_eq!(big.contact.linear_stiffness(2.0), 2f64.sqrt());
        assert_eq!(big.scales().stress, 2f64.sqrt() / 2.0);
    }

    #[test]
    fn hash_is_stable_and_sensitive() {
        let a = Scene::from_toml_str(MIN, "a").unwrap();
        let mut b = a.clone();
        assert_eq!(a.hash(), b.hash());
        b.shear.rate = 2e-3;
        assert_ne!(a.hash(), b.hash());
        assert_eq!(a.preparation_hash(), b.preparation_hash());
    }
}
