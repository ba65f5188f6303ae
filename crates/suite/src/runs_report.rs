//! `granshear report RUN... --out DIR`: the suite's report page (`index.html`, `report.md`,
//! `report.json`, `junit.xml`, figures) built from existing run directories, without a suite.
//!
//! Runs are grouped by their scene (the resolved scene of their run.json) less its seed and name:
//! the runs of one scene at different seeds (a suite's replicas `<scene>-seed<N>` too) are that
//! scene's ensemble. Each scene gets a section with the
//! suite's series figures (Z, p*, T* of each code's seeds, mean and range, against strain;
//! sigma/mean of Z and p*). When a scene has runs of two or more codes, every pair of codes is
//! compared as `granshear compare --a ... --b ...` does (the seeds of a code are its ensemble;
//! TOST equivalence of the steady means of Z, p*, T* against the tolerances file) and the
//! verdicts appear in the page, with a line saying which runs were compared and how (two runs
//! of one code with the same seed are refused, as in `compare`: copies are not independent
//! specimens). Runs imported by `granshear import` are marked so (source file, sha256, code
//! version) in the section, the legends, the verdicts' check names and the provenance. Every run
//! is read and every comparison made before anything is written: bad input (an unreadable run,
//! a run without run.json, an incomplete run, the same run given twice, runs the comparator
//! cannot use) is an error naming it, exit 2, and nothing is written.

use crate::validate::{comparison_rows, provenance_row, series_figures};
use anyhow::Context;
use granshear_compare::{
    check_complete, check_independence, compare_runs, read_runs, CompareOptions, Comparison,
    SteadyStart, Tolerances,
};
use granshear_report::figures::{Ensemble, Trace};
use granshear_report::{write_report, Report, Section};
use granshear_series::{Quantity, Run};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Run directories (series.csv + run.json, as `granshear run` or `external` write them).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Directory to write the report into (created; files of the same names are replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// Tolerances file of the comparisons (default: the embedded reference/tolerances.toml).
    #[arg(long)]
    pub tolerances: Option<PathBuf>,
    /// Where the steady state of a comparison starts: `per-run` (MSER-5 of each run), `common`
    /// or a strain, as in `granshear compare`.
    #[arg(long, default_value = "per-run", value_parser = granshear_compare::cli::compare::parse_steady_start)]
    pub steady_start: SteadyStart,
    /// Use runs whose run.json says complete = false (named in the report).
    #[arg(long)]
    pub allow_incomplete: bool,
}

/// The quantities whose steady means are compared.
const QUANTITIES: [Quantity; 3] = [Quantity::Z, Quantity::P, Quantity::T];

/// One scene less its seed: its runs (indices into the inputs) by code, in input order.
struct Group {
    hash: String,
    scene: String,
    codes: Vec<(String, Vec<usize>)>,
}

pub fn main(a: ReportArgs) -> anyhow::Result<ExitCode> {
    let tol = match &a.tolerances {
        Some(p) => Tolerances::load(p)?,
        None => Tolerances::default(),
    };
    let runs = read_runs(&a.runs)?;
    let imported: Vec<Option<granshear_series::ImportSource>> =
        runs.iter().map(|r| r.imported()).collect();
    // A code's label in legends and verdicts: marked when some of its runs were imported.
    let code_label = |c: &str, ix: &[usize]| -> String {
        match ix.iter().filter(|&&i| imported[i].is_some()).count() {
            0 => c.to_string(),
            k if k == ix.len() => format!("{c} (imported)"),
            k => format!("{c} ({k} of {} runs imported)", ix.len()),
        }
    };
    let mut notes = check_complete(&runs, a.allow_incomplete, true)?;
    let mut groups: Vec<Group> = Vec::new();
    for (i, (r, p)) in runs.iter().zip(&a.runs).enumerate() {
        if r.samples.is_empty() {
            anyhow::bail!("run {}: series.csv has no samples", p.display());
        }
        let m = r
            .meta
            .as_ref()
            .with_context(|| format!("run {}: no run.json", p.display()))?;
        let key = ensemble_key(&m.scene);
        let g = match groups.iter_mut().position(|g| g.hash == key) {
            Some(k) => &mut groups[k],
            None => {
                groups.push(Group {
                    hash: key,
                    scene: unseeded(&m.scene_name).to_string(),
                    codes: Vec::new(),
                });
                groups.last_mut().unwrap()
            }
        };
        match g.codes.iter_mut().find(|(c, _)| *c == m.code) {
            Some((_, v)) => v.push(i),
            None => g.codes.push((m.code.clone(), vec![i])),
        }
    }
    // Every comparison before anything is written.
    let mut comparisons: Vec<(usize, String, String, Comparison)> = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        let window = window_of(&runs[g.codes[0].1[0]]);
        for (x, (ca, ia)) in g.codes.iter().enumerate() {
            for (cb, ib) in &g.codes[x + 1..] {
                let pick = |ix: &[usize]| -> (Vec<PathBuf>, Vec<Run>) {
                    ix.iter()
                        .map(|&i| (a.runs[i].clone(), runs[i].clone()))
                        .unzip()
                };
                let ((pa, ra), (pb, rb)) = (pick(ia), pick(ib));
                notes.extend(check_independence(&[(ca, &pa, &ra), (cb, &pb, &rb)])?);
                let opts = CompareOptions {
                    window,
                    allow_incomplete: a.allow_incomplete,
                    label_a: ca.clone(),
                    label_b: cb.clone(),
                    steady_start: a.steady_start,
                    ..CompareOptions::default()
                };
                let c = compare_runs(&ra, &rb, &tol, &opts).with_context(|| {
                    format!("scene {} (hash {}): {ca} vs {cb}", g.scene, g.hash)
                })?;
                comparisons.push((gi, ca.clone(), cb.clone(), c));
            }
        }
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut fig_notes = Vec::new();
    let mut sections = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        // A scene name may repeat over hashes; the figure files carry the hash when it does.
        let name = if groups.iter().filter(|h| h.scene == g.scene).count() > 1 {
            format!("{}-{}", g.scene, &g.hash[..g.hash.len().min(8)])
        } else {
            g.scene.clone()
        };
        let mut sec = Section {
            title: format!("Scene {name}"),
            ..Default::default()
        };
        let first = &runs[g.codes[0].1[0]];
        let window = window_of(first);
        let listed: Vec<String> = g
            .codes
            .iter()
            .map(|(c, ix)| {
                format!(
                    "{c}: {} run(s) ({})",
                    ix.len(),
                    ix.iter()
                        .map(|&i| format!(
                            "{}, seed {}{}",
                            a.runs[i].display(),
                            runs[i].meta.as_ref().map(|m| m.seed).unwrap_or(0),
                            imported[i]
                                .as_ref()
                                .map(|s| format!(", {}", s.describe()))
                                .unwrap_or_default()
                        ))
                        .collect::<Vec<_>>()
                        .join("; ")
                )
            })
            .collect();
        sec.text.push(format!(
            "Scene {} less its seed (hash {}), N = {}; {}.",
            g.scene,
            g.hash,
            first.meta.as_ref().map(|m| m.particles).unwrap_or(0),
            listed.join("; ")
        ));
        let mut compared = false;
        let label_of = |c: &str| {
            g.codes
                .iter()
                .find(|(k, _)| k == c)
                .map(|(k, ix)| code_label(k, ix))
                .unwrap_or_else(|| c.to_string())
        };
        for (_, ca, cb, c) in comparisons.iter().filter(|x| x.0 == gi) {
            compared = true;
            let check = format!("{} vs {}", label_of(ca), label_of(cb));
            sec.text.push(format!(
                "Compared {ca} against {cb}: the steady means of Z, p*, T*{} of their runs (the seeds of a code as its ensemble) by the granshear_compare comparator, as `granshear compare --a ... --b ...`: TOST equivalence at {:.0}% against the tolerances {}, steady state {}, window {} in strain.",
                if c.onset.required {
                    " and the onset strain (Z crosses Z_c)"
                } else {
                    ""
                },
                100.0 * (1.0 - 2.0 * c.alpha),
                a.tolerances
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "reference/tolerances.toml (embedded)".into()),
                a.steady_start.describe(),
                window
            ));
            sec.verdicts
                .extend(comparison_rows(c, &check, &name, &QUANTITIES));
            let f = format!("{name}-{ca}-{cb}-compare.txt");
            granshear_series::atomic_write(&a.out.join(&f), c.render_text().as_bytes())?;
            sec.text.push(format!("Full comparator output: {f}"));
        }
        if !compared {
            sec.text.push(
                "Not compared: the runs of this scene are all of one code (a comparison needs runs of two codes on the same scene hash).".into(),
            );
        }
        let labels: Vec<String> = g.codes.iter().map(|(c, ix)| code_label(c, ix)).collect();
        let ensembles: Vec<Ensemble> = g
            .codes
            .iter()
            .enumerate()
            .map(|(k, (_, ix))| Ensemble {
                label: &labels[k],
                color: k % 8,
                runs: ix.iter().map(|&i| runs[i].samples.as_slice()).collect(),
            })
            .collect();
        let traces: Vec<Trace> = g
            .codes
            .iter()
            .enumerate()
            .map(|(k, (_, ix))| Trace {
                label: &labels[k],
                color: k % 8,
                samples: &runs[ix[0]].samples,
            })
            .collect();
        let from = match a.steady_start {
            SteadyStart::From(x) => Some(x),
            _ => None,
        };
        series_figures(
            &a.out,
            &name,
            &ensembles,
            &traces,
            window,
            from,
            &mut sec.figures,
            &mut fig_notes,
        );
        sections.push(sec);
    }
    let mut provenance: Vec<_> = runs
        .iter()
        .zip(&a.runs)
        .zip(&imported)
        .filter_map(|((r, p), imp)| {
            r.meta.as_ref().map(|m| {
                let mut row = provenance_row(&m.scene_name, &m.code, m, &p.display().to_string());
                row.imported = imp.clone();
                row
            })
        })
        .collect();
    provenance.sort_by(|x, y| (&x.scene, &x.code).cmp(&(&y.scene, &y.code)));
    let (generated, _) = granshear_report::page::utc_now();
    let mut summary = vec![format!(
        "Built by `granshear report` from {} existing run(s) in {} scene(s), without a suite; the wall time is the sum of the runs' recorded wall times, and the source column of the provenance names each run's directory.",
        runs.len(),
        groups.len()
    )];
    let k = imported.iter().flatten().count();
    if k > 0 {
        summary.push(format!(
            "{k} of the {} runs were imported (`granshear import`: a program's output read by granshear, not run by it); they are marked \"imported\" in the legends, verdicts and provenance.",
            runs.len()
        ));
    }
    summary.extend(notes);
    summary.extend(fig_notes);
    let report = Report {
        suite: "runs".into(),
        title: "granshear report: existing runs".into(),
        generated,
        wall_time_s: runs
            .iter()
            .filter_map(|r| r.meta.as_ref().map(|m| m.wall_time_s))
            .sum(),
        summary,
        sections,
        provenance,
        // a quantity one code does not measure is SKIPPED: not shown to agree, exit 1
        skips_fail: true,
        no_checks_pass: true,
    };
    write_report(&a.out, &report)?;
    println!("wrote {}", a.out.join("index.html").display());
    // runs only plotted (nothing compared) make no verdict and pass
    Ok(ExitCode::from(report.exit_code()))
}

/// What makes runs one ensemble: the hash of the resolved scene with its seed, name and
/// description removed (first 16 hex digits of the SHA-256 of its JSON). Runs of one scene at
/// different seeds share it, also when their names differ only by the seed (a suite's
/// replicas are named `<scene>-seed<N>`); any other difference of the scene (rate, N, contact
/// law, preparation) separates them.
fn ensemble_key(scene: &serde_json::Value) -> String {
    let mut s = scene.clone();
    if let Some(o) = s.as_object_mut() {
        for k in ["seed", "name", "description"] {
            o.remove(k);
        }
    }
    granshear_series::sha256_hex(s.to_string().as_bytes())[..16].to_string()
}

/// The strain window of a run's scene (`shear.window`), else 0.01.
fn window_of(r: &Run) -> f64 {
    r.meta
        .as_ref()
        .and_then(|m| m.scene["shear"]["window"].as_f64())
        .filter(|w| w.is_finite() && *w > 0.0)
        .unwrap_or(0.01)
}

/// A scene name less a suite replica's `-seed<N>` suffix.
fn unseeded(name: &str) -> &str {
    match name.rsplit_once("-seed") {
        Some((base, n))
            if !base.is_empty() && !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()) =>
        {
            base
        }
        _ => name,
    }
}
