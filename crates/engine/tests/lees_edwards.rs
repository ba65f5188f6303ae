//! Lees-Edwards boundaries: the relative velocity of a pair straddling the sheared boundary,
//! momentum conservation (up to the remap jumps), and the linear profile of steady shear.

#![allow(clippy::needless_range_loop)]

use granshear_engine::boundary::SimBox;
use granshear_engine::contact::ContactLaw;
use granshear_engine::prepare::{random_gas, sim_from_specimen};
use granshear_engine::sim::Sim;
use granshear_engine::state::State;
use granshear_scene::Scene;

fn scene(n: usize, nu: f64, extra: &str) -> Scene {
    let text = format!(
        r#"
name = "le"
seed = 3
[particles]
count = {n}
[preparation]
nu0 = {nu}
mu0 = 0.0
nu = {nu}
gas_temperature = 1e-5
[shear]
rate = 1e-2
strain = 1.0
{extra}
"#
    );
    Scene::from_toml_str(&text, "le.toml").unwrap()
}

/// i just above z = 0, j just below z = L, touching through the boundary; both at rest in the
/// lab frame. The image of j below the box sits at x_j - offset and moves at -rate L along x, so i sees a relative
/// tangential velocity +rate L along x and a friction force against it.
fn straddling(fault: bool) -> (Sim, f64) {
    let sc = scene(500, 0.3, "");
    let d = sc.derived();
    let l: f64 = 5.0;
    let offset = 0.3 * l;
    let pos = vec![
        [1.0, 2.0, 0.2],
        [(1.0f64 + offset).rem_euclid(l), 2.0, l - 0.75],
    ];
    let st = State::new(
        pos,
        vec![[0.0; 3]; 2],
        vec![[0.0; 3]; 2],
        &[1.0, 1.0],
        &[d.mass; 2],
    );
    let mut bx = SimBox::cubic(l);
    bx.offset = offset;
    let law = ContactLaw::from_scene(&sc, 0.3).unwrap();
    let mut s = Sim::new(st, bx, law, d.dt, 0.2, 1, true).unwrap();
    s.le_vel_shift = !fault;
    let rate = 0.01;
    s.set_shear_rate(rate);
    // A set-up evaluation: it sees the boundary velocity but does not advance the spring (no
    // time step is taken; LAMMPS's set-up does the same), so the spring stays at zero.
    s.compute_forces(false);
    assert!(s.nl.springs.iter().all(|s| s.shear == [0.0; 3]));
    (s, rate * l)
}

#[test]
fn pair_across_sheared_boundary_sees_the_boundary_velocity() {
    let (s, w) = straddling(false);
    assert_eq!(
        s.nl.pairs.len(),
        1,
        "the pair is found through the shifted image"
    );
    assert_eq!(s.nl.pairs[0].img[2], -1);
    let d = scene(500, 0.3, "").derived();
    // v_t = (+w, 0, 0): the dashpot gamma_t w against it (the spring is still zero)
    let want = -d.gamma_t * w;
    let f = s.st.wrench[0].force;
    eprintln!(
        "force on i: {f:?}, expected f_x = {want:.6e}, f_z = {:.6e}",
        0.05
    );
    assert!((f[0] - want).abs() < 1e-12, "f_x {} want {want}", f[0]);
    assert!(
        (f[2] - 0.05).abs() < 1e-12,
        "normal force k_n * 0.05: {}",
        f[2]
    );
    assert!(f[1].abs() < 1e-15);
    // Newton's third law through the boundary
    for k in 0..3 {
        assert_eq!(s.st.wrench[0].force[k], -s.st.wrench[1].force[k]);
    }
    // torques from the tangential force about y
    assert!(
        s.st.wrench[0].torque[1] != 0.0 && s.st.wrench[0].torque[1] == s.st.wrench[1].torque[1]
    );
    // the deliberate fault removes the shift: no tangential force at all
    let (sf, _) = straddling(true);
    assert!(
        sf.st.wrench[0].force[0].abs() < 1e-15,
        "fault: {}",
        sf.st.wrench[0].force[0]
    );
}

#[test]
fn momentum_is_conserved_up_to_the_remap() {
    let sc = scene(300, 0.45, "");
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.3, 1).unwrap();
    let rate = 0.01;
    s.set_shear_rate(rate);
    let p = |s: &Sim| {
        let mut m = [0.0; 3];
        for i in 0..s.st.len() {
            for k in 0..3 {
                m[k] += s.st.mass[i] * s.st.vel[i][k];
            }
        }
        m
    };
    let p0 = p(&s);
    let j0 = s.momentum_jump;
    let scale = s.st.mass[0] * rate * s.bx.l[2];
    for _ in 0..6000 {
        s.step(false);
    }
    s.rebuild();
    let p1 = p(&s);
    let jumps = s.momentum_jump - j0;
    eprintln!(
        "P0 = {p0:?}, P1 = {p1:?}, remap jumps = {jumps:.6e} ({} crossings), builds {}",
        (jumps / scale).round(),
        s.nl.builds
    );
    assert!(jumps.abs() > 0.0, "particles crossed the sheared boundary");
    assert!(
        (p1[0] - p0[0] - jumps).abs() < 1e-9 * scale,
        "x: {}",
        p1[0] - p0[0] - jumps
    );
    assert!((p1[1] - p0[1]).abs() < 1e-12, "y");
    assert!((p1[2] - p0[2]).abs() < 1e-12, "z");
}

#[test]
fn linear_velocity_profile_in_steady_shear() {
    let sc = scene(500, 0.58, "");
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.3, 1).unwrap();
    let d = sc.derived();
    let rate = d.rate;
    s.set_shear_rate(rate);
    let l = s.bx.l[2];
    let steps_per_strain = (1.0 / (rate * d.dt)) as usize;
    let nb = 6;
    let mut sum = vec![0.0; nb];
    let mut cnt = vec![0usize; nb];
    for k in 0..4 * steps_per_strain {
        s.step(false);
        if k > 2 * steps_per_strain && k % 20 == 0 {
            for i in 0..s.st.len() {
                let z = s.st.pos[i][2];
                let b = ((z / l * nb as f64).floor() as isize).clamp(0, nb as isize - 1) as usize;
                sum[b] += s.st.vel[i][0];
                cnt[b] += 1;
            }
        }
    }
    let zc: Vec<f64> = (0..nb)
        .map(|b| (b as f64 + 0.5) * l / nb as f64 - 0.5 * l)
        .collect();
    let u: Vec<f64> = (0..nb).map(|b| sum[b] / cnt[b] as f64).collect();
    let zm = zc.iter().sum::<f64>() / nb as f64;
    let um = u.iter().sum::<f64>() / nb as f64;
    let sxy: f64 = zc.iter().zip(&u).map(|(z, v)| (z - zm) * (v - um)).sum();
    let sxx: f64 = zc.iter().map(|z| (z - zm).powi(2)).sum();
    let slope = sxy / sxx;
    let resid: f64 = zc
        .iter()
        .zip(&u)
        .map(|(z, v)| (v - um - slope * (z - zm)).powi(2))
        .sum::<f64>();
    let syy: f64 = u.iter().map(|v| (v - um).powi(2)).sum();
    let r2 = 1.0 - resid / syy;
    eprintln!("profile u(z) = {u:?}; slope {slope:.5e} vs rate {rate:.5e}; R^2 = {r2:.4}");
    assert!(
        (slope - rate).abs() / rate < 0.1,
        "slope {slope} rate {rate}"
    );
    assert!(r2 > 0.97, "R^2 {r2}");
}

/// Every overlapping pair found by brute force (all N^2/2 pairs, Lees-Edwards minimum image) is
/// in the Verlet list, in a fluid at nu = 0.58 sheared through many offset wraps and list
/// rebuilds (the fluid investigation of crates/peers/PEERS.md: LAMMPS's `contact/atom` count
/// matched the brute-force count in all 41 frames of a run; this is the same check for
/// granshear's list, mid-run, where a stale list or a wrong image across the sheared boundary
/// would drop contacts).
#[test]
fn verlet_list_misses_no_contact_in_a_sheared_fluid() {
    let sc = scene(500, 0.58, "");
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.3, 1).unwrap();
    let d = sc.derived();
    s.set_shear_rate(d.rate);
    let n = s.st.len();
    let (mut checks, mut contacts, mut boundary) = (0, 0usize, 0usize);
    let builds0 = s.nl.builds;
    // strain 3 at rate 1e-2: the offset wraps three times
    let steps = (3.0 / (d.rate * d.dt)) as usize;
    for k in 1..=steps {
        s.step(false);
        if k % 250 != 0 {
            continue;
        }
        let mut brute = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let (dv, img) = s.bx.min_image(s.st.pos[i], s.st.pos[j]);
                let r = (dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]).sqrt();
                if r < s.st.radius[i] + s.st.radius[j] {
                    brute.push((i as u32, j as u32, img[2] != 0));
                }
            }
        }
        let listed: Vec<(u32, u32)> =
            s.nl.pairs
                .iter()
                .filter(|p| {
                    let r = dist2(&s, p.i as usize, p.j as usize, p.img).sqrt();
                    r < s.st.radius[p.i as usize] + s.st.radius[p.j as usize]
                })
                .map(|p| (p.i, p.j))
                .collect();
        for &(i, j, _) in &brute {
            assert!(
                listed.binary_search(&(i, j)).is_ok(),
                "step {k}: contact ({i}, {j}) overlaps but is not in the Verlet list (offset {})",
                s.bx.offset
            );
        }
        assert_eq!(listed.len(), brute.len(), "step {k}: list vs brute force");
        // the force loop saw the same contacts (touch flags of this step's evaluation)
        let touching = s.nl.pairs.iter().filter(|p| p.touch).count();
        assert_eq!(touching, brute.len(), "step {k}: touch flags");
        checks += 1;
        contacts += brute.len();
        boundary += brute.iter().filter(|c| c.2).count();
    }
    eprintln!(
        "{checks} checks, {contacts} contacts ({boundary} across the sheared boundary), {} list builds",
        s.nl.builds - builds0
    );
    assert!(boundary > 0 && contacts > 10 * checks);
}

/// The Verlet list is exactly the set of pairs (i < j, image of j) closer than the cutoff, found
/// by brute force over all pairs and all 27 images with the list's own separation formula, at
/// Lees-Edwards offsets through a sheared run, with slots in spatial order and a few particles
/// immobile (pairs of two immobile particles are left out). The list's half-stencil search must
/// meet each pair once, from either particle, and keep exactly these. The list has two levels
/// (the default): the outer list is checked against the cutoff, the inner one (what the force
/// loop runs over) against the inner cutoff, right after a build and again after a filtering.
/// Both candidate tests of the cell search and of the filtering (AVX-512 where the CPU has it,
/// and scalar) give the same lists in the same order.
#[test]
fn verlet_list_is_exactly_the_pairs_within_the_cutoff() {
    let sc = scene(700, 0.55, "");
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.3, 1).unwrap();
    s.set_shear_rate(sc.derived().rate);
    s.sort_min_n = 0;
    s.sort_every = 1;
    let n = s.st.len();
    for i in (0..n).step_by(7) {
        s.st.mobile[i] = false;
    }
    let mut offsets = Vec::new();
    for round in 0..6 {
        for _ in 0..400 {
            s.step(false);
        }
        s.rebuild();
        assert!(s.nl.two_level(), "the default list has two levels");
        let outer: Vec<(u32, u32, [i8; 3])> =
            s.nl.outer.iter().map(|p| (p.i, p.j, p.img)).collect();
        let brute = brute_pairs(&s, s.nl.cutoff);
        assert!(
            brute.len() > 3 * n,
            "round {round}: only {} pairs",
            brute.len()
        );
        same_pairs(&outer, &brute, &format!("outer, round {round}"));
        // the scalar candidate tests find the same lists, in the same order
        let mut scalar = s.nl.clone();
        scalar.simd_search = !s.nl.simd_search;
        scalar.build(&s.st, &s.bx);
        assert_eq!(
            scalar.outer, s.nl.outer,
            "round {round}: SIMD and scalar search"
        );
        let key = |l: &[granshear_engine::neighbor::Pair]| -> Vec<(u32, u32, [i8; 3])> {
            l.iter().map(|p| (p.i, p.j, p.img)).collect()
        };
        assert_eq!(
            key(&scalar.pairs),
            key(&s.nl.pairs),
            "round {round}: SIMD and scalar filtering"
        );
        let mut last = 0;
        for _ in 0..3 {
            let inner: Vec<(u32, u32, [i8; 3])> =
                s.nl.pairs.iter().map(|p| (p.i, p.j, p.img)).collect();
            // the outer pairs within the inner cutoff
            let near = brute_pairs(&s, s.nl.filtering.cutoff);
            let want: Vec<(u32, u32, [i8; 3])> =
                outer.iter().filter(|p| near.contains(p)).copied().collect();
            assert!(want.len() < outer.len() && near.len() > n);
            same_pairs(&inner, &want, &format!("inner, round {round}"));
            // on to the next filtering (no cell build in between)
            let (builds, refines) = (s.nl.builds, s.nl.refines);
            while s.nl.refines == refines && s.nl.builds == builds {
                s.step(false);
            }
            if s.nl.builds != builds {
                break;
            }
            last += 1;
        }
        assert!(
            last > 0,
            "round {round}: no filtering before the next build"
        );
        offsets.push(s.bx.offset / s.bx.l[0]);
    }
    eprintln!("lists exact at offsets (fractions of L_x) {offsets:.3?}");
    assert!(
        offsets.iter().any(|&f| f > 0.05 && f < 0.95),
        "no offset off the lattice"
    );
}

/// Every pair (i < j, image of j; not both immobile) closer than `rc`, by brute force over all
/// pairs and all 27 images, with the list's own separation formula.
fn brute_pairs(s: &Sim, rc: f64) -> Vec<(u32, u32, [i8; 3])> {
    let rc2 = rc * rc;
    let n = s.st.len();
    let mut brute = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            if !(s.st.mobile[i] || s.st.mobile[j]) {
                continue;
            }
            for ix in -1i8..=1 {
                for iy in -1i8..=1 {
                    for iz in -1i8..=1 {
                        let img = [ix, iy, iz];
                        if dist2(s, i, j, img) < rc2 {
                            brute.push((i as u32, j as u32, img));
                        }
                    }
                }
            }
        }
    }
    brute
}

/// The lists' guarantee under shear, checked at every step of a fast sheared run with the
/// bound derived in `NeighborList::flow`, computed here from the positions: with strain s
/// since a reference (the offset's change over L_z) and U the largest displacement since then
/// less the affine flow, u = (x - x_ref) - s (z_ref - L_z / 2) e_x, a pair's separation has
/// moved by at most 2 U + s |d_ref| + |change of offset - s L_z|. So the skin used,
/// 2 U + |s| cutoff + |change of offset - s L_z|, stays below the inner skin for the inner
/// list and below the skin for the outer one (else the step would have filtered or rebuilt),
/// every outer pair closer than the inner cutoff less what is used is in the inner list, and
/// every pair of the box (brute force over all images, every 10th step) closer than the
/// cutoff less what is used is in the outer list. Pairs within a tenth of the skin of either
/// limit are counted: the checks must come close to the bound, not pass by a wide margin.
/// On one thread and on the force team of two (whose members measure the displacements of
/// their own slots).
#[test]
fn lists_hold_every_pair_that_can_touch() {
    lists_hold_every_pair_that_can_touch_on(1);
}

#[test]
fn lists_hold_every_pair_that_can_touch_on_two_threads() {
    lists_hold_every_pair_that_can_touch_on(2);
}

fn lists_hold_every_pair_that_can_touch_on(threads: usize) {
    let sc = scene(500, 0.58, "");
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.3, threads).unwrap();
    s.set_shear_rate(sc.derived().rate);
    assert!(s.nl.two_level());
    let (mut checked, mut tight, mut outer_checked, mut outer_tight) = (0usize, 0, 0, 0);
    let (refines0, builds0) = (s.nl.refines, s.nl.builds);
    // the skin used since a reference (positions, offset) of a list with this cutoff and skin,
    // from the definition above, asserted below the skin; returns the reach (cutoff - used)
    let reach_since = |s: &Sim, refs: &[[f64; 3]], offset: f64, cutoff: f64, skin: f64| -> f64 {
        let lz = s.bx.l[2];
        let strain = (s.bx.offset - offset) / lz;
        let mut u2 = 0.0f64;
        for (p, q) in s.st.pos.iter().zip(refs) {
            let u = [
                p[0] - q[0] - strain * (q[2] - 0.5 * lz),
                p[1] - q[1],
                p[2] - q[2],
            ];
            u2 = u2.max(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        }
        let used =
            2.0 * u2.sqrt() + strain.abs() * cutoff + (s.bx.offset - offset - strain * lz).abs();
        assert!(used < skin, "step {}: skin {skin} used {used}", s.step);
        cutoff - used
    };
    for step in 0..3000 {
        s.step(false);
        let nl = &s.nl;
        assert_eq!(nl.dmax_at_build, 2.0 * s.st.max_radius(), "no growth here");
        let f = &nl.filtering;
        let reach = reach_since(&s, &f.pos, f.offset, f.cutoff, nl.inner_skin);
        let key = |p: &granshear_engine::neighbor::Pair| (p.i, p.j, p.img);
        let inner: std::collections::HashSet<(u32, u32, [i8; 3])> =
            nl.pairs.iter().map(key).collect();
        for p in &nl.outer {
            let r = dist2(&s, p.i as usize, p.j as usize, p.img).sqrt();
            if r < reach {
                checked += 1;
                tight += usize::from(r > reach - 0.1 * nl.inner_skin);
                assert!(
                    inner.contains(&key(p)),
                    "step {}: pair ({}, {}) at r = {r} < {reach} not in the inner list",
                    s.step,
                    p.i,
                    p.j
                );
            }
        }
        if step % 10 != 0 {
            continue;
        }
        let reach = reach_since(&s, &nl.pos_at_build, nl.offset_at_build, nl.cutoff, nl.skin);
        let outer: std::collections::HashSet<(u32, u32, [i8; 3])> =
            nl.outer.iter().map(key).collect();
        for p in brute_pairs(&s, reach) {
            let r = dist2(&s, p.0 as usize, p.1 as usize, p.2).sqrt();
            outer_checked += 1;
            outer_tight += usize::from(r > reach - 0.1 * nl.skin);
            assert!(
                outer.contains(&p),
                "step {}: pair {p:?} at r = {r} < {reach} not in the outer list",
                s.step
            );
        }
    }
    let (refines, builds) = (s.nl.refines - refines0, s.nl.builds - builds0);
    eprintln!(
        "inner: {checked} pair checks ({tight} within a tenth of the inner skin of the limit), \
         {refines} filterings; outer: {outer_checked} checks ({outer_tight} tight), {builds} builds"
    );
    assert!(refines > 5 && builds > 2 && tight > 0 && outer_tight > 0);
}

/// Assert two pair lists are equal, naming the first difference (not printing thousands).
fn same_pairs(got: &[(u32, u32, [i8; 3])], want: &[(u32, u32, [i8; 3])], what: &str) {
    if let Some(k) = (0..got.len().min(want.len())).find(|&k| got[k] != want[k]) {
        panic!("{what}: entry {k} is {:?}, expected {:?}", got[k], want[k]);
    }
    assert_eq!(got.len(), want.len(), "{what}: list lengths");
}

/// |x_i - x_j - shift of j's image|^2, the list's own separation formula.
fn dist2(s: &Sim, i: usize, j: usize, img: [i8; 3]) -> f64 {
    let sh = s.bx.image_shift(img);
    let (a, b) = (s.st.pos[i], s.st.pos[j]);
    let d = [
        a[0] - b[0] - sh[0],
        a[1] - b[1] - sh[1],
        a[2] - b[2] - sh[2],
    ];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}
