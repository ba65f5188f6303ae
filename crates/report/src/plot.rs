//! A small, generic 2-D plot: curves (lines, points, or both, optionally with vertical error bars)
//! with a legend, linear or logarithmic axes, and labelled reference lines, drawn with plotters to
//! SVG (always) or PNG. Every figure of the report is an [`XyPlot`]; so is the work-precision plot
//! (runtime against error, log-log) that the performance work supplies data for.
//!
//! Logarithmic axes are drawn by plotting log10 of the values on a linear axis and labelling ticks
//! with the original values; non-positive values on a log axis are dropped (and counted in
//! [`XyPlot::dropped_points`]) rather than failing the figure.
//!
//! The plot knows nothing about units: callers put the scaling in the axis labels (every axis of
//! the report is dimensionless, scaled by d, rho_p and k_n; see `granshear_series::Quantity::label`).

use crate::ReportError;
use plotters::prelude::*;
use std::path::Path;

/// How a curve is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    Line,
    Dashed,
    Points,
    LinePoints,
    /// Large diamonds, for singled-out values (critical points, references).
    Diamonds,
}

/// One curve of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend entry; empty for no legend entry.
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// Palette index (see [`PALETTE`]); curves of the same code share a colour across figures.
    pub color: usize,
    /// Optional vertical error bars (y_lo, y_hi), one per point.
    pub y_err: Option<Vec<(f64, f64)>>,
    /// Optional shaded band (y_lo, y_hi), one per point, drawn under the curve (e.g. the range
    /// over seeds about their mean).
    pub band: Option<Vec<(f64, f64)>>,
}

impl Curve {
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        style: Style,
        color: usize,
    ) -> Curve {
        Curve {
            label: label.into(),
            points,
            style,
            color,
            y_err: None,
            band: None,
        }
    }
    pub fn with_errors(mut self, y_err: Vec<(f64, f64)>) -> Curve {
        self.y_err = Some(y_err);
        self
    }
    pub fn with_band(mut self, band: Vec<(f64, f64)>) -> Curve {
        self.band = Some(band);
        self
    }
}

/// A labelled horizontal (y = value) or vertical (x = value) reference line, drawn dashed.
#[derive(Debug, Clone, PartialEq)]
pub enum RefLine {
    Horizontal { y: f64, label: String },
    Vertical { x: f64, label: String },
}

/// Colours, chosen to stay distinguishable for common colour-vision deficiencies (Okabe-Ito).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(120, 120, 120), // grey
    RGBColor(0, 0, 0),       // black
];

/// Where the legend goes inside the plot area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPos {
    #[default]
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

/// A 2-D plot with a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct XyPlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub curves: Vec<Curve>,
    pub ref_lines: Vec<RefLine>,
    /// Fixed axis ranges (in data units); computed from the data when None.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Label only the whole-number x ticks (an x axis that counts, e.g. runs in a history).
    pub x_integer: bool,
    pub width: u32,
    pub height: u32,
    pub legend: LegendPos,
}

impl XyPlot {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> XyPlot {
        XyPlot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_x: false,
            log_y: false,
            curves: Vec::new(),
            ref_lines: Vec::new(),
            x_range: None,
            y_range: None,
            x_integer: false,
            width: 720,
            height: 460,
            legend: LegendPos::UpperRight,
        }
    }
    pub fn log_x(mut self, on: bool) -> XyPlot {
        self.log_x = on;
        self
    }
    pub fn log_y(mut self, on: bool) -> XyPlot {
        self.log_y = on;
        self
    }
    pub fn legend(mut self, pos: LegendPos) -> XyPlot {
        self.legend = pos;
        self
    }
    pub fn curve(mut self, c: Curve) -> XyPlot {
        self.curves.push(c);
        self
    }
    pub fn hline(mut self, y: f64, label: impl Into<String>) -> XyPlot {
        self.ref_lines.push(RefLine::Horizontal {
            y,
            label: label.into(),
        });
        self
    }
    pub fn vline(mut self, x: f64, label: impl Into<String>) -> XyPlot {
        self.ref_lines.push(RefLine::Vertical {
            x,
            label: label.into(),
        });
        self
    }

    fn tx(&self, x: f64) -> Option<f64> {
        tr(x, self.log_x)
    }
    fn ty(&self, y: f64) -> Option<f64> {
        tr(y, self.log_y)
    }

    /// Number of points that cannot be drawn (non-finite, or non-positive on a log axis).
    pub fn dropped_points(&self) -> usize {
        self.curves
            .iter()
            .flat_map(|c| c.points.iter())
            .filter(|(x, y)| self.tx(*x).is_none() || self.ty(*y).is_none())
            .count()
    }

    /// Whether the plot has at least one drawable point.
    pub fn has_data(&self) -> bool {
        self.curves
            .iter()
            .flat_map(|c| c.points.iter())
            .any(|(x, y)| self.tx(*x).is_some() && self.ty(*y).is_some())
    }

    /// Axis ranges in transformed (log10 where logarithmic) units, padded by 5 %.
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        for c in &self.curves {
            for (i, &(x, y)) in c.points.iter().enumerate() {
                if let (Some(a), Some(b)) = (self.tx(x), self.ty(y)) {
                    xs.push(a);
                    ys.push(b);
                    for e in [&c.y_err, &c.band]
                        .into_iter()
                        .filter_map(|e| e.as_ref().and_then(|e| e.get(i)))
                    {
                        ys.extend(self.ty(e.0));
                        ys.extend(self.ty(e.1));
                    }
                }
            }
        }
        for r in &self.ref_lines {
            match r {
                RefLine::Horizontal { y, .. } => ys.extend(self.ty(*y)),
                RefLine::Vertical { x, .. } => xs.extend(self.tx(*x)),
            }
        }
        let span = |v: &[f64], fixed: Option<(f64, f64)>, log: bool| -> (f64, f64) {
            if let Some((a, b)) = fixed {
                if let (Some(a), Some(b)) = (tr(a, log), tr(b, log)) {
                    if b > a {
                        return (a, b);
                    }
                }
            }
            let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            if !lo.is_finite() || !hi.is_finite() {
                return (0.0, 1.0);
            }
            let w = hi - lo;
            let pad = if w > 0.0 {
                0.05 * w
            } else if lo != 0.0 {
                0.05 * lo.abs()
            } else {
                0.5
            };
            (lo - pad, hi + pad)
        };
        (
            span(&xs, self.x_range, self.log_x),
            span(&ys, self.y_range, self.log_y),
        )
    }

    /// Draw onto any plotters backend.
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), ReportError>
    where
        DB::ErrorType: 'static,
    {
        let e = |err: &dyn std::fmt::Display| ReportError::Plot {
            title: self.title.clone(),
            message: err.to_string(),
        };
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(46)
            .y_label_area_size(78)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e(&x))?;
        let log_x = self.log_x;
        let log_y = self.log_y;
        // a tick at zero computed as a rounding residue (-1.4e-17) is labelled 0
        let snap = |v: f64, span: f64, log: bool| {
            if !log && v.abs() < 1e-9 * span {
                0.0
            } else {
                v
            }
        };
        let (xspan, yspan) = (x1 - x0, y1 - y0);
        let x_integer = self.x_integer;
        let fx = move |v: &f64| {
            if x_integer && (*v - v.round()).abs() > 1e-9 {
                String::new()
            } else {
                tick_label(snap(*v, xspan, log_x), log_x)
            }
        };
        let fy = move |v: &f64| tick_label(snap(*v, yspan, log_y), log_y);
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .x_labels(8)
            .y_labels(8)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| e(&x))?;

        let ref_color = RGBColor(90, 90, 90);
        for r in &self.ref_lines {
            let (pts, label) = match r {
                RefLine::Horizontal { y, label } => match self.ty(*y) {
                    Some(y) => (vec![(x0, y), (x1, y)], label),
                    None => continue,
                },
                RefLine::Vertical { x, label } => match self.tx(*x) {
                    Some(x) => (vec![(x, y0), (x, y1)], label),
                    None => continue,
                },
            };
            chart
                .draw_series(DashedLineSeries::new(
                    pts.clone(),
                    6,
                    4,
                    ref_color.stroke_width(1),
                ))
                .map_err(|x| e(&x))?;
            if !label.is_empty() {
                // Label near the far end of the line, inside the plot.
                let (lx, ly) = match r {
                    // above the line, clear of it
                    RefLine::Horizontal { .. } => {
                        (x0 + 0.02 * (x1 - x0), pts[0].1 + 0.045 * (y1 - y0))
                    }
                    RefLine::Vertical { .. } => {
                        (pts[0].0 + 0.01 * (x1 - x0), y1 - 0.06 * (y1 - y0))
                    }
                };
                chart
                    .draw_series(std::iter::once(Text::new(
                        label.clone(),
                        (lx, ly),
                        ("sans-serif", 14).into_font().color(&ref_color),
                    )))
                    .map_err(|x| e(&x))?;
            }
        }

        for c in &self.curves {
            let color = PALETTE[c.color % PALETTE.len()];
            let pts: Vec<(f64, f64)> = c
                .points
                .iter()
                .filter_map(|&(x, y)| Some((self.tx(x)?, self.ty(y)?)))
                .collect();
            if let Some(band) = &c.band {
                let edge: Vec<(f64, f64, f64)> = c
                    .points
                    .iter()
                    .zip(band)
                    .filter_map(|(&(x, _), &(lo, hi))| {
                        Some((self.tx(x)?, self.ty(lo)?, self.ty(hi)?))
                    })
                    .collect();
                if edge.len() >= 2 {
                    let poly: Vec<(f64, f64)> = edge
                        .iter()
                        .map(|&(x, _, hi)| (x, hi))
                        .chain(edge.iter().rev().map(|&(x, lo, _)| (x, lo)))
                        .collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(poly, color.mix(0.2).filled())))
                        .map_err(|x| e(&x))?;
                }
            }
            if let Some(errs) = &c.y_err {
                for (&(x, y), &(lo, hi)) in c.points.iter().zip(errs) {
                    let (Some(px), Some(_)) = (self.tx(x), self.ty(y)) else {
                        continue;
                    };
                    let (Some(plo), Some(phi)) = (self.ty(lo), self.ty(hi)) else {
                        continue;
                    };
                    chart
                        .draw_series(LineSeries::new(
                            vec![(px, plo), (px, phi)],
                            color.stroke_width(1),
                        ))
                        .map_err(|x| e(&x))?;
                }
            }
            let legend_shape = c.style;
            if c.style == Style::LinePoints {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(|x| e(&x))?;
            }
            let anno = match c.style {
                Style::Line | Style::LinePoints => chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                    .map_err(|x| e(&x))?,
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(
                        pts.clone(),
                        8,
                        5,
                        color.stroke_width(2),
                    ))
                    .map_err(|x| e(&x))?,
                Style::Points => chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(|x| e(&x))?,
                Style::Diamonds => chart
                    .draw_series(pts.iter().map(|&p| {
                        EmptyElement::at(p)
                            + Polygon::new(vec![(0, -7), (7, 0), (0, 7), (-7, 0)], color.filled())
                    }))
                    .map_err(|x| e(&x))?,
            };
            if !c.label.is_empty() {
                let a = anno.label(c.label.clone());
                match legend_shape {
                    Style::Points | Style::Diamonds => {
                        a.legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                    }
                    _ => {
                        a.legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    }
                }
            }
        }
        if self.curves.iter().any(|c| !c.label.is_empty()) {
            chart
                .configure_series_labels()
                .position(match self.legend {
                    LegendPos::UpperRight => SeriesLabelPosition::UpperRight,
                    LegendPos::UpperLeft => SeriesLabelPosition::UpperLeft,
                    LegendPos::LowerRight => SeriesLabelPosition::LowerRight,
                    LegendPos::LowerLeft => SeriesLabelPosition::LowerLeft,
                })
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
        Ok(())
    }

    /// Render as an SVG document.
    pub fn to_svg(&self) -> Result<String, ReportError> {
        let mut buf = String::new();
        {
            let root =
                SVGBackend::with_string(&mut buf, (self.width, self.height)).into_drawing_area();
            self.draw(root)?;
        }
        Ok(buf)
    }

    /// Write an SVG file atomically.
    pub fn write_svg(&self, path: &Path) -> Result<(), ReportError> {
        let svg = self.to_svg()?;
        granshear_series::atomic_write(path, svg.as_bytes())?;
        Ok(())
    }

    /// Write a PNG file atomically (needs a system sans-serif font, e.g. Debian fonts-dejavu-core):
    /// drawn into a temporary file beside the target, then renamed over it.
    pub fn write_png(&self, path: &Path) -> Result<(), ReportError> {
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(|e| ReportError::Io {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "plot.png".into());
        let tmp = dir.join(format!(".{}.{}.tmp.png", name, std::process::id()));
        let r = (|| {
            {
                let root = BitMapBackend::new(&tmp, (self.width, self.height)).into_drawing_area();
                self.draw(root)?;
            }
            std::fs::rename(&tmp, path).map_err(|e| ReportError::Io {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
        })();
        if r.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        r
    }
}

fn tr(v: f64, log: bool) -> Option<f64> {
    if !v.is_finite() {
        return None;
    }
    if log {
        if v > 0.0 {
            Some(v.log10())
        } else {
            None
        }
    } else {
        Some(v)
    }
}

/// Tick label of a (transformed) axis value.
fn tick_label(v: f64, log: bool) -> String {
    if log {
        let x = 10f64.powf(v);
        if (v - v.round()).abs() < 1e-9 {
            format!("1e{}", v.round() as i64)
        } else {
            format!("{x:.1e}")
        }
    } else {
        let a = v.abs();
        if a == 0.0 {
            "0".into()
        } else if !(1e-3..1e5).contains(&a) {
            format!("{v:.1e}")
        } else {
            // Enough digits for the tick spacing plotters picks (at most 4 significant).
            let s = format!("{v:.4}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            s.to_string()
        }
    }
}
