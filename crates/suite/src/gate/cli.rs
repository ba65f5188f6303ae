//! `granshear gate [--gate FILE] [--inject FAULT] [--simd LEVELS] [--threads N,...] [--json] [--junit FILE]` and
//! `granshear gate accept --why TEXT [--peers]`. Exit codes: 0 pass, 1 fail, 2 unusable input
//! or an error (returned to the root, which prints `error: ...`).

use super::check::{accept, run_gate, GateOptions, Injection};
use super::spec::GateSpec;
use std::path::PathBuf;
use std::process::ExitCode;

/// Run the physics gate (the gate scenes with the current engine against the stored baselines),
/// or accept the current runs as the new baselines.
#[derive(Debug, clap::Args)]
pub struct GateArgs {
    #[command(subcommand)]
    pub action: Option<GateAction>,
    /// Gate file (default: decks/gate/gate.toml).
    #[arg(long, global = true)]
    pub gate: Option<PathBuf>,
    /// Directory for the current runs (default: <tmp>/granshear-gate).
    #[arg(long, global = true)]
    pub work: Option<PathBuf>,
    /// Runs at the same time (default: the gate file's `workers`); `--workers` is an alias.
    #[arg(long = "jobs", alias = "workers", value_name = "N", global = true)]
    pub workers: Option<usize>,
    /// No progress lines on stderr.
    #[arg(long, global = true)]
    pub quiet: bool,
    /// Prove the gate: apply a deliberate physics error to every scene (kt-scale=1.2, en=0.6,
    /// mu=0.25, no-tangent-projection, no-le-velocity-shift, wrong-meff, dashpot-wrong-mass,
    /// cap-spring-only, torque-j-sign, kt-default-1-3, le-offset-late, sxz-sign; in the
    /// preparation only: prep-mu0-as-mu, prep-nu-scale=F, prep-nu0=V, prep-no-relax-threshold;
    /// docs/MUTANTS.md). The gate must fail.
    #[arg(long)]
    pub inject: Option<String>,
    /// Print the report as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the result as JUnit XML to FILE (a test case per check, for CI dashboards).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// SIMD levels of the pair loop to run every scene on: `all` (every level this CPU has:
    /// scalar, avx2, avx512), `widest`, or a comma list of scalar, avx2, avx512. The narrower
    /// levels must give the widest one's bits.
    #[arg(long, default_value = "all")]
    pub simd: String,
    /// Thread counts to run every scene with, comma-separated (each path is judged against the
    /// baseline, which was accepted with 1).
    #[arg(long, default_value = "1,2", value_delimiter = ',')]
    pub threads: Vec<usize>,
}

/// The SIMD levels named by `--simd`.
fn simd_levels(arg: &str) -> Result<Vec<u8>, String> {
    let have = granshear_engine::cpu::simd_available();
    let allowed = "allowed: all, widest, or a comma list of scalar, avx2, avx512";
    match arg.trim() {
        "all" => return Ok((0..=have).collect()),
        "widest" => return Ok(vec![have]),
        _ => {}
    }
    arg.split(',')
        .map(|w| match w.trim() {
            "scalar" => Ok(0),
            "avx2" => Ok(1),
            "avx512" => Ok(2),
            x => Err(format!("--simd {arg:?}: {x:?} is not a level; {allowed}")),
        })
        .collect()
}

#[derive(Debug, clap::Subcommand)]
pub enum GateAction {
    /// Store the current runs as the new baselines (a deliberate act: say why).
    Accept(AcceptArgs),
}

#[derive(Debug, clap::Args)]
pub struct AcceptArgs {
    /// Why the new baseline is right (recorded in PROVENANCE.json and HISTORY.jsonl).
    #[arg(long)]
    pub why: String,
    /// Who accepts (default: $GRANSHEAR_USER, git user.name, $USER).
    #[arg(long)]
    pub who: Option<String>,
    /// Also run the scenes' peer codes (LAMMPS) on the same specimens and store their series.
    #[arg(long)]
    pub peers: bool,
}

pub fn main(a: GateArgs) -> anyhow::Result<ExitCode> {
    let path = a.gate.clone().unwrap_or_else(GateSpec::default_path);
    let spec = GateSpec::load(&path)?;
    let inject = match &a.inject {
        Some(s) => Some(s.parse::<Injection>().map_err(anyhow::Error::msg)?),
        None => None,
    };
    let levels = simd_levels(&a.simd).map_err(anyhow::Error::msg)?;
    if a.threads.is_empty() {
        anyhow::bail!("--threads: give at least one thread count (allowed 1 ..= 64)");
    }
    let paths = a
        .threads
        .iter()
        .flat_map(|&threads| {
            levels
                .iter()
                .map(move |&simd| super::check::KernelPath { simd, threads })
        })
        .collect();
    let opts = GateOptions {
        work: a
            .work
            .clone()
            .unwrap_or_else(|| std::env::temp_dir().join("granshear-gate")),
        inject,
        workers: a.workers,
        progress: !a.quiet,
        threads: 1,
        paths,
    };
    match a.action {
        Some(GateAction::Accept(acc)) => {
            let done = accept(&spec, &opts, &acc.why, acc.who, acc.peers)?;
            for d in done {
                println!(
                    "accepted {} -> {} (the gate said before: {}){}",
                    d.scene,
                    d.dir,
                    d.gate_before,
                    if d.peers.is_empty() {
                        String::new()
                    } else {
                        format!("; peers: {}", d.peers.join(", "))
                    }
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        None => {
            let r = run_gate(&spec, &opts)?;
            if let Some(f) = &a.junit {
                let (generated, _) = granshear_report::page::utc_now();
                let ts = granshear_report::page::rfc3339(&generated).unwrap_or_default();
                let required = |name: &str| {
                    spec.scenes
                        .iter()
                        .zip(&spec.file.scene)
                        .find(|(s, _)| s.name == name)
                        .is_none_or(|(_, g)| g.peers_required)
                };
                granshear_series::atomic_write(f, r.to_junit(&ts, &required).as_bytes())?;
            }
            if a.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                print!("{}", r.render_text());
            }
            Ok(if r.pass {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
    }
}
