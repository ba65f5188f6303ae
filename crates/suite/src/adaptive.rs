//! **Adaptive sweeps** (`[sweep.refine]`): after the coarse pass of a critical sweep, refine its
//! nu grid around the *current* estimate of nu_c (never around the paper's value), round by
//! round, until the interval stops shrinking, the verdict is decided, or the rounds or the budget
//! are spent.
//!
//! The rule, after the coarse pass (round 0) and after every refinement round r:
//!
//! 1. The critical point of the refining code's runs over the whole grid so far
//!    (`granshear_compare::critical_point`, the reference of the sweep) gives nu_c, Z_c with
//!    their 95 % intervals; the round's *width* is w = max(hw(nu_c) / tol(nu_c),
//!    hw(Z_c) / tol(Z_c)) (hw the half-width, infinite when an interval is unbounded) and its
//!    *miss share* m the share of bootstrap replicates whose lines do not meet.
//! 2. Stop when: the estimate is not finite (the curves do not cross); both values are decided
//!    (neither inconclusive); r = `rounds`; or r >= 1 and the interval did not shrink: shrinking
//!    means w finite and (the previous w infinite or w <= shrink x the previous w), or, both
//!    infinite, m <= shrink x the previous m (fewer replicates leave the swept range).
//! 3. Otherwise the next round r + 1 adds nu = round(nu_c + o x s / 2^r, 4 decimals) for every
//!    offset o of `offsets`, s the coarse spacing (the smallest gap of the coarse grid), keeping
//!    those inside the coarse range and not already in the grid (within 5e-5); none left: stop.
//! 4. Each new nu gets every rate and the refinement's `replicas` seeds (default: the sweep's), the same specimens (seed -> specimen) for
//!    every code. Budget: the planned CPU seconds (`reference/perf/plan.toml` throughputs, not
//!    those measured on this machine, so that the grid does not depend on the cache) of the coarse
//!    pass and of every round so far, with the new round's: the refining code runs the round
//!    only if that fits `budget_cpu_s`, else stop; every other code of the sweep then joins the
//!    round, in the sweep's order, while it still fits (a code left out of a round is left out
//!    of every later one, so each code's grid is the coarse pass and a prefix of the rounds).
//!
//! Deterministic: the same runs give the same estimates (the bootstrap is seeded), hence the
//! same grid. A peer replayed from stored references (`--no-peers`, or the program absent) has
//! only the grids that were stored (`validate --write-references` stores the refined points
//! too); a refined point without a stored run makes that code's critical row SKIPPED.

use crate::exec::{execute, ExecOptions, Outcome, Results, Source};
use crate::spec::{Code, Suite, SuiteScene, SweepSpec};
use crate::work::Throughputs;
use granshear_compare::critical::{CheckStatus, CriticalResult};
use granshear_compare::{critical_point, CriticalReference};
use granshear_series::Run;

pub use crate::spec::Round;

/// The refinement rule in words, for the report.
pub fn rule_text(sw: &SweepSpec) -> Option<String> {
    let r = sw.refine.as_ref()?;
    let caution = if r.rounds > 1 {
        "; caution: the coverage of the intervals is measured for one round (crates/compare/tests/coverage.rs); after two it fell to ~0.90 on a synthetic truth whose slow rate steps across nu_c"
    } else {
        ""
    };
    Some(format!(
        "adaptive sweep: coarse pass nu = {:?}; after it and after every round the critical point of {}'s runs over the grid so far; next round r adds nu = round(nu_c + o x {:.4} / 2^(r-1), 4 decimals) for o in {:?} (inside the coarse range, not already swept), every rate, {} seeds, the same specimens for every code; stop when the estimate is not finite, both values are decided, {} rounds are done, the interval did not shrink (width = max(hw(nu_c)/tol, hw(Z_c)/tol) not <= {} x the previous, or, both unbounded, the share of replicates whose lines do not meet not <= {} x the previous), no new point is left, or the planned CPU seconds (reference/perf/plan.toml throughputs) would pass {} s; a peer joins a round only while it fits the budget{caution}",
        sw.nu,
        r.code.name(),
        coarse_spacing(&sw.nu),
        r.offsets,
        r.replicas,
        r.rounds,
        r.shrink,
        r.shrink,
        r.budget_cpu_s
    ))
}

/// The smallest gap of the coarse grid.
fn coarse_spacing(nu: &[f64]) -> f64 {
    let mut v = nu.to_vec();
    v.sort_by(f64::total_cmp);
    v.windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 1e-12)
        .fold(f64::INFINITY, f64::min)
}

/// The distinct volume fractions of a sweep's points, sorted.
pub fn grid(sw: &SweepSpec) -> Vec<f64> {
    let mut v: Vec<f64> = sw.points.iter().map(|p| p.0).collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    v
}

/// The points of round `round` (>= 1) around the estimate `nu_c` (rule, step 3).
pub fn next_points(sw: &SweepSpec, nu_c: f64, round: usize) -> Vec<f64> {
    let Some(r) = &sw.refine else {
        return Vec::new();
    };
    let s = coarse_spacing(&sw.nu) / 2f64.powi(round as i32 - 1);
    let (lo, hi) = sw
        .nu
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let have = grid(sw);
    let mut out: Vec<f64> = Vec::new();
    for o in &r.offsets {
        let nu = ((nu_c + o * s) * 1e4).round() / 1e4;
        if nu < lo - 1e-12 || nu > hi + 1e-12 {
            continue;
        }
        if have.iter().chain(&out).any(|&x| (x - nu).abs() < 5e-5) {
            continue;
        }
        out.push(nu);
    }
    out.sort_by(f64::total_cmp);
    out
}

/// Planned CPU seconds of `scenes` per code (the preparations, shared by every code, are counted
/// with the first code of each scene), at the throughputs `t`.
pub fn planned_cpu_s(scenes: &[SuiteScene], t: &Throughputs) -> Vec<(Code, f64)> {
    let mut out: Vec<(Code, f64)> = Vec::new();
    let mut add = |c: Code, s: f64| match out.iter_mut().find(|x| x.0 == c) {
        Some(x) => x.1 += s,
        None => out.push((c, s)),
    };
    for item in crate::plan::planned_items(scenes) {
        match item {
            crate::plan::Planned::Prepare(ss, w) => add(ss.codes[0], t.cpu_seconds(&w)),
            crate::plan::Planned::Run(_, c, w) => add(c, t.cpu_seconds(&w)),
        }
    }
    out
}

/// The planned cost of an adaptive sweep before it runs: the coarse pass per code and a full
/// round (every offset) per code, for the line `validate` prints first.
pub fn plan_text(suite: &Suite) -> Vec<String> {
    let t = Throughputs::embedded();
    let mut out = Vec::new();
    for sw in &suite.sweeps {
        let Some(r) = &sw.refine else { continue };
        let coarse: Vec<SuiteScene> = sw
            .points
            .iter()
            .filter_map(|p| suite.scene(&p.2).cloned())
            .collect();
        let c = planned_cpu_s(&coarse, &t);
        let mut probe = sw.clone();
        // Any distinct nu inside the coarse range cost the same (the steps do not depend on nu).
        let lo = sw.nu.iter().copied().fold(f64::INFINITY, f64::min);
        let n = r.offsets.len() as f64;
        let round: Vec<f64> = (0..r.offsets.len())
            .map(|k| lo + coarse_spacing(&sw.nu) * (k as f64 + 1.0) / (n + 1.0))
            .collect();
        let one = probe
            .expand_seeds(&round, &sw.codes, r.replicas)
            .unwrap_or_default();
        let o = planned_cpu_s(&one, &t);
        let fmt = |v: &[(Code, f64)]| {
            v.iter()
                .map(|(c, s)| format!("{} {s:.0}", c.name()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let total_c: f64 = c.iter().map(|x| x.1).sum();
        let total_o: f64 = o.iter().map(|x| x.1).sum();
        out.push(format!(
            "sweep {}: planned CPU seconds (reference/perf/plan.toml): coarse pass {total_c:.0} ({}); a refinement round of up to {} nu x {} rates x {} seeds {total_o:.0} ({}); up to {} rounds: at most {:.0} in all, budget {:.0}",
            sw.name,
            fmt(&c),
            r.offsets.len(),
            sw.rates.len(),
            r.replicas,
            fmt(&o),
            r.rounds,
            (total_c + r.rounds as f64 * total_o).min(r.budget_cpu_s.max(total_c)),
            r.budget_cpu_s
        ));
    }
    out
}

fn log(msg: &str) {
    if !crate::exec::QUIET.load(std::sync::atomic::Ordering::Relaxed) {
        eprintln!("{msg}");
    }
}

/// The refining code's runs of every point of the sweep, or why not.
fn runs_of(sw: &SweepSpec, results: &Results, code: Code) -> Result<Vec<Run>, String> {
    let mut runs = Vec::new();
    for (_, _, name) in &sw.points {
        match results.get(name, code) {
            Some(Outcome::Done(d)) => runs.push(d.run.clone()),
            Some(Outcome::Failed(e)) => return Err(format!("{name}: {} failed: {e}", code.name())),
            Some(Outcome::Unavailable(e)) => return Err(format!("{name}: {e}")),
            None => return Err(format!("{name}: no {} run planned", code.name())),
        }
    }
    Ok(runs)
}

fn half(ci: (f64, f64)) -> f64 {
    let h = 0.5 * (ci.1 - ci.0);
    if h.is_finite() {
        h
    } else {
        f64::INFINITY
    }
}

/// (width, miss share) of a critical result (module docs).
fn width_of(r: &CriticalResult) -> (f64, f64) {
    let w = (half((r.nu_c.ci_lo, r.nu_c.ci_hi)) / r.nu_c.tolerance)
        .max(half((r.z_c.ci_lo, r.z_c.ci_hi)) / r.z_c.tolerance);
    (w, 1.0 - r.bootstrap_cross_share)
}

/// Did the interval shrink from `prev` to `cur` (module docs, step 2)?
pub fn shrank(prev: (f64, f64), cur: (f64, f64), shrink: f64) -> bool {
    if cur.0.is_finite() {
        !prev.0.is_finite() || cur.0 <= shrink * prev.0
    } else {
        !prev.0.is_finite() && prev.1 > 0.0 && cur.1 <= shrink * prev.1
    }
}

/// Refine every sweep of `suite` that declares `[sweep.refine]` (module docs): add the rounds'
/// scenes to the suite, run them (`execute` again: what is done is found in the cache), and
/// record every round in the sweep's `rounds`. Returns the results of the last execution.
pub fn refine(suite: &mut Suite, mut results: Results, opts: &ExecOptions) -> Results {
    let t = Throughputs::embedded();
    for si in 0..suite.sweeps.len() {
        let Some(spec) = suite.sweeps[si].refine.clone() else {
            continue;
        };
        let reference = match &suite.sweeps[si].reference {
            Some(p) => CriticalReference::load(p).map_err(|e| e.to_string()),
            None => Ok(CriticalReference::default()),
        };
        let coarse: Vec<SuiteScene> = suite.sweeps[si]
            .points
            .iter()
            .filter_map(|p| suite.scene(&p.2).cloned())
            .collect();
        let mut spent: f64 = planned_cpu_s(&coarse, &t).iter().map(|x| x.1).sum();
        let mut codes: Vec<Code> = suite.sweeps[si].codes.clone();
        let mut round = 0usize;
        let mut added = suite.sweeps[si].nu.clone();
        let mut round_cost = spent;
        let mut prev: Option<(f64, f64)> = None;
        loop {
            let sw = &suite.sweeps[si];
            let est = reference.clone().and_then(|r| {
                runs_of(sw, &results, spec.code)
                    .and_then(|runs| critical_point(&runs, &r).map_err(|e| e.to_string()))
            });
            let mut rec = Round {
                round,
                added: added.clone(),
                codes: codes.iter().map(|c| c.name().to_string()).collect(),
                grid: grid(sw),
                nu_c: f64::NAN,
                nu_ci: (f64::NAN, f64::NAN),
                z_c: f64::NAN,
                z_ci: (f64::NAN, f64::NAN),
                width: f64::INFINITY,
                miss_share: f64::NAN,
                planned_cpu_s: round_cost,
                decision: String::new(),
            };
            let next: Result<Vec<f64>, String> = match &est {
                Err(e) => Err(format!("no estimate ({e}): stop")),
                Ok(r) => {
                    rec.nu_c = r.nu_c.estimate;
                    rec.nu_ci = (r.nu_c.ci_lo, r.nu_c.ci_hi);
                    rec.z_c = r.z_c.estimate;
                    rec.z_ci = (r.z_c.ci_lo, r.z_c.ci_hi);
                    let wm = width_of(r);
                    (rec.width, rec.miss_share) = wm;
                    let decided = r.nu_c.status != CheckStatus::Inconclusive
                        && r.z_c.status != CheckStatus::Inconclusive;
                    if !(rec.nu_c.is_finite() && rec.z_c.is_finite()) {
                        Err("the curves do not cross: no estimate to refine around; stop".into())
                    } else if decided {
                        Err("both values decided: stop".into())
                    } else if prev.is_some_and(|p| !shrank(p, wm, spec.shrink)) {
                        Err(format!(
                            "the interval did not shrink (width {:.3} after {:.3}, miss share {:.3} after {:.3}; needed <= {} x): stop",
                            wm.0,
                            prev.map_or(f64::NAN, |p| p.0),
                            wm.1,
                            prev.map_or(f64::NAN, |p| p.1),
                            spec.shrink
                        ))
                    } else if round >= spec.rounds {
                        Err(format!("{} rounds done: stop", spec.rounds))
                    } else {
                        prev = Some(wm);
                        let pts = next_points(sw, rec.nu_c, round + 1);
                        if pts.is_empty() {
                            Err("no new point left around the estimate: stop".into())
                        } else {
                            Ok(pts)
                        }
                    }
                }
            };
            let pts = match next {
                Err(why) => {
                    rec.decision = why;
                    log(&format!(
                        "adaptive sweep {}: round {round}: nu_c {:.4} [{:.4}, {:.4}], Z_c {:.3} [{:.3}, {:.3}]; {}",
                        sw.name, rec.nu_c, rec.nu_ci.0, rec.nu_ci.1, rec.z_c, rec.z_ci.0, rec.z_ci.1, rec.decision
                    ));
                    suite.sweeps[si].rounds.push(rec);
                    break;
                }
                Ok(p) => p,
            };
            // Budget: the refining code first, then the others while they fit.
            let mut probe = sw.clone();
            let scenes_of = |probe: &mut SweepSpec, cs: &[Code]| {
                probe.points.clear();
                probe
                    .expand_seeds(&pts, cs, spec.replicas)
                    .unwrap_or_default()
            };
            let cost = |cs: &[Code], probe: &mut SweepSpec| -> f64 {
                planned_cpu_s(&scenes_of(probe, cs), &t)
                    .iter()
                    .map(|x| x.1)
                    .sum()
            };
            let mut chosen = vec![spec.code];
            let c0 = cost(&chosen, &mut probe);
            if spent + c0 > spec.budget_cpu_s {
                rec.decision = format!(
                    "round {} (nu {pts:?}) would need {c0:.0} planned CPU s of {} beyond the {spent:.0} spent, past the budget {:.0}: stop",
                    round + 1,
                    spec.code.name(),
                    spec.budget_cpu_s
                );
                log(&format!(
                    "adaptive sweep {}: round {round}: {}",
                    sw.name, rec.decision
                ));
                suite.sweeps[si].rounds.push(rec);
                break;
            }
            let mut c = c0;
            let mut left_out = Vec::new();
            for &code in codes.iter().filter(|&&x| x != spec.code) {
                let mut with = chosen.clone();
                with.push(code);
                let cw = cost(&with, &mut probe);
                if spent + cw <= spec.budget_cpu_s {
                    chosen = with;
                    c = cw;
                } else {
                    left_out.push(code.name());
                }
            }
            rec.decision = format!(
                "round {} adds nu {pts:?} around nu_c {:.4} ({} planned CPU s, codes {}){}",
                round + 1,
                rec.nu_c,
                c.round(),
                chosen
                    .iter()
                    .map(|c| c.name())
                    .collect::<Vec<_>>()
                    .join(", "),
                if left_out.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; {} left out: past the budget {:.0}",
                        left_out.join(", "),
                        spec.budget_cpu_s
                    )
                }
            );
            log(&format!(
                "adaptive sweep {}: round {round}: nu_c {:.4} [{:.4}, {:.4}], Z_c {:.3} [{:.3}, {:.3}]; {}",
                sw.name, rec.nu_c, rec.nu_ci.0, rec.nu_ci.1, rec.z_c, rec.z_ci.0, rec.z_ci.1, rec.decision
            ));
            suite.sweeps[si].rounds.push(rec);
            // Keep the sweep's order of codes.
            codes.retain(|c| chosen.contains(c));
            let new = match suite.sweeps[si].expand_seeds(&pts, &codes, spec.replicas) {
                Ok(n) => n,
                Err(e) => {
                    if let Some(last) = suite.sweeps[si].rounds.last_mut() {
                        last.decision = format!("the new points are invalid scenes ({e}): stop");
                    }
                    break;
                }
            };
            suite.scenes.extend(new);
            spent += c;
            round_cost = c;
            round += 1;
            added = pts;
            let earlier = std::mem::replace(&mut results, execute(suite, opts));
            keep_live(&mut results, &earlier);
        }
    }
    results
}

/// A run this invocation produced in an earlier round is found in the cache by the next
/// `execute`; it stays `Live`, so the report's provenance and wall-time scope say what was run now.
fn keep_live(results: &mut Results, earlier: &Results) {
    for (name, code, outcome) in results.runs.iter_mut() {
        if let Outcome::Done(d) = outcome {
            let was_live = earlier.runs.iter().any(|(n, c, o)| {
                n == name && c == code && matches!(o, Outcome::Done(e) if e.source == Source::Live)
            });
            if was_live && d.source == Source::Cache {
                d.source = Source::Live;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn results(runs: &[(&str, Source)]) -> Results {
        Results {
            runs: runs
                .iter()
                .map(|(name, source)| {
                    let source = source.clone();
                    let run = Run {
                        dir: name.into(),
                        samples: Vec::new(),
                        meta: None,
                    };
                    let done = crate::exec::Done { run, source };
                    (
                        name.to_string(),
                        Code::Granshear,
                        Outcome::Done(Box::new(done)),
                    )
                })
                .collect(),
            specimens: Vec::new(),
            peer_versions: Vec::new(),
        }
    }

    /// The coarse pass's runs, produced by this invocation, are found in the cache by the
    /// round's `execute`: they stay live; runs that were cached before stay cached.
    #[test]
    fn runs_of_an_earlier_round_stay_live() {
        let earlier = results(&[("a", Source::Live), ("b", Source::Cache)]);
        let mut now = results(&[
            ("a", Source::Cache),
            ("b", Source::Cache),
            ("c", Source::Live),
        ]);
        keep_live(&mut now, &earlier);
        let sources: Vec<Source> = now
            .runs
            .iter()
            .map(|(_, _, o)| match o {
                Outcome::Done(d) => d.source.clone(),
                _ => unreachable!(),
            })
            .collect();
        assert_eq!(sources, vec![Source::Live, Source::Cache, Source::Live]);
    }

    fn sweep(refine: &str) -> Suite {
        let dir = tempfile::tempdir().unwrap();
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let base = repo.join("decks/suites/scenes/critical_base_n500.toml");
        let f = dir.path().join("s.toml");
        std::fs::write(
            &f,
            format!(
                "name = \"s\"\n[[sweep]]\nname = \"w\"\nbase = {:?}\nnu = [0.58, 0.585, 0.59, 0.595, 0.6, 0.605, 0.61, 0.615, 0.62]\nrates = [1e-3, 3.16e-3]\nreplicas = 3\ncodes = [\"granshear\", \"lammps\"]\n{refine}",
                base.display().to_string()
            ),
        )
        .unwrap();
        crate::spec::load(&f).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The points of a round: around the estimate at half and a quarter of the coarse spacing
    /// (halved each round), rounded to 4 decimals, never repeating a swept nu nor leaving the
    /// coarse range; the same estimate gives the same points.
    #[test]
    fn next_points_around_the_estimate() {
        let s = sweep("[sweep.refine]\nrounds = 3\nbudget_cpu_s = 2400\n");
        let sw = &s.sweeps[0];
        assert_eq!(sw.refine.as_ref().unwrap().code, Code::Granshear);
        assert_eq!(
            next_points(sw, 0.6055, 1),
            vec![0.603, 0.6043, 0.6068, 0.608]
        );
        assert_eq!(
            next_points(sw, 0.6055, 2),
            vec![0.6043, 0.6049, 0.6061, 0.6068]
        );
        // 0.6 +- 0.0025 and 0.6 +- 0.00125: 0.5975, 0.5988, 0.6012 (0.60125 in binary is just below), 0.6025; 0.6 itself is swept.
        assert_eq!(
            next_points(sw, 0.6, 1),
            vec![0.5975, 0.5988, 0.6012, 0.6025]
        );
        // At the edge: nothing beyond 0.62.
        assert_eq!(next_points(sw, 0.6195, 1), vec![0.617, 0.6183]);
        assert_eq!(next_points(sw, 0.6055, 1), next_points(sw, 0.6055, 1));
        // New points expand to every rate and seed, with the coarse pass's seeds.
        let mut w = sw.clone();
        let n = w.expand(&[0.603], &[Code::Granshear]).unwrap();
        assert_eq!(n.len(), 2 * 3);
        let mut seeds: Vec<u64> = n.iter().map(|x| x.scene.seed).collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(seeds.len(), 3);
        assert!(n.iter().all(|x| x.scene.preparation.nu == 0.603));
        assert!(n[0].scene.name.contains("nu0p603"), "{}", n[0].scene.name);
    }

    /// The refined points' seeds per cell: the sweep's by default, `replicas` when given; the
    /// first seeds are the coarse pass's (the same seed -> specimen map).
    #[test]
    fn refine_replicas_set_the_round_seeds() {
        let s = sweep("[sweep.refine]\nrounds = 1\nbudget_cpu_s = 2400\n");
        assert_eq!(s.sweeps[0].refine.as_ref().unwrap().replicas, 3);
        let s = sweep("[sweep.refine]\nrounds = 1\nbudget_cpu_s = 2400\nreplicas = 9\n");
        let mut w = s.sweeps[0].clone();
        let k = w.refine.as_ref().unwrap().replicas;
        assert_eq!(k, 9);
        let n = w.expand_seeds(&[0.603], &[Code::Granshear], k).unwrap();
        assert_eq!(n.len(), 2 * 9);
        let mut seeds: Vec<u64> = n.iter().map(|x| x.scene.seed).collect();
        seeds.sort();
        seeds.dedup();
        let base = w.base.seed;
        assert_eq!(seeds, (0..9).map(|j| base + j).collect::<Vec<_>>());
        assert!(rule_text(&w).unwrap().contains("every rate, 9 seeds"));
    }

    /// The stop rule: shrinking by the width, or by the miss share when both are unbounded.
    #[test]
    fn shrink_rule() {
        let inf = f64::INFINITY;
        assert!(shrank((inf, 0.08), (1.5, 0.0), 0.8));
        assert!(shrank((2.0, 0.0), (1.6, 0.0), 0.8));
        assert!(!shrank((2.0, 0.0), (1.7, 0.0), 0.8));
        assert!(!shrank((2.0, 0.0), (inf, 0.01), 0.8));
        assert!(shrank((inf, 0.10), (inf, 0.08), 0.8));
        assert!(!shrank((inf, 0.10), (inf, 0.09), 0.8));
    }

    /// Bad refinement tables are refused by field.
    #[test]
    fn refine_table_is_checked() {
        let dir = tempfile::tempdir().unwrap();
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let base = repo.join("decks/suites/scenes/critical_base_n500.toml");
        for (table, field) in [
            ("rounds = 0\nbudget_cpu_s = 10", "refine.rounds"),
            ("rounds = 2\nbudget_cpu_s = -1", "refine.budget_cpu_s"),
            (
                "rounds = 2\nbudget_cpu_s = 10\nshrink = 1.0",
                "refine.shrink",
            ),
            (
                "rounds = 2\nbudget_cpu_s = 10\noffsets = []",
                "refine.offsets",
            ),
            (
                "rounds = 2\nbudget_cpu_s = 10\ncode = \"yade\"",
                "refine.code",
            ),
            (
                "rounds = 2\nbudget_cpu_s = 10\nreplicas = 0",
                "refine.replicas",
            ),
            (
                "rounds = 2\nbudget_cpu_s = 10\nreplicas = 65",
                "refine.replicas",
            ),
        ] {
            let f = dir.path().join("s.toml");
            std::fs::write(
                &f,
                format!(
                    "name = \"s\"\n[[sweep]]\nname = \"w\"\nbase = {:?}\nnu = [0.58, 0.6, 0.62]\nrates = [1e-3, 3.16e-3]\n[sweep.refine]\n{table}\n",
                    base.display().to_string()
                ),
            )
            .unwrap();
            let e = crate::spec::load(&f).unwrap_err().to_string();
            assert!(e.contains(field), "{table}: {e}");
        }
    }
}
