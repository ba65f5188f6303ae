//! **Verdicts and the report** of a suite: turns the runs of [`crate::exec`] into checks
//! (cross-code comparisons by `granshear_compare::compare_runs`, steady bounds, the critical point
//! of each sweep by `granshear_compare::critical_point`), draws the figures, and writes
//! `reports/<suite>-<date>/` (`index.html`, `report.md`, `report.json`, SVG figures).
//!
//! Status of a check: PASS / FAIL from the statistic and its tolerance; an "inconclusive"
//! comparison is a FAIL (agreement was not shown); a check whose run failed is an ERROR; a check
//! whose peer run is unavailable (program absent and no stored reference, or `--no-peers`) is
//! SKIPPED, or an ERROR when the suite requires live peers and `--no-peers` was not given.

use crate::exec::{Outcome, Results};
use crate::spec::{Code, Suite, SuiteScene};
use crate::steady::{bound_status, over_seeds, steady};
use granshear_compare::critical::CheckStatus;
use granshear_compare::stats::Verdict;
use granshear_compare::{
    compare_runs, critical_difference, critical_point, CompareOptions, Comparison,
    CriticalReference, SteadyStart,
};
use granshear_report::figures::{
    ensemble_figure, p_vs_z_figure, phase_figure, rel_sigma_figure, z_vs_nu_figure, CriticalMark,
    Ensemble, PhasePanel, PhasePoint, SteadyPoint, Trace,
};
use granshear_report::{Figure, ProvenanceRow, Report, Section, Status, VerdictRow, XyPlot};
use granshear_series::{Quantity, Run, Specimen};
use std::path::Path;

/// How the report treats unavailable peers.
#[derive(Debug, Clone, Copy)]
pub struct Policy {
    pub no_peers: bool,
    pub require_live_peers: bool,
}

fn unavailable_status(p: Policy) -> Status {
    if p.require_live_peers && !p.no_peers {
        Status::Error
    } else {
        Status::Skipped
    }
}

/// A verdict row with no measured value (set `value`, `ci`, `expected` after when there is one).
pub(crate) fn row(
    check: &str,
    subject: &str,
    quantity: &str,
    status: Status,
    detail: String,
) -> VerdictRow {
    VerdictRow {
        check: check.into(),
        subject: subject.into(),
        quantity: quantity.into(),
        value: f64::NAN,
        ci: None,
        expected: String::new(),
        status,
        detail,
        margin: None,
        margin_rel: None,
        value_rel: None,
    }
}

fn verdict_status(v: Verdict) -> Status {
    match v {
        Verdict::Agree => Status::Pass,
        Verdict::Differ => Status::Fail,
        Verdict::Inconclusive => Status::Inconclusive,
        Verdict::NotMeasured => Status::Skipped,
    }
}

/// Label of a code's run in figures: "lammps (stored reference)" when not live.
fn trace_label(code: Code, results: &Results, scene: &str) -> String {
    match results.get(scene, code) {
        Some(Outcome::Done(d)) => {
            let mut how: Vec<&str> = Vec::new();
            if d.source == crate::exec::Source::Stored {
                how.push("stored reference");
            }
            if d.run.imported().is_some() {
                how.push("imported");
            }
            if how.is_empty() {
                code.name().to_string()
            } else {
                format!("{} ({})", code.name(), how.join(", "))
            }
        }
        _ => code.name().to_string(),
    }
}

fn write_fig(
    dir: &Path,
    file: &str,
    plot: &XyPlot,
    caption: String,
    figs: &mut Vec<Figure>,
    notes: &mut Vec<String>,
) {
    if !plot.has_data() {
        return;
    }
    match plot.write_svg(&dir.join(file)) {
        Ok(()) => figs.push(Figure {
            file: file.into(),
            caption,
        }),
        Err(e) => notes.push(format!("figure {file} could not be drawn: {e}")),
    }
}

/// Rows of one comparison, restricted to the suite's quantities (plus the onset when required).
pub(crate) fn comparison_rows(
    c: &Comparison,
    check: &str,
    scene: &str,
    quantities: &[Quantity],
) -> Vec<VerdictRow> {
    let mut out = Vec::new();
    let level = ((1.0 - 2.0 * c.alpha) * 100.0).round();
    for q in quantities {
        let Some(s) = c.steady.iter().find(|s| s.quantity == q.name()) else {
            out.push(row(
                check,
                scene,
                q.name(),
                Status::Error,
                "the comparator does not judge this quantity".into(),
            ));
            continue;
        };
        let mut r = row(
            check,
            scene,
            q.name(),
            verdict_status(s.verdict),
            String::new(),
        );
        if let Some(e) = &s.equivalence {
            r.value = e.diff;
            r.ci = Some((e.ci_lo, e.ci_hi));
            r.expected = format!(
                "|a - b| < {} ({level:.0}%)",
                granshear_report::page::num(e.margin)
            );
            r.margin = Some(e.margin).filter(|m| m.is_finite());
            // relative to the mean of the two sides' means, as rel_diff is
            if let (Some(a), Some(b)) = (&s.a, &s.b) {
                let centre = (0.5 * (a.mean + b.mean)).abs();
                r.margin_rel = Some(e.margin / centre).filter(|m| m.is_finite());
                r.value_rel = Some(s.rel_diff).filter(|m| m.is_finite());
            }
            if let Some(m) = r.margin_rel {
                r.expected = format!(
                    "|a - b| < {} ({:.1}% of the mean; {level:.0}%)",
                    granshear_report::page::num(e.margin),
                    100.0 * m
                );
            }
        }
        // agreement within tolerance although the interval excludes no difference
        let significant =
            s.verdict == Verdict::Agree && r.ci.is_some_and(|(lo, hi)| lo > 0.0 || hi < 0.0);
        let means = match (&s.a, &s.b) {
            (Some(a), Some(b)) => format!(
                "{} vs {} ({:+.1}%)",
                granshear_report::page::num(a.mean),
                granshear_report::page::num(b.mean),
                100.0 * s.rel_diff
            ),
            _ => String::new(),
        };
        let verdict = if significant {
            format!(
                "{}, but significant: the interval excludes 0 (a real difference smaller than the tolerance)",
                s.verdict.name()
            )
        } else {
            s.verdict.name().to_string()
        };
        r.detail = [means, verdict]
            .into_iter()
            .chain(s.notes.iter().cloned())
            .filter(|x| !x.is_empty())
            .collect::<Vec<_>>()
            .join("; ");
        out.push(r);
    }
    let o = &c.onset;
    if o.required && o.verdict != Verdict::NotMeasured {
        let mut r = row(
            check,
            scene,
            "onset strain (Z crosses Z_c)",
            verdict_status(o.verdict),
            String::new(),
        );
        if let Some(e) = &o.equivalence {
            r.value = e.diff;
            r.ci = Some((e.ci_lo, e.ci_hi));
            r.expected = format!(
                "|a - b| < {} ({level:.0}%)",
                granshear_report::page::num(e.margin)
            );
        }
        let side = |s: &granshear_compare::compare::OnsetSide| match s.strain {
            Some(x) => granshear_report::page::num(x),
            None => format!("{:?}", s.state).to_lowercase(),
        };
        r.detail = format!(
            "{} vs {}; Z_c = {}; {}{}",
            side(&o.a),
            side(&o.b),
            o.zc,
            o.verdict.name(),
            if o.note.is_empty() {
                String::new()
            } else {
                format!("; {}", o.note)
            }
        );
        out.push(r);
    }
    out
}

/// Replace every path-like word by its last component (cache directories are long and say
/// nothing to a reader beyond the run's name).
fn short_paths(s: &str) -> String {
    s.split(' ')
        .map(|w| {
            if w.contains('/') {
                let trail: String = w
                    .chars()
                    .rev()
                    .take_while(|c| !c.is_alphanumeric())
                    .collect();
                let core = w.trim_end_matches(|c: char| !c.is_alphanumeric());
                let last = core.rsplit('/').next().unwrap_or(core);
                format!("{last}{}", trail.chars().rev().collect::<String>())
            } else {
                w.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn scene_text(ss: &SuiteScene) -> String {
    let s = &ss.scene;
    format!(
        "N = {}, nu = {}, mu0 = {} (preparation), mu = {} (shear), shear rate gamma_dot* = {:e}, strain {}, driver {:?}; steady state from strain {} ({}).",
        s.particles.count,
        s.preparation.nu,
        s.preparation.mu0,
        s.contact.mu,
        s.shear.rate,
        s.shear.strain,
        s.shear.driver,
        ss.steady_from * s.shear.strain,
        ss.origin
    )
}

/// All available runs of `code` over a scene's replicas (seeds): the runs and a note when some
/// replicas are unavailable; an error when any failed or none is available.
fn side(
    results: &Results,
    replicas: &[&SuiteScene],
    code: Code,
) -> Result<(Vec<Run>, Option<String>), (Status, String)> {
    let mut runs = Vec::new();
    let mut missing = Vec::new();
    for r in replicas {
        match run_of(results, &r.scene.name, code) {
            Ok(run) => runs.push(run.clone()),
            Err((Status::Skipped, e)) => missing.push(e),
            Err(e) => return Err(e),
        }
    }
    if runs.is_empty() {
        return Err((Status::Skipped, missing.join("; ")));
    }
    let note = (!missing.is_empty()).then(|| {
        format!(
            "{}: {} of {} seeds available ({})",
            code.name(),
            runs.len(),
            replicas.len(),
            missing.join("; ")
        )
    });
    Ok((runs, note))
}

fn run_of<'a>(results: &'a Results, scene: &str, code: Code) -> Result<&'a Run, (Status, String)> {
    match results.get(scene, code) {
        Some(Outcome::Done(d)) => Ok(&d.run),
        Some(Outcome::Failed(e)) => {
            Err((Status::Error, format!("{} run failed: {e}", code.name())))
        }
        Some(Outcome::Unavailable(e)) => Err((Status::Skipped, e.clone())),
        None => Err((
            Status::Error,
            format!("{} was not planned for {scene}", code.name()),
        )),
    }
}

/// The series figures of one scene, written into `dir` as `{name}-{Z,p,T,Z-sigma,p-sigma}.svg`:
/// Z, p*, T* of each code's ensemble (mean over its seeds, their range shaded) against strain,
/// the steady-state start `from` marked, and sigma/mean of Z and p* of one run per code.
#[allow(clippy::too_many_arguments)]
pub(crate) fn series_figures(
    dir: &Path,
    name: &str,
    ensembles: &[Ensemble],
    traces: &[Trace],
    w: f64,
    from: Option<f64>,
    figures: &mut Vec<Figure>,
    notes: &mut Vec<String>,
) {
    let zc = Some(4.6);
    let figs = [
            ("Z", ensemble_figure(&format!("{name}: Z against strain"), ensembles, Quantity::Z, w, false, zc, from), "Coordination number against shear strain, window means (paper Figs. 4a, 7a); with several seeds the mean over them, their range shaded; dashed: Z_c = 4.6 and the start of the steady state the verdicts use."),
            ("p", ensemble_figure(&format!("{name}: p* against strain"), ensembles, Quantity::P, w, true, None, from), "Dimensionless pressure p* = p d / k_n against strain, window means over the seeds with their range shaded, log axis (paper Figs. 4b, 7b); dashed: start of the steady state."),
            ("T", ensemble_figure(&format!("{name}: T* against strain"), ensembles, Quantity::T, w, true, None, from), "Granular temperature T* = T d rho_p / k_n against strain, window means over the seeds with their range shaded, log axis (paper Fig. 6); dashed: start of the steady state."),
            ("Z-sigma", rel_sigma_figure(&format!("{name}: sigma/mean of Z"), traces, Quantity::Z, w), "Scaled standard deviation of Z over strain windows, log axis (paper Figs. 5a, 8a)."),
            ("p-sigma", rel_sigma_figure(&format!("{name}: sigma/mean of p*"), traces, Quantity::P, w), "Scaled standard deviation of p* over strain windows, log axis (paper Figs. 5b, 8b)."),
    ];
    for (tag, plot, cap) in figs {
        write_fig(
            dir,
            &format!("{name}-{tag}.svg"),
            &plot,
            cap.into(),
            figures,
            notes,
        );
    }
}

/// The provenance row of one run from its run.json.
pub(crate) fn provenance_row(
    scene: &str,
    code: &str,
    m: &granshear_series::RunMeta,
    source: &str,
) -> ProvenanceRow {
    ProvenanceRow {
        scene: scene.into(),
        code: code.into(),
        code_version: m.code_version.clone(),
        git_commit: m.git_commit.clone(),
        scene_hash: m.scene_hash.clone(),
        particles: m.particles,
        steps: m.steps,
        wall_time_s: m.wall_time_s,
        steps_per_s: m.steps_per_s,
        complete: m.complete,
        source: source.into(),
        imported: None,
    }
}

/// Build the report of a suite into `dir` (figures written there) and return it; the caller
/// writes the pages with [`granshear_report::write_report`].
pub fn build_report(suite: &Suite, results: &Results, dir: &Path, policy: Policy) -> Report {
    let mut sections = Vec::new();
    let mut notes = Vec::new();
    for ss in suite
        .scenes
        .iter()
        .filter(|s| s.sweep.is_none() && s.primary)
    {
        let replicas: Vec<&SuiteScene> = suite
            .scenes
            .iter()
            .filter(|r| r.group == ss.group)
            .collect();
        let name = &ss.scene.name;
        let mut sec = Section {
            title: format!("Scene {name}"),
            text: vec![],
            ..Default::default()
        };
        if !ss.scene.description.is_empty() {
            sec.text.push(ss.scene.description.clone());
        }
        sec.text.push(scene_text(ss));
        if replicas.len() > 1 {
            sec.text.push(format!(
                "{} independent seeds per code ({}); comparisons use them as ensembles; the Z, p*, T* figures show the mean over the seeds with their range shaded, the sigma/mean figures seed {}.",
                replicas.len(),
                replicas.iter().map(|r| r.scene.seed.to_string()).collect::<Vec<_>>().join(", "),
                ss.scene.seed
            ));
        }
        // Runs that failed are errors in their own right.
        for (code, rep) in ss
            .codes
            .iter()
            .flat_map(|&c| replicas.iter().map(move |r| (c, r)))
        {
            let name = &rep.scene.name;
            match results.get(name, code) {
                Some(Outcome::Failed(e)) => {
                    sec.verdicts
                        .push(row("run", name, code.name(), Status::Error, e.clone()))
                }
                Some(Outcome::Unavailable(e)) => {
                    sec.text.push(format!("{}: {e}", code.name()));
                }
                _ => {}
            }
        }
        for c in suite.compares.iter().filter(|c| &c.scene == name) {
            let check = format!("{} vs {}", c.a.name(), c.b.name());
            let (ra, rb) = (side(results, &replicas, c.a), side(results, &replicas, c.b));
            match (ra, rb) {
                (Ok((a, na)), Ok((b, nb))) => {
                    for n in [na, nb].into_iter().flatten() {
                        sec.text.push(n);
                    }
                    let tol = match &c.tolerances {
                        Some(p) => granshear_compare::tolerances::Tolerances::load(p)
                            .map_err(|e| e.to_string()),
                        None => Ok(granshear_compare::tolerances::Tolerances::default()),
                    };
                    let opts = CompareOptions {
                        window: ss.scene.shear.window,
                        label_a: c.a.name().into(),
                        label_b: c.b.name().into(),
                        steady_start: SteadyStart::From(ss.steady_from * ss.scene.shear.strain),
                        ..Default::default()
                    };
                    match tol
                        .and_then(|t| compare_runs(&a, &b, &t, &opts).map_err(|e| e.to_string()))
                    {
                        Ok(cmp) => {
                            sec.verdicts
                                .extend(comparison_rows(&cmp, &check, name, &c.quantities));
                            let f = format!("{name}-{}-{}-compare.txt", c.a.name(), c.b.name());
                            let _ = granshear_series::atomic_write(
                                &dir.join(&f),
                                cmp.render_text().as_bytes(),
                            );
                            sec.text.push(format!("Full comparator output: {f}"));
                        }
                        Err(e) => sec
                            .verdicts
                            .push(row(&check, name, "all", Status::Error, e)),
                    }
                }
                (Err((st, e)), _) | (_, Err((st, e))) => {
                    let st = if st == Status::Skipped {
                        unavailable_status(policy)
                    } else {
                        st
                    };
                    for q in &c.quantities {
                        sec.verdicts
                            .push(row(&check, name, q.name(), st, e.clone()));
                    }
                }
            }
        }
        for e in suite.expects.iter().filter(|e| &e.scene == name) {
            let check = format!("steady bound ({})", e.code.name());
            match side(results, &replicas, e.code) {
                Ok((runs, missing)) => {
                    let mut r = row(
                        &check,
                        name,
                        e.quantity.name(),
                        Status::Error,
                        String::new(),
                    );
                    r.expected = match (e.min.is_finite(), e.max.is_finite()) {
                        (true, true) => format!("in [{}, {}]", e.min, e.max),
                        (true, false) => format!(">= {}", e.min),
                        _ => format!("<= {}", e.max),
                    };
                    let series: Vec<&[granshear_series::Sample]> =
                        runs.iter().map(|r| r.samples.as_slice()).collect();
                    match over_seeds(&series, e.quantity, ss.steady_from) {
                        Some(s) => {
                            r.value = s.mean;
                            r.ci = Some((s.lo, s.hi));
                            if e.min.is_finite() && e.max.is_finite() {
                                let (half, centre) = (0.5 * (e.max - e.min), 0.5 * (e.max + e.min));
                                r.margin = Some(half);
                                if centre != 0.0 {
                                    r.margin_rel = Some(half / centre.abs());
                                    r.value_rel = Some((s.mean - centre) / centre.abs());
                                }
                            }
                            r.status = bound_status(&s, e.min, e.max);
                            let from = granshear_report::page::num(
                                ss.steady_from
                                    * runs[0].samples.last().map(|x| x.strain).unwrap_or(0.0),
                            );
                            r.detail = if s.seeds > 1 {
                                format!(
                                    "mean over {} seeds of their steady means ({} samples with strain >= {from}); 95 % interval from the spread of the seeds' means (t, {} df): PASS needs it inside the bound, FAIL entirely outside",
                                    s.seeds,
                                    s.n,
                                    s.seeds - 1
                                )
                            } else {
                                format!(
                                    "mean of {} samples with strain >= {from}, one seed: 95 % interval from the run's blocked standard error, which holds no specimen-to-specimen scatter; PASS needs it inside the bound, FAIL entirely outside{}",
                                    s.n,
                                    if s.trusted {
                                        ""
                                    } else {
                                        "; blocking found no plateau (series short for its correlation time): the error is not trusted, a pass is not claimed"
                                    }
                                )
                            };
                            if let Some(m) = missing {
                                r.detail.push_str(&format!("; {m}"));
                            }
                        }
                        None => {
                            r.detail = format!(
                                "{} is not measured in this run (fewer than 2 finite samples)",
                                e.quantity.name()
                            )
                        }
                    }
                    sec.verdicts.push(r);
                }
                Err((st, msg)) => sec.verdicts.push(row(
                    &check,
                    name,
                    e.quantity.name(),
                    if st == Status::Skipped {
                        unavailable_status(policy)
                    } else {
                        st
                    },
                    msg,
                )),
            }
        }
        // Figures: every code overlaid.
        let mut traces_owned: Vec<(String, usize, &Run)> = Vec::new();
        for &code in &ss.codes {
            if let Ok(r) = run_of(results, name, code) {
                traces_owned.push((trace_label(code, results, name), code.color(), r));
            }
        }
        let traces: Vec<Trace> = traces_owned
            .iter()
            .map(|(l, c, r)| Trace {
                label: l,
                color: *c,
                samples: &r.samples,
            })
            .collect();
        // every seed of each code, for the ensemble figures
        let seeds_of: Vec<(String, usize, Vec<&[granshear_series::Sample]>)> = ss
            .codes
            .iter()
            .map(|&code| {
                let runs = replicas
                    .iter()
                    .filter_map(|r| run_of(results, &r.scene.name, code).ok())
                    .map(|r| r.samples.as_slice())
                    .collect();
                (trace_label(code, results, name), code.color(), runs)
            })
            .collect();
        let ensembles: Vec<Ensemble> = seeds_of
            .iter()
            .filter(|(_, _, runs)| !runs.is_empty())
            .map(|(l, c, runs)| Ensemble {
                label: l,
                color: *c,
                runs: runs.clone(),
            })
            .collect();
        if !traces.is_empty() {
            let from = Some(ss.steady_from * ss.scene.shear.strain);
            series_figures(
                dir,
                name,
                &ensembles,
                &traces,
                ss.scene.shear.window,
                from,
                &mut sec.figures,
                &mut notes,
            );
        }
        sections.push(sec);
    }
    for sw in &suite.sweeps {
        sections.push(sweep_section(suite, sw, results, dir, &mut notes));
    }
    let mut provenance = Vec::new();
    for (scene, code, o) in &results.runs {
        if let Outcome::Done(d) = o {
            if let Some(m) = &d.run.meta {
                let mut row = provenance_row(scene, code.name(), m, d.source.word());
                row.imported = d.run.imported();
                provenance.push(row);
            }
        }
    }
    provenance.sort_by(|a, b| (&a.scene, &a.code).cmp(&(&b.scene, &b.code)));
    let mut summary = Vec::new();
    if !suite.description.is_empty() {
        summary.push(suite.description.clone());
    }
    for (c, v) in &results.peer_versions {
        summary.push(match v {
            Some(v) => format!("{}: live runs with {v}", c.name()),
            None if policy.no_peers => format!(
                "{}: not run (--no-peers); stored references used where present",
                c.name()
            ),
            None => format!(
                "{}: program not installed; stored references used where present",
                c.name()
            ),
        });
    }
    summary.extend(notes);
    Report {
        suite: suite.name.clone(),
        title: format!("granshear validate: suite {}", suite.name),
        generated: String::new(),
        wall_time_s: 0.0,
        summary,
        sections,
        provenance,
        skips_fail: false,
        no_checks_pass: false,
    }
}

/// One point per (curve, nu) for the figures: the seeds of a sweep point (`replicas`) averaged.
/// With m >= 2 seeds the 95 % interval is mean +- t(m-1) sd / sqrt(m) over the seeds' steady
/// means (each seed is an independent run); a single run keeps its own blocked interval.
fn average_replicas(points: Vec<SteadyPoint>) -> Vec<SteadyPoint> {
    let mut out: Vec<SteadyPoint> = Vec::new();
    let mut done = vec![false; points.len()];
    for i in 0..points.len() {
        if done[i] {
            continue;
        }
        let same: Vec<usize> = (i..points.len())
            .filter(|&j| {
                !done[j] && points[j].label == points[i].label && points[j].nu == points[i].nu
            })
            .collect();
        for &j in &same {
            done[j] = true;
        }
        if same.len() == 1 {
            out.push(points[i].clone());
            continue;
        }
        let m = same.len() as f64;
        let q = granshear_compare::stats::equivalence::t_quantile(0.975, m - 1.0);
        let stat = |f: &dyn Fn(&SteadyPoint) -> f64| {
            let mean = same.iter().map(|&j| f(&points[j])).sum::<f64>() / m;
            let var = same
                .iter()
                .map(|&j| (f(&points[j]) - mean).powi(2))
                .sum::<f64>()
                / (m - 1.0);
            let h = q * (var / m).sqrt();
            (mean, (mean - h, mean + h))
        };
        let (z, z_ci) = stat(&|p| p.z);
        let (p, p_ci) = stat(&|p| p.p);
        out.push(SteadyPoint {
            z,
            z_ci,
            p,
            p_ci,
            ..points[i].clone()
        });
    }
    out
}

fn sweep_section(
    suite: &Suite,
    sw: &crate::spec::SweepSpec,
    results: &Results,
    dir: &Path,
    notes: &mut Vec<String>,
) -> Section {
    let mut sec = Section {
        title: format!(
            "Sweep {}: steady Z against nu at {} rate(s)",
            sw.name,
            sw.rates.len()
        ),
        ..Default::default()
    };
    sec.text.push(format!(
        "Base scene {} (N = {}, mu = {}), nu in {:?}, rates gamma_dot* in {:?} sheared to strains {:?}, codes {}.",
        sw.base.name,
        sw.base.particles.count,
        sw.base.contact.mu,
        sw.nu,
        sw.rates,
        sw.strains,
        sw.codes
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let mut points = Vec::new();
    let mut phase = Vec::new();
    for (nu, rate, name) in &sw.points {
        let Some(ss) = suite.scene(name) else {
            continue;
        };
        if let Some(sp) = results.specimen(name).and_then(|p| Specimen::read(p).ok()) {
            if !phase
                .iter()
                .any(|q: &PhasePoint| q.nu == *nu && q.mu0 == ss.scene.preparation.mu0)
            {
                phase.push(PhasePoint {
                    mu0: ss.scene.preparation.mu0,
                    nu: *nu,
                    z0: sp.z0,
                    packing: sp.z0 > 1.0,
                });
            }
        }
        for (k, &code) in sw.codes.iter().enumerate() {
            match run_of(results, name, code) {
                Ok(run) => {
                    let z = steady(&run.samples, Quantity::Z, ss.steady_from);
                    let p = steady(&run.samples, Quantity::P, ss.steady_from);
                    if let (Some(z), Some(p)) = (z, p) {
                        let ri = sw.rates.iter().position(|r| r == rate).unwrap_or(0);
                        points.push(SteadyPoint {
                            label: format!("{}, rate {rate:.1e}", code.name()),
                            color: (ri + 3 * k) % 8,
                            nu: *nu,
                            rate: *rate,
                            z: z.mean,
                            z_ci: (z.lo, z.hi),
                            p: p.mean,
                            p_ci: (p.lo, p.hi),
                        });
                    }
                }
                Err((st, e)) => sec.verdicts.push(row(
                    "run",
                    name,
                    code.name(),
                    if st == Status::Skipped {
                        Status::Skipped
                    } else {
                        Status::Error
                    },
                    e,
                )),
            }
        }
    }
    let points = average_replicas(points);
    let mut measured: Option<CriticalMark> = None;
    if sw.critical {
        let reference = match &sw.reference {
            Some(p) => CriticalReference::load(p).map_err(|e| e.to_string()),
            None => Ok(CriticalReference::default()),
        };
        if let Some(rule) = crate::adaptive::rule_text(sw) {
            sec.text.push(rule);
            for r in &sw.rounds {
                sec.text.push(format!(
                    "round {}{}: added nu {:?} ({}; {:.0} planned CPU s); grid now {:?}; {} estimate nu_c {:.4} [{:.4}, {:.4}], Z_c {:.3} [{:.3}, {:.3}], width {:.3}, miss share {:.3}; {}",
                    r.round,
                    if r.round == 0 { " (coarse pass)" } else { "" },
                    r.added,
                    r.codes.join(", "),
                    r.planned_cpu_s,
                    r.grid,
                    sw.refine.as_ref().map_or("", |x| x.code.name()),
                    r.nu_c, r.nu_ci.0, r.nu_ci.1, r.z_c, r.z_ci.0, r.z_ci.1, r.width, r.miss_share,
                    r.decision
                ));
            }
            let f = format!("{}-refinement.json", sw.name);
            if let Ok(j) = serde_json::to_string_pretty(&serde_json::json!({
                "rule": crate::adaptive::rule_text(sw),
                "rounds": sw.rounds,
            })) {
                let _ = granshear_series::atomic_write(&dir.join(&f), j.as_bytes());
                sec.text
                    .push(format!("every round's grid, estimate and decision: {f}"));
            }
        }
        let mut complete: Vec<(Code, Vec<String>, Vec<Run>)> = Vec::new();
        for &code in &sw.codes {
            // The points this code ran: the coarse pass and the refinement rounds it joined.
            let pts: Vec<&(f64, f64, String)> = sw
                .points
                .iter()
                .filter(|p| suite.scene(&p.2).is_some_and(|s| s.codes.contains(&code)))
                .collect();
            let mut names = Vec::new();
            let mut runs: Vec<Run> = Vec::new();
            for p in &pts {
                if let Ok(r) = run_of(results, &p.2, code) {
                    names.push(p.2.clone());
                    runs.push(r.clone());
                }
            }
            let check = format!("critical point ({})", code.name());
            if runs.len() < pts.len() {
                // Refinement points a stored-reference replay has no run of.
                let unstored: Vec<f64> = {
                    let mut v: Vec<f64> = pts
                        .iter()
                        .filter(|p| !sw.nu.iter().any(|&x| (x - p.0).abs() < 1e-12))
                        .filter(|p| {
                            matches!(results.get(&p.2, code), Some(Outcome::Unavailable(_)))
                        })
                        .map(|p| p.0)
                        .collect();
                    v.sort_by(f64::total_cmp);
                    v.dedup();
                    v
                };
                let st = if !unstored.is_empty()
                    || runs.len()
                        + sec
                            .verdicts
                            .iter()
                            .filter(|v| v.status == Status::Skipped)
                            .count()
                        >= pts.len()
                {
                    Status::Skipped
                } else {
                    Status::Error
                };
                let why = if unstored.is_empty() {
                    String::new()
                } else {
                    format!(
                        ": the refinement points nu = {unstored:?} (placed around the current estimate of {}'s runs) have no stored {} run; the stored-reference path replays only the grids that were stored, and this grid differs from the stored one (the runs or the rule that place it changed). Re-store with `granshear validate --suite {} --write-references` on a machine with {}",
                        sw.refine.as_ref().map_or("", |x| x.code.name()),
                        code.name(),
                        suite.name,
                        code.name()
                    )
                };
                for q in ["nu_c", "Z_c"] {
                    sec.verdicts.push(row(
                        &check,
                        &sw.name,
                        q,
                        st,
                        format!("{} of {} sweep runs available{why}", runs.len(), pts.len()),
                    ));
                }
                continue;
            }
            complete.push((code, names, runs.clone()));
            match reference
                .clone()
                .and_then(|r| critical_point(&runs, &r).map_err(|e| e.to_string()))
            {
                Ok(cr) => {
                    let level = (cr.confidence * 100.0).round();
                    for (q, c) in [("nu_c", cr.nu_c), ("Z_c", cr.z_c)] {
                        let mut r = row(&check, &sw.name, q, check_status(c.status), String::new());
                        r.value = c.estimate;
                        r.ci = Some((c.ci_lo, c.ci_hi));
                        r.margin = Some(c.tolerance);
                        if c.reference != 0.0 {
                            r.margin_rel = Some(c.tolerance / c.reference.abs());
                            r.value_rel = Some((c.estimate - c.reference) / c.reference.abs())
                                .filter(|v| v.is_finite());
                        }
                        r.expected = format!(
                            "{} +- {} ({})",
                            c.reference, c.tolerance, cr.reference_source
                        );
                        r.detail = format!(
                            "{}{}; {level:.0}% interval resampling the seeds ({} or more per cell); curves cross in {:.0}% of {} replicates{}",
                            match c.status { CheckStatus::Within => "within", CheckStatus::Outside => "outside", CheckStatus::Inconclusive => "inconclusive" },
                            seeds_text(&c),
                            cr.min_seeds,
                            100.0 * cr.bootstrap_cross_share,
                            cr.bootstrap_reps,
                            if cr.notes.is_empty() { String::new() } else { format!("; {}", short_paths(&cr.notes.join("; "))) }
                        );
                        sec.verdicts.push(r);
                    }
                    if code == Code::Granshear || measured.is_none() {
                        measured = Some(CriticalMark {
                            nu_c: cr.nu_c.estimate,
                            nu_ci: (cr.nu_c.ci_lo, cr.nu_c.ci_hi),
                            z_c: cr.z_c.estimate,
                            z_ci: (cr.z_c.ci_lo, cr.z_c.ci_hi),
                        })
                        .filter(|m| m.nu_c.is_finite() && m.z_c.is_finite());
                    }
                    let f = format!("{}-{}-critical.txt", sw.name, code.name());
                    let _ =
                        granshear_series::atomic_write(&dir.join(&f), cr.render_text().as_bytes());
                    sec.text.push(format!(
                        "{}: full critical-point analysis in {f}",
                        code.name()
                    ));
                    let unsteady: Vec<String> = cr
                        .runs
                        .iter()
                        .filter(|r| !r.steady_detected)
                        .map(|r| short_paths(&r.path))
                        .collect();
                    if !unsteady.is_empty() {
                        sec.text.push(format!(
                            "{}: MSER-5 found no steady state in {} of {} runs (each used from its truncation bound): {}",
                            code.name(),
                            unsteady.len(),
                            cr.runs.len(),
                            unsteady.join(", ")
                        ));
                    }
                    if let Some(line) = coarse_against_refined(sw, &runs, &cr, &reference) {
                        sec.text.push(format!("{}: {line}", code.name()));
                    }
                }
                Err(e) => {
                    for q in ["nu_c", "Z_c"] {
                        sec.verdicts
                            .push(row(&check, &sw.name, q, Status::Error, e.clone()));
                    }
                }
            }
        }
        if let (Some((ca, na, ra)), Ok(reference)) = (complete.first(), &reference) {
            for (cb, nb, rb) in &complete[1..] {
                // The points both codes ran (the same specimens): the coarse pass and the
                // refinement rounds both joined.
                let pick = |names: &[String], runs: &[Run], other: &[String]| -> Vec<Run> {
                    names
                        .iter()
                        .zip(runs)
                        .filter(|(n, _)| other.contains(n))
                        .map(|(_, r)| r.clone())
                        .collect()
                };
                let (ra, rb) = (pick(na, ra, nb), pick(nb, rb, na));
                if ra.len() < na.len() || rb.len() < nb.len() {
                    sec.text.push(format!(
                        "{} - {}: the difference uses the {} sweep points both codes ran",
                        ca.name(),
                        cb.name(),
                        ra.len()
                    ));
                }
                code_difference_rows(&mut sec, sw, dir, reference, (*ca, &ra), (*cb, &rb));
            }
        }
    }
    // Fig. 14a draws the scaling with the paper's Z_c; the measured crossing is in the verdicts.
    let z_c_for_plot = 4.6;
    let fig = z_vs_nu_figure(&points, measured);
    write_fig(dir, &format!("{}-Z-nu.svg", sw.name), &fig, "Steady coordination number against volume fraction, one curve per shear rate; the curves cross at the critical point (paper Fig. 3). A point with several seeds is their mean; error bars: 95% intervals (over the seeds, or of the single run).".into(), &mut sec.figures, notes);
    let (pz, a) = p_vs_z_figure(&points, z_c_for_plot);
    write_fig(dir, &format!("{}-p-Z.svg", sw.name), &pz, format!("Steady p* against Z, log axis; dashed: the solid-regime scaling p* = A (Z - Z_c)^2 of Sun & Sundaresan{} (paper Fig. 14a).", a.map(|a| format!(" with A = {a:.3e} fitted to Z > Z_c + 0.3")).unwrap_or_default()), &mut sec.figures, notes);
    for (panel, tag) in [(PhasePanel::Nu, "phase-nu"), (PhasePanel::Z, "phase-Z")] {
        let f = phase_figure(panel, &phase, sw.base.contact.mu, measured);
        write_fig(dir, &format!("{}-{tag}.svg", sw.name), &f, "Prepared specimens against the preparation friction mu0 with the critical lines of steady shear (paper eqs. 2-3, Fig. 6).".into(), &mut sec.figures, notes);
    }
    sec
}

/// For a refined sweep: the critical point of the coarse pass's runs alone against that of every
/// run (the coarse runs are among them), and whether their intervals overlap.
fn coarse_against_refined(
    sw: &crate::spec::SweepSpec,
    runs: &[Run],
    all: &granshear_compare::CriticalResult,
    reference: &Result<CriticalReference, String>,
) -> Option<String> {
    sw.refine.as_ref()?;
    let reference = reference.as_ref().ok()?;
    let on_coarse = |r: &Run| {
        let nu = r
            .meta
            .as_ref()
            .and_then(|m| m.scene.get("preparation")?.get("nu")?.as_f64());
        nu.is_some_and(|nu| sw.nu.iter().any(|&x| (x - nu).abs() < 1e-12))
    };
    let coarse: Vec<Run> = runs.iter().filter(|r| on_coarse(r)).cloned().collect();
    if coarse.len() == runs.len() {
        return None;
    }
    let c = match critical_point(&coarse, reference) {
        Ok(c) => c,
        Err(e) => {
            return Some(format!(
                "the coarse grid alone gives no critical point: {e}"
            ))
        }
    };
    let overlap = |a: (f64, f64), b: (f64, f64)| {
        let lo = if a.0.is_nan() || b.0.is_nan() {
            f64::NAN
        } else {
            a.0.max(b.0)
        };
        let hi = if a.1.is_nan() || b.1.is_nan() {
            f64::NAN
        } else {
            a.1.min(b.1)
        };
        if lo <= hi {
            "overlap"
        } else if lo.is_nan() || hi.is_nan() {
            "cannot be compared (no interval)"
        } else {
            "DO NOT overlap"
        }
    };
    Some(format!(
        "coarse grid alone ({} runs, nu {:?}): nu_c {:.4} [{:.4}, {:.4}], Z_c {:.3} [{:.3}, {:.3}]; refined grid (all {} runs, the coarse ones among them): nu_c {:.4} [{:.4}, {:.4}], Z_c {:.3} [{:.3}, {:.3}]; the nu_c intervals {}, the Z_c intervals {}",
        coarse.len(),
        sw.nu,
        c.nu_c.estimate,
        c.nu_c.ci_lo,
        c.nu_c.ci_hi,
        c.z_c.estimate,
        c.z_c.ci_lo,
        c.z_c.ci_hi,
        runs.len(),
        all.nu_c.estimate,
        all.nu_c.ci_lo,
        all.nu_c.ci_hi,
        all.z_c.estimate,
        all.z_c.ci_lo,
        all.z_c.ci_hi,
        overlap((c.nu_c.ci_lo, c.nu_c.ci_hi), (all.nu_c.ci_lo, all.nu_c.ci_hi)),
        overlap((c.z_c.ci_lo, c.z_c.ci_hi), (all.z_c.ci_lo, all.z_c.ci_hi)),
    ))
}

/// The rows of the code-to-code difference of a sweep's critical point, a - b (nu_c, Z_c), and
/// its analysis in `<sweep>-<a>-<b>-critical-difference.txt`.
fn code_difference_rows(
    sec: &mut Section,
    sw: &crate::spec::SweepSpec,
    dir: &Path,
    reference: &CriticalReference,
    (ca, ra): (Code, &[Run]),
    (cb, rb): (Code, &[Run]),
) {
    let check = format!("critical point ({} - {})", ca.name(), cb.name());
    match critical_difference(ra, rb, reference, &reference.code_difference) {
        Ok(d) => {
            let level = (d.confidence * 100.0).round();
            for (q, c) in [("nu_c", d.nu_c), ("Z_c", d.z_c)] {
                let mut r = row(&check, &sw.name, q, check_status(c.status), String::new());
                r.value = c.estimate;
                r.ci = Some((c.ci_lo, c.ci_hi));
                r.margin = Some(c.tolerance);
                r.expected = format!(
                    "0 +- {} (reference/critical.toml [code_difference])",
                    c.tolerance
                );
                r.detail = format!(
                    "{}{}; {level:.0}% interval of the difference resampling the specimens ({}); both codes' fitted curves meet in {:.0}% of {} replicates{}",
                    match c.status {
                        CheckStatus::Within => "the codes agree",
                        CheckStatus::Outside => "the codes differ",
                        CheckStatus::Inconclusive => "inconclusive",
                    },
                    seeds_text(&c),
                    if d.paired { "paired by specimen: both codes sheared the same granshear-prepared specimens" } else { "unpaired" },
                    100.0 * d.bootstrap_cross_share,
                    d.bootstrap_reps,
                    if d.notes.is_empty() { String::new() } else { format!("; {}", d.notes.join("; ")) }
                );
                sec.verdicts.push(r);
            }
            let f = format!(
                "{}-{}-{}-critical-difference.txt",
                sw.name,
                ca.name(),
                cb.name()
            );
            let _ = granshear_series::atomic_write(
                &dir.join(&f),
                d.render_text(ca.name(), cb.name()).as_bytes(),
            );
            sec.text.push(format!(
                "{} - {}: nu_c {:+.4} [{:+.4}, {:+.4}], Z_c {:+.3} [{:+.3}, {:+.3}] ({level:.0}% intervals, {}); full analysis in {f}",
                ca.name(),
                cb.name(),
                d.nu_c.estimate,
                d.nu_c.ci_lo,
                d.nu_c.ci_hi,
                d.z_c.estimate,
                d.z_c.ci_lo,
                d.z_c.ci_hi,
                if d.paired { "paired by specimen" } else { "unpaired" }
            ));
        }
        Err(e) => {
            for q in ["nu_c", "Z_c"] {
                sec.verdicts
                    .push(row(&check, &sw.name, q, Status::Error, e.to_string()));
            }
        }
    }
}

/// "(~n seeds per cell would decide it)" of an inconclusive value ("at least" when its interval
/// is unbounded: the figure then comes from the replicates whose lines meet).
fn seeds_text(c: &granshear_compare::critical::Check) -> String {
    match c.seeds_needed {
        Some(n) => format!(
            " ({}~{n} seeds per cell would decide it, at the measured scatter)",
            if c.ci_lo.is_finite() && c.ci_hi.is_finite() {
                ""
            } else {
                "at least "
            }
        ),
        None => String::new(),
    }
}

/// The report status of a checked critical value or difference.
fn check_status(s: CheckStatus) -> Status {
    match s {
        CheckStatus::Within => Status::Pass,
        CheckStatus::Outside => Status::Fail,
        CheckStatus::Inconclusive => Status::Inconclusive,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(label: &str, nu: f64, z: f64) -> SteadyPoint {
        SteadyPoint {
            label: label.into(),
            color: 0,
            nu,
            rate: 1e-4,
            z,
            z_ci: (z - 0.1, z + 0.1),
            p: 1e-3 * z,
            p_ci: (0.0, 1.0),
        }
    }

    /// Seeds of one (curve, nu) become one point: the mean, with the t interval over seeds; a
    /// lone run keeps its own interval; other curves and volume fractions stay apart.
    #[test]
    fn replicas_average_per_curve_and_nu() {
        let pts = vec![
            pt("a", 0.59, 2.0),
            pt("a", 0.59, 3.0),
            pt("a", 0.59, 4.0),
            pt("a", 0.60, 5.0),
            pt("b", 0.59, 1.0),
        ];
        let out = average_replicas(pts);
        assert_eq!(out.len(), 3);
        let a = &out[0];
        assert_eq!((a.label.as_str(), a.nu, a.z), ("a", 0.59, 3.0));
        // sd = 1, m = 3: half-width t(0.975, 2) / sqrt(3) = 4.303 / 1.732 = 2.484
        assert!((a.z_ci.1 - 3.0 - 2.484).abs() < 2e-3, "{:?}", a.z_ci);
        assert!((a.p - 3e-3).abs() < 1e-15);
        assert_eq!(out[1].z_ci, (4.9, 5.1));
        assert_eq!((out[2].label.as_str(), out[2].z), ("b", 1.0));
    }
}
