//! `granshear validate`: run a suite (default `quick`), compare the codes, check the critical
//! values, write `reports/<suite>-<date>/index.html` (+ `report.md`, `report.json`, figures) and
//! exit 0 when every verdict passes, 1 when the physics is off or a check was skipped (unless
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
    /// Suite: quick, ci, nightly, paper (decks/suites/NAME.toml), or a suite file.
    #[arg(long, default_value = "quick")]
    pub suite: String,
    /// Directory under which the report directory <suite>-<date>/ is written.
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// Runs at once (default: the number of cores). Every granshear run uses the suite's
    /// `threads` (default 1) whatever --jobs, so the series do not depend on it.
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
    /// Accept SKIPPED checks (a peer neither run nor stored): without this flag a suite with any
    /// skipped check exits 1, since what was not shown did not pass.
    #[arg(long)]
    pub allow_skips: bool,
    /// Only re-render DIR/index.html and DIR/report.md from DIR/report.json (no runs).
    #[arg(long, value_name = "DIR")]
    pub rerender: Option<PathBuf>,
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
        if overall == Status::Pass && skips_fail {
            Status::Skipped.word()
        } else {
            overall.word()
        },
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
    Ok(match overall {
        Status::Pass if skips_fail => ExitCode::from(1),
        Status::Pass => ExitCode::SUCCESS,
        Status::Fail | Status::Inconclusive => ExitCode::from(1),
        _ => ExitCode::from(2),
    })
}
