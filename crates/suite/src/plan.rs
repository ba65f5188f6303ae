//! **Plan** (`granshear validate --plan`): what a suite costs before it runs. Per code, the number
//! of runs, their integration steps and particle-steps, and the CPU-hours expected from the
//! measured throughputs in `reference/perf/plan.toml`; specimens shared by several scenes (the
//! same preparation at other rates) are counted once. The longest single item bounds the wall
//! time from below however many cores run the suite.

use crate::spec::{Code, Suite, SuiteScene};
use crate::work::{Throughputs, Work};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Totals of one row of the plan.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct Row {
    pub runs: usize,
    pub steps: u64,
    pub particle_steps: f64,
    pub cpu_s: f64,
    /// The longest item, CPU seconds.
    pub longest_s: f64,
}

impl Row {
    fn add(&mut self, steps: u64, w: &Work, t: &Throughputs) {
        let s = t.cpu_seconds(w);
        self.runs += 1;
        self.steps += steps;
        self.particle_steps += w.particle_steps();
        self.cpu_s += s;
        self.longest_s = self.longest_s.max(s);
    }
}

/// One planned item of a suite: a preparation (counted once per specimen, shared by every code
/// of its scene and by other scenes with the same preparation) or a run of one code.
pub enum Planned<'a> {
    Prepare(&'a SuiteScene, Work),
    Run(&'a SuiteScene, Code, Work),
}

/// The planned items of `scenes`, in suite order: each new preparation, then every code's run.
pub fn planned_items(scenes: &[SuiteScene]) -> Vec<Planned<'_>> {
    let mut items = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for ss in scenes {
        if seen.insert(ss.scene.preparation_hash()) {
            let w = Work::Prepare {
                scene: ss.scene.clone(),
                file: PathBuf::new(),
                threads: 1,
            };
            items.push(Planned::Prepare(ss, w));
        }
        for &c in &ss.codes {
            let w = Work::Run {
                scene: ss.scene.clone(),
                code: c.name().to_string(),
                specimen: PathBuf::new(),
                out: PathBuf::new(),
                threads: 1,
                checkpoint_every_s: 60.0,
                peer_timeout_s: None,
                ranks: ss.ranks,
            };
            items.push(Planned::Run(ss, c, w));
        }
    }
    items
}

/// The plan's rows: "prepare" and one per code, in that order.
pub fn rows(suite: &Suite, t: &Throughputs) -> Vec<(String, Row)> {
    let mut prep = Row::default();
    let mut by_code: BTreeMap<Code, Row> = BTreeMap::new();
    for item in planned_items(&suite.scenes) {
        match item {
            Planned::Prepare(ss, w) => {
                prep.add(granshear_engine::prepare::steps_total(&ss.scene), &w, t)
            }
            Planned::Run(ss, c, w) => {
                by_code
                    .entry(c)
                    .or_default()
                    .add(ss.scene.derived().shear_steps, &w, t)
            }
        }
    }
    let mut out = vec![("prepare (granshear)".to_string(), prep)];
    out.extend(by_code.into_iter().map(|(c, r)| (c.name().to_string(), r)));
    out
}

fn hours(s: f64) -> String {
    if s < 3600.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.2} h", s / 3600.0)
    }
}

/// The plan as text.
pub fn render(suite: &Suite, t: &Throughputs) -> String {
    let rows = rows(suite, t);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "plan of suite {} ({}): {} scenes",
        suite.name,
        suite.file.display(),
        suite.scenes.len()
    );
    let _ = writeln!(
        s,
        "{:<22} {:>6} {:>14} {:>16} {:>10} {:>12}",
        "work", "runs", "steps", "particle-steps", "CPU-hours", "longest"
    );
    let mut total = Row::default();
    for (name, r) in &rows {
        let _ = writeln!(
            s,
            "{:<22} {:>6} {:>14} {:>16.3e} {:>10.3} {:>12}",
            name,
            r.runs,
            r.steps,
            r.particle_steps,
            r.cpu_s / 3600.0,
            hours(r.longest_s)
        );
        total.runs += r.runs;
        total.steps += r.steps;
        total.particle_steps += r.particle_steps;
        total.cpu_s += r.cpu_s;
        total.longest_s = total.longest_s.max(r.longest_s);
    }
    let _ = writeln!(
        s,
        "{:<22} {:>6} {:>14} {:>16.3e} {:>10.3} {:>12}",
        "total",
        total.runs,
        total.steps,
        total.particle_steps,
        total.cpu_s / 3600.0,
        hours(total.longest_s)
    );
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let _ = writeln!(
        s,
        "wall time at least {} (the longest item); on {cores} core(s) here about {}; on a cluster of C cores about CPU-hours / C",
        hours(total.longest_s),
        hours((total.cpu_s / cores as f64).max(total.longest_s))
    );
    let _ = writeln!(
        s,
        "throughputs (particle-steps per CPU second): prepare {:.2e}; {}; {}",
        t.granshear_prepare,
        t.shear
            .iter()
            .map(|(c, r)| format!("{c} {r:.2e}"))
            .collect::<Vec<_>>()
            .join(", "),
        t.provenance
    );
    s
}
