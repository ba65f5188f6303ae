//! Every unit and convention conversion between a granshear scene and a peer deck, in one place.
//!
//! ## Units
//! Decks are always written in the paper's dimensionless units: lengths in d, masses in
//! rho_p d^3, times in sqrt(rho_p d^3 / k_n). With d = rho_p = k_n = 1 these are plain numbers that
//! LAMMPS and LIGGGHTS accept under `units lj` (no physical constant enters a granular pair style:
//! the `lj` unit conversion factors `nktv2p`, `mvv2e` and `ftm2v` are all 1). So a deck says
//! `units lj`, gives each sphere diameter 1 and density 1 (mass rho_p pi d^3 / 6 = pi/6), and
//! `k_n = 1`. Every printed quantity is then already in the series format's scaling: pressure in
//! k_n / d, temperature in k_n / (rho_p d), energy in k_n d^2. A scene written in other units
//! (d, rho_p, k_n not 1) is converted by [`Dimless`] before any number reaches a deck.
//!
//! ## Damping conventions
//! Scenes hold *absolute* dashpots (force = gamma v, mass/time). LAMMPS `gran/hooke/history` takes
//! gamma per unit effective mass (force = m_eff gamma v, 1/time), with m_eff = m_i m_j/(m_i+m_j)
//! computed per pair; [`per_meff`] divides by m_eff = pi/12 for the paper's equal spheres.
//! LIGGGHTS `hooke/stiffness` with `absolute_damping on` takes the absolute values
//! (`gamman_abs`, `gammat_abs`) unchanged.
//!
//! ## Friction and sliding conventions ([`check_conventions`])
//! * LAMMPS `gran/hooke/history` (src/GRANULAR/pair_gran_hooke_history.cpp, 29 Sep 2021): the
//!   Coulomb cap is `xmu * |ccel * r|`, the *total* normal force (spring plus dashpot), and on
//!   sliding the spring is rescaled so that spring plus dashpot equals the cap. That is
//!   [`CoulombNormal::Total`] + [`SlidingRule::SpringAndDashpot`]; no other choice exists there.
//! * LIGGGHTS 3.8.0 `tangential history` (src/tangential_model_history.h): the cap is
//!   `xmu * |Fn|` with Fn the total normal force of `hooke/stiffness`, and on sliding the spring
//!   alone is truncated to the cap and the dashpot dropped: [`CoulombNormal::Total`] +
//!   [`SlidingRule::SpringOnly`].
//!
//! A deck for a convention the program cannot do is refused with [`PeerError::Convention`].
//!
//! ## Stage changes of friction
//! Stage (i) of the preparation is frictionless, stages (ii)-(iii) use `preparation.mu0`, the
//! shear uses `contact.mu` ([`Stages`]).

use crate::{Code, PeerError};
use granshear_scene::{CoulombNormal, Driver, NormalForce, Scene, SlidingRule};
use std::f64::consts::PI;

/// Mass of a sphere of diameter `d` and density `rho`: rho pi d^3 / 6.
pub fn sphere_mass(d: f64, rho: f64) -> f64 {
    rho * PI * d * d * d / 6.0
}

/// Effective mass of a pair, m_i m_j / (m_i + m_j).
pub fn effective_mass(mi: f64, mj: f64) -> f64 {
    mi * mj / (mi + mj)
}

/// Convert an absolute dashpot (force = gamma v) into LAMMPS's per-effective-mass damping
/// (force = m_eff gamma' v): gamma' = gamma / m_eff (1/time).
pub fn per_meff(gamma_abs: f64, meff: f64) -> f64 {
    gamma_abs / meff
}

/// Convert LAMMPS's per-effective-mass damping back to an absolute dashpot.
pub fn absolute_from_per_meff(gamma_per_meff: f64, meff: f64) -> f64 {
    gamma_per_meff * meff
}

/// Restitution of a damped linear oscillator from the absolute dashpot: the inverse of
/// `granshear_scene::dashpot_for_restitution`, e = exp(-pi beta / sqrt(1 - beta^2)) with
/// beta = gamma / (2 sqrt(m k)).
pub fn restitution_for_dashpot(m: f64, k: f64, gamma: f64) -> f64 {
    let beta = gamma / (2.0 * (m * k).sqrt());
    if beta >= 1.0 {
        return 0.0;
    }
    (-PI * beta / (1.0 - beta * beta).sqrt()).exp()
}

/// The scene's numbers in the paper's dimensionless units (d = rho_p = k_n = 1): what a deck is
/// written in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dimless {
    /// Diameter, density and normal stiffness: 1 by construction.
    pub d: f64,
    pub rho: f64,
    pub kn: f64,
    /// Sphere mass pi/6 and pair effective mass pi/12.
    pub mass: f64,
    pub meff: f64,
    /// Tangential stiffness k_t / k_n.
    pub kt: f64,
    /// Absolute dashpots, in sqrt(rho_p d^3 k_n) (mass/time).
    pub gamma_n_abs: f64,
    pub gamma_t_abs: f64,
    /// LAMMPS per-effective-mass dashpots, in 1/t*.
    pub gamma_n_lammps: f64,
    pub gamma_t_lammps: f64,
    /// Binary contact duration and time step, in t*.
    pub tc: f64,
    pub dt: f64,
    /// Box edges at the gas (nu0) and specimen (nu) volume fractions, in d.
    pub l0: f64,
    pub l: f64,
    /// Dimensionless shear rate gamma_dot*.
    pub rate: f64,
    /// Verlet skin, in d.
    pub skin: f64,
    /// Background damping of stage (iii) per unit mass, in 1/t*, and as the LAMMPS/LIGGGHTS
    /// `fix viscous` coefficient b m (force/velocity, in sqrt(rho_p d^3 k_n)).
    pub background_damping: f64,
    pub viscous_gamma: f64,
    /// Kinetic energy threshold of stage (iii), per particle, in k_n d^2.
    pub ke_threshold: f64,
}

/// The scene converted to dimensionless numbers ([`Dimless`]).
pub fn dimless(scene: &Scene) -> Dimless {
    let sc = scene.scales();
    let der = scene.derived();
    let d = 1.0;
    let rho = 1.0;
    let kn = 1.0;
    let mass = sphere_mass(d, rho);
    let meff = effective_mass(mass, mass);
    // Damping: mass/time scale = rho d^3 / t0.
    let damp_scale = sc.mass / sc.time;
    let gamma_n_abs = der.gamma_n / damp_scale;
    let gamma_t_abs = der.gamma_t / damp_scale;
    let b = scene.preparation.background_damping * 1.0; // already per t*
    Dimless {
        d,
        rho,
        kn,
        mass,
        meff,
        kt: der.kt / scene.contact.kn,
        gamma_n_abs,
        gamma_t_abs,
        gamma_n_lammps: per_meff(gamma_n_abs, meff),
        gamma_t_lammps: per_meff(gamma_t_abs, meff),
        tc: der.tc / sc.time,
        dt: der.dt / sc.time,
        l0: der.l0 / sc.length,
        l: der.l / sc.length,
        rate: scene.shear.rate,
        skin: scene.integration.skin,
        background_damping: b,
        viscous_gamma: b * mass,
        ke_threshold: scene.preparation.ke_threshold,
    }
}

/// Friction coefficient of each stage of a deck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stages {
    /// Stage (i), the random gas: always frictionless (paper, section 2.1).
    pub gas: f64,
    /// Stages (ii) compression and (iii) relaxation: `preparation.mu0`.
    pub prep: f64,
    /// Shear: `contact.mu`.
    pub shear: f64,
}

/// Friction of each stage for a scene.
pub fn stages(scene: &Scene) -> Stages {
    Stages {
        gas: 0.0,
        prep: scene.preparation.mu0,
        shear: scene.contact.mu,
    }
}

/// Steps for a duration `t` (in t*) at time step `dt`, rounded to the nearest step (at least 0).
pub fn steps_for(t: f64, dt: f64) -> u64 {
    if t <= 0.0 {
        0
    } else {
        (t / dt).round() as u64
    }
}

/// Wall speed of the walls driver (dimensionless, d/t*): the two frozen layers move at -V and +V
/// along x, V = rate * L / 2, so the nominal rate 2V/L equals `shear.rate` (the same velocity
/// difference a Lees-Edwards image at distance L would have).
pub fn wall_speed(scene: &Scene) -> f64 {
    let dl = dimless(scene);
    0.5 * dl.rate * dl.l
}

/// Refuse a scene whose contact conventions the program cannot reproduce, naming the field, the
/// value and what the program does instead: the peer's [`crate::Peer::check_scene`] (for the
/// LAMMPS family [`lammps_conventions`] and [`liggghts_conventions`]) and its capabilities
/// ([`crate::Code::check`]).
pub fn check_conventions(scene: &Scene, code: Code) -> Result<(), PeerError> {
    code.check(scene)
}

fn refusal(code: Code) -> impl Fn(&str, String, &str) -> PeerError {
    move |field: &str, value: String, allowed: &str| PeerError::Convention {
        code,
        field: field.to_string(),
        value,
        allowed: allowed.to_string(),
    }
}

/// The conventions of LAMMPS `gran/hooke/history` (see the module notes).
pub fn lammps_conventions(scene: &Scene) -> Result<(), PeerError> {
    let c = &scene.contact;
    let conv = refusal(Code::Lammps);
    if c.coulomb_normal != CoulombNormal::Total {
        return Err(conv(
            "contact.coulomb_normal",
            "\"elastic\"".into(),
            "\"total\" (gran/hooke/history caps with the spring-plus-dashpot normal force)",
        ));
    }
    if c.sliding != SlidingRule::SpringAndDashpot {
        return Err(conv(
            "contact.sliding",
            "\"spring-only\"".into(),
            "\"spring-and-dashpot\" (gran/hooke/history rescales the spring so spring plus dashpot equals the cap)",
        ));
    }
    common_conventions(scene, Code::Lammps)
}

/// The conventions of LIGGGHTS 3.8.0 `hooke/stiffness` + `tangential history`; also the driver:
/// LIGGGHTS 3.8.0 (Debian) cannot run a tilted box, so only the walls driver is offered there.
pub fn liggghts_conventions(scene: &Scene) -> Result<(), PeerError> {
    let c = &scene.contact;
    let conv = refusal(Code::Liggghts);
    if c.coulomb_normal != CoulombNormal::Total {
        return Err(conv(
            "contact.coulomb_normal",
            "\"elastic\"".into(),
            "\"total\" (LIGGGHTS tangential history caps with the total normal force of hooke/stiffness)",
        ));
    }
    if c.sliding != SlidingRule::SpringOnly {
        return Err(conv(
            "contact.sliding",
            "\"spring-and-dashpot\"".into(),
            "\"spring-only\" (LIGGGHTS tangential history truncates the spring alone and drops the dashpot while sliding)",
        ));
    }
    if scene.shear.driver != Driver::Walls {
        return Err(conv(
            "shear.driver",
            "\"lees-edwards\"".into(),
            "\"walls\" (the Debian LIGGGHTS 3.8.0 loses atoms in a tilted box: see crates/peers/PEERS.md)",
        ));
    }
    common_conventions(scene, Code::Liggghts)
}

/// What no peer runs: polydisperse packings, the Hertzian normal spring and injected faults.
pub fn common_conventions(scene: &Scene, code: Code) -> Result<(), PeerError> {
    let conv = refusal(code);
    if scene.contact.normal != NormalForce::Linear {
        let why = if code == Code::Yade {
            "\"linear\" (FrictVisco's normal spring is linear; Yade's Hertzian law, Law2_ScGeom_MindlinPhys_Mindlin, also makes the tangential stiffness depend on the overlap: another contact law)"
        } else if code == Code::Liggghts {
            "\"linear\" (hooke/stiffness is the linear spring; LIGGGHTS' hertz models derive the stiffness from Young's modulus and scale the dashpots and the tangential spring with the contact area: another contact law)"
        } else {
            "\"linear\" (gran/hooke/history is the linear spring; gran/hertz/history scales the dashpots and the tangential spring by sqrt(delta R*) as well: another contact law)"
        };
        return Err(conv("contact.normal", "\"hertz\"".into(), why));
    }
    if scene.particles.distribution != granshear_scene::Distribution::Mono {
        return Err(conv(
            "particles.distribution",
            format!("{:?}", scene.particles.distribution),
            "\"mono\"",
        ));
    }
    if !scene.faults().is_none() {
        return Err(conv(
            "faults",
            "an injected fault".into(),
            "no faults (peers run the correct physics only)",
        ));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Yade 2023.02a conventions (crates/peers/src/yade.rs; verified in crates/peers/PEERS.md).

/// The Yade contact law a script uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum YadeLaw {
    /// `FrictViscoMat` + `Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys` +
    /// `Law2_ScGeom_FrictViscoPhys_CundallStrackVisco`: linear normal spring and dashpot (not
    /// clipped), tangential spring capped at mu |F_n| (F_n spring plus dashpot), no tangential
    /// dashpot. Correct in a sheared periodic cell.
    FrictVisco,
    /// `ViscElMat` + `Ip2_ViscElMat_ViscElMat_ViscElPhys` + `Law2_ScGeom_ViscElPhys_Basic`:
    /// normal and tangential springs and dashpots, the normal force clipped at zero. Adds the
    /// periodic image's velocity with the wrong sign in a sheared cell (PEERS.md, Yade section):
    /// kept for the test that shows the harness catches it.
    ViscEl,
}

impl YadeLaw {
    pub fn name(self) -> &'static str {
        match self {
            YadeLaw::FrictVisco => "frictvisco",
            YadeLaw::ViscEl => "viscel",
        }
    }
}

/// The scene's contact law as Yade material parameters (dimensionless units, d = 1, R = 1/2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YadeContact {
    /// FrictViscoMat: the contact k_n of two equal spheres is `young * R` (Ip2 combines
    /// 2 E1 R1 E2 R2 / (E1 R1 + E2 R2)), so young = k_n / R = 2 k_n / d.
    pub young: f64,
    /// FrictViscoMat: k_s = poisson * k_n, so poisson = k_t / k_n.
    pub poisson: f64,
    /// FrictViscoMat: normal dashpot c_n = betan * 2 sqrt(m_eff k_n), a fraction of critical.
    pub betan: f64,
    /// ViscElMat values per material: two equal materials combine in series,
    /// 1 / (1/a + 1/a) = a/2, so each is twice the contact value.
    pub viscel_kn: f64,
    pub viscel_ks: f64,
    pub viscel_cn: f64,
    pub viscel_cs: f64,
    /// Both: frictionAngle = atan(mu) (the materials are equal, so min() of the two is it).
    pub friction_angle: f64,
}

/// The conventions of Yade's laws ([`YadeLaw`]): the Lees-Edwards driver only (a periodic cell
/// sheared by velGrad), and for `FrictVisco` no tangential dashpot (it has none, and the one law
/// that has one is wrong in a sheared cell) and the Coulomb cap on the total normal force.
pub fn yade_conventions(scene: &Scene, law: YadeLaw) -> Result<(), PeerError> {
    let conv = refusal(Code::Yade);
    if scene.shear.driver != Driver::LeesEdwards {
        return Err(conv(
            "shear.driver",
            "\"walls\"".into(),
            "\"lees-edwards\" (a periodic cell sheared by velGrad)",
        ));
    }
    if law == YadeLaw::FrictVisco {
        if scene.contact.tangential_damping {
            return Err(conv(
                "contact.tangential_damping",
                "true".into(),
                "false only: Law2_ScGeom_FrictViscoPhys_CundallStrackVisco has no tangential dashpot, and Law2_ScGeom_ViscElPhys_Basic, which has one, adds the periodic image's velocity with the wrong sign in a sheared cell (crates/peers/PEERS.md); compare with the tangential dashpot off on both sides",
            ));
        }
        if scene.contact.coulomb_normal != CoulombNormal::Total {
            return Err(conv(
                "contact.coulomb_normal",
                "\"elastic\"".into(),
                "\"total\" (CundallStrackVisco caps the spring with the spring-plus-dashpot normal force)",
            ));
        }
    }
    common_conventions(scene, Code::Yade)
}

/// Radius of the spheres of a deck (d = 1).
pub const YADE_RADIUS: f64 = 0.5;

/// Yade material parameters for `scene` with shear friction `mu` (see [`YadeContact`]).
pub fn yade_contact(scene: &Scene, mu: f64) -> YadeContact {
    let dl = dimless(scene);
    let kt = dl.kt * dl.kn;
    let gamma_t = if scene.contact.tangential_damping {
        dl.gamma_t_abs
    } else {
        0.0
    };
    YadeContact {
        young: dl.kn / YADE_RADIUS,
        poisson: kt / dl.kn,
        betan: dl.gamma_n_abs / (2.0 * (dl.meff * dl.kn).sqrt()),
        viscel_kn: 2.0 * dl.kn,
        viscel_ks: 2.0 * kt,
        viscel_cn: 2.0 * dl.gamma_n_abs,
        viscel_cs: 2.0 * gamma_t,
        friction_angle: mu.atan(),
    }
}

/// The uniform x velocity added to every granshear velocity to put it in Yade's frame. granshear
/// streams about the middle of the box, u(z) = rate (z - L/2); a Yade cell sheared by
/// `velGrad[0,2] = rate` streams about its origin, u_Y(z) = rate z. Both frames see the same
/// image velocities (rate L per cell in z), so they differ by the Galilean boost rate L / 2;
/// the kinetic stress and T* about u_Y in Yade equal those about u in granshear.
pub fn yade_frame_boost(rate: f64, lz: f64) -> f64 {
    0.5 * rate * lz
}

/// Rules of a two-sphere head-on collision integrated the way Yade does it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeapfrogPair {
    /// Effective mass, normal stiffness and absolute normal dashpot.
    pub meff: f64,
    pub kn: f64,
    pub cn: f64,
    pub dt: f64,
    /// Normal force clipped at zero (ViscEl) or not (FrictVisco).
    pub clip: bool,
    /// The dashpot sees the relative velocity scaled by (R1 + R2) / (R1 + R2 - overlap): Yade's
    /// "avoid granular ratcheting" velocity, which `Law2_ScGeom_FrictViscoPhys_CundallStrackVisco`
    /// uses for its normal dashpot (`ScGeom::getIncidentVel` with its default argument, whatever
    /// the Ig2 functor's setting); `Law2_ScGeom_ViscElPhys_Basic` computes the plain velocity.
    pub ratchet_scaling: bool,
    /// Sum of the radii.
    pub rsum: f64,
}

/// Restitution of a head-on collision of the discrete leapfrog oscillator Yade integrates
/// (forces from positions at step k and velocities at k - 1/2, then v += F/m dt, x += v dt),
/// from surface gap `gap` at approach speed `speed`: the exact value at this time step that a
/// Yade run must reproduce to round-off, where the continuous oscillator gives
/// [`restitution_for_dashpot`].
pub fn leapfrog_restitution(p: &LeapfrogPair, gap: f64, speed: f64) -> f64 {
    let mut g = gap;
    let mut w = -speed;
    let mut touched = false;
    for _ in 0..100_000_000u64 {
        let f = if g < 0.0 {
            touched = true;
            let wv = if p.ratchet_scaling {
                w * p.rsum / (p.rsum + g)
            } else {
                w
            };
            let f = -p.kn * g - p.cn * wv;
            if p.clip {
                f.max(0.0)
            } else {
                f
            }
        } else {
            if touched {
                break;
            }
            0.0
        };
        w += f / p.meff * p.dt;
        g += w * p.dt;
    }
    w / speed
}
#[cfg(test)]
mod tests {
    use super::*;

    fn scene(extra: &str) -> Scene {
        let text = format!(
            r#"
name = "u"
[particles]
count = 500
[preparation]
nu0 = 0.5
mu0 = 0.5
nu = 0.6
[shear]
rate = 1e-3
strain = 0.1
{extra}
"#
        );
        Scene::from_toml_str(&text, "u.toml").unwrap()
    }

    /// Values worked out by hand (../shared/notes/peers.md, re-derived):
    /// m = pi/6 = 0.523599, meff = pi/12 = 0.261799;
    /// gamma_n = sqrt(4 meff kn ln^2 0.7 / (pi^2 + ln^2 0.7)) = sqrt(4 * 0.261799 * 0.127217 / 9.996821)
    ///         = 0.115444; per meff: 0.115444 / 0.261799 = 0.440963;
    /// kt = 2/7; gamma_t = sqrt(4 (2/7) meff kt ln^2 e / (pi^2 + ln^2 e)) = 0.032984 -> 0.125989;
    /// tc = sqrt(meff (pi^2 + ln^2 e) / kn) = sqrt(0.261799 * 9.996821) = 1.617799.
    #[test]
    fn paper_numbers_by_hand() {
        let d = dimless(&scene(""));
        assert!((d.mass - PI / 6.0).abs() < 1e-15);
        assert!((d.meff - PI / 12.0).abs() < 1e-15);
        assert!((d.gamma_n_abs - 0.11544).abs() < 1e-5, "{}", d.gamma_n_abs);
        assert!(
            (d.gamma_n_lammps - 0.44095).abs() < 2e-5,
            "{}",
            d.gamma_n_lammps
        );
        assert!((d.kt - 2.0 / 7.0).abs() < 1e-15);
        assert!((d.gamma_t_abs - 0.032983).abs() < 2e-6, "{}", d.gamma_t_abs);
        assert!(
            (d.gamma_t_lammps - 0.12599).abs() < 2e-5,
            "{}",
            d.gamma_t_lammps
        );
        assert!((d.tc - 1.6178).abs() < 1e-4);
        assert!((d.dt - 0.032356).abs() < 1e-6);
        // L = (500 pi / (6 * 0.6))^(1/3) = 436.33^(1/3) = 7.5847
        assert!((d.l - 7.5847).abs() < 1e-4, "{}", d.l);
        assert!((restitution_for_dashpot(d.meff, 1.0, d.gamma_n_abs) - 0.7).abs() < 1e-12);
        assert!((absolute_from_per_meff(d.gamma_n_lammps, d.meff) - d.gamma_n_abs).abs() < 1e-15);
        // viscous coefficient of stage (iii): b m = 0.05 * pi/6
        assert!((d.viscous_gamma - 0.05 * PI / 6.0).abs() < 1e-15);
    }

    /// A scene in other units (d = 2, rho = 3, kn = 5) maps onto the same dimensionless numbers.
    #[test]
    fn other_units_map_to_the_same_deck_numbers() {
        let a = dimless(&scene(""));
        let s = scene("").clone();
        let mut b_scene = s.clone();
        b_scene.particles.diameter = 2.0;
        b_scene.particles.density = 3.0;
        b_scene.contact.kn = 5.0;
        let b = dimless(&b_scene);
        for (x, y) in [
            (a.gamma_n_abs, b.gamma_n_abs),
            (a.gamma_t_abs, b.gamma_t_abs),
            (a.kt, b.kt),
            (a.tc, b.tc),
            (a.dt, b.dt),
            (a.l, b.l),
            (a.l0, b.l0),
        ] {
            assert!((x - y).abs() < 1e-12 * x.abs().max(1.0), "{x} vs {y}");
        }
    }

    #[test]
    fn stages_and_steps() {
        let s = scene("");
        let st = stages(&s);
        assert_eq!((st.gas, st.prep, st.shear), (0.0, 0.5, 0.3));
        assert_eq!(steps_for(1.0, 0.25), 4);
        assert_eq!(steps_for(0.0, 0.25), 0);
        // V = rate L / 2
        assert!((wall_speed(&s) - 0.5e-3 * dimless(&s).l).abs() < 1e-15);
    }

    #[test]
    fn conventions_are_refused_with_field_and_value() {
        let s = scene("");
        assert!(check_conventions(&s, Code::Lammps).is_ok());
        let e = check_conventions(&s, Code::Liggghts)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("contact.sliding") && e.contains("spring-only"),
            "{e}"
        );
        let mut el = s.clone();
        el.contact.coulomb_normal = CoulombNormal::Elastic;
        let e = check_conventions(&el, Code::Lammps)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("contact.coulomb_normal") && e.contains("elastic"),
            "{e}"
        );
        let mut lg = s.clone();
        lg.contact.sliding = SlidingRule::SpringOnly;
        let e = check_conventions(&lg, Code::Lammps)
            .unwrap_err()
            .to_string();
        assert!(e.contains("contact.sliding"), "{e}");
        let e = check_conventions(&lg, Code::Liggghts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("shear.driver"), "{e}");
        lg.shear.driver = Driver::Walls;
        assert!(check_conventions(&lg, Code::Liggghts).is_ok());
    }
    /// Yade's parameters for the paper's contact, by hand: young = k_n / R = 2, poisson =
    /// k_t / k_n = 2/7, betan = 0.115444 / (2 sqrt(pi/12)) = 0.112808; ViscEl materials twice the
    /// contact values (series); and the discrete oscillator at dt = t_c/50: 0.697244 plain (the
    /// value LAMMPS gives, PEERS.md), 0.696336 with the overlap-scaled dashpot, 0.717011 clipped,
    /// each measured on Yade to 1e-12 (tests/yade.rs); towards dt -> 0 the plain one tends to 0.7.
    #[test]
    fn yade_conventions_by_hand() {
        let s = scene("[contact]\ntangential_damping = false");
        let d = dimless(&s);
        let c = yade_contact(&s, 0.3);
        assert!((c.young - 2.0).abs() < 1e-15);
        assert!((c.poisson - 2.0 / 7.0).abs() < 1e-15);
        assert!((c.betan - 0.112808).abs() < 1e-6, "{}", c.betan);
        assert!((c.betan * 2.0 * (d.meff * d.kn).sqrt() - d.gamma_n_abs).abs() < 1e-15);
        assert!((c.viscel_kn - 2.0).abs() < 1e-15 && (c.viscel_ks - 4.0 / 7.0).abs() < 1e-15);
        assert!((c.viscel_cn - 2.0 * d.gamma_n_abs).abs() < 1e-15 && c.viscel_cs == 0.0);
        assert!((c.friction_angle.tan() - 0.3).abs() < 1e-15);
        let with_dashpot = yade_contact(&scene(""), 0.3);
        let gt = dimless(&scene("")).gamma_t_abs;
        assert!(gt > 0.0 && (with_dashpot.viscel_cs - 2.0 * gt).abs() < 1e-15);
        assert!((yade_frame_boost(1e-3, d.l) - 0.5e-3 * d.l).abs() < 1e-15);
        let pair = |clip, ratchet_scaling, dt| LeapfrogPair {
            meff: d.meff,
            kn: d.kn,
            cn: d.gamma_n_abs,
            dt,
            clip,
            ratchet_scaling,
            rsum: 1.0,
        };
        let e = |p: LeapfrogPair| leapfrog_restitution(&p, 0.1, 0.02);
        assert!((e(pair(false, false, d.dt)) - 0.697244).abs() < 1e-6);
        assert!((e(pair(false, true, d.dt)) - 0.696336).abs() < 1e-6);
        assert!((e(pair(true, false, d.dt)) - 0.717011).abs() < 1e-6);
        assert!((e(pair(false, false, d.tc / 5000.0)) - 0.7).abs() < 1e-4);
    }
}
