//! The initial-state **data file** (`data.granshear`) read by both peers with `read_data`:
//! `atom_style sphere` layout, one atom type, positions wrapped into the box, diameters and
//! densities, and a `Velocities` section with translational and angular velocities.
//!
//! All numbers are dimensionless (d = rho_p = k_n = 1, see [`crate::units`]): a specimen in scene
//! units is scaled here. Contact history (tangential springs) cannot be given to either program
//! in a data file; a deck that starts from a specimen therefore starts with zero springs, and a
//! like-for-like comparison clears them in granshear too ([`without_history`]).

use granshear_scene::Scene;
use granshear_series::Specimen;
use std::f64::consts::PI;
use std::fmt::Write;

/// Box shape of the data file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxShape {
    /// `0 0 0 xy xz yz` line: a LAMMPS prism that `fix deform xz` can tilt (Lees-Edwards).
    Prism,
    /// Orthogonal box (walls driver; LIGGGHTS).
    Orthogonal,
}

/// Shortest representation of an f64 that reads back to the same bits.
pub fn num(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x }; // no "-0.0"
    format!("{x:?}")
}

/// A copy of a specimen with the tangential contact history removed: what the peers start from.
pub fn without_history(s: &Specimen) -> Specimen {
    let mut c = s.clone();
    c.contacts.clear();
    c
}

/// The Lees-Edwards offset of the image above (dimensionless, any value) as a LAMMPS `xz` tilt
/// factor: the same lattice of periodic images, reduced into [-L_x/2, L_x/2]. LAMMPS refuses a
/// larger skew in `read_data` ("Triclinic box skew is too large"), which a specimen taken in the
/// middle of a shear (offset up to L_x) has; offsets differing by L_x give identical images.
pub fn lammps_tilt(offset: f64, lx: f64) -> f64 {
    let t = offset - (offset / lx).round() * lx;
    if t == 0.0 {
        0.0
    } else {
        t
    }
}

/// Render the data file for `specimen` (in `scene` units) as dimensionless text.
pub fn data_file(scene: &Scene, specimen: &Specimen, shape: BoxShape, title: &str) -> String {
    let sc = scene.scales();
    let n = specimen.len();
    let mut out = String::with_capacity(120 * n + 400);
    let lx = specimen.lx / sc.length;
    let ly = specimen.ly / sc.length;
    let lz = specimen.lz / sc.length;
    let _ = writeln!(out, "{title}\n");
    let _ = writeln!(out, "{n} atoms\n1 atom types\n");
    let _ = writeln!(out, "0 {} xlo xhi", num(lx));
    let _ = writeln!(out, "0 {} ylo yhi", num(ly));
    let _ = writeln!(out, "0 {} zlo zhi", num(lz));
    if shape == BoxShape::Prism {
        let _ = writeln!(
            out,
            "0 {} 0 xy xz yz",
            num(lammps_tilt(specimen.le_offset / sc.length, lx))
        );
    }
    out.push_str("\nAtoms # sphere\n\n");
    let wrap = |x: f64, l: f64| {
        let w = x - (x / l).floor() * l;
        if w >= l {
            0.0
        } else {
            w
        }
    };
    for i in 0..n {
        let d = specimen.diameter[i] / sc.length;
        let m = specimen.mass[i] / sc.mass;
        let rho = m / (PI * d * d * d / 6.0);
        let p = specimen.pos[i];
        let _ = writeln!(
            out,
            "{} 1 {} {} {} {} {}",
            i + 1,
            num(d),
            num(rho),
            num(wrap(p[0] / sc.length, lx)),
            num(wrap(p[1] / sc.length, ly)),
            num(wrap(p[2] / sc.length, lz)),
        );
    }
    out.push_str("\nVelocities\n\n");
    for i in 0..n {
        let v = specimen.vel[i];
        let w = specimen.omega[i];
        let _ = writeln!(
            out,
            "{} {} {} {} {} {} {}",
            i + 1,
            num(v[0] / sc.velocity),
            num(v[1] / sc.velocity),
            num(v[2] / sc.velocity),
            num(w[0] * sc.time),
            num(w[1] * sc.time),
            num(w[2] * sc.time),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_and_no_negative_zero() {
        for x in [0.1, 1.0 / 3.0, 7.527, 1e-17, -2.5] {
            assert_eq!(num(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
        assert_eq!(num(-0.0), "0.0");
    }

    #[test]
    fn tilt_is_the_same_image_lattice_within_half_a_box() {
        let lx = 9.6647;
        for (off, want) in [
            (0.0, 0.0),
            (1.0, 1.0),
            (4.8, 4.8),
            (4.9, 4.9 - lx),
            (8.2132, 8.2132 - lx),
            (lx, 0.0),
            (lx + 0.3, 0.3),
            (-0.3, -0.3),
            (-5.0, -5.0 + lx),
        ] {
            let t = lammps_tilt(off, lx);
            assert!(
                (t - want).abs() < 1e-12,
                "offset {off}: tilt {t}, want {want}"
            );
            assert!(
                t.abs() <= 0.5 * lx + 1e-12,
                "offset {off}: |tilt| {t} > L/2"
            );
            // an integer number of box lengths apart: the same images
            let k = (off - t) / lx;
            assert!(
                (k - k.round()).abs() < 1e-12,
                "offset {off}: {k} box lengths"
            );
        }
    }
}
