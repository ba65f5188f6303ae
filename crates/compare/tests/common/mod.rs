//! Run metadata for the synthetic runs of this crate's tests (each test binary uses part of it).
#![allow(dead_code)]

use granshear_series::{RunMeta, FORMAT_VERSION};

/// The scene fields the comparator reads: packing fraction, shear rate, window, friction.
pub fn scene(nu: f64, rate: f64, mu: f64) -> serde_json::Value {
    serde_json::json!({
        "preparation": {"nu": nu},
        "shear": {"rate": rate, "window": 0.01},
        "contact": {"mu": mu},
    })
}

/// A complete synthetic run's metadata: code `code`, seed `seed`, scene `scene`.
pub fn meta(code: &str, seed: u64, scene: serde_json::Value) -> RunMeta {
    RunMeta {
        format_version: FORMAT_VERSION,
        code: code.into(),
        code_version: "synthetic".into(),
        git_commit: "unknown".into(),
        scene_name: "synthetic".into(),
        scene_hash: "h".into(),
        scene,
        driver: "lees-edwards".into(),
        seed,
        dt: 0.02,
        threads: 1,
        particles: 1000,
        steps: 0,
        wall_time_s: 0.0,
        shear_wall_time_s: 0.0,
        steps_per_s: 0.0,
        particle_steps_per_s: 0.0,
        complete: true,
        notes: vec![],
        build: None,
    }
}
