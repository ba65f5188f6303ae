//! Command line of the peers: `granshear deck` (generate a deck) and `granshear external`
//! (generate, run the program, parse its log into DIR/series.csv + DIR/run.json).

use crate::deck::{generate, Start};
use crate::run::{run_external, start_state, ExternalOptions, StartFrom};
use crate::Code;
use anyhow::{bail, Context, Result};
use granshear_scene::Scene;
use granshear_series::Specimen;
use std::path::PathBuf;
use std::process::ExitCode;

/// Start of the deck.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FromArg {
    /// The same random gas granshear starts from; the program runs the whole preparation.
    Gas,
    /// A granshear-prepared specimen (give --specimen); the program only shears.
    Specimen,
}

/// Makes the random gas of stage (i) of a scene. The peers do not make it: the caller passes the
/// engine's (`granshear_engine::random_gas`), so that a `--from gas` deck starts from the state
/// granshear starts from.
pub type GasMaker<'a> = &'a dyn Fn(&Scene) -> Result<Specimen>;

/// The deck's start mode for `--from` (a peer may refuse one: Yade runs from a specimen only).
fn start_mode(from: FromArg) -> crate::deck::StartMode {
    match from {
        FromArg::Gas => crate::deck::StartMode::Gas,
        FromArg::Specimen => crate::deck::StartMode::Specimen,
    }
}

fn check_start(from: FromArg, specimen: &Option<PathBuf>) -> Result<()> {
    match (from, specimen) {
        (FromArg::Gas, None) | (FromArg::Specimen, Some(_)) => Ok(()),
        (FromArg::Gas, Some(_)) => bail!("--specimen is only used with --from specimen"),
        (FromArg::Specimen, None) => {
            bail!("--from specimen needs --specimen FILE (a specimen.json from `granshear prepare` or `granshear run`)")
        }
    }
}

fn start_from(
    scene: &Scene,
    from: FromArg,
    specimen: &Option<PathBuf>,
    gas: GasMaker,
) -> Result<StartFrom> {
    check_start(from, specimen)?;
    match (from, specimen) {
        (FromArg::Gas, None) => {
            Ok(StartFrom::Gas(Box::new(gas(scene).with_context(|| {
                format!("scene `{}`: random gas", scene.name)
            })?)))
        }
        (FromArg::Gas, Some(_)) => bail!("--specimen is only used with --from specimen"),
        (FromArg::Specimen, Some(p)) => Ok(StartFrom::Specimen(p.clone())),
        (FromArg::Specimen, None) => {
            bail!("--from specimen needs --specimen FILE (a specimen.json from `granshear prepare` or `granshear run`)")
        }
    }
}

/// What both `deck` and `external` take: the scene, the program, where to write, and the start.
#[derive(Debug, clap::Args)]
pub struct DeckSource {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// The peer program: a registered peer (`granshear_peers::registry`).
    #[arg(long, value_enum)]
    pub code: Code,
    /// Output directory: in.granshear and data.granshear (and, for `external`, the log,
    /// series.csv and run.json) are written there.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value = "gas")]
    pub from: FromArg,
    /// Prepared specimen (with --from specimen).
    #[arg(long)]
    pub specimen: Option<PathBuf>,
}

/// `granshear deck SCENE --code lammps|liggghts --out DIR [--from gas|specimen] [--specimen FILE]`
#[derive(Debug, clap::Args)]
pub struct DeckArgs {
    #[command(flatten)]
    pub src: DeckSource,
}

/// `gas` makes the random gas of `--from gas` (see [`GasMaker`]).
pub fn deck_main(args: DeckArgs, gas: GasMaker) -> Result<ExitCode> {
    let a = args.src;
    let scene = Scene::load(&a.scene)?;
    let code = a.code;
    check_start(a.from, &a.specimen)?;
    // Check the conventions before any work (and before writing anything).
    crate::deck::input_script(&scene, code, start_mode(a.from))?;
    let from = start_from(&scene, a.from, &a.specimen, gas)?;
    let state = start_state(&from)?;
    let start = match from {
        StartFrom::Gas(_) => Start::Gas(&state),
        StartFrom::Specimen(_) => Start::Specimen(&state),
    };
    let deck = generate(&scene, code, start)?;
    deck.write(&a.out)?;
    println!(
        "wrote {} and {} ({} deck for scene `{}`, start {}, deck sha256 {})",
        a.out.join(code.input_name()).display(),
        a.out.join(code.data_name()).display(),
        code,
        scene.name,
        deck.mode.name(),
        deck.hash()
    );
    Ok(ExitCode::SUCCESS)
}

/// `granshear external SCENE --code lammps|liggghts --out DIR [--from gas|specimen] [--specimen FILE]`
#[derive(Debug, clap::Args)]
pub struct ExternalArgs {
    #[command(flatten)]
    pub src: DeckSource,
    /// Threads asked for (the peers run single-threaded; a larger value is noted in run.json).
    #[arg(long)]
    pub threads: Option<usize>,
    /// MPI ranks: more than 1 runs the same deck under `mpirun -np RANKS`.
    #[arg(long, default_value_t = 1)]
    pub ranks: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Wall-time limit of the program in seconds (default: the expected steps at a conservative
    /// throughput, see `granshear_peers::run::time_limit`). Past it the program and its process
    /// group are killed and the run is an error.
    #[arg(long, value_name = "SECONDS")]
    pub peer_timeout: Option<f64>,
    /// Replace the results of another run (another code, scene or seed) found in --out.
    #[arg(long)]
    pub force: bool,
}

/// `--peer-timeout` as a duration: a finite number of seconds in [1, 1e7].
pub fn peer_timeout(s: Option<f64>) -> Result<Option<std::time::Duration>> {
    match s {
        None => Ok(None),
        Some(v) if v.is_finite() && (1.0..=1e7).contains(&v) => {
            Ok(Some(std::time::Duration::from_secs_f64(v)))
        }
        Some(v) => bail!("--peer-timeout {v} is invalid: allowed 1 ..= 1e7 seconds"),
    }
}

/// `gas` makes the random gas of `--from gas` (see [`GasMaker`]).
pub fn external_main(args: ExternalArgs, gas: GasMaker) -> Result<ExitCode> {
    let a = &args.src;
    let scene = Scene::load(&a.scene)?;
    let code = a.code;
    check_start(a.from, &a.specimen)?;
    let timeout = peer_timeout(args.peer_timeout)?;
    if !(1..=crate::run::MAX_RANKS).contains(&args.ranks) {
        bail!(
            "--ranks {} is invalid: allowed 1 ..= {} MPI ranks",
            args.ranks,
            crate::run::MAX_RANKS
        );
    }
    // Everything that can be refused is refused before the program starts.
    crate::deck::input_script(&scene, code, start_mode(a.from))?;
    crate::run::find_program(code)?;
    if let Some(p) = &a.specimen {
        granshear_series::Specimen::read(p)?;
    }
    use granshear_series::outdir;
    outdir::check_dir(&a.out)?;
    let me = outdir::RunIdentity {
        code: code.name().into(),
        scene_name: scene.name.clone(),
        seed: scene.seed,
        scene_hash: scene.hash(),
    };
    outdir::claim_run_dir(
        &a.out,
        &me,
        args.force,
        false,
        &[
            "series.csv",
            "run.json",
            code.log_name(),
            "screen.txt",
            code.input_name(),
            code.data_name(),
        ],
    )?;
    let opts = ExternalOptions {
        from: start_from(&scene, a.from, &a.specimen, gas)?,
        progress: !args.quiet,
        threads: args.threads,
        timeout,
        ranks: args.ranks,
    };
    let meta = run_external(&scene, code, &a.out, &opts)
        .with_context(|| format!("{code} run of scene `{}`", scene.name))?;
    println!(
        "{} {}: {} shear steps in {:.2} s ({:.0} steps/s, {:.3e} particle-steps/s), total wall {:.2} s; series in {}",
        meta.code,
        meta.code_version,
        meta.steps,
        meta.shear_wall_time_s,
        meta.steps_per_s,
        meta.particle_steps_per_s,
        meta.wall_time_s,
        a.out.join("series.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The conventions an imported log must follow, as `granshear import --help` prints them.
pub const IMPORT_HELP: &str = "\
Yade (--code yade): the `yade.csv` that a script from `granshear deck SCENE --code yade` writes
(its `# GRANSHEAR_YADE_RUN` line names the scene hash, law, N, dt and rate; FrictVisco law only).
LAMMPS and LIGGGHTS: the log must be the program's log of a deck that runs the scene's shear as the generated decks do
(`granshear deck SCENE --code CODE --out DIR` writes one to start from):
  - `units lj` with d = rho_p = k_n = 1 (every printed number then in the series' scaling);
  - the scene's `timestep`, particle count and, for Lees-Edwards, `fix ... deform ... xz erate RATE`;
  - the shear run between the lines `print \"GRANSHEAR_SHEAR_BEGIN\"` and `print \"GRANSHEAR_SHEAR_END\"`,
    after `reset_timestep 0`, for the scene's shear steps, `thermo` at the scene's sampling interval
    (or a divisor of it);
  - thermo columns v_Z v_C v_p v_T v_sxx v_syy v_szz v_sxy v_sxz v_syz v_ekin v_ovl with the
    decks' definitions (crates/peers/src/deck.rs).
Temperature convention: v_T is T* = <|v - u(z)|^2>/3 averaged over the particles (per unit mass),
about the streaming profile u(z) = rate (z - L/2) e_x centred on the middle of the box (walls
driver: over the particles of the central measurement region only). It is not LAMMPS's
`compute temp` (2 KE/(3N - 3), about zero velocity) nor `compute temp/deform` (about rate z e_x).
A log that carries a generated deck's header must be of the same scene and seed (scene hash).
A refusal names the line and the setting, exits 2 and writes nothing.";

/// `granshear import --code lammps|liggghts|yade LOG --scene SCENE --out DIR`: a run of your own,
/// made outside granshear, as a run directory that `compare`, `critical`, `report` and suites
/// read ([`crate::import`]); the conventions the log must follow are [`IMPORT_HELP`].
#[derive(Debug, clap::Args)]
#[command(after_help = IMPORT_HELP)]
pub struct ImportArgs {
    /// The program's log (e.g. log.lammps) of your run.
    pub log: PathBuf,
    /// The peer that wrote it: a registered peer (`granshear_peers::registry`).
    #[arg(long, value_enum)]
    pub code: Code,
    /// The scene the run is of (TOML).
    #[arg(long)]
    pub scene: PathBuf,
    /// Run directory to write: series.csv and run.json (`imported: true`, `source` with the
    /// path and sha256 of the log).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace another run (another code, scene or seed) found in --out.
    #[arg(long)]
    pub force: bool,
}

/// `granshear import` (see [`ImportArgs`]).
pub fn import_main(args: ImportArgs) -> Result<ExitCode> {
    let scene = Scene::load(&args.scene)?;
    let code = args.code;
    // every check on the log before the output directory is touched
    let imp = crate::import::read(&scene, code, &args.log)?;
    use granshear_series::outdir;
    outdir::check_dir(&args.out)?;
    let me = outdir::RunIdentity {
        code: code.name().into(),
        scene_name: scene.name.clone(),
        seed: scene.seed,
        scene_hash: scene.hash(),
    };
    outdir::claim_run_dir(
        &args.out,
        &me,
        args.force,
        false,
        &["series.csv", "run.json"],
    )?;
    crate::import::write(&imp, &args.out)?;
    println!(
        "imported {} ({} {}, sha256 {}): {} rows of scene `{}` in {}",
        imp.source.path.display(),
        code,
        imp.source.code_version,
        &imp.source.sha256[..16],
        imp.samples.len(),
        scene.name,
        args.out.join("series.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}
