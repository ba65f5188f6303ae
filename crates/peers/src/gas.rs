//! The random gas of stage (i), the common start of `--from gas` decks: taken from the engine
//! (`granshear_engine::random_gas`) so that granshear and the peers start from the same state.

use crate::PeerError;
use granshear_scene::Scene;
use granshear_series::Specimen;

/// The scene's random gas (deterministic from `scene.seed`).
pub fn random_gas(scene: &Scene) -> Result<Specimen, PeerError> {
    granshear_engine::random_gas(scene)
        .map_err(|e| PeerError::Input(format!("scene `{}`: random gas: {e}", scene.name)))
}
