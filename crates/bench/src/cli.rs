//! `granshear bench`: throughput of granshear against LAMMPS (default), or `--study precision`
//! (work against precision) or `--study skipping` (savings of the kernel skips).

use crate::common::{default_cache, parse_list, write_text, BASE_SCENE};
use anyhow::{Context, Result};
use granshear_scene::Scene;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Study {
    /// Steps/s of granshear and LAMMPS on the same specimen and deck.
    Throughput,
    /// Run time and error against dt/t_c and the neighbour skin.
    Precision,
    /// Saving of each skip (frictionless, elastic, no shear, sampling, specimen reuse).
    Skipping,
}

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// What to measure.
    #[arg(long, value_enum, default_value = "throughput")]
    pub study: Study,
    /// Base scene (default: decks/paper/packing_nu060_r1e-3.toml, nu = 0.60, mu = 0.3, LE shear).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Particle counts (comma separated, 2 ..= 1000000); precision and skipping use the first.
    #[arg(long, default_value = "500,2000,8000,32000")]
    pub n: String,
    /// Thread counts of granshear and MPI process counts of LAMMPS (comma separated, 1 ..= 256).
    #[arg(long, default_value = "1,2")]
    pub threads: String,
    /// Shear steps per measurement (10 ..= 100000000).
    #[arg(long, default_value_t = 2000)]
    pub steps: u64,
    /// Repeat each measurement and keep the fastest (1 ..= 20).
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// LAMMPS MPI process counts (default: the --threads list). MPI ranks busy-wait, so on a
    /// loaded machine 2 ranks can be far slower than 1.
    #[arg(long)]
    pub lammps_procs: Option<String>,
    /// Do not run LAMMPS.
    #[arg(long)]
    pub no_lammps: bool,
    /// Throughput: run only the full-observation LAMMPS deck, not also the lean one (Z,
    /// pressure and kinetic energy at each sampling step).
    #[arg(long)]
    pub no_lean: bool,
    /// Throughput: write the table here (CSV; a Markdown copy next to it with extension .md).
    /// Precision and skipping: the output directory (default reference/perf).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cache of prepared specimens.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Scratch directory for the LAMMPS decks and logs.
    #[arg(long, default_value = "target/bench-work")]
    pub work: PathBuf,
}

pub fn main(a: BenchArgs) -> Result<ExitCode> {
    let scene_path = a.scene.clone().unwrap_or_else(|| PathBuf::from(BASE_SCENE));
    let base = Scene::load(&scene_path)?;
    if !(10..=100_000_000).contains(&a.steps) {
        anyhow::bail!("--steps = {}: allowed 10 ..= 100000000", a.steps);
    }
    if !(1..=20).contains(&a.repeat) {
        anyhow::bail!("--repeat = {}: allowed 1 ..= 20", a.repeat);
    }
    let ns = parse_list("--n", &a.n, 2, 1_000_000)?;
    let threads = parse_list("--threads", &a.threads, 1, 256)?;
    let procs = match &a.lammps_procs {
        Some(p) => parse_list("--lammps-procs", p, 1, 256)?,
        None => threads.clone(),
    };
    let cache = a.cache.clone().unwrap_or_else(default_cache);
    match a.study {
        Study::Throughput => {
            let s = crate::throughput::Settings {
                base: &base,
                ns: &ns,
                threads: &threads,
                procs: &procs,
                steps: a.steps,
                repeat: a.repeat,
                lammps: !a.no_lammps,
                lammps_lean: !a.no_lammps && !a.no_lean,
                cache: &cache,
                work: &a.work,
            };
            eprintln!(
                "throughput: scene {} (nu = {}, mu = {}, rate {}), {} steps, load {:.2}",
                base.name,
                base.preparation.nu,
                base.contact.mu,
                base.shear.rate,
                a.steps,
                crate::common::load_average()
            );
            let rows = crate::throughput::measure(&s)?;
            let md = crate::throughput::to_markdown(&rows);
            println!("{md}");
            if s.lammps {
                println!(
                    "LAMMPS decks (in.granshear, data.granshear) and logs: {}/lammps-n<N>-np<P>/ (full observation){}",
                    a.work.display(),
                    if s.lammps_lean {
                        " and lammps-n<N>-np<P>-lean/ (lean)"
                    } else {
                        ""
                    }
                );
            }
            if let Some(out) = &a.out {
                write_text(out, &crate::throughput::to_csv(&rows))?;
                write_text(&out.with_extension("md"), &md)
                    .with_context(|| format!("writing the Markdown copy of {}", out.display()))?;
                println!(
                    "wrote {} and {}",
                    out.display(),
                    out.with_extension("md").display()
                );
            }
        }
        Study::Precision => {
            let n = ns[0];
            let dir = a
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("reference/perf"));
            eprintln!(
                "work-precision: N = {n} (first of --n), load {:.2}",
                crate::common::load_average()
            );
            let pts = crate::precision::measure(&base, n, !a.no_lammps, &cache, &a.work)?;
            println!("{}", crate::precision::to_markdown(&pts));
            crate::precision::write_all(&pts, &dir)?;
            println!(
                "wrote {}/work_precision.{{csv,md,svg}} and restitution_vs_dt.svg",
                dir.display()
            );
        }
        Study::Skipping => {
            let n = ns[0];
            let dir = a
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("reference/perf"));
            eprintln!(
                "skipping: N = {n} (first of --n), {} steps, load {:.2}",
                a.steps,
                crate::common::load_average()
            );
            let rows = crate::skipping::measure(&base, n, a.steps, a.repeat, &cache)?;
            println!("{}", crate::skipping::to_markdown(&rows, n, a.steps));
            crate::skipping::write_all(&rows, n, a.steps, &dir)?;
            println!("wrote {}/skipping.csv and skipping_table.md", dir.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
