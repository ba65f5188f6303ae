//! Particle snapshots in the LAMMPS text dump format (`dump custom`), readable by OVITO and the
//! LAMMPS tools (`read_dump`, `rerun`): all frames of a run in `DIR/dump.lammpstrj`.
//!
//! Columns: `id type radius x y z vx vy vz omegax omegay omegaz`, names OVITO maps to its
//! particle properties without a column mapping (Particle Identifier, Particle Type, Radius,
//! Position, Velocity, Angular Velocity); type 1 = mobile, 2 = frozen wall particle. Scene
//! units, positions with 16 significant digits (a contact of the series is a contact in the
//! dump).
//!
//! The box is the sheared cell. Under Lees-Edwards shear it is a LAMMPS triclinic box, `ITEM:
//! BOX BOUNDS xy xz yz pp pp pp`, with tilt xz = the Lees-Edwards offset reduced into
//! [-L_x/2, L_x/2) (the image above the box is displaced by +offset along x, as LAMMPS's edge
//! vector c = (xz, 0, L_z) displaces it) and xy = yz = 0. As LAMMPS writes it, the first two
//! numbers of each bounds line are the bounding box of the parallelepiped (x: min(0, xz) ..
//! L_x + max(0, xz)) and the third is the tilt. Each particle is wrapped into the
//! parallelepiped (x shifted by a multiple of L_x, which the periodicity leaves physically the
//! same), so OVITO's and LAMMPS's minimum image over this cell finds the engine's contacts. The
//! walls driver writes an orthogonal box, periodic in x and y, `ff` in z.
//!
//! A run streams its frames to `DIR/.dump.lammpstrj.part` as they are made (each frame
//! flushed, so it can be watched while the run goes on) and renames that file to
//! `DIR/dump.lammpstrj` when the run ends ([`Stream`]): a dump under the final name is always
//! complete.

use crate::sim::Sim;
use std::fmt::Write;
use std::io::Write as IoWrite;
use std::path::{Path, PathBuf};

/// File name of a run's dump.
pub const DUMP_FILE: &str = "dump.lammpstrj";
/// File name the frames are streamed to before the run ends.
pub const PART_FILE: &str = ".dump.lammpstrj.part";

/// The Lees-Edwards offset as a LAMMPS tilt: reduced modulo `lx` into [-lx/2, lx/2).
pub fn tilt(offset: f64, lx: f64) -> f64 {
    let t = (offset + 0.5 * lx).rem_euclid(lx) - 0.5 * lx;
    if t >= 0.5 * lx {
        -0.5 * lx
    } else {
        t
    }
}

/// Append one frame for timestep `step` to `out`.
pub fn frame(out: &mut String, sim: &Sim, step: u64) {
    let st = &sim.st;
    let bx = &sim.bx;
    let [lx, ly, lz] = bx.l;
    let _ = writeln!(
        out,
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}",
        st.len()
    );
    // Lees-Edwards: the sheared cell as a triclinic box; walls: orthogonal, closed in z
    let xz = if bx.periodic_z {
        tilt(bx.offset, lx)
    } else {
        0.0
    };
    if bx.periodic_z {
        let _ = writeln!(out, "ITEM: BOX BOUNDS xy xz yz pp pp pp");
        let _ = writeln!(
            out,
            "{:.16e} {:.16e} 0\n0 {:.16e} {:.16e}\n0 {:.16e} 0",
            xz.min(0.0),
            lx + xz.max(0.0),
            ly,
            xz,
            lz
        );
    } else {
        let _ = writeln!(out, "ITEM: BOX BOUNDS pp pp ff");
        let _ = writeln!(out, "0 {lx:.16e}\n0 {ly:.16e}\n0 {lz:.16e}");
    }
    let _ = writeln!(
        out,
        "ITEM: ATOMS id type radius x y z vx vy vz omegax omegay omegaz"
    );
    // lines in particle-id order (the engine may have reordered its slots)
    let slot = st.slot_of_id();
    for (id, &s) in slot.iter().enumerate() {
        let i = s as usize;
        let mut p = st.pos[i];
        let mut v = st.vel[i];
        bx.wrap(&mut p, &mut v);
        if xz != 0.0 {
            // into the parallelepiped: lo(z) <= x < lo(z) + L_x with lo(z) = xz z / L_z
            let lo = xz * p[2] / lz;
            p[0] -= ((p[0] - lo) / lx).floor() * lx;
        }
        let w = st.omega[i];
        let _ = writeln!(
            out,
            "{} {} {:.6e} {:.15e} {:.15e} {:.15e} {:.6e} {:.6e} {:.6e} {:.6e} {:.6e} {:.6e}",
            id + 1,
            if st.mobile[i] { 1 } else { 2 },
            st.radius[i],
            p[0],
            p[1],
            p[2],
            v[0],
            v[1],
            v[2],
            w[0],
            w[1],
            w[2]
        );
    }
}

/// The frames of a run streamed to `DIR/.dump.lammpstrj.part`, renamed to
/// `DIR/dump.lammpstrj` by [`Stream::finish`].
#[derive(Debug)]
pub struct Stream {
    file: std::fs::File,
    part: PathBuf,
    dir: PathBuf,
}

impl Stream {
    /// Start the part file in `dir` with the frames made so far (`text`: the first frame, or a
    /// checkpoint's frames when a run resumes; frames past a checkpoint are written again).
    pub fn create(dir: &Path, text: &str) -> std::io::Result<Stream> {
        let part = dir.join(PART_FILE);
        let mut file = std::fs::File::create(&part)?;
        file.write_all(text.as_bytes())?;
        file.flush()?;
        Ok(Stream {
            file,
            part,
            dir: dir.to_path_buf(),
        })
    }

    /// Append `frame` (one or more whole frames) and flush it to the file.
    pub fn append(&mut self, frame: &str) -> std::io::Result<()> {
        self.file.write_all(frame.as_bytes())?;
        self.file.flush()
    }

    /// Sync the part file and rename it to `DIR/dump.lammpstrj`.
    pub fn finish(self) -> std::io::Result<PathBuf> {
        self.file.sync_all()?;
        drop(self.file);
        let path = self.dir.join(DUMP_FILE);
        std::fs::rename(&self.part, &path)?;
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::tilt;

    #[test]
    fn tilt_is_the_offset_reduced_into_half_a_box() {
        let l = 10.0;
        assert_eq!(tilt(0.0, l), 0.0);
        assert_eq!(tilt(3.0, l), 3.0);
        assert_eq!(tilt(-3.0, l), -3.0);
        assert_eq!(tilt(7.0, l), -3.0);
        assert_eq!(tilt(23.0, l), 3.0);
        assert_eq!(tilt(5.0, l), -5.0);
        assert!((tilt(-17.25, l) - 2.75).abs() < 1e-12);
    }
}
