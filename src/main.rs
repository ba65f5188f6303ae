//! The `granshear` command line. Each subcommand belongs to the crate that owns that stage of the
//! data flow (scene -> engine -> series -> compare -> suite/report, peers as a second path into
//! the series); this file only dispatches. Exit codes: 0 success (or "agree"), 1 a verdict of
//! disagreement or a failed physics gate, 2 unusable input or an error.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod scene_cmd;

/// `--version`: the package version and the git commit, from the build
/// (`GRANSHEAR_GIT_COMMIT` at compile time, when the build sets it) or else read from the
/// source tree at run time.
fn version() -> &'static str {
    // git runs only when the version is asked for
    if !std::env::args().any(|a| a == "--version" || a == "-V") {
        return env!("CARGO_PKG_VERSION");
    }
    let commit = match option_env!("GRANSHEAR_GIT_COMMIT") {
        Some(c) if !c.is_empty() => c.to_string(),
        _ => granshear_engine::run::git_commit(),
    };
    let v = format!("{} (commit {commit})", env!("CARGO_PKG_VERSION"));
    Box::leak(v.into_boxed_str())
}

#[derive(Parser)]
#[command(
    name = "granshear",
    version = version(),
    about = "DEM engine and cross-code validation harness for unsteady homogeneous granular shear"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a validation suite (default quick) in granshear and the peers, compare, check the critical values, write a new reports/<suite>-<date>T<time>Z/ (index.html, report.json, junit.xml) and reports/index.html (exit 0 pass, 1 physics off, 2 error).
    Validate(granshear_suite::cli::ValidateArgs),
    /// Validate a scene file and print it resolved, with its derived parameters.
    Scene(scene_cmd::SceneArgs),
    /// Prepare (or reuse) a specimen and shear it: DIR/series.csv, run.json, windows.csv, specimen.json.
    Run(granshear_engine::cli::RunArgs),
    /// Run the three-step preparation only and write the specimen file.
    Prepare(granshear_engine::cli::PrepareArgs),
    /// Generate a LAMMPS or LIGGGHTS deck (input script + data file) for a scene.
    Deck(granshear_peers::cli::DeckArgs),
    /// Run a scene on LAMMPS or LIGGGHTS and parse its log into DIR/series.csv + DIR/run.json.
    External(granshear_peers::cli::ExternalArgs),
    /// Import your own LAMMPS or LIGGGHTS run (its log) as a run directory compare, critical and suites read; the log's T column must be <|v - u|^2>/3 about u(z) = rate (z - L/2) e_x (see --help).
    Import(granshear_peers::cli::ImportArgs),
    /// Compare two runs or seed ensembles: transient bands, onset, TOST on steady means (exit 0 agree, 1 not, 2 bad input).
    Compare(granshear_compare::cli::compare::CompareArgs),
    /// Critical point nu_c, Z_c of a sweep over nu at several shear rates, checked against the paper.
    Critical(granshear_compare::cli::critical::CriticalArgs),
    /// Plot runs without a suite: Z, p*, T* and sigma/mean against strain, runs overlaid, in DIR/index.html.
    Plot(granshear_report::cli::PlotArgs),
    /// The suite's report page (index.html, report.json, junit.xml, figures) from existing run directories; runs of two codes on one scene hash are compared (exit 0 pass or nothing compared, 1 physics off, 2 bad input).
    Report(granshear_suite::runs_report::ReportArgs),
    /// Physics gate: run the gate scenes with the current engine against the stored baselines (exit 0 pass, 1 fail, 2 error); `gate accept --why` stores new baselines.
    Gate(granshear_suite::gate::cli::GateArgs),
    /// Throughput against LAMMPS (steps/s, ratio), work-precision and skipping studies.
    Bench(granshear_bench::cli::BenchArgs),
    /// Run one work item of a suite (what a Slurm job of `validate --executor slurm` runs).
    #[command(hide = true)]
    SuiteWork {
        /// The work file (work.json) the driver wrote.
        file: std::path::PathBuf,
    },
}

/// The random gas the peers' `--from gas` decks start from: the engine's, so that granshear and
/// the peers start from the same state.
fn engine_gas(scene: &granshear_scene::Scene) -> anyhow::Result<granshear_series::Specimen> {
    Ok(granshear_engine::random_gas(scene)?)
}

fn main() -> ExitCode {
    granshear_series::build::set_build(granshear_series::BuildInfo {
        git_commit: env!("GRANSHEAR_BUILD_COMMIT").into(),
        git_dirty: match env!("GRANSHEAR_BUILD_DIRTY") {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        },
        rustc: env!("GRANSHEAR_BUILD_RUSTC").into(),
        target_features: env!("GRANSHEAR_BUILD_FEATURES").into(),
        simd: None,
    });
    let cli = Cli::parse();
    // Peer programs run in process groups of their own: Ctrl-C and SIGTERM reach them through
    // granshear, which ends their groups before it exits.
    if let Err(e) = granshear_peers::launch::install_signal_forwarding() {
        eprintln!("warning: signals will not be forwarded to peer programs: {e}");
    }
    let result = match cli.cmd {
        Cmd::Validate(a) => granshear_suite::cli::main(a),
        Cmd::Scene(a) => scene_cmd::main(a),
        Cmd::Run(a) => granshear_engine::cli::main(a),
        Cmd::Prepare(a) => granshear_engine::cli::prepare_main(a),
        Cmd::Deck(a) => granshear_peers::cli::deck_main(a, &engine_gas),
        Cmd::External(a) => granshear_peers::cli::external_main(a, &engine_gas),
        Cmd::Import(a) => granshear_peers::cli::import_main(a),
        Cmd::Compare(a) => granshear_compare::cli::compare::main(a),
        Cmd::Critical(a) => granshear_compare::cli::critical::main(a),
        Cmd::Plot(a) => granshear_report::cli::main(a),
        Cmd::Report(a) => granshear_suite::runs_report::main(a),
        Cmd::Gate(a) => granshear_suite::gate::cli::main(a),
        Cmd::Bench(a) => granshear_bench::cli::main(a),
        Cmd::SuiteWork { file } => granshear_suite::work::worker_main(&file),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
