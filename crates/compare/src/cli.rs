//! Command-line front ends of this crate: `granshear compare` ([`compare`]) and
//! `granshear critical` ([`critical`]). Exit codes: 0 agree / within tolerance, 1 differ,
//! inconclusive or outside tolerance, 2 unusable input (returned as an error to the root, which
//! prints `error: ...` and exits 2).

/// `granshear compare`.
pub mod compare {
    use crate::{
        check_complete, check_independence, compare_runs, read_runs, CompareError, CompareOptions,
        Tolerances,
    };
    use std::path::PathBuf;
    use std::process::ExitCode;

    /// Compare two runs (or two seed ensembles) of one scene: transient bands, solidification
    /// onset, and TOST equivalence of steady-state means. Exit 0 agree, 1 differ or inconclusive,
    /// 2 unusable input.
    #[derive(Debug, clap::Args)]
    pub struct CompareArgs {
        /// Two inputs A and B (run directories or series.csv files); or use --a / --b.
        pub paths: Vec<PathBuf>,
        /// Runs of side A (several = an ensemble of seeds).
        #[arg(long = "a", num_args = 1.., value_name = "RUN")]
        pub a: Vec<PathBuf>,
        /// Runs of side B.
        #[arg(long = "b", num_args = 1.., value_name = "RUN")]
        pub b: Vec<PathBuf>,
        /// Tolerances file (default: the embedded reference/tolerances.toml).
        #[arg(long)]
        pub tolerances: Option<PathBuf>,
        /// Print the comparison as JSON instead of a table.
        #[arg(long)]
        pub json: bool,
        /// Strain window for resampling onto common windows.
        #[arg(long, default_value_t = 0.01)]
        pub window: f64,
        /// Critical coordination number for the onset (default: the tolerances' onset.zc).
        #[arg(long)]
        pub zc: Option<f64>,
        /// Compare series whose run.json says complete = false, or that have no run.json; each
        /// such run is named in a note of the output.
        #[arg(long)]
        pub allow_incomplete: bool,
        /// Where the steady state starts: `per-run` (each run from its own MSER-5 truncation),
        /// `common` (the largest truncation over all runs), or a strain (e.g. `0.5`: every run
        /// from that accumulated strain, MSER-5 only checks the rest is steady).
        #[arg(long, default_value = "per-run", value_parser = parse_steady_start)]
        pub steady_start: crate::SteadyStart,
    }

    pub fn parse_steady_start(s: &str) -> Result<crate::SteadyStart, String> {
        match s {
            "per-run" => Ok(crate::SteadyStart::PerRun),
            "common" => Ok(crate::SteadyStart::Common),
            x => match x.parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(crate::SteadyStart::From(v)),
                _ => Err(format!(
                    "--steady-start = {x:?}: allowed values are per-run, common, or a strain >= 0"
                )),
            },
        }
    }

    pub fn main(args: CompareArgs) -> anyhow::Result<ExitCode> {
        let (pa, pb) = match (args.paths.len(), args.a.is_empty(), args.b.is_empty()) {
            (2, true, true) => (vec![args.paths[0].clone()], vec![args.paths[1].clone()]),
            (0, false, false) => (args.a.clone(), args.b.clone()),
            (n, _, _) => {
                return Err(CompareError::Input(format!(
                    "give exactly two inputs `A B`, or `--a RUN... --b RUN...` (got {n} positional, {} after --a, {} after --b)",
                    args.a.len(),
                    args.b.len()
                ))
                .into())
            }
        };
        let tol = match &args.tolerances {
            Some(p) => Tolerances::load(p)?,
            None => Tolerances::default(),
        };
        let label = |p: &[PathBuf]| {
            if p.len() == 1 {
                p[0].display().to_string()
            } else {
                format!("{} runs", p.len())
            }
        };
        let opts = CompareOptions {
            window: args.window,
            zc: args.zc,
            allow_incomplete: args.allow_incomplete,
            label_a: label(&pa),
            label_b: label(&pb),
            steady_start: args.steady_start,
            ..CompareOptions::default()
        };
        if let Some(z) = args.zc {
            if !(z.is_finite() && z > 0.0 && z < 12.0) {
                return Err(
                    CompareError::Input(format!("--zc = {z}: allowed range is (0, 12)")).into(),
                );
            }
        }
        let a = read_runs(&pa)?;
        let b = read_runs(&pb)?;
        let mut notes = check_complete(&a, args.allow_incomplete, false)?;
        notes.extend(check_complete(&b, args.allow_incomplete, false)?);
        notes.extend(check_independence(&[
            ("side A", &pa, &a),
            ("side B", &pb, &b),
        ])?);
        let mut c = compare_runs(&a, &b, &tol, &opts)?;
        c.notes.extend(notes);
        if args.json {
            println!("{}", serde_json::to_string_pretty(&c)?);
        } else {
            print!("{}", c.render_text());
        }
        Ok(if c.agree() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}

/// `granshear critical`.
pub mod critical {
    use crate::{check_complete, check_independence, critical_point, read_runs, CriticalReference};
    use std::path::PathBuf;
    use std::process::ExitCode;

    /// Critical point (nu_c, Z_c) from steady states of a sweep over nu at two or more shear
    /// rates, with bootstrap CIs, fluid/solid classes and the solid-regime p* ~ (Z - Zc)^2 fit.
    /// Exit 0 within the reference tolerances, 1 outside, 2 unusable input.
    #[derive(Debug, clap::Args)]
    pub struct CriticalArgs {
        /// Run directories (or series.csv files with a run.json beside them).
        #[arg(required = true)]
        pub runs: Vec<PathBuf>,
        /// Reference file (default: the embedded reference/critical.toml).
        #[arg(long)]
        pub reference: Option<PathBuf>,
        /// Print the result as JSON instead of text.
        #[arg(long)]
        pub json: bool,
        /// Use runs whose run.json says complete = false; each is named in a note of the output.
        #[arg(long)]
        pub allow_incomplete: bool,
        /// The same sweep by a second code (best on the same specimens: the difference is then
        /// paired by specimen): prints both critical points and their difference RUNS - VS,
        /// judged against `reference/critical.toml [code_difference]`; exit 0 only when both codes
        /// pass and the difference lies inside its margins.
        #[arg(long, num_args = 1.., value_name = "RUN")]
        pub vs: Vec<PathBuf>,
    }

    pub fn main(args: CriticalArgs) -> anyhow::Result<ExitCode> {
        if !args.vs.is_empty() {
            return main_vs(args);
        }
        let reference = match &args.reference {
            Some(p) => CriticalReference::load(p)?,
            None => CriticalReference::default(),
        };
        let runs = read_runs(&args.runs)?;
        let mut notes = check_complete(&runs, args.allow_incomplete, true)?;
        notes.extend(check_independence(&[("the sweep", &args.runs, &runs)])?);
        let mut r = critical_point(&runs, &reference)?;
        r.notes.extend(notes);
        if args.json {
            println!("{}", serde_json::to_string_pretty(&r)?);
        } else {
            print!("{}", r.render_text());
        }
        Ok(if r.pass() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }

    fn main_vs(args: CriticalArgs) -> anyhow::Result<ExitCode> {
        let reference = match &args.reference {
            Some(p) => CriticalReference::load(p)?,
            None => CriticalReference::default(),
        };
        let a = read_runs(&args.runs)?;
        let b = read_runs(&args.vs)?;
        let mut notes = check_complete(&a, args.allow_incomplete, true)?;
        notes.extend(check_complete(&b, args.allow_incomplete, true)?);
        notes.extend(check_independence(&[
            ("the sweep", &args.runs, &a),
            ("the --vs sweep", &args.vs, &b),
        ])?);
        let mut d = crate::critical_difference(&a, &b, &reference, &reference.code_difference)?;
        d.notes.extend(notes);
        if args.json {
            println!("{}", serde_json::to_string_pretty(&d)?);
        } else {
            println!("== RUNS");
            print!("{}", d.a.render_text());
            println!("== --vs");
            print!("{}", d.b.render_text());
            println!("==");
            print!("{}", d.render_text("RUNS", "--vs"));
        }
        let ok = d.a.pass() && d.b.pass() && d.result_word() == "PASS";
        Ok(if ok {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}
