//! Crossing of curves by local straight lines, free of the grid's placement: each curve y(x) is
//! given as scattered points (several may share an x), fitted by ordinary least squares over
//! the points whose x lies within a half-width of the current estimate (the 3 nearest distinct
//! x when fewer lie inside); the estimate x is where the lines run closest together (least
//! squared spread of their values: the intersection for two lines, the pairwise intersections
//! weighted by their squared slope differences for more) and y the mean of the lines there,
//! repeated from a start until x moves
//! by less than 1e-9 (at most 50 times). Refining the grid adds points to the same fits instead
//! of moving the estimate to another pair of grid points.

/// A least-squares line y = a + b x over `idx` (indices into the curve's points).
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub a: f64,
    pub b: f64,
    pub idx: Vec<usize>,
    /// Leverage of each point of `idx`: 1/n + (x - mean x)^2 / Sxx.
    pub leverage: Vec<f64>,
}

/// Indices of the points of `pts` in the window around `x0` (see the module docs).
pub fn window(pts: &[(f64, f64)], x0: f64, half_width: f64) -> Vec<usize> {
    let mut xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let inside = xs
        .iter()
        .filter(|&&x| (x - x0).abs() <= half_width + 1e-12)
        .count();
    let keep: Vec<f64> = if inside >= 3 {
        xs.into_iter()
            .filter(|&x| (x - x0).abs() <= half_width + 1e-12)
            .collect()
    } else {
        xs.sort_by(|a, b| (a - x0).abs().total_cmp(&(b - x0).abs()));
        xs.truncate(3);
        xs
    };
    (0..pts.len())
        .filter(|&i| keep.iter().any(|&x| (pts[i].0 - x).abs() < 1e-12))
        .collect()
}

/// Least-squares line through `pts[idx]`; `None` with fewer than 2 distinct x.
pub fn fit(pts: &[(f64, f64)], idx: Vec<usize>) -> Option<Line> {
    let n = idx.len() as f64;
    let mx = idx.iter().map(|&i| pts[i].0).sum::<f64>() / n;
    let my = idx.iter().map(|&i| pts[i].1).sum::<f64>() / n;
    let sxx: f64 = idx.iter().map(|&i| (pts[i].0 - mx).powi(2)).sum();
    let sxy: f64 = idx.iter().map(|&i| (pts[i].0 - mx) * (pts[i].1 - my)).sum();
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let leverage = idx
        .iter()
        .map(|&i| 1.0 / n + (pts[i].0 - mx).powi(2) / sxx)
        .collect();
    Some(Line {
        a: my - b * mx,
        b,
        idx,
        leverage,
    })
}

/// The x where the lines run closest together, x = argmin sum_i (y_i(x) - mean y(x))^2 =
/// -sum (a_i - mean a)(b_i - mean b) / sum (b_i - mean b)^2, and the mean of the lines there.
/// For two lines this is their intersection; for more it is the mean of the pairwise
/// intersections weighted by the squared slope differences, so a pair of nearly parallel lines
/// (rates whose curves run together) cannot throw the estimate far away. `None` when every line
/// has the same slope.
pub fn intersect(lines: &[Line]) -> Option<(f64, f64)> {
    if lines.len() < 2 {
        return None;
    }
    let n = lines.len() as f64;
    let ma = lines.iter().map(|l| l.a).sum::<f64>() / n;
    let mb = lines.iter().map(|l| l.b).sum::<f64>() / n;
    let sbb: f64 = lines.iter().map(|l| (l.b - mb).powi(2)).sum();
    let sab: f64 = lines.iter().map(|l| (l.a - ma) * (l.b - mb)).sum();
    if sbb.is_nan() || sbb <= 1e-24 {
        return None;
    }
    let x = -sab / sbb;
    Some((x, ma + mb * x))
}

/// How the window of each curve's line is chosen around the current estimate x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WindowRule {
    /// The points within x +- this half-width ([`window`]).
    Fixed(f64),
    /// Per curve the points at the two distinct x that bracket x (the nearest at or below and
    /// the nearest above; the two end x outside the curve's range): the line through the mean
    /// y of each, the piecewise-linear curve of the means.
    Bracket,
}

/// The distinct x of a curve, sorted.
fn distinct_x(pts: &[(f64, f64)]) -> Vec<f64> {
    let mut xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    xs
}

/// The windows of every curve about `x0` by `rule` (indices into each curve's points).
pub fn windows(curves: &[Vec<(f64, f64)>], x0: f64, rule: WindowRule) -> Vec<Vec<usize>> {
    match rule {
        WindowRule::Fixed(h) => curves.iter().map(|c| window(c, x0, h)).collect(),
        WindowRule::Bracket => curves
            .iter()
            .map(|c| {
                let xs = distinct_x(c);
                let keep: Vec<f64> = if xs.len() < 2 {
                    xs
                } else {
                    let above = xs.iter().position(|&x| x > x0 + 1e-12);
                    let i = match above {
                        Some(0) => 0,
                        Some(i) => i - 1,
                        None => xs.len() - 2,
                    };
                    vec![xs[i], xs[i + 1]]
                };
                (0..c.len())
                    .filter(|&i| keep.iter().any(|&x| (c[i].0 - x).abs() < 1e-12))
                    .collect()
            })
            .collect(),
    }
}

/// The crossing of the curves `curves[g]` (points (x, y)) by local lines (module docs), their
/// windows chosen by `rule` about the current estimate, with the final lines. `None` when a
/// curve has fewer than 2 distinct x in its window, the lines are parallel, or the estimate
/// leaves the common x range of the curves.
pub fn crossing_by_rule(
    curves: &[Vec<(f64, f64)>],
    start: f64,
    rule: WindowRule,
) -> Option<((f64, f64), Vec<Line>)> {
    let (lo, hi) = common_range(curves)?;
    let lines_at = |x: f64| -> Option<Vec<Line>> {
        curves
            .iter()
            .zip(windows(curves, x, rule))
            .map(|(c, w)| fit(c, w))
            .collect()
    };
    let mut x = start.clamp(lo, hi);
    for _ in 0..50 {
        let lines = lines_at(x)?;
        let (nx, ny) = intersect(&lines)?;
        if !(nx >= lo && nx <= hi) {
            return None;
        }
        let moved = (nx - x).abs();
        x = nx;
        if moved < 1e-9 {
            return Some(((nx, ny), lines));
        }
    }
    let lines = lines_at(x)?;
    intersect(&lines).map(|p| (p, lines))
}

/// [min over curves of the largest x, ...]: the x range every curve covers.
pub fn common_range(curves: &[Vec<(f64, f64)>]) -> Option<(f64, f64)> {
    let lo = curves
        .iter()
        .map(|c| c.iter().map(|p| p.0).fold(f64::INFINITY, f64::min))
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = curves
        .iter()
        .map(|c| c.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max))
        .fold(f64::INFINITY, f64::min);
    (hi > lo).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_of_known_lines_on_any_grid() {
        // y = 1 + 2x and y = 3 - x cross at x = 2/3, y = 7/3, whatever the grid.
        for step in [0.1, 0.05, 0.013] {
            let xs: Vec<f64> = (0..=(1.0 / step) as usize)
                .map(|i| i as f64 * step)
                .collect();
            let c1: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 1.0 + 2.0 * x)).collect();
            let c2: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 3.0 - x)).collect();
            let ((x, y), lines) = crossing_by_rule(&[c1, c2], 0.1, WindowRule::Fixed(0.2)).unwrap();
            assert!((x - 2.0 / 3.0).abs() < 1e-9 && (y - 7.0 / 3.0).abs() < 1e-9);
            assert_eq!(lines.len(), 2);
        }
        // Parallel lines never cross; a crossing outside the common range is not reported.
        let c1: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, i as f64)).collect();
        let c2: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, i as f64 + 1.0)).collect();
        assert!(crossing_by_rule(&[c1.clone(), c2], 2.0, WindowRule::Fixed(1.5)).is_none());
        let c3: Vec<(f64, f64)> = (0..5).map(|i| (i as f64, 0.5 * i as f64 - 10.0)).collect();
        assert!(crossing_by_rule(&[c1, c3], 2.0, WindowRule::Fixed(1.5)).is_none());
        // Three lines through one point give that point; a nearly parallel pair barely moves it.
        let mk = |a: f64, b: f64| Line {
            a,
            b,
            idx: vec![],
            leverage: vec![],
        };
        let p = intersect(&[mk(1.0, 2.0), mk(3.0, -1.0), mk(5.0 / 3.0, 1.0)]).unwrap();
        assert!((p.0 - 2.0 / 3.0).abs() < 1e-12 && (p.1 - 7.0 / 3.0).abs() < 1e-12);
        let q = intersect(&[mk(1.0, 2.0), mk(3.0, -1.0), mk(3.001, -1.0001)]).unwrap();
        assert!((q.0 - 2.0 / 3.0).abs() < 1e-3, "{q:?}");
        // Repeated x (seeds) count as points; the window keeps the 3 nearest distinct x.
        let pts = [(0.0, 1.0), (0.0, 1.2), (1.0, 2.0), (2.0, 3.0), (3.0, 4.0)];
        assert_eq!(window(&pts, 0.0, 0.1), vec![0, 1, 2, 3]);
    }

    #[test]
    fn bracket_windows() {
        let pts = [
            (0.0, 1.0),
            (0.0, 1.2),
            (1.0, 2.0),
            (2.0, 3.0),
            (3.0, 4.0),
            (4.0, 5.0),
        ];
        let c = vec![pts.to_vec()];
        // Bracket: the x at or below and the x above; the end pair outside the range.
        assert_eq!(windows(&c, 1.4, WindowRule::Bracket), vec![vec![2, 3]]);
        assert_eq!(windows(&c, 2.0, WindowRule::Bracket), vec![vec![3, 4]]);
        assert_eq!(windows(&c, -1.0, WindowRule::Bracket), vec![vec![0, 1, 2]]);
        assert_eq!(windows(&c, 9.0, WindowRule::Bracket), vec![vec![4, 5]]);
        // The bracket crossing of two piecewise-linear curves is their crossing.
        let a: Vec<(f64, f64)> = vec![(0.0, 0.0), (1.0, 0.0), (2.0, 3.0), (3.0, 3.5)];
        let b: Vec<(f64, f64)> = vec![(0.0, 1.0), (1.0, 1.5), (2.0, 2.0), (3.0, 2.5)];
        let ((x, y), _) = crossing_by_rule(&[a, b], 1.2, WindowRule::Bracket).unwrap();
        // On [1, 2]: 3 (x - 1) = 1.5 + 0.5 (x - 1) -> x = 1.6, y = 1.8.
        assert!((x - 1.6).abs() < 1e-9 && (y - 1.8).abs() < 1e-9, "{x} {y}");
    }
}
