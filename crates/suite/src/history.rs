//! **History of the reports**: every `validate` writes a new directory
//! `<out>/<suite>-<YYYY-MM-DD>T<HHMMSS>Z/` (never overwriting one), points `<out>/<suite>-latest`
//! at it, adds to its report what changed since the suite's previous report, and rewrites
//! `<out>/index.html`: every report found under `<out>` with its status, and per suite a trend
//! figure of each check's measured value with its interval and tolerance band against the run
//! (date and commit in the table above the figures).

use granshear_report::plot::{Curve, Style, XyPlot};
use granshear_report::{Report, Section, Status, Table, VerdictRow};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A report found under the reports directory.
#[derive(Debug, Clone)]
pub struct Night {
    /// Directory name under the reports directory.
    pub dir: String,
    pub report: Report,
}

impl Night {
    /// The granshear commit of the report's runs (first 12 characters), "-" when unknown.
    pub fn commit(&self) -> String {
        let c = self
            .report
            .provenance
            .iter()
            .find(|p| p.code == "granshear")
            .map(|p| p.git_commit.as_str())
            .unwrap_or("-");
        c.chars().take(12).collect()
    }
}

/// Name of a new report directory: `<suite>-<YYYY-MM-DD>T<HHMMSS>Z` from the report's
/// `generated` ("YYYY-MM-DD HH:MM:SS UTC"), a suffix -2, -3, ... when that exists in `out`.
pub fn new_dir(out: &Path, suite: &str, generated: &str) -> PathBuf {
    let stamp = granshear_report::page::rfc3339(generated)
        .map(|t| t.replace(':', ""))
        .unwrap_or_else(|| generated.replace([' ', ':'], ""));
    let base = format!("{suite}-{stamp}");
    let mut dir = out.join(&base);
    let mut k = 2;
    while dir.exists() || out.join(format!(".tmp-{}", dir_name(&dir))).exists() {
        dir = out.join(format!("{base}-{k}"));
        k += 1;
    }
    dir
}

fn dir_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Point `<out>/<suite>-latest` at `dir` (a relative symbolic link, replaced atomically).
pub fn set_latest(out: &Path, suite: &str, dir: &Path) -> std::io::Result<PathBuf> {
    let link = out.join(format!("{suite}-latest"));
    let tmp = out.join(format!(".{suite}-latest.{}.tmp", std::process::id()));
    let _ = std::fs::remove_file(&tmp);
    #[cfg(unix)]
    std::os::unix::fs::symlink(dir_name(dir), &tmp)?;
    #[cfg(not(unix))]
    std::fs::write(&tmp, dir_name(dir))?;
    std::fs::rename(&tmp, &link)?;
    Ok(link)
}

/// Every report under `out` (directories holding a readable `report.json`; links and
/// temporary directories skipped), oldest first.
pub fn load_all(out: &Path) -> Vec<Night> {
    let Ok(rd) = std::fs::read_dir(out) else {
        return Vec::new();
    };
    let mut nights: Vec<Night> = rd
        .flatten()
        .filter(|e| e.file_type().map(|t| t.is_dir()).unwrap_or(false))
        .filter_map(|e| {
            let dir = e.file_name().to_string_lossy().into_owned();
            if dir.starts_with('.') {
                return None;
            }
            let text = std::fs::read_to_string(e.path().join("report.json")).ok()?;
            let report: Report = serde_json::from_str(&text).ok()?;
            Some(Night { dir, report })
        })
        .collect();
    nights.sort_by(|a, b| (&a.report.generated, &a.dir).cmp(&(&b.report.generated, &b.dir)));
    nights
}

/// The latest report of `suite` under `out`, if any.
pub fn previous(out: &Path, suite: &str) -> Option<Night> {
    load_all(out).into_iter().rfind(|n| n.report.suite == suite)
}

fn key(v: &VerdictRow) -> (String, String, String) {
    (v.check.clone(), v.subject.clone(), v.quantity.clone())
}

fn value_text(v: &VerdictRow) -> String {
    let ci =
        v.ci.map(|(a, b)| {
            format!(
                " [{}, {}]",
                granshear_report::page::num(a),
                granshear_report::page::num(b)
            )
        })
        .unwrap_or_default();
    format!(
        "{} {}{ci}",
        v.status.word(),
        granshear_report::page::num(v.value)
    )
}

/// The section "Changed since the last run": a row per check whose status or measured value
/// differs from the previous report's (and per check that appeared or went away), with the
/// change of the value in units of the interval's half-width.
pub fn changes(prev: &Night, cur: &Report) -> Section {
    let before: BTreeMap<_, _> = prev.report.verdicts().map(|v| (key(v), v)).collect();
    let now: BTreeMap<_, _> = cur.verdicts().map(|v| (key(v), v)).collect();
    let mut rows = Vec::new();
    let (mut status_changed, mut value_changed, mut same) = (0, 0, 0);
    for (k, v) in &now {
        let row = |was: String, what: String| {
            vec![
                k.0.clone(),
                k.1.clone(),
                k.2.clone(),
                was,
                value_text(v),
                what,
            ]
        };
        match before.get(k) {
            None => rows.push(row("-".into(), "new check".into())),
            Some(b) => {
                let same_value = b.value.to_bits() == v.value.to_bits() && b.ci == v.ci;
                if b.status == v.status && same_value {
                    same += 1;
                    continue;
                }
                let mut what = Vec::new();
                if b.status != v.status {
                    status_changed += 1;
                    what.push(format!("{} -> {}", b.status.word(), v.status.word()));
                } else {
                    value_changed += 1;
                }
                if v.value.is_finite() && b.value.is_finite() {
                    let d = v.value - b.value;
                    let signed = |x: f64| {
                        let t = granshear_report::page::num(x);
                        if x >= 0.0 {
                            format!("+{t}")
                        } else {
                            t
                        }
                    };
                    let half = v.ci.map(|(a, c)| 0.5 * (c - a)).unwrap_or(f64::NAN);
                    what.push(if half > 0.0 {
                        format!(
                            "value {} ({:+.2} interval half-widths)",
                            signed(d),
                            d / half
                        )
                    } else {
                        format!("value {}", signed(d))
                    });
                }
                rows.push(row(value_text(b), what.join("; ")));
            }
        }
    }
    for (k, b) in &before {
        if !now.contains_key(k) {
            rows.push(vec![
                k.0.clone(),
                k.1.clone(),
                k.2.clone(),
                value_text(b),
                "-".into(),
                "check gone".into(),
            ]);
        }
    }
    let mut sec = Section {
        title: "Changed since the last run".into(),
        ..Default::default()
    };
    sec.text.push(format!(
        "Against {} (generated {}, overall {}): {status_changed} check(s) changed status, {value_changed} changed value only, {same} unchanged.",
        prev.dir,
        prev.report.generated,
        prev.report.overall().word()
    ));
    if !rows.is_empty() {
        sec.tables.push(Table {
            caption: "Checks that changed (before and now: status, measured value, interval)"
                .into(),
            header: ["check", "scene", "quantity", "before", "now", "change"]
                .map(String::from)
                .to_vec(),
            rows,
        });
    }
    sec
}

fn status_class(s: Status) -> &'static str {
    match s {
        Status::Pass => "pass",
        Status::Fail => "fail",
        Status::Inconclusive => "inconclusive",
        Status::Error => "error",
        Status::Skipped => "skip",
    }
}

/// File-name-safe form of a check's key.
fn slug(s: &str) -> String {
    let mut o = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
            o.push(c);
        } else if !o.ends_with('_') {
            o.push('_');
        }
    }
    o.trim_matches('_').to_string()
}

/// The trend figure of one check over a suite's reports: its measured value with the interval
/// against the run number, and the tolerance band when the check has one.
fn trend_plot(key: &(String, String, String), nights: &[Night]) -> Option<XyPlot> {
    let mut pts = Vec::new();
    let mut errs = Vec::new();
    let mut band: Option<(f64, f64)> = None;
    for (i, n) in nights.iter().enumerate() {
        let Some(v) = n.report.verdicts().find(|v| &self::key(v) == key) else {
            continue;
        };
        if !v.value.is_finite() {
            continue;
        }
        pts.push(((i + 1) as f64, v.value));
        errs.push(v.ci.unwrap_or((v.value, v.value)));
        if let Some(m) = v.margin {
            // comparisons: a band about 0; values against a reference: about the reference
            let centre = if v.check.contains(" vs ") {
                Some(0.0)
            } else {
                v.value_rel
                    .map(|r| v.value / (1.0 + r))
                    .filter(|c| c.is_finite())
            };
            if let Some(c) = centre {
                band = Some((c - m, c + m));
            }
        }
    }
    if pts.is_empty() {
        return None;
    }
    let mut p = XyPlot::new(
        format!("{}: {} {}", key.1, key.0, key.2),
        "run (numbered in the table above)",
        format!("{} (dimensionless)", key.2),
    )
    .curve(Curve::new("measured, with interval", pts, Style::LinePoints, 0).with_errors(errs));
    p.x_range = Some((0.5, nights.len() as f64 + 0.5));
    p.x_integer = true;
    p.width = 600;
    p.height = 380;
    if let Some((lo, hi)) = band {
        p = p.hline(lo, "tolerance").hline(hi, "tolerance");
    }
    Some(p)
}

/// Rewrite `<out>/index.html` and the trend figures in `<out>/trends/` from every report
/// under `out`. Returns the index path.
pub fn write_index(out: &Path) -> anyhow::Result<PathBuf> {
    let nights = load_all(out);
    let mut by_suite: BTreeMap<String, Vec<Night>> = BTreeMap::new();
    for n in nights {
        by_suite.entry(n.report.suite.clone()).or_default().push(n);
    }
    let trends = out.join("trends");
    std::fs::create_dir_all(&trends)?;
    let mut h = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>granshear reports</title><style>\n\
body{font-family:system-ui,-apple-system,\"DejaVu Sans\",sans-serif;max-width:1180px;margin:0 auto;padding:16px 24px;color:#1b1b1b}\n\
h2{margin-top:1.6em;border-bottom:1px solid #ddd;padding-bottom:.2em}\n\
table{border-collapse:collapse;margin:8px 0 16px;font-size:.95em;width:100%}\n\
th,td{border:1px solid #d6d6d6;padding:4px 8px;text-align:left} th{background:#f3f3f3}\n\
td.n{text-align:right;font-variant-numeric:tabular-nums} td.st{font-weight:700;text-align:center}\n\
tr.pass td.st{background:#d4f1dc;color:#0d5223} tr.fail td.st{background:#f9d2d0;color:#7a1210}\n\
tr.error td.st{background:#ffe2b8;color:#6b3600} tr.inconclusive td.st{background:#fff4c2;color:#5c4a00}\n\
.figs{display:flex;flex-wrap:wrap;gap:14px} figure{margin:0;flex:1 1 520px;max-width:580px}\n\
figure img{width:100%;border:1px solid #e3e3e3} figcaption{font-size:.85em;color:#444} .muted{color:#666;font-size:.9em}\n\
</style></head><body>\n<h1>granshear reports</h1>\n",
    );
    let _ = writeln!(
        h,
        "<p class=\"muted\">Every report under this directory, newest first per suite; each run's page is linked. The trend figures show each check's measured value with its interval (error bars) and its tolerance band (dashed) against the run number of the table.</p>"
    );
    for (suite, nights) in &by_suite {
        let _ = writeln!(
            h,
            "<h2>Suite {}</h2>\n<table><tr><th>run</th><th>generated (UTC)</th><th>status</th><th>pass</th><th>fail</th><th>inconclusive</th><th>error</th><th>skipped</th><th>changed since the run before</th><th>granshear commit</th><th>wall time (s)</th><th>report</th></tr>",
            esc(suite)
        );
        for (i, n) in nights.iter().enumerate().rev() {
            let t = n.report.tally();
            let st = n.report.overall();
            let changed = if i == 0 {
                "-".to_string()
            } else {
                let prev: BTreeMap<_, _> = nights[i - 1]
                    .report
                    .verdicts()
                    .map(|v| (key(v), v.status))
                    .collect();
                let k = n
                    .report
                    .verdicts()
                    .filter(|v| prev.get(&key(v)) != Some(&v.status))
                    .count();
                format!("{k} status change(s)")
            };
            let _ = writeln!(
                h,
                "<tr class=\"{}\"><td class=\"n\">{}</td><td>{}</td><td class=\"st\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td><td><code>{}</code></td><td class=\"n\">{:.1}</td><td><a href=\"{}/index.html\">{}</a></td></tr>",
                status_class(st),
                i + 1,
                esc(&n.report.generated),
                st.word(),
                t.pass,
                t.fail,
                t.inconclusive,
                t.error,
                t.skipped,
                changed,
                esc(&n.commit()),
                n.report.wall_time_s,
                esc(&n.dir),
                esc(&n.dir)
            );
        }
        h.push_str("</table>\n");
        let mut keys: Vec<(String, String, String)> = Vec::new();
        for n in nights {
            for v in n.report.verdicts() {
                if v.value.is_finite() && !keys.contains(&key(v)) {
                    keys.push(key(v));
                }
            }
        }
        if keys.is_empty() {
            continue;
        }
        h.push_str("<div class=\"figs\">\n");
        for k in &keys {
            let Some(plot) = trend_plot(k, nights) else {
                continue;
            };
            let file = format!(
                "{}-{}.svg",
                slug(suite),
                slug(&format!("{}-{}-{}", k.1, k.0, k.2))
            );
            plot.write_svg(&trends.join(&file))?;
            let _ = writeln!(
                h,
                "<figure><a href=\"trends/{0}\"><img src=\"trends/{0}\" alt=\"{1}\"></a><figcaption>{1}</figcaption></figure>",
                esc(&file),
                esc(&format!("{}: {} {}", k.1, k.0, k.2))
            );
        }
        h.push_str("</div>\n");
    }
    h.push_str("</body></html>\n");
    let index = out.join("index.html");
    granshear_series::atomic_write(&index, h.as_bytes())?;
    Ok(index)
}

fn esc(s: &str) -> String {
    granshear_report::page::esc(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use granshear_report::VerdictRow;

    fn row(q: &str, status: Status, value: f64) -> VerdictRow {
        VerdictRow {
            check: "granshear vs lammps".into(),
            subject: "s".into(),
            quantity: q.into(),
            value,
            ci: Some((value - 0.1, value + 0.1)),
            expected: String::new(),
            status,
            detail: String::new(),
            margin: Some(0.5),
            margin_rel: None,
            value_rel: None,
        }
    }

    fn report(rows: Vec<VerdictRow>, generated: &str) -> Report {
        Report {
            suite: "t".into(),
            generated: generated.into(),
            sections: vec![Section {
                title: "x".into(),
                verdicts: rows,
                ..Default::default()
            }],
            ..Default::default()
        }
    }

    /// Only the checks whose status or value moved are listed, with the move in interval
    /// half-widths; a new check and a gone one are listed as such.
    #[test]
    fn changes_list_what_moved() {
        let prev = Night {
            dir: "t-1".into(),
            report: report(
                vec![
                    row("Z", Status::Pass, 0.1),
                    row("p", Status::Pass, 0.2),
                    row("T", Status::Pass, 0.0),
                ],
                "2026-12-19 01:00:00 UTC",
            ),
        };
        let cur = report(
            vec![
                row("Z", Status::Pass, 0.1),
                row("p", Status::Inconclusive, 0.4),
                row("mu", Status::Pass, 0.0),
            ],
            "2026-12-20 01:00:00 UTC",
        );
        let s = changes(&prev, &cur);
        assert!(
            s.text[0].contains("1 check(s) changed status, 0 changed value only, 1 unchanged"),
            "{:?}",
            s.text
        );
        let rows = &s.tables[0].rows;
        assert_eq!(rows.len(), 3, "{rows:?}");
        assert_eq!(rows[0][2], "mu");
        assert_eq!(rows[0][5], "new check");
        assert_eq!(rows[1][2], "p");
        assert!(
            rows[1][5]
                .starts_with("PASS -> INCONCLUSIVE; value +0.2000 (+2.00 interval half-widths)"),
            "{}",
            rows[1][5]
        );
        assert_eq!(
            (rows[2][2].as_str(), rows[2][5].as_str()),
            ("T", "check gone")
        );
    }

    /// Directories are never reused and the index lists every report with its status.
    #[test]
    fn new_dirs_never_overwrite_and_the_index_lists_them() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path();
        let g = "2026-12-20 16:02:11 UTC";
        let a = new_dir(out, "t", g);
        assert_eq!(dir_name(&a), "t-2026-12-20T160211Z");
        std::fs::create_dir_all(&a).unwrap();
        let b = new_dir(out, "t", g);
        assert_eq!(dir_name(&b), "t-2026-12-20T160211Z-2");
        std::fs::create_dir_all(&b).unwrap();
        for (d, st, gen) in [
            (&a, Status::Pass, g),
            (&b, Status::Fail, "2026-12-20 16:05:00 UTC"),
        ] {
            let r = report(vec![row("Z", st, 0.1)], gen);
            granshear_report::write_report(d, &r).unwrap();
        }
        let link = set_latest(out, "t", &b).unwrap();
        assert_eq!(
            std::fs::read_to_string(link.join("report.md")).unwrap(),
            std::fs::read_to_string(b.join("report.md")).unwrap()
        );
        assert_eq!(previous(out, "t").unwrap().dir, dir_name(&b));
        let index = write_index(out).unwrap();
        let html = std::fs::read_to_string(index).unwrap();
        assert!(html.contains("t-2026-12-20T160211Z-2/index.html"));
        assert!(
            html.contains("<td class=\"st\">FAIL</td>")
                && html.contains("<td class=\"st\">PASS</td>")
        );
        assert!(html.contains("1 status change(s)"));
        assert!(out.join("trends/t-s-granshear_vs_lammps-Z.svg").is_file());
    }
}
