//! The gate's result as JUnit XML (`granshear gate --junit FILE`): a test suite per gate
//! scene; a test case per seed run that failed (error), per steady quantity against the
//! baseline and each stored peer, per prepared-state quantity and one for the prepared state's
//! exact checks, for the onset and the short-horizon trajectory, and one
//! "gate verdict" case that fails exactly when the gate fails the scene, with its reasons.
//! A comparison that does not show agreement is a failure when the gate requires it (FAIL or
//! INCONCLUSIVE in its type), and passes with the verdict in its output when it is
//! informational.

use super::check::{GateReport, QuantityResult, SceneReport};
use granshear_compare::stats::Verdict;
use granshear_report::junit::{render, Case, Outcome, TestSuite};

fn verdict_outcome(v: Verdict, required: bool, message: String) -> Outcome {
    match v {
        Verdict::Agree => Outcome::Passed,
        Verdict::NotMeasured => Outcome::Skipped(message),
        _ if !required => Outcome::Passed,
        Verdict::Differ => Outcome::Failure("FAIL".into(), message),
        Verdict::Inconclusive => Outcome::Failure("INCONCLUSIVE".into(), message),
    }
}

fn quantity_cases(class: &str, against: &str, q: &[QuantityResult], required: bool) -> Vec<Case> {
    q.iter()
        .map(|r| {
            let e = &r.equivalence;
            let message = format!(
                "{}: {} vs {against}: diff {:+.3e}, 90% CI [{:+.3e}, {:+.3e}], margin {:.3e} ({}){}",
                r.quantity,
                r.verdict.name(),
                e.diff,
                e.ci_lo,
                e.ci_hi,
                e.margin,
                r.margin_from,
                if r.required && required {
                    ""
                } else {
                    " (informational: not required)"
                }
            );
            Case {
                classname: class.into(),
                name: format!("steady {} vs {against}", r.quantity),
                time_s: 0.0,
                outcome: verdict_outcome(r.verdict, r.required && required, message.clone()),
                out: message,
            }
        })
        .collect()
}

fn scene_suite(gate: &str, sc: &SceneReport, peers_required: bool) -> TestSuite {
    let class = format!("granshear.gate.{gate}.{}", sc.scene);
    let case = |name: String, outcome: Outcome, out: String| Case {
        classname: class.clone(),
        name,
        time_s: 0.0,
        outcome,
        out,
    };
    let mut cases = Vec::new();
    for f in &sc.run_failures {
        cases.push(case(
            "seed run".into(),
            Outcome::Error(f.clone()),
            f.clone(),
        ));
    }
    cases.extend(quantity_cases(&class, "baseline", &sc.steady, true));
    if let Some(pr) = &sc.paired {
        for mut c in quantity_cases(&class, "baseline", &pr.quantities, true) {
            c.name = c.name.replacen("steady ", "paired transient ", 1);
            cases.push(c);
        }
        if let Some(e) = &pr.error {
            cases.push(case(
                "paired transient".into(),
                Outcome::Error(e.clone()),
                e.clone(),
            ));
        }
    }
    if let Some(pr) = &sc.prepared {
        for mut c in quantity_cases(&class, "baseline", &pr.quantities, true) {
            c.name = c.name.replacen("steady ", "prepared ", 1);
            cases.push(c);
        }
        let m = format!(
            "{} of {} exact checks hold{}",
            pr.exact_checks - pr.exact_failures.len(),
            pr.exact_checks,
            pr.exact_failures
                .iter()
                .map(|f| format!("; {f}"))
                .collect::<String>()
        );
        cases.push(case(
            "prepared state, exact checks".into(),
            if pr.exact_failures.is_empty() {
                Outcome::Passed
            } else {
                Outcome::Failure("FAIL".into(), m.clone())
            },
            m,
        ));
    }
    if let Some(c) = &sc.comparator {
        let o = &c.onset;
        let m = format!(
            "onset (Z crosses {}): current {:?}, baseline {:?}: {}{}",
            o.zc,
            o.a.state,
            o.b.state,
            o.verdict.name(),
            if o.note.is_empty() {
                String::new()
            } else {
                format!("; {}", o.note)
            }
        );
        cases.push(case(
            "onset vs baseline".into(),
            verdict_outcome(o.verdict, o.required, m.clone()),
            m,
        ));
    }
    if let Some(e) = &sc.comparator_error {
        cases.push(case(
            "comparator".into(),
            Outcome::Error(e.clone()),
            e.clone(),
        ));
    }
    if let Some(t) = &sc.trajectory {
        let worst = t
            .quantities
            .iter()
            .map(|q| format!("{} {:.2e} at step {}", q.quantity, q.max_rel_dev, q.at_step))
            .collect::<Vec<_>>()
            .join(", ");
        let m = format!(
            "{} steps from the seed-{} specimen, tolerance {:.0e}: {worst}{}",
            t.steps, t.seed, t.rel_tol, t.note
        );
        cases.push(case(
            "short-horizon trajectory".into(),
            if t.pass {
                Outcome::Passed
            } else {
                Outcome::Failure("FAIL".into(), m.clone())
            },
            m,
        ));
    }
    for p in &sc.peers {
        cases.extend(quantity_cases(&class, &p.code, &p.steady, peers_required));
        if let Some(e) = &p.error {
            let m = format!("vs {}: {e}", p.code);
            cases.push(case(
                format!("vs {}", p.code),
                if peers_required {
                    Outcome::Error(m.clone())
                } else {
                    Outcome::Passed
                },
                m,
            ));
        }
    }
    let reasons = sc.failures.join("; ");
    cases.push(case(
        "gate verdict".into(),
        if sc.pass {
            Outcome::Passed
        } else {
            Outcome::Failure("FAIL".into(), reasons.clone())
        },
        if sc.notes.is_empty() {
            reasons
        } else {
            format!("{reasons}; notes: {}", sc.notes.join("; "))
        },
    ));
    if let Some(c) = cases.last_mut() {
        c.time_s = sc.wall_s;
    }
    TestSuite {
        name: format!("gate {gate}: {}", sc.scene),
        cases,
    }
}

impl GateReport {
    /// The report as JUnit XML; `timestamp` RFC 3339; `peers_required` per scene name.
    pub fn to_junit(&self, timestamp: &str, peers_required: &dyn Fn(&str) -> bool) -> String {
        let suites: Vec<TestSuite> = self
            .scenes
            .iter()
            .map(|s| scene_suite(&self.gate, s, peers_required(&s.scene)))
            .collect();
        render(
            &format!("granshear gate {}", self.gate),
            timestamp,
            self.wall_s,
            &suites,
        )
    }
}
