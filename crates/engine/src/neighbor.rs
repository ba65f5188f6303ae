//! Neighbour search: a cell list (cells of edge >= cutoff) used only to build a Verlet half list
//! (each pair once, i < j, sorted by (i, j)) with cutoff d_max + skin. The list is rebuilt when
//! 2 * (largest displacement since the build) + |change of the Lees-Edwards offset| + growth of
//! the diameter + shrink of the box exceeds the skin, which guarantees that no pair closer than
//! contact can be missing from the list. Each pair carries its image indices (fixed between
//! builds) and its contact history (tangential spring); history survives a rebuild by a linear
//! merge of the old and new sorted lists, with no hashing.
//!
//! Across the Lees-Edwards boundary the cells of the row above/below are found per particle
//! from the current offset, so the stencil stays 27 cells (3 x-cells per row) at any offset.

use crate::boundary::SimBox;
use crate::state::State;
use crate::vec3::{norm2, sub, V3};

/// One neighbour pair with its history. `repr(C)`: the AVX2 force loop reads i, j and the
/// image-and-touch word at fixed offsets (asserted below) and gathers the spring from them.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct Pair {
    pub i: u32,
    pub j: u32,
    /// Image of j used: x_j + img . L (+ img_z * offset along x).
    pub img: [i8; 3],
    /// Overlapping at the last force evaluation.
    pub touch: bool,
    /// Tangential spring delta_t (force on i is -k_t delta_t before the cap).
    pub shear: V3,
}

// The layout the AVX2 force loop relies on: i at 0, j at 4, img at 8..11, touch at 11, the
// spring at 16 (two f64 words in), 40 bytes (five f64 words) per pair.
const _: () = {
    use std::mem::{offset_of, size_of};
    assert!(offset_of!(Pair, i) == 0 && offset_of!(Pair, j) == 4);
    assert!(offset_of!(Pair, img) == 8 && offset_of!(Pair, touch) == 11);
    assert!(offset_of!(Pair, shear) == 16 && size_of::<Pair>() == 40);
};

#[derive(Debug, Clone, Default)]
pub struct NeighborList {
    pub pairs: Vec<Pair>,
    scratch: Vec<Pair>,
    cand: Vec<(u32, [i8; 3])>,
    head: Vec<u32>,
    next: Vec<u32>,
    cell_of: Vec<[i32; 3]>,
    pub pos_at_build: Vec<V3>,
    pub offset_at_build: f64,
    pub l_at_build: V3,
    pub dmax_at_build: f64,
    pub cutoff: f64,
    pub skin: f64,
    pub builds: u64,
}

const NONE: u32 = u32::MAX;

impl NeighborList {
    pub fn new(skin: f64) -> NeighborList {
        NeighborList {
            skin,
            ..Default::default()
        }
    }

    /// Does the list have to be rebuilt before the next force evaluation?
    pub fn needs_rebuild(&self, st: &State, bx: &SimBox) -> bool {
        if self.pos_at_build.len() != st.len() {
            return true;
        }
        let mut m2 = 0.0f64;
        for (p, q) in st.pos.iter().zip(&self.pos_at_build) {
            m2 = m2.max(norm2(sub(*p, *q)));
        }
        self.rebuild_due(m2, st.max_radius(), bx)
    }

    /// [`NeighborList::needs_rebuild`] from its two reductions over the particles, taken
    /// elsewhere (fused into the integration, per member of the force team): `max_disp2` the
    /// largest squared displacement since the build, `max_radius` the largest radius (both in
    /// length units). Valid only while `pos_at_build` has one entry per particle.
    pub fn rebuild_due(&self, max_disp2: f64, max_radius: f64, bx: &SimBox) -> bool {
        let shrink = (1.0 - bx.l[0] / self.l_at_build[0])
            .max(1.0 - bx.l[1] / self.l_at_build[1])
            .max(1.0 - bx.l[2] / self.l_at_build[2])
            .max(0.0);
        let grow = (2.0 * max_radius - self.dmax_at_build).max(0.0);
        let used = 2.0 * max_disp2.sqrt()
            + (bx.offset - self.offset_at_build).abs()
            + grow
            + shrink * self.cutoff;
        used >= self.skin || !used.is_finite()
    }

    /// Rebuild from (already wrapped) positions, carrying contact history over. Pairs of two
    /// wall particles are left out (neither is integrated).
    pub fn build(&mut self, st: &State, bx: &SimBox) {
        let n = st.len();
        let dmax = 2.0 * st.max_radius();
        let rc = dmax + self.skin;
        let rc2 = rc * rc;
        self.cutoff = rc;
        std::mem::swap(&mut self.pairs, &mut self.scratch);
        self.pairs.clear();
        let mut nc = [1i32; 3];
        for k in 0..3 {
            nc[k] = ((bx.l[k] / rc).floor() as i32).max(1);
        }
        let periodic = [true, true, bx.periodic_z];
        let small = (0..3).any(|k| periodic[k] && nc[k] < 3);
        if small {
            self.build_brute(st, bx, rc2);
        } else {
            let w = [
                bx.l[0] / nc[0] as f64,
                bx.l[1] / nc[1] as f64,
                bx.l[2] / nc[2] as f64,
            ];
            let ncell = (nc[0] * nc[1] * nc[2]) as usize;
            self.head.clear();
            self.head.resize(ncell, NONE);
            self.next.clear();
            self.next.resize(n, NONE);
            self.cell_of.clear();
            for i in (0..n).rev() {
                let p = st.pos[i];
                let mut c = [0i32; 3];
                for k in 0..3 {
                    c[k] = ((p[k] / w[k]).floor() as i32).clamp(0, nc[k] - 1);
                }
                self.cell_of.push(c);
                let id = ((c[2] * nc[1] + c[1]) * nc[0] + c[0]) as usize;
                self.next[i] = self.head[id];
                self.head[id] = i as u32;
            }
            self.cell_of.reverse();
            for i in 0..n {
                let pi = st.pos[i];
                let ci = self.cell_of[i];
                self.cand.clear();
                // the three y layers of the stencil, wrapped once per particle
                let mut cys = [0i32; 3];
                let mut iys = [0i8; 3];
                for (d, dy) in (-1..=1).enumerate() {
                    (cys[d], iys[d]) = wrap_cell(ci[1] + dy, nc[1]);
                }
                for dz in -1..=1 {
                    let mut cz = ci[2] + dz;
                    let mut iz = 0i8;
                    if cz < 0 {
                        if !bx.periodic_z {
                            continue;
                        }
                        cz += nc[2];
                        iz = -1;
                    } else if cz >= nc[2] {
                        if !bx.periodic_z {
                            continue;
                        }
                        cz -= nc[2];
                        iz = 1;
                    }
                    let (xlo, xhi) = if iz != 0 && bx.offset != 0.0 {
                        let xc = pi[0] - iz as f64 * bx.offset;
                        (
                            ((xc - rc) / w[0]).floor() as i32,
                            ((xc + rc) / w[0]).floor() as i32,
                        )
                    } else {
                        (ci[0] - 1, ci[0] + 1)
                    };
                    for kx in xlo..=xhi {
                        let (cx, ix) = wrap_cell(kx, nc[0]);
                        for (&cy, &iy) in cys.iter().zip(&iys) {
                            let img = [ix, iy, iz];
                            let s = bx.image_shift(img);
                            let id = ((cz * nc[1] + cy) * nc[0] + cx) as usize;
                            let mut j = self.head[id];
                            while j != NONE {
                                let ju = j as usize;
                                if ju > i && (st.mobile[i] || st.mobile[ju]) {
                                    let pj = st.pos[ju];
                                    let d = [
                                        pi[0] - pj[0] - s[0],
                                        pi[1] - pj[1] - s[1],
                                        pi[2] - pj[2] - s[2],
                                    ];
                                    if norm2(d) < rc2 {
                                        self.cand.push((j, img));
                                    }
                                }
                                j = self.next[ju];
                            }
                        }
                    }
                }
                self.cand.sort_unstable_by_key(|c| c.0);
                for &(j, img) in &self.cand {
                    self.pairs.push(Pair {
                        i: i as u32,
                        j,
                        img,
                        touch: false,
                        shear: [0.0; 3],
                    });
                }
            }
        }
        merge_history(&mut self.pairs, &self.scratch);
        self.pos_at_build.clear();
        self.pos_at_build.extend_from_slice(&st.pos);
        self.offset_at_build = bx.offset;
        self.l_at_build = bx.l;
        self.dmax_at_build = dmax;
        self.builds += 1;
    }

    /// O(N^2) fallback for boxes with fewer than 3 cells along a periodic axis (tests with a
    /// handful of particles): minimum image only, valid while L >= 2 cutoff.
    fn build_brute(&mut self, st: &State, bx: &SimBox, rc2: f64) {
        let n = st.len();
        for i in 0..n {
            for j in i + 1..n {
                if !(st.mobile[i] || st.mobile[j]) {
                    continue;
                }
                let (d, img) = bx.min_image(st.pos[i], st.pos[j]);
                if norm2(d) < rc2 {
                    self.pairs.push(Pair {
                        i: i as u32,
                        j: j as u32,
                        img,
                        touch: false,
                        shear: [0.0; 3],
                    });
                }
            }
        }
    }

    /// Load contact history (e.g. from a specimen file): pairs sorted by (i, j). The indices are
    /// slots: a specimen's ids may be imported only while slots are ids (a fresh `Sim`).
    pub fn import_history(&mut self, mut hist: Vec<Pair>) {
        hist.sort_unstable_by_key(|p| (p.i, p.j));
        merge_history(&mut self.pairs, &hist);
    }
}

/// Cell index `k` wrapped into 0..n and the image it lies in (`k.rem_euclid(n)`,
/// `k.div_euclid(n)`), by one comparison in the usual case of a neighbour cell: the two
/// integer divisions per visited cell were most of a list build.
#[inline(always)]
fn wrap_cell(k: i32, n: i32) -> (i32, i8) {
    if (0..n).contains(&k) {
        (k, 0)
    } else if (-n..0).contains(&k) {
        (k + n, -1)
    } else if (n..2 * n).contains(&k) {
        (k - n, 1)
    } else {
        (k.rem_euclid(n), k.div_euclid(n) as i8)
    }
}

/// Copy `touch` and `shear` from `old` to the matching (i, j) pairs of `new`; both sorted.
fn merge_history(new: &mut [Pair], old: &[Pair]) {
    let mut k = 0;
    for p in new.iter_mut() {
        while k < old.len() && (old[k].i, old[k].j) < (p.i, p.j) {
            k += 1;
        }
        if k < old.len() && old[k].i == p.i && old[k].j == p.j {
            p.touch = old[k].touch;
            p.shear = old[k].shear;
        }
    }
}
