//! Dimensional analysis: results in the units of d, rho_p and k_n (paper, section 2) do not
//! depend on the unit system. Scaling d by 4, rho_p by 2 and k_n by 2 scales the length unit by
//! 4, time by 8, mass by 128, velocity by 1/2, stress by 1/2, temperature by 1/4 and energy by
//! 32: all powers of two, by which floating-point products, quotients, sums and square roots
//! scale exactly. So the same scene in the new units must give the same specimen and series,
//! in scene units, to the bit; a quantity converted with the wrong unit (or a length, time or
//! energy that is silently taken as 1) breaks it.

use granshear_engine::{prepare, shear};
use granshear_scene::Scene;
use std::path::Path;

/// A small frictional packing: N = 200 at nu = 0.62 from nu0 = 0.56 with mu0 = 0.5, short
/// stages (the relaxation ends at its time limit), then 0.04 of strain at rate 1e-2.
fn small() -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../decks/small/small_packing_nu060_r1e-3.toml");
    let mut sc = Scene::load(&p).unwrap();
    sc.particles.count = 200;
    sc.preparation.nu = 0.62;
    sc.preparation.gas_time = 20.0;
    sc.preparation.compression_time = 150.0;
    sc.preparation.max_relax_time = 100.0;
    sc.shear.rate = 1e-2;
    sc.shear.strain = 0.04;
    sc.shear.window = 0.01;
    sc
}

#[test]
fn specimen_and_series_do_not_depend_on_the_unit_system() {
    let unit = small();
    let mut scaled = unit.clone();
    scaled.particles.diameter = 4.0;
    scaled.particles.density = 2.0;
    scaled.contact.kn = 2.0;
    let (u, s) = (unit.scales(), scaled.scales());
    assert_eq!(
        [
            s.length,
            s.time,
            s.mass,
            s.velocity,
            s.stress,
            s.temperature,
            s.energy
        ],
        [4.0, 8.0, 128.0, 0.5, 0.5, 0.25, 32.0]
    );
    assert_eq!(u.time, 1.0);
    let a = prepare(&unit, 1, false).unwrap();
    let b = prepare(&scaled, 1, false).unwrap();
    // the stages last as long in t* as the scene says: to within one step, the relaxation
    // (run in blocks of 50 steps) to within 50
    let dt = unit.derived().dt / u.time;
    let pr = &unit.preparation;
    for (k, want, steps) in [
        (0, pr.gas_time, 1.0),
        (1, pr.compression_time, 1.0),
        (2, pr.max_relax_time, 50.0),
    ] {
        for sp in [&a, &b] {
            let got = sp.stage_times[k];
            assert!(
                got >= want && got < want + steps * dt,
                "stage {k}: {got} t*, want {want}"
            );
        }
    }
    assert!(
        a.ke_final > pr.ke_threshold,
        "the relaxation must end at its time limit"
    );
    // the same specimen, in scene units, to the bit
    let scaled_v3 =
        |v: &[[f64; 3]], f: f64| -> Vec<[f64; 3]> { v.iter().map(|x| x.map(|c| c / f)).collect() };
    assert_eq!(b.lx / s.length, a.lx);
    assert_eq!(scaled_v3(&b.pos, s.length), a.pos, "positions");
    assert_eq!(scaled_v3(&b.vel, s.velocity), a.vel, "velocities");
    assert_eq!(scaled_v3(&b.omega, 1.0 / s.time), a.omega, "spins");
    assert_eq!(b.contacts.len(), a.contacts.len());
    eprintln!(
        "z0 {} p0 {} contacts {} ke {}",
        a.z0,
        a.p0,
        a.contacts.len(),
        a.ke_final
    );
    assert!(a.contacts.len() > 200, "{} contacts", a.contacts.len());
    for (x, y) in b.contacts.iter().zip(&a.contacts) {
        assert_eq!((x.i, x.j, x.image), (y.i, y.j, y.image));
        assert_eq!(
            x.shear.map(|c| c / s.length),
            y.shear,
            "spring of {}-{}",
            x.i,
            x.j
        );
    }
    assert_eq!(
        [b.z0, b.p0, b.ke_final, b.stage_times[2]],
        [a.z0, a.p0, a.ke_final, a.stage_times[2]]
    );
    // the same series from the two specimens
    let (sa, _) = shear(&unit, &a, 1, false).unwrap();
    let (sb, _) = shear(&scaled, &b, 1, false).unwrap();
    assert!(sa.len() >= 4, "{} samples", sa.len());
    assert_eq!(format!("{sa:?}"), format!("{sb:?}"));
}
