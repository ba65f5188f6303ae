//! **Execution** of a suite's runs: plans every (scene, code) run, finds what is already in the
//! cache or among the stored peer references, prepares the specimens that are missing, then runs
//! the rest in parallel on `jobs` worker threads, printing one progress line per event on stderr.
//! Every engine preparation and run uses the suite's `threads` (default 1) whatever `jobs` and
//! whatever is already cached: the series' bits depend on the thread count, which is therefore
//! part of the cache keys, so a suite resumed with another `--jobs` gives the same series.
//!
//! Peers start from the specimen granshear prepared for the same scene (like-for-like initial
//! state). When a peer program is absent, or with `--no-peers`, its run is taken from the stored
//! reference under `reference/peers/` made by that code from the same resolved scene (same scene
//! hash in its `run.json`); otherwise the run is unavailable and its checks are skipped or fail,
//! as the suite's peer policy says.

use crate::backend;
use crate::cache::{key, Cache};
use crate::spec::{Code, Suite};
use crate::work::Work;
use granshear_scene::Scene;
use granshear_series::{read_run, Run};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Where a run's series came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// Produced now.
    Live,
    /// Found finished in the cache.
    Cache,
    /// A stored peer reference under `reference/peers/`.
    Stored,
}

impl Source {
    pub fn word(&self) -> &'static str {
        match self {
            Source::Live => "live",
            Source::Cache => "cache",
            Source::Stored => "stored reference",
        }
    }
}

/// A finished run of one code on one scene.
#[derive(Debug, Clone)]
pub struct Done {
    pub run: Run,
    pub source: Source,
}

/// The outcome of one planned run.
#[derive(Debug, Clone)]
pub enum Outcome {
    Done(Box<Done>),
    /// Not run on purpose (peer absent or `--no-peers`, no stored reference); the reason.
    Unavailable(String),
    /// Tried and failed; the error.
    Failed(String),
}

impl Outcome {
    pub fn done(&self) -> Option<&Done> {
        match self {
            Outcome::Done(d) => Some(d),
            _ => None,
        }
    }
}

/// Options of an execution.
#[derive(Debug, Clone)]
pub struct ExecOptions {
    /// Repository root (for `reference/` and the source identity).
    pub repo: PathBuf,
    pub cache: PathBuf,
    /// Worker threads (runs at once); each run's own thread count is the suite's `threads`.
    pub jobs: usize,
    /// Never run the peer programs (stored references are still used).
    pub no_peers: bool,
    /// Wall-clock seconds between checkpoints of a granshear run (> 0).
    pub checkpoint_every_s: f64,
    /// Wall-time limit of each peer program run, seconds (`--peer-timeout`); None: the suite's
    /// `peer_timeout_s`, else the limit derived from the scene (`granshear_peers::run::time_limit`).
    pub peer_timeout_s: Option<f64>,
    /// Where the work runs.
    pub executor: Executor,
}

/// Where a suite's preparations and runs are executed.
#[derive(Debug, Clone, Default)]
pub enum Executor {
    /// On this machine, `jobs` at once.
    #[default]
    Local,
    /// As Slurm job arrays ([`crate::slurm`]).
    Slurm(crate::slurm::SlurmOptions),
}

/// One planned run.
#[derive(Debug, Clone)]
struct Job {
    scene: Scene,
    code: Code,
    dir: PathBuf,
    specimen_key: String,
    /// The scene's group in the suite (replicas share it): one Slurm array per group.
    group: String,
    /// MPI ranks of a peer run.
    ranks: usize,
}

/// Results keyed by (scene name, code).
#[derive(Debug, Default)]
pub struct Results {
    pub runs: Vec<(String, Code, Outcome)>,
    /// Prepared specimens by scene name: (path, preparation outcome).
    pub specimens: Vec<(String, Result<PathBuf, String>)>,
    pub peer_versions: Vec<(Code, Option<String>)>,
}

impl Results {
    pub fn get(&self, scene: &str, code: Code) -> Option<&Outcome> {
        self.runs
            .iter()
            .find(|(s, c, _)| s == scene && *c == code)
            .map(|x| &x.2)
    }
    pub fn specimen(&self, scene: &str) -> Option<&Path> {
        self.specimens
            .iter()
            .find(|(s, _)| s == scene)
            .and_then(|(_, r)| r.as_ref().ok().map(|p| p.as_path()))
    }
}

/// A stored peer reference for this scene and code: a run directory under `reference/peers/`
/// (any name; the peers crate writes `reference/peers/<code>_<scene>/`) whose `run.json` names
/// this code and the scene's hash, and is complete.
fn stored_reference(repo: &Path, scene: &Scene, code: Code) -> Result<Run, String> {
    let root = repo.join("reference/peers");
    let hash = scene.hash();
    let mut stale = Vec::new();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    dirs.sort();
    for dir in dirs {
        let Ok(meta) = granshear_series::read_meta(&dir.join("run.json")) else {
            continue;
        };
        if meta.code != code.name() {
            continue;
        }
        if meta.scene_name == scene.name && meta.scene_hash != hash {
            stale.push(format!(
                "{} (scene hash {})",
                dir.display(),
                meta.scene_hash
            ));
            continue;
        }
        if meta.scene_hash != hash {
            continue;
        }
        if !meta.complete {
            return Err(format!("stored reference {} is incomplete", dir.display()));
        }
        return read_run(&dir).map_err(|e| e.to_string());
    }
    if stale.is_empty() {
        Err(format!(
            "no stored {} reference for scene {} (hash {hash}) under {}",
            code.name(),
            scene.name,
            root.display()
        ))
    } else {
        Err(format!(
            "the stored {} reference {} was made from another version of scene {} (now hash {hash}): regenerate it",
            code.name(),
            stale.join(", "),
            scene.name
        ))
    }
}

/// No progress lines on stderr (`validate --quiet`).
pub static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The overall progress line while the local executor runs (log lines go above it).
static PROGRESS: Mutex<Option<std::sync::Arc<crate::progress::SuiteProgress>>> = Mutex::new(None);

fn progress() -> Option<std::sync::Arc<crate::progress::SuiteProgress>> {
    PROGRESS.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

fn log(start: Instant, msg: &str) {
    if !QUIET.load(Ordering::Relaxed) {
        let line = format!("[{:>7.1} s] {msg}", start.elapsed().as_secs_f64());
        if !progress().is_some_and(|p| p.println(&line)) {
            eprintln!("{line}");
        }
    }
}

/// Run `f` on every item on `jobs` threads; results in input order.
fn parallel<T: Sync, R: Send>(items: &[T], jobs: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(items.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= items.len() {
                    break;
                }
                let r = f(&items[i]);
                out.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
            });
        }
    });
    out.into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every item is processed"))
        .collect()
}

fn no_specimen(j: &Job) -> Outcome {
    Outcome::Failed(format!(
        "no specimen for {}: its preparation failed",
        j.scene.name
    ))
}

/// The work item of a planned run.
fn run_work(
    j: &Job,
    specimen: PathBuf,
    out: PathBuf,
    threads: usize,
    opts: &ExecOptions,
    suite_timeout: Option<f64>,
) -> Work {
    Work::Run {
        scene: j.scene.clone(),
        code: j.code.name().to_string(),
        specimen,
        out,
        threads,
        checkpoint_every_s: opts.checkpoint_every_s,
        peer_timeout_s: opts.peer_timeout_s.or(suite_timeout),
        ranks: j.ranks,
    }
}

/// Log a finished run and turn it into its outcome.
fn finish(
    start: Instant,
    j: &Job,
    r: Result<(Run, Option<u64>), String>,
    tag: &str,
    t: Instant,
) -> Outcome {
    match r {
        Ok((run, resumed)) => {
            log(
                start,
                &format!(
                    "{tag} {} {} done in {:.1} s{}",
                    j.scene.name,
                    j.code.name(),
                    t.elapsed().as_secs_f64(),
                    resumed
                        .map(|k| format!(" (resumed from the checkpoint at step {k})"))
                        .unwrap_or_default()
                ),
            );
            Outcome::Done(Box::new(Done {
                run,
                source: Source::Live,
            }))
        }
        Err(e) => {
            log(
                start,
                &format!("{tag} {} {} FAILED: {e}", j.scene.name, j.code.name()),
            );
            Outcome::Failed(e)
        }
    }
}

/// Execute every run of the suite.
pub fn execute(suite: &Suite, opts: &ExecOptions) -> Results {
    let start = Instant::now();
    let cache = Cache::new(&opts.cache);
    let (version, commit) = crate::cache::source_identity(&opts.repo);
    let engine_id = format!("granshear {version} {commit}");
    let mut results = Results::default();
    let swept = cache.sweep_stale_partials();
    if swept > 0 {
        log(
            start,
            &format!("removed {swept} partial run(s) left by an interrupted suite"),
        );
    }

    // Peer programs: which are present, with their version banners (part of the cache key).
    let mut peer_ids: Vec<(Code, Option<String>)> = Vec::new();
    for c in Code::all().into_iter().filter(|c| c.is_peer()) {
        let used = suite.scenes.iter().any(|s| s.codes.contains(&c));
        if !used {
            continue;
        }
        let v = if opts.no_peers {
            None
        } else {
            backend::peer_version(c)
        };
        match &v {
            Some(v) => log(start, &format!("{} found: {v}", c.name())),
            None if opts.no_peers => log(start, &format!("{}: not run (--no-peers)", c.name())),
            None => log(
                start,
                &format!(
                    "{}: program not found, stored references will be used",
                    c.name()
                ),
            ),
        }
        peer_ids.push((c, v));
    }
    results.peer_versions = peer_ids.clone();

    // Plan: one job per (scene, code); specimens per distinct preparation.
    let mut jobs: Vec<Job> = Vec::new();
    let mut specimens: Vec<(String, Scene, PathBuf)> = Vec::new(); // (spec key, scene, file)
    let mut scene_specimen: Vec<(String, String)> = Vec::new(); // (scene name, spec key)
    let threads_key = format!("threads={}", suite.threads);
    for ss in &suite.scenes {
        let sk = key(&[
            &ss.scene.preparation_hash(),
            &engine_id,
            backend::SPECIMEN_KIND,
            &threads_key,
        ]);
        let file = cache
            .specimen_dir(&ss.scene.name, &sk)
            .join("specimen.json");
        if !specimens.iter().any(|(k, _, _)| *k == sk) {
            specimens.push((sk.clone(), ss.scene.clone(), file));
        }
        scene_specimen.push((ss.scene.name.clone(), sk.clone()));
        for &code in &ss.codes {
            let code_id = match code {
                Code::Granshear => engine_id.clone(),
                _ => match peer_ids.iter().find(|(c, _)| *c == code) {
                    Some((_, Some(v))) => format!("{v} deck by {engine_id}"),
                    _ => {
                        let why = if opts.no_peers {
                            "--no-peers"
                        } else {
                            "program not installed"
                        };
                        let outcome = match stored_reference(&opts.repo, &ss.scene, code) {
                            Ok(run) => Outcome::Done(Box::new(Done {
                                run,
                                source: Source::Stored,
                            })),
                            Err(e) => Outcome::Unavailable(format!(
                                "{} not run ({why}); {e}",
                                code.name()
                            )),
                        };
                        results.runs.push((ss.scene.name.clone(), code, outcome));
                        continue;
                    }
                },
            };
            let scene_json = serde_json::to_string(&ss.scene).unwrap_or_default();
            let mut parts = vec![scene_json, code.name().to_string(), code_id, sk.clone()];
            parts.push(threads_key.clone());
            if code.is_peer() && ss.ranks > 1 {
                parts.push(format!("mpi ranks={}", ss.ranks));
            }
            let rk = key(&parts.iter().map(String::as_str).collect::<Vec<_>>());
            jobs.push(Job {
                scene: ss.scene.clone(),
                code,
                dir: cache.run_dir(&ss.scene.name, code.name(), &rk),
                specimen_key: sk.clone(),
                group: ss.group.clone(),
                ranks: if code.is_peer() { ss.ranks } else { 1 },
            });
        }
    }

    // Cached runs first.
    let mut todo: Vec<Job> = Vec::new();
    for j in jobs {
        if cache.has_run(&j.dir) {
            match read_run(&j.dir) {
                Ok(run) => {
                    results.runs.push((
                        j.scene.name.clone(),
                        j.code,
                        Outcome::Done(Box::new(Done {
                            run,
                            source: Source::Cache,
                        })),
                    ));
                    continue;
                }
                Err(e) => log(
                    start,
                    &format!("cache entry {} unreadable ({e}); redoing", j.dir.display()),
                ),
            }
        }
        todo.push(j);
    }
    let cached = results
        .runs
        .iter()
        .filter(|r| matches!(r.2.done(), Some(d) if d.source == Source::Cache))
        .count();
    log(
        start,
        &format!(
            "suite {}: {} runs planned, {} found in the cache, {} to run on {} worker(s)",
            suite.name,
            todo.len() + cached,
            cached,
            todo.len(),
            opts.jobs
        ),
    );

    // Specimens needed by runs still to do (and for the phase diagram of every scene).
    let needed: Vec<&(String, Scene, PathBuf)> = specimens
        .iter()
        .filter(|(k, _, f)| !f.is_file() && todo.iter().any(|j| j.specimen_key == *k))
        .collect();
    let prep_threads = suite.threads;
    let done_prep = AtomicUsize::new(0);
    let prep_works: Vec<Work> = needed
        .iter()
        .map(|(_, scene, file)| Work::Prepare {
            scene: scene.clone(),
            file: file.clone(),
            threads: prep_threads,
        })
        .collect();
    let run_threads = suite.threads;
    // the run's work item without its paths, for its planned cost
    let costed = |j: &Job| {
        run_work(
            j,
            PathBuf::new(),
            PathBuf::new(),
            run_threads,
            opts,
            suite.peer_timeout_s,
        )
    };
    if matches!(opts.executor, Executor::Local) {
        let runs: Vec<Work> = todo.iter().map(costed).collect();
        let p = crate::progress::SuiteProgress::new(
            !QUIET.load(Ordering::Relaxed),
            &prep_works,
            &runs,
            crate::work::Throughputs::embedded().with_measured(&opts.cache),
            opts.jobs,
        );
        *PROGRESS.lock().unwrap_or_else(|e| e.into_inner()) = Some(std::sync::Arc::new(p));
    }
    let prep_outcomes: Vec<Result<(), String>> = match &opts.executor {
        Executor::Local => parallel(&prep_works, opts.jobs, |w| {
            let t = Instant::now();
            let scene = w.scene();
            log(
                start,
                &format!(
                    "preparing specimen for {} ({} particles)",
                    scene.name, scene.particles.count
                ),
            );
            let r = w.execute().map(|_| ());
            if let Some(p) = progress() {
                p.done(w);
            }
            let n = done_prep.fetch_add(1, Ordering::SeqCst) + 1;
            match &r {
                Ok(()) => log(
                    start,
                    &format!(
                        "[prep {n}/{}] {} ready in {:.1} s",
                        needed.len(),
                        scene.name,
                        t.elapsed().as_secs_f64()
                    ),
                ),
                Err(e) => log(
                    start,
                    &format!("[prep {n}/{}] {} FAILED: {e}", needed.len(), scene.name),
                ),
            }
            r
        }),
        Executor::Slurm(so) => {
            let groups = prep_works
                .iter()
                .map(|w| (w.clone(), format!("{}-prep", suite.name)))
                .collect();
            crate::slurm::run_all(groups, &opts.cache, so)
                .into_iter()
                .map(|r| r.map(|_| ()))
                .collect()
        }
    };
    let prep_results: Vec<(String, Result<(), String>)> = needed
        .iter()
        .zip(prep_outcomes)
        .map(|((k, _, _), r)| (k.clone(), r))
        .collect();
    for (scene, sk) in &scene_specimen {
        let (_, _, file) = specimens.iter().find(|(k, _, _)| k == sk).expect("planned");
        let r = match prep_results.iter().find(|(k, _)| k == sk) {
            Some((_, Err(e))) => Err(e.clone()),
            _ if file.is_file() => Ok(file.clone()),
            _ => Err("specimen not prepared (no run needed it)".to_string()),
        };
        results.specimens.push((scene.clone(), r));
    }

    // Runs.
    let total = todo.len();
    let finished = AtomicUsize::new(0);
    let outcomes: Vec<Outcome> = match &opts.executor {
        Executor::Local => parallel(&todo, opts.jobs, |j| {
            let t = Instant::now();
            let Some(spec) = results.specimen(&j.scene.name).map(Path::to_path_buf) else {
                if let Some(p) = progress() {
                    p.done(&costed(j));
                }
                return no_specimen(j);
            };
            log(
                start,
                &format!("running {} in {}", j.scene.name, j.code.name()),
            );
            let r = (|| -> Result<(Run, Option<u64>), String> {
                let part = cache.partial_dir(&j.dir).map_err(|e| e.to_string())?;
                let resumed = run_work(
                    j,
                    spec,
                    part.clone(),
                    run_threads,
                    opts,
                    suite.peer_timeout_s,
                )
                .execute()?;
                cache.commit_run(&part, &j.dir)?;
                Ok((read_run(&j.dir).map_err(|e| e.to_string())?, resumed))
            })();
            if let Some(p) = progress() {
                p.done(&costed(j));
            }
            let n = finished.fetch_add(1, Ordering::SeqCst) + 1;
            finish(start, j, r, &format!("[{n}/{total}]"), t)
        }),
        Executor::Slurm(so) => {
            let t = Instant::now();
            let mut works = Vec::new();
            let mut slots = Vec::new();
            for (k, j) in todo.iter().enumerate() {
                let Some(spec) = results.specimen(&j.scene.name).map(Path::to_path_buf) else {
                    continue;
                };
                let part = cache.slurm_partial_dir(&j.dir);
                if let Err(e) = std::fs::create_dir_all(&part) {
                    log(start, &format!("{}: {e}", part.display()));
                    continue;
                }
                let group = format!("{}-{}", suite.name, j.group);
                works.push((
                    run_work(
                        j,
                        spec,
                        part.clone(),
                        run_threads,
                        opts,
                        suite.peer_timeout_s,
                    ),
                    group,
                ));
                slots.push((k, part));
            }
            let mut outs: Vec<Option<Outcome>> = todo.iter().map(|_| None).collect();
            let rs = crate::slurm::run_all(works, &opts.cache, so);
            for ((k, part), r) in slots.into_iter().zip(rs) {
                let j = &todo[k];
                let r = r.and_then(|resumed| {
                    cache.commit_run(&part, &j.dir)?;
                    Ok((read_run(&j.dir).map_err(|e| e.to_string())?, resumed))
                });
                outs[k] = Some(finish(start, j, r, "[slurm]", t));
            }
            todo.iter()
                .zip(outs)
                .map(|(j, o)| o.unwrap_or_else(|| no_specimen(j)))
                .collect()
        }
    };
    if let Some(p) = PROGRESS.lock().unwrap_or_else(|e| e.into_inner()).take() {
        p.finish();
    }
    for (j, o) in todo.into_iter().zip(outcomes) {
        results.runs.push((j.scene.name, j.code, o));
    }
    results
}
