//! `granshear scene FILE`: validate a scene and print what every code will be given.

use anyhow::Result;
use granshear_scene::Scene;
use std::fmt::Write as _;
use std::io::Write as _;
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
    // The whole text is built first and written once: a reader that stops early (`| head`)
    // ends the write with a broken pipe, which is not an error of this command.
    let mut out = String::new();
    if a.json {
        let v = serde_json::json!({ "scene": s, "derived": d, "hash": s.hash(),
            "preparation_hash": s.preparation_hash() });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        write!(out, "{}", s.to_toml())?;
        writeln!(
            out,
            "\n# derived (scene units; shipped scenes use d = rho_p = k_n = 1)"
        )?;
        writeln!(
            out,
            "# hash = {}  preparation_hash = {}",
            s.hash(),
            s.preparation_hash()
        )?;
        writeln!(
            out,
            "# mass = {:.6}  meff = {:.6}  inertia = {:.6}",
            d.mass, d.meff, d.inertia
        )?;
        writeln!(
            out,
            "# kt = {:.6}  gamma_n = {:.6}  gamma_t = {:.6} (absolute dashpots)",
            d.kt, d.gamma_n, d.gamma_t
        )?;
        writeln!(
            out,
            "# tc = {:.6}  dt = {:.6}  L0 = {:.4}  L = {:.4}",
            d.tc, d.dt, d.l0, d.l
        )?;
        writeln!(
            out,
            "# shear steps = {}  sample every {} steps",
            d.shear_steps, d.sample_every
        )?;
    }
    match std::io::stdout().lock().write_all(out.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        r => r?,
    }
    Ok(ExitCode::SUCCESS)
}
