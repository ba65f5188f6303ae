//! Property: any series of finite (or NaN, i.e. "not measured") values survives
//! write -> read bit for bit, so a comparison never sees a number the producer did not write.

use granshear_series::{parse_series, series_to_csv, Sample};
use proptest::prelude::*;
use std::path::Path;

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
        1 => Just(f64::NAN),
    ]
}

proptest! {
    #[test]
    fn csv_round_trip_is_bit_exact(
        rows in proptest::collection::vec((value(), value(), value(), value(), value()), 1..40),
        z in proptest::num::f64::NORMAL,
        p in proptest::num::f64::NORMAL,
    ) {
        let samples: Vec<Sample> = rows
            .iter()
            .enumerate()
            .map(|(k, &(a, b, c, d, e))| Sample {
                step: k as u64 * 7,
                t: k as f64 * 0.25,
                strain: k as f64 * 1e-3,
                z,
                p,
                temp: a,
                sxz: b,
                ekin: c,
                eel: d,
                max_overlap: e,
                ..Sample::default()
            })
            .collect();
        let text = series_to_csv(&samples);
        let back = parse_series(Path::new("prop.csv"), &text).unwrap();
        prop_assert_eq!(back.len(), samples.len());
        for (x, y) in samples.iter().zip(&back) {
            for (u, v) in [(x.temp, y.temp), (x.sxz, y.sxz), (x.ekin, y.ekin), (x.eel, y.eel),
                           (x.max_overlap, y.max_overlap), (x.z, y.z), (x.p, y.p)] {
                if u.is_nan() {
                    prop_assert!(v.is_nan());
                } else {
                    prop_assert_eq!(u.to_bits(), v.to_bits());
                }
            }
            prop_assert_eq!(x.step, y.step);
        }
    }
}

proptest! {
    /// A prepared specimen written and read back holds the same bits (serde_json's
    /// `float_roundtrip`): a run from `specimen.json` and a run from the specimen in memory are
    /// the same run.
    #[test]
    fn specimen_round_trip_is_bit_exact(
        pos in proptest::collection::vec(
            (proptest::num::f64::NORMAL, proptest::num::f64::NORMAL, proptest::num::f64::NORMAL), 2..30),
        shear in proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL,
    ) {
        use granshear_series::specimen::{ContactHistory, Specimen};
        let n = pos.len();
        let v: Vec<[f64; 3]> = pos.iter().map(|&(a, b, c)| [a, b, c]).collect();
        let sp = Specimen {
            format_version: granshear_series::specimen::SPECIMEN_VERSION,
            preparation_hash: "h".into(),
            scene_name: "prop".into(),
            seed: 1,
            lx: 7.123_456_789_012_346,
            ly: 7.1,
            lz: 7.3,
            le_offset: 0.0,
            diameter: vec![1.0; n],
            mass: vec![std::f64::consts::PI / 6.0; n],
            pos: v.clone(),
            vel: v.iter().map(|x| [x[1] * 1e-7, x[2], x[0] * 3.3e-9]).collect(),
            omega: v.iter().map(|x| [x[2], x[0], x[1]]).collect(),
            contacts: vec![ContactHistory { i: 0, j: 1, image: [0, 0, 1], shear: [shear, -shear / 3.0, 1e-300] }],
            z0: 4.123456789,
            p0: 1.9e-3 / 7.0,
            ke_final: 1e-13 / 3.0,
            stage_times: [50.0, 1.0 / 3.0, 2.0 / 7.0],
            wall_time_s: 0.1,
        };
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("specimen.json");
        sp.write(&f).unwrap();
        let back = Specimen::read(&f).unwrap();
        let bits = |s: &Specimen| -> Vec<u64> {
            s.pos.iter().chain(&s.vel).chain(&s.omega).flatten()
                .chain(s.contacts.iter().flat_map(|c| c.shear.iter()))
                .chain([s.lx, s.z0, s.p0, s.ke_final].iter())
                .map(|x| x.to_bits()).collect()
        };
        prop_assert_eq!(bits(&sp), bits(&back));
    }
}
