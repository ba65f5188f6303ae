//! **LIGGGHTS** as a peer (`liggghts`, tested: LIGGGHTS-PUBLIC 3.8.0, Debian): `gran model
//! hooke/stiffness` with `tangential history` and absolute dashpots, the walls driver only (the
//! Debian build loses atoms in a tilted box, `crates/peers/PEERS.md`), MPI by `mpirun -np`. Its
//! deck is the LIGGGHTS dialect of the LAMMPS family generator
//! ([`crate::deck::lammps_family_script`]), its conventions are checked in
//! [`crate::units::liggghts_conventions`], its log is read by [`crate::log::parse_log`].

use crate::deck::Dialect;
use crate::lammps_family::LammpsFamily;
use crate::peer::Capabilities;
use granshear_scene::{CoulombNormal, Driver, SlidingRule};

/// The liggghts peer.
pub const LIGGGHTS: LammpsFamily = LammpsFamily {
    name: "liggghts",
    binary: "liggghts",
    env_var: "GRANSHEAR_LIGGGHTS",
    install_hint: "apt-get install -y liggghts",
    capabilities: Capabilities {
        drivers: &[Driver::Walls],
        sliding: &[SlidingRule::SpringOnly],
        coulomb_normal: &[CoulombNormal::Total],
        tangential_dashpot: true,
        mpi: true,
    },
    dialect: Dialect::Liggghts,
    conventions: crate::units::liggghts_conventions,
    log_name: "log.liggghts",
    banner: "LIGGGHTS (",
};
