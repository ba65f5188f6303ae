//! **Contact dumps**: the per-contact forces a LAMMPS-family deck dumps during the shear
//! ([`crate::deck::CONTACTS_NAME`], a `dump local`), reduced per frame to the series' `ft_fn`
//! and `sliding`, measured as granshear measures them (`crates/engine/src/observe.rs`):
//!
//! * a contact is a pair with positive overlap (LAMMPS: centre distance < d; LIGGGHTS: its
//!   `delta` > 0), weighted 1 in Lees-Edwards and, with walls, by the per-atom halves of the
//!   particles inside the measured region (1, 1/2 or 0 by how many of the two have zlo < z < zhi);
//! * `ft_fn` = the weighted mean of |F_t| / |F_n| over the contacts with F_n != 0, F_n and F_t the
//!   normal and tangential parts of the total contact force (LAMMPS: `compute pair/local`'s
//!   `force`, the signed normal force, and `p4`, the magnitude of the tangential force that the
//!   pair style's `single()` recomputes from the stored history and the current velocities;
//!   LIGGGHTS: the vectors `force_normal`, `force_tangential` of the step's force evaluation);
//! * `sliding` (LIGGGHTS only) = the weighted share of the contacts at the Coulomb limit,
//!   |F_t| >= mu |F_n| (1 - [`SLIDING_TOL`]) with mu the shear stage's friction. LIGGGHTS
//!   rescales a sliding contact's tangential force to mu |F_n| (to round-off; the dump prints 10
//!   digits), so the tolerance only absorbs rounding. granshear's own `sliding` is the contact
//!   law's flag for the same condition. LAMMPS's `sliding` stays NaN: `single()` redoes the
//!   Coulomb test with the velocities at the end of the step, not those the step's forces
//!   used, and a contact that slid is then found just under the limit about half the time
//!   (measured on the quick tier: 0.177 against granshear's 0.356 in the packing, 0.51
//!   against 0.72 in the gas, where `ft_fn` agrees to 0.4 %).
//!
//! Frames are matched to the thermo rows by step; rows without a frame keep NaN.

use std::collections::BTreeMap;
use std::path::Path;

/// Relative tolerance of the Coulomb-limit test on dumped forces.
pub const SLIDING_TOL: f64 = 1e-6;

/// How the dump's columns read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// LAMMPS `pair/local dist force p4`: distance, signed normal force, |F_t|.
    LammpsPairLocal { d: f64 },
    /// LIGGGHTS `pair/gran/local` columns z1 z2 Fn(3) Ft(3) delta; `region` = (zlo, zhi) of the
    /// walls' measured region (None: Lees-Edwards, every contact counts whole).
    LiggghtsGranLocal { region: Option<(f64, f64)> },
}

/// The reduction of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameStats {
    pub ft_fn: f64,
    pub sliding: f64,
}

/// Reduce a contact dump to per-step [`FrameStats`]. A frame cut short at the end of the file
/// (a run that stopped while writing) is dropped; a field that is not a number is an error
/// naming the file and line.
pub fn reduce_dump(
    path: &Path,
    text: &str,
    layout: Layout,
    mu: f64,
) -> Result<BTreeMap<u64, FrameStats>, String> {
    let mut out = BTreeMap::new();
    let lines: Vec<&str> = text.lines().collect();
    let at = |k: usize, what: &str| format!("{}:{}: {what}", path.display(), k + 1);
    let mut k = 0;
    while k < lines.len() {
        if lines[k].trim() != "ITEM: TIMESTEP" {
            return Err(at(k, "expected `ITEM: TIMESTEP`"));
        }
        let Some(step) = lines.get(k + 1) else { break };
        let step: u64 = step
            .trim()
            .parse()
            .map_err(|_| at(k + 1, "the timestep is not an integer"))?;
        let Some(n) = lines.get(k + 3) else { break };
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| at(k + 3, "the number of entries is not an integer"))?;
        // ITEM: BOX BOUNDS and its three lines, then ITEM: ENTRIES
        let first = k + 9;
        if lines.len() < first + n {
            break;
        }
        if !lines[first - 1].starts_with("ITEM: ENTRIES") {
            return Err(at(first - 1, "expected `ITEM: ENTRIES`"));
        }
        let (mut sum, mut w_ratio, mut slide, mut w_all) = (0.0, 0.0, 0.0, 0.0);
        let mut vals = Vec::with_capacity(9);
        let has_cap_test = matches!(layout, Layout::LiggghtsGranLocal { .. });
        for (j, l) in lines[first..first + n].iter().enumerate() {
            vals.clear();
            for t in l.split_whitespace() {
                vals.push(
                    t.parse::<f64>()
                        .map_err(|_| at(first + j, &format!("`{t}` is not a number")))?,
                );
            }
            let (w, fnl, ft, cap_test) = match layout {
                Layout::LammpsPairLocal { d } => {
                    let [dist, f, fs] = vals[..] else {
                        return Err(at(first + j, "expected 3 columns (dist force p4)"));
                    };
                    (if dist < d { 1.0 } else { 0.0 }, f.abs(), fs, false)
                }
                Layout::LiggghtsGranLocal { region } => {
                    let [z1, z2, n1, n2, n3, t1, t2, t3, delta] = vals[..] else {
                        return Err(at(
                            first + j,
                            "expected 9 columns (z1 z2 force_normal force_tangential delta)",
                        ));
                    };
                    let w = match region {
                        None => 1.0,
                        Some((lo, hi)) => {
                            let inside = |z: f64| (z > lo && z < hi) as u8;
                            0.5 * (inside(z1) + inside(z2)) as f64
                        }
                    };
                    let norm = |a: f64, b: f64, c: f64| (a * a + b * b + c * c).sqrt();
                    (
                        if delta > 0.0 { w } else { 0.0 },
                        norm(n1, n2, n3),
                        norm(t1, t2, t3),
                        true,
                    )
                }
            };
            if w == 0.0 {
                continue;
            }
            w_all += w;
            if cap_test && ft >= mu * fnl * (1.0 - SLIDING_TOL) {
                slide += w;
            }
            if fnl > 0.0 {
                sum += w * (ft / fnl);
                w_ratio += w;
            }
        }
        let stats = FrameStats {
            ft_fn: if w_ratio > 0.0 {
                sum / w_ratio
            } else {
                f64::NAN
            },
            sliding: if !has_cap_test {
                f64::NAN
            } else if w_all > 0.0 {
                slide / w_all
            } else {
                0.0
            },
        };
        out.insert(step, stats);
        k = first + n;
    }
    Ok(out)
}

/// How the contact dump of a deck of `code` for `scene` reads, if it writes one (LAMMPS
/// Lees-Edwards decks and LIGGGHTS decks; see [`crate::deck`]).
pub fn layout_for(code: crate::Code, scene: &granshear_scene::Scene) -> Option<Layout> {
    let walls = scene.shear.driver == granshear_scene::Driver::Walls;
    match code.name() {
        "lammps" if !walls => Some(Layout::LammpsPairLocal {
            d: crate::units::dimless(scene).d,
        }),
        "liggghts" => Some(Layout::LiggghtsGranLocal {
            region: walls.then(|| {
                let g = crate::deck::wall_geometry(scene);
                (g.zlo, g.zhi)
            }),
        }),
        _ => None,
    }
}

/// Reduce the contact dump of a finished run in `dir` into `samples` and delete it (a run
/// with no dump keeps NaN). An unreadable dump is an error naming its file and line.
pub fn reduce_run_dir(
    dir: &Path,
    code: crate::Code,
    scene: &granshear_scene::Scene,
    samples: &mut [granshear_series::Sample],
) -> Result<(), String> {
    let path = dir.join(crate::deck::CONTACTS_NAME);
    if reduce_file(&path, code, scene, samples)? {
        let _ = std::fs::remove_file(&path);
    }
    Ok(())
}

/// Reduce the contact dump `path` (if the deck of `code` for `scene` writes one and the file
/// exists) into `samples`, leaving the file in place; whether it was read. An unreadable dump
/// is an error naming its file and line.
pub fn reduce_file(
    path: &Path,
    code: crate::Code,
    scene: &granshear_scene::Scene,
    samples: &mut [granshear_series::Sample],
) -> Result<bool, String> {
    let Some(layout) = layout_for(code, scene) else {
        return Ok(false);
    };
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(false);
    };
    let frames = reduce_dump(path, &text, layout, crate::units::stages(scene).shear)?;
    fill(samples, &frames);
    Ok(true)
}

/// Fill `ft_fn` and `sliding` of the samples whose step has a frame.
pub fn fill(samples: &mut [granshear_series::Sample], frames: &BTreeMap<u64, FrameStats>) {
    for s in samples {
        if let Some(f) = frames.get(&s.step) {
            s.ft_fn = f.ft_fn;
            s.sliding = f.sliding;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAMMPS: &str = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n3\nITEM: BOX BOUNDS xy xz yz pp pp pp\n0 1 0\n0 1 0\n0 1 0\nITEM: ENTRIES c_gs_cf[1] c_gs_cf[2] c_gs_cf[3]\n0.99 0.01 0.003\n0.995 0.004 0.0012\n1.01 0 0\nITEM: TIMESTEP\n31\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS xy xz yz pp pp pp\n0 1 0\n0 1 0\n0 1 0\nITEM: ENTRIES c_gs_cf[1] c_gs_cf[2] c_gs_cf[3]\n0.99 0.01\n";

    /// Two contacts: ratios 0.3 and 0.3 again to round-off; no sliding fraction; the pair
    /// beyond d is not a contact; the truncated last frame is dropped; a short row is refused
    /// with its line.
    #[test]
    fn lammps_frames_by_hand() {
        let lay = Layout::LammpsPairLocal { d: 1.0 };
        let m = reduce_dump(Path::new("c.local"), LAMMPS, lay, 0.3).unwrap();
        assert_eq!(m.len(), 1);
        assert!((m[&0].ft_fn - 0.3).abs() < 1e-12);
        assert!(m[&0].sliding.is_nan());
        let bad = LAMMPS.replacen("0.995 0.004 0.0012", "0.995 0.004", 1);
        let e = reduce_dump(Path::new("c.local"), &bad, lay, 0.3).unwrap_err();
        assert!(e.contains("c.local:11") && e.contains("3 columns"), "{e}");
    }

    /// Walls: a contact with one particle inside counts one half, one with none not at all.
    #[test]
    fn liggghts_region_weights() {
        let text = "ITEM: TIMESTEP\n52\nITEM: NUMBER OF ENTRIES\n3\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\nITEM: ENTRIES a\n5 5.9 0 0 1 0.3 0 0 0.01\n3.9 4.5 0 0 2 0.2 0 0 0.01\n1 2 0 0 1 0.9 0 0 0.01\n";
        let m = reduce_dump(
            Path::new("c"),
            text,
            Layout::LiggghtsGranLocal {
                region: Some((4.0, 6.0)),
            },
            0.3,
        )
        .unwrap();
        // (1 * 0.3 + 0.5 * 0.1) / 1.5; sliding: the first (weight 1) of 1.5
        assert!((m[&52].ft_fn - 0.35 / 1.5).abs() < 1e-12, "{:?}", m[&52]);
        assert!((m[&52].sliding - 1.0 / 1.5).abs() < 1e-12);
    }
}
