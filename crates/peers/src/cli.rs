//! Command line of the peers: `granshear deck` (generate a deck) and `granshear external`
//! (generate, run the program, parse its log into DIR/series.csv + DIR/run.json). LAMMPS and
//! LIGGGHTS go through [`crate::deck`] and [`crate::run`]; Yade through [`crate::yade`].

use crate::deck::{generate, Start, DATA_NAME, INPUT_NAME};
use crate::run::{run_external, start_state, ExternalOptions, StartFrom};
use crate::Code;
use anyhow::{bail, Context, Result};
use granshear_scene::Scene;
use granshear_series::Specimen;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// Which peer program.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CodeArg {
    Lammps,
    Liggghts,
    /// Yade (a generated Python script; from a prepared specimen only, see `crate::yade`).
    Yade,
}

impl CodeArg {
    /// The deck-based program (LAMMPS, LIGGGHTS), or None for Yade.
    fn deck_code(self) -> Option<Code> {
        match self {
            CodeArg::Lammps => Some(Code::Lammps),
            CodeArg::Liggghts => Some(Code::Liggghts),
            CodeArg::Yade => None,
        }
    }
}

/// Yade starts from a granshear-prepared specimen only: the specimen of `--specimen`.
fn yade_specimen(a: &DeckSource) -> Result<Specimen> {
    match (a.from, &a.specimen) {
        (FromArg::Specimen, Some(p)) => Ok(Specimen::read(p)?),
        _ => bail!(
            "--code yade runs from a granshear-prepared specimen only: give --from specimen --specimen FILE (a specimen.json from `granshear prepare` or `granshear run`); the Yade script does not run the preparation"
        ),
    }
}

fn yade_deck(a: &DeckSource, scene: &Scene) -> Result<ExitCode> {
    let law = crate::yade::law_for(scene)?;
    let sp = yade_specimen(a)?;
    let deck = crate::yade::generate(scene, law, &sp)?;
    deck.write(&a.out)?;
    println!(
        "wrote {} and {} (yade script, law {}, for scene `{}`, start specimen, sha256 {})",
        a.out.join(crate::yade::SCRIPT_NAME).display(),
        a.out.join(DATA_NAME).display(),
        law.name(),
        scene.name,
        deck.hash()
    );
    Ok(ExitCode::SUCCESS)
}

fn yade_external(args: &ExternalArgs, scene: &Scene) -> Result<ExitCode> {
    let a = &args.src;
    let timeout = peer_timeout(args.peer_timeout)?;
    if args.ranks != 1 {
        bail!(
            "--ranks {} is invalid with --code yade: allowed 1 (Yade runs on one thread, yade -j1)",
            args.ranks
        );
    }
    // Everything that can be refused is refused before Yade starts.
    let law = crate::yade::law_for(scene)?;
    let sp = yade_specimen(a)?;
    crate::yade::find_yade()?;
    use granshear_series::outdir;
    outdir::check_dir(&a.out)?;
    let me = outdir::RunIdentity {
        code: "yade".into(),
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
            crate::yade::LOG_NAME,
            crate::yade::OUTPUT_NAME,
            crate::yade::FINAL_NAME,
            crate::yade::SCRIPT_NAME,
            DATA_NAME,
        ],
    )?;
    let note = format!(
        "start: prepared specimen {} (tangential springs not transferable, started at zero)",
        a.specimen
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    );
    let r = crate::yade::run(scene, law, &sp, &note, &a.out, timeout)
        .with_context(|| format!("yade run of scene `{}`", scene.name))?;
    let meta = r.meta;
    println!(
        "yade {} (law {}): {} shear steps in {:.2} s ({:.0} steps/s, {:.3e} particle-steps/s); series in {}",
        meta.code_version,
        law.name(),
        meta.steps,
        meta.wall_time_s,
        meta.steps_per_s,
        meta.particle_steps_per_s,
        a.out.join("series.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}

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
    #[arg(long, value_enum)]
    pub code: CodeArg,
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

/// `granshear deck SCENE --code lammps|liggghts|yade --out DIR [--from gas|specimen] [--specimen FILE]`
#[derive(Debug, clap::Args)]
pub struct DeckArgs {
    #[command(flatten)]
    pub src: DeckSource,
}

/// `gas` makes the random gas of `--from gas` (see [`GasMaker`]).
pub fn deck_main(args: DeckArgs, gas: GasMaker) -> Result<ExitCode> {
    let a = args.src;
    let scene = Scene::load(&a.scene)?;
    check_start(a.from, &a.specimen)?;
    let Some(code) = a.code.deck_code() else {
        return yade_deck(&a, &scene);
    };
    // Check the conventions before any work (and before writing anything).
    crate::deck::input_script(&scene, code, crate::deck::StartMode::Gas)?;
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
        a.out.join(INPUT_NAME).display(),
        a.out.join(DATA_NAME).display(),
        code,
        scene.name,
        deck.mode.name(),
        deck.hash()
    );
    Ok(ExitCode::SUCCESS)
}

/// `granshear external SCENE --code lammps|liggghts|yade --out DIR [--from gas|specimen] [--specimen FILE]`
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
    check_start(a.from, &a.specimen)?;
    let Some(code) = a.code.deck_code() else {
        return yade_external(&args, &scene);
    };
    let timeout = peer_timeout(args.peer_timeout)?;
    if !(1..=crate::run::MAX_RANKS).contains(&args.ranks) {
        bail!(
            "--ranks {} is invalid: allowed 1 ..= {} MPI ranks",
            args.ranks,
            crate::run::MAX_RANKS
        );
    }
    // Everything that can be refused is refused before the program starts.
    crate::deck::input_script(&scene, code, crate::deck::StartMode::Gas)?;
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
            INPUT_NAME,
            DATA_NAME,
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

/// A progress bar over the shear steps, or None when off or stderr is not a terminal.
pub fn progress_bar(on: bool, steps: u64, code: Code) -> Option<indicatif::ProgressBar> {
    if !on || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = indicatif::ProgressBar::new(steps);
    let style = indicatif::ProgressStyle::with_template(&format!(
        "{code} {{msg}} [{{bar:40}}] {{pos}}/{{len}} steps, {{per_sec}}, eta {{eta}}"
    ))
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    b.set_style(style);
    Some(b)
}
