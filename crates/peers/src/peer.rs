//! **The peer abstraction**: what granshear needs from an external DEM program, as the trait
//! [`Peer`], and the [`crate::registry`] of the programs it knows. Everything outside this crate (the
//! `deck`, `external` and `import` commands, suite files, the suite's backend) names a peer by its
//! [`Code`], a handle found in the registry by name ([`by_name`]), and reaches the program only
//! through the trait.
//!
//! ## Adding a peer
//! Write one module `crates/peers/src/NAME.rs` with a unit struct implementing [`Peer`], declare it
//! in `lib.rs` (`pub mod NAME;`) and add it to [`crate::registry`]. Its unit and convention conversions go
//! into [`crate::units`] (the only place for them); the module's trait methods call them. The
//! shared machinery then does the rest: [`crate::run::run_external`] writes the deck, starts the
//! program with [`Peer::command`] in a process group of its own under a time limit
//! ([`crate::launch`]), follows and parses its output with [`Peer::parse_output`] and writes
//! `series.csv` and `run.json`; `granshear import` parses a user's own output the same way; the
//! golden-deck test (`crates/peers/src/golden.rs`) asks for the new peer's decks of every shipped
//! scene (bless them with `GRANSHEAR_BLESS=1`).

use crate::deck::{Deck, Start, StartMode, DATA_NAME, INPUT_NAME};
use crate::log::ParsedLog;
use crate::PeerError;
use granshear_scene::{CoulombNormal, Driver, Scene, SlidingRule};
use std::path::Path;
use std::process::Command;

/// What a peer program can run, declared once per peer. [`Code::check`] refuses a scene outside
/// it (after the peer's own, more specific [`Peer::check_scene`]), and a multi-rank run of a peer
/// without MPI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    /// Shear drivers the deck can express.
    pub drivers: &'static [Driver],
    /// Sliding rules of the tangential spring the program implements.
    pub sliding: &'static [SlidingRule],
    /// Normal force the Coulomb cap is taken from.
    pub coulomb_normal: &'static [CoulombNormal],
    /// Whether the contact law has a tangential dashpot (a scene with
    /// `contact.tangential_damping = true` needs it).
    pub tangential_dashpot: bool,
    /// Whether the program runs one deck on several MPI ranks (`--ranks`).
    pub mpi: bool,
}

/// An external DEM program granshear generates input for, runs and reads back.
///
/// An implementer provides, for one program:
/// * **identity**: [`name`](Peer::name) (the `--code` value, run.json `code`, directory names),
///   the executable looked up on PATH ([`default_binary`](Peer::default_binary)) unless the
///   environment variable [`env_var`](Peer::env_var) names one, and an
///   [`install_hint`](Peer::install_hint);
/// * **version probe**: [`probe_version`](Peer::probe_version), bounded in time (use
///   [`crate::launch::capture_stdout`]);
/// * **capabilities** ([`Capabilities`]) and [`check_scene`](Peer::check_scene), which refuses a
///   scene whose conventions the program cannot reproduce with a [`PeerError::Convention`] naming
///   the field, the value and what the program does (the checks live in [`crate::units`]);
/// * **deck generation**: [`input_script`](Peer::input_script), the script text for a scene and
///   start mode alone (golden files are made of it: no particle data in it), and
///   [`deck`](Peer::deck), the script plus the data file holding the start state; the file names
///   are [`input_name`](Peer::input_name) and [`data_name`](Peer::data_name);
/// * **run**: [`command`](Peer::command), the command line that runs the deck written in the
///   current directory on `ranks` MPI ranks and writes [`log_name`](Peer::log_name); starting,
///   time limits, process groups and signals are the shared runner's ([`crate::run`]);
/// * **output parsing**: [`parse_output`](Peer::parse_output), the text of `log_name` into
///   samples in the series format (dimensionless, the scalings of `granshear-series`, T* about
///   the streaming profile u(z) = rate (z - L/2) e_x), tolerating a file still being written;
/// * optionally **import** of a user's own output ([`check_import`](Peer::check_import); the
///   default refuses).
pub trait Peer: Send + Sync + 'static {
    /// Lower-case name: `--code NAME`, run.json `code`.
    fn name(&self) -> &'static str;
    /// Executable looked up on PATH when [`Peer::env_var`] is not set.
    fn default_binary(&self) -> &'static str;
    /// Environment variable naming the executable.
    fn env_var(&self) -> &'static str;
    /// How to install it (Debian/Ubuntu).
    fn install_hint(&self) -> &'static str;
    /// Version banner of the installed `program`, or None when it does not answer in time.
    fn probe_version(&self, program: &Path) -> Option<String>;
    /// What the program can run.
    fn capabilities(&self) -> Capabilities;
    /// Refuse a scene the program cannot run as granshear does (delegates to [`crate::units`]).
    fn check_scene(&self, scene: &Scene) -> Result<(), PeerError>;
    /// The input script for `scene` from `mode` (depends on nothing else).
    fn input_script(&self, scene: &Scene, mode: StartMode) -> Result<String, PeerError>;
    /// Input script and data file for `scene` from `start`.
    fn deck(&self, scene: &Scene, start: Start<'_>) -> Result<Deck, PeerError>;
    /// File name of the input script in a deck directory.
    fn input_name(&self) -> &'static str {
        INPUT_NAME
    }
    /// File name of the data file in a deck directory.
    fn data_name(&self) -> &'static str {
        DATA_NAME
    }
    /// Particle-steps per second the program is assumed to reach at least when a run's time
    /// limit is derived ([`crate::run::time_limit_at`]).
    fn conservative_particle_steps_per_s(&self) -> f64 {
        crate::run::CONSERVATIVE_PARTICLE_STEPS_PER_S
    }
    /// The output file the run writes and [`Peer::parse_output`] reads.
    fn log_name(&self) -> &'static str;
    /// Command running the deck in its directory (the caller sets the directory, stdio and
    /// environment); `ranks` > 1 only when [`Capabilities::mpi`].
    fn command(&self, program: &Path, ranks: usize) -> Command;
    /// Samples of the shear run read from the output text (`dt`, `rate` dimensionless: t = step
    /// dt, strain = rate t); `finished`: the program has exited (else a half-written last line
    /// is not an error).
    fn parse_output(
        &self,
        path: &Path,
        text: &str,
        dt: f64,
        rate: f64,
        finished: bool,
    ) -> ParsedLog;
    /// For `granshear import`: refuse an output file `text` (read from `path`) that is not this
    /// program's run of `scene` in the conventions [`Peer::parse_output`] reads (another
    /// program, another scene or seed, other units, missing columns), naming the line and the
    /// setting; the conventions are checked in [`crate::units`]. The default refuses every
    /// import.
    fn check_import(&self, scene: &Scene, path: &Path, text: &str) -> Result<(), PeerError> {
        let _ = (scene, text);
        Err(PeerError::Input(format!(
            "{}: importing {} output is not supported",
            path.display(),
            self.name()
        )))
    }
}

/// The registered peer called `name`, or an error listing the registered names.
pub fn by_name(name: &str) -> Result<Code, PeerError> {
    Code::from_name(name).ok_or_else(|| {
        PeerError::Input(format!(
            "unknown code `{name}`: the registered peers are {}",
            names()
        ))
    })
}

/// The registered peers' names, comma-separated.
pub fn names() -> String {
    crate::registry()
        .iter()
        .map(|p| p.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// A registered peer program, by name: a cheap copyable handle that dereferences to its
/// [`Peer`] (`code.log_name()`, `code.deck(..)`). Made only from the registry ([`by_name`],
/// [`Code::from_name`], [`Code::all`]) or the constants of the built-in peers.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Code(&'static str);

#[allow(non_upper_case_globals)]
impl Code {
    /// LAMMPS ([`crate::lammps`]).
    pub const Lammps: Code = Code("lammps");
    /// LIGGGHTS ([`crate::liggghts`]).
    pub const Liggghts: Code = Code("liggghts");
    /// Yade ([`crate::yade`]).
    pub const Yade: Code = Code("yade");

    /// Every registered peer.
    pub fn all() -> &'static [Code] {
        static ALL: std::sync::OnceLock<Vec<Code>> = std::sync::OnceLock::new();
        ALL.get_or_init(|| crate::registry().iter().map(|p| Code(p.name())).collect())
    }
    /// Name as used in run.json `code`, directory names and the `--code` option.
    pub fn name(self) -> &'static str {
        self.0
    }
    /// The registered peer called `s`.
    pub fn from_name(s: &str) -> Option<Code> {
        Code::all().iter().copied().find(|c| c.0 == s)
    }
    /// Position in the [`crate::registry`] (figures colour codes by it).
    pub fn index(self) -> usize {
        crate::registry()
            .iter()
            .position(|p| p.name() == self.0)
            .unwrap_or(0)
    }
    /// The program behind the handle.
    pub fn peer(self) -> &'static dyn Peer {
        *crate::registry()
            .iter()
            .find(|p| p.name() == self.0)
            .expect("a Code is made only from the registry")
    }
    /// [`Peer::check_scene`], then the scene against the [`Capabilities`].
    pub fn check(self, scene: &Scene) -> Result<(), PeerError> {
        self.check_scene(scene)?;
        let caps = self.capabilities();
        let refuse = |field: &str, value: String, allowed: String| {
            Err(PeerError::Convention {
                code: self,
                field: field.into(),
                value,
                allowed,
            })
        };
        let c = &scene.contact;
        if !caps.drivers.contains(&scene.shear.driver) {
            return refuse(
                "shear.driver",
                format!("{:?}", scene.shear.driver),
                format!("{:?}", caps.drivers),
            );
        }
        if !caps.sliding.contains(&c.sliding) {
            return refuse(
                "contact.sliding",
                format!("{:?}", c.sliding),
                format!("{:?}", caps.sliding),
            );
        }
        if !caps.coulomb_normal.contains(&c.coulomb_normal) {
            return refuse(
                "contact.coulomb_normal",
                format!("{:?}", c.coulomb_normal),
                format!("{:?}", caps.coulomb_normal),
            );
        }
        if c.tangential_damping && !caps.tangential_dashpot {
            return refuse(
                "contact.tangential_damping",
                "true".into(),
                format!("false ({} has no tangential dashpot)", self.name()),
            );
        }
        Ok(())
    }
}

impl std::ops::Deref for Code {
    type Target = dyn Peer;
    fn deref(&self) -> &(dyn Peer + 'static) {
        self.peer()
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0)
    }
}

impl std::fmt::Debug for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0)
    }
}

impl std::str::FromStr for Code {
    type Err = PeerError;
    fn from_str(s: &str) -> Result<Code, PeerError> {
        by_name(s)
    }
}

impl serde::Serialize for Code {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0)
    }
}

impl<'de> serde::Deserialize<'de> for Code {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Code, D::Error> {
        let s = String::deserialize(d)?;
        by_name(&s).map_err(serde::de::Error::custom)
    }
}

/// `--code NAME`: the possible values are the registered peers, so clap's help and its error for
/// an unknown name list them.
impl clap::ValueEnum for Code {
    fn value_variants<'a>() -> &'a [Self] {
        Code::all()
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(driver: &str, sliding: &str, tdamp: bool) -> Scene {
        let count = if driver == "walls" { 2000 } else { 500 };
        Scene::from_toml_str(
            &format!(
                "name = \"caps\"\n[particles]\ncount = {count}\n[contact]\nsliding = \"{sliding}\"\ntangential_damping = {tdamp}\n[preparation]\nnu0 = 0.5\nmu0 = 0.5\nnu = 0.6\n[shear]\nrate = 1e-3\nstrain = 0.05\ndriver = \"{driver}\"\n"
            ),
            "caps.toml",
        )
        .unwrap()
    }

    #[test]
    fn registry_names_are_unique_and_found() {
        let all = Code::all();
        assert_eq!(all.len(), crate::registry().len());
        for (k, c) in all.iter().enumerate() {
            assert_eq!(Code::from_name(c.name()), Some(*c));
            assert_eq!(c.index(), k);
            assert_eq!(c.peer().name(), c.name());
        }
        assert_eq!(Code::from_name("lammps"), Some(Code::Lammps));
        assert_eq!(Code::from_name("liggghts"), Some(Code::Liggghts));
        let e = by_name("gromacs").unwrap_err().to_string();
        assert!(
            e.contains("`gromacs`") && e.contains("lammps, liggghts"),
            "{e}"
        );
    }

    /// The declared capabilities say exactly which driver and sliding rule each peer's own
    /// convention check accepts.
    #[test]
    fn capabilities_agree_with_the_convention_checks() {
        for code in Code::all() {
            let caps = code.capabilities();
            for (driver, d) in [
                ("lees-edwards", Driver::LeesEdwards),
                ("walls", Driver::Walls),
            ] {
                for (sliding, s) in [
                    ("spring-and-dashpot", SlidingRule::SpringAndDashpot),
                    ("spring-only", SlidingRule::SpringOnly),
                ] {
                    for tdamp in [false, true] {
                        let sc = scene(driver, sliding, tdamp);
                        let declared = caps.drivers.contains(&d)
                            && caps.sliding.contains(&s)
                            && (!tdamp || caps.tangential_dashpot);
                        assert_eq!(
                            code.check_scene(&sc).is_ok(),
                            declared,
                            "{code} {driver} {sliding} tdamp {tdamp}"
                        );
                        assert_eq!(code.check(&sc).is_ok(), declared);
                    }
                }
            }
        }
    }
}
