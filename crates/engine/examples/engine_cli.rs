//! The engine's two subcommands without the root binary (handy while other crates are being
//! edited): `cargo run -p granshear-engine --release --example engine_cli -- run SCENE --out DIR`.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    Run(granshear_engine::cli::RunArgs),
    Prepare(granshear_engine::cli::PrepareArgs),
}

fn main() -> ExitCode {
    let r = match Cli::parse().cmd {
        Cmd::Run(a) => granshear_engine::cli::main(a),
        Cmd::Prepare(a) => granshear_engine::cli::prepare_main(a),
    };
    match r {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
