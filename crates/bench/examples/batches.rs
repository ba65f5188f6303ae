//! Timings of the engine's parts as the minimum, median and mean over batches, on the
//! throughput scene of `granshear bench` (N = 2000, nu = 0.60, mu = 0.3, Lees-Edwards shear at
//! gamma_dot* = 1e-3, one thread unless `BATCHES_THREADS` says otherwise). On a shared host whose
//! load comes in bursts of seconds the minimum over many short batches is the stable figure;
//! alternate two binaries of this example to compare two commits. Timings only: nothing here
//! asserts a speed.
//!
//! Run: `cargo run --release -p granshear-bench --example batches -- WHAT [BATCHES]`, WHAT one of
//! `kernel` (one force evaluation), `kernel-observe`, `observe` (one sample's observables),
//! `rebuild`, `refine` (one filtering of the outer list), `step` (a full step), `shear` (the
//! shear loop: deferred kicks, a sample every 29 steps, 290 steps a batch). Environment:
//! `BATCHES_THREADS` (threads), `BATCHES_N` (particles, 2000), `BATCHES_RATE_X` (the shear rate
//! times this, 1). The last line also gives the list builds, filterings and inner pairs.

use granshear_bench::common::sheared_sim;
use granshear_engine::observe::{Observer, Region};
use std::hint::black_box;
use std::time::Instant;

/// The environment variable `name` parsed, or `default` when it is unset or does not parse.
fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("kernel");
    let batches: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(100);
    let (threads, n) = (
        env_or("BATCHES_THREADS", 1usize),
        env_or("BATCHES_N", 2000usize),
    );
    let (mut sim, scene) = sheared_sim(n, threads).expect("sheared scene");
    // the shear rate times this (the state stays the one sheared at the scene's rate)
    let x = env_or("BATCHES_RATE_X", 1.0f64);
    let (rate, sc) = (x * scene.shear.rate / scene.scales().time, scene.scales());
    sim.set_shear_rate(rate);
    sim.compute_forces(true);
    let mut ob = Observer::default();
    let per = if what == "shear" { 290 } else { 20 };
    let mut times = Vec::with_capacity(batches);
    let (builds0, refines0, steps0) = (sim.nl.builds, sim.nl.refines, sim.step);
    for _ in 0..batches {
        let t = Instant::now();
        for k in 1..=per {
            match what {
                "kernel" => sim.compute_forces(black_box(false)),
                "kernel-observe" => sim.compute_forces(black_box(true)),
                "observe" => {
                    black_box(ob.measure(black_box(&sim), rate, Region::whole(), &sc));
                }
                "rebuild" => sim.rebuild(),
                "refine" => sim.nl.refine(&sim.st, &sim.bx),
                "step" => sim.step(black_box(false)),
                "shear" => {
                    let observe = k % 29 == 0;
                    sim.step_deferred(observe, !observe);
                    if observe {
                        black_box(ob.measure(&sim, rate, Region::whole(), &sc));
                    }
                }
                other => {
                    eprintln!("unknown WHAT {other:?}: kernel, kernel-observe, observe, rebuild, refine, step or shear");
                    std::process::exit(2);
                }
            }
        }
        times.push(t.elapsed().as_secs_f64() / per as f64 * 1e6);
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(f64::total_cmp);
    println!(
        "{what}: min {:.2} us, median {:.2} us, mean {:.2} us ({batches} batches of {per}); {} list builds and {} filterings in {} steps, {} pairs",
        times[0],
        times[times.len() / 2],
        mean,
        sim.nl.builds - builds0,
        sim.nl.refines - refines0,
        sim.step - steps0,
        sim.nl.pairs.len()
    );
}
