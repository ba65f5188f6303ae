//! **Contact dumps**: the per-contact data a LAMMPS-family deck dumps during the shear
//! ([`crate::deck::CONTACTS_NAME`], a `dump local`), reduced per frame to the series' `ft_fn`
//! and `sliding`, measured as granshear measures them (`crates/engine/src/observe.rs`):
//!
//! * a contact is a pair with positive overlap (LAMMPS: centre distance < d; LIGGGHTS: its
//!   `delta` > 0), weighted 1 in Lees-Edwards and, with walls, by the per-atom halves of the
//!   particles inside the measured region (1, 1/2 or 0 by how many of the two have zlo < z < zhi);
//! * `ft_fn` = the weighted mean of |F_t| / |F_n| over the contacts with F_n != 0, F_n and F_t the
//!   normal and tangential parts of the contact force;
//! * `sliding` (LIGGGHTS only) = the weighted share of the contacts at the Coulomb limit.
//!
//! Both programs' local computes do not report the force of the step: they evaluate the pair
//! force again when the dump is written, at the end of the step, with the step's positions and
//! stored springs but the velocities after the second half kick (and no spring update).
//!
//! * LAMMPS: `compute pair/local`'s `force` (the signed normal force) and `p4` (`single()`'s
//!   |F_t|, after its Coulomb rescaling). Under LAMMPS's rule (spring plus dashpot scaled to the
//!   cap) the end-of-step dashpot moves |F_t| / |F_n| little: +0.2 % (packing) and +0.4 %
//!   (gas) against granshear on the quick tier. Its `sliding` stays NaN: `single()` redoes the
//!   Coulomb test with the end-of-step velocities, and a contact that slid is then found just
//!   under the limit about half the time (measured on the quick tier: 0.177 against granshear's
//!   0.356 in the packing, 0.51 against 0.72 in the gas).
//! * LIGGGHTS (spring-only rule): a contact that slid has its spring truncated to exactly
//!   mu |F_n| of the step, so the re-evaluation's Coulomb test is a coin toss between the
//!   sliding branch (F_t = the spring, rescaled to the new cap) and the sticking one (the spring
//!   plus the dashpot at the sliding velocity, |F_t| well above mu |F_n|; on the quick tier's
//!   walls the dumped forces gave a mean |F_t| / |F_n| 25 % above the step's on one seed,
//!   `PEERS.md`). So the LIGGGHTS reduction rebuilds the step's normal force and Coulomb test from the stored
//!   state: F_n = k_n delta - gamma_n v_n with `delta` the dumped overlap and v_n the normal
//!   relative velocity, along the minimum-image centre line, of the half-step velocities the
//!   step used (the deck dumps them per atom, [`crate::deck::CONTACT_ATOMS_NAME`]); the contact
//!   slid iff its stored spring (the `history` column) is at the cap, k_t |delta_t| >=
//!   mu (|F_n| - [`SLIDING_TOL`] (k_n delta + gamma_n |v_n|)), and then |F_t| = k_t |delta_t|;
//!   otherwise |F_t| is the dumped `force_tangential` (spring plus the dashpot at the end-of-step
//!   velocities, the same approximation as LAMMPS's `single()`).
//!
//! Frames are matched to the thermo rows by step; rows without a frame keep NaN.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Tolerance of the Coulomb-limit test on the stored spring, relative to the sum of the two
/// terms of the normal force, k_n delta + gamma_n |v_n| (they nearly cancel in a contact about
/// to open, where the rebuilt F_n keeps only the dump's absolute precision).
pub const SLIDING_TOL: f64 = 1e-9;

/// How the dump's columns read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// LAMMPS `pair/local dist force p4`: distance, signed normal force, |F_t|.
    LammpsPairLocal { d: f64 },
    /// LIGGGHTS `pair/gran/local` columns x1 y1 z1 x2 y2 z2 id1 id2 Ft(3) spring(3) delta, with
    /// the per-atom half-step velocities of [`crate::deck::CONTACT_ATOMS_NAME`]; `region` =
    /// (zlo, zhi) of the walls' measured region (None: Lees-Edwards, every contact counts
    /// whole).
    LiggghtsGranLocal {
        region: Option<(f64, f64)>,
        law: StepLaw,
    },
}

/// The linear spring-dashpot law of a LIGGGHTS deck (`hooke/stiffness`, absolute dashpots),
/// to rebuild the step's normal force and Coulomb test from the dumped state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLaw {
    pub kn: f64,
    pub gamma_n: f64,
    pub kt: f64,
    /// Box period along x and y (the walls box is periodic there, bounded in z).
    pub period: f64,
}

/// The reduction of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameStats {
    pub ft_fn: f64,
    pub sliding: f64,
}

/// Per-atom half-step velocities by atom id, per step (the parse of
/// [`crate::deck::CONTACT_ATOMS_NAME`]).
pub type AtomFrames = BTreeMap<u64, HashMap<u64, [f64; 3]>>;

/// The frames of a LAMMPS text dump (`dump local` or `dump custom`): per step, the rows of
/// numbers of its `ITEM: ENTRIES` / `ITEM: ATOMS` block, each with `cols` columns. A frame cut
/// short at the end of the file (a run that stopped while writing) is dropped; a field that is
/// not a number or a row of another width is an error naming the file and line.
fn frames(
    path: &Path,
    text: &str,
    item: &str,
    cols: usize,
    what: &str,
    mut each: impl FnMut(u64, &[f64], usize) -> Result<(), String>,
) -> Result<(), String> {
    let lines: Vec<&str> = text.lines().collect();
    let at = |k: usize, m: &str| format!("{}:{}: {m}", path.display(), k + 1);
    let mut vals = Vec::with_capacity(cols);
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
        // ITEM: BOX BOUNDS and its three lines, then the item line
        let first = k + 9;
        if lines.len() < first + n {
            break;
        }
        if !lines[first - 1].starts_with(item) {
            return Err(at(first - 1, &format!("expected `{item}`")));
        }
        for (j, l) in lines[first..first + n].iter().enumerate() {
            vals.clear();
            for t in l.split_whitespace() {
                vals.push(
                    t.parse::<f64>()
                        .map_err(|_| at(first + j, &format!("`{t}` is not a number")))?,
                );
            }
            if vals.len() != cols {
                return Err(at(
                    first + j,
                    &format!("expected {cols} columns ({what}), found {}", vals.len()),
                ));
            }
            each(step, &vals, first + j).map_err(|m| at(first + j, &m))?;
        }
        if n == 0 {
            each(step, &[], first).map_err(|m| at(first, &m))?;
        }
        k = first + n;
    }
    Ok(())
}

/// Parse the per-atom dump of half-step velocities (columns id vx vy vz).
pub fn parse_atoms(path: &Path, text: &str) -> Result<AtomFrames, String> {
    let mut out = AtomFrames::new();
    frames(path, text, "ITEM: ATOMS", 4, "id vx vy vz", |step, v, _| {
        let frame = out.entry(step).or_default();
        if let [id, vx, vy, vz] = v[..] {
            frame.insert(id as u64, [vx, vy, vz]);
        }
        Ok(())
    })?;
    Ok(out)
}

/// One contact's weight, |F_t| / |F_n| (None where F_n = 0) and whether it slid.
type Row = (f64, Option<f64>, bool);

/// One row of a LIGGGHTS dump: see [`Layout::LiggghtsGranLocal`] and the module doc.
fn liggghts_row(
    v: &[f64],
    region: Option<(f64, f64)>,
    law: &StepLaw,
    mu: f64,
    atoms: &HashMap<u64, [f64; 3]>,
) -> Result<Row, String> {
    let [x1, y1, z1, x2, y2, z2, id1, id2, t1, t2, t3, s1, s2, s3, delta] = v[..] else {
        unreachable!("frames() checks the width")
    };
    let w = match region {
        None => 1.0,
        Some((lo, hi)) => {
            let inside = |z: f64| (z > lo && z < hi) as u8;
            0.5 * (inside(z1) + inside(z2)) as f64
        }
    };
    if delta.is_nan() || delta <= 0.0 || w == 0.0 {
        return Ok((0.0, None, false));
    }
    let image = |a: f64| a - law.period * (a / law.period).round();
    let dx = [image(x1 - x2), image(y1 - y2), z1 - z2];
    let r = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
    let vel = |id: f64| {
        atoms
            .get(&(id as u64))
            .ok_or_else(|| format!("atom {id} is not in the frame of the per-atom velocity dump"))
    };
    let (vi, vj) = (vel(id1)?, vel(id2)?);
    let vn = ((vi[0] - vj[0]) * dx[0] + (vi[1] - vj[1]) * dx[1] + (vi[2] - vj[2]) * dx[2]) / r;
    let (elastic, dashpot) = (law.kn * delta, law.gamma_n * vn);
    let fnl = (elastic - dashpot).abs();
    let spring = law.kt * (s1 * s1 + s2 * s2 + s3 * s3).sqrt();
    let slid = spring > 0.0 && spring >= mu * (fnl - SLIDING_TOL * (elastic + dashpot.abs()));
    let ft = if slid {
        spring
    } else {
        (t1 * t1 + t2 * t2 + t3 * t3).sqrt()
    };
    Ok((w, (fnl > 0.0).then(|| ft / fnl), slid))
}

/// Reduce a contact dump to per-step [`FrameStats`]; `atoms` are the per-atom half-step
/// velocities a LIGGGHTS dump needs (unused for LAMMPS). A frame cut short at the end of the
/// file is dropped; a field that is not a number, a row of another width or a frame or atom
/// missing from `atoms` is an error naming the file and line.
pub fn reduce_dump(
    path: &Path,
    text: &str,
    layout: Layout,
    mu: f64,
    atoms: Option<&AtomFrames>,
) -> Result<BTreeMap<u64, FrameStats>, String> {
    let (cols, what) = match layout {
        Layout::LammpsPairLocal { .. } => (3, "dist force p4"),
        Layout::LiggghtsGranLocal { .. } => (
            15,
            "x1 y1 z1 x2 y2 z2 id1 id2 force_tangential history delta; a dump of an older deck has 9: regenerate it",
        ),
    };
    let empty = HashMap::new();
    // per step: weighted sum of the ratios, their weight, sliding weight, all weight
    let mut acc: BTreeMap<u64, [f64; 4]> = BTreeMap::new();
    frames(path, text, "ITEM: ENTRIES", cols, what, |step, v, _| {
        let a = acc.entry(step).or_insert([0.0; 4]);
        if v.is_empty() {
            return Ok(());
        }
        let (w, ratio, slid) = match layout {
            Layout::LammpsPairLocal { d } => {
                let [dist, f, fs] = v[..] else { unreachable!() };
                let fnl = f.abs();
                (
                    if dist < d { 1.0 } else { 0.0 },
                    (fnl > 0.0).then(|| fs / fnl),
                    false,
                )
            }
            Layout::LiggghtsGranLocal { region, law } => {
                let frame = match atoms {
                    Some(m) => m.get(&step).ok_or_else(|| {
                        format!("step {step} has no frame in the per-atom velocity dump")
                    })?,
                    None => &empty,
                };
                liggghts_row(v, region, &law, mu, frame)?
            }
        };
        if w == 0.0 {
            return Ok(());
        }
        a[3] += w;
        if slid {
            a[2] += w;
        }
        if let Some(r) = ratio {
            a[0] += w * r;
            a[1] += w;
        }
        Ok(())
    })?;
    let has_cap_test = matches!(layout, Layout::LiggghtsGranLocal { .. });
    Ok(acc
        .into_iter()
        .map(|(step, [sum, w_ratio, slide, w_all])| {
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
            (step, stats)
        })
        .collect())
}

/// How the contact dump of a deck of `code` for `scene` reads, if it writes one (LAMMPS
/// Lees-Edwards decks and LIGGGHTS decks; see [`crate::deck`]).
pub fn layout_for(code: crate::Code, scene: &granshear_scene::Scene) -> Option<Layout> {
    let walls = scene.shear.driver == granshear_scene::Driver::Walls;
    let dl = crate::units::dimless(scene);
    match code.name() {
        "lammps" if !walls => Some(Layout::LammpsPairLocal { d: dl.d }),
        "liggghts" => Some(Layout::LiggghtsGranLocal {
            region: walls.then(|| {
                let g = crate::deck::wall_geometry(scene);
                (g.zlo, g.zhi)
            }),
            law: StepLaw {
                kn: dl.kn,
                gamma_n: dl.gamma_n_abs,
                kt: dl.kt,
                period: dl.l,
            },
        }),
        _ => None,
    }
}

/// The per-atom dump a contact dump at `path` of this layout needs beside it, if any.
fn atoms_path(path: &Path, layout: Layout) -> Option<std::path::PathBuf> {
    matches!(layout, Layout::LiggghtsGranLocal { .. }).then(|| {
        path.parent()
            .unwrap_or(Path::new("."))
            .join(crate::deck::CONTACT_ATOMS_NAME)
    })
}

/// Reduce the contact dump of a finished run in `dir` into `samples` and delete it and its
/// per-atom dump (a run with no dump keeps NaN). An unreadable dump is an error naming its file
/// and line.
pub fn reduce_run_dir(
    dir: &Path,
    code: crate::Code,
    scene: &granshear_scene::Scene,
    samples: &mut [granshear_series::Sample],
) -> Result<(), String> {
    let path = dir.join(crate::deck::CONTACTS_NAME);
    if reduce_file(&path, code, scene, samples)? {
        let _ = std::fs::remove_file(&path);
        let _ = std::fs::remove_file(dir.join(crate::deck::CONTACT_ATOMS_NAME));
    }
    Ok(())
}

/// Reduce the contact dump `path` (if the deck of `code` for `scene` writes one and the file
/// exists) into `samples`, leaving the files in place; whether it was read. An unreadable dump,
/// or a LIGGGHTS dump without its per-atom dump [`crate::deck::CONTACT_ATOMS_NAME`] beside
/// it, is an error naming the file (and line).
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
    let atoms = match atoms_path(path, layout) {
        Some(ap) => {
            let t = std::fs::read_to_string(&ap).map_err(|e| {
                format!(
                    "{}: cannot read the per-atom velocity dump that the contact dump {} needs ({e}; a deck of this granshear writes both)",
                    ap.display(),
                    path.display()
                )
            })?;
            Some(parse_atoms(&ap, &t)?)
        }
        None => None,
    };
    let frames = reduce_dump(
        path,
        &text,
        layout,
        crate::units::stages(scene).shear,
        atoms.as_ref(),
    )?;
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
        let m = reduce_dump(Path::new("c.local"), LAMMPS, lay, 0.3, None).unwrap();
        assert_eq!(m.len(), 1);
        assert!((m[&0].ft_fn - 0.3).abs() < 1e-12);
        assert!(m[&0].sliding.is_nan());
        let bad = LAMMPS.replacen("0.995 0.004 0.0012", "0.995 0.004", 1);
        let e = reduce_dump(Path::new("c.local"), &bad, lay, 0.3, None).unwrap_err();
        assert!(e.contains("c.local:11") && e.contains("3 columns"), "{e}");
    }

    const LIGGGHTS: &str = "ITEM: TIMESTEP\n52\nITEM: NUMBER OF ENTRIES\n3\nITEM: BOX BOUNDS pp pp ff\n0 10\n0 10\n0 10\nITEM: ENTRIES a\n0.2 5 5 9.4 5 5 1 2 0.009 0 0 0 0.012 0 0.01\n1 1 4.5 1 1 3.51 3 4 0.004 0 0 0.002 0 0 0.01\n1 1 1 1 1 2 5 6 0.9 0 0 0 0 0 0.01\n";
    const ATOMS: &str = "ITEM: TIMESTEP\n52\nITEM: NUMBER OF ATOMS\n4\nITEM: BOX BOUNDS pp pp ff\n0 10\n0 10\n0 10\nITEM: ATOMS id v_gs_hx v_gs_hy v_gs_hz\n1 -0.01 0 0\n2 0.01 0 0\n3 0 0 -0.01\n4 0 0 0.01\n";
    const LAW: StepLaw = StepLaw {
        kn: 1.0,
        gamma_n: 0.5,
        kt: 0.5,
        period: 10.0,
    };

    /// Walls: the first contact (both inside, weight 1) slid in the step: across the periodic
    /// x boundary its normal force is k_n delta + gamma_n 0.02 = 0.02 from the half-step
    /// velocities, its spring 0.5 * 0.012 = 0.006 is at the cap mu F_n, so |F_t| / |F_n| = mu
    /// (not the dumped 0.009 / 0.02); the second (one inside, weight 1/2) sticks, with the dumped
    /// |F_t| 0.004 over F_n 0.02; the third (none inside) does not count. A missing atom and
    /// a dump of the older nine columns are refused with their line.
    #[test]
    fn liggghts_step_forces_and_weights() {
        let lay = Layout::LiggghtsGranLocal {
            region: Some((4.0, 6.0)),
            law: LAW,
        };
        let atoms = parse_atoms(Path::new("a"), ATOMS).unwrap();
        let m = reduce_dump(Path::new("c"), LIGGGHTS, lay, 0.3, Some(&atoms)).unwrap();
        // (1 * 0.3 + 0.5 * 0.2) / 1.5; sliding: the first (weight 1) of 1.5
        assert!((m[&52].ft_fn - 0.4 / 1.5).abs() < 1e-12, "{:?}", m[&52]);
        assert!((m[&52].sliding - 1.0 / 1.5).abs() < 1e-12);
        let short = ATOMS
            .replace("4\nITEM: BOX", "3\nITEM: BOX")
            .replace("4 0 0 0.01\n", "");
        let atoms = parse_atoms(Path::new("a"), &short).unwrap();
        let e = reduce_dump(Path::new("c"), LIGGGHTS, lay, 0.3, Some(&atoms)).unwrap_err();
        assert!(e.contains("c:11") && e.contains("atom 4"), "{e}");
        let old = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\nITEM: ENTRIES a\n5 5.9 0 0 1 0.3 0 0 0.01\n";
        let e = reduce_dump(Path::new("c"), old, lay, 0.3, Some(&atoms)).unwrap_err();
        assert!(e.contains("c:10") && e.contains("regenerate"), "{e}");
    }
}
