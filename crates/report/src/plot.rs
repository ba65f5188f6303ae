//! A small, generic 2-D plot: curves (lines, points, or both, optionally with vertical error bars)
//! with a legend, linear or logarithmic axes, and labelled reference lines, drawn with plotters to
//! SVG (always) or PNG. Every figure of the report is an [`XyPlot`]; so is the work-precision plot
//! (runtime against error, log-log) that the performance work supplies data for.
//!
//! Logarithmic axes are drawn by plotting log10 of the values on a linear axis and labelling ticks
//! with the original values; non-positive values on a log axis are dropped (and counted in
//! [`XyPlot::dropped_points`]) rather than failing the figure.
//!
//! The legend is placed where nothing is drawn: the first corner of the plotting area whose box
//! covers no point, segment, error bar, band or reference-line label, else below the axes (see
//! [`LegendPos`] and [`XyPlot::legend_layout`]).
//!
//! The plot knows nothing about units: callers put the scaling in the axis labels (every axis of
//! the report is dimensionless, scaled by d, rho_p and k_n; see `granshear_series::Quantity::label`).

use crate::ReportError;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, LightPoints, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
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

/// Where the legend goes. A corner is a first choice: when the legend box would cover a drawn
/// point, segment, error bar, band or reference-line label there, the first free corner in the
/// order upper right, upper left, lower right, lower left is taken instead (among free corners,
/// the one crossing fewest reference lines); when no corner is free the legend goes below the
/// plot, outside the axes, and the figure grows by its height. [`LegendPos::Auto`] is the upper
/// right as first choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPos {
    #[default]
    Auto,
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
    /// Always below the plot, outside the axes.
    Below,
}

/// A rectangle in pixels of the rendered figure (x to the right, y down, origin top left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl PixelRect {
    fn inflate(&self, by: f64) -> (f64, f64, f64, f64) {
        (
            self.x0 as f64 - by,
            self.y0 as f64 - by,
            self.x1 as f64 + by,
            self.y1 as f64 + by,
        )
    }
}

/// Where the legend of a figure is drawn, as [`XyPlot::legend_layout`] decides it.
#[derive(Debug, Clone, PartialEq)]
pub struct LegendLayout {
    /// The legend box in pixels of the rendered figure.
    pub rect: PixelRect,
    /// The corner taken, or [`LegendPos::Below`].
    pub placed: LegendPos,
    /// Pixels added below the plot to hold the legend (0 when it sits in a corner).
    pub extra_height: u32,
    /// Height of one legend row in pixels.
    row: i32,
}

/// Something drawn on the plot, in pixels, that a legend must not cover.
#[derive(Debug, Clone, PartialEq)]
enum Shape {
    /// A segment with its half stroke width.
    Seg((f64, f64), (f64, f64), f64),
    /// A marker: centre and radius.
    Disc((f64, f64), f64),
    /// A filled polygon (a band).
    Poly(Vec<(f64, f64)>),
    /// A text box.
    Rect(PixelRect),
}

impl Shape {
    fn hits(&self, r: &PixelRect) -> bool {
        match self {
            Shape::Seg(a, b, hw) => seg_hits_rect(*a, *b, r.inflate(*hw)),
            Shape::Disc(c, rad) => {
                let (x0, y0, x1, y1) = r.inflate(*rad);
                c.0 >= x0 && c.0 <= x1 && c.1 >= y0 && c.1 <= y1
            }
            Shape::Poly(v) => {
                let b = r.inflate(0.0);
                let centre = ((b.0 + b.2) / 2.0, (b.1 + b.3) / 2.0);
                v.iter()
                    .zip(v.iter().cycle().skip(1))
                    .any(|(p, q)| seg_hits_rect(*p, *q, b))
                    || point_in_poly(centre, v)
            }
            Shape::Rect(o) => o.x0 <= r.x1 && r.x0 <= o.x1 && o.y0 <= r.y1 && r.y0 <= o.y1,
        }
    }
}

/// Whether the segment a-b meets the closed box (x0, y0, x1, y1) (Liang-Barsky clipping).
fn seg_hits_rect(a: (f64, f64), b: (f64, f64), (x0, y0, x1, y1): (f64, f64, f64, f64)) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                if t > t1 {
                    return false;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return false;
                }
                t1 = t1.min(t);
            }
        }
    }
    true
}

/// Even-odd rule.
fn point_in_poly(p: (f64, f64), v: &[(f64, f64)]) -> bool {
    let mut inside = false;
    for (a, b) in v.iter().zip(v.iter().cycle().skip(1)) {
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1) {
            inside = !inside;
        }
    }
    inside
}

const LEGEND_FONT: (&str, u32) = ("sans-serif", 14);
const LEGEND_PAD: i32 = 8;
const LEGEND_SWATCH: i32 = 26;
/// Gap between the legend box and the edges of the plotting area.
const LEGEND_INSET: i32 = 8;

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
            legend: LegendPos::Auto,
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

    /// The drawable points of a curve's band as (x, y_lo, y_hi) in transformed axis units.
    fn band_edge(&self, c: &Curve, band: &[(f64, f64)]) -> Vec<(f64, f64, f64)> {
        c.points
            .iter()
            .zip(band)
            .filter_map(|(&(x, _), &(lo, hi))| Some((self.tx(x)?, self.ty(lo)?, self.ty(hi)?)))
            .collect()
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

    /// The chart on `area` (the figure without any legend strip): caption, margins and axes
    /// ranges; nothing of the data is drawn yet.
    #[allow(clippy::type_complexity)]
    fn chart_on<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<ChartContext<'a, DB, Cartesian2d<Axis, Axis>>, ReportError>
    where
        DB::ErrorType: 'static,
    {
        let ((x0, x1), (y0, y1)) = self.ranges();
        ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(46)
            .y_label_area_size(78)
            .build_cartesian_2d(axis(x0, x1, self.log_x), axis(y0, y1, self.log_y))
            .map_err(|x| self.err(&x))
    }

    fn err(&self, err: &dyn std::fmt::Display) -> ReportError {
        ReportError::Plot {
            title: self.title.clone(),
            message: err.to_string(),
        }
    }

    /// Where a reference line's label is anchored (its top left), in transformed data units.
    fn ref_label_at(&self, r: &RefLine) -> Option<(f64, f64)> {
        let ((x0, x1), (y0, y1)) = self.ranges();
        match r {
            // above the line, clear of it, near its left end
            RefLine::Horizontal { y, .. } => {
                Some((x0 + 0.02 * (x1 - x0), self.ty(*y)? + 0.045 * (y1 - y0)))
            }
            // beside the line, near its top
            RefLine::Vertical { x, .. } => {
                Some((self.tx(*x)? + 0.01 * (x1 - x0), y1 - 0.06 * (y1 - y0)))
            }
        }
    }

    /// What is drawn on the plot, in pixels: the data (points, segments, error bars, bands) and
    /// the reference-line labels, which a legend must not cover, and the reference lines, which
    /// it should avoid when it can.
    fn drawn_shapes<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        chart: &ChartContext<DB, Cartesian2d<Axis, Axis>>,
    ) -> (Vec<Shape>, Vec<Shape>) {
        let px = |x: f64, y: f64| {
            let (a, b) = chart.backend_coord(&(x, y));
            (a as f64, b as f64)
        };
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut hard = Vec::new();
        let mut soft = Vec::new();
        for c in &self.curves {
            let pts: Vec<(f64, f64)> = c
                .points
                .iter()
                .filter_map(|&(x, y)| Some(px(self.tx(x)?, self.ty(y)?)))
                .collect();
            match c.style {
                Style::Line | Style::Dashed => {}
                Style::Points | Style::LinePoints => {
                    hard.extend(pts.iter().map(|&p| Shape::Disc(p, 4.0)));
                }
                Style::Diamonds => hard.extend(pts.iter().map(|&p| Shape::Disc(p, 8.0))),
            }
            if matches!(c.style, Style::Line | Style::Dashed | Style::LinePoints) {
                hard.extend(pts.windows(2).map(|w| Shape::Seg(w[0], w[1], 1.5)));
                if pts.len() == 1 {
                    hard.push(Shape::Disc(pts[0], 1.5));
                }
            }
            for (i, &(x, y)) in c.points.iter().enumerate() {
                let (Some(tx), Some(_)) = (self.tx(x), self.ty(y)) else {
                    continue;
                };
                if let Some(&(lo, hi)) = c.y_err.as_ref().and_then(|e| e.get(i)) {
                    if let (Some(lo), Some(hi)) = (self.ty(lo), self.ty(hi)) {
                        hard.push(Shape::Seg(px(tx, lo), px(tx, hi), 1.0));
                    }
                }
            }
            if let Some(band) = &c.band {
                let edge = self.band_edge(c, band);
                if edge.len() >= 2 {
                    hard.push(Shape::Poly(
                        edge.iter()
                            .map(|&(x, _, hi)| px(x, hi))
                            .chain(edge.iter().rev().map(|&(x, lo, _)| px(x, lo)))
                            .collect(),
                    ));
                }
            }
        }
        for r in &self.ref_lines {
            let (a, b, label) = match r {
                RefLine::Horizontal { y, label } => match self.ty(*y) {
                    Some(y) => (px(x0, y), px(x1, y), label),
                    None => continue,
                },
                RefLine::Vertical { x, label } => match self.tx(*x) {
                    Some(x) => (px(x, y0), px(x, y1), label),
                    None => continue,
                },
            };
            soft.push(Shape::Seg(a, b, 1.0));
            if let (false, Some((lx, ly))) = (label.is_empty(), self.ref_label_at(r)) {
                let (w, h) = area
                    .estimate_text_size(label, &("sans-serif", 14).into_font().into())
                    .unwrap_or((7 * label.len() as u32, 14));
                let (ax, ay) = chart.backend_coord(&(lx, ly));
                hard.push(Shape::Rect(PixelRect {
                    x0: ax,
                    y0: ay,
                    x1: ax + w as i32,
                    y1: ay + h as i32,
                }));
            }
        }
        (hard, soft)
    }

    /// Where the legend goes (None when no curve has a label): the first corner, in the order of
    /// [`LegendPos`], whose box covers no drawn data, else below the plot.
    pub fn legend_layout(&self) -> Result<Option<LegendLayout>, ReportError> {
        let labels: Vec<&str> = self
            .curves
            .iter()
            .filter(|c| !c.label.is_empty())
            .map(|c| c.label.as_str())
            .collect();
        if labels.is_empty() {
            return Ok(None);
        }
        let mut buf = String::new();
        let root = SVGBackend::with_string(&mut buf, (self.width, self.height)).into_drawing_area();
        let font: TextStyle = LEGEND_FONT.into_font().into();
        let mut text_w = 0i32;
        let mut text_h = 14i32;
        for l in &labels {
            let (w, h) = root
                .estimate_text_size(l, &font)
                .unwrap_or((7 * l.len() as u32, 14));
            text_w = text_w.max(w as i32);
            text_h = text_h.max(h as i32);
        }
        let row = text_h + 6;
        let bw = LEGEND_PAD + LEGEND_SWATCH + LEGEND_PAD + text_w + LEGEND_PAD;
        let bh = 2 * LEGEND_PAD + row * labels.len() as i32 - 6;
        let chart = self.chart_on(&root)?;
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let (hard, soft) = self.drawn_shapes(&root, &chart);
        let corner = |pos: LegendPos| {
            let (left, top) = match pos {
                LegendPos::UpperLeft => (true, true),
                LegendPos::LowerRight => (false, false),
                LegendPos::LowerLeft => (true, false),
                _ => (false, true),
            };
            let x0 = if left {
                xr.start + LEGEND_INSET
            } else {
                xr.end - LEGEND_INSET - bw
            };
            let y0 = if top {
                yr.start + LEGEND_INSET
            } else {
                yr.end - LEGEND_INSET - bh
            };
            PixelRect {
                x0,
                y0,
                x1: x0 + bw,
                y1: y0 + bh,
            }
        };
        let order = [
            LegendPos::UpperRight,
            LegendPos::UpperLeft,
            LegendPos::LowerRight,
            LegendPos::LowerLeft,
        ];
        let fits = bw + 2 * LEGEND_INSET <= xr.end - xr.start
            && bh + 2 * LEGEND_INSET <= yr.end - yr.start;
        let mut best: Option<(usize, usize, LegendPos, PixelRect)> = None;
        if self.legend != LegendPos::Below && fits {
            let first = match self.legend {
                LegendPos::Auto => LegendPos::UpperRight,
                p => p,
            };
            let prefs = std::iter::once(first).chain(order.into_iter().filter(|p| *p != first));
            for (rank, pos) in prefs.enumerate() {
                let r = corner(pos);
                if hard.iter().any(|s| s.hits(&r)) {
                    continue;
                }
                let crossed = soft.iter().filter(|s| s.hits(&r)).count();
                if best.is_none_or(|b| (crossed, rank) < (b.0, b.1)) {
                    best = Some((crossed, rank, pos, r));
                }
            }
        }
        Ok(Some(match best {
            Some((_, _, placed, rect)) => LegendLayout {
                rect,
                placed,
                extra_height: 0,
                row,
            },
            None => {
                let y0 = self.height as i32 + 2;
                LegendLayout {
                    rect: PixelRect {
                        x0: xr.start,
                        y0,
                        x1: xr.start + bw,
                        y1: y0 + bh,
                    },
                    placed: LegendPos::Below,
                    extra_height: (bh + 2 + LEGEND_INSET) as u32,
                    row,
                }
            }
        }))
    }

    /// Draw onto any plotters backend: `root` is the whole figure, `self.height` plus the
    /// legend's extra height.
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
        legend: Option<&LegendLayout>,
    ) -> Result<(), ReportError>
    where
        DB::ErrorType: 'static,
    {
        let e = |err: &dyn std::fmt::Display| self.err(err);
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let area = match legend {
            Some(l) if l.extra_height > 0 => root.split_vertically(self.height).0,
            _ => root.clone(),
        };
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = self.chart_on(&area)?;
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
            if let (false, Some(at)) = (label.is_empty(), self.ref_label_at(r)) {
                chart
                    .draw_series(std::iter::once(Text::new(
                        label.clone(),
                        at,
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
                let edge = self.band_edge(c, band);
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
            if c.style == Style::LinePoints {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(|x| e(&x))?;
            }
            match c.style {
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
        }
        if let Some(l) = legend {
            self.draw_legend(&root, l).map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
        Ok(())
    }

    /// The legend box of `l` with one row (swatch and label) per labelled curve.
    fn draw_legend<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
        l: &LegendLayout,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let r = l.rect;
        root.draw(&Rectangle::new(
            [(r.x0, r.y0), (r.x1, r.y1)],
            WHITE.mix(0.9).filled(),
        ))?;
        root.draw(&Rectangle::new(
            [(r.x0, r.y0), (r.x1, r.y1)],
            RGBColor(180, 180, 180).stroke_width(1),
        ))?;
        let font = LEGEND_FONT
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (i, c) in self
            .curves
            .iter()
            .filter(|c| !c.label.is_empty())
            .enumerate()
        {
            let color = PALETTE[c.color % PALETTE.len()];
            let y = r.y0 + LEGEND_PAD + i as i32 * l.row + (l.row - 6) / 2;
            let (sx, ex) = (r.x0 + LEGEND_PAD, r.x0 + LEGEND_PAD + LEGEND_SWATCH);
            let mid = (sx + ex) / 2;
            if c.band.is_some() {
                root.draw(&Rectangle::new(
                    [(sx, y - 6), (ex, y + 6)],
                    color.mix(0.2).filled(),
                ))?;
            }
            match c.style {
                Style::Line | Style::LinePoints => root.draw(&PathElement::new(
                    vec![(sx, y), (ex, y)],
                    color.stroke_width(2),
                ))?,
                Style::Dashed => {
                    for k in 0..3 {
                        let a = sx + k * 10;
                        root.draw(&PathElement::new(
                            vec![(a, y), ((a + 6).min(ex), y)],
                            color.stroke_width(2),
                        ))?;
                    }
                }
                Style::Points => root.draw(&Circle::new((mid, y), 4, color.filled()))?,
                Style::Diamonds => root.draw(&Polygon::new(
                    vec![(mid, y - 6), (mid + 6, y), (mid, y + 6), (mid - 6, y)],
                    color.filled(),
                ))?,
            }
            if c.style == Style::LinePoints {
                root.draw(&Circle::new((mid, y), 3, color.filled()))?;
            }
            root.draw(&Text::new(
                c.label.clone(),
                (ex + LEGEND_PAD, y),
                font.clone(),
            ))?;
        }
        Ok(())
    }

    /// Render as an SVG document.
    pub fn to_svg(&self) -> Result<String, ReportError> {
        let legend = self.legend_layout()?;
        let h = self.height + legend.as_ref().map_or(0, |l| l.extra_height);
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, (self.width, h)).into_drawing_area();
            self.draw(root, legend.as_ref())?;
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
                let legend = self.legend_layout()?;
                let h = self.height + legend.as_ref().map_or(0, |l| l.extra_height);
                let root = BitMapBackend::new(&tmp, (self.width, h)).into_drawing_area();
                self.draw(root, legend.as_ref())?;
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

/// A linear axis (in transformed units: log10 on a logarithmic one) with its ticks: plotters'
/// own on a linear axis, those of [`log_ticks`] on a logarithmic one.
#[derive(Clone)]
struct Axis {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for Axis {
    type ValueType = f64;
    // the labels are the plot's own formatters
    type FormatOption = DefaultFormatting;
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(v, limit)
    }
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }
}

fn axis(lo: f64, hi: f64, log: bool) -> Axis {
    let inner: RangedCoordf64 = (lo..hi).into();
    let (bold, light) = if log {
        log_ticks(lo, hi)
    } else {
        (
            inner.key_points(8),
            inner.key_points(LightPoints::new(8, 80)),
        )
    };
    Axis { inner, bold, light }
}

/// Ticks of a log axis spanning log10 values lo..hi, as log10 values: (labelled, grid). The
/// labelled ticks are round numbers: the decades when there are at least 3 (every other one
/// past 8), else 1, 2, 5 times a power of ten when that gives at least 4, else 1..9 times one
/// when that gives 3 to 10, and over less than a factor ~3 the round numbers of a linear axis
/// of the same span. The grid is 1..9 times the
/// powers of ten.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (k0, k1) = (lo.floor() as i32 - 1, hi.ceil() as i32 + 1);
    let at = |ms: &[f64]| -> Vec<f64> {
        (k0..=k1)
            .flat_map(|k| ms.iter().map(move |m| m.log10() + k as f64))
            .filter(|v| *v >= lo - 1e-12 && *v <= hi + 1e-12)
            .collect()
    };
    let grid = at(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    let decades = at(&[1.0]);
    let bold = if decades.len() >= 3 {
        let step = decades.len().div_ceil(8);
        decades.into_iter().step_by(step).collect()
    } else if let Some(b) = Some(at(&[1.0, 2.0, 5.0])).filter(|b| b.len() >= 4) {
        b
    } else if (3..=10).contains(&grid.len()) {
        grid.clone()
    } else if let Some(b) = Some(at(&[1.0, 2.0, 5.0])).filter(|b| b.len() >= 3) {
        b
    } else {
        let lin: RangedCoordf64 = (10f64.powf(lo)..10f64.powf(hi)).into();
        lin.key_points(6)
            .into_iter()
            .filter(|v| *v > 0.0)
            .map(f64::log10)
            .collect()
    };
    (bold, grid)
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
            // mantissa with up to 3 significant digits, trailing zeros dropped: 2e-3, 1.35e-2
            let s = format!("{x:.2e}");
            let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            format!("{m}e{e}")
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Segments (a, b) and discs (centre, radius), in pixels.
    type Drawn = (Vec<((f64, f64), (f64, f64))>, Vec<((f64, f64), f64)>);

    /// Every drawn element of the SVG in colour `hex`: polyline and polygon vertices (as
    /// segments) and circle centres with their radius.
    fn drawn_in(svg: &str, hex: &str) -> Drawn {
        let attr = |tag: &str, name: &str| -> Option<String> {
            let k = format!(" {name}=\"");
            let i = tag.find(&k)? + k.len();
            Some(tag[i..i + tag[i..].find('"')?].to_string())
        };
        let mut segs = Vec::new();
        let mut discs = Vec::new();
        for tag in svg.split('<').filter(|t| t.contains(hex)) {
            if tag.starts_with("polyline") || tag.starts_with("polygon") {
                let pts: Vec<(f64, f64)> = attr(tag, "points")
                    .unwrap()
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect();
                let closed = tag.starts_with("polygon");
                for w in pts.windows(2) {
                    segs.push((w[0], w[1]));
                }
                if closed && pts.len() > 2 {
                    segs.push((pts[pts.len() - 1], pts[0]));
                }
                if pts.len() == 1 {
                    segs.push((pts[0], pts[0]));
                }
            } else if tag.starts_with("circle") {
                let f = |n| attr(tag, n).unwrap().parse::<f64>().unwrap();
                discs.push(((f("cx"), f("cy")), f("r")));
            }
        }
        (segs, discs)
    }

    /// What the SVG draws before the legend box `l` (the legend, drawn last, has its own
    /// swatches).
    fn before_legend<'a>(svg: &'a str, l: &PixelRect) -> &'a str {
        let legend = format!("<rect x=\"{}\" y=\"{}\"", l.x0, l.y0);
        &svg[..svg.find(&legend).expect("the legend box is drawn")]
    }

    /// The SVG's data (colour `hex`) that reaches into `r`, counting stroke widths.
    fn covered(data: &str, hex: &str, r: &PixelRect) -> usize {
        let (segs, discs) = drawn_in(data, hex);
        segs.iter()
            .filter(|(a, b)| seg_hits_rect(*a, *b, r.inflate(1.5)))
            .count()
            + discs
                .iter()
                .filter(|(c, rad)| Shape::Disc(*c, *rad).hits(r))
                .count()
    }

    /// A trend of a critical Z_c over three runs, rising into the upper right corner.
    fn rising_trend() -> XyPlot {
        let mut p = XyPlot::new("Z_c trend", "run", "Z_c (dimensionless)").curve(
            Curve::new(
                "measured, with interval",
                vec![(1.0, 4.40), (2.0, 4.55), (3.0, 4.95)],
                Style::LinePoints,
                0,
            )
            .with_errors(vec![(4.30, 4.50), (4.45, 4.65), (4.85, 5.05)]),
        );
        p.x_range = Some((0.5, 3.5));
        p.x_integer = true;
        p
    }

    #[test]
    fn legend_leaves_an_occupied_upper_right_corner() {
        let p = rising_trend();
        let blue = "#0072B2";
        // the box the legend would have in the upper right does cover the line's end there
        let l = p.legend_layout().unwrap().unwrap();
        let (w, h) = (l.rect.x1 - l.rect.x0, l.rect.y1 - l.rect.y0);
        let svg = p.to_svg().unwrap();
        let data = before_legend(&svg, &l.rect);
        let ur = {
            let (xr, yr) = {
                let mut buf = String::new();
                let root =
                    SVGBackend::with_string(&mut buf, (p.width, p.height)).into_drawing_area();
                let chart = p.chart_on(&root).unwrap();
                chart.plotting_area().get_pixel_range()
            };
            PixelRect {
                x0: xr.end - LEGEND_INSET - w,
                y0: yr.start + LEGEND_INSET,
                x1: xr.end - LEGEND_INSET,
                y1: yr.start + LEGEND_INSET + h,
            }
        };
        assert!(
            covered(data, blue, &ur) > 0,
            "test case: upper right must be occupied"
        );
        assert_ne!(l.placed, LegendPos::UpperRight);
        assert_eq!(l.extra_height, 0, "a free corner exists: {l:?}");
        assert_eq!(
            covered(data, blue, &l.rect),
            0,
            "legend {l:?} covers the data"
        );
        // the legend box is drawn where the layout says
        assert!(svg.contains(&format!(
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"",
            l.rect.x0, l.rect.y0, w, h
        )));
    }

    #[test]
    fn legend_goes_below_when_every_corner_is_occupied() {
        // an X across the whole plot and a band over all of it: no corner is free
        let mut p = XyPlot::new("crowded", "x", "y")
            .curve(Curve::new(
                "rising",
                vec![(0.0, 0.0), (1.0, 1.0)],
                Style::Line,
                0,
            ))
            .curve(
                Curve::new("falling", vec![(0.0, 1.0), (1.0, 0.0)], Style::Line, 1)
                    .with_band(vec![(0.0, 1.0), (0.0, 1.0)]),
            );
        p.y_range = Some((0.0, 1.0));
        p.x_range = Some((0.0, 1.0));
        let l = p.legend_layout().unwrap().unwrap();
        assert_eq!(l.placed, LegendPos::Below);
        assert!(l.extra_height > 0);
        assert!(l.rect.y0 >= p.height as i32, "{l:?}");
        let svg = p.to_svg().unwrap();
        assert!(svg.contains(&format!("height=\"{}\"", p.height + l.extra_height)));
        let data = before_legend(&svg, &l.rect);
        for hex in ["#0072B2", "#D55E00"] {
            assert!(!drawn_in(data, hex).0.is_empty());
            assert_eq!(covered(data, hex, &l.rect), 0);
        }
    }

    #[test]
    fn a_free_first_choice_is_kept() {
        let p = rising_trend().legend(LegendPos::LowerRight);
        assert_eq!(
            p.legend_layout().unwrap().unwrap().placed,
            LegendPos::LowerRight
        );
        let none =
            XyPlot::new("t", "x", "y").curve(Curve::new("", vec![(0.0, 1.0)], Style::Line, 0));
        assert!(none.legend_layout().unwrap().is_none());
    }

    #[test]
    fn log_ticks_are_round_numbers() {
        let labels = |lo: f64, hi: f64| -> Vec<String> {
            log_ticks(lo.log10(), hi.log10())
                .0
                .iter()
                .map(|v| tick_label(*v, true))
                .collect()
        };
        // four decades: the decades
        assert_eq!(labels(3e-7, 2e-3), ["1e-6", "1e-5", "1e-4", "1e-3"]);
        // a factor 40: 1, 2, 5 times powers of ten
        assert_eq!(
            labels(4e-3, 1.6e-1),
            ["5e-3", "1e-2", "2e-2", "5e-2", "1e-1"]
        );
        // a factor 6: 1..9 times a power of ten, not 10^(k/10)
        assert_eq!(
            labels(3.6e-3, 2.1e-2),
            ["4e-3", "5e-3", "6e-3", "7e-3", "8e-3", "9e-3", "1e-2", "2e-2"]
        );
        // a factor 4: the same
        assert_eq!(
            labels(4e-3, 1.7e-2),
            ["4e-3", "5e-3", "6e-3", "7e-3", "8e-3", "9e-3", "1e-2"]
        );
        // a factor 1.3: the round numbers of a linear axis
        let l = labels(1.25e-2, 1.62e-2);
        assert!(l.len() >= 3, "{l:?}");
        for t in &l {
            let m: f64 = t.split('e').next().unwrap().parse().unwrap();
            assert!(
                ((m * 100.0).round() - m * 100.0).abs() < 1e-6,
                "{t} is not round"
            );
        }
    }
}
