//! Tests that drive the real programs. Under CI (env CI set) a missing program fails the test;
//! elsewhere it skips with a message. Each test stays well under 20 s in release.

use granshear_peers::{collision, Code};
use granshear_scene::Scene;

fn have(code: Code) -> bool {
    if granshear_peers::run::available(code) {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!(
            "CI is set but {code} is missing: install it with `{}`",
            code.install_hint()
        );
    }
    eprintln!("skipping: {code} not installed ({})", code.install_hint());
    false
}

fn collision_scene(sliding: &str) -> Scene {
    let text = format!(
        r#"
name = "two-spheres"
[particles]
count = 500
[contact]
sliding = "{sliding}"
[preparation]
nu0 = 0.5
mu0 = 0.0
nu = 0.6
[shear]
rate = 1e-3
strain = 0.1
driver = "walls"
wall_exclusion = 0.5
"#
    );
    Scene::from_toml_str(&text, "two-spheres.toml").unwrap()
}

fn check_collision(code: Code, sliding: &str) {
    if !have(code) {
        return;
    }
    let s = collision_scene(sliding);
    let dir = tempfile::tempdir().unwrap();
    let c = collision::run(&s, code, dir.path()).unwrap();
    let tc = s.derived().tc;
    eprintln!(
        "{code}: e = {:.6} (rel err {:+.3} %), tc = {:.6} vs analytic {tc:.6} (rel err {:+.3} %), {} contact steps",
        c.e,
        100.0 * (c.e / 0.7 - 1.0),
        c.tc,
        100.0 * (c.tc / tc - 1.0),
        c.contact_steps
    );
    assert!((c.e / 0.7 - 1.0).abs() < 0.005, "{code}: e = {}", c.e);
    assert!((c.tc / tc - 1.0).abs() < 0.005, "{code}: tc = {}", c.tc);
    // A wrong damping convention (absolute given where per-meff is expected) would give
    // e = restitution_for_dashpot(meff, 1, 0.11544 * pi/12) = 0.91: far outside the band.
}

#[test]
fn lammps_two_sphere_collision_matches_analytic() {
    check_collision(Code::Lammps, "spring-and-dashpot");
}

#[test]
fn liggghts_two_sphere_collision_matches_analytic() {
    check_collision(Code::Liggghts, "spring-only");
}
