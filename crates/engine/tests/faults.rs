//! The deliberate faults the gate injects (`Scene::inject_faults`, `granshear gate --inject`)
//! act where they say and nowhere else: on a short Lees-Edwards shear of a random gas, the
//! flipped sigma_xz negates that column and leaves every other bit of the series, the late
//! image offset and the wrong sign of the torque on j change the dynamics, and every faulted
//! run says so in its notes. (The k_t default is `granshear_scene`'s own test; the torque sign
//! on every pair loop is `simd_kernel.rs`'s.)

use granshear_engine::{random_gas, shear};
use granshear_scene::{Faults, Scene};
use granshear_series::Sample;

fn scene() -> Scene {
    let text = r#"
name = "faults"
seed = 5
[particles]
count = 300
[preparation]
nu0 = 0.45
mu0 = 0.0
nu = 0.45
gas_temperature = 1e-3
[shear]
rate = 5e-2
strain = 0.05
start = "affine"
"#;
    Scene::from_toml_str(text, "faults.toml").unwrap()
}

fn series(faults: Faults) -> (Vec<Sample>, Vec<String>) {
    let mut sc = scene();
    let sp = random_gas(&sc).unwrap();
    sc.inject_faults(faults);
    let (s, meta) = shear(&sc, &sp, 1, false).unwrap();
    (s, meta.notes)
}

fn bits(s: &Sample) -> Vec<u64> {
    [
        s.z, s.p, s.temp, s.sxx, s.syy, s.szz, s.sxy, s.syz, s.ekin, s.eel, s.sliding,
    ]
    .map(f64::to_bits)
    .to_vec()
}

#[test]
fn each_fault_acts_where_it_says() {
    let (clean, notes) = series(Faults::default());
    assert!(clean.len() > 3);
    assert!(!notes.iter().any(|n| n.contains("DELIBERATE FAULTS")));
    assert!(clean.iter().any(|s| s.sxz != 0.0 && s.sliding > 0.0));
    let (sxz, notes) = series(Faults {
        sxz_sign: true,
        ..Faults::default()
    });
    assert!(notes.iter().any(|n| n.contains("DELIBERATE FAULTS ACTIVE")));
    assert_eq!(sxz.len(), clean.len());
    for (a, b) in clean.iter().zip(&sxz) {
        assert_eq!(b.sxz.to_bits(), (-a.sxz).to_bits());
        assert_eq!(bits(a), bits(b));
    }
    for f in [
        Faults {
            le_offset_late: true,
            ..Faults::default()
        },
        Faults {
            torque_j_sign: true,
            ..Faults::default()
        },
    ] {
        let (s, notes) = series(f);
        assert!(notes.iter().any(|n| n.contains("DELIBERATE FAULTS ACTIVE")));
        let last = |x: &[Sample]| bits(x.last().unwrap());
        assert_ne!(last(&s), last(&clean), "{f:?} changed nothing");
    }
}
