//! **LAMMPS** as a peer (`lmp`, tested: 29 Sep 2021 - Update 2, Debian): `gran/hooke/history`,
//! both shear drivers (Lees-Edwards by a tilted box under `fix deform ... remap v`, and frozen
//! wall layers), MPI by `mpirun -np`. Its deck is the LAMMPS dialect of the family generator
//! ([`crate::deck::lammps_family_script`]), its conventions are checked in
//! [`crate::units::lammps_conventions`], its log is read by [`crate::log::parse_log`].

use crate::deck::{lammps_family_deck, lammps_family_script, Deck, Dialect, Start, StartMode};
use crate::log::ParsedLog;
use crate::peer::{Capabilities, Peer};
use crate::PeerError;
use granshear_scene::{CoulombNormal, Driver, Scene, SlidingRule};
use std::path::Path;
use std::process::Command;

/// The LAMMPS peer.
#[derive(Debug, Clone, Copy)]
pub struct Lammps;

impl Peer for Lammps {
    fn name(&self) -> &'static str {
        "lammps"
    }
    fn default_binary(&self) -> &'static str {
        "lmp"
    }
    fn env_var(&self) -> &'static str {
        "GRANSHEAR_LAMMPS"
    }
    fn install_hint(&self) -> &'static str {
        "apt-get install -y lammps"
    }
    fn probe_version(&self, program: &Path) -> Option<String> {
        crate::run::lammps_family_version(program)
    }
    fn capabilities(&self) -> Capabilities {
        Capabilities {
            drivers: &[Driver::LeesEdwards, Driver::Walls],
            sliding: &[SlidingRule::SpringAndDashpot],
            coulomb_normal: &[CoulombNormal::Total],
            tangential_dashpot: true,
            mpi: true,
        }
    }
    fn check_scene(&self, scene: &Scene) -> Result<(), PeerError> {
        crate::units::lammps_conventions(scene)
    }
    fn input_script(&self, scene: &Scene, mode: StartMode) -> Result<String, PeerError> {
        lammps_family_script(scene, Dialect::Lammps, mode)
    }
    fn deck(&self, scene: &Scene, start: Start<'_>) -> Result<Deck, PeerError> {
        lammps_family_deck(scene, Dialect::Lammps, start)
    }
    fn log_name(&self) -> &'static str {
        "log.lammps"
    }
    fn command(&self, program: &Path, ranks: usize) -> Command {
        crate::run::lammps_family_command(program, ranks, self.log_name())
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
        crate::units::check_lammps_family_import(
            scene,
            crate::Code::Lammps,
            "LAMMPS (",
            path,
            &echoed,
        )
    }
}
