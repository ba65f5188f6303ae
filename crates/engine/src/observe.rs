//! Observables of one sample (series format columns, see `granshear_series`), computed only at
//! sampling steps from the state and the per-pair forces of an observation step:
//! * Z = sum of contacts of the measured particles / their number (= 2C/N in Lees-Edwards),
//!   floaters and rattlers included as in the paper; Z_nr after recursively removing particles
//!   with fewer than 2 contacts;
//! * stress sigma = (1/V) [sum_i m_i v'_i v'_i + sum_c r_ij f_ij] (compression positive),
//!   v' = v - u(z) about the streaming profile u(z) = rate (z - L_z/2) e_x, r_ij = x_i - x_j,
//!   f_ij the force on i; p = tr(sigma)/3;
//! * T = <|v'|^2>/3; kinetic energy (translation about u(z) plus rotation) and spring energy
//!   per particle; fraction of sliding contacts; largest overlap;
//! * the rotational share of that kinetic energy, E_rot / (E_trans' + E_rot) with
//!   E_rot = sum I |omega|^2 / 2 (raw spins) and E_trans' = sum m |v'|^2 / 2;
//! * the mean over the contacts of |F_t| / |F_n|, F_n = (f . n) n and F_t = f - F_n the normal
//!   and tangential parts of the contact's total force f along n = d / |d|, f as the
//!   observation step's contact law applied it (half-step velocities, the spring after the
//!   step's update and Coulomb cap); the contacts are the pairs with positive overlap, wall
//!   particles' included, those with F_n = 0 left out, weighted as the contact count (below).
//!
//! All results are made dimensionless with d, rho_p, k_n (paper, section 2) via
//! `granshear_scene::Scales`. For the walls driver only mobile particles whose centre is in the
//! central region (z in [z_lo, z_hi)) count, and V is that region's volume. Contacts are shared
//! out by the per-atom convention of LAMMPS `compute stress/atom`: each particle in the region
//! takes half of each of its contacts, so a contact with both particles inside counts whole, one
//! with one particle inside counts one half (its virial r_ij f_ij, spring energy, contact count
//! and sliding count alike; the `contacts` column is then half the summed contact numbers of the
//! particles inside, as in the peer decks). The largest overlap is over the contacts of the
//! particles inside. In Lees-Edwards every particle is inside and every contact counts whole.
//! (Before, a contact counted whole when its midpoint was inside: 0.6 % apart in p from the peer
//! decks' per-atom estimator on the same state, N = 1000.)

use crate::contact::ContactLaw;
use crate::force::PairObs;
use crate::neighbor::{Pair, Spring};
use crate::sim::Sim;
use crate::vec3::norm2;
use granshear_scene::Scales;
use granshear_series::Sample;

/// Measurement region in z (all of the box for Lees-Edwards).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    pub z_lo: f64,
    pub z_hi: f64,
    /// Only count mobile particles.
    pub mobile_only: bool,
    /// Whole box (Lees-Edwards: no filter; positions may sit just outside [0, L) between
    /// rebuilds).
    pub whole: bool,
}

impl Region {
    pub fn whole() -> Region {
        Region {
            z_lo: f64::NEG_INFINITY,
            z_hi: f64::INFINITY,
            mobile_only: false,
            whole: true,
        }
    }
    #[inline]
    fn contains(&self, z: f64) -> bool {
        self.whole || (z >= self.z_lo && z < self.z_hi)
    }
}

/// Scratch space reused between samples.
#[derive(Debug, Default)]
pub struct Observer {
    /// Per particle: contacts, and the XOR of its contact partners' slots (the peeling of
    /// [`two_core`] needs no adjacency lists).
    count: Vec<u32>,
    partners: Vec<u32>,
    alive: Vec<bool>,
    stack: Vec<u32>,
    /// Particles measured (in the region), and the contact counts of the rattler removal.
    inr: Vec<bool>,
    left: Vec<u32>,
    /// Indices of the pairs flagged as touching.
    flagged: Vec<u32>,
}

impl Observer {
    /// Measure the current state. `rate` in 1/time (scene units); the sim must just have done
    /// an observation step (`Sim::step(true)` or `Sim::compute_forces(true)`).
    ///
    /// Compiled for AVX-512 where the CPU has it: the same operations in the same order (no
    /// fused multiply-add, no reassociation), so the same bits, but with 32 vector registers
    /// the running sums stay in registers; the baseline target's 16 spilled them to the
    /// stack, a store and reload in every contact's chain (the observation 0.84-0.86 times
    /// its time, `reference/perf/PROFILE.md`).
    pub fn measure(&mut self, sim: &Sim, rate: f64, region: Region, sc: &Scales) -> Sample {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::simd_level() >= 2 {
            // SAFETY: simd_level 2 means the CPU has AVX2, AVX-512F and AVX-512VL
            return unsafe { self.measure_avx512(sim, rate, region, sc) };
        }
        self.measure_impl(sim, rate, region, sc)
    }

    /// [`Observer::measure_impl`] compiled with AVX-512.
    ///
    /// # Safety
    /// The CPU must support AVX2, AVX-512F and AVX-512VL.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,avx512vl")]
    unsafe fn measure_avx512(
        &mut self,
        sim: &Sim,
        rate: f64,
        region: Region,
        sc: &Scales,
    ) -> Sample {
        self.measure_impl(sim, rate, region, sc)
    }

    #[inline(always)]
    fn measure_impl(&mut self, sim: &Sim, rate: f64, region: Region, sc: &Scales) -> Sample {
        let st = &sim.st;
        let n = st.len();
        let lz = sim.bx.l[2];
        let mut inr = std::mem::take(&mut self.inr);
        inr.clear();
        inr.extend(
            (0..n).map(|i| (!region.mobile_only || st.mobile[i]) && region.contains(st.pos[i][2])),
        );
        let nr = inr.iter().filter(|&&b| b).count();
        let vol = if region.whole {
            sim.bx.volume()
        } else {
            sim.bx.l[0] * sim.bx.l[1] * (region.z_hi - region.z_lo)
        };
        // kinetic part
        let mut sk = [0.0f64; 6];
        let mut v2sum = 0.0;
        let mut ekin = 0.0;
        let mut erot = 0.0;
        // zipped slices: no bounds checks in the loop
        let particles = (st.pos.iter().zip(&st.vel).zip(&st.omega))
            .zip(st.mass.iter().zip(&st.inv_inertia))
            .zip(&inr[..n]);
        for ((((pos, vel), omega), (&m, &inv_i)), &inside) in particles {
            if !inside {
                continue;
            }
            let u = rate * (pos[2] - 0.5 * lz);
            let v = [vel[0] - u, vel[1], vel[2]];
            sk[0] += m * v[0] * v[0];
            sk[1] += m * v[1] * v[1];
            sk[2] += m * v[2] * v[2];
            sk[3] += m * v[0] * v[1];
            sk[4] += m * v[0] * v[2];
            sk[5] += m * v[1] * v[2];
            let v2 = norm2(v);
            v2sum += v2;
            let er = 0.5 / inv_i * norm2(*omega);
            ekin += 0.5 * m * v2 + er;
            erot += er;
        }
        // contacts
        self.count.clear();
        self.count.resize(n, 0);
        self.partners.clear();
        self.partners.resize(n, 0);
        // the touching pairs first, branch-free (a branch on the flag mispredicts on its
        // random pattern), then the separation and overlap as the observation step's contact
        // law computed them (`PairObs`): no position loads, no square roots
        let pairs = &sim.nl.pairs;
        let flagged = &mut self.flagged;
        // slots past the last touching pair are never read: only new ones are filled
        flagged.resize(pairs.len(), 0);
        let mut nt = 0;
        for (k, p) in pairs.iter().enumerate() {
            flagged[nt] = k as u32;
            nt += p.touch as usize;
        }
        let ContactSums {
            sc: sc_,
            contacts,
            sliding,
            eel,
            max_ov,
            ft_fn,
            ft_fn_w,
        } = contact_sums(
            &flagged[..nt],
            (pairs, &sim.nl.springs),
            &sim.obs,
            &inr[..n],
            &sim.law,
            &mut self.count[..n],
            &mut self.partners[..n],
        );
        let zsum: u64 = (0..n)
            .filter(|&i| inr[i])
            .map(|i| self.count[i] as u64)
            .sum();
        let z = if nr > 0 { zsum as f64 / nr as f64 } else { 0.0 };
        let z_nr = self.rattler_free(n, &inr);
        self.inr = inr;
        let s: Vec<f64> = (0..6).map(|a| (sk[a] + sc_[a]) / vol / sc.stress).collect();
        let nrf = nr.max(1) as f64;
        Sample {
            z,
            z_nr,
            p: (s[0] + s[1] + s[2]) / 3.0,
            temp: v2sum / (3.0 * nrf) / sc.temperature,
            sxx: s[0],
            syy: s[1],
            szz: s[2],
            sxy: s[3],
            sxz: s[4],
            syz: s[5],
            ekin: ekin / nrf / sc.energy,
            eel: eel / nrf / sc.energy,
            sliding: if contacts > 0.0 {
                sliding / contacts
            } else {
                0.0
            },
            max_overlap: max_ov / sc.length,
            contacts,
            erot_frac: if ekin > 0.0 { erot / ekin } else { f64::NAN },
            ft_fn: if ft_fn_w > 0.0 {
                ft_fn / ft_fn_w
            } else {
                f64::NAN
            },
            ..Sample::default()
        }
    }

    /// Z' of the contact network after recursively removing particles with < 2 contacts,
    /// averaged over the surviving measured particles (0 if none survive). Uses `self.count`
    /// and `self.partners` of the overlapping pairs.
    fn rattler_free(&mut self, n: usize, inr: &[bool]) -> f64 {
        two_core(
            &self.count[..n],
            &mut self.partners[..n],
            &mut self.left,
            &mut self.alive,
            &mut self.stack,
        );
        let c = &self.left;
        let mut sum = 0u64;
        let mut cnt = 0u64;
        for i in 0..n {
            if self.alive[i] && inr[i] {
                sum += c[i] as u64;
                cnt += 1;
            }
        }
        if cnt > 0 {
            sum as f64 / cnt as f64
        } else {
            0.0
        }
    }
}

/// The contact sums of one sample ([`Observer::measure`]): the contact stress sum
/// sum w d (x) f (xx, yy, zz, xy, xz, yz), the weighted contact and sliding counts, the
/// stored elastic energy and the largest overlap, all in scene units, w the per-atom half
/// weights (1, 1/2 or 0 by how many of the two particles are measured); the weighted sum of
/// |F_t| / |F_n| and its weight (the contacts with F_n != 0).
struct ContactSums {
    sc: [f64; 6],
    contacts: f64,
    sliding: f64,
    eel: f64,
    max_ov: f64,
    ft_fn: f64,
    ft_fn_w: f64,
}

/// [`ContactSums`] of the flagged (touching) pairs, in their order, with each particle's
/// contact count and partner XOR ([`two_core`]) into `count` and `partners` (zeroed by the
/// caller).
#[inline(always)]
fn contact_sums(
    flagged: &[u32],
    (pairs, springs): (&[Pair], &[Spring]),
    obs: &[PairObs],
    inr: &[bool],
    law: &ContactLaw,
    count: &mut [u32],
    partners: &mut [u32],
) -> ContactSums {
    let mut sc = [0.0f64; 6];
    // contact and sliding counts, weighted by the per-atom halves (whole numbers in LE)
    let mut contacts = 0.0f64;
    let mut sliding = 0.0f64;
    let mut eel = 0.0;
    let mut max_ov = 0.0f64;
    let mut ft_fn = 0.0f64;
    let mut ft_fn_w = 0.0f64;
    for &k in flagged {
        let (p, o) = (&pairs[k as usize], &obs[k as usize]);
        let (i, j) = (p.i as usize, p.j as usize);
        let (d, ov) = (o.d, o.overlap);
        if ov <= 0.0 {
            continue;
        }
        count[i] += 1;
        count[j] += 1;
        partners[i] ^= j as u32;
        partners[j] ^= i as u32;
        // per-atom halves: weight 1 (both inside), 1/2 (one inside) or 0
        let w = 0.5 * (inr[i] as u8 + inr[j] as u8) as f64;
        if w == 0.0 {
            continue;
        }
        let f = o.f;
        sc[0] += w * (d[0] * f[0]);
        sc[1] += w * (d[1] * f[1]);
        sc[2] += w * (d[2] * f[2]);
        sc[3] += w * (0.5 * (d[0] * f[1] + d[1] * f[0]));
        sc[4] += w * (0.5 * (d[0] * f[2] + d[2] * f[0]));
        sc[5] += w * (0.5 * (d[1] * f[2] + d[2] * f[1]));
        contacts += w;
        // branch-free (sliding contacts come in no pattern); adding +0 to the sum, which
        // starts at +0, changes no bit
        sliding += if o.sliding { w } else { 0.0 };
        eel += w * law.energy(ov, springs[k as usize].shear);
        max_ov = max_ov.max(ov);
        let r2 = norm2(d);
        if r2 > 0.0 {
            let fnl = (f[0] * d[0] + f[1] * d[1] + f[2] * d[2]) / r2.sqrt();
            if fnl != 0.0 {
                let r = r2.sqrt();
                let ft = [
                    f[0] - fnl * d[0] / r,
                    f[1] - fnl * d[1] / r,
                    f[2] - fnl * d[2] / r,
                ];
                ft_fn += w * (norm2(ft).sqrt() / fnl.abs());
                ft_fn_w += w;
            }
        }
    }
    ContactSums {
        sc,
        contacts,
        sliding,
        eel,
        max_ov,
        ft_fn,
        ft_fn_w,
    }
}

/// The 2-core of a contact network (multigraph) given per node its contact count and the XOR
/// of its partners: nodes with fewer than 2 contacts are removed, recursively. On return
/// `alive[p]` says whether p survives and `left[p]` is then its number of contacts with
/// survivors. A removed node has at most one contact left, whose partner is the XOR of the
/// remaining ones (the peeling of invertible Bloom lookup tables), so no adjacency list is
/// built (`partners` is used up). The 2-core is unique, so the result does not depend on the
/// order of removal.
fn two_core(
    count: &[u32],
    partners: &mut [u32],
    left: &mut Vec<u32>,
    alive: &mut Vec<bool>,
    stack: &mut Vec<u32>,
) {
    let n = count.len();
    left.clear();
    left.extend_from_slice(count);
    let x = partners;
    alive.clear();
    alive.resize(n, true);
    stack.clear();
    for (p, &c) in count.iter().enumerate() {
        if c < 2 {
            alive[p] = false;
            stack.push(p as u32);
        }
    }
    while let Some(p) = stack.pop() {
        let p = p as usize;
        if left[p] == 1 {
            // the one contact left: remove it from its partner too
            let q = x[p] as usize;
            left[p] = 0;
            left[q] -= 1;
            x[q] ^= p as u32;
            if alive[q] && left[q] < 2 {
                alive[q] = false;
                stack.push(q as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prepare::sim_from_specimen;
    use granshear_scene::Scene;
    use granshear_series::Specimen;

    /// The recursive removal done the plain way (adjacency lists, a stack), for comparison.
    fn two_core_by_lists(n: usize, edges: &[(usize, usize)]) -> (Vec<bool>, Vec<u32>) {
        let mut adj = vec![Vec::new(); n];
        for &(i, j) in edges {
            adj[i].push(j);
            adj[j].push(i);
        }
        let mut c: Vec<u32> = adj.iter().map(|a| a.len() as u32).collect();
        let mut alive = vec![true; n];
        let mut stack: Vec<usize> = (0..n).filter(|&i| c[i] < 2).collect();
        for &i in &stack {
            alive[i] = false;
        }
        while let Some(i) = stack.pop() {
            for &j in &adj[i] {
                if alive[j] {
                    c[j] -= 1;
                    if c[j] < 2 {
                        alive[j] = false;
                        stack.push(j);
                    }
                }
            }
        }
        (alive, c)
    }

    /// The XOR peeling keeps the same particles with the same contact counts as the plain
    /// removal, on random contact networks from sparse (mostly peeled away, long chains) to
    /// dense, with repeated pairs (one pair touching through two images) and isolated nodes.
    #[test]
    fn two_core_by_xor_peeling_matches_adjacency_lists() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = |m: usize| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % m as u64) as usize
        };
        let (mut left, mut alive, mut stack) = (Vec::new(), Vec::new(), Vec::new());
        let (mut peeled, mut kept) = (0, 0);
        for case in 0..300 {
            let n = 2 + next(60);
            let m = next(3 * n);
            let mut edges = Vec::new();
            for _ in 0..m {
                let (i, j) = (next(n), next(n));
                if i != j {
                    edges.push((i.min(j), i.max(j)));
                    if next(10) == 0 {
                        edges.push((i.min(j), i.max(j)));
                    }
                }
            }
            // a chain through every node, in some cases: removal one end at a time
            if case % 5 == 0 {
                edges.extend((1..n).map(|i| (i - 1, i)));
            }
            let mut count = vec![0u32; n];
            let mut partners = vec![0u32; n];
            for &(i, j) in &edges {
                count[i] += 1;
                count[j] += 1;
                partners[i] ^= j as u32;
                partners[j] ^= i as u32;
            }
            two_core(&count, &mut partners, &mut left, &mut alive, &mut stack);
            let (want_alive, want_c) = two_core_by_lists(n, &edges);
            assert_eq!(alive, want_alive, "case {case}: survivors");
            for p in 0..n {
                if alive[p] {
                    assert_eq!(left[p], want_c[p], "case {case}: contacts of {p}");
                }
            }
            peeled += want_alive.iter().filter(|&&a| !a).count();
            kept += want_alive.iter().filter(|&&a| a).count();
        }
        assert!(
            peeled > 1000 && kept > 1000,
            "{peeled} removed, {kept} kept"
        );
    }

    /// A scene of `decks/small` with its particle diameter and mass.
    fn small_scene(file: &str) -> (Scene, f64, f64) {
        let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../decks/small")
            .join(file);
        let scene = Scene::load(&p).unwrap();
        let (dia, m) = (scene.particles.diameter, scene.derived().mass);
        (scene, dia, m)
    }

    /// A scene of `decks/small` in units none of which is 1: d = 2, rho_p = 2, k_n = 3
    /// (length 2, time 4/sqrt(3), stress 3/2, temperature 3/4, energy 12), with its diameter
    /// and particle mass.
    fn scene_in_odd_units() -> (Scene, f64, f64) {
        let (mut scene, _, _) = small_scene("small_packing_nu060_r1e-3.toml");
        scene.particles.diameter = 2.0;
        scene.particles.density = 2.0;
        scene.contact.kn = 3.0;
        let (dia, m) = (scene.particles.diameter, scene.derived().mass);
        (scene, dia, m)
    }

    fn assert_close(what: &str, got: f64, want: f64) {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1e-300),
            "{what}: {got:e}, want {want:e}"
        );
    }

    /// Kinetic stress, T and kinetic energy of free spheres against their definitions: each
    /// sphere moves with the streaming profile u(z) = rate (z - L/2) e_x plus a peculiar
    /// velocity c, and spins; sigma = sum m c c / V, T = <|c|^2> / 3, E = sum (m |c|^2 +
    /// I |omega|^2) / 2 per sphere (I = m d^2 / 10), each in the scene's units; no contact.
    #[test]
    fn kinetic_stress_temperature_and_energy_of_free_spheres_are_their_definitions() {
        let (scene, dia, m) = scene_in_odd_units();
        let sc = scene.scales();
        let l = 12.0 * dia;
        let rate = 0.05 / sc.time;
        let z = [1.5, 4.5, 7.5, 10.5].map(|f| f * dia);
        let c: [[f64; 3]; 4] = [
            [0.3, -0.2, 0.5],
            [-0.4, 0.1, 0.2],
            [0.1, 0.6, -0.3],
            [0.2, -0.5, -0.4],
        ]
        .map(|v| v.map(|x| 3.0 * x * sc.velocity));
        let omega: [[f64; 3]; 4] = [
            [0.2, 0.0, -0.1],
            [0.0, 0.3, 0.1],
            [-0.2, 0.1, 0.0],
            [0.1, -0.1, 0.4],
        ]
        .map(|w| w.map(|x| x / sc.time));
        let mut sp = Specimen::at_rest("kinetic", 4, [l; 3], dia, m);
        for k in 0..4 {
            sp.pos[k] = [
                (2.0 + 3.0 * k as f64) * dia,
                (9.0 - 2.0 * k as f64) * dia,
                z[k],
            ];
            sp.vel[k] = [c[k][0] + rate * (z[k] - 0.5 * l), c[k][1], c[k][2]];
            sp.omega[k] = omega[k];
        }
        let mut sim = sim_from_specimen(&scene, &sp, 0.3, 1).unwrap();
        sim.compute_forces(true);
        let s = Observer::default().measure(&sim, rate, Region::whole(), &sc);
        assert_eq!(s.contacts, 0.0);
        let vol = l * l * l;
        let kin = |a: usize, b: usize| c.iter().map(|v| m * v[a] * v[b]).sum::<f64>() / vol;
        let want = [
            kin(0, 0),
            kin(1, 1),
            kin(2, 2),
            kin(0, 1),
            kin(0, 2),
            kin(1, 2),
        ]
        .map(|x| x / sc.stress);
        let got = [s.sxx, s.syy, s.szz, s.sxy, s.sxz, s.syz];
        for (name, (g, w)) in ["sxx", "syy", "szz", "sxy", "sxz", "syz"]
            .iter()
            .zip(got.iter().zip(&want))
        {
            assert_close(name, *g, *w);
        }
        assert_close("p", s.p, (want[0] + want[1] + want[2]) / 3.0);
        let c2: f64 = c.iter().map(|v| norm2(*v)).sum();
        assert_close("T", s.temp, c2 / 12.0 / sc.temperature);
        let inertia = m * dia * dia / 10.0;
        let erot: f64 = omega.iter().map(|w| 0.5 * inertia * norm2(*w)).sum();
        let etrans = 0.5 * m * c2;
        assert_close("ekin", s.ekin, (etrans + erot) / 4.0 / sc.energy);
        assert_close("erot_frac", s.erot_frac, erot / (etrans + erot));
    }

    /// Contact stress, spring energy, coordination and |F_t| / |F_n| of two resting contacts
    /// against their definitions: A-B with normal force only (k_n delta along n), C-D with a
    /// tangential spring s in its tangent plane below the Coulomb cap (force on C
    /// k_n delta n - k_t s); sigma = sum_c sym(d (x) f) / V, E = sum (k_n delta^2 +
    /// k_t |s|^2) / 2 per sphere, |F_t| / |F_n| = 0 and k_t |s| / (k_n delta).
    #[test]
    fn contact_stress_energy_and_force_ratio_of_resting_contacts_are_their_definitions() {
        let (scene, dia, m) = scene_in_odd_units();
        let sc = scene.scales();
        let (kn, kt) = (scene.contact.kn, scene.derived().kt);
        let l = 12.0 * dia;
        let unit = |v: [f64; 3]| {
            let r = norm2(v).sqrt();
            v.map(|x| x / r)
        };
        let (n1, n2) = (unit([0.5, 0.4, 0.7]), unit([-0.3, 0.8, 0.5]));
        let (del1, del2) = (0.1 * dia, 0.05 * dia);
        let (a, cc) = ([3.0 * dia; 3], [8.0 * dia; 3]);
        let b: [f64; 3] = std::array::from_fn(|k| a[k] - (dia - del1) * n1[k]);
        let dd: [f64; 3] = std::array::from_fn(|k| cc[k] - (dia - del2) * n2[k]);
        // a tangent direction of C-D: n2 x e_x, normalised; |k_t s| = 0.4 mu k_n delta2
        let t2 = unit([0.0, n2[2], -n2[1]]);
        let s_len = 0.4 * 0.3 * kn * del2 / kt;
        let s: [f64; 3] = t2.map(|x| s_len * x);
        let mut sp = Specimen::at_rest("contacts", 4, [l; 3], dia, m);
        sp.pos = vec![a, b, cc, dd];
        sp.contacts = vec![granshear_series::ContactHistory {
            i: 2,
            j: 3,
            image: [0; 3],
            shear: s,
        }];
        let mut sim = sim_from_specimen(&scene, &sp, 0.3, 1).unwrap();
        sim.compute_forces(true);
        let o = Observer::default().measure(&sim, 0.0, Region::whole(), &sc);
        let contacts: [([f64; 3], [f64; 3]); 2] = [
            (n1.map(|x| (dia - del1) * x), n1.map(|x| kn * del1 * x)),
            (
                n2.map(|x| (dia - del2) * x),
                std::array::from_fn(|k| kn * del2 * n2[k] - kt * s[k]),
            ),
        ];
        let vol = l * l * l;
        let vir = |x: usize, y: usize| {
            contacts
                .iter()
                .map(|(d, f)| 0.5 * (d[x] * f[y] + d[y] * f[x]))
                .sum::<f64>()
                / vol
                / sc.stress
        };
        let want = [
            vir(0, 0),
            vir(1, 1),
            vir(2, 2),
            vir(0, 1),
            vir(0, 2),
            vir(1, 2),
        ];
        let got = [o.sxx, o.syy, o.szz, o.sxy, o.sxz, o.syz];
        let big = want.iter().fold(0.0f64, |a, w| a.max(w.abs()));
        for (name, (g, w)) in ["sxx", "syy", "szz", "sxy", "sxz", "syz"]
            .iter()
            .zip(got.iter().zip(&want))
        {
            assert!(
                w.abs() > 0.05 * big,
                "{name}: the case must load every component"
            );
            assert_close(name, *g, *w);
        }
        assert_close("p", o.p, (want[0] + want[1] + want[2]) / 3.0);
        assert_eq!((o.contacts, o.z, o.sliding), (2.0, 1.0, 0.0));
        let eel = 0.5 * kn * (del1 * del1 + del2 * del2) + 0.5 * kt * s_len * s_len;
        assert_close("eel", o.eel, eel / 4.0 / sc.energy);
        assert_close("max_overlap", o.max_overlap, del1 / sc.length);
        // the mean over the two contacts of 0 and 0.4 mu
        assert!(
            (o.ft_fn - 0.5 * 0.4 * 0.3).abs() < 1e-12,
            "ft_fn {}",
            o.ft_fn
        );
    }

    /// Z and the rattler-free Z' of a small network: a triangle A-B-C (two contacts each) with
    /// a sphere D touching A alone. Z = (3 + 2 + 2 + 1) / 4 = 2; removing D (one contact)
    /// leaves the triangle, Z' = 2 over its three spheres.
    #[test]
    fn rattler_free_coordination_of_a_triangle_with_a_dangling_sphere() {
        let (scene, dia, m) = scene_in_odd_units();
        let sc = scene.scales();
        let l = 12.0 * dia;
        let (o, r) = (6.0 * dia, 0.9 * dia);
        let mut sp = Specimen::at_rest("network", 4, [l; 3], dia, m);
        sp.pos = vec![
            [o, o, o],
            [o + r, o, o],
            [o + 0.5 * r, o + 0.75f64.sqrt() * r, o],
            [o - r, o, o],
        ];
        let mut sim = sim_from_specimen(&scene, &sp, 0.3, 1).unwrap();
        sim.compute_forces(true);
        let s = Observer::default().measure(&sim, 0.0, Region::whole(), &sc);
        assert_eq!((s.contacts, s.z, s.z_nr), (4.0, 2.0, 2.0));
    }

    /// Two resting overlapping pairs along z in a 10 d box: pair A-B straddles the region's
    /// lower face (A below, B and the contact midpoint above), pair C-D lies inside. Per-atom
    /// halves count A-B as one half: region virial x V = 0.75 of the whole-box virial x V.
    #[test]
    fn walls_region_counts_a_straddling_contact_as_one_half() {
        let (scene, dia, m) = small_scene("small_packing_nu060_r1e-3_walls.toml");
        let l = 10.0 * dia;
        let z = |f: f64| f * dia;
        let mut sp = Specimen::at_rest("halves", 4, [l; 3], dia, m);
        sp.pos = vec![
            [z(5.0), z(5.0), z(4.9)],
            [z(5.0), z(5.0), z(5.85)],
            [z(2.0), z(2.0), z(6.5)],
            [z(2.0), z(2.0), z(7.45)],
        ];
        let mut sim = sim_from_specimen(&scene, &sp, 0.3, 1).unwrap();
        sim.compute_forces(true);
        let sc = scene.scales();
        let mut ob = Observer::default();
        let whole = ob.measure(&sim, 0.0, Region::whole(), &sc);
        let region = Region {
            z_lo: z(5.0),
            z_hi: z(8.0),
            mobile_only: false,
            whole: false,
        };
        let part = ob.measure(&sim, 0.0, region, &sc);
        assert_eq!(whole.contacts, 2.0);
        assert_eq!(part.contacts, 1.5);
        assert!(whole.szz > 0.0);
        let ratio = part.szz * 3.0 / (whole.szz * 10.0);
        assert!((ratio - 0.75).abs() < 1e-12, "ratio {ratio}");
        // three of the four particles are inside, with 1 + 1 + 1 contacts
        assert_eq!(part.z, 1.0);
        // spring energy per particle: (1/2 + 1) pair energies over 3 particles
        let ratio_e = part.eel * 3.0 / (whole.eel * 4.0);
        assert!((ratio_e - 0.75).abs() < 1e-12, "energy ratio {ratio_e}");
        assert!(part.max_overlap > 0.0);
    }

    /// The AVX-512 build of the observation gives the baseline build's bits: 400 random,
    /// overlapping, moving and spinning spheres (a dense gas, most of them touching), the whole
    /// box and a slab that cuts contacts.
    #[test]
    fn observation_gives_the_same_bits_on_every_instruction_set() {
        let (scene, dia, m) = small_scene("small_packing_nu060_r1e-3.toml");
        let n = 400;
        let l = dia * (n as f64 * std::f64::consts::PI / 6.0 / 0.62).cbrt();
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut v3 = |s: f64| -> Vec<[f64; 3]> {
            (0..n)
                .map(|_| [s * next(), s * next(), s * next()])
                .collect()
        };
        let (pos, vel, omega) = (v3(l), v3(0.1), v3(0.3));
        let mut sp = Specimen::at_rest("isa", n, [l; 3], dia, m);
        (sp.pos, sp.vel, sp.omega) = (pos, vel, omega);
        let mut sim = sim_from_specimen(&scene, &sp, 0.3, 1).unwrap();
        for k in 0..5 {
            sim.step(k == 4);
        }
        let sc = scene.scales();
        let slab = Region {
            z_lo: 0.3 * l,
            z_hi: 0.7 * l,
            mobile_only: false,
            whole: false,
        };
        let mut ob = Observer::default();
        for region in [Region::whole(), slab] {
            let a = ob.measure(&sim, 1e-3, region, &sc);
            let b = ob.measure_impl(&sim, 1e-3, region, &sc);
            assert!(a.contacts > 100.0 && a.sliding > 0.0, "{a:?}");
            // spring-and-dashpot rule at mu = 0.3: |F_t| <= mu |F_n| for every contact
            assert!(a.ft_fn > 0.0 && a.ft_fn <= 0.3 * (1.0 + 1e-12), "{a:?}");
            assert!(a.erot_frac > 0.0 && a.erot_frac < 1.0, "{a:?}");
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
    }
}
