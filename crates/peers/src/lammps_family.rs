//! The LAMMPS family of peers: one implementation of [`Peer`] for the programs that share the
//! deck generator ([`crate::deck::lammps_family_script`], in a [`Dialect`]), the log parser
//! ([`crate::log::parse_log`]), the version probe, the command line and the import check
//! ([`crate::log::check_lammps_family_import`]). Each program's module ([`crate::lammps`],
//! [`crate::liggghts`]) declares what is its own as a [`LammpsFamily`] value.

use crate::deck::{lammps_family_deck, lammps_family_script, Deck, Dialect, Start, StartMode};
use crate::log::ParsedLog;
use crate::peer::{Capabilities, Peer};
use crate::PeerError;
use granshear_scene::Scene;
use std::path::Path;
use std::process::Command;

/// A program of the LAMMPS family: what differs between LAMMPS and LIGGGHTS.
#[derive(Debug, Clone, Copy)]
pub struct LammpsFamily {
    /// `--code` value and run.json `code`.
    pub name: &'static str,
    /// Executable looked up on PATH.
    pub binary: &'static str,
    /// Environment variable naming the executable.
    pub env_var: &'static str,
    pub install_hint: &'static str,
    pub capabilities: Capabilities,
    /// The generator's dialect for this program.
    pub dialect: Dialect,
    /// The program's convention checks (in [`crate::units`]).
    pub conventions: fn(&Scene) -> Result<(), PeerError>,
    /// The log file the deck's run writes.
    pub log_name: &'static str,
    /// How line 1 of its log starts.
    pub banner: &'static str,
}

impl Peer for LammpsFamily {
    fn name(&self) -> &'static str {
        self.name
    }
    fn default_binary(&self) -> &'static str {
        self.binary
    }
    fn env_var(&self) -> &'static str {
        self.env_var
    }
    fn install_hint(&self) -> &'static str {
        self.install_hint
    }
    fn probe_version(&self, program: &Path) -> Option<String> {
        crate::run::lammps_family_version(program)
    }
    fn capabilities(&self) -> Capabilities {
        self.capabilities
    }
    fn check_scene(&self, scene: &Scene) -> Result<(), PeerError> {
        (self.conventions)(scene)
    }
    fn input_script(&self, scene: &Scene, mode: StartMode) -> Result<String, PeerError> {
        lammps_family_script(scene, self.dialect, mode)
    }
    fn deck(&self, scene: &Scene, start: Start<'_>) -> Result<Deck, PeerError> {
        lammps_family_deck(scene, self.dialect, start)
    }
    fn log_name(&self) -> &'static str {
        self.log_name
    }
    fn command(&self, program: &Path, ranks: usize) -> Command {
        crate::run::lammps_family_command(program, ranks, self.log_name)
    }
    fn parse_output(
        &self,
        path: &Path,
        text: &str,
        dt: f64,
        rate: f64,
        finished: bool,
    ) -> ParsedLog {
        crate::log::parse_log(path, text, dt, rate, finished)
    }
    fn check_import(&self, scene: &Scene, path: &Path, text: &str) -> Result<(), PeerError> {
        let echoed = crate::log::echoed_deck(text);
        crate::log::check_lammps_family_import(scene, self.name, self.banner, path, &echoed)
    }
}
