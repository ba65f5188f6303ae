//! Savings that must not change a bit (issue #6): the two-level neighbour list (the force loop
//! skips the pairs within the skin but far from contact) and the deferred second half kick
//! (fused into the next step's first half) each give the same positions, velocities, spins,
//! forces, torques and springs, bit for bit, as the plain step, here over a sheared run with
//! list builds, filterings and spatial reorders.

mod common;

use granshear_engine::prepare::{random_gas, sim_from_specimen};
use granshear_engine::sim::Sim;

fn sim(threads: usize, inner_skin: bool) -> Sim {
    let sc = common::dense_sheared(1500, 5);
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.3, threads).unwrap();
    // the same build and evaluation for both, with or without the inner level
    if !inner_skin {
        s.nl.set_inner_skin(0.0);
    }
    s.rebuild();
    s.compute_forces(false);
    assert_eq!(s.nl.two_level(), inner_skin);
    s.set_shear_rate(sc.derived().rate);
    s.sort_min_n = 0;
    s
}

/// Everything a step changes, as bits.
fn state_bits(s: &Sim) -> Vec<u64> {
    let st = &s.st;
    let mut v: Vec<u64> = [&st.pos, &st.vel, &st.omega]
        .iter()
        .flat_map(|a| a.iter().flatten().map(|x| x.to_bits()))
        .collect();
    for a in [st.forces(), st.torques()] {
        v.extend(a.iter().flatten().map(|x| x.to_bits()));
    }
    let mut touching: Vec<_> = s.nl.with_springs().filter(|(p, _)| p.touch).collect();
    touching.sort_by_key(|(p, _)| (p.i, p.j));
    v.extend(touching.iter().flat_map(|(_, s)| s.shear.map(f64::to_bits)));
    v
}

#[test]
fn two_level_list_gives_the_one_level_bits() {
    let (mut one, mut two) = (sim(1, false), sim(1, true));
    assert!(
        state_bits(&one) == state_bits(&two),
        "bits differ at the start"
    );
    for k in 0..1500 {
        one.step(k % 50 == 0);
        two.step(k % 50 == 0);
    }
    assert_eq!(
        one.nl.builds, two.nl.builds,
        "cell builds at the same steps"
    );
    assert!(two.nl.refines > two.nl.builds, "filterings between builds");
    assert!(two.nl.pairs.len() * 10 < one.nl.pairs.len() * 9);
    assert!(state_bits(&one) == state_bits(&two), "bits differ");
}

#[test]
fn deferred_kick_gives_the_plain_step_bits() {
    for threads in [1, 2] {
        let (mut plain, mut fused) = (sim(threads, true), sim(threads, true));
        for k in 0..1200 {
            let observe = k % 40 == 0;
            plain.step(observe);
            // deferred except at every seventh step and the observation steps
            fused.step_deferred(observe, !observe && k % 7 != 0);
        }
        assert!(fused.kick_pending());
        assert!(
            state_bits(&plain) != state_bits(&fused),
            "pending kick not visible"
        );
        fused.settle();
        assert!(
            state_bits(&plain) == state_bits(&fused),
            "bits differ at {threads} threads"
        );
    }
}
