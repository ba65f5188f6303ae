//! Particle snapshots in the LAMMPS text dump format (`dump custom`), readable by OVITO and the
//! LAMMPS tools: one frame per call, all frames of a run in `DIR/dump.lammpstrj` (written
//! atomically at the end of the run). Columns: id type radius x y z vx vy vz omegax omegay
//! omegaz; type 1 = mobile, 2 = frozen wall particle. Scene units; the box is the orthogonal
//! simulation box (Lees-Edwards images are not drawn; positions are wrapped).

use crate::sim::Sim;
use std::fmt::Write;

/// Append one frame for timestep `step` to `out`.
pub fn frame(out: &mut String, sim: &Sim, step: u64) {
    let st = &sim.st;
    let bx = &sim.bx;
    let zb = if bx.periodic_z { "pp" } else { "ff" };
    let _ = writeln!(
        out,
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}",
        st.len()
    );
    let _ = writeln!(out, "ITEM: BOX BOUNDS pp pp {zb}");
    for k in 0..3 {
        let _ = writeln!(out, "0 {:.10e}", bx.l[k]);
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
        let w = st.omega[i];
        let _ = writeln!(
            out,
            "{} {} {:.6e} {:.9e} {:.9e} {:.9e} {:.6e} {:.6e} {:.6e} {:.6e} {:.6e} {:.6e}",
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
