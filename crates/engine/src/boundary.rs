//! Boundaries: periodic in x and y; in z either periodic with the Lees-Edwards shift (flow x,
//! gradient z, vorticity y) or closed (walls driver, where frozen wall particles bound the
//! sample). Convention: the periodic image *above* the box (z + L_z) is displaced by
//! `+offset` along x and moves at `+shear_vel = rate * L_z` along x relative to the box, so the
//! affine profile u(z) = rate (z - L_z/2) is continuous across the boundary. The offset is kept
//! unwrapped (continuous in time) between neighbour-list rebuilds and reduced modulo L_x at
//! each rebuild, when positions are wrapped back into [0, L)^3.

use crate::vec3::V3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimBox {
    pub l: V3,
    /// Lees-Edwards x displacement of the image above (length units).
    pub offset: f64,
    /// Lees-Edwards x velocity of the image above relative to the box: rate * L_z.
    pub shear_vel: f64,
    /// Periodic in z (true: periodic or Lees-Edwards; false: walls driver).
    pub periodic_z: bool,
}

impl SimBox {
    pub fn cubic(l: f64) -> SimBox {
        SimBox {
            l: [l; 3],
            offset: 0.0,
            shear_vel: 0.0,
            periodic_z: true,
        }
    }
    pub fn volume(&self) -> f64 {
        self.l[0] * self.l[1] * self.l[2]
    }

    /// Position shift of the periodic image of j with image indices `img` (in box lengths).
    #[inline(always)]
    pub fn image_shift(&self, img: [i8; 3]) -> V3 {
        let (ix, iy, iz) = (img[0] as f64, img[1] as f64, img[2] as f64);
        [
            ix * self.l[0] + iz * self.offset,
            iy * self.l[1],
            iz * self.l[2],
        ]
    }

    /// Wrap one particle into the box, applying the Lees-Edwards position and velocity shift when
    /// it crosses the z boundary. Returns the x-velocity jump applied (for momentum bookkeeping).
    pub fn wrap(&self, p: &mut V3, v: &mut V3) -> f64 {
        let mut jump = 0.0;
        if self.periodic_z {
            while p[2] >= self.l[2] {
                p[2] -= self.l[2];
                p[0] -= self.offset;
                v[0] -= self.shear_vel;
                jump -= self.shear_vel;
            }
            while p[2] < 0.0 {
                p[2] += self.l[2];
                p[0] += self.offset;
                v[0] += self.shear_vel;
                jump += self.shear_vel;
            }
        }
        p[0] = p[0].rem_euclid(self.l[0]);
        p[1] = p[1].rem_euclid(self.l[1]);
        // rem_euclid can return exactly L for tiny negative inputs.
        if p[0] >= self.l[0] {
            p[0] = 0.0;
        }
        if p[1] >= self.l[1] {
            p[1] = 0.0;
        }
        jump
    }

    /// Minimum-image separation x_i - x_j (including the Lees-Edwards shift), with the image
    /// indices of j used. Only for setup, tests and observation; the force loop uses the stored
    /// image of each neighbour pair.
    pub fn min_image(&self, pi: V3, pj: V3) -> (V3, [i8; 3]) {
        let mut d = [pi[0] - pj[0], pi[1] - pj[1], pi[2] - pj[2]];
        let mut img = [0i8; 3];
        if self.periodic_z {
            let iz = (d[2] / self.l[2]).round();
            d[2] -= iz * self.l[2];
            d[0] -= iz * self.offset;
            img[2] = iz as i8;
        }
        let ix = (d[0] / self.l[0]).round();
        d[0] -= ix * self.l[0];
        let iy = (d[1] / self.l[1]).round();
        d[1] -= iy * self.l[1];
        img[0] = ix as i8;
        img[1] = iy as i8;
        (d, img)
    }
}

/// The affine shear flow the displacements are measured against
/// (`crate::neighbor::NeighborList::flow` makes it): the shear strain since the list build and
/// since the last filtering (dimensionless; 0 outside Lees-Edwards shear, where the
/// displacement is the plain one), and the height the flow is measured from (length).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Affine {
    pub strain: [f64; 2],
    pub center: f64,
}

/// Squared displacement of a particle at `p` from its reference position `q`, less the affine
/// shear flow since then: u = (p - q) - strain (q_z - center) e_x (length^2; strain 0 gives
/// |p - q|^2, bit for bit). The neighbour list's criteria ([`crate::neighbor`]) bound how
/// far a pair's separation can have moved from these and the strain.
#[inline(always)]
pub fn affine_disp2(p: V3, q: V3, strain: f64, center: f64) -> f64 {
    let d = [
        (p[0] - q[0]) - strain * (q[2] - center),
        p[1] - q[1],
        p[2] - q[2],
    ];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}
