//! The report document: a [`Report`] (overall verdict, verdict tables with confidence intervals,
//! figures, provenance) rendered to `index.html` (read in a browser: green/red at a glance) and
//! `report.md` (read in a terminal or a pull request), both written atomically into one directory
//! that also holds the figures.

use crate::ReportError;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Outcome of one check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Within tolerance.
    Pass,
    /// Outside tolerance: the physics is off (validate exits 1).
    Fail,
    /// The data cannot tell (the interval straddles the tolerance): agreement not shown, which
    /// fails the suite like a FAIL (validate exits 1) but says "run longer or more seeds".
    Inconclusive,
    /// Could not be evaluated (missing data, a run failed): counts as a failure of the suite.
    Error,
    /// Not evaluated on purpose (e.g. `--no-peers`); does not fail the suite.
    Skipped,
}

impl Status {
    pub fn word(self) -> &'static str {
        match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Inconclusive => "INCONCLUSIVE",
            Status::Error => "ERROR",
            Status::Skipped => "SKIPPED",
        }
    }
    fn class(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Inconclusive => "inconclusive",
            Status::Error => "error",
            Status::Skipped => "skip",
        }
    }
}

/// One row of a verdict table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerdictRow {
    /// What was checked, e.g. "granshear vs lammps" or "critical nu_c".
    pub check: String,
    /// Scene (or sweep) it is about.
    pub subject: String,
    /// Quantity name (Z, p, T, nu_c, ...).
    pub quantity: String,
    /// Measured statistic (a difference, a ratio, a critical value), dimensionless. NaN (JSON
    /// null) when nothing was measured.
    #[serde(deserialize_with = "nan_if_null")]
    pub value: f64,
    /// Confidence interval of `value` (lo, hi), when one was computed (NaN ends read from null).
    #[serde(deserialize_with = "nan_pair")]
    pub ci: Option<(f64, f64)>,
    /// What it was compared with, in words, e.g. "|diff| <= 0.05" or "0.596 +- 0.006".
    pub expected: String,
    pub status: Status,
    /// Further detail (reason of an error, the two means, ...).
    #[serde(default)]
    pub detail: String,
    /// Half-width of the tolerance band in the unit of `value` (a comparison's equivalence
    /// margin, a critical value's tolerance), when the check has one.
    #[serde(default)]
    pub margin: Option<f64>,
    /// `margin` relative to the reference value the band is centred on or scaled by (the mean
    /// of the two codes, the paper's value), e.g. 0.02 for a 2 % band.
    #[serde(default)]
    pub margin_rel: Option<f64>,
    /// `value` relative to the same reference (a comparison's (a - b) / mean).
    #[serde(default)]
    pub value_rel: Option<f64>,
}

/// serde_json writes NaN as null; read null back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn nan_pair<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<(f64, f64)>, D::Error> {
    let v = Option::<(Option<f64>, Option<f64>)>::deserialize(d)?;
    Ok(v.map(|(a, b)| (a.unwrap_or(f64::NAN), b.unwrap_or(f64::NAN))))
}

/// A figure file in the report directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// File name relative to the report directory (an SVG or PNG).
    pub file: String,
    pub caption: String,
}

/// A plain table of figures (measurements that are not verdicts: throughput, a stored outcome
/// list), shown after a section's verdicts.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Table {
    pub caption: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// The first Markdown pipe table in `md` (header row, `|---|` rule, body rows); None when
    /// there is none. Cells are trimmed; `**bold**` and backticks are kept as text.
    pub fn from_markdown(caption: &str, md: &str) -> Option<Table> {
        let cells = |l: &str| -> Vec<String> {
            let t = l.trim().trim_start_matches('|').trim_end_matches('|');
            t.split('|').map(|c| c.trim().to_string()).collect()
        };
        let lines: Vec<&str> = md.lines().collect();
        let rule = |l: &str| {
            let t = l.trim();
            t.starts_with('|') && t.contains("---") && t.chars().all(|c| "|-: ".contains(c))
        };
        let k =
            (1..lines.len()).find(|&k| rule(lines[k]) && lines[k - 1].trim().starts_with('|'))?;
        let header = cells(lines[k - 1]);
        let rows = lines[k + 1..]
            .iter()
            .take_while(|l| l.trim().starts_with('|'))
            .map(|l| cells(l))
            .collect();
        Some(Table {
            caption: caption.into(),
            header,
            rows,
        })
    }
}

/// A section of the report: one scene, one sweep or one check, with its verdicts and figures.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Section {
    pub title: String,
    /// Paragraphs of plain text.
    #[serde(default)]
    pub text: Vec<String>,
    #[serde(default)]
    pub verdicts: Vec<VerdictRow>,
    #[serde(default)]
    pub tables: Vec<Table>,
    #[serde(default)]
    pub figures: Vec<Figure>,
}

/// Provenance of one run shown in the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProvenanceRow {
    pub scene: String,
    pub code: String,
    pub code_version: String,
    pub git_commit: String,
    pub scene_hash: String,
    pub particles: usize,
    pub steps: u64,
    pub wall_time_s: f64,
    pub steps_per_s: f64,
    pub complete: bool,
    /// "live", "cache", "stored reference", ...
    pub source: String,
    /// Set when the run was imported (`granshear import`): the file it came from, not a run
    /// granshear ran or drove.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub imported: Option<granshear_series::ImportSource>,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Report {
    /// Suite name (quick, ci, nightly, paper, or a file's suite name).
    pub suite: String,
    pub title: String,
    /// UTC timestamp, e.g. "2026-12-13 15:40:02 UTC".
    pub generated: String,
    /// Wall time of the whole suite, seconds.
    pub wall_time_s: f64,
    /// Short lines under the banner (machine, jobs, what was skipped and why).
    #[serde(default)]
    pub summary: Vec<String>,
    #[serde(default)]
    pub sections: Vec<Section>,
    #[serde(default)]
    pub provenance: Vec<ProvenanceRow>,
    /// SKIPPED checks make the report SKIPPED rather than PASS (exit 1): not shown is not a
    /// pass, unless the user accepted the skips (`validate --allow-skips`).
    #[serde(default)]
    pub skips_fail: bool,
    /// A report with no check at all passes instead of being an ERROR: set for pages of runs
    /// that were only plotted (`granshear report` of runs that no comparison applies to).
    #[serde(default)]
    pub no_checks_pass: bool,
}

/// Counts of statuses over the whole report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Tally {
    pub pass: usize,
    pub fail: usize,
    pub inconclusive: usize,
    pub error: usize,
    pub skipped: usize,
}

impl Report {
    /// The provenance rows of imported runs.
    pub fn imported(&self) -> impl Iterator<Item = &ProvenanceRow> {
        self.provenance.iter().filter(|p| p.imported.is_some())
    }
    pub fn verdicts(&self) -> impl Iterator<Item = &VerdictRow> {
        self.sections.iter().flat_map(|s| s.verdicts.iter())
    }
    /// "this invocation: 30 runs live, 4 from the cache" when some runs were not run now, so
    /// that the wall time is not read as the whole suite's cost; empty when all ran live.
    pub fn wall_time_scope(&self) -> String {
        let count = |source: &str| {
            self.provenance
                .iter()
                .filter(|p| p.source == source)
                .count()
        };
        let (live, cached, stored) = (count("live"), count("cache"), count("stored reference"));
        let existing = self.provenance.len() - live - cached - stored;
        if live == self.provenance.len() {
            return String::new();
        }
        let mut parts = vec![format!("{live} runs live")];
        if cached > 0 {
            parts.push(format!("{cached} from the cache"));
        }
        if stored > 0 {
            parts.push(format!("{stored} from stored references"));
        }
        if existing > 0 {
            parts.push(format!("{existing} existing run directories"));
        }
        format!(" (this invocation: {})", parts.join(", "))
    }

    pub fn tally(&self) -> Tally {
        let mut t = Tally::default();
        for v in self.verdicts() {
            match v.status {
                Status::Pass => t.pass += 1,
                Status::Fail => t.fail += 1,
                Status::Inconclusive => t.inconclusive += 1,
                Status::Error => t.error += 1,
                Status::Skipped => t.skipped += 1,
            }
        }
        t
    }
    /// Exit code of the command that made this report: 0 when it passes, 1 when the physics
    /// is off or agreement is not shown (FAIL, INCONCLUSIVE, or SKIPPED checks not accepted),
    /// 2 on an error.
    pub fn exit_code(&self) -> u8 {
        match self.overall() {
            Status::Pass => 0,
            Status::Fail | Status::Inconclusive | Status::Skipped => 1,
            Status::Error => 2,
        }
    }
    /// The suite's overall status: Error if any check errored, else Fail if any failed, else
    /// Inconclusive if any was, else Skipped if checks were skipped and [`Report::skips_fail`],
    /// else Pass (a report with no evaluated check at all is an Error: it
    /// proves nothing).
    pub fn overall(&self) -> Status {
        let t = self.tally();
        if t == Tally::default() && self.no_checks_pass {
            Status::Pass
        } else if t.error > 0 || t.pass + t.fail + t.inconclusive == 0 {
            Status::Error
        } else if t.fail > 0 {
            Status::Fail
        } else if t.inconclusive > 0 {
            Status::Inconclusive
        } else if t.skipped > 0 && self.skips_fail {
            Status::Skipped
        } else {
            Status::Pass
        }
    }
}

/// Escape text for HTML.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

/// Format a number for a table: 4 significant digits, scientific outside [1e-3, 1e4).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{v:.3e}")
    } else {
        let digits = if a == 0.0 {
            0
        } else {
            (3 - a.log10().floor() as i32).clamp(0, 6) as usize
        };
        format!("{v:.digits$}")
    }
}

fn ci_text(ci: Option<(f64, f64)>) -> String {
    match ci {
        Some((lo, hi)) => format!("[{}, {}]", num(lo), num(hi)),
        None => "-".into(),
    }
}

const CSS: &str = r#"
body{font-family:system-ui,-apple-system,"DejaVu Sans",sans-serif;max-width:1180px;margin:0 auto;padding:16px 24px;color:#1b1b1b}
h1{margin:.2em 0} h2{margin-top:1.6em;border-bottom:1px solid #ddd;padding-bottom:.2em}
.imported{background:#eef3fb;border:1px solid #7a9cc6;border-radius:6px;padding:6px 12px;margin:8px 0}
.imp{background:#2b5797;color:#fff;border-radius:3px;padding:0 5px;font-size:.8em;font-weight:600}
.banner{padding:14px 18px;border-radius:8px;font-size:1.25em;font-weight:600;margin:12px 0}
.banner.pass{background:#e3f6e8;border:2px solid #1e8e3e;color:#0d5223}
.banner.fail{background:#fde7e7;border:2px solid #c5221f;color:#7a1210}
.banner.inconclusive{background:#fff8d6;border:2px solid #c9a400;color:#5c4a00}
.banner.error{background:#fff1db;border:2px solid #e37400;color:#6b3600}
.banner.skip{background:#f0f0f0;border:2px solid #888;color:#333}
table{border-collapse:collapse;margin:8px 0 16px;font-size:.92em;width:100%}
th,td{border:1px solid #d6d6d6;padding:4px 8px;text-align:left;vertical-align:top}
th{background:#f3f3f3} td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.st{font-weight:700;text-align:center;white-space:nowrap}
tr.pass td.st{background:#d4f1dc;color:#0d5223} tr.fail td.st{background:#f9d2d0;color:#7a1210}
tr.error td.st{background:#ffe2b8;color:#6b3600} tr.inconclusive td.st{background:#fff4c2;color:#5c4a00} tr.skip td.st{background:#eee;color:#555}
.figs{display:flex;flex-wrap:wrap;gap:14px} figure{margin:0;flex:1 1 520px;max-width:560px}
figure img{width:100%;border:1px solid #e3e3e3} figcaption{font-size:.85em;color:#444}
.muted{color:#666;font-size:.9em} code{background:#f4f4f4;padding:0 3px}
.help{background:#f7f9fc;border:1px solid #dde4ee;border-radius:6px;padding:8px 14px;font-size:.9em}
"#;

/// The first `n` "; "-separated clauses of a detail text (the summary table keeps the verdict and
/// the two means; the scene's own table has the full notes).
fn first_clauses(s: &str, n: usize) -> String {
    let parts: Vec<&str> = s.split("; ").collect();
    if parts.len() <= n {
        s.to_string()
    } else {
        format!("{} (more below)", parts[..n].join("; "))
    }
}

fn verdict_table_html(out: &mut String, rows: &[VerdictRow], with_subject: bool) {
    out.push_str("<table><tr><th>status</th><th>check</th>");
    if with_subject {
        out.push_str("<th>scene</th>");
    }
    out.push_str(
        "<th>quantity</th><th>measured</th><th>interval</th><th>expected</th><th>detail</th></tr>\n",
    );
    for r in rows {
        let _ = write!(
            out,
            "<tr class=\"{}\"><td class=\"st\">{}</td><td>{}</td>",
            r.status.class(),
            r.status.word(),
            esc(&r.check)
        );
        if with_subject {
            let _ = write!(out, "<td>{}</td>", esc(&r.subject));
        }
        let _ =
            writeln!(
            out,
            "<td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td><td>{}</td></tr>",
            esc(&r.quantity),
            num(r.value),
            ci_text(r.ci),
            esc(&r.expected),
            esc(&if with_subject { first_clauses(&r.detail, 2) } else { r.detail.clone() })
        );
    }
    out.push_str("</table>\n");
}

/// Render the report as a self-contained HTML page (figures referenced by relative path).
pub fn render_html(r: &Report) -> String {
    let mut o = String::new();
    let overall = r.overall();
    let t = r.tally();
    let _ = write!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{} - granshear validate</title><style>{}</style></head><body>\n",
        esc(&r.title),
        CSS
    );
    let _ = writeln!(o, "<h1>{}</h1>", esc(&r.title));
    let _ = writeln!(
        o,
        "<p class=\"muted\">suite <code>{}</code> &middot; generated {} &middot; wall time {:.1} s{}</p>",
        esc(&r.suite),
        esc(&r.generated),
        r.wall_time_s,
        esc(&r.wall_time_scope())
    );
    let headline = match overall {
        _ if t.pass + t.fail + t.inconclusive + t.error + t.skipped == 0 => {
            "NO CHECKS: nothing was compared; figures and provenance only".to_string()
        }
        Status::Pass => "PASS: every check agrees within tolerance".to_string(),
        Status::Fail => format!(
            "FAIL: {} check(s) outside tolerance, the physics is off{}",
            t.fail,
            if t.inconclusive > 0 {
                format!("; {} more inconclusive", t.inconclusive)
            } else {
                String::new()
            }
        ),
        Status::Inconclusive => format!(
            "INCONCLUSIVE: {} check(s) could not show agreement (the data cannot tell: run longer or with more seeds); none is outside tolerance",
            t.inconclusive
        ),
        Status::Skipped => format!(
            "SKIPPED: {} check(s) were not shown (a peer neither run nor stored); not shown is not a pass",
            t.skipped
        ),
        Status::Error => format!(
            "ERROR: {} check(s) could not be evaluated{}",
            t.error,
            if t.fail > 0 {
                format!(", {} failed", t.fail)
            } else {
                String::new()
            }
        ),
    };
    let _ = writeln!(
        o,
        "<div class=\"banner {}\">{}<br><span style=\"font-size:.7em;font-weight:400\">{} passed, {} failed, {} inconclusive, {} errors, {} skipped</span></div>",
        if t == Tally::default() {
            Status::Skipped.class()
        } else {
            overall.class()
        },
        esc(&headline),
        t.pass,
        t.fail,
        t.inconclusive,
        t.error,
        t.skipped
    );
    if !r.summary.is_empty() {
        o.push_str("<ul class=\"muted\">");
        for s in &r.summary {
            let _ = write!(o, "<li>{}</li>", esc(s));
        }
        o.push_str("</ul>\n");
    }
    let imported: Vec<&ProvenanceRow> = r.imported().collect();
    if !imported.is_empty() {
        let _ = write!(
            o,
            "<div class=\"imported\"><b>{} imported run(s)</b>, read from files given to <code>granshear import</code>, not run by granshear (marked <span class=\"imp\">imported</span> in the provenance):<ul>",
            imported.len()
        );
        for p in imported {
            let _ = write!(
                o,
                "<li>{} {} ({}): {}</li>",
                esc(&p.scene),
                esc(&p.code),
                esc(&p.source),
                esc(&p
                    .imported
                    .as_ref()
                    .map(|i| i.describe())
                    .unwrap_or_default())
            );
        }
        o.push_str("</ul></div>\n");
    }
    o.push_str(HELP_HTML);
    let all: Vec<VerdictRow> = r.verdicts().cloned().collect();
    if !all.is_empty() {
        o.push_str("<h2>All verdicts</h2>\n");
        // Failures first so that what is wrong is at the top.
        let mut sorted = all;
        sorted.sort_by_key(|v| match v.status {
            Status::Fail => 0,
            Status::Error => 1,
            Status::Inconclusive => 2,
            Status::Pass => 3,
            Status::Skipped => 4,
        });
        verdict_table_html(&mut o, &sorted, true);
    }
    for (i, s) in r.sections.iter().enumerate() {
        let _ = writeln!(o, "<h2 id=\"s{i}\">{}</h2>", esc(&s.title));
        for p in &s.text {
            let _ = writeln!(o, "<p>{}</p>", esc(p));
        }
        if !s.verdicts.is_empty() {
            verdict_table_html(&mut o, &s.verdicts, false);
        }
        for t in &s.tables {
            let _ = writeln!(o, "<p class=\"muted\">{}</p>\n<table><tr>", esc(&t.caption));
            for h in &t.header {
                let _ = write!(o, "<th>{}</th>", esc(h));
            }
            o.push_str("</tr>\n");
            for r in &t.rows {
                o.push_str("<tr>");
                for c in r {
                    let _ = write!(o, "<td>{}</td>", esc(c));
                }
                o.push_str("</tr>\n");
            }
            o.push_str("</table>\n");
        }
        if !s.figures.is_empty() {
            o.push_str("<div class=\"figs\">\n");
            for f in &s.figures {
                let _ = writeln!(
                    o,
                    "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1}</figcaption></figure>",
                    esc(&f.file),
                    esc(&f.caption)
                );
            }
            o.push_str("</div>\n");
        }
    }
    if !r.provenance.is_empty() {
        o.push_str("<h2>Provenance</h2>\n<table><tr><th>scene</th><th>code</th><th>version</th><th>commit</th><th>scene hash</th><th>N</th><th>shear steps</th><th>wall time (s)</th><th>steps/s</th><th>complete</th><th>source</th></tr>\n");
        for p in &r.provenance {
            let _ = writeln!(
                o,
                "<tr><td>{}</td><td>{}{}</td><td>{}</td><td><code>{}</code></td><td><code>{}</code></td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{:.1}</td><td class=\"n\">{:.0}</td><td>{}</td><td>{}{}</td></tr>",
                esc(&p.scene),
                esc(&p.code),
                if p.imported.is_some() {
                    " <span class=\"imp\">imported</span>"
                } else {
                    ""
                },
                esc(&p.code_version),
                esc(short(&p.git_commit)),
                esc(&p.scene_hash),
                p.particles,
                p.steps,
                p.wall_time_s,
                p.steps_per_s,
                if p.complete { "yes" } else { "NO (partial)" },
                esc(&p.source),
                p.imported
                    .as_ref()
                    .map(|i| format!("; {}", esc(&i.describe())))
                    .unwrap_or_default()
            );
        }
        o.push_str("</table>\n");
    }
    o.push_str("<p class=\"muted\">Units: every quantity is dimensionless, scaled by the particle diameter d, density rho_p and normal stiffness k_n (p* = p d/k_n, T* = T d rho_p/k_n, gamma_dot* = gamma_dot sqrt(rho_p d^3/k_n)). Machine-readable verdicts: <a href=\"report.json\">report.json</a>.</p>\n</body></html>\n");
    o
}

fn short(c: &str) -> &str {
    if c.len() > 12 {
        &c[..12]
    } else {
        c
    }
}

const HELP_HTML: &str = "<div class=\"help\"><b>How to read a verdict.</b> Each row is one check. \
For a comparison of two codes, <i>measured</i> is the difference a - b of their steady means and <i>interval</i> its \
90% confidence interval (autocorrelation-aware, TOST at alpha = 0.05); it passes when the whole interval lies inside \
+-margin (<i>expected</i>), FAILS when it lies entirely outside, and is INCONCLUSIVE when it straddles the margin \
(agreement not shown: the suite does not pass, exit 1; run longer or with more seeds). For a steady bound or a critical value, <i>measured</i> is the value with its 95% interval. \
PASS: within tolerance. FAIL: outside, the physics is off, <code>granshear validate</code> exits 1. \
ERROR: could not be evaluated (a run failed or is missing), exit 2. SKIPPED: not evaluated on purpose \
(for example <code>--no-peers</code> without a stored reference); does not fail the suite.</div>\n";

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn verdict_table_md(o: &mut String, rows: &[VerdictRow]) {
    o.push_str("| status | check | scene | quantity | measured | interval | expected | detail |\n|---|---|---|---|---:|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            o,
            "| **{}** | {} | {} | {} | {} | {} | {} | {} |",
            r.status.word(),
            md_cell(&r.check),
            md_cell(&r.subject),
            md_cell(&r.quantity),
            num(r.value),
            ci_text(r.ci),
            md_cell(&r.expected),
            md_cell(&r.detail)
        );
    }
    o.push('\n');
}

/// Render the report as Markdown.
pub fn render_markdown(r: &Report) -> String {
    let mut o = String::new();
    let t = r.tally();
    let _ = writeln!(o, "# {}\n", r.title);
    let _ = writeln!(
        o,
        "suite `{}`, generated {}, wall time {:.1} s{}\n",
        r.suite,
        r.generated,
        r.wall_time_s,
        r.wall_time_scope()
    );
    let _ = writeln!(
        o,
        "**Overall: {}** ({} passed, {} failed, {} inconclusive, {} errors, {} skipped)\n",
        r.overall().word(),
        t.pass,
        t.fail,
        t.inconclusive,
        t.error,
        t.skipped
    );
    for s in &r.summary {
        let _ = writeln!(o, "- {s}");
    }
    if !r.summary.is_empty() {
        o.push('\n');
    }
    for s in &r.sections {
        let _ = writeln!(o, "## {}\n", s.title);
        for p in &s.text {
            let _ = writeln!(o, "{p}\n");
        }
        if !s.verdicts.is_empty() {
            verdict_table_md(&mut o, &s.verdicts);
        }
        for t in &s.tables {
            let _ = writeln!(o, "{}\n", t.caption);
            let _ = writeln!(
                o,
                "| {} |\n|{}",
                t.header
                    .iter()
                    .map(|h| md_cell(h))
                    .collect::<Vec<_>>()
                    .join(" | "),
                "---|".repeat(t.header.len())
            );
            for r in &t.rows {
                let _ = writeln!(
                    o,
                    "| {} |",
                    r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
                );
            }
            o.push('\n');
        }
        for f in &s.figures {
            let _ = writeln!(o, "![{}]({})\n", md_cell(&f.caption), f.file);
        }
    }
    if !r.provenance.is_empty() {
        o.push_str("## Provenance\n\n| scene | code | version | commit | scene hash | N | shear steps | wall time (s) | steps/s | complete | source |\n|---|---|---|---|---|---:|---:|---:|---:|---|---|\n");
        for p in &r.provenance {
            let _ = writeln!(
                o,
                "| {} | {}{} | {} | `{}` | `{}` | {} | {} | {:.1} | {:.0} | {} | {}{} |",
                md_cell(&p.scene),
                md_cell(&p.code),
                if p.imported.is_some() {
                    " (imported)"
                } else {
                    ""
                },
                md_cell(&p.code_version),
                short(&p.git_commit),
                p.scene_hash,
                p.particles,
                p.steps,
                p.wall_time_s,
                p.steps_per_s,
                if p.complete { "yes" } else { "NO" },
                md_cell(&p.source),
                p.imported
                    .as_ref()
                    .map(|i| md_cell(&format!("; {}", i.describe())))
                    .unwrap_or_default()
            );
        }
        o.push('\n');
    }
    o.push_str("Units: all quantities dimensionless, scaled by d, rho_p and k_n.\n");
    o
}

/// Version of the layout of `report.json` ([`report_json`]).
pub const REPORT_SCHEMA_VERSION: u32 = 2;

/// The versions of one code in a report: every distinct (version, commit) of its runs.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct CodeVersion {
    pub version: String,
    pub commit: String,
}

/// `report.json`: the [`Report`] (its fields at the top level, so `--rerender` reads it back)
/// with what a dashboard reads first.
#[derive(Debug, Serialize)]
struct ReportJson<'a> {
    schema_version: u32,
    /// pass, fail, inconclusive, error
    status: Status,
    exit_code: u8,
    counts: Tally,
    /// RFC 3339 UTC time the report was made, e.g. "2026-12-20T16:02:11Z".
    generated_at: String,
    /// Every code's versions, from the runs' provenance.
    versions: std::collections::BTreeMap<String, Vec<CodeVersion>>,
    /// How many runs were imported (`granshear import`); each has `imported` in its
    /// provenance row.
    imported_runs: usize,
    #[serde(flatten)]
    report: &'a Report,
}

/// The report as `report.json` text (schema [`REPORT_SCHEMA_VERSION`]).
pub fn report_json(r: &Report) -> serde_json::Result<String> {
    let mut versions: std::collections::BTreeMap<String, Vec<CodeVersion>> = Default::default();
    for p in &r.provenance {
        let v = versions.entry(p.code.clone()).or_default();
        let cv = CodeVersion {
            version: p.code_version.clone(),
            commit: p.git_commit.clone(),
        };
        if !v.contains(&cv) {
            v.push(cv);
        }
    }
    for v in versions.values_mut() {
        v.sort();
    }
    serde_json::to_string_pretty(&ReportJson {
        schema_version: REPORT_SCHEMA_VERSION,
        status: r.overall(),
        exit_code: r.exit_code(),
        counts: r.tally(),
        generated_at: rfc3339(&r.generated).unwrap_or_default(),
        versions,
        imported_runs: r.imported().count(),
        report: r,
    })
}

/// "YYYY-MM-DD HH:MM:SS UTC" (the report's `generated`) as RFC 3339 "YYYY-MM-DDTHH:MM:SSZ".
pub fn rfc3339(generated: &str) -> Option<String> {
    let t = generated.strip_suffix(" UTC")?;
    let (d, h) = t.split_once(' ')?;
    let ok = d.len() == 10 && h.len() == 8 && d.as_bytes()[4] == b'-' && h.as_bytes()[2] == b':';
    ok.then(|| format!("{d}T{h}Z"))
}

/// Write `index.html`, `report.md`, `report.json` and `junit.xml` into `dir` atomically
/// (figures are written by the caller into the same directory beforehand).
pub fn write_report(dir: &Path, r: &Report) -> Result<(), ReportError> {
    granshear_series::atomic_write(&dir.join("index.html"), render_html(r).as_bytes())?;
    granshear_series::atomic_write(&dir.join("report.md"), render_markdown(r).as_bytes())?;
    let json = report_json(r).map_err(|e| ReportError::Io {
        path: dir.join("report.json"),
        message: e.to_string(),
    })?;
    granshear_series::atomic_write(&dir.join("report.json"), json.as_bytes())?;
    granshear_series::atomic_write(&dir.join("junit.xml"), r.to_junit().as_bytes())?;
    Ok(())
}

/// Current UTC time as "YYYY-MM-DD HH:MM:SS UTC" and the date alone "YYYY-MM-DD".
pub fn utc_now() -> (String, String) {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (y, m, d) = civil_from_days(secs.div_euclid(86400));
    let s = secs.rem_euclid(86400);
    (
        format!(
            "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
            s / 3600,
            (s / 60) % 60,
            s % 60
        ),
        format!("{y:04}-{m:02}-{d:02}"),
    )
}

/// Days since 1970-01-01 to a proleptic Gregorian (year, month, day) (H. Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(20_800), (2026, 12, 13));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    }

    #[test]
    fn markdown_table_parses() {
        let md = "intro\n\n| a | b |\n|---:|---|\n| 1 | **x** |\n| 2 | y |\n\nafter | not a row\n";
        let t = Table::from_markdown("cap", md).unwrap();
        assert_eq!(t.header, vec!["a", "b"]);
        assert_eq!(t.rows, vec![vec!["1", "**x**"], vec!["2", "y"]]);
        assert!(Table::from_markdown("cap", "no table here\n| lone |\n").is_none());
    }

    #[test]
    fn wall_time_says_what_it_covers() {
        let row = |source: &str| ProvenanceRow {
            scene: "s".into(),
            code: "granshear".into(),
            code_version: "0".into(),
            git_commit: "c".into(),
            scene_hash: "h".into(),
            particles: 10,
            steps: 1,
            wall_time_s: 1.0,
            steps_per_s: 1.0,
            complete: true,
            source: source.into(),
            imported: None,
        };
        let mut r = Report {
            provenance: vec![row("live"), row("live")],
            ..Report::default()
        };
        assert_eq!(r.wall_time_scope(), "");
        r.provenance.push(row("cache"));
        r.provenance.push(row("stored reference"));
        assert_eq!(
            r.wall_time_scope(),
            " (this invocation: 2 runs live, 1 from the cache, 1 from stored references)"
        );
        assert!(render_markdown(&r).contains("2 runs live, 1 from the cache"));
    }

    #[test]
    fn numbers() {
        assert_eq!(num(0.596), "0.5960");
        assert_eq!(num(4.6), "4.600");
        assert_eq!(num(3.2e-5), "3.200e-5");
        assert_eq!(num(f64::NAN), "-");
    }
}
