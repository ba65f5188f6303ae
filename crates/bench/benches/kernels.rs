//! Criterion micro-benchmarks of the engine's hot parts on the throughput scene (nu = 0.60,
//! mu = 0.3, Lees-Edwards shear at gamma_dot* = 1e-3, N = 2000, one thread): the force kernel
//! (one pass of the pair loop over the Verlet list), a neighbour-list rebuild (cell list, Verlet
//! list, history merge), the observables of one sample and one full velocity-Verlet step. The
//! state is `granshear_bench::common::sheared_sim`'s (the specimen from the cache of
//! `granshear bench`, prepared on first use). Run: `cargo bench -p granshear-bench`.
//! Timings only; nothing here asserts a speed.

use criterion::{criterion_group, criterion_main, Criterion};
use granshear_bench::common::sheared_sim;
use granshear_engine::observe::{Observer, Region};
use std::hint::black_box;

fn kernels(c: &mut Criterion) {
    let n = 2000;
    let (mut sim, scene) = sheared_sim(n, 1).expect("sheared scene");
    let pairs = sim.nl.pairs.len();
    let touching = sim.nl.pairs.iter().filter(|p| p.touch).count();
    eprintln!("N = {n}: {pairs} Verlet pairs, {touching} in contact");
    let mut g = c.benchmark_group(format!("n{n}"));
    g.bench_function("force_kernel", |b| {
        b.iter(|| sim.compute_forces(black_box(false)))
    });
    g.bench_function("force_kernel_observe", |b| {
        b.iter(|| sim.compute_forces(black_box(true)))
    });
    // the observables of one sample (after an observation step, as the shear loop does)
    sim.compute_forces(true);
    let (rate, sc) = (scene.shear.rate / scene.scales().time, scene.scales());
    let mut ob = Observer::default();
    g.bench_function("observe", |b| {
        b.iter(|| ob.measure(black_box(&sim), rate, Region::whole(), &sc))
    });
    g.bench_function("neighbour_rebuild", |b| b.iter(|| sim.rebuild()));
    g.bench_function("full_step", |b| b.iter(|| sim.step(black_box(false))));
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
