//! Scenes shared by the engine's integration tests.

#![allow(dead_code)] // each test file uses some of them

use granshear_scene::Scene;

/// A scene of `n` particles prepared as a cold gas at nu (compressed from nu0 = nu, friction
/// `mu0` while preparing) and sheared at rate 1e-2 in Lees-Edwards, with seed `seed`.
pub fn sheared(n: usize, seed: u64, nu: f64, mu0: f64) -> Scene {
    let text = format!(
        r#"
name = "sheared"
seed = {seed}
[particles]
count = {n}
[preparation]
nu0 = {nu}
mu0 = {mu0}
nu = {nu}
gas_temperature = 1e-5
[shear]
rate = 1e-2
strain = 1.0
"#
    );
    Scene::from_toml_str(&text, "sheared.toml").unwrap()
}

/// [`sheared`] dense and frictional: nu = 0.6, mu0 = 0.3.
pub fn dense_sheared(n: usize, seed: u64) -> Scene {
    sheared(n, seed, 0.6, 0.3)
}
