//! The comparator's text table ([`Comparison::render_text`]).

use super::*;

impl Comparison {
    /// A text table for people.
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let side = |runs: &[RunInfo]| {
            let codes: Vec<String> = runs
                .iter()
                .map(|r| r.code.clone().unwrap_or_else(|| "?".into()))
                .collect();
            format!("{} run(s): {}", runs.len(), codes.join(","))
        };
        let _ = writeln!(
            s,
            "granshear compare: {} [{}] vs {} [{}]",
            self.label_a,
            side(&self.runs_a),
            self.label_b,
            side(&self.runs_b)
        );
        let _ = writeln!(
            s,
            "common strain [{:.4}, {:.4}], {} windows of {}; steady state from strain {} ({}{}); TOST alpha {} ({}% CI)",
            self.strain_lo,
            self.strain_hi,
            self.n_windows,
            self.window,
            {
                let all: Vec<f64> = self.runs_a.iter().chain(&self.runs_b).map(|r| r.steady_from).collect();
                let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
                if (self.steady_start - lo).abs() > 1e-9 {
                    format!("{lo:.4} .. {:.4}", self.steady_start)
                } else {
                    format!("{:.4}", self.steady_start)
                }
            },
            self.steady_mode,
            if self.steady_detected { "" } else { ", NOT detected in every run" },
            self.alpha,
            ((1.0 - 2.0 * self.alpha) * 100.0).round()
        );
        let _ = writeln!(
            s,
            "{:<12} {:>12} {:>10} {:>12} {:>10} {:>8} {:>7} {:>25} {:>10}  verdict",
            "steady", "mean A", "se A", "mean B", "se B", "rel diff", "d", "CI of A-B", "margin"
        );
        for r in &self.steady {
            match (&r.a, &r.b, &r.equivalence) {
                (Some(a), Some(b), Some(e)) => {
                    let _ = writeln!(
                        s,
                        "{:<12} {:>12.5e} {:>10.2e} {:>12.5e} {:>10.2e} {:>+8.3} {:>+7.2} {:>25} {:>10.3e}  {}{}",
                        r.quantity,
                        a.mean,
                        a.se,
                        b.mean,
                        b.se,
                        r.rel_diff,
                        r.effect_size,
                        format!("[{:+.3e}, {:+.3e}]", e.ci_lo, e.ci_hi),
                        e.margin,
                        r.verdict.name(),
                        if r.required { "" } else { " (info)" }
                    );
                }
                _ => {
                    let _ = writeln!(s, "{:<12} {:>101}  {}", r.quantity, "", r.verdict.name());
                }
            }
            for n in &r.notes {
                let _ = writeln!(s, "    note: {n}");
            }
        }
        let o = &self.onset;
        let fmt_side = |x: &OnsetSide| match (x.state, x.strain, x.se) {
            (OnsetState::Crosses, Some(v), Some(u)) => format!("{v:.4} +- {u:.4}"),
            (OnsetState::Never, _, _) => "never".into(),
            (OnsetState::FromStart, _, _) => "from the start".into(),
            (OnsetState::Mixed, _, _) => "mixed over runs".into(),
            (OnsetState::Crosses, _, _) => "crosses (no estimate)".into(),
        };
        let _ = writeln!(
            s,
            "onset (Z first crosses Zc = {}): A {}, B {}{}  {}{}",
            o.zc,
            fmt_side(&o.a),
            fmt_side(&o.b),
            o.equivalence
                .map(|e| format!(
                    "; A-B in [{:+.4}, {:+.4}], margin {}",
                    e.ci_lo, e.ci_hi, e.margin
                ))
                .unwrap_or_default(),
            o.verdict.name(),
            if o.required { "" } else { " (info)" }
        );
        if !o.note.is_empty() {
            let _ = writeln!(s, "    note: {}", o.note);
        }
        for ev in &self.events {
            let _ = writeln!(
                s,
                "event {} (window sigma_p/p first below {}): A {}, B {}{}  {} (info)",
                ev.name,
                ev.level,
                fmt_side(&ev.a),
                fmt_side(&ev.b),
                ev.equivalence
                    .map(|e| format!(
                        "; A-B in [{:+.4}, {:+.4}], margin {}",
                        e.ci_lo, e.ci_hi, e.margin
                    ))
                    .unwrap_or_default(),
                ev.verdict.name()
            );
            if !ev.note.is_empty() {
                let _ = writeln!(s, "    note: {}", ev.note);
            }
        }
        for t in &self.transient {
            let _ = writeln!(
                s,
                "transient {:<7} {}/{} windows within bands ({:.1}%), worst {:.2}x at strain {:.3}{}  {}{}",
                t.quantity,
                t.within,
                t.windows,
                100.0 * t.share_within,
                t.worst_ratio,
                t.worst_strain,
                if t.outside.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; outside: {}",
                        t.outside
                            .iter()
                            .take(5)
                            .map(|(a, b)| format!("[{a:.3},{b:.3})"))
                            .collect::<Vec<_>>()
                            .join(" ")
                    )
                },
                t.verdict.name(),
                if t.required { "" } else { " (info)" }
            );
        }
        for n in &self.notes {
            let _ = writeln!(s, "note: {n}");
        }
        let _ = writeln!(
            s,
            "VERDICT: {}{}",
            self.verdict.name().to_uppercase(),
            if self.agree() {
                String::new()
            } else {
                format!(" ({})", self.failures().join(", "))
            }
        );
        s
    }
}
