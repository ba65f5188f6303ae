//! Helpers shared by the gate's power and trajectory tests.
#![allow(dead_code)]

use granshear_series::Specimen;

/// Move every position by up to +-eps/2 (in d), from an LCG started at `state`: a stand-in for a
/// change of round-off only (another summation order, another compiler).
pub fn perturb_from(sp: &mut Specimen, eps: f64, state: u64) {
    let mut k = state;
    for v in sp.pos.iter_mut() {
        for c in v.iter_mut() {
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (k >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            *c += eps * u;
        }
    }
}

/// [`perturb_from`] with the generator seeded by `seed`.
pub fn perturb(sp: &mut Specimen, eps: f64, seed: u64) {
    perturb_from(sp, eps, seed.wrapping_mul(0x9E3779B97F4A7C15) | 1);
}

/// An environment variable as a number, `default` when unset; panics naming it when it is not one.
pub fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{name}={v:?}: not a number"))
        })
        .unwrap_or(default)
}
