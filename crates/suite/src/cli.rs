//! `granshear validate`: run a suite (default `quick`), compare the codes, check the critical
//! values, write `reports/<suite>-<YYYY-MM-DD>T<HHMMSS>Z/index.html` (+ `report.md`,
//! `report.json`, `junit.xml`, figures; a new directory every time, `reports/<suite>-latest`
//! pointing at it, `reports/index.html` listing them all, see [`crate::history`]) and exit 0
//! when every verdict passes, 1 when the physics is off or a check was skipped (unless
//! `--allow-skips`), 2 for errors (bad input, failed or missing runs).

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
    /// Suite: quick, ci, critical, nightly, paper (decks/suites/NAME.toml), or a suite file.
    #[arg(long, default_value = "quick")]
    pub suite: String,
    /// Directory under which the report directory `<suite>-<date>T<time>Z/` is written (with
    /// <suite>-latest pointing at it and index.html listing every report there).
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// Runs at once (default: the number of cores). Every granshear run uses the suite's
    /// `threads` (default 1) whatever --jobs, so the series do not depend on it.
    #[arg(long, alias = "workers")]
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
    /// Wall-time limit of each peer program run, seconds (default: the suite's peer_timeout_s,
    /// else derived from each scene's steps at a conservative throughput). Past it the program
    /// and its process group are killed and that run is an ERROR.
    #[arg(long, value_name = "SECONDS")]
    pub peer_timeout: Option<f64>,
    /// Accept SKIPPED checks (a peer neither run nor stored): without this flag a suite with any
    /// skipped check exits 1, since what was not shown did not pass.
    #[arg(long)]
    pub allow_skips: bool,
    /// Only re-render DIR/index.html and DIR/report.md from DIR/report.json (no runs).
    #[arg(long, value_name = "DIR")]
    pub rerender: Option<PathBuf>,
    /// Print report.json on stdout instead of the summary lines.
    #[arg(long)]
    pub json: bool,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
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
        for line in crate::adaptive::plan_text(&suite) {
            println!("{line}");
        }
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
        peer_timeout_s: granshear_peers::cli::peer_timeout(args.peer_timeout)?
            .map(|d| d.as_secs_f64()),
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
    let min_ck = granshear_engine::schedule::MIN_CHECKPOINT_EVERY_S;
    if !(args.checkpoint_every.is_finite() && (min_ck..=1e9).contains(&args.checkpoint_every)) {
        anyhow::bail!(
            "--checkpoint-every {} is invalid: allowed {min_ck} ..= 1e9 seconds",
            args.checkpoint_every
        );
    }
    crate::exec::QUIET.store(args.quiet, std::sync::atomic::Ordering::Relaxed);
    if !args.quiet {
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
    }
    let mut suite = suite;
    for line in crate::adaptive::plan_text(&suite) {
        if !args.quiet {
            eprintln!("{line}");
        }
    }
    let results = execute(&suite, &opts);
    let results = crate::adaptive::refine(&mut suite, results, &opts);
    let (generated, _) = granshear_report::page::utc_now();
    // A new directory per report (never an earlier one overwritten), built in a temporary
    // sibling and renamed at the end: an interrupted build leaves no half report.
    let dir = crate::history::new_dir(&args.out, &suite.name, &generated);
    let build = args.out.join(format!(
        ".tmp-{}",
        dir.file_name().unwrap_or_default().to_string_lossy()
    ));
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
    // Build provenance of the granshear runs (cached runs keep the build that made them).
    let mut builds: Vec<String> = Vec::new();
    for (_, code, o) in &results.runs {
        if let (spec::Code::Granshear, Some(d)) = (code, o.done()) {
            let b = d.run.meta.as_ref().and_then(|m| m.build.as_ref());
            let line = match b {
                Some(b) => format!("granshear build: {}", b.summary()),
                None => "granshear build: not recorded (runs made before builds were recorded)"
                    .to_string(),
            };
            if !builds.contains(&line) {
                builds.push(line);
            }
        }
    }
    report.summary.extend(builds);
    let skipped = report.tally().skipped;
    let skips_fail = skipped > 0 && !args.allow_skips;
    let skip_note = format!(
        "{skipped} check(s) SKIPPED: not shown is not a pass{}. Install the peers (`apt-get install -y lammps liggghts`) and run without --no-peers, or store their runs as references with `granshear validate --suite {} --write-references` (needs the program); `--allow-skips` accepts the skips",
        if skips_fail {
            ", so the suite exits 1"
        } else {
            " (accepted by --allow-skips)"
        },
        args.suite
    );
    if skipped > 0 {
        report.summary.push(skip_note.clone());
    }
    report.skips_fail = skips_fail;
    if let Some(prev) = crate::history::previous(&args.out, &suite.name) {
        let changes = crate::history::changes(&prev, &report);
        if let Some(line) = changes.text.first() {
            report.summary.push(format!("Since the last run: {line}"));
        }
        report.sections.insert(0, changes);
    }
    write_report(&build, &report)?;
    crate::cache::replace_dir(&build, &dir)?;
    if let Err(e) = crate::history::set_latest(&args.out, &suite.name, &dir) {
        eprintln!("warning: {}-latest not updated: {e}", suite.name);
    }
    let index = crate::history::write_index(&args.out);
    if let Err(e) = &index {
        eprintln!(
            "warning: {} not written: {e:#}",
            args.out.join("index.html").display()
        );
    }
    if args.write_references {
        let written =
            crate::references::write_references(&suite, &results, &repo, &report.generated)?;
        for d in &written {
            eprintln!("stored reference {}", d.display());
        }
    }
    let t = report.tally();
    let overall = report.overall();
    let code = report.exit_code();
    if args.json {
        println!("{}", granshear_report::page::report_json(&report)?);
        return Ok(ExitCode::from(code));
    }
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
    if skipped > 0 {
        for v in report.verdicts().filter(|v| v.status == Status::Skipped) {
            println!(
                "  SKIPPED {} [{}] {}: {}",
                v.check, v.subject, v.quantity, v.detail
            );
        }
        println!("{skip_note}");
    }
    println!("report: {}", dir.join("index.html").display());
    if let Ok(index) = index {
        println!("all reports: {}", index.display());
    }
    Ok(ExitCode::from(code))
}
