//! `junit.xml` and `report.json` as their consumers read them: the JUnit file parsed by the
//! Python package `junitparser` (a JUnit consumer used by CI tools; `pip install junitparser`,
//! as .ci/run does), one case per verdict with FAIL and INCONCLUSIVE as failures, ERROR as an
//! error, SKIPPED as skipped; report.json with its schema version, status, counts, exit code,
//! RFC 3339 time, numeric margins and every code's versions, and still read back as a Report.

use granshear_report::{write_report, ProvenanceRow, Report, Section, Status, VerdictRow};

fn row(status: Status, q: &str, detail: &str) -> VerdictRow {
    VerdictRow {
        check: "granshear vs lammps".into(),
        subject: "le_small".into(),
        quantity: q.into(),
        value: 0.012,
        ci: Some((-0.01, 0.034)),
        expected: "|a - b| < 0.05 (90%)".into(),
        status,
        detail: detail.into(),
        margin: Some(0.05),
        margin_rel: Some(0.01),
        value_rel: Some(0.0024),
    }
}

fn prov(code: &str, version: &str, commit: &str) -> ProvenanceRow {
    ProvenanceRow {
        scene: "le_small".into(),
        code: code.into(),
        code_version: version.into(),
        git_commit: commit.into(),
        scene_hash: "h".into(),
        particles: 500,
        steps: 100,
        wall_time_s: 1.0,
        steps_per_s: 100.0,
        complete: true,
        source: "live".into(),
        imported: None,
    }
}

fn report() -> Report {
    Report {
        suite: "unit".into(),
        title: "granshear validate: unit".into(),
        generated: "2026-12-20 16:02:11 UTC".into(),
        wall_time_s: 12.5,
        summary: vec![],
        sections: vec![
            Section {
                title: "Scene le_small".into(),
                verdicts: vec![
                    row(Status::Pass, "Z", "agree"),
                    row(Status::Fail, "p", "differ: <a & b>"),
                    row(Status::Inconclusive, "T", "interval straddles the margin"),
                ],
                ..Default::default()
            },
            Section {
                title: "Scene gas".into(),
                verdicts: vec![
                    row(Status::Error, "Z", "lammps run failed: exit 1"),
                    row(Status::Skipped, "p", "lammps: not run (--no-peers)"),
                ],
                ..Default::default()
            },
        ],
        provenance: vec![
            prov("granshear", "0.1.0", "abc123"),
            prov("lammps", "LAMMPS (29 Aug 2024)", "-"),
            prov("granshear", "0.1.0", "abc123"),
        ],
        skips_fail: false,
        no_checks_pass: false,
    }
}

const PARSE: &str = r#"
import sys
from junitparser import JUnitXml, Failure, Error, Skipped
xml = JUnitXml.fromfile(sys.argv[1])
for suite in xml:
    print(f"suite|{suite.name}|{suite.tests}|{suite.failures}|{suite.errors}|{suite.skipped}")
    for case in suite:
        kind = "passed"
        msg = ""
        for r in case.result:
            if isinstance(r, Failure):
                kind = "failure:" + (r.type or "")
            elif isinstance(r, Error):
                kind = "error"
            elif isinstance(r, Skipped):
                kind = "skipped"
            msg = r.message or ""
        print(f"case|{case.classname}|{case.name}|{kind}|{msg}")
"#;

#[test]
fn junit_is_read_by_junitparser_with_one_case_per_verdict() {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import junitparser"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    let dir = tempfile::tempdir().unwrap();
    write_report(dir.path(), &report()).unwrap();
    let xml = std::fs::read_to_string(dir.path().join("junit.xml")).unwrap();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"granshear validate unit\" tests=\"5\" failures=\"2\" errors=\"1\" skipped=\"1\" time=\"12.500\" timestamp=\"2026-12-20T16:02:11Z\">"), "{xml}");
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have junitparser (pip install junitparser)"
        );
        eprintln!("skipped the junitparser half: python3 cannot import junitparser");
        return;
    }
    let script = dir.path().join("parse.py");
    std::fs::write(&script, PARSE).unwrap();
    let o = std::process::Command::new("python3")
        .arg(&script)
        .arg(dir.path().join("junit.xml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    eprintln!("{out}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "suite|unit: Scene le_small|3|2|0|0", "{out}");
    assert_eq!(
        lines[1],
        "case|granshear.unit.le_small|granshear vs lammps: Z|passed|"
    );
    assert!(
        lines[2].starts_with("case|granshear.unit.le_small|granshear vs lammps: p|failure:FAIL|FAIL; measured 0.01200 in [-0.01000, 0.03400]; expected |a - b| < 0.05 (90%); differ: <a & b>"),
        "{}",
        lines[2]
    );
    assert!(
        lines[3].contains("|failure:INCONCLUSIVE|INCONCLUSIVE;")
            && lines[3].ends_with("interval straddles the margin"),
        "{}",
        lines[3]
    );
    assert_eq!(lines[4], "suite|unit: Scene gas|2|0|1|1");
    assert!(
        lines[5].contains("|error|ERROR;") && lines[5].ends_with("lammps run failed: exit 1"),
        "{}",
        lines[5]
    );
    assert!(
        lines[6].contains("|skipped|SKIPPED;") && lines[6].ends_with("not run (--no-peers)"),
        "{}",
        lines[6]
    );
    assert_eq!(lines.len(), 7);
}

#[test]
fn report_json_has_status_counts_exit_code_time_margins_and_versions() {
    let dir = tempfile::tempdir().unwrap();
    let r = report();
    write_report(dir.path(), &r).unwrap();
    let text = std::fs::read_to_string(dir.path().join("report.json")).unwrap();
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(j["schema_version"], 2);
    assert_eq!(j["status"], "error");
    assert_eq!(j["exit_code"], 2);
    assert_eq!(j["generated_at"], "2026-12-20T16:02:11Z");
    assert_eq!(
        j["counts"],
        serde_json::json!({"pass": 1, "fail": 1, "inconclusive": 1, "error": 1, "skipped": 1})
    );
    let v = &j["sections"][0]["verdicts"][1];
    assert_eq!(v["margin"], 0.05);
    assert_eq!(v["margin_rel"], 0.01);
    assert_eq!(v["value"], 0.012);
    assert_eq!(
        j["versions"],
        serde_json::json!({
            "granshear": [{"version": "0.1.0", "commit": "abc123"}],
            "lammps": [{"version": "LAMMPS (29 Aug 2024)", "commit": "-"}]
        })
    );
    // --rerender reads it back as the same report
    let back: Report = serde_json::from_str(&text).unwrap();
    assert_eq!(back, r);
    // a pass exits 0, an inconclusive 1
    let mut p = report();
    p.sections.truncate(1);
    p.sections[0].verdicts.retain(|v| v.status == Status::Pass);
    assert_eq!((p.exit_code(), p.overall()), (0, Status::Pass));
    p.sections[0]
        .verdicts
        .push(row(Status::Inconclusive, "T", ""));
    assert_eq!(p.exit_code(), 1);
}
