//! Neighbour search: a cell list (cells of edge >= cutoff) used only to build a Verlet half list
//! (each pair once, i < j, sorted by (i, j)) with cutoff d_max + skin. The list is rebuilt when
//! 2 * (largest displacement since the build) + |change of the Lees-Edwards offset| + growth of
//! the diameter + shrink of the box exceeds the skin, which guarantees that no pair closer than
//! contact can be missing from the list. Under Lees-Edwards shear the displacement is measured
//! against the affine flow of the strain since the build, and the offset's term becomes
//! strain x cutoff ([`NeighborList::flow`] derives the bound): the flow's share of the
//! displacement, most of it, no longer uses up the skin. Each pair carries its image indices
//! (fixed between builds) and its contact flag; its tangential spring lives in a parallel
//! array ([`NeighborList::springs`], one aligned [`Spring`] per pair), so that the force loop's
//! contact test streams 12-byte headers and only contacts touch spring rows. History survives
//! a rebuild by a linear merge of the old and new sorted lists, with no hashing.
//!
//! Two levels (when the inner skin is below the skin, [`NeighborList::set_inner_skin`]): the
//! cell search fills an *outer* list with the scene's skin, and the force loop runs over an
//! *inner* list, the outer pairs within d_max + inner skin, filtered again (O(pairs), no cell
//! search) whenever the same criterion with the inner skin, measured since that filtering, is
//! met. The outer list is rebuilt exactly when a one-level list would be (its criterion and
//! reference positions are unchanged), so the wraps and reorders that go with a cell build
//! happen at the same steps. The inner list is a subsequence of the outer one in the same
//! (i, j) order and holds every touching pair, so the forces, summed in pair order over
//! touching pairs only, are the same bit for bit on one thread; the force loop just skips the
//! third of the pairs that are within the skin but far from contact.
//!
//! The search is a half stencil over compressed cell rows (each pair met once, from the rest of
//! its own cell or one of the 13 cells ahead); across the Lees-Edwards boundary the cells of the
//! row above are found per particle from the current offset (3 or 4 x-cells at any offset).

use crate::boundary::{affine_disp2, Affine, SimBox};
use crate::state::State;
use crate::vec3::{norm2, V3};
use serde::{Deserialize, Serialize};

/// One neighbour pair's header: its slots, the image and the contact flag (its spring is the
/// [`Spring`] of the same index in the parallel array). `repr(C)`: the SIMD force loops read
/// i, j and the image-and-touch word at fixed offsets, 12 bytes a pair (asserted below).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct Pair {
    pub i: u32,
    pub j: u32,
    /// Image of j used: x_j + img . L (+ img_z * offset along x).
    pub img: [i8; 3],
    /// Overlapping at the last force evaluation.
    pub touch: bool,
}

impl Pair {
    /// A pair as a list build finds it: not touching (and no spring).
    #[inline(always)]
    pub fn fresh(i: u32, j: u32, img: [i8; 3]) -> Pair {
        Pair {
            i,
            j,
            img,
            touch: false,
        }
    }
}

/// A pair's tangential spring delta_t (force on i is -k_t delta_t before the cap), padded to
/// one aligned 32-byte row (x, y, z, 0) that the SIMD loops load and store whole. The fourth
/// word is always +0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(32))]
pub struct Spring {
    pub shear: V3,
    zero: f64,
}

impl Spring {
    /// No spring.
    pub const ZERO: Spring = Spring {
        shear: [0.0; 3],
        zero: 0.0,
    };

    #[inline(always)]
    pub fn new(shear: V3) -> Spring {
        Spring { shear, zero: 0.0 }
    }
}

// The layouts the SIMD force loops rely on: i at 0, j at 4, img at 8..11, touch at 11, 12
// bytes per pair; a spring's x, y, z at 0, 8, 16 of a 32-byte aligned row.
const _: () = {
    use std::mem::{align_of, offset_of, size_of};
    assert!(offset_of!(Pair, i) == 0 && offset_of!(Pair, j) == 4);
    assert!(offset_of!(Pair, img) == 8 && offset_of!(Pair, touch) == 11);
    assert!(size_of::<Pair>() == 12);
    assert!(offset_of!(Spring, shear) == 0 && offset_of!(Spring, zero) == 24);
    assert!(size_of::<Spring>() == 32 && align_of::<Spring>() == 32);
};

/// The references of a two-level list's last filtering (lengths): the positions, the
/// Lees-Edwards offset, the box and the largest diameter then, and the inner cutoff. Stored as
/// such in checkpoints (those of earlier versions also hold `keep_boundary`, ignored: their
/// inner lists kept every pair across the sheared boundary, a superset of what the criterion
/// needs now).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Filtering {
    pub pos: Vec<V3>,
    pub offset: f64,
    pub l: V3,
    pub dmax: f64,
    pub cutoff: f64,
}

#[derive(Debug, Clone, Default)]
pub struct NeighborList {
    pub pairs: Vec<Pair>,
    /// The springs of `pairs`, index for index.
    pub springs: Vec<Spring>,
    scratch: Vec<Pair>,
    scratch_springs: Vec<Spring>,
    /// Build scratch: each slot's cell (indices and id), the cells as compressed rows (`start`,
    /// `items` and their positions), the pairs as found and sorted, and a counter per cell or
    /// slot.
    cell_of: Vec<[i32; 3]>,
    cell_id: Vec<u32>,
    start: Vec<u32>,
    items: Vec<u32>,
    item_pos: Vec<V3>,
    found: Vec<Found>,
    sorted: Vec<Found>,
    fill: Vec<u32>,
    pub pos_at_build: Vec<V3>,
    pub offset_at_build: f64,
    pub l_at_build: V3,
    pub dmax_at_build: f64,
    pub cutoff: f64,
    pub skin: f64,
    pub builds: u64,
    /// Two levels: the inner skin (length; 0 = one level), the outer list the cell search
    /// found (fresh pairs: no history), and the references of the last filtering into `pairs`
    /// with their count.
    pub inner_skin: f64,
    pub outer: Vec<Pair>,
    /// The springs of `outer`, index for index (zero outside a filtering's write-back).
    pub outer_springs: Vec<Spring>,
    pub filtering: Filtering,
    pub refines: u64,
    /// The outer index of each inner pair (two levels; made by each filtering, or by
    /// [`NeighborList::relink`] for a restored list).
    inner_idx: Vec<u32>,
    /// Test the cell search's candidates and the filtering's pairs eight at a time (AVX-512,
    /// when the CPU has it; the same lists either way). On by default; off for the
    /// comparison in the tests.
    pub simd_search: bool,
}

impl NeighborList {
    pub fn new(skin: f64) -> NeighborList {
        NeighborList {
            skin,
            simd_search: true,
            ..Default::default()
        }
    }

    /// Use two levels with inner skin `s` (length; takes effect at the next build). `s` <= 0
    /// or >= the skin: one level.
    pub fn set_inner_skin(&mut self, s: f64) {
        self.inner_skin = if s > 0.0 && s < self.skin { s } else { 0.0 };
    }

    /// Does the force loop run over an inner list filtered from the outer one?
    pub fn two_level(&self) -> bool {
        self.inner_skin > 0.0
    }

    /// Does the list have to be rebuilt before the next force evaluation?
    pub fn needs_rebuild(&self, st: &State, bx: &SimBox) -> bool {
        if self.pos_at_build.len() != st.len() {
            return true;
        }
        let flow = self.flow(bx);
        let mut m2 = 0.0f64;
        for (p, q) in st.pos.iter().zip(&self.pos_at_build) {
            m2 = m2.max(affine_disp2(*p, *q, flow.strain[0], flow.center));
        }
        self.rebuild_due(m2, st.max_radius(), bx)
    }

    /// The affine flow the displacement criteria subtract: the shear strains (dimensionless)
    /// since the build and since the last filtering, the change of the Lees-Edwards offset over
    /// L_z (0 when nothing shears), measured from the height L_z / 2. With strain s since a
    /// reference, a particle's displacement is measured against the affine flow,
    /// u = (x - x_ref) - s (z_ref - L_z / 2) e_x ([`affine_disp2`]). The height is arbitrary
    /// (it cancels in u_i - u_j); the box's middle keeps u small in a linear velocity profile.
    ///
    /// Why that is enough: for a pair whose separation was d0 at the reference (z component
    /// d0_z, image z index iz), the separation now is
    /// d0 + (u_i - u_j) + s d0_z e_x + iz (s L_z - change of offset) e_x, exactly; with s the
    /// offset's change over L_z the last term is zero, so the separation has moved by at most
    /// 2 max |u| + |s| |d0|. A pair left out (|d0| >= cutoff) is then at least
    /// cutoff (1 - |s|) - 2 max |u| apart, so it is still apart while
    /// 2 max |u| + |s| cutoff + growth of d_max stays below the skin. Under shear most of each
    /// particle's displacement is the flow's, which this no longer charges: the list lasts
    /// about twice as many steps.
    pub fn flow(&self, bx: &SimBox) -> Affine {
        let center = 0.5 * bx.l[2];
        if !(bx.periodic_z && bx.shear_vel != 0.0 && bx.l[2] > 0.0) {
            return Affine {
                strain: [0.0; 2],
                center,
            };
        }
        let s = |o: f64| (bx.offset - o) / bx.l[2];
        Affine {
            strain: [s(self.offset_at_build), s(self.filtering.offset)],
            center,
        }
    }

    /// [`NeighborList::needs_rebuild`] from its two reductions over the particles, taken
    /// elsewhere (fused into the integration, per member of the force team): `max_disp2` the
    /// largest squared displacement since the build, `max_radius` the largest radius (both in
    /// length units). Valid only while `pos_at_build` has one entry per particle.
    pub fn rebuild_due(&self, max_disp2: f64, max_radius: f64, bx: &SimBox) -> bool {
        let r = Reference {
            l: self.l_at_build,
            offset: self.offset_at_build,
            strain: self.flow(bx).strain[0],
            dmax: self.dmax_at_build,
            cutoff: self.cutoff,
        };
        r.used(max_disp2, max_radius, bx) >= self.skin
    }

    /// With two levels: must the inner list be filtered again before the next force
    /// evaluation? `max_disp2` is the largest squared displacement since the last filtering
    /// less the affine flow (measured against `filtering.pos`, [`NeighborList::flow`]),
    /// `max_radius` the largest radius. The criterion of [`NeighborList::rebuild_due`] with
    /// the inner skin and the filtering's references.
    pub fn refine_due(&self, max_disp2: f64, max_radius: f64, bx: &SimBox) -> bool {
        let f = &self.filtering;
        let r = Reference {
            l: f.l,
            offset: f.offset,
            strain: self.flow(bx).strain[1],
            dmax: f.dmax,
            cutoff: f.cutoff,
        };
        r.used(max_disp2, max_radius, bx) >= self.inner_skin
    }

    /// Filter the outer list into `pairs` at the current positions (pairs within d_max + inner
    /// skin, in the outer list's order; NaN separations kept, as the force loop counts them
    /// touching), with their contact history, and renew the inner references. The history is
    /// first written back from the inner list to the outer pairs it came from; the outer pairs
    /// outside the inner list have none (they cannot have touched since the last filtering).
    /// Both passes are branch-free. Only with two levels, after a build.
    pub fn refine(&mut self, st: &State, bx: &SimBox) {
        debug_assert!(self.inner_skin > 0.0);
        debug_assert_eq!(self.inner_idx.len(), self.pairs.len());
        for ((p, s), &k) in self.pairs.iter().zip(&self.springs).zip(&self.inner_idx) {
            self.outer[k as usize].touch = p.touch;
            self.outer_springs[k as usize] = *s;
        }
        self.filter(st, bx);
    }

    /// The filtering of [`NeighborList::refine`] from outer pairs that hold the history.
    fn filter(&mut self, st: &State, bx: &SimBox) {
        let dmax = 2.0 * st.max_radius();
        let rc = dmax + self.inner_skin;
        let rc2 = rc * rc;
        let pos = &st.pos[..];
        let m = self.outer.len();
        // room for every outer pair; whatever the slots hold is overwritten before it is
        // kept, so only new slots are filled (clearing first filled all m: 385 KB at N = 2000)
        self.pairs.resize(m, Pair::fresh(0, 0, [0; 3]));
        self.springs.resize(m, Spring::ZERO);
        self.inner_idx.resize(m, 0);
        let (mut c, mut from) = (0, 0);
        #[cfg(target_arch = "x86_64")]
        if self.simd_search
            && std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && 3 * pos.len() < i32::MAX as usize
        {
            // SAFETY: AVX-512F and VL are available; the pairs' slots index `pos`, 3 x slot
            // fits i32
            (c, from) = unsafe {
                filter512(
                    (&self.outer, &self.outer_springs),
                    pos,
                    bx,
                    rc2,
                    (&mut self.pairs, &mut self.springs),
                    &mut self.inner_idx,
                )
            };
        }
        for (k, p) in self.outer.iter().enumerate().skip(from) {
            let (a, b) = (pos[p.i as usize], pos[p.j as usize]);
            let s = bx.image_shift(p.img);
            let d = [a[0] - b[0] - s[0], a[1] - b[1] - s[1], a[2] - b[2] - s[2]];
            // written always, kept by advancing (no branch on the random outcome)
            self.pairs[c] = *p;
            self.springs[c] = self.outer_springs[k];
            self.inner_idx[c] = k as u32;
            let r2 = norm2(d);
            c += usize::from(r2 < rc2 || r2.is_nan());
        }
        self.pairs.truncate(c);
        self.springs.truncate(c);
        self.inner_idx.truncate(c);
        self.filtering.pos.clear();
        self.filtering.pos.extend_from_slice(&st.pos);
        self.filtering.offset = bx.offset;
        self.filtering.l = bx.l;
        self.filtering.dmax = dmax;
        self.filtering.cutoff = rc;
        self.refines += 1;
    }

    /// Renew the inner list's outer indices (a restored two-level list: the inner pairs must be
    /// a subsequence of the outer ones, matched by i, j and image in order). Errs with the
    /// first inner pair that is not in the outer list.
    pub fn relink(&mut self) -> Result<(), (u32, u32)> {
        // a restored outer list holds no history
        self.outer_springs.clear();
        self.outer_springs.resize(self.outer.len(), Spring::ZERO);
        self.inner_idx.clear();
        let mut k = 0;
        for p in &self.pairs {
            let key = (p.i, p.j, p.img);
            while k < self.outer.len() {
                let o = &self.outer[k];
                if (o.i, o.j, o.img) == key {
                    break;
                }
                k += 1;
            }
            if k == self.outer.len() {
                return Err((p.i, p.j));
            }
            self.inner_idx.push(k as u32);
            k += 1;
        }
        Ok(())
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
        std::mem::swap(&mut self.springs, &mut self.scratch_springs);
        self.pairs.clear();
        self.springs.clear();
        let mut nc = [1i32; 3];
        for k in 0..3 {
            nc[k] = ((bx.l[k] / rc).floor() as i32).max(1);
        }
        let periodic = [true, true, bx.periodic_z];
        let small = (0..3).any(|k| periodic[k] && nc[k] < 3);
        if small {
            self.build_brute(st, bx, rc2);
            self.springs.resize(self.pairs.len(), Spring::ZERO);
            merge_history(
                (&mut self.pairs, &mut self.springs),
                (&self.scratch, &self.scratch_springs),
            );
        } else {
            let w = [
                bx.l[0] / nc[0] as f64,
                bx.l[1] / nc[1] as f64,
                bx.l[2] / nc[2] as f64,
            ];
            let ncell = (nc[0] * nc[1] * nc[2]) as usize;
            // cells as compressed rows: the slots of cell c are items[start[c]..start[c + 1]],
            // ascending, with their positions alongside (contiguous loads in the search)
            self.cell_of.clear();
            self.cell_id.clear();
            self.start.clear();
            self.start.resize(ncell + 1, 0);
            for p in &st.pos {
                let mut c = [0i32; 3];
                for k in 0..3 {
                    c[k] = ((p[k] / w[k]).floor() as i32).clamp(0, nc[k] - 1);
                }
                let id = ((c[2] * nc[1] + c[1]) * nc[0] + c[0]) as u32;
                self.cell_of.push(c);
                self.cell_id.push(id);
                self.start[id as usize + 1] += 1;
            }
            for c in 0..ncell {
                self.start[c + 1] += self.start[c];
            }
            self.items.clear();
            self.items.resize(n, 0);
            self.item_pos.clear();
            self.item_pos.resize(n, [0.0; 3]);
            self.fill.clear();
            self.fill.extend_from_slice(&self.start[..ncell]);
            for i in 0..n {
                let c = self.cell_id[i] as usize;
                let at = self.fill[c] as usize;
                self.items[at] = i as u32;
                self.item_pos[at] = st.pos[i];
                self.fill[c] += 1;
            }
            // Half stencil: each particle looks at the rest of its own cell and at the 13
            // cells "ahead" of it (x + 1; y + 1 with three x; z + 1 with three y and the x
            // cells of the row above, shifted by the Lees-Edwards offset when that row is an
            // image), so each pair is met once. Stored as (lower slot, higher slot) with the
            // image of the higher; for a pair met from its higher slot the separation is the
            // exact negation of the one from the lower (IEEE subtraction and the image shift
            // are odd), so the list is the one a full 27-cell search keeps, bit for bit.
            let mut found = std::mem::take(&mut self.found);
            found.clear();
            let grid = Grid {
                nc,
                w,
                rc,
                rc2,
                bx,
                pos: &st.pos,
                mobile: &st.mobile,
                cell_of: &self.cell_of,
                cell_id: &self.cell_id,
                start: &self.start,
                items: &self.items,
                item_pos: &self.item_pos,
            };
            grid.search(&mut found, self.simd_search);
            self.found = found;
            // sorted by (i, j): counted out by i, then each particle's few by j
            self.fill.clear();
            self.fill.resize(n + 1, 0);
            for p in &self.found {
                self.fill[p.i as usize + 1] += 1;
            }
            for i in 0..n {
                self.fill[i + 1] += self.fill[i];
            }
            // the 12-byte records are sorted, not the pairs and their springs (every slot is
            // written below, so only new ones are filled)
            self.sorted.resize(self.found.len(), Found::default());
            for p in &self.found {
                let at = &mut self.fill[p.i as usize];
                self.sorted[*at as usize] = *p;
                *at += 1;
            }
            let mut a = 0;
            for i in 0..n {
                let b = self.fill[i] as usize;
                sort_by_j(&mut self.sorted[a..b]);
                a = b;
            }
            // the pairs in that order, with the history of the old list (one level: all of
            // it; two: the inner one, the only pairs that have any) merged in the same pass
            expand_with_history(
                &self.sorted,
                (&self.scratch, &self.scratch_springs),
                (&mut self.pairs, &mut self.springs),
            );
        }
        self.pos_at_build.clear();
        self.pos_at_build.extend_from_slice(&st.pos);
        self.offset_at_build = bx.offset;
        self.l_at_build = bx.l;
        self.dmax_at_build = dmax;
        self.builds += 1;
        if self.inner_skin > 0.0 {
            std::mem::swap(&mut self.pairs, &mut self.outer);
            std::mem::swap(&mut self.springs, &mut self.outer_springs);
            self.filter(st, bx);
        } else {
            self.outer.clear();
            self.outer_springs.clear();
        }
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
                    self.pairs.push(Pair::fresh(i as u32, j as u32, img));
                }
            }
        }
    }

    /// Load contact history (e.g. from a specimen file): pairs with their springs, in any
    /// order. The indices are slots: a specimen's ids may be imported only while slots are ids
    /// (a fresh `Sim`).
    pub fn import_history(&mut self, mut hist: Vec<(Pair, Spring)>) {
        hist.sort_unstable_by_key(|(p, _)| (p.i, p.j));
        let (p, s): (Vec<Pair>, Vec<Spring>) = hist.into_iter().unzip();
        merge_history((&mut self.pairs, &mut self.springs), (&p, &s));
    }

    /// The pairs with their springs, as records (checkpoints, tests).
    pub fn with_springs(&self) -> impl Iterator<Item = (&Pair, &Spring)> {
        self.pairs.iter().zip(&self.springs)
    }
}

/// The cell grid of one build, borrowed for the search: cells per axis and their edges, the
/// cutoff and its square, the box, the slots' positions and mobility, each slot's cell, and
/// the cells as compressed rows (`start`, `items`, `item_pos`).
struct Grid<'a> {
    nc: [i32; 3],
    w: V3,
    rc: f64,
    rc2: f64,
    bx: &'a SimBox,
    pos: &'a [V3],
    mobile: &'a [bool],
    cell_of: &'a [[i32; 3]],
    cell_id: &'a [u32],
    start: &'a [u32],
    items: &'a [u32],
    item_pos: &'a [V3],
}

impl Grid<'_> {
    /// The half-stencil search of every slot into `found` (see [`NeighborList::build`]),
    /// with the candidate test eight at a time in AVX-512 when `simd` (and the CPU has it).
    fn search(&self, found: &mut Vec<Found>, simd: bool) {
        #[cfg(target_arch = "x86_64")]
        if simd && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F is available
            unsafe { self.search_avx512(found) };
            return;
        }
        let _ = simd;
        self.search_impl::<false>(found);
    }

    /// [`Grid::search`] compiled for AVX-512F.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn search_avx512(&self, found: &mut Vec<Found>) {
        self.search_impl::<true>(found);
    }

    #[inline(always)]
    fn search_impl<const SIMD: bool>(&self, found: &mut Vec<Found>) {
        for i in 0..self.pos.len() {
            let pi = self.pos[i];
            let ci = self.cell_of[i];
            let own = self.cell_id[i] as usize;
            let mi = self.mobile[i];
            let (c0, c1) = (self.start[own] as usize, self.start[own + 1] as usize);
            // the rest of its own cell: higher slots only (the cell is ascending)
            let me = c0 + self.items[c0..c1].partition_point(|&j| (j as usize) <= i);
            self.within::<SIMD>(found, (i, pi, mi), me, c1, [0.0; 3], [0; 3]);
            // the 13 cells ahead, as (z offset, y offset, x range)
            self.visit::<SIMD>(found, (i, pi, mi), ci, 0, 0, ci[0] + 1, ci[0] + 1);
            self.visit::<SIMD>(found, (i, pi, mi), ci, 0, 1, ci[0] - 1, ci[0] + 1);
            for dy in -1..=1 {
                self.visit::<SIMD>(found, (i, pi, mi), ci, 1, dy, ci[0] - 1, ci[0] + 1);
            }
        }
    }

    /// The cells (z + dz, y + dy, x in xlo..=xhi) from slot `me.0`'s cell `ci`, wrapped into
    /// the box with their images; the x range of the row above a sheared boundary is found
    /// from the current offset instead.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the slot, its cell and the cell range
    fn visit<const SIMD: bool>(
        &self,
        found: &mut Vec<Found>,
        me: (usize, V3, bool),
        ci: [i32; 3],
        dz: i32,
        dy: i32,
        xlo: i32,
        xhi: i32,
    ) {
        let (nc, bx, w, rc) = (self.nc, self.bx, self.w, self.rc);
        let pi = me.1;
        let mut cz = ci[2] + dz;
        let mut iz = 0i8;
        if cz >= nc[2] {
            if !bx.periodic_z {
                return;
            }
            cz -= nc[2];
            iz = 1;
        }
        let (cy, iy) = wrap_cell(ci[1] + dy, nc[1]);
        let (xlo, xhi) = if iz != 0 && bx.offset != 0.0 {
            let xc = pi[0] - iz as f64 * bx.offset;
            (
                ((xc - rc) / w[0]).floor() as i32,
                ((xc + rc) / w[0]).floor() as i32,
            )
        } else {
            (xlo, xhi)
        };
        // runs of x cells with one image: consecutive cells of a row, whose slots are
        // contiguous (cells are numbered x first), searched as one range, in the order of a
        // cell-by-cell search
        let row = ((cz * nc[1] + cy) * nc[0]) as usize;
        let mut kx = xlo;
        while kx <= xhi {
            let (cx, ix) = wrap_cell(kx, nc[0]);
            let last = (xhi - kx).min(nc[0] - 1 - cx);
            kx += last + 1;
            let img = [ix, iy, iz];
            let s = bx.image_shift(img);
            let (a, b) = (
                self.start[row + cx as usize] as usize,
                self.start[row + (cx + last) as usize + 1] as usize,
            );
            self.within::<SIMD>(found, me, a, b, s, img);
        }
    }

    /// Append to `found` the pairs of slot i (`me`: slot, position, mobile) with the
    /// candidates `items[a..b]` whose image (index `img`, shift `s`) lies within the cutoff
    /// and of which one moves, as (lower slot, higher slot) with the image of the higher.
    /// Separation x_i - x_j - s, squared as `vec3::norm2` does: for a pair met from its higher
    /// slot it is the exact negation of the one from the lower, so the list does not depend on
    /// which slot met it. The scalar test is branch-free: every candidate is written at the
    /// end (12 bytes, [`Found`]) and kept by advancing the length (a branch on the ~17 % kept
    /// mispredicted; with 40-byte pairs written for every candidate the rebuild took 806 us
    /// instead of 638 us at N = 2000). With SIMD, eight candidates at a time: their positions
    /// by three loads and six permutes, the same operations lane-wise, and only the kept
    /// lanes written.
    #[inline(always)]
    fn within<const SIMD: bool>(
        &self,
        found: &mut Vec<Found>,
        me: (usize, V3, bool),
        a: usize,
        b: usize,
        s: V3,
        img: [i8; 3],
    ) {
        let (items, pos) = (&self.items[a..b], &self.item_pos[a..b]);
        // the SIMD test writes up to eight records past the last kept one
        found.reserve(items.len() + 8);
        #[cfg(target_arch = "x86_64")]
        if SIMD && me.2 {
            // SAFETY: the caller runs with AVX-512F (`search_avx512`); room for every
            // candidate reserved above
            unsafe { within512(found, me.0, me.1, items, pos, s, img, self.rc2) };
            return;
        }
        let (i, pi, mi) = me;
        let mut len = found.len();
        let out = found.spare_capacity_mut().as_mut_ptr();
        let start = len;
        for (&j, pj) in items.iter().zip(pos) {
            let d = [
                pi[0] - pj[0] - s[0],
                pi[1] - pj[1] - s[1],
                pi[2] - pj[2] - s[2],
            ];
            let keep = (norm2(d) < self.rc2) & (mi | self.mobile[j as usize]);
            // SAFETY: reserved room for every candidate; slot len - start of the spare part
            unsafe { (*out.add(len - start)).write(Found::of(i, j, img)) };
            len += keep as usize;
        }
        // SAFETY: entries start..len were written above
        unsafe { found.set_len(len) };
    }
}

/// The candidate test of [`Grid::within`] for a mobile slot i, eight candidates at a time.
///
/// # Safety
/// The CPU must support AVX-512F; `found` has room for `items.len() + 8` more entries;
/// `pos.len() == items.len()`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the slot, the candidates and the image
unsafe fn within512(
    found: &mut Vec<Found>,
    i: usize,
    pi: V3,
    items: &[u32],
    pos: &[V3],
    s: V3,
    img: [i8; 3],
    rc2: f64,
) {
    use std::arch::x86_64::*;
    debug_assert!(pos.len() == items.len() && found.capacity() - found.len() >= items.len() + 8);
    let n = items.len();
    // x, y, z of eight (x, y, z) records in three vectors: the first six (five) lanes from
    // the first two vectors, the rest from the third
    const PERM: [[i64; 8]; 6] = [
        [0, 3, 6, 9, 12, 15, 0, 0],
        [0, 1, 2, 3, 4, 5, 10, 13],
        [1, 4, 7, 10, 13, 0, 0, 0],
        [0, 1, 2, 3, 4, 8, 11, 14],
        [2, 5, 8, 11, 14, 0, 0, 0],
        [0, 1, 2, 3, 4, 9, 12, 15],
    ];
    // SAFETY: 64-byte reads of the table's rows
    let (x01, x2, y01, y2, z01, z2) = unsafe {
        let t = PERM.as_ptr() as *const __m512i;
        (
            _mm512_loadu_si512(t),
            _mm512_loadu_si512(t.add(1)),
            _mm512_loadu_si512(t.add(2)),
            _mm512_loadu_si512(t.add(3)),
            _mm512_loadu_si512(t.add(4)),
            _mm512_loadu_si512(t.add(5)),
        )
    };
    let (px, py, pz) = (
        _mm512_set1_pd(pi[0]),
        _mm512_set1_pd(pi[1]),
        _mm512_set1_pd(pi[2]),
    );
    let (sx, sy, sz) = (
        _mm512_set1_pd(s[0]),
        _mm512_set1_pd(s[1]),
        _mm512_set1_pd(s[2]),
    );
    let cut = _mm512_set1_pd(rc2);
    // Found records as 32-bit words: (lo, hi, image word); record t takes lo t (lane t of
    // lohi), hi t (lane 8 + t) and the image word t (lane t of the second source, 16 + t)
    const REC: [[i32; 16]; 2] = {
        let mut r = [[0i32; 16]; 2];
        let mut p = 0;
        while p < 32 {
            let (t, c) = ((p / 3) as i32, p % 3);
            if p < 24 {
                r[p / 16][p % 16] = [t, 8 + t, 16 + t][c];
            }
            p += 1;
        }
        r
    };
    let word = |m: [i8; 3]| i32::from_le_bytes([m[0] as u8, m[1] as u8, m[2] as u8, 0]);
    let (w_up, w_dn) = (
        _mm512_set1_epi32(word(img)),
        _mm512_set1_epi32(word([-img[0], -img[1], -img[2]])),
    );
    let iv = _mm512_set1_epi32(i as i32);
    // SAFETY: 64-byte reads of the table's rows
    let (rec0, rec1) = unsafe {
        let t = REC.as_ptr() as *const __m512i;
        (_mm512_loadu_si512(t), _mm512_loadu_si512(t.add(1)))
    };
    let base = pos.as_ptr() as *const f64;
    let mut len = found.len();
    let out = found.as_mut_ptr();
    let mut k = 0;
    while k < n {
        let r = (n - k).min(8);
        // the 3 r words of candidates k..k + r, masked past the end
        let words = 3 * r;
        let m = |from: usize| -> __mmask8 {
            let c = words.saturating_sub(from).min(8);
            ((1u32 << c) - 1) as __mmask8
        };
        // SAFETY: the masks cover words of pos[k..k + r] only
        let (v0, v1, v2) = unsafe {
            let at = base.add(3 * k);
            (
                _mm512_maskz_loadu_pd(m(0), at),
                _mm512_maskz_loadu_pd(m(8), at.add(8)),
                _mm512_maskz_loadu_pd(m(16), at.add(16)),
            )
        };
        let x = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, x01, v1), x2, v2);
        let y = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, y01, v1), y2, v2);
        let z = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, z01, v1), z2, v2);
        let d0 = _mm512_sub_pd(_mm512_sub_pd(px, x), sx);
        let d1 = _mm512_sub_pd(_mm512_sub_pd(py, y), sy);
        let d2 = _mm512_sub_pd(_mm512_sub_pd(pz, z), sz);
        let r2 = _mm512_add_pd(
            _mm512_add_pd(_mm512_mul_pd(d0, d0), _mm512_mul_pd(d1, d1)),
            _mm512_mul_pd(d2, d2),
        );
        let keep = (_mm512_cmp_pd_mask::<_CMP_LT_OQ>(r2, cut) as u32 & ((1u32 << r) - 1)) as u16;
        // the kept lanes' records (Found::of lane-wise), left-packed and written as 24 words
        // whatever their number (a loop over the kept lanes mispredicted its count)
        // SAFETY: items[k..k + r]; the 96 bytes written lie within the room reserved
        unsafe {
            let jv = _mm512_maskz_loadu_epi32(
                ((1u32 << r) - 1) as u16,
                items.as_ptr().add(k) as *const i32,
            );
            let up = _mm512_cmpgt_epu32_mask(jv, iv);
            let lo = _mm512_maskz_compress_epi32(keep, _mm512_min_epu32(iv, jv));
            let hi = _mm512_maskz_compress_epi32(keep, _mm512_max_epu32(iv, jv));
            let w = _mm512_maskz_compress_epi32(keep, _mm512_mask_blend_epi32(up, w_dn, w_up));
            let lohi = _mm512_inserti64x4::<1>(lo, _mm512_castsi512_si256(hi));
            let at = out.add(len) as *mut i32;
            _mm512_storeu_si512(at as *mut __m512i, _mm512_permutex2var_epi32(lohi, rec0, w));
            _mm256_storeu_si256(
                at.add(16) as *mut __m256i,
                _mm512_castsi512_si256(_mm512_permutex2var_epi32(lohi, rec1, w)),
            );
        }
        len += keep.count_ones() as usize;
        k += 8;
    }
    // SAFETY: entries up to len were written above
    unsafe { found.set_len(len) };
}

/// Pairs into SIMD lanes, for the AVX-512 loops over pair lists (the force kernel's contact
/// test and [`filter512`]): the pairs' header words and their separations, read per pair as
/// rows and transposed, in the layout of [`Pair`] this module defines.
#[cfg(target_arch = "x86_64")]
pub(crate) mod rows512 {
    use super::Pair;
    use std::arch::x86_64::*;

    /// i, j and the image-and-touch word of the eight pairs `p` in lanes: the eight 12-byte
    /// headers are 24 consecutive 32-bit words, read by one 512-bit and one 256-bit load and
    /// dealt into the three vectors by three two-source permutes (every third word), instead
    /// of three 8-lane gathers or a load per pair.
    ///
    /// # Safety
    /// The CPU must support AVX-512F and VL; `p` holds at least eight pairs.
    #[inline(always)]
    pub(crate) unsafe fn headers(p: &[Pair]) -> (__m256i, __m256i, __m256i) {
        const _: () = assert!(std::mem::size_of::<Pair>() == 12);
        const _: () = assert!(std::mem::offset_of!(Pair, img) == 8);
        assert!(p.len() >= 8);
        let at = p.as_ptr() as *const i32;
        // SAFETY: words 0..24 are the first eight pairs
        let (a, b) = unsafe {
            (
                _mm512_loadu_si512(at as *const _),
                _mm512_zextsi256_si512(_mm256_loadu_si256(at.add(16) as *const __m256i)),
            )
        };
        // word 3 l + c of the 24 (indices 16.. select from b), in the low eight lanes
        let every3 = |c: i32| {
            _mm512_setr_epi32(
                c,
                3 + c,
                6 + c,
                9 + c,
                12 + c,
                15 + c,
                18 + c,
                21 + c,
                0,
                0,
                0,
                0,
                0,
                0,
                0,
                0,
            )
        };
        let deal = |c| _mm512_castsi512_si256(_mm512_permutex2var_epi32(a, every3(c), b));
        (deal(0), deal(1), deal(2))
    }

    /// x_i - x_j of the eight pairs `p` in lanes, by rows instead of gathers: per pair one
    /// masked 256-bit load of each position (x, y, z, 0: nothing read past the particle),
    /// their difference (the scalar loop's first subtraction), two pairs' rows in one 512-bit
    /// vector, and the four vectors transposed into three (seven shuffles). It replaces six gathers (48 loads).
    ///
    /// # Safety
    /// The CPU must support AVX-512F and VL; `pos` must point to the positions, holding the
    /// particles of `p` (at least eight pairs).
    #[inline(always)]
    pub(crate) unsafe fn sep_rows(pos: *const f64, p: &[Pair]) -> [__m512d; 3] {
        let ld = |q: *const f64| unsafe { _mm256_maskz_loadu_pd(0b0111, q) };
        let row = |a: &Pair| unsafe {
            _mm256_sub_pd(ld(pos.add(3 * a.i as usize)), ld(pos.add(3 * a.j as usize)))
        };
        let two =
            |a: &Pair, b: &Pair| _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(row(a)), row(b));
        // vector m: pair 2m's row (x, y, z, 0), then pair 2m + 1's
        let c = [
            two(&p[0], &p[1]),
            two(&p[2], &p[3]),
            two(&p[4], &p[5]),
            two(&p[6], &p[7]),
        ];
        lanes3(c)
    }

    /// Eight (x, y, z, _) rows, two to a vector (rows 2m and 2m + 1 in vector m), as three
    /// vectors of eight lanes (seven shuffles).
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[inline(always)]
    pub(crate) unsafe fn lanes3(c: [__m512d; 4]) -> [__m512d; 3] {
        let q = |x, y, ix| _mm512_permutex2var_pd(x, ix, y);
        // pairs 0-3 (from c[0], c[1]) and 4-7: x of the four, then y; z twice
        let xy = _mm512_set_epi64(13, 9, 5, 1, 12, 8, 4, 0);
        let zz = _mm512_set_epi64(14, 10, 6, 2, 14, 10, 6, 2);
        let (a, b) = (q(c[0], c[1], xy), q(c[2], c[3], xy));
        let (az, bz) = (q(c[0], c[1], zz), q(c[2], c[3], zz));
        [
            _mm512_shuffle_f64x2::<0x44>(a, b),
            _mm512_shuffle_f64x2::<0xEE>(a, b),
            _mm512_shuffle_f64x2::<0x44>(az, bz),
        ]
    }
}

/// The filtering loop of [`NeighborList::filter`] over whole groups of eight outer pairs:
/// the same separation and test as the scalar loop (lane-wise, the image shift as
/// `SimBox::image_shift` computes it), the headers and positions read as rows and transposed
/// (as the force kernel reads them: `force::avx2::headers`, `sep_rows`), and the same
/// branch-free writes (every pair written at `c`, kept by advancing). Returns (pairs kept,
/// outer pairs done); the scalar loop does the rest.
///
/// # Safety
/// The CPU must support AVX-512F and VL; every slot of `outer` indexes `pos`, and 3
/// `pos.len()` fits an i32; `inner` and `idx` are at least as long as `outer`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl")]
unsafe fn filter512(
    (outer, outer_springs): (&[Pair], &[Spring]),
    pos: &[V3],
    bx: &SimBox,
    rc2: f64,
    (inner, springs): (&mut [Pair], &mut [Spring]),
    idx: &mut [u32],
) -> (usize, usize) {
    use std::arch::x86_64::*;
    assert!(inner.len() >= outer.len() && idx.len() >= outer.len());
    assert!(springs.len() >= outer.len() && outer_springs.len() == outer.len());
    let m = outer.len();
    let main = m - m % 8;
    let s = _mm512_set1_pd;
    let (l0, l1, l2, off, cut) = (s(bx.l[0]), s(bx.l[1]), s(bx.l[2]), s(bx.offset), s(rc2));
    let base = pos.as_ptr() as *const f64;
    let mut c = 0;
    let mut k = 0;
    while k < main {
        // SAFETY: AVX-512F and VL; pairs k..k + 8 are in `outer`; their slots index `pos`
        let (dp, words) = unsafe {
            let group = &outer[k..k + 8];
            (rows512::sep_rows(base, group), rows512::headers(group).2)
        };
        // image bytes 0, 1, 2 of each word, sign-extended, exactly as `i8 as f64`
        let ix = _mm512_cvtepi32_pd(_mm256_srai_epi32::<24>(_mm256_slli_epi32::<24>(words)));
        let iy = _mm512_cvtepi32_pd(_mm256_srai_epi32::<24>(_mm256_slli_epi32::<16>(words)));
        let iz = _mm512_cvtepi32_pd(_mm256_srai_epi32::<24>(_mm256_slli_epi32::<8>(words)));
        let (add, sub, mul) = (_mm512_add_pd, _mm512_sub_pd, _mm512_mul_pd);
        let sx = add(mul(ix, l0), mul(iz, off));
        let d0 = sub(dp[0], sx);
        let d1 = sub(dp[1], mul(iy, l1));
        let d2 = sub(dp[2], mul(iz, l2));
        let r2 = add(add(mul(d0, d0), mul(d1, d1)), mul(d2, d2));
        // near unless r2 >= rc2 (NaN counts as near, as in the scalar loop)
        let keep = _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(r2, cut) as u32;
        for l in 0..8 {
            // c <= k + l < m: in bounds
            inner[c] = outer[k + l];
            springs[c] = outer_springs[k + l];
            idx[c] = (k + l) as u32;
            c += ((keep >> l) & 1) as usize;
        }
        k += 8;
    }
    (c, main)
}

/// A pair as the cell search finds it (12 bytes: the scalar test writes every candidate, see
/// [`Grid::within`]).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C)]
struct Found {
    i: u32,
    j: u32,
    img: [i8; 3],
}

impl Found {
    /// The pair of slot i with candidate j seen through image `img`: (lower slot, higher
    /// slot) with the image of the higher.
    #[inline(always)]
    fn of(i: usize, j: u32, img: [i8; 3]) -> Found {
        if j as usize > i {
            Found {
                i: i as u32,
                j,
                img,
            }
        } else {
            Found {
                i: j,
                j: i as u32,
                img: [-img[0], -img[1], -img[2]],
            }
        }
    }
}

/// What a list's validity is measured against: the box, the Lees-Edwards offset (None: the
/// offset moves no pair the list can miss) and the largest diameter when it was made, and its
/// cutoff (lengths).
struct Reference {
    l: V3,
    /// The Lees-Edwards offset then.
    offset: f64,
    /// The strain the displacements were measured against ([`NeighborList::flow`]).
    strain: f64,
    dmax: f64,
    cutoff: f64,
}

impl Reference {
    /// How much of a skin is used up: 2 x (largest displacement less the affine flow of
    /// `strain`) + |strain| x cutoff + |change of the offset - strain x L_z| + growth of the
    /// largest diameter + shrink of the box x cutoff (infinite if any is NaN). With strain 0:
    /// 2 x (largest displacement) + |change of the offset| + growth + shrink.
    fn used(&self, max_disp2: f64, max_radius: f64, bx: &SimBox) -> f64 {
        let shrink = (1.0 - bx.l[0] / self.l[0])
            .max(1.0 - bx.l[1] / self.l[1])
            .max(1.0 - bx.l[2] / self.l[2])
            .max(0.0);
        let grow = (2.0 * max_radius - self.dmax).max(0.0);
        let flow = self.strain.abs() * self.cutoff;
        let moved = ((bx.offset - self.offset) - self.strain * bx.l[2]).abs();
        let used = 2.0 * max_disp2.sqrt() + moved + flow + grow + shrink * self.cutoff;
        if used.is_finite() {
            used
        } else {
            f64::INFINITY
        }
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

/// Insertion sort of one particle's few records by j (a handful: no call into the general
/// sort per particle).
#[inline]
fn sort_by_j(a: &mut [Found]) {
    for k in 1..a.len() {
        let x = a[k];
        let mut m = k;
        while m > 0 && a[m - 1].j > x.j {
            a[m] = a[m - 1];
            m -= 1;
        }
        a[m] = x;
    }
}

/// A sorted list's pairs looked up in (i, j) order, one pass for a whole sorted list: the
/// contact history a rebuilt list takes over from the old one.
struct History<'a> {
    old: &'a [Pair],
    k: usize,
}

impl<'a> History<'a> {
    fn of(old: &'a [Pair]) -> History<'a> {
        History { old, k: 0 }
    }

    /// The index of the old pair (i, j), if any; calls must come in ascending (i, j).
    #[inline(always)]
    fn find(&mut self, i: u32, j: u32) -> Option<usize> {
        let key = |i: u32, j: u32| (u64::from(i) << 32) | u64::from(j);
        let want = key(i, j);
        while self.k < self.old.len() && key(self.old[self.k].i, self.old[self.k].j) < want {
            self.k += 1;
        }
        let k = self.k;
        self.old.get(k).filter(|o| key(o.i, o.j) == want).map(|_| k)
    }
}

/// The (i, j)-sorted records `found` as pairs and springs into `out`, each with the `touch`
/// and spring of the matching pair of the sorted `old` list, in one pass.
fn expand_with_history(
    found: &[Found],
    (old, old_springs): (&[Pair], &[Spring]),
    (out, out_springs): (&mut Vec<Pair>, &mut Vec<Spring>),
) {
    out.clear();
    out.reserve(found.len());
    out_springs.clear();
    out_springs.reserve(found.len());
    let mut h = History::of(old);
    for f in found {
        let mut p = Pair::fresh(f.i, f.j, f.img);
        let mut s = Spring::ZERO;
        if let Some(k) = h.find(f.i, f.j) {
            p.touch = old[k].touch;
            s = old_springs[k];
        }
        out.push(p);
        out_springs.push(s);
    }
}

/// Copy `touch` and the spring from `old` to the matching (i, j) pairs of `new`; both sorted.
fn merge_history(
    (new, new_springs): (&mut [Pair], &mut [Spring]),
    (old, old_springs): (&[Pair], &[Spring]),
) {
    let mut h = History::of(old);
    for (p, s) in new.iter_mut().zip(new_springs.iter_mut()) {
        if let Some(k) = h.find(p.i, p.j) {
            p.touch = old[k].touch;
            *s = old_springs[k];
        }
    }
}
