//! `granshear scene FILE`: validate a scene and print what every code will be given.

use anyhow::Result;
use granshear_scene::Scene;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct SceneArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Print JSON instead of TOML plus a table.
    #[arg(long)]
    pub json: bool,
}

pub fn main(a: SceneArgs) -> Result<ExitCode> {
    let s = Scene::load(&a.scene)?;
    let d = s.derived();
    if a.json {
        let v = serde_json::json!({ "scene": s, "derived": d, "hash": s.hash(),
            "preparation_hash": s.preparation_hash() });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", s.to_toml());
        println!("\n# derived (scene units; shipped scenes use d = rho_p = k_n = 1)");
        println!(
            "# hash = {}  preparation_hash = {}",
            s.hash(),
            s.preparation_hash()
        );
        println!(
            "# mass = {:.6}  meff = {:.6}  inertia = {:.6}",
            d.mass, d.meff, d.inertia
        );
        println!(
            "# kt = {:.6}  gamma_n = {:.6}  gamma_t = {:.6} (absolute dashpots)",
            d.kt, d.gamma_n, d.gamma_t
        );
        println!(
            "# tc = {:.6}  dt = {:.6}  L0 = {:.4}  L = {:.4}",
            d.tc, d.dt, d.l0, d.l
        );
        println!(
            "# shear steps = {}  sample every {} steps",
            d.shear_steps, d.sample_every
        );
    }
    Ok(ExitCode::SUCCESS)
}
