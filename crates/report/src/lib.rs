//! **Reports**: the figures and pages a person reads to judge whether the codes agree.
//!
//! * [`plot`]: a generic 2-D plot ([`XyPlot`]: curves with a legend, log axes, reference lines,
//!   error bars) drawn with plotters to SVG or PNG.
//! * [`figures`]: the paper's figures built on it (series against strain with every code overlaid,
//!   sigma/mean against strain, steady Z against nu with the crossing at nu_c, the phase diagram
//!   against mu0 with the fits, p* against Z with the (Z - Z_c)^2 scaling, work-precision).
//! * [`page`]: the [`Report`] model (verdicts with confidence intervals, figures, provenance) and
//!   its writers, `index.html` + `report.md` + `report.json` + `junit.xml`, all written atomically.
//! * [`cli`]: `granshear plot RUN...`, the series figures of any runs without a suite.
//! * [`junit`]: JUnit XML of a report's verdicts (and of the gate's), for CI dashboards.
//!
//! Nothing here runs a simulation or decides a verdict: the suite (`granshear-suite`) does, and
//! hands this crate the numbers. Every quantity plotted is dimensionless, scaled by the particle
//! diameter d, density rho_p and normal stiffness k_n, and every axis label says so.

pub mod cli;
pub mod figures;
pub mod junit;
pub mod page;
pub mod plot;

pub use figures::{CriticalMark, Ensemble, PhasePanel, PhasePoint, SteadyPoint, Trace, WorkPoint};
pub use page::{
    write_report, Figure, ProvenanceRow, Report, Section, Status, Table, Tally, VerdictRow,
};
pub use plot::{Curve, LegendPos, RefLine, Style, XyPlot};

use std::path::PathBuf;

/// Errors of report generation.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("plot `{title}`: {message}")]
    Plot { title: String, message: String },
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error(transparent)]
    Series(#[from] granshear_series::SeriesError),
}
