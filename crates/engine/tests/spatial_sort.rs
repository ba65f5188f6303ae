//! Spatial reordering of the particle slots (issue #6, `Sim::sort_spatially`): a reordered run
//! is the same physics as an unordered one (positions, spins, contact history and the
//! observables by particle id agree to round-off), reordered runs are deterministic, a
//! checkpoint taken after reorders resumes to the same bits, and what leaves the engine with a
//! particle's identity (specimen, dump) is in id order.

#![allow(clippy::needless_range_loop)]

mod common;

use granshear_engine::checkpoint::{self, SimSnapshot};
use granshear_engine::observe::{Observer, Region};
use granshear_engine::prepare::{random_gas, sim_from_specimen, specimen_from_sim};
use granshear_engine::sim::Sim;
use granshear_scene::Scene;
use granshear_series::specimen::Specimen;

fn scene(n: usize) -> Scene {
    common::sheared(n, 5, 0.58, 0.0)
}

/// A sheared frictional sim from `gas`, reordering at every list build (`sort`) or never.
fn sheared(sc: &Scene, gas: &Specimen, sort: bool) -> Sim {
    sheared_threads(sc, gas, sort, 1)
}

fn sheared_threads(sc: &Scene, gas: &Specimen, sort: bool, threads: usize) -> Sim {
    let mut s = sim_from_specimen(sc, gas, 0.3, threads).unwrap();
    s.set_shear_rate(sc.derived().rate);
    if sort {
        s.sort_every = 1;
        s.sort_min_n = 0;
    } else {
        s.sort_every = 0;
    }
    s
}

fn steps(s: &mut Sim, k: usize) {
    for _ in 0..k {
        s.step(false);
    }
}

#[test]
fn reordered_run_is_the_same_physics_by_particle_id() {
    let sc = scene(600);
    let gas = random_gas(&sc).unwrap();
    let mut a = sheared(&sc, &gas, false);
    let mut b = sheared(&sc, &gas, true);
    let n = a.st.len();
    let builds0 = a.nl.builds;
    steps(&mut a, 600);
    steps(&mut b, 600);
    eprintln!(
        "600 steps: {} list builds (unordered), {} (reordered)",
        a.nl.builds - builds0,
        b.nl.builds - builds0
    );
    assert!(a.nl.builds - builds0 >= 3, "too few rebuilds to test");
    assert!(a.st.in_id_order());
    assert!(!b.st.in_id_order(), "no reorder happened");
    let moved = (0..n).filter(|&s| b.st.id[s] as usize != s).count();
    assert!(moved > n / 2, "only {moved} of {n} particles moved slot");
    // a permutation
    let mut seen = vec![false; n];
    for &i in &b.st.id {
        assert!(!seen[i as usize]);
        seen[i as usize] = true;
    }
    // state by id: equal to round-off (summation order differs)
    let l = a.bx.l[0];
    let (pa, pb) = (a.st.by_id(&a.st.pos), b.st.by_id(&b.st.pos));
    let (wa, wb) = (a.st.by_id(&a.st.omega), b.st.by_id(&b.st.omega));
    let mut dmax: f64 = 0.0;
    let mut wmax: f64 = 0.0;
    let mut wscale: f64 = 0.0;
    for i in 0..n {
        for k in 0..3 {
            // positions may sit on either side of a periodic boundary in the two runs
            let d = pa[i][k] - pb[i][k];
            dmax = dmax.max((d - (d / l).round() * l).abs());
            wmax = wmax.max((wa[i][k] - wb[i][k]).abs());
            wscale = wscale.max(wa[i][k].abs());
        }
    }
    eprintln!("max |dx| = {dmax:.3e} d, max |d omega| = {wmax:.3e} (max |omega| {wscale:.3e})");
    assert!(dmax < 1e-9, "positions differ by {dmax} d");
    assert!(wmax < 1e-6 * wscale, "spins differ by {wmax}");
    // contact history by id: the same contacts, the same springs
    a.rebuild();
    b.rebuild();
    let (ha, hb) = (a.contact_history(), b.contact_history());
    assert!(ha.len() > n / 2, "{} contacts", ha.len());
    assert_eq!(ha.len(), hb.len());
    let smax = ha
        .iter()
        .map(|(_, s)| s.shear.iter().fold(0.0f64, |m, x| m.max(x.abs())))
        .fold(0.0, f64::max);
    for ((x, xs), (y, ys)) in ha.iter().zip(&hb) {
        assert_eq!((x.i, x.j, x.img, x.touch), (y.i, y.j, y.img, y.touch));
        for k in 0..3 {
            assert!(
                (xs.shear[k] - ys.shear[k]).abs() < 1e-6 * smax,
                "spring of ({}, {}): {:?} vs {:?}",
                x.i,
                x.j,
                xs.shear,
                ys.shear
            );
        }
    }
    // observables
    a.compute_forces(true);
    b.compute_forces(true);
    let scales = sc.scales();
    let rate = sc.derived().rate;
    let oa = Observer::default().measure(&a, rate, Region::whole(), &scales);
    let ob = Observer::default().measure(&b, rate, Region::whole(), &scales);
    let (ja, jb) = (
        serde_json::to_value(oa).unwrap(),
        serde_json::to_value(ob).unwrap(),
    );
    for (k, va) in ja.as_object().unwrap() {
        let (x, y) = (va.as_f64(), jb[k].as_f64());
        if let (Some(x), Some(y)) = (x, y) {
            assert!(
                (x - y).abs() <= 1e-6 * x.abs().max(y.abs()) + 1e-300,
                "observable {k}: {x} vs {y}"
            );
        }
    }
    // the specimen is written by id: the same as the unordered run's
    let (sa, sb) = (
        specimen_from_sim(&sc, &mut a),
        specimen_from_sim(&sc, &mut b),
    );
    assert_eq!(sa.contacts.len(), sb.contacts.len());
    for i in 0..n {
        assert_eq!(sa.diameter[i], sb.diameter[i]);
        for k in 0..3 {
            let d = sa.pos[i][k] - sb.pos[i][k];
            assert!((d - (d / l).round() * l).abs() < 1e-9);
            assert!((sa.vel[i][k] - sb.vel[i][k]).abs() < 1e-9);
        }
    }
    for (x, y) in sa.contacts.iter().zip(&sb.contacts) {
        assert_eq!((x.i, x.j, x.image), (y.i, y.j, y.image));
    }
    // the dump lists particles by id, 1..n
    let mut text = String::new();
    granshear_engine::dump::frame(&mut text, &b, 0);
    let ids: Vec<usize> = text
        .lines()
        .skip(9)
        .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(ids, (1..=n).collect::<Vec<_>>());
    let slot = b.st.slot_of_id();
    for (id, line) in text.lines().skip(9).enumerate().take(20) {
        let r: f64 = line.split_whitespace().nth(2).unwrap().parse().unwrap();
        let want = b.st.radius[slot[id] as usize];
        assert!((r - want).abs() < 1e-6 * want);
    }
}

#[test]
fn reordered_runs_are_deterministic_and_resume_from_a_checkpoint_to_the_same_bits() {
    let sc = scene(400);
    let gas = random_gas(&sc).unwrap();
    let mut a = sheared(&sc, &gas, true);
    let mut b = sheared(&sc, &gas, true);
    steps(&mut a, 300);
    steps(&mut b, 300);
    assert!(!a.st.in_id_order(), "no reorder happened");
    assert_eq!(a.st.pos, b.st.pos);
    assert_eq!(a.st.id, b.st.id);
    // two threads: deterministic too, and the same physics by id
    let mut t1 = sheared_threads(&sc, &gas, true, 2);
    let mut t2 = sheared_threads(&sc, &gas, true, 2);
    steps(&mut t1, 300);
    steps(&mut t2, 300);
    assert_eq!(t1.st.pos, t2.st.pos);
    assert_eq!(t1.st.id, t2.st.id);
    let l = a.bx.l[0];
    for (p, q) in a.st.by_id(&a.st.pos).iter().zip(&t1.st.by_id(&t1.st.pos)) {
        for k in 0..3 {
            let d = p[k] - q[k];
            assert!(
                (d - (d / l).round() * l).abs() < 1e-9,
                "1 vs 2 threads: {d}"
            );
        }
    }
    // checkpoint mid-run (through the file encoding), then both go on
    let snap = SimSnapshot::capture(&a);
    let bytes = checkpoint::encode(&snap).unwrap();
    let back: SimSnapshot = checkpoint::decode(std::path::Path::new("mem"), &bytes).unwrap();
    let mut c = back.restore().unwrap();
    c.sort_every = 1;
    c.sort_min_n = 0;
    assert_eq!(c.st.id, a.st.id);
    let builds = a.nl.builds;
    steps(&mut a, 300);
    steps(&mut c, 300);
    assert!(a.nl.builds > builds, "no rebuild after the checkpoint");
    assert_eq!(a.st.pos, c.st.pos);
    assert_eq!(a.st.vel, c.st.vel);
    assert_eq!(a.st.omega, c.st.omega);
    assert_eq!(a.st.id, c.st.id);
    assert_eq!(a.nl.pairs, c.nl.pairs);
    assert_eq!(a.nl.springs, c.nl.springs);
    // a checkpoint whose ids are not a permutation is refused, naming the field
    let mut bad = snap.clone();
    bad.id[0] = bad.id[1];
    let e = bad
        .restore()
        .err()
        .expect("duplicate id accepted")
        .to_string();
    assert!(e.contains("particle ids"), "{e}");
}
