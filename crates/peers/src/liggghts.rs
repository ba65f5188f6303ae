//! **LIGGGHTS** as a peer (`liggghts`, tested: LIGGGHTS-PUBLIC 3.8.0, Debian): `gran model
//! hooke/stiffness` with `tangential history` and absolute dashpots, the walls driver only (the
//! Debian build loses atoms in a tilted box, `crates/peers/PEERS.md`), MPI by `mpirun -np`. Its
//! deck is the LIGGGHTS dialect of the LAMMPS family generator
//! ([`crate::deck::lammps_family_script`]), its conventions are checked in
//! [`crate::units::liggghts_conventions`], its log is read by [`crate::log::parse_log`].

use crate::deck::{lammps_family_deck, lammps_family_script, Deck, Dialect, Start, StartMode};
use crate::log::ParsedLog;
use crate::peer::{Capabilities, Peer};
use crate::PeerError;
use granshear_scene::{CoulombNormal, Driver, Scene, SlidingRule};
use std::path::Path;
use std::process::Command;

/// The LIGGGHTS peer.
#[derive(Debug, Clone, Copy)]
pub struct Liggghts;

impl Peer for Liggghts {
    fn name(&self) -> &'static str {
        "liggghts"
    }
    fn default_binary(&self) -> &'static str {
        "liggghts"
    }
    fn env_var(&self) -> &'static str {
        "GRANSHEAR_LIGGGHTS"
    }
    fn install_hint(&self) -> &'static str {
        "apt-get install -y liggghts"
    }
    fn probe_version(&self, program: &Path) -> Option<String> {
        crate::run::lammps_family_version(program)
    }
    fn capabilities(&self) -> Capabilities {
        Capabilities {
            drivers: &[Driver::Walls],
            sliding: &[SlidingRule::SpringOnly],
            coulomb_normal: &[CoulombNormal::Total],
            tangential_dashpot: true,
            mpi: true,
        }
    }
    fn check_scene(&self, scene: &Scene) -> Result<(), PeerError> {
        crate::units::liggghts_conventions(scene)
    }
    fn input_script(&self, scene: &Scene, mode: StartMode) -> Result<String, PeerError> {
        lammps_family_script(scene, Dialect::Liggghts, mode)
    }
    fn deck(&self, scene: &Scene, start: Start<'_>) -> Result<Deck, PeerError> {
        lammps_family_deck(scene, Dialect::Liggghts, start)
    }
    fn log_name(&self) -> &'static str {
        "log.liggghts"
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
            crate::Code::Liggghts,
            "LIGGGHTS (",
            path,
            &echoed,
        )
    }
}
