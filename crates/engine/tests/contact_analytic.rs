//! Analytic checks of the contact law on binary collisions (in the style of Chung & Ooi 2011's
//! DEM verification set): head-on restitution and contact duration, oblique impacts in the
//! sticking and sliding limits, and energy conservation of an elastic frictionless gas.

use granshear_engine::boundary::SimBox;
use granshear_engine::contact::ContactLaw;
use granshear_engine::prepare::{random_gas, sim_from_specimen};
use granshear_engine::sim::Sim;
use granshear_engine::state::State;
use granshear_scene::Scene;

fn scene(extra_contact: &str) -> Scene {
    let text = format!(
        r#"
name = "pair"
[particles]
count = 2
[contact]
{extra_contact}
[preparation]
nu0 = 0.01
mu0 = 0.0
nu = 0.01
[shear]
rate = 0.0
strain = 0.1
"#
    );
    Scene::from_toml_str(&text, "pair.toml").unwrap()
}

/// Two unit spheres in a big box: i at the origin side moving with `vi`, j at rest.
fn pair(sc: &Scene, gap: f64, vi: [f64; 3], wi: [f64; 3]) -> Sim {
    let d = sc.derived();
    let l = 20.0;
    let pos = vec![
        [10.0 - 0.5 - gap / 2.0, 10.0, 10.0],
        [10.0 + 0.5 + gap / 2.0, 10.0, 10.0],
    ];
    let st = State::new(
        pos,
        vec![vi, [0.0; 3]],
        vec![wi, [0.0; 3]],
        &[1.0, 1.0],
        &[d.mass, d.mass],
    );
    let law = ContactLaw::from_scene(sc, sc.contact.mu).unwrap();
    let damp = sc.contact.en < 1.0;
    Sim::new(st, SimBox::cubic(l), law, d.dt, 0.2, 1, damp).unwrap()
}

fn overlap(s: &Sim) -> f64 {
    let p = &s.st.pos;
    let dx = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
    1.0 - (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt()
}

/// Run until the pair separates; returns the contact duration (overlap > 0, with the zero
/// crossings interpolated linearly between steps).
fn collide(s: &mut Sim) -> f64 {
    let dt = s.dt;
    let mut prev = overlap(s);
    let mut t = 0.0;
    let mut t_in = None;
    for _ in 0..100_000 {
        s.step(false);
        t += dt;
        let o = overlap(s);
        if prev <= 0.0 && o > 0.0 && t_in.is_none() {
            t_in = Some(t - dt * o / (o - prev));
        }
        if prev > 0.0 && o <= 0.0 {
            let t_out = t - dt * o / (o - prev);
            return t_out - t_in.unwrap();
        }
        prev = o;
    }
    panic!("no separation");
}

#[test]
fn head_on_restitution_and_contact_duration() {
    let sc = scene("en = 0.7");
    let d = sc.derived();
    assert!((d.dt / d.tc - 0.02).abs() < 1e-12);
    let v0 = 0.1;
    let mut s = pair(&sc, 0.05, [v0, 0.0, 0.0], [0.0; 3]);
    let tcoll = collide(&mut s);
    let vrel = s.st.vel[1][0] - s.st.vel[0][0];
    let e = vrel / v0;
    eprintln!(
        "e_n = {e:.5} (want 0.7), contact {tcoll:.5} vs tc {:.5}",
        d.tc
    );
    assert!((e - 0.7).abs() / 0.7 < 0.005, "e_n = {e}");
    assert!(
        (tcoll - d.tc).abs() / d.tc < 0.01,
        "duration {tcoll} vs {}",
        d.tc
    );
    // momentum conserved exactly
    let p = s.st.vel[0][0] + s.st.vel[1][0];
    assert!((p - v0).abs() < 1e-12);
}

#[test]
fn head_on_elastic_is_elastic() {
    let sc = scene("en = 1.0\nmu = 0.0");
    let v0 = 0.1;
    let mut s = pair(&sc, 0.05, [v0, 0.0, 0.0], [0.0; 3]);
    collide(&mut s);
    let e = (s.st.vel[1][0] - s.st.vel[0][0]) / v0;
    assert!((e - 1.0).abs() < 1e-3, "e = {e}");
}

/// Tangential velocity of the contact point of i relative to j, in the plane normal to the
/// current line of centres (the normal tilts a little during an oblique impact).
fn vt_contact(s: &Sim) -> [f64; 3] {
    let (p, v, w) = (&s.st.pos, &s.st.vel, &s.st.omega);
    let d = [p[0][0] - p[1][0], p[0][1] - p[1][1], p[0][2] - p[1][2]];
    let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let n = [d[0] / r, d[1] / r, d[2] / r];
    let vr = [v[0][0] - v[1][0], v[0][1] - v[1][1], v[0][2] - v[1][2]];
    let ws = [
        0.5 * (w[0][0] + w[1][0]),
        0.5 * (w[0][1] + w[1][1]),
        0.5 * (w[0][2] + w[1][2]),
    ];
    let wxn = [
        ws[1] * n[2] - ws[2] * n[1],
        ws[2] * n[0] - ws[0] * n[2],
        ws[0] * n[1] - ws[1] * n[0],
    ];
    let vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
    [
        vr[0] - vn * n[0] - wxn[0],
        vr[1] - vn * n[1] - wxn[1],
        vr[2] - vn * n[2] - wxn[2],
    ]
}

#[test]
fn oblique_sticking_limit_reverses_tangential_velocity_by_et() {
    // mu large: the contact never slides. With kt = 2/7 kn and gamma_t for mass (2/7) m_eff,
    // the tangential oscillator has the normal one's frequency and damping ratio, so over one
    // contact the contact-point tangential velocity becomes -e_t times its initial value.
    // Small v_n keeps the tilt of the line of centres (~ v_n t_c / d) negligible.
    for (cap, tol) in [("elastic", 0.01), ("total", 0.06)] {
        let sc = scene(&format!("en = 0.7\nmu = 10.0\ncoulomb_normal = \"{cap}\""));
        let (vn, vt) = (0.002, 0.0002);
        let mut s = pair(&sc, 0.001, [vn, vt, 0.0], [0.0; 3]);
        let vt0 = vt_contact(&s)[1];
        collide(&mut s);
        let ratio = vt_contact(&s)[1] / vt0;
        eprintln!("sticking ({cap} cap): vt_after / vt_before = {ratio:.4} (analytic -e_t = -0.7)");
        assert!((ratio + 0.7).abs() < 0.7 * tol, "{cap}: ratio {ratio}");
    }
}

#[test]
fn oblique_sliding_limit_gives_coulomb_impulse() {
    // Large tangential velocity, small mu: gross sliding for the whole contact, so the
    // tangential impulse is mu times the normal impulse. With the cap on the elastic normal
    // force the normal impulse is exactly m_eff (1 + e_n) v_n (the dashpot integrates to zero
    // over a contact). The spin, driven by the tangential force alone, must then change by
    // R dw = R^2 mu m_eff (1 + e_n) v_n / I; the translational change of i along the tangent
    // is mu (1 + e_n) v_n / 2 (up to the small tilt of the line of centres).
    for (cap, tol) in [("elastic", 0.01), ("total", 0.05)] {
        let sc = scene(&format!("en = 0.7\nmu = 0.05\ncoulomb_normal = \"{cap}\""));
        let d = sc.derived();
        let (vn, vt) = (0.002, 0.001);
        let mut s = pair(&sc, 0.001, [vn, vt, 0.0], [0.0; 3]);
        collide(&mut s);
        let e = (s.st.vel[1][0] - s.st.vel[0][0]) / vn;
        let rw = -0.5 * s.st.omega[0][2];
        let inertia = d.mass / 10.0;
        let want_rw = 0.25 * 0.05 * d.meff * (1.0 + e) * vn / inertia;
        let dv = vt - s.st.vel[0][1];
        let want_dv = 0.05 * (1.0 + e) * vn / 2.0;
        eprintln!(
            "sliding ({cap} cap): R dw = {rw:.5e} (analytic {want_rw:.5e}), dv_t = {dv:.5e} (analytic {want_dv:.5e}), e = {e:.4}"
        );
        assert!(
            (rw - want_rw).abs() / want_rw < tol,
            "{cap}: R w {rw} want {want_rw}"
        );
        // the normal force tilts with the line of centres and adds to the y impulse: 5 %
        assert!(
            (dv - want_dv).abs() / want_dv < 0.05,
            "{cap}: dv {dv} want {want_dv}"
        );
        assert!(
            s.st.omega[0][2] < 0.0,
            "spin sense: friction on i along -y at its +x side spins it about -z"
        );
    }
}

#[test]
fn sliding_rules_differ_only_while_sliding() {
    let a = scene("en = 0.7\nmu = 10.0\nsliding = \"spring-and-dashpot\"");
    let b = scene("en = 0.7\nmu = 10.0\nsliding = \"spring-only\"");
    let run = |sc: &Scene| {
        let mut s = pair(sc, 0.001, [0.002, 0.0002, 0.0], [0.0; 3]);
        collide(&mut s);
        s.st.vel[0]
    };
    assert_eq!(run(&a), run(&b), "no sliding: identical");
    let a = scene("en = 0.7\nmu = 0.05\nsliding = \"spring-and-dashpot\"");
    let b = scene("en = 0.7\nmu = 0.05\nsliding = \"spring-only\"");
    let run = |sc: &Scene| {
        let mut s = pair(sc, 0.001, [0.002, 0.001, 0.0], [0.0; 3]);
        collide(&mut s);
        s.st.vel[0][1]
    };
    let (va, vb) = (run(&a), run(&b));
    assert!(va != vb);
}

#[test]
fn elastic_frictionless_gas_conserves_energy() {
    let text = r#"
name = "elastic_gas"
seed = 7
[particles]
count = 100
[contact]
en = 1.0
mu = 0.0
[preparation]
nu0 = 0.3
mu0 = 0.0
nu = 0.3
gas_temperature = 1e-3
[shear]
rate = 0.0
strain = 0.1
"#;
    let sc = Scene::from_toml_str(text, "g.toml").unwrap();
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.0, 1).unwrap();
    assert!(!s.spec.damp && !s.spec.fric);
    let energy = |s: &Sim| s.kinetic_energy() + s.elastic_energy_and_max_overlap().0;
    let e0 = energy(&s);
    let mut max_err = 0.0f64;
    let (mut first, mut last) = (0.0, 0.0);
    let steps = 100_000;
    let block = steps / 10;
    for k in 0..steps {
        s.step(false);
        if k % 100 == 0 {
            let e = energy(&s);
            max_err = max_err.max((e - e0).abs() / e0);
            if k < block {
                first += e;
            } else if k >= steps - block {
                last += e;
            }
        }
    }
    let nb = (block / 100) as f64;
    let drift = (last / nb - first / nb) / e0;
    eprintln!("elastic gas, 1e5 steps: max |dE|/E0 = {max_err:.3e}, drift = {drift:.3e}");
    assert!(max_err < 5e-3, "energy error {max_err}");
    assert!(drift.abs() < 5e-4, "energy drift {drift}");
}

/// The Hertzian normal force of a scene's `contact.normal = "hertz"` (`NormalModel::Hertz`,
/// k_n delta^(3/2)), undamped, head on: the
/// largest overlap is (5 m* v0^2 / (4 k_n))^(2/5) and the contact lasts
/// 2 delta_max / v0 * int_0^1 (1 - x^(5/2))^(-1/2) dx = 2.94328 delta_max / v0 (the integral is
/// (2/5) B(2/5, 1/2) = 1.471640); the rebound is elastic. Run twice: through the scalar loop
/// (no dashpots) and through the frictional damped loop (SIMD where the CPU has it) with zero
/// dashpots, which must give the same trajectory bit for bit.
#[test]
fn hertz_head_on_overlap_duration_and_rebound() {
    use granshear_engine::contact::NormalModel;
    let sc = scene("normal = \"hertz\"\nen = 1.0\nmu = 0.3");
    // dt from the linear formula with k_n d^(1/2) = k_n here (d = 1)
    let lin = scene("en = 1.0\nmu = 0.3");
    assert_eq!(sc.derived(), lin.derived());
    let d = sc.derived();
    let v0 = 0.1;
    let meff = d.mass / 2.0;
    let kn = sc.contact.kn;
    let dmax = (5.0 * meff * v0 * v0 / (4.0 * kn)).powf(0.4);
    let tc = 2.0 * 1.471_640 * dmax / v0;
    let mut ends = vec![];
    for damp in [false, true] {
        let mut s = pair(&sc, 0.05, [v0, 0.0, 0.0], [0.0; 3]);
        let law = s.law;
        assert_eq!(law.normal, NormalModel::Hertz);
        let st = s.st.clone();
        s = Sim::new(st, SimBox::cubic(20.0), law, d.dt, 0.2, 1, damp).unwrap();
        assert_eq!((s.spec.fric, s.spec.damp), (true, damp));
        // the largest overlap, sampled every step, and the duration
        let mut peak = 0.0f64;
        let dt = s.dt;
        let (mut prev, mut t, mut t_in) = (overlap(&s), 0.0, None);
        let tcoll = loop {
            s.step(false);
            t += dt;
            let o = overlap(&s);
            peak = peak.max(o);
            if prev <= 0.0 && o > 0.0 && t_in.is_none() {
                t_in = Some(t - dt * o / (o - prev));
            }
            if prev > 0.0 && o <= 0.0 {
                break t - dt * o / (o - prev) - t_in.unwrap();
            }
            assert!(t < 100.0, "no separation");
            prev = o;
        };
        let e = (s.st.vel[1][0] - s.st.vel[0][0]) / v0;
        eprintln!(
            "damp {damp}: delta_max {peak:.5} vs {dmax:.5}, contact {tcoll:.4} vs {tc:.4} ({} steps), e {e:.6}",
            (tcoll / dt).round()
        );
        assert!(
            (peak - dmax).abs() / dmax < 2e-3,
            "delta_max {peak} vs {dmax}"
        );
        assert!((tcoll - tc).abs() / tc < 1e-3, "duration {tcoll} vs {tc}");
        assert!((e - 1.0).abs() < 1e-3, "e = {e}");
        // linear spring of the same k_n: a different duration (pi sqrt(m*/k_n))
        let tc_lin = std::f64::consts::PI * (meff / kn).sqrt();
        assert!(
            (tcoll - tc_lin).abs() / tc_lin > 0.3,
            "{tcoll} vs linear {tc_lin}"
        );
        ends.push((s.st.pos.clone(), s.st.vel.clone()));
    }
    let bits = |v: &Vec<[f64; 3]>| v.iter().map(|a| a.map(f64::to_bits)).collect::<Vec<_>>();
    assert_eq!(
        bits(&ends[0].0),
        bits(&ends[1].0),
        "positions, scalar vs damped loop"
    );
    assert_eq!(
        bits(&ends[0].1),
        bits(&ends[1].1),
        "velocities, scalar vs damped loop"
    );
}
