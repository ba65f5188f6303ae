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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashpots_are_refused_at_critical_damping_and_when_not_finite_or_negative() {
        // m = k = 0.5: critical damping 2 sqrt(m k) = 1 (m k, m / k, m + k and 2 / sqrt(m k)
        // all differ here)
        assert_eq!(validate(0.0, 0.5, 0.5, "gamma_n"), Ok(()));
        assert_eq!(validate(0.99, 0.5, 0.5, "gamma_n"), Ok(()));
        for g in [1.0, 1.01] {
            let e = validate(g, 0.5, 0.5, "gamma_n").unwrap_err();
            assert_eq!(
                e,
                format!("gamma_n = {g}: allowed < critical damping 2 sqrt(m k) = 1")
            );
        }
        // no spring (k = 0): no oscillator to overdamp, any finite dashpot >= 0
        assert_eq!(validate(3.0, 0.5, 0.0, "gamma_t"), Ok(()));
        for g in [-0.1, f64::NAN, f64::INFINITY] {
            let e = validate(g, 0.5, 0.5, "gamma_t").unwrap_err();
            assert_eq!(e, format!("gamma_t = {g}: allowed a finite number >= 0"));
        }
    }
}
