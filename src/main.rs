//! The `granshear` command line. Each subcommand belongs to the crate that owns that stage of the
//! data flow (scene -> engine -> series -> compare -> suite/report, peers as a second path into
//! the series); this file only dispatches. Exit codes: 0 success (or "agree"), 1 a verdict of
//! disagreement or a failed physics gate, 2 unusable input or an error.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod scene_cmd;

#[derive(Parser)]
#[command(
    name = "granshear",
    version,
    about = "DEM engine and cross-code validation harness for unsteady homogeneous granular shear"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Validate a scene file and print it resolved, with its derived parameters.
    Scene(scene_cmd::SceneArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Scene(a) => scene_cmd::main(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
