//! `granshear validate`: run a suite (default `quick`), compare the codes, check the critical
//! values, write `reports/<suite>-<date>/index.html` (+ `report.md`, `report.json`, figures) and
//! exit 0 when every verdict passes, 1 when the physics is off, 2 for errors (bad input, failed
//! or missing runs).

use crate::exec::{execute, ExecOptions};
use crate::spec;
use crate::validate::{build_report, Policy};
use anyhow::Context;
use granshear_report::{write_report, Status};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct ValidateArgs {
    /// Suite: quick, ci, nightly, paper (decks/suites/NAME.toml), or a suite file.
    #[arg(long, default_value = "quick")]
    pub suite: String,
    /// Directory under which the report directory <suite>-<date>/ is written.
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// Runs at once (default: the number of cores). Each engine run uses one thread when several
    /// run at once.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Never run LAMMPS/LIGGGHTS; use the stored references in reference/peers/ where present.
    #[arg(long)]
    pub no_peers: bool,
    /// Cache of prepared specimens and finished runs (default: <repo>/cache).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Repository root (decks/, reference/); default: found upwards from the current directory.
    #[arg(long)]
    pub repo: Option<PathBuf>,
    /// After the runs, store every peer run made by the real program (now or from the cache) as
    /// the suite's reference in reference/peers/<code>_<scene>/ (needs LAMMPS/LIGGGHTS installed).
    #[arg(long, conflicts_with = "no_peers")]
    pub write_references: bool,
    /// Wall-clock seconds between checkpoints of each granshear run: an interrupted suite
    /// resumes its runs from them, to the same series.
    #[arg(long, default_value_t = 60.0)]
    pub checkpoint_every: f64,
    /// Only re-render DIR/index.html and DIR/report.md from DIR/report.json (no runs).
    #[arg(long, value_name = "DIR")]
    pub rerender: Option<PathBuf>,
    /// Print the suite's plan (runs, steps and expected CPU-hours per code, from the measured
    /// throughputs in reference/perf/plan.toml) and exit without running anything.
    #[arg(long)]
    pub plan: bool,
    /// Where the runs execute: `local` (this machine, --jobs at once) or `slurm` (every
    /// preparation and run a task of a Slurm job array; the cache must be on a file system the
    /// nodes share).
    #[arg(long, default_value = "local", value_parser = ["local", "slurm"])]
    pub executor: String,
    /// Slurm: partition (`sbatch --partition`).
    #[arg(long)]
    pub partition: Option<String>,
    /// Slurm: account (`sbatch --account`).
    #[arg(long)]
    pub account: Option<String>,
    /// Slurm: quality of service (`sbatch --qos`).
    #[arg(long)]
    pub qos: Option<String>,
    /// Slurm: an extra sbatch argument, passed as given (repeatable).
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// Slurm: resubmissions of a task that ended without a result (failed node, time limit,
    /// preemption, scancel) before it is reported as ERROR.
    #[arg(long, default_value_t = 2)]
    pub retries: u32,
    /// Slurm: wait for the jobs an earlier, interrupted driver submitted, and submit nothing new.
    #[arg(long, requires = "executor")]
    pub attach: bool,
}

/// The repository root: the first ancestor of the current directory with `decks/suites/`, else
/// the source tree this binary was built from.
pub fn find_repo() -> PathBuf {
    if let Ok(cwd) = std::env::current_dir() {
        for d in cwd.ancestors() {
            if d.join("decks/suites").is_dir() {
                return d.to_path_buf();
            }
        }
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    built.canonicalize().unwrap_or(built)
}

pub fn main(args: ValidateArgs) -> anyhow::Result<ExitCode> {
    let t0 = Instant::now();
    if let Some(dir) = &args.rerender {
        let f = dir.join("report.json");
        let text = std::fs::read_to_string(&f)
            .with_context(|| format!("--rerender: reading {}", f.display()))?;
        let report: granshear_report::Report = serde_json::from_str(&text)
            .with_context(|| format!("--rerender: {} is not a report", f.display()))?;
        write_report(dir, &report)?;
        println!(
            "{}: re-rendered {}",
            report.overall().word(),
            dir.join("index.html").display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let repo = args.repo.clone().unwrap_or_else(find_repo);
    let file = spec::resolve(&args.suite, &repo);
    if !file.is_file() {
        anyhow::bail!(
            "--suite {}: no suite file at {} (allowed: {} or a path to a suite TOML)",
            args.suite,
            file.display(),
            spec::TIERS.join(", ")
        );
    }
    let suite = spec::load(&file)?;
    if args.plan {
        let cache = args.cache.clone().unwrap_or_else(|| repo.join("cache"));
        let t = crate::work::Throughputs::embedded().with_measured(&cache);
        print!("{}", crate::plan::render(&suite, &t));
        return Ok(ExitCode::SUCCESS);
    }
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let jobs = args.jobs.unwrap_or(cores);
    if jobs == 0 || jobs > 256 {
        anyhow::bail!("--jobs {jobs}: allowed 1 ..= 256");
    }
    let opts = ExecOptions {
        repo: repo.clone(),
        cache: args.cache.clone().unwrap_or_else(|| repo.join("cache")),
        jobs,
        no_peers: args.no_peers,
        checkpoint_every_s: args.checkpoint_every,
        executor: match args.executor.as_str() {
            "slurm" => crate::exec::Executor::Slurm(crate::slurm::SlurmOptions {
                partition: args.partition.clone(),
                account: args.account.clone(),
                qos: args.qos.clone(),
                extra: args.sbatch_args.clone(),
                retries: args.retries,
                attach_only: args.attach,
                ..Default::default()
            }),
            _ => {
                if args.attach {
                    anyhow::bail!("--attach: allowed only with --executor slurm");
                }
                crate::exec::Executor::Local
            }
        },
    };
    if !(args.checkpoint_every.is_finite() && args.checkpoint_every > 0.0) {
        anyhow::bail!(
            "--checkpoint-every {}: allowed (0, inf) seconds",
            args.checkpoint_every
        );
    }
    eprintln!(
        "granshear validate: suite {} ({}), {} scenes, {jobs} worker(s) on {cores} core(s){}",
        suite.name,
        file.display(),
        suite.scenes.len(),
        suite
            .budget_s
            .map(|b| format!(", budget ~{b:.0} s"))
            .unwrap_or_default()
    );
    let results = execute(&suite, &opts);
    let (generated, date) = granshear_report::page::utc_now();
    // The report is built in a temporary sibling and swapped in at the end: a report of the same
    // suite and day is replaced whole (no stale figures from an earlier run), and an interrupted
    // build leaves the previous report intact.
    let dir = args.out.join(format!("{}-{date}", suite.name));
    let build = args.out.join(format!(".tmp-{}-{date}", suite.name));
    if build.exists() {
        std::fs::remove_dir_all(&build)
            .with_context(|| format!("removing the leftover {}", build.display()))?;
    }
    std::fs::create_dir_all(&build).with_context(|| format!("creating {}", build.display()))?;
    let policy = Policy {
        no_peers: args.no_peers,
        require_live_peers: suite.require_live_peers,
    };
    let mut report = build_report(&suite, &results, &build, policy);
    if let Some(perf) = &suite.performance {
        let lammps = results
            .peer_versions
            .iter()
            .any(|(c, v)| *c == spec::Code::Lammps && v.is_some());
        report.sections.push(crate::performance::section(
            perf,
            &crate::performance::Where {
                repo: &repo,
                cache: &opts.cache,
                report_dir: &build,
                lammps,
            },
        ));
    }
    report.generated = generated;
    report.wall_time_s = t0.elapsed().as_secs_f64();
    report.summary.insert(
        0,
        format!(
            "{jobs} worker(s) on {cores} core(s); cache {}",
            opts.cache.display()
        ),
    );
    write_report(&build, &report)?;
    crate::cache::replace_dir(&build, &dir)?;
    if args.write_references {
        let written =
            crate::references::write_references(&suite, &results, &repo, &report.generated)?;
        for d in &written {
            eprintln!("stored reference {}", d.display());
        }
    }
    let t = report.tally();
    let overall = report.overall();
    println!(
        "{}: suite {} - {} passed, {} failed, {} inconclusive, {} errors, {} skipped in {:.1} s",
        overall.word(),
        suite.name,
        t.pass,
        t.fail,
        t.inconclusive,
        t.error,
        t.skipped,
        report.wall_time_s
    );
    for v in report.verdicts().filter(|v| {
        matches!(
            v.status,
            Status::Fail | Status::Error | Status::Inconclusive
        )
    }) {
        println!(
            "  {} {} [{}] {}: {}",
            v.status.word(),
            v.check,
            v.subject,
            v.quantity,
            v.detail
        );
    }
    println!("report: {}", dir.join("index.html").display());
    Ok(match overall {
        Status::Pass => ExitCode::SUCCESS,
        Status::Fail | Status::Inconclusive => ExitCode::from(1),
        _ => ExitCode::from(2),
    })
}
