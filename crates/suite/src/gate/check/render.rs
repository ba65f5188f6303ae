//! The gate report as text and markdown (`impl GateReport`), apart from the judging.

use super::*;

pub(super) fn pm(e: &MeanEstimate) -> String {
    format!("{:.5e} +- {:.1e}", e.mean, e.se)
}

pub(super) fn quantity_rows(s: &mut String, other: &str, q: &[QuantityResult]) {
    let _ = writeln!(
        s,
        "  {:<22} {:<23} {:<23} {:<34} {:>10}  verdict",
        "quantity", "current", other, "diff [90% CI]", "margin"
    );
    for r in q {
        let e = &r.equivalence;
        let _ = writeln!(
            s,
            "  {:<22} {:<23} {:<23} {:<34} {:>10.3e}  {}{}{}",
            format!("{} ({})", r.quantity, r.margin_from),
            pm(&r.current),
            pm(&r.other),
            format!("{:+.3e} [{:+.3e}, {:+.3e}]", e.diff, e.ci_lo, e.ci_hi),
            e.margin,
            r.verdict.name(),
            if r.paired { " (seed-paired)" } else { "" },
            if r.required { "" } else { " (not required)" }
        );
    }
}

impl GateReport {
    /// A readable table of every check and what failed.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "granshear gate {} (engine commit {}){}",
            self.gate,
            &self.git_commit[..self.git_commit.len().min(12)],
            self.injected
                .as_ref()
                .map(|i| format!(", DELIBERATE FAULT INJECTED: {i}"))
                .unwrap_or_default()
        );
        if let Some(b) = &self.build {
            let _ = writeln!(s, "build: {}", b.summary());
        }
        for (k, sc) in self.scenes.iter().enumerate() {
            if k > 0 && self.scenes[k - 1].scene == sc.scene {
                // The same scene on another code path: the baseline was named above.
                let _ = writeln!(
                    s,
                    "\nscene {}{} (same baseline)",
                    sc.scene,
                    sc.path
                        .map(|p| format!(" on {}", p.describe()))
                        .unwrap_or_default()
                );
            } else {
                let _ = writeln!(
                    s,
                    "\nscene {}{} (hash {}, {} seeds) vs baseline accepted {} by {} at commit {}: {:?}",
                    sc.scene,
                    sc.path
                        .map(|p| format!(" on {}", p.describe()))
                        .unwrap_or_default(),
                    sc.scene_hash,
                    sc.seeds.len(),
                    sc.baseline_accepted_at,
                    sc.baseline_accepted_by,
                    &sc.baseline_commit[..sc.baseline_commit.len().min(12)],
                    sc.baseline_why
                );
            }
            let _ = writeln!(
                s,
                "  series byte-identical to the baseline: {}/{}{}",
                sc.identical,
                sc.seeds.len(),
                sc.same_bits_as_widest
                    .map(|k| format!(
                        "; to the widest SIMD level's at this thread count: {k}/{}",
                        sc.seeds.len()
                    ))
                    .unwrap_or_default()
            );
            let checks = sc
                .steady_check
                .iter()
                .map(|c| {
                    format!(
                        "{} {:.3}{}",
                        c.quantity,
                        c.mser_strain,
                        if c.ok { "" } else { " (LATE)" }
                    )
                })
                .collect::<Vec<_>>()
                .join(", ");
            let _ = writeln!(
                s,
                "  steady means over strain [{:.3}, {:.3}]; MSER-5 end of transient of the ensemble mean: {}",
                sc.steady_from, sc.steady_to, checks
            );
            quantity_rows(&mut s, "baseline", &sc.steady);
            if let Some(c) = &sc.comparator {
                let o = &c.onset;
                let _ = writeln!(
                    s,
                    "  onset (Z crosses {}): current {:?}, baseline {:?}: {}",
                    o.zc,
                    o.a.state,
                    o.b.state,
                    o.verdict.name()
                );
                let _ = writeln!(
                    s,
                    "  (comparator's own MSER steady verdicts, information only: {}; steady from strain {:.3}{})",
                    c.steady
                        .iter()
                        .filter(|r| r.required)
                        .map(|r| format!("{} {}", r.quantity, r.verdict.name()))
                        .collect::<Vec<_>>()
                        .join(", "),
                    c.steady_start,
                    if c.steady_detected { "" } else { ", MSER-5 at its search bound in some run" }
                );
            }
            if let Some(e) = &sc.comparator_error {
                let _ = writeln!(s, "  comparator: unusable input: {e}");
            }
            if let Some(t) = &sc.trajectory {
                let devs = t
                    .quantities
                    .iter()
                    .map(|q| format!("{} {:.1e}", q.quantity, q.max_rel_dev))
                    .collect::<Vec<_>>()
                    .join(", ");
                let _ = writeln!(
                    s,
                    "  trajectory: {} steps from the seed-{} specimen, {} samples, max rel. deviation {} (tol {:.0e}): {}{}",
                    t.steps,
                    t.seed,
                    t.samples,
                    if devs.is_empty() { "-".into() } else { devs },
                    t.rel_tol,
                    if t.pass { "reproduced" } else { "DIFFERS" },
                    if t.note.is_empty() { String::new() } else { format!(" ({})", t.note) }
                );
            }
            if let Some(pr) = &sc.paired {
                let _ = writeln!(
                    s,
                    "  paired transient: the baseline's specimens of seeds {:?} re-sheared, means over strain [{}, {}], margin {} % of the baseline mean: {}",
                    pr.seeds,
                    pr.from,
                    pr.to,
                    pr.rel * 100.0,
                    if pr.pass { "reproduced" } else { "DIFFERS" }
                );
                quantity_rows(&mut s, "baseline", &pr.quantities);
                if let Some(e) = &pr.error {
                    let _ = writeln!(s, "  paired transient: {e}");
                }
            }
            if let Some(pr) = &sc.prepared {
                let _ = writeln!(
                    s,
                    "  prepared state: the {} specimens prepared now against the baseline's (from {}): {} of {} exact checks hold{}",
                    pr.seeds.len(),
                    pr.baseline_source,
                    pr.exact_checks - pr.exact_failures.len(),
                    pr.exact_checks,
                    if pr.pass { "" } else { "; DIFFERS" }
                );
                for f in &pr.exact_failures {
                    let _ = writeln!(s, "    {f}");
                }
                for n in &pr.notes {
                    let _ = writeln!(s, "    note: {n}");
                }
                if !pr.quantities.is_empty() {
                    quantity_rows(&mut s, "baseline", &pr.quantities);
                }
            }
            for p in &sc.peers {
                let _ = writeln!(s, "  vs stored {} ensemble ({} runs):", p.code, p.runs);
                quantity_rows(&mut s, &p.code, &p.steady);
                if let Some(e) = &p.error {
                    let _ = writeln!(s, "  vs {}: {e}", p.code);
                }
            }
            for n in &sc.notes {
                let _ = writeln!(s, "  note: {n}");
            }
            let _ = writeln!(
                s,
                "  scene {}{}: {} ({:.1} s){}",
                sc.scene,
                sc.path
                    .map(|p| format!(" on {}", p.describe()))
                    .unwrap_or_default(),
                if sc.pass { "PASS" } else { "FAIL" },
                sc.wall_s,
                if sc.failures.is_empty() {
                    String::new()
                } else {
                    format!("\n    - {}", sc.failures.join("\n    - "))
                }
            );
        }
        let mut times: Vec<(KernelPath, f64)> = Vec::new();
        for sc in &self.scenes {
            if let Some(p) = sc.path {
                match times.iter_mut().find(|(q, _)| *q == p) {
                    Some((_, t)) => *t += sc.wall_s,
                    None => times.push((p, sc.wall_s)),
                }
            }
        }
        if times.len() > 1 {
            let _ = writeln!(
                s,
                "\ncode paths: {}",
                times
                    .iter()
                    .map(|(p, t)| format!("{} {t:.1} s", p.describe()))
                    .collect::<Vec<_>>()
                    .join("; ")
            );
        }
        let _ = writeln!(
            s,
            "\nGATE: {} ({} scene run(s), {:.1} s)",
            if self.pass { "PASS" } else { "FAIL" },
            self.scenes.len(),
            self.wall_s
        );
        s
    }
}
