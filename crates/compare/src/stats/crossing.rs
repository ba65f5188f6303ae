//! Crossings of two piecewise-linear curves y1(x), y2(x) given as points (x sorted increasing):
//! the difference y1 - y2 is evaluated on the union of both abscissae inside their common range
//! and every sign change is located by linear interpolation. Used for the critical point (the
//! steady Z(nu) curves at different shear rates intersect at nu_c, Z_c) and for the onset of
//! solidification (Z(gamma) crossing Z_c).

/// Linear interpolation of the curve (xs, ys) at x; `None` outside `[xs[0], xs[last]]`.
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> Option<f64> {
    if xs.is_empty() || x < xs[0] || x > xs[xs.len() - 1] {
        return None;
    }
    let i = xs.partition_point(|&v| v <= x);
    if i == 0 {
        return Some(ys[0]);
    }
    if i >= xs.len() {
        return Some(ys[xs.len() - 1]);
    }
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    if x1 == x0 {
        return Some(y0);
    }
    Some(y0 + (y1 - y0) * (x - x0) / (x1 - x0))
}

/// A crossing point; `strength` is |d(left)| + |d(right)| of the bracketing difference values,
/// a measure of how decisively the curves cross there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    pub x: f64,
    pub y: f64,
    pub strength: f64,
}

/// All crossings of two curves over their common x range (each curve at least 2 points).
pub fn crossings(x1: &[f64], y1: &[f64], x2: &[f64], y2: &[f64]) -> Vec<Crossing> {
    let mut out = Vec::new();
    if x1.len() < 2 || x2.len() < 2 {
        return out;
    }
    let lo = x1[0].max(x2[0]);
    let hi = x1[x1.len() - 1].min(x2[x2.len() - 1]);
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return out;
    }
    let mut grid: Vec<f64> = x1
        .iter()
        .chain(x2)
        .copied()
        .filter(|&x| x >= lo && x <= hi)
        .chain([lo, hi])
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let d = |x: f64| interp(x1, y1, x).unwrap_or(f64::NAN) - interp(x2, y2, x).unwrap_or(f64::NAN);
    let mut prev = (grid[0], d(grid[0]));
    if prev.1 == 0.0 {
        out.push(Crossing {
            x: prev.0,
            y: interp(x1, y1, prev.0).unwrap_or(f64::NAN),
            strength: 0.0,
        });
    }
    for &x in &grid[1..] {
        let dx = d(x);
        if dx == 0.0 || (prev.1 != 0.0 && dx.signum() != prev.1.signum()) {
            let xc = if dx == 0.0 {
                x
            } else {
                prev.0 + (x - prev.0) * prev.1 / (prev.1 - dx)
            };
            out.push(Crossing {
                x: xc,
                y: interp(x1, y1, xc).unwrap_or(f64::NAN),
                strength: prev.1.abs() + dx.abs(),
            });
        }
        prev = (x, dx);
    }
    out
}

/// First upward crossing of the level `level` by the curve (xs, ys): the x where ys first goes from
/// below `level` to at or above it, linearly interpolated. `None` when the curve starts at or above
/// the level or never reaches it.
pub fn first_upward_crossing(xs: &[f64], ys: &[f64], level: f64) -> Option<f64> {
    if ys.first().is_none_or(|&y| y >= level) {
        return None;
    }
    for i in 1..ys.len() {
        if ys[i] >= level {
            let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
            return Some(x0 + (x1 - x0) * (level - y0) / (y1 - y0));
        }
    }
    None
}
