//! JUnit XML for CI dashboards: one `<testcase>` per verdict, grouped in a `<testsuite>` per
//! report section (validate) or gate scene. The mapping follows what JUnit consumers (Jenkins,
//! GitLab, GitHub test reporters, `junitparser`) show: PASS is a passed test, FAIL and
//! INCONCLUSIVE are `<failure>` (an inconclusive check does not pass the suite; its message says
//! why), ERROR is `<error>`, SKIPPED is `<skipped>`; the message is the verdict's reason.

use crate::page::{Report, Status, VerdictRow};
use std::fmt::Write as _;

/// Outcome of one test case.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Passed,
    /// `type` attribute (FAIL, INCONCLUSIVE, ...) and message.
    Failure(String, String),
    Error(String),
    Skipped(String),
}

/// One `<testcase>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub classname: String,
    pub name: String,
    pub time_s: f64,
    pub outcome: Outcome,
    /// Text in `<system-out>`: the full detail.
    pub out: String,
}

/// One `<testsuite>`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TestSuite {
    pub name: String,
    pub cases: Vec<Case>,
}

/// Escape text for an XML attribute or element, dropping characters XML 1.0 cannot carry.
pub fn xml_esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\t' | '\n' | '\r' => o.push(c),
            c if (c as u32) < 0x20 => {}
            c => o.push(c),
        }
    }
    o
}

/// Render `<testsuites name=..>` with `suites`; `timestamp` is ISO 8601 / RFC 3339.
pub fn render(name: &str, timestamp: &str, time_s: f64, suites: &[TestSuite]) -> String {
    let count = |f: &dyn Fn(&Outcome) -> bool| -> usize {
        suites
            .iter()
            .flat_map(|s| &s.cases)
            .filter(|c| f(&c.outcome))
            .count()
    };
    let tests: usize = suites.iter().map(|s| s.cases.len()).sum();
    let failures = count(&|o| matches!(o, Outcome::Failure(..)));
    let errors = count(&|o| matches!(o, Outcome::Error(_)));
    let skipped = count(&|o| matches!(o, Outcome::Skipped(_)));
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"{}\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"{skipped}\" time=\"{time_s:.3}\" timestamp=\"{}\">",
        xml_esc(name),
        xml_esc(timestamp)
    );
    for s in suites {
        let n = |f: &dyn Fn(&Outcome) -> bool| s.cases.iter().filter(|c| f(&c.outcome)).count();
        let t: f64 = s.cases.iter().map(|c| c.time_s).sum();
        let _ = writeln!(
            x,
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\" time=\"{t:.3}\" timestamp=\"{}\">",
            xml_esc(&s.name),
            s.cases.len(),
            n(&|o| matches!(o, Outcome::Failure(..))),
            n(&|o| matches!(o, Outcome::Error(_))),
            n(&|o| matches!(o, Outcome::Skipped(_))),
            xml_esc(timestamp)
        );
        for c in &s.cases {
            let _ = write!(
                x,
                "    <testcase classname=\"{}\" name=\"{}\" time=\"{:.3}\">",
                xml_esc(&c.classname),
                xml_esc(&c.name),
                c.time_s
            );
            match &c.outcome {
                Outcome::Passed => {}
                Outcome::Failure(kind, m) => {
                    let _ = write!(
                        x,
                        "<failure type=\"{}\" message=\"{}\">{}</failure>",
                        xml_esc(kind),
                        xml_esc(m),
                        xml_esc(m)
                    );
                }
                Outcome::Error(m) => {
                    let _ = write!(
                        x,
                        "<error type=\"ERROR\" message=\"{}\">{}</error>",
                        xml_esc(m),
                        xml_esc(m)
                    );
                }
                Outcome::Skipped(m) => {
                    let _ = write!(x, "<skipped message=\"{}\"/>", xml_esc(m));
                }
            }
            if !c.out.is_empty() {
                let _ = write!(x, "<system-out>{}</system-out>", xml_esc(&c.out));
            }
            x.push_str("</testcase>\n");
        }
        x.push_str("  </testsuite>\n");
    }
    x.push_str("</testsuites>\n");
    x
}

/// The test case of one verdict row: name "check: quantity", class "granshear.SUITE.SUBJECT";
/// the message is the status word, the measured value with its interval and tolerance, and
/// the detail.
pub fn verdict_case(suite: &str, v: &VerdictRow) -> Case {
    let measured = if v.value.is_finite() {
        let ci =
            v.ci.map(|(a, b)| format!(" in [{}, {}]", crate::page::num(a), crate::page::num(b)))
                .unwrap_or_default();
        format!("measured {}{ci}", crate::page::num(v.value))
    } else {
        String::new()
    };
    let expected = if v.expected.is_empty() {
        String::new()
    } else {
        format!("expected {}", v.expected)
    };
    let reason = [
        v.status.word().to_string(),
        measured,
        expected,
        v.detail.clone(),
    ]
    .into_iter()
    .filter(|s| !s.is_empty())
    .collect::<Vec<_>>()
    .join("; ");
    let outcome = match v.status {
        Status::Pass => Outcome::Passed,
        Status::Fail | Status::Inconclusive => {
            Outcome::Failure(v.status.word().into(), reason.clone())
        }
        Status::Error => Outcome::Error(reason.clone()),
        Status::Skipped => Outcome::Skipped(reason.clone()),
    };
    Case {
        classname: format!("granshear.{suite}.{}", v.subject),
        name: format!("{}: {}", v.check, v.quantity),
        time_s: 0.0,
        outcome,
        out: reason,
    }
}

impl Report {
    /// The report as JUnit XML: a test suite per section, a test case per verdict.
    pub fn to_junit(&self) -> String {
        let suites: Vec<TestSuite> = self
            .sections
            .iter()
            .filter(|s| !s.verdicts.is_empty())
            .map(|s| TestSuite {
                name: format!("{}: {}", self.suite, s.title),
                cases: s
                    .verdicts
                    .iter()
                    .map(|v| verdict_case(&self.suite, v))
                    .collect(),
            })
            .collect();
        render(
            &format!("granshear validate {}", self.suite),
            &crate::page::rfc3339(&self.generated).unwrap_or_default(),
            self.wall_time_s,
            &suites,
        )
    }
}
