//! Scenes shared by the engine's integration tests.

use granshear_scene::Scene;

/// A dense frictional scene of `n` particles (nu = 0.6, mu = 0.3, a cold gas compressed from
/// nu0 = 0.6) sheared at rate 1e-2, with seed `seed`.
pub fn dense_sheared(n: usize, seed: u64) -> Scene {
    let text = format!(
        r#"
name = "dense"
seed = {seed}
[particles]
count = {n}
[preparation]
nu0 = 0.6
mu0 = 0.3
nu = 0.6
gas_temperature = 1e-5
[shear]
rate = 1e-2
strain = 1.0
"#
    );
    Scene::from_toml_str(&text, "dense.toml").unwrap()
}
