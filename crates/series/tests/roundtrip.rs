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
