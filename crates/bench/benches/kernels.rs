//! Criterion micro-benchmarks of the engine's hot parts on the throughput scene (nu = 0.60,
//! mu = 0.3, Lees-Edwards shear at gamma_dot* = 1e-3, N = 2000, one thread): the force kernel
//! (one pass of the pair loop over the Verlet list), a neighbour-list rebuild (cell list, Verlet
//! list, history merge), the observables of one sample and one full velocity-Verlet step. The specimen comes from the cache of
//! `granshear bench` (prepared on first use). Run: `cargo bench -p granshear-bench`.
//! Timings only; nothing here asserts a speed.

use criterion::{criterion_group, criterion_main, Criterion};
use granshear_bench::common::{default_cache, quick_preparation, specimen, BASE_SCENE};
use granshear_engine::observe::{Observer, Region};
use granshear_engine::prepare::sim_from_specimen;
use granshear_engine::sim::Sim;
use granshear_scene::Scene;
use std::hint::black_box;

fn sheared_sim(n: usize) -> (Sim, Scene) {
    let mut scene = Scene::load(std::path::Path::new(BASE_SCENE)).expect("base scene");
    scene.particles.count = n;
    quick_preparation(&mut scene);
    let (sp, _) = specimen(&scene, &default_cache()).expect("specimen");
    let mut sim = sim_from_specimen(&scene, &sp, scene.contact.mu, 1).expect("sim");
    sim.set_shear_rate(scene.shear.rate / scene.scales().time);
    // develop some tangential history first
    for _ in 0..200 {
        sim.step(false);
    }
    (sim, scene)
}

fn kernels(c: &mut Criterion) {
    let n = 2000;
    let (mut sim, scene) = sheared_sim(n);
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
