//! `granshear plot RUN... [--out DIR] [--window W]`: the report's series figures for any run
//! directories (or `series.csv` files), overlaid, without a suite: Z, p*, T* against strain
//! (window means) and sigma/mean of Z and p*, in `DIR/index.html` with the SVGs beside it.
//! Every run is read before anything is written: an unreadable run is an error naming it, and
//! nothing is written.

use crate::figures::{rel_sigma_figure, strain_figure, Trace};
use crate::page::esc;
use anyhow::Context;
use granshear_series::{read_run, Quantity, Run};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// Run directories (series.csv + run.json, as `granshear run` or `external` write them) or
    /// series.csv files; overlaid in the figures.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Directory to write index.html and the figures into.
    #[arg(long, default_value = "plot")]
    pub out: PathBuf,
    /// Strain window of the means (default: the first run's scene `shear.window`, else 0.01).
    #[arg(long)]
    pub window: Option<f64>,
}

fn label(path: &std::path::Path, r: &Run) -> String {
    let name = path
        .canonicalize()
        .unwrap_or_else(|_| path.to_path_buf())
        .components()
        .rev()
        .find_map(|c| {
            let s = c.as_os_str().to_string_lossy().into_owned();
            (s != "series.csv").then_some(s)
        })
        .unwrap_or_else(|| path.display().to_string());
    match &r.meta {
        Some(m) => format!("{name} ({}, seed {})", m.code, m.seed),
        None => name,
    }
}

pub fn main(a: PlotArgs) -> anyhow::Result<ExitCode> {
    let mut runs = Vec::new();
    for p in &a.runs {
        let r = read_run(p).with_context(|| format!("run {}", p.display()))?;
        if r.samples.is_empty() {
            anyhow::bail!("run {}: series.csv has no samples", p.display());
        }
        runs.push((label(p, &r), r));
    }
    let window = match a.window {
        Some(w) if !(w.is_finite() && w > 0.0) => {
            anyhow::bail!("--window {w}: allowed a strain > 0")
        }
        Some(w) => w,
        None => runs[0]
            .1
            .meta
            .as_ref()
            .and_then(|m| m.scene["shear"]["window"].as_f64())
            .filter(|w| *w > 0.0)
            .unwrap_or(0.01),
    };
    let traces: Vec<Trace> = runs
        .iter()
        .enumerate()
        .map(|(i, (l, r))| Trace {
            label: l,
            color: i % 8,
            samples: &r.samples,
        })
        .collect();
    let w = Some(window);
    let figs = [
        (
            "Z",
            strain_figure(
                "Z against strain",
                &traces,
                Quantity::Z,
                w,
                false,
                Some(4.6),
            ),
            "Coordination number, window means; dashed: Z_c = 4.6 (paper).",
        ),
        (
            "p",
            strain_figure("p* against strain", &traces, Quantity::P, w, true, None),
            "Pressure p* = p d / k_n, window means, log axis.",
        ),
        (
            "T",
            strain_figure("T* against strain", &traces, Quantity::T, w, true, None),
            "Granular temperature T* = T d rho_p / k_n, window means, log axis.",
        ),
        (
            "Z-sigma",
            rel_sigma_figure("sigma/mean of Z", &traces, Quantity::Z, window),
            "Scaled standard deviation of Z over strain windows, log axis.",
        ),
        (
            "p-sigma",
            rel_sigma_figure("sigma/mean of p*", &traces, Quantity::P, window),
            "Scaled standard deviation of p* over strain windows, log axis.",
        ),
    ];
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut h = String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>granshear plot</title><style>\nbody{font-family:system-ui,-apple-system,\"DejaVu Sans\",sans-serif;max-width:1180px;margin:0 auto;padding:16px 24px;color:#1b1b1b}\ntable{border-collapse:collapse;margin:8px 0 16px;font-size:.95em} th,td{border:1px solid #d6d6d6;padding:4px 8px;text-align:left} th{background:#f3f3f3}\n.figs{display:flex;flex-wrap:wrap;gap:14px} figure{margin:0;flex:1 1 520px;max-width:580px} figure img{width:100%;border:1px solid #e3e3e3} figcaption{font-size:.85em;color:#444}\n</style></head><body>\n<h1>granshear plot</h1>\n");
    let _ = writeln!(
        h,
        "<p>{} run(s), window means over strain {window}. All quantities dimensionless (d, rho_p, k_n).</p>\n<table><tr><th>run</th><th>path</th><th>scene</th><th>code</th><th>N</th><th>steps</th><th>samples</th><th>complete</th></tr>",
        runs.len()
    );
    for ((l, r), p) in runs.iter().zip(&a.runs) {
        let m = r.meta.as_ref();
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(l),
            esc(&p.display().to_string()),
            esc(m.map(|m| m.scene_name.as_str()).unwrap_or("-")),
            esc(m.map(|m| m.code.as_str()).unwrap_or("-")),
            m.map(|m| m.particles.to_string()).unwrap_or_default(),
            m.map(|m| m.steps.to_string()).unwrap_or_default(),
            r.samples.len(),
            m.map(|m| if m.complete { "yes" } else { "NO (partial)" }).unwrap_or("-")
        );
    }
    h.push_str("</table>\n<div class=\"figs\">\n");
    for (tag, plot, cap) in figs {
        if !plot.has_data() {
            continue;
        }
        let file = format!("{tag}.svg");
        plot.write_svg(&a.out.join(&file))?;
        let _ = writeln!(
            h,
            "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1}</figcaption></figure>",
            file,
            esc(cap)
        );
    }
    h.push_str("</div>\n</body></html>\n");
    let index = a.out.join("index.html");
    granshear_series::atomic_write(&index, h.as_bytes())?;
    println!("wrote {}", index.display());
    Ok(ExitCode::SUCCESS)
}
