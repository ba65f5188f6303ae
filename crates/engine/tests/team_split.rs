//! The force team's split (issue #6, `Sim::team_job`): particle regions with the pairs whose i
//! lies in them, ghost entries for the j beyond, and the reduction of the ghosts' forces. On
//! the same state, forces, torques, springs and one step at 2, 3 and 4 threads equal the one
//! thread's to round-off (only the order of the sums on ghost particles differs), and the
//! split really has ghosts to reduce (the particles are in Morton order after a sheared run).

mod common;

use granshear_engine::prepare::{random_gas, sim_from_specimen};
use granshear_engine::sim::Sim;
use granshear_scene::Scene;

fn scene(n: usize) -> Scene {
    common::dense_sheared(n, 11)
}

/// A sheared frictional sim of `n` particles on `threads` threads after `steps` steps,
/// reordered spatially at every list build.
fn sheared_sorted(n: usize, threads: usize, steps: usize) -> Sim {
    let sc = scene(n);
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.3, threads).unwrap();
    s.set_shear_rate(sc.derived().rate);
    s.sort_min_n = 0;
    s.sort_every = 1;
    for _ in 0..steps {
        s.step(false);
    }
    assert!(!s.st.in_id_order(), "no spatial reorder happened");
    s
}

/// A copy of `a`'s state, list and history on `threads` threads.
fn copy_on(a: &Sim, threads: usize) -> Sim {
    Sim::from_parts(
        a.st.clone(),
        a.bx,
        a.nl.clone(),
        a.law,
        a.spec,
        a.dt,
        a.background,
        a.le_vel_shift,
        a.step,
        a.momentum_jump,
        threads,
    )
    .unwrap()
}

fn max_abs<const K: usize>(v: &[[f64; K]]) -> f64 {
    v.iter().flatten().fold(0.0, |m: f64, x| m.max(x.abs()))
}

fn max_diff<const K: usize>(a: &[[f64; K]], b: &[[f64; K]]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0, |m: f64, (x, y)| m.max((x - y).abs()))
}

#[test]
fn team_forces_equal_one_thread_forces_to_round_off() {
    let mut a = sheared_sorted(1500, 1, 400);
    let touching = a.nl.pairs.iter().filter(|p| p.touch).count();
    assert!(touching > 1500, "only {touching} contacts");
    a.compute_forces(false);
    let (f1, t1) = (a.st.forces(), a.st.torques());
    let (fs, ts) = (max_abs(&f1), max_abs(&t1));
    for threads in [2, 3, 4] {
        let mut b = copy_on(&a, threads);
        b.compute_forces(false);
        let (df, dt) = (
            max_diff(&f1, &b.st.forces()),
            max_diff(&t1, &b.st.torques()),
        );
        eprintln!("{threads} threads: max |df| = {df:.2e} (max |f| {fs:.2e}), max |dt| = {dt:.2e}");
        assert!(df <= 1e-12 * fs, "{threads} threads: forces differ by {df}");
        assert!(
            dt <= 1e-12 * ts,
            "{threads} threads: torques differ by {dt}"
        );
        // the particles no pair of an earlier part reaches have exactly the serial sum
        let same = f1
            .iter()
            .zip(&b.st.forces())
            .filter(|(x, y)| x == y)
            .count();
        assert!(
            same > f1.len() / 4,
            "{threads} threads: only {same} forces bit-equal"
        );
        assert!(
            same < f1.len(),
            "{threads} threads: no ghost sums at all (split untested)"
        );
        // one step (kick, drift, forces, kick, springs) from the same state
        let mut c = copy_on(&a, 1);
        c.step(false);
        b.step(false);
        let dx = max_diff(&c.st.pos, &b.st.pos);
        let dv = max_diff(&c.st.vel, &b.st.vel);
        let vs = max_abs(&c.st.vel);
        assert!(dx <= 1e-12, "{threads} threads: positions differ by {dx} d");
        assert!(
            dv <= 1e-10 * vs,
            "{threads} threads: velocities differ by {dv}"
        );
        let ds =
            c.nl.with_springs()
                .zip(b.nl.with_springs())
                .map(|((p, ps), (q, qs))| {
                    assert_eq!((p.i, p.j, p.touch), (q.i, q.j, q.touch));
                    (0..3).fold(0.0f64, |m, k| m.max((ps.shear[k] - qs.shear[k]).abs()))
                })
                .fold(0.0, f64::max);
        assert!(ds <= 1e-12, "{threads} threads: springs differ by {ds} d");
        // and the same bits again on a fresh copy that does the same
        let mut e = copy_on(&a, threads);
        e.compute_forces(false);
        e.step(false);
        assert_eq!(e.st.pos, b.st.pos, "{threads} threads: not reproducible");
        assert_eq!(
            e.st.wrench, b.st.wrench,
            "{threads} threads: not reproducible"
        );
    }
}

/// On a team the spatial reorder puts the slots slab by slab across z, so that the two
/// regions meet at two planes: far fewer ghosts than halves of one Morton curve (631 of 1000
/// particles at N = 2000), and fewer every time N grows (surface against volume).
#[test]
fn slab_order_keeps_ghosts_to_the_planes() {
    let mut frac = Vec::new();
    for n in [2000, 6000] {
        let mut s = sheared_sorted(n, 2, 100);
        let split = s.team_split();
        let ((n0, g0), (n1, g1)) = (split[0], split[1]);
        eprintln!("N = {n}: regions {n0} + {n1}, ghosts of part 0: {g0}, of part 1: {g1}");
        assert_eq!(n0 + n1, n);
        // the cut balances pairs; the half list stores a pair across a plane with its lower
        // slot, in the first slab, which therefore holds more pairs per particle
        assert!(n0.abs_diff(n1) < n / 4, "unbalanced regions {n0} and {n1}");
        assert_eq!(g1, 0, "the last part has no ghosts");
        frac.push(g0 as f64 / n1 as f64);
    }
    assert!(
        frac[0] < 0.45,
        "ghosts {:.2} of region 1 at N = 2000",
        frac[0]
    );
    assert!(
        frac[1] < frac[0],
        "ghost fraction does not fall with N: {frac:?}"
    );
}
