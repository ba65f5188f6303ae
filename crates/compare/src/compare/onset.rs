//! Step 2 of the comparison: the solidification onset and the informational events.

use super::*;

/// Per-window (value, spread) curve of one run for an event.
pub(super) type EventCurve<'a> = &'a dyn Fn(&Run) -> Vec<Option<(f64, f64, usize)>>;

pub(super) fn onset_side(runs: &[Run], zc: f64, grid: (f64, f64, f64, usize)) -> OnsetSide {
    let (lo, _, w, nw) = grid;
    event_side(runs, zc, grid, &|r: &Run| {
        windows(&r.samples, "Z", lo, w, nw)
    })
}

/// Window sigma_p/p, negated so that its fall below a threshold is an upward crossing.
pub(super) fn neg_rel_sigma_p(
    r: &Run,
    grid: (f64, f64, f64, usize),
) -> Vec<Option<(f64, f64, usize)>> {
    let (lo, _, w, nw) = grid;
    windows(&r.samples, "p", lo, w, nw)
        .into_iter()
        .map(|v| {
            v.filter(|x| x.2 >= 2 && x.0 != 0.0)
                .map(|(m, sd, n)| (-sd / m.abs(), 0.0, n))
        })
        .collect()
}

/// First upward crossing of `level` by each run's window curve (see the module docs).
pub(super) fn event_side(
    runs: &[Run],
    zc: f64,
    grid: (f64, f64, f64, usize),
    curve: EventCurve<'_>,
) -> OnsetSide {
    let (lo, hi, w, _) = grid;
    let mut states = Vec::new();
    let mut xs_u = Vec::new();
    let mut per_run = Vec::new();
    for r in runs {
        let win = curve(r);
        let mut xs = Vec::new();
        let mut m = Vec::new();
        let mut up = Vec::new();
        let mut dn = Vec::new();
        for (k, v) in win.iter().enumerate() {
            if let Some((mean, sd, _)) = v {
                xs.push(lo + (k as f64 + 0.5) * w);
                m.push(*mean);
                up.push(mean + sd);
                dn.push(mean - sd);
            }
        }
        if m.first().is_some_and(|&z| z >= zc) {
            states.push(OnsetState::FromStart);
            per_run.push(None);
            continue;
        }
        match first_upward_crossing(&xs, &m, zc) {
            None => {
                states.push(OnsetState::Never);
                per_run.push(None);
            }
            Some(x) => {
                let early = if up.first().is_some_and(|&z| z >= zc) {
                    xs[0]
                } else {
                    first_upward_crossing(&xs, &up, zc).unwrap_or(x).min(x)
                };
                let late = first_upward_crossing(&xs, &dn, zc).unwrap_or(hi).max(x);
                let u = ((0.5 * (late - early)).powi(2) + w * w / 12.0).sqrt();
                states.push(OnsetState::Crosses);
                xs_u.push((x, u));
                per_run.push(Some(x));
            }
        }
    }
    let state = if states.iter().all(|&s| s == states[0]) {
        states[0]
    } else {
        OnsetState::Mixed
    };
    let (strain, se) = if state == OnsetState::Crosses {
        let m = xs_u.len() as f64;
        let mean = xs_u.iter().map(|p| p.0).sum::<f64>() / m;
        let within = xs_u.iter().map(|p| p.1 * p.1).sum::<f64>() / m;
        let between = if xs_u.len() > 1 {
            xs_u.iter().map(|p| (p.0 - mean).powi(2)).sum::<f64>() / (m - 1.0)
        } else {
            0.0
        };
        (Some(mean), Some(((within + between) / m).sqrt()))
    } else {
        (None, None)
    };
    OnsetSide {
        state,
        strain,
        se,
        per_run,
    }
}

pub(super) fn judge_onset(
    a: OnsetSide,
    b: OnsetSide,
    zc: f64,
    tol: &Tolerances,
    lo: f64,
    hi: f64,
    w: f64,
) -> OnsetResult {
    use OnsetState::*;
    let margin = tol.onset.abs;
    let mut equivalence = None;
    let (verdict, note) = match (a.state, b.state) {
        (Mixed, _) | (_, Mixed) => (
            Verdict::Inconclusive,
            "the runs of one side disagree on whether Z crosses Zc".to_string(),
        ),
        (Crosses, Crosses) => {
            let (xa, ua, xb, ub) = (
                a.strain.unwrap_or(f64::NAN),
                a.se.unwrap_or(f64::NAN),
                b.strain.unwrap_or(f64::NAN),
                b.se.unwrap_or(f64::NAN),
            );
            let e = tost_diff(xa - xb, (ua * ua + ub * ub).sqrt(), 1e6, margin, tol.alpha);
            equivalence = Some(e);
            (e.verdict, String::new())
        }
        (Never, Never) => (
            Verdict::Agree,
            "neither side reaches Zc in the common range (fluid throughout)".into(),
        ),
        (FromStart, FromStart) => (
            Verdict::Agree,
            "both sides start at or above Zc (solid from the start)".into(),
        ),
        (Never, FromStart) | (FromStart, Never) => (
            Verdict::Differ,
            "one side is solid from the start, the other never reaches Zc".into(),
        ),
        (Crosses, other) | (other, Crosses) => {
            let s = if a.state == Crosses { &a } else { &b };
            let x = s.strain.unwrap_or(f64::NAN);
            let u = s.se.unwrap_or(f64::NAN);
            let clear = match other {
                Never => x + 2.0 * u < hi,
                _ => x - 2.0 * u > lo + w,
            };
            (
                if clear {
                    Verdict::Differ
                } else {
                    Verdict::Inconclusive
                },
                format!(
                    "one side crosses Zc at strain {x:.4} +- {u:.4}, the other is {}",
                    if other == Never {
                        "below Zc throughout"
                    } else {
                        "above Zc from the start"
                    }
                ),
            )
        }
    };
    OnsetResult {
        zc,
        required: tol.onset.required,
        a,
        b,
        verdict,
        equivalence,
        note,
    }
}
