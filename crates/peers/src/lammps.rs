//! **LAMMPS** as a peer (`lmp`, tested: 29 Sep 2021 - Update 2, Debian): `gran/hooke/history`,
//! both shear drivers (Lees-Edwards by a tilted box under `fix deform ... remap v`, and frozen
//! wall layers), MPI by `mpirun -np`. Its deck is the LAMMPS dialect of the family generator
//! ([`crate::deck::lammps_family_script`]), its conventions are checked in
//! [`crate::units::lammps_conventions`], its log is read by [`crate::log::parse_log`].

use crate::deck::Dialect;
use crate::lammps_family::LammpsFamily;
use crate::peer::Capabilities;
use granshear_scene::{CoulombNormal, Driver, SlidingRule};

/// The lammps peer.
pub const LAMMPS: LammpsFamily = LammpsFamily {
    name: "lammps",
    binary: "lmp",
    env_var: "GRANSHEAR_LAMMPS",
    install_hint: "apt-get install -y lammps",
    capabilities: Capabilities {
        drivers: &[Driver::LeesEdwards, Driver::Walls],
        sliding: &[SlidingRule::SpringAndDashpot],
        coulomb_normal: &[CoulombNormal::Total],
        tangential_dashpot: true,
        mpi: true,
    },
    dialect: Dialect::Lammps,
    conventions: crate::units::lammps_conventions,
    log_name: "log.lammps",
    banner: "LAMMPS (",
};
