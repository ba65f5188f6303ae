//! **Deck generation**: the LAMMPS or LIGGGHTS input script that runs a granshear scene's protocol
//! with the scene's parameters, plus the data file with its initial state ([`crate::data`]).
//!
//! The input script depends only on the scene, the program and the start mode (never on the
//! particle positions, which live in the data file), so the scripts of the shipped scenes are
//! committed as golden files (`decks/lammps/`, `decks/liggghts/`) and any change shows in a diff.
//!
//! Protocols (all numbers dimensionless, `units lj`, see [`crate::units`]):
//! * start [`Start::Specimen`]: the granshear-prepared specimen is sheared directly (its tangential
//!   springs are not transferable and start at zero).
//! * start [`Start::Gas`]: the deck runs the whole preparation itself from the same random gas:
//!   (i) frictionless gas for `gas_time`; (ii) friction mu0 and affine isotropic compression to nu
//!   (`fix deform ... final ... remap x`) over `compression_time`; (iii) `fix viscous` with
//!   b m until the kinetic energy per particle (translational + rotational) is below
//!   `ke_threshold` (checked every [`RELAX_CHECK_STEPS`] steps) or `max_relax_time` has passed.
//! * shear, Lees-Edwards (LAMMPS only): prism box, `fix deform 1 xz erate RATE remap v`, flow x,
//!   gradient z, vorticity y; every particle integrated by `fix nve/sphere`. The box is first
//!   tilted by one step of shear (`change_box all xz delta rate*L*dt`, atoms not remapped): LAMMPS deforms the box at
//!   the end of each step, so without it every force would see the image offset one step late.
//!   A specimen taken mid-shear has a non-zero offset: the data file writes it as the equivalent
//!   tilt in [-L/2, L/2] and the deck says `box tilt large` so that the pre-tilt may pass L/2.
//! * shear, walls: orthogonal box, boundary `p p f`; particles with centre below `wall_thickness`
//!   (above L - `wall_thickness`) form the bottom (top) wall, frozen (`fix move linear`, spins 0)
//!   at -V (+V) along x with V = rate L / 2; measurements over `wall_thickness + wall_exclusion`
//!   < z < L - `wall_thickness - wall_exclusion`. The contact virial there is the sum of the
//!   per-atom halves (`compute stress/atom ... pair`) of the particles inside, the same convention
//!   as granshear's walls-region observables (`crates/engine/src/observe.rs`).
//!
//! The script opens with a parameter block (`parameter_block`): the contact law (kn, kt, the
//! two dashpots in the program's convention), the friction of the stages (mu0, mu), the shear
//! rate, the time step and N as index-style variables, which the script uses as `${NAME}`.
//! Index variables substitute their text verbatim, so the deck runs the same numbers, to the
//! bit, as one with the literals written in (an `equal`-style variable would reformat them); a
//! user edits them there or overrides one with `-var NAME VALUE`. Two switches there add a text
//! dump of the shear (`dump_every`) and the prepared state as a data file (`write_prepared`,
//! from the gas). Numbers derived from them (box edge, wall speed, pre-tilt, affine start, step
//! counts) stay literal: the block says to regenerate after changing rate, dt or N.
//!
//! Observables printed by `thermo` every `sample_every` shear steps, in the series format's
//! scaling (crate `granshear-series`): `v_Z` (2C/N from `compute contact/atom`), `v_C` (C),
//! `v_p` and `v_sxx`..`v_syz` (contact virial plus the kinetic part m (v - u)(v - u) / V about the
//! streaming profile u(z) = rate (z - L/2) e_x, compression positive; the symmetric part, the
//! torques giving the half that `compute pressure` and `stress/atom` leave out), `v_T`
//! (<|v - u|^2>/3), `v_ekin` ((kinetic about u + rotational) per particle), `v_ovl` (largest
//! overlap / d over the whole box, walls included) and `v_kep` (lab-frame kinetic energy per particle, used by stage (iii)),
//! then `v_erot` and `v_etr` (rotational energy, `erotate/sphere`, and translational energy about
//! u(z), of the measured particles, per particle of the box: the parser makes the series'
//! `erot_frac` = erot / (etr + erot) of them).
//!
//! Per-contact forces go to a local dump, [`CONTACTS_NAME`], which the parser
//! ([`crate::contacts`]) reduces to the series' `ft_fn` and `sliding` and then deletes: LAMMPS
//! (Lees-Edwards only) `compute pair/local dist force p4` every sample (the centre distance, the
//! signed normal force and the magnitude of the tangential force from the pair style's
//! `single()`), LIGGGHTS `compute pair/gran/local pos id force_tangential history delta`
//! (both particles' positions and ids, the tangential force vector, the stored spring and the
//! overlap) every [`LIGGGHTS_CONTACTS_EVERY`] samples, with the per-atom half-step velocities
//! the step's forces used ([`CONTACT_ATOMS_NAME`]), from which the parser rebuilds the step's
//! normal force and Coulomb test (the local compute re-evaluates the forces at the end of the
//! step, [`crate::contacts`]).

use crate::data::{data_file, num, BoxShape};
use crate::units::{dimless, stages, steps_for, wall_speed, Dimless};
use crate::{Code, PeerError};
use granshear_scene::{Driver, Scene, ShearStart};
use granshear_series::Specimen;

/// Name of the input script in a deck directory.
pub const INPUT_NAME: &str = "in.granshear";
/// Name of the data file in a deck directory.
pub const DATA_NAME: &str = "data.granshear";
/// Line the deck prints just before the shear run: the parser reads the thermo block after it.
pub const SHEAR_MARKER: &str = "GRANSHEAR_SHEAR_BEGIN";
/// Line printed after the shear run.
pub const END_MARKER: &str = "GRANSHEAR_SHEAR_END";
/// Local dump of the per-contact forces of the shear run ([`crate::contacts`]).
pub const CONTACTS_NAME: &str = "contacts.local";
/// Per-atom dump of a LIGGGHTS deck beside [`CONTACTS_NAME`]: id and the half-step velocity
/// v - F dt / (2 m) of the integrated particles (v of the wall particles, and at step 0, where
/// the forces used v), the velocities of the step's force evaluation.
pub const CONTACT_ATOMS_NAME: &str = "contacts.atoms";
/// A LIGGGHTS deck dumps the contacts every this many samples (its dump has fifteen columns
/// per contact, about 55 MB over a quick-tier walls run at this spacing).
pub const LIGGGHTS_CONTACTS_EVERY: u64 = 5;
/// Stage (iii) checks its stop criterion every this many steps.
pub const RELAX_CHECK_STEPS: u64 = 1000;
/// Thermo interval during the preparation stages.
pub const PREP_THERMO_STEPS: u64 = 1000;

/// The dialects of the LAMMPS family: LIGGGHTS is a fork of LAMMPS, and one generator
/// ([`lammps_family_script`]) writes the decks of both, differing where the programs do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    Lammps,
    Liggghts,
}

impl Dialect {
    /// The registered peer speaking this dialect.
    pub fn code(self) -> Code {
        match self {
            Dialect::Lammps => Code::Lammps,
            Dialect::Liggghts => Code::Liggghts,
        }
    }
    /// The dialect of `code`, if it is of the LAMMPS family.
    pub fn of(code: Code) -> Option<Dialect> {
        [Dialect::Lammps, Dialect::Liggghts]
            .into_iter()
            .find(|d| d.code() == code)
    }
}

/// Where the deck starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartMode {
    /// From the random gas of stage (i): the program runs the whole preparation.
    Gas,
    /// From a granshear-prepared specimen: the program only shears.
    Specimen,
}

impl StartMode {
    pub fn name(self) -> &'static str {
        match self {
            StartMode::Gas => "gas",
            StartMode::Specimen => "specimen",
        }
    }
}

/// The initial state a deck starts from.
#[derive(Debug, Clone, Copy)]
pub enum Start<'a> {
    Gas(&'a Specimen),
    Specimen(&'a Specimen),
}

impl Start<'_> {
    pub fn mode(&self) -> StartMode {
        match self {
            Start::Gas(_) => StartMode::Gas,
            Start::Specimen(_) => StartMode::Specimen,
        }
    }
    pub fn specimen(&self) -> &Specimen {
        match self {
            Start::Gas(s) | Start::Specimen(s) => s,
        }
    }
}

/// A generated deck: input script and data file.
#[derive(Debug, Clone, PartialEq)]
pub struct Deck {
    pub code: Code,
    pub mode: StartMode,
    pub input: String,
    pub data: String,
}

impl Deck {
    /// SHA-256 of the input script and data file together (recorded in run.json notes).
    pub fn hash(&self) -> String {
        let mut b = self.input.as_bytes().to_vec();
        b.extend_from_slice(self.data.as_bytes());
        granshear_series::sha256_hex(&b)[..16].to_string()
    }

    /// Write the input script and the data file (`DIR/in.granshear` and `DIR/data.granshear`
    /// for the LAMMPS family: the peer's [`Peer::input_name`](crate::Peer::input_name) and
    /// [`Peer::data_name`](crate::Peer::data_name)) atomically.
    pub fn write(&self, dir: &std::path::Path) -> Result<(), PeerError> {
        granshear_series::atomic_write(&dir.join(self.code.input_name()), self.input.as_bytes())?;
        granshear_series::atomic_write(&dir.join(self.code.data_name()), self.data.as_bytes())?;
        Ok(())
    }
}

/// Generate the deck for `scene` on `code` from `start`.
pub fn generate(scene: &Scene, code: Code, start: Start<'_>) -> Result<Deck, PeerError> {
    code.deck(scene, start)
}

/// [`generate`] for the LAMMPS family: the input script of [`lammps_family_script`] and the data
/// file of [`crate::data`].
pub fn lammps_family_deck(
    scene: &Scene,
    code: Dialect,
    start: Start<'_>,
) -> Result<Deck, PeerError> {
    let sp = start.specimen();
    if sp.len() != scene.particles.count {
        return Err(PeerError::Input(format!(
            "the specimen has {} particles but the scene `{}` asks for particles.count = {}",
            sp.len(),
            scene.name,
            scene.particles.count
        )));
    }
    let input = lammps_family_script(scene, code, start.mode())?;
    let shape = match (code, scene.shear.driver) {
        (Dialect::Lammps, Driver::LeesEdwards) => BoxShape::Prism,
        _ => BoxShape::Orthogonal,
    };
    let data = data_file(
        scene,
        sp,
        shape,
        &format!(
            "granshear {} state of scene {} (scene hash {}), dimensionless units d = rho_p = k_n = 1",
            start.mode().name(),
            scene.name,
            scene.hash()
        ),
    );
    Ok(Deck {
        code: code.code(),
        mode: start.mode(),
        input,
        data,
    })
}

struct W {
    s: String,
}

impl W {
    fn line(&mut self, l: impl AsRef<str>) {
        self.s.push_str(l.as_ref());
        self.s.push('\n');
    }
    fn blank(&mut self) {
        self.s.push('\n');
    }
}

/// The contact law with friction `mu` (a number, or `${mu0}` / `${mu}` of the parameter block);
/// stiffnesses and dashpots come from the parameter block ([`parameter_block`]).
fn pair_lines(w: &mut W, code: Dialect, mu: &str, tdamp: bool, first: bool) {
    match code {
        Dialect::Lammps => {
            w.line(format!(
                "pair_style gran/hooke/history ${{kn}} ${{kt}} ${{gamma_n}} ${{gamma_t}} {mu} {}",
                if tdamp { 1 } else { 0 }
            ));
            w.line("pair_coeff * *");
        }
        Dialect::Liggghts => {
            if first {
                w.line(format!(
                    "pair_style gran model hooke/stiffness tangential history absolute_damping on tangential_damping {}",
                    if tdamp { "on" } else { "off" }
                ));
                w.line("pair_coeff * *");
                w.line("fix gs_kn all property/global kn peratomtypepair 1 ${kn}");
                w.line("fix gs_kt all property/global kt peratomtypepair 1 ${kt}");
                w.line("fix gs_gn all property/global gamman_abs peratomtypepair 1 ${gamma_n}");
                w.line("fix gs_gt all property/global gammat_abs peratomtypepair 1 ${gamma_t}");
            }
            w.line(format!(
                "fix gs_mu all property/global coefficientFriction peratomtypepair 1 {mu}"
            ));
        }
    }
}

/// The deck's parameter block: index-style variables, whose `${NAME}` substitutes the text
/// verbatim (an `equal`-style variable would reformat the number and change the last bits), so
/// the deck runs exactly the numbers written here; `lmp -var NAME VALUE` overrides one.
fn parameter_block(w: &mut W, code: Dialect, scene: &Scene, dl: &Dimless, mode: StartMode) {
    let st = stages(scene);
    let (gn, gt, conv) = match code {
        Dialect::Lammps => (
            dl.gamma_n_lammps,
            dl.gamma_t_lammps,
            "per effective mass (gran/hooke/history), 1/t*",
        ),
        Dialect::Liggghts => (
            dl.gamma_n_abs,
            dl.gamma_t_abs,
            "absolute (absolute_damping on), sqrt(rho_p d^3 k_n)",
        ),
    };
    w.line(
        "# ---- parameters: edit here, or override one with `-var NAME VALUE` on the command line.",
    );
    w.line("#   Index-style variables: ${NAME} substitutes the text as written, so the deck runs exactly");
    w.line("#   these numbers. Derived below from the scene and these values, and not updated when you");
    w.line("#   edit them: the box edge, the wall speed, the one-step pre-tilt, the affine start and the");
    w.line("#   step counts (regenerate with `granshear deck` after changing rate, dt or N).");
    let mut var = |name: &str, value: String, what: &str| {
        w.line(format!(
            "{:<46} # {what}",
            format!("variable {name} index {value}")
        ));
    };
    var("kn", num(dl.kn), "normal spring stiffness k_n");
    var("kt", num(dl.kt), "tangential spring stiffness k_t");
    var("gamma_n", num(gn), &format!("normal dashpot, {conv}"));
    var("gamma_t", num(gt), &format!("tangential dashpot, {conv}"));
    if mode == StartMode::Gas {
        var(
            "mu0",
            num(st.prep),
            "friction of preparation stages (ii) and (iii) (stage (i) is frictionless)",
        );
    }
    var("mu", num(st.shear), "friction of the shear");
    var(
        "rate",
        num(dl.rate),
        "shear rate gamma_dot* (Lees-Edwards erate, streaming profile)",
    );
    var("dt", num(dl.dt), "time step, t*");
    var(
        "N",
        scene.particles.count.to_string(),
        "particles (those of the data file; the averages divide by it)",
    );
    var(
        "dump_every",
        "0".into(),
        "> 0: dump.lammpstrj every this many shear steps (OVITO reads it)",
    );
    if mode == StartMode::Gas {
        var(
            "write_prepared",
            "0".into(),
            "1: write the prepared state to prepared.data before the shear",
        );
    }
    w.blank();
}

/// Geometry of the walls driver, dimensionless.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallGeometry {
    pub l: f64,
    /// Bottom wall: z < `bottom`; top wall: z > `top`.
    pub bottom: f64,
    pub top: f64,
    /// Measurement region `zlo < z < zhi` and its volume.
    pub zlo: f64,
    pub zhi: f64,
    pub volume: f64,
    /// Wall speed V (the top wall moves at +V, the bottom one at -V).
    pub speed: f64,
}

/// The walls driver's geometry for a scene (box edge L at nu).
pub fn wall_geometry(scene: &Scene) -> WallGeometry {
    let dl = dimless(scene);
    let l = dl.l;
    let wt = scene.shear.wall_thickness;
    let ex = scene.shear.wall_exclusion;
    let zlo = wt + ex;
    let zhi = l - wt - ex;
    WallGeometry {
        l,
        bottom: wt,
        top: l - wt,
        zlo,
        zhi,
        volume: l * l * (zhi - zlo),
        speed: wall_speed(scene),
    }
}

/// The input script alone (depends on scene, program and start mode only).
pub fn input_script(scene: &Scene, code: Code, mode: StartMode) -> Result<String, PeerError> {
    code.input_script(scene, mode)
}

/// [`input_script`] for the LAMMPS family, in `code`'s dialect.
pub fn lammps_family_script(
    scene: &Scene,
    code: Dialect,
    mode: StartMode,
) -> Result<String, PeerError> {
    code.code().check(scene)?;
    let dl = dimless(scene);
    let der = scene.derived();
    let st = stages(scene);
    let walls = scene.shear.driver == Driver::Walls;
    let tdamp = scene.contact.tangential_damping;
    let prog = match code {
        Dialect::Lammps => "LAMMPS (tested: 29 Sep 2021 - Update 2)",
        Dialect::Liggghts => "LIGGGHTS-PUBLIC (tested: 3.8.0, Debian)",
    };
    let mut w = W { s: String::new() };
    w.line(format!(
        "# granshear deck for {prog}: scene `{}` (scene hash {}), start from the {}",
        scene.name,
        scene.hash(),
        match mode {
            StartMode::Gas => "random gas (the deck runs the whole preparation)",
            StartMode::Specimen => "granshear-prepared specimen (tangential springs start at zero)",
        }
    ));
    w.line("# Generated by granshear-peers (`granshear deck`): edit the parameters below, or regenerate.");
    w.line("# Units: the paper's dimensionless units d = rho_p = k_n = 1, written as `units lj`;");
    w.line("#   mass = rho_p pi d^3 / 6 = pi/6, pair effective mass pi/12.");
    w.line(format!(
        "# Contact: kn = {}, kt = {}, absolute dashpots gamma_n = {}, gamma_t = {} (e_n = {}, e_t = {}),",
        num(dl.kn),
        num(dl.kt),
        num(dl.gamma_n_abs),
        num(dl.gamma_t_abs),
        num(scene.contact.en),
        num(scene.et())
    ));
    match code {
        Dialect::Lammps => w.line(format!(
            "#   LAMMPS per-effective-mass damping {} and {}; Coulomb cap on the total normal force, spring+dashpot rescaled on sliding.",
            num(dl.gamma_n_lammps),
            num(dl.gamma_t_lammps)
        )),
        Dialect::Liggghts => w.line(
            "#   LIGGGHTS absolute_damping; Coulomb cap on the total normal force, spring alone truncated on sliding.",
        ),
    }
    w.line(format!(
        "# Friction: gas 0, preparation mu0 = {}, shear mu = {}. tc = {}, dt = {} (dt/tc = {}).",
        num(st.prep),
        num(st.shear),
        num(dl.tc),
        num(dl.dt),
        num(scene.integration.dt_over_tc)
    ));
    w.line(format!(
        "# Shear: driver {}, rate {}, strain {}, {} steps, sampled every {} steps (strain {}).",
        if walls { "walls" } else { "lees-edwards" },
        num(dl.rate),
        num(scene.shear.strain),
        der.shear_steps,
        der.sample_every,
        num(der.sample_interval)
    ));
    w.blank();
    parameter_block(&mut w, code, scene, &dl, mode);
    w.line("# ---- system: units, box and particles (the data file), neighbour lists, contact law");
    w.line("units lj");
    w.line("atom_style sphere");
    w.line("atom_modify map array");
    w.line("dimension 3");
    // Walls in specimen mode: read straight into the non-periodic box.
    if walls && mode == StartMode::Specimen {
        w.line("boundary p p f");
    } else {
        w.line("boundary p p p");
    }
    // LAMMPS: its default, Newton's third law across ghost pairs too (each pair once, forces
    // sent back): in serial 11 % fewer pairs and 1.08 times the steps/s of `newton off` on the
    // N = 2000 throughput deck, the same thermo to round-off (reference/perf/PROFILE.md). The throughput bench compares against LAMMPS as a user would run it.
    // LIGGGHTS: `newton off`, as its granular examples; it is not in the throughput bench.
    // Ghost velocities are communicated in both (the dashpots need them).
    match code {
        Dialect::Lammps => {
            w.line("newton on");
            w.line("comm_modify vel yes");
        }
        Dialect::Liggghts => {
            w.line("newton off");
            w.line("communicate single vel yes");
        }
    }
    if code == Dialect::Lammps && !walls {
        // The data file's tilt is the Lees-Edwards offset reduced into [-L/2, L/2]
        // (`data::lammps_tilt`); the one-step pre-tilt below can carry it past L/2, which
        // `change_box` refuses by default ("Triclinic box skew is too large"). `fix deform`
        // still flips the box at L/2 during the run, so this only lets a specimen taken
        // mid-shear start: results are unchanged (bit-identical thermo on a test specimen).
        w.line("box tilt large");
    }
    w.line(format!("read_data {DATA_NAME}"));
    if code == Dialect::Liggghts {
        w.line("hard_particles yes");
    }
    w.line(format!("neighbor {} bin", num(dl.skin)));
    w.line("neigh_modify delay 0 every 1 check yes");
    w.line("timestep ${dt}");
    let first_mu = match mode {
        StartMode::Gas => num(st.gas),
        StartMode::Specimen => "${mu}".to_string(),
    };
    pair_lines(&mut w, code, &first_mu, tdamp, true);
    w.blank();
    w.line("# ---- measurements (see crates/peers/src/deck.rs for the definitions)");
    w.line("variable gs_rate equal 0.0");
    w.line("compute gs_c all contact/atom");
    w.line("compute gs_ke all ke");
    w.line("compute gs_rot all erotate/sphere");
    w.line(format!(
        "variable gs_ux atom vx-v_gs_rate*(z-{})",
        num(0.5 * dl.l)
    ));
    let (mask, mask_end) = if walls { ("(", ")*v_gs_in") } else { ("", "") };
    if walls {
        let g = wall_geometry(scene);
        w.line(format!(
            "variable gs_in atom \"z>{} && z<{}\"",
            num(g.zlo),
            num(g.zhi)
        ));
    }
    for (name, expr) in [
        ("gs_kxx", "mass*v_gs_ux*v_gs_ux"),
        ("gs_kyy", "mass*vy*vy"),
        ("gs_kzz", "mass*vz*vz"),
        ("gs_kxy", "mass*v_gs_ux*vy"),
        ("gs_kxz", "mass*v_gs_ux*vz"),
        ("gs_kyz", "mass*vy*vz"),
        ("gs_u2", "v_gs_ux*v_gs_ux+vy*vy+vz*vz"),
    ] {
        w.line(format!("variable {name} atom {mask}{expr}{mask_end}"));
    }
    if walls {
        match code {
            Dialect::Lammps => w.line("compute gs_sa all stress/atom NULL pair"),
            Dialect::Liggghts => w.line("compute gs_sa all stress/atom pair"),
        }
        w.line("variable gs_cin atom c_gs_c*v_gs_in");
        for (k, c) in ["xx", "yy", "zz", "xy", "xz", "yz"].iter().enumerate() {
            w.line(format!("variable gs_v{c} atom c_gs_sa[{}]*v_gs_in", k + 1));
        }
        // Per-atom torques of the particles inside: they give the half of the off-diagonal
        // virial that `stress/atom` (d_x f_y, d_x f_z, d_y f_z) leaves out, as in the
        // Lees-Edwards branch; per atom the identity needs equal sizes (exact with
        // LIGGGHTS's contact-point lever arm, O(overlap/d) with LAMMPS's).
        w.line("compute gs_tq all property/atom tqx tqy tqz");
        for (k, c) in ["x", "y", "z"].iter().enumerate() {
            w.line(format!("variable gs_t{c} atom c_gs_tq[{}]*v_gs_in", k + 1));
        }
        w.line("compute gs_sum all reduce sum v_gs_cin v_gs_kxx v_gs_kyy v_gs_kzz v_gs_kxy v_gs_kxz v_gs_kyz v_gs_u2 v_gs_in v_gs_vxx v_gs_vyy v_gs_vzz v_gs_vxy v_gs_vxz v_gs_vyz v_gs_tx v_gs_ty v_gs_tz");
        let g = wall_geometry(scene);
        let vm = num(g.volume);
        w.line("variable Z equal c_gs_sum[1]/c_gs_sum[9]");
        w.line("variable C equal c_gs_sum[1]/2");
        // stress/atom is minus the per-atom pressure tensor times volume; symmetric part of the
        // off-diagonals: xy + tq_z / 2, xz - tq_y / 2, yz + tq_x / 2.
        for (k, c) in ["xx", "yy", "zz", "xy", "xz", "yz"].iter().enumerate() {
            let sym = match *c {
                "xy" => "+0.5*c_gs_sum[18]",
                "xz" => "-0.5*c_gs_sum[17]",
                "yz" => "+0.5*c_gs_sum[16]",
                _ => "",
            };
            w.line(format!(
                "variable s{c} equal (c_gs_sum[{}]-c_gs_sum[{}]{sym})/{vm}",
                k + 2,
                k + 10
            ));
        }
        w.line("variable T equal c_gs_sum[8]/(3*c_gs_sum[9])");
        w.line("variable ekin equal (0.5*(c_gs_sum[2]+c_gs_sum[3]+c_gs_sum[4])+c_gs_rot)/${N}");
        // rotational and translational (about u) energy of the particles inside
        w.line("compute gs_era all erotate/sphere/atom");
        w.line("variable gs_erin atom c_gs_era*v_gs_in");
        w.line("compute gs_esum all reduce sum v_gs_erin");
        w.line("variable erot equal c_gs_esum/${N}");
        w.line("variable etr equal 0.5*(c_gs_sum[2]+c_gs_sum[3]+c_gs_sum[4])/${N}");
    } else {
        w.line("compute gs_vir all pressure NULL virial");
        // LAMMPS's virial is sum d_a f_b, not symmetrised: its xy, xz, yz hold d_x f_y, d_x f_z,
        // d_y f_z, and tangential forces make the tensor asymmetric. The series wants the
        // symmetric part (granshear's convention). The missing halves come from the torques:
        // summed over all contacts, d x f = -(sum of torques) to O(overlap / d) (exact with the
        // lever arm at the contact point), so e.g. sum d_z f_x = sum d_x f_z - sum tq_y.
        w.line("compute gs_tq all property/atom tqx tqy tqz");
        w.line("compute gs_sum all reduce sum c_gs_c v_gs_kxx v_gs_kyy v_gs_kzz v_gs_kxy v_gs_kxz v_gs_kyz v_gs_u2 c_gs_tq[1] c_gs_tq[2] c_gs_tq[3]");
        w.line("variable Z equal c_gs_sum[1]/${N}");
        w.line("variable C equal c_gs_sum[1]/2");
        for (k, c) in ["xx", "yy", "zz", "xy", "xz", "yz"].iter().enumerate() {
            // symmetric part: xy + tq_z / 2, xz - tq_y / 2, yz + tq_x / 2
            let sym = match *c {
                "xy" => "+0.5*c_gs_sum[11]",
                "xz" => "-0.5*c_gs_sum[10]",
                "yz" => "+0.5*c_gs_sum[9]",
                _ => "",
            };
            w.line(format!(
                "variable s{c} equal c_gs_vir[{}]+(c_gs_sum[{}]{sym})/vol",
                k + 1,
                k + 2
            ));
        }
        w.line("variable T equal c_gs_sum[8]/(3*${N})");
        w.line("variable ekin equal (0.5*(c_gs_sum[2]+c_gs_sum[3]+c_gs_sum[4])+c_gs_rot)/${N}");
        w.line("variable erot equal c_gs_rot/${N}");
        w.line("variable etr equal 0.5*(c_gs_sum[2]+c_gs_sum[3]+c_gs_sum[4])/${N}");
    }
    w.line("variable p equal (v_sxx+v_syy+v_szz)/3");
    w.line("variable kep equal (c_gs_ke+c_gs_rot)/${N}");
    match code {
        // smallest centre distance of the pairs within the force cutoff (empty: 1e20)
        Dialect::Lammps => {
            w.line("compute gs_pl all pair/local dist");
            w.line("compute gs_dmin all reduce min c_gs_pl");
            w.line(format!(
                "variable ovl equal ({}-c_gs_dmin)*(c_gs_dmin<{})",
                num(dl.d),
                num(dl.d)
            ));
        }
        // largest overlap of the contacts (empty: -1e20)
        Dialect::Liggghts => {
            // LIGGGHTS allows one pair/gran/local: it serves the overlap and the contact dump
            // (columns x1 y1 z1 x2 y2 z2, id1 id2 periodic, tangential force, spring, overlap)
            w.line("compute gs_pg all pair/gran/local pos id force_tangential history delta");
            w.line("compute gs_dmax all reduce max c_gs_pg[16]");
            w.line("variable ovl equal c_gs_dmax*(c_gs_dmax>0.0)");
        }
    }
    if code == Dialect::Lammps && !walls {
        // per-contact centre distance, signed normal force, |tangential force| (`single()`'s p4)
        w.line("compute gs_cf all pair/local dist force p4");
    }
    w.line("thermo_style custom step v_Z v_C v_p v_T v_sxx v_syy v_szz v_sxy v_sxz v_syz v_ekin v_ovl v_kep v_erot v_etr");
    w.line("thermo_modify norm no format float %.17g");
    w.line("fix gs_nve all nve/sphere");
    w.blank();

    if mode == StartMode::Gas {
        let gas_steps = steps_for(scene.preparation.gas_time, dl.dt);
        let comp_steps = steps_for(scene.preparation.compression_time, dl.dt);
        let relax_max = steps_for(scene.preparation.max_relax_time, dl.dt);
        let chunks = relax_max.div_ceil(RELAX_CHECK_STEPS);
        w.line(format!(
            "# ---- preparation (i): frictionless random gas at nu0 = {} for t* = {}",
            num(scene.preparation.nu0),
            num(scene.preparation.gas_time)
        ));
        w.line(format!("thermo {PREP_THERMO_STEPS}"));
        w.line(format!("run {gas_steps}"));
        w.blank();
        w.line(format!(
            "# ---- preparation (ii): friction mu0 = {}, affine compression to nu = {} over t* = {}",
            num(st.prep),
            num(scene.preparation.nu),
            num(scene.preparation.compression_time)
        ));
        pair_lines(&mut w, code, "${mu0}", tdamp, false);
        let l = num(dl.l);
        w.line(format!(
            "fix gs_cmp all deform 1 x final 0.0 {l} y final 0.0 {l} z final 0.0 {l} remap x"
        ));
        w.line(format!("run {comp_steps}"));
        w.line("unfix gs_cmp");
        w.blank();
        w.line(format!(
            "# ---- preparation (iii): background damping b = {} (fix viscous b m = {}) until KE/N < {} (checked every {RELAX_CHECK_STEPS} steps) or t* = {}",
            num(dl.background_damping),
            num(dl.viscous_gamma),
            num(dl.ke_threshold),
            num(scene.preparation.max_relax_time)
        ));
        w.line(format!("fix gs_visc all viscous {}", num(dl.viscous_gamma)));
        w.line(format!("variable gs_r loop {}", chunks.max(1)));
        w.line("label gs_relax");
        w.line(format!("run {RELAX_CHECK_STEPS}"));
        w.line(format!(
            "if \"${{kep}} < {}\" then \"jump SELF gs_relaxed\"",
            num(dl.ke_threshold)
        ));
        w.line("next gs_r");
        w.line("jump SELF gs_relax");
        w.line("label gs_relaxed");
        w.line("unfix gs_visc");
        w.line("# optional: the prepared state as a data file (write_prepared above)");
        w.line("if \"${write_prepared} > 0\" then \"write_data prepared.data\"");
        w.blank();
    }

    w.line(format!(
        "# ---- shear: mu = {}, rate {}, {} steps",
        num(st.shear),
        num(dl.rate),
        der.shear_steps
    ));
    if mode == StartMode::Gas {
        pair_lines(&mut w, code, "${mu}", tdamp, false);
    }
    w.line("variable gs_rate equal ${rate}");
    if walls {
        let g = wall_geometry(scene);
        w.line(format!(
            "# walls: the particles within {} of the bottom (top) face are frozen and move at -V (+V) along x, V = rate L / 2 = {}",
            num(g.bottom),
            num(g.speed)
        ));
        if mode == StartMode::Gas {
            w.line("change_box all boundary p p f");
        }
        w.line(format!(
            "region gs_rbot block INF INF INF INF INF {} units box",
            num(g.bottom)
        ));
        w.line(format!(
            "region gs_rtop block INF INF INF INF {} INF units box",
            num(g.top)
        ));
        w.line("group gs_bot region gs_rbot");
        w.line("group gs_top region gs_rtop");
        w.line("group gs_wall union gs_bot gs_top");
        w.line("group gs_mob subtract all gs_wall");
        w.line("neigh_modify exclude group gs_wall gs_wall");
        match code {
            Dialect::Lammps => w.line("set group gs_wall omega 0.0 0.0 0.0"),
            Dialect::Liggghts => w.line("set group gs_wall omegax 0.0 omegay 0.0 omegaz 0.0"),
        }
        w.line(format!("velocity gs_bot set {} 0.0 0.0", num(-g.speed)));
        w.line(format!("velocity gs_top set {} 0.0 0.0", num(g.speed)));
        w.line("unfix gs_nve");
        w.line("fix gs_nve gs_mob nve/sphere");
        w.line(format!(
            "fix gs_mvb gs_bot move linear {} 0.0 0.0",
            num(-g.speed)
        ));
        w.line(format!(
            "fix gs_mvt gs_top move linear {} 0.0 0.0",
            num(g.speed)
        ));
        if scene.shear.start == ShearStart::Affine {
            w.line(format!(
                "velocity gs_mob ramp vx {} {} z 0.0 {} sum yes units box",
                num(-g.speed),
                num(g.speed),
                num(g.l)
            ));
        }
    } else {
        w.line("# Lees-Edwards: the box tilts at the shear rate; remap v gives the images the streaming velocity");
        w.line("fix gs_le all deform 1 xz erate ${rate} remap v");
        if scene.shear.start == ShearStart::Affine {
            let v = 0.5 * dl.rate * dl.l;
            w.line(format!(
                "velocity all ramp vx {} {} z 0.0 {} sum yes units box",
                num(-v),
                num(v),
                num(dl.l)
            ));
        }
    }
    w.line("reset_timestep 0");
    w.line(format!("thermo {}", der.sample_every));
    w.line("# per-contact forces for ft_fn and the sliding fraction (reduced by granshear, then deleted)");
    match (code, walls) {
        (Dialect::Lammps, false) => {
            w.line(format!(
                "dump gs_cfd all local {} {CONTACTS_NAME} c_gs_cf[1] c_gs_cf[2] c_gs_cf[3]",
                der.sample_every
            ));
            w.line("dump_modify gs_cfd format float %.10g");
        }
        (Dialect::Liggghts, _) => {
            let every = der.sample_every * LIGGGHTS_CONTACTS_EVERY;
            // all but the periodic-image flag (9)
            let cols: Vec<String> = [1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 12, 13, 14, 15, 16]
                .iter()
                .map(|k| format!("c_gs_pg[{k}]"))
                .collect();
            w.line(format!(
                "dump gs_cfd all local {every} {CONTACTS_NAME} {}",
                cols.join(" ")
            ));
            // what rebuilds the step's normal force and Coulomb test (positions, spring,
            // overlap) in full precision: F_n is a difference of its spring and dashpot, which
            // nearly cancel in a contact about to open
            let fmt: Vec<&str> = (0..cols.len())
                .map(|k| {
                    if (6..11).contains(&k) {
                        "%.10g"
                    } else {
                        "%.17g"
                    }
                })
                .collect();
            w.line(format!("dump_modify gs_cfd format \"{}\"", fmt.join(" ")));
            // the velocities the step's forces used: nve/sphere's second half kick undone
            // (not at step 0, whose forces used v; wall particles move at a set velocity)
            let mob = if walls { "gmask(gs_mob)*" } else { "" };
            for (name, v, f) in [("x", "vx", "fx"), ("y", "vy", "fy"), ("z", "vz", "fz")] {
                w.line(format!(
                    "variable gs_h{name} atom {v}-{mob}(step>0)*{f}*${{dt}}/(2*mass)"
                ));
            }
            w.line(format!(
                "dump gs_chd all custom {every} {CONTACT_ATOMS_NAME} id v_gs_hx v_gs_hy v_gs_hz"
            ));
            w.line("dump_modify gs_chd format \"%d %.17g %.17g %.17g\"");
        }
        (Dialect::Lammps, true) => w.line(
            "# (not with LAMMPS's walls: pair/local gives no positions to weigh the contacts by)",
        ),
    }
    w.line("# optional: a LAMMPS text dump of the shear (dump_every above); OVITO reads it");
    w.line("if \"${dump_every} > 0\" then \"dump gs_dump all custom ${dump_every} dump.lammpstrj id type radius x y z vx vy vz omegax omegay omegaz\"");
    if walls {
        w.line(format!("print \"{SHEAR_MARKER}\""));
    } else {
        // The step-0 sample is taken before the pre-tilt below, from a zero-step run.
        w.line(format!("print \"{SHEAR_MARKER}\""));
        // `start`/`stop` give fix deform a non-zero run length, so its tilt rate (and the
        // image velocity shift of remap v) is set in this zero-step run too.
        w.line("# the step-0 sample, from a zero-step run (start/stop set fix deform's rate already here)");
        w.line(format!("run 0 start 0 stop {}", der.shear_steps));
        // LAMMPS applies fix deform at the end of a step, so the forces of step k would see the
        // tilt of step k - 1. Pre-tilting by one step of shear makes the forces of every step
        // see the image offset rate L k dt of the exact Lees-Edwards boundary (as in granshear);
        // only the set-up force evaluation of step 0 sees one step more.
        w.line("# fix deform tilts the box at the end of a step: tilt it by one step of shear (rate L dt)");
        w.line("# first, so that the forces of step k see the Lees-Edwards offset rate L k dt, as in granshear");
        w.line(format!(
            "change_box all xz delta {} units box",
            num(dl.rate * dl.l * dl.dt)
        ));
    }
    w.line(format!("run {}", der.shear_steps));
    w.line(format!("print \"{END_MARKER}\""));
    Ok(w.s)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn scene(extra_contact: &str, driver: &str) -> Scene {
        let count = if driver == "walls" { 2000 } else { 500 };
        let text = format!(
            r#"
name = "deck-test"
[particles]
count = {count}
[contact]
{extra_contact}
[preparation]
nu0 = 0.5
mu0 = 0.5
nu = 0.6
[shear]
rate = 1e-3
strain = 0.05
driver = "{driver}"
"#
        );
        Scene::from_toml_str(&text, "t.toml").unwrap()
    }

    #[test]
    fn lammps_le_deck_has_the_protocol() {
        let s = scene("", "lees-edwards");
        let d = input_script(&s, Code::Lammps, StartMode::Gas).unwrap();
        for needle in [
            "units lj",
            "comm_modify vel yes",
            "variable kn index 1.0 ",
            "variable kt index 0.2857142857142857 ",
            "variable gamma_n index 0.44094",
            "variable rate index 0.001 ",
            "variable mu0 index 0.5 ",
            "variable mu index 0.3 ",
            "timestep ${dt}\n",
            "pair_style gran/hooke/history ${kn} ${kt} ${gamma_n} ${gamma_t} ",
            "fix gs_le all deform 1 xz erate ${rate} remap v",
            "box tilt large\nread_data",
            "fix gs_cmp all deform 1 x final 0.0 7.584",
            "fix gs_visc all viscous 0.02617",
            "fix gs_nve all nve/sphere",
            "thermo 31",
            SHEAR_MARKER,
        ] {
            assert!(d.contains(needle), "missing `{needle}` in\n{d}");
        }
        // friction stages in order: 0, mu0, mu
        let mus: Vec<&str> = d
            .lines()
            .filter(|l| l.starts_with("pair_style"))
            .map(|l| l.split_whitespace().nth(6).unwrap())
            .collect();
        assert_eq!(mus, ["0.0", "${mu0}", "${mu}"]);
    }

    /// Every `${NAME}` a deck uses is a variable the deck defines before it, so the deck runs
    /// as written (LAMMPS stops at an undefined one only when it reaches it).
    #[test]
    fn every_substituted_variable_is_defined_first() {
        for (sc, code) in [
            (scene("", "lees-edwards"), Code::Lammps),
            (scene("", "walls"), Code::Lammps),
            (scene("sliding = \"spring-only\"", "walls"), Code::Liggghts),
        ] {
            for mode in [StartMode::Gas, StartMode::Specimen] {
                let d = input_script(&sc, code, mode).unwrap();
                let mut defined: Vec<String> = Vec::new();
                let mut used = 0;
                for l in d.lines() {
                    // LAMMPS drops a comment before it substitutes
                    let l = l.split('#').next().unwrap();
                    for part in l.split("${").skip(1) {
                        let name = part.split('}').next().unwrap();
                        assert!(
                            defined.iter().any(|n| n == name),
                            "{code} {}: `${{{name}}}` used before it is defined in `{l}`",
                            mode.name()
                        );
                        used += 1;
                    }
                    let toks: Vec<&str> = l.split_whitespace().collect();
                    if toks.first() == Some(&"variable") {
                        defined.push(toks[1].to_string());
                    }
                }
                assert!(used > 10, "{code} {}: {used} substitutions", mode.name());
            }
        }
    }

    #[test]
    fn liggghts_walls_deck() {
        let s = scene("sliding = \"spring-only\"", "walls");
        let d = input_script(&s, Code::Liggghts, StartMode::Specimen).unwrap();
        for needle in [
            "boundary p p f",
            "communicate single vel yes",
            "variable gamma_n index 0.1154399",
            "variable mu index 0.3 ",
            "gamman_abs peratomtypepair 1 ${gamma_n}\n",
            "coefficientFriction peratomtypepair 1 ${mu}\n",
            "fix gs_mvt gs_top move linear 0.006",
            "compute gs_sa all stress/atom pair",
        ] {
            assert!(d.contains(needle), "missing `{needle}` in\n{d}");
        }
        assert!(!d.contains("deform"));
        assert!(!d.contains("box tilt"));
        assert!(input_script(&s, Code::Liggghts, StartMode::Gas)
            .unwrap()
            .contains("change_box all boundary p p f"));
    }

    #[test]
    fn wall_geometry_numbers() {
        let s = scene("", "walls");
        let g = wall_geometry(&s);
        assert!((g.zlo - 4.5).abs() < 1e-12);
        assert!((g.zhi - (g.l - 4.5)).abs() < 1e-12);
        assert!((g.volume - g.l * g.l * (g.l - 9.0)).abs() < 1e-9);
    }
}
