//! Absolute dashpots of the linear spring-dashpot law (paper, eq. 1, from Silbert et al. 2001):
//! force = -gamma v with gamma in mass/time (not per unit effective mass as in LAMMPS; the peers
//! crate converts). gamma_n and gamma_t come from `granshear_scene::Derived`, which derives them
//! from e_n, e_t with the pair's effective mass m_eff = m/2 (normal) and (2/7) m_eff (tangential).
//! Background damping of stage (iii) of the preparation is f = -b m v, torque = -b I omega.

use crate::lanes::Lanes;

/// The normal force along n with its dashpot: `f_el` - gamma_n v_n, with v_n = (v_i - v_j) . n
/// (negative when approaching, so the dashpot then adds repulsion); one fused multiply-add, in
/// any lanes.
#[inline(always)]
pub fn with_normal_dashpot<L: Lanes>(f_el: L, gamma_n: L, vn: L) -> L {
    gamma_n.fnma(vn, f_el)
}

/// Check dashpots against the restitution they should produce: gamma >= 0 and finite, and below
/// critical damping 2 sqrt(m k) (e > 0).
pub fn validate(gamma: f64, m: f64, k: f64, name: &str) -> Result<(), String> {
    if !(gamma.is_finite() && gamma >= 0.0) {
        return Err(format!("{name} = {gamma}: allowed a finite number >= 0"));
    }
    if k > 0.0 && gamma >= 2.0 * (m * k).sqrt() {
        return Err(format!(
            "{name} = {gamma}: allowed < critical damping 2 sqrt(m k) = {}",
            2.0 * (m * k).sqrt()
        ));
    }
    Ok(())
}
