//! Stability under stress (issue 6, item 4): each case gives a correct result or a prompt,
//! clear error (blow-up detected: non-finite state, overlap above 0.2 d, energy growth), never
//! silent garbage. All quantities are in the paper's units (d = rho_p = k_n = 1 unless a case
//! changes k_n), so strains, p* = p d / k_n, T* and overlaps / d are dimensionless.
//!
//! Fast cases run in the normal `cargo test --release`; the long ones (1e7 steps) are
//! `#[ignore]`d and run by hand:
//! `cargo test -p granshear-engine --release --test stress -- --ignored --nocapture`.

use granshear_engine::prepare::sim_from_specimen;
use granshear_engine::{prepare, shear, EngineError};
use granshear_scene::Scene;
use granshear_series::{Sample, Specimen};
use std::path::PathBuf;
use std::sync::OnceLock;

fn deck(name: &str) -> Scene {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../decks/small")
        .join(format!("{name}.toml"));
    Scene::load(&p).unwrap()
}

/// The small N = 500 packing at nu = 0.60 with a short preparation (seconds).
fn base() -> Scene {
    let mut sc = deck("small_packing_nu060_r1e-3");
    sc.preparation.gas_time = 10.0;
    sc.preparation.compression_time = 200.0;
    sc.preparation.max_relax_time = 200.0;
    sc.preparation.ke_threshold = 1e-9;
    sc
}

/// One prepared specimen shared by the tests of this file.
fn specimen() -> &'static Specimen {
    static SP: OnceLock<Specimen> = OnceLock::new();
    SP.get_or_init(|| prepare(&base(), 1, false).unwrap())
}

fn with_steps(mut sc: Scene, rate: f64, steps: u64) -> Scene {
    sc.shear.rate = rate;
    let d = sc.derived();
    sc.shear.strain = (steps as f64 - 0.5) * rate * d.dt;
    sc.shear.window = sc.shear.window.min(sc.shear.strain);
    sc.shear.sample_interval = Some(sc.shear.strain / 10.0);
    sc
}

fn mean<F: Fn(&Sample) -> f64>(s: &[Sample], f: F) -> f64 {
    s.iter().map(&f).sum::<f64>() / s.len() as f64
}

fn blow_up_cause(
    r: Result<(Vec<Sample>, granshear_series::RunMeta), EngineError>,
) -> (u64, String) {
    match r {
        Err(EngineError::BlowUp { step, cause, .. }) => (step, cause),
        Err(e) => panic!("expected a blow-up error, got another error: {e}"),
        Ok((s, _)) => panic!(
            "expected a blow-up error, the run completed: last p* = {:e}, max overlap {}",
            s.last().unwrap().p,
            s.last().unwrap().max_overlap
        ),
    }
}

// ---- time step ----------------------------------------------------------------------------

#[test]
fn dt_beyond_the_validated_limit_is_rejected_naming_field_value_and_range() {
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../decks/small/small_packing_nu060_r1e-3.toml"),
    )
    .unwrap()
    .replace("dt_over_tc = 0.02", "dt_over_tc = 0.3");
    let err = Scene::from_toml_str(&text, "stress.toml")
        .unwrap_err()
        .to_string();
    eprintln!("{err}");
    assert!(err.contains("integration.dt_over_tc"), "{err}");
    assert!(err.contains("0.3"), "{err}");
    assert!(err.contains("0.25"), "{err}");
}

/// At the largest accepted step (dt = t_c / 4) a sheared dense packing stays finite, its
/// pressure is within 15 % of the dt = t_c / 50 run over the same strain (short run from the
/// same specimen: same trajectory until rounding differences grow) and its largest overlap
/// within 1.5 times the fine step's.
#[test]
fn dt_at_the_limit_is_stable_and_close_to_the_fine_step() {
    let sp = specimen();
    let run = |dt_over_tc: f64| {
        let mut sc = base();
        sc.integration.dt_over_tc = dt_over_tc;
        let sc = with_steps(sc, 1e-2, (2000.0 * 0.02 / dt_over_tc) as u64);
        shear(&sc, sp, 1, false).unwrap().0
    };
    let fine = run(0.02);
    let coarse = run(0.25);
    let (pf, pc) = (mean(&fine[5..], |s| s.p), mean(&coarse[5..], |s| s.p));
    let (zf, zc) = (mean(&fine[5..], |s| s.z), mean(&coarse[5..], |s| s.z));
    let ov = coarse.iter().map(|s| s.max_overlap).fold(0.0, f64::max);
    let ovf = fine.iter().map(|s| s.max_overlap).fold(0.0, f64::max);
    eprintln!("dt/tc 0.02: p* {pf:.4e} Z {zf:.3}, max overlap {ovf:.4} d; dt/tc 0.25: p* {pc:.4e} Z {zc:.3}, max overlap {ov:.4} d");
    assert!(coarse.iter().all(|s| s.p.is_finite() && s.z.is_finite()));
    assert!((pc / pf - 1.0).abs() < 0.15, "p* {pc:e} against {pf:e}");
    assert!((zc - zf).abs() < 0.3, "Z {zc} against {zf}");
    // the largest overlap is an extreme over the run, so compared with the fine step's (an
    // absolute 0.05 d, as before, was exceeded by the fine step itself on another trajectory:
    // 0.057 d after the law's fused multiply-adds)
    assert!(ov < 1.5 * ovf, "max overlap {ov} d against {ovf} d");
}

/// Beyond the stability limit of velocity Verlet on the contact oscillator (dt > (2/pi) t_c,
/// scene validation bypassed) the run stops within its first 1000 steps with a blow-up error
/// naming the step and the cause.
#[test]
fn dt_beyond_the_stability_limit_stops_promptly_with_a_clear_error() {
    let sp = specimen();
    let mut sc = base();
    sc.integration.dt_over_tc = 1.0;
    let sc = with_steps(sc, 1e-3, 20_000);
    let (step, cause) = blow_up_cause(shear(&sc, sp, 1, false));
    eprintln!("dt = t_c: blow-up at step {step}: {cause}");
    assert!(step <= 1000, "detected only at step {step}");
    assert!(
        cause.contains("overlap") || cause.contains("energy") || cause.contains("non-finite"),
        "{cause}"
    );
}

// ---- stiffness ----------------------------------------------------------------------------

/// Very stiff (k_n = 2^20) and very soft (k_n = 2^-20) contacts in scene units: with the rate
/// given dimensionless and velocities scaled by sqrt(k_n), every dimensionless output must be
/// the same as for k_n = 1 (the model has no other stiffness scale). Powers of two keep the
/// scaling exact in floating point, so agreement is to rounding.
#[test]
fn very_stiff_and_very_soft_contacts_give_the_same_dimensionless_results() {
    let sp = specimen();
    let run = |kn: f64| {
        let mut sc = base();
        sc.contact.kn = kn;
        let d = sc.derived();
        let steps = 300;
        sc.shear.rate = 1e-2;
        let rate = 1e-2 / sc.scales().time;
        sc.shear.strain = (steps as f64 - 0.5) * rate * d.dt;
        sc.shear.window = sc.shear.strain;
        sc.shear.sample_interval = Some(sc.shear.strain / 10.0);
        let mut s = sp.clone();
        let v = kn.sqrt();
        for x in s.vel.iter_mut().chain(s.omega.iter_mut()) {
            *x = [x[0] * v, x[1] * v, x[2] * v];
        }
        shear(&sc, &s, 1, false).unwrap().0
    };
    let one = run(1.0);
    for kn in [2f64.powi(20), 2f64.powi(-20)] {
        let other = run(kn);
        assert_eq!(one.len(), other.len());
        for (a, b) in one.iter().zip(&other) {
            let rel = |x: f64, y: f64| (x - y).abs() / x.abs().max(1e-300);
            assert!(rel(a.p, b.p) < 1e-9, "kn {kn}: p* {} vs {}", a.p, b.p);
            assert!(
                rel(a.temp, b.temp) < 1e-9,
                "kn {kn}: T* {} vs {}",
                a.temp,
                b.temp
            );
            assert_eq!(a.z, b.z, "kn {kn}: Z");
            assert!((a.strain - b.strain).abs() < 1e-12);
        }
        eprintln!(
            "kn = {kn:e}: final p* {:.6e} (kn = 1: {:.6e}), Z {:.4}",
            other.last().unwrap().p,
            one.last().unwrap().p,
            other.last().unwrap().z
        );
    }
}

// ---- shear rate ---------------------------------------------------------------------------

/// A high but physical rate (gamma_dot* = 0.05, far above the paper's 3.16e-5): the packing is
/// fluidised, the run completes, overlaps stay below 0.2 d, and the pressure is of collisional
/// (Bagnold) size, i.e. well above the quasi-static p* of the same packing at 1e-3.
#[test]
fn high_shear_rate_completes_with_bounded_overlaps() {
    let sp = specimen();
    let fast = shear(&with_steps(base(), 5e-2, 4000), sp, 1, false)
        .unwrap()
        .0;
    let slow = shear(&with_steps(base(), 1e-3, 4000), sp, 1, false)
        .unwrap()
        .0;
    let ov = fast.iter().map(|s| s.max_overlap).fold(0.0, f64::max);
    let (pf, ps) = (fast.last().unwrap().p, slow.last().unwrap().p);
    eprintln!(
        "rate 5e-2: p* {pf:.4e}, T* {:.3e}, max overlap {ov:.4} d; rate 1e-3: p* {ps:.4e}",
        fast.last().unwrap().temp
    );
    assert!(fast.iter().all(|s| s.p.is_finite() && s.temp.is_finite()));
    assert!(ov < 0.2);
    assert!(
        pf > ps,
        "p* at 5e-2 ({pf:e}) should exceed p* at 1e-3 ({ps:e})"
    );
}

/// An absurd rate (gamma_dot* = 1, the largest the scene accepts) crushes the soft spheres: the
/// run stops promptly with a blow-up error instead of producing numbers.
#[test]
fn extreme_shear_rate_stops_with_a_clear_error() {
    let sp = specimen();
    let (step, cause) = blow_up_cause(shear(&with_steps(base(), 1.0, 20_000), sp, 1, false));
    eprintln!("rate 1: blow-up at step {step}: {cause}");
    assert!(step <= 2000, "detected only at step {step}");
    assert!(
        cause.contains("overlap") || cause.contains("energy"),
        "{cause}"
    );
}

// ---- density ------------------------------------------------------------------------------

/// nu = 0.70, far above random close packing (~0.64): the preparation compresses to a
/// strongly overlapping jammed packing (overlaps a few % of d, Z well above isostatic 4 for
/// mu = 0.5), and the shear runs; nothing is silently clipped.
#[test]
fn above_random_close_packing_prepares_and_shears() {
    let mut sc = base();
    sc.preparation.nu = 0.70;
    sc.validate("stress").unwrap();
    let sp = prepare(&sc, 1, false).unwrap();
    let s = shear(&with_steps(sc.clone(), 1e-3, 2000), &sp, 1, false)
        .unwrap()
        .0;
    let last = s.last().unwrap();
    eprintln!(
        "nu 0.70: Z0 {:.3} p0* {:.4e}; after shear Z {:.3} p* {:.4e} max overlap {:.4} d",
        sp.z0, sp.p0, last.z, last.p, last.max_overlap
    );
    assert!(sp.z0 > 6.0, "Z0 = {}", sp.z0);
    assert!(sp.p0 > 5e-3, "p0* = {}", sp.p0);
    assert!(last.max_overlap > 0.01 && last.max_overlap < 0.2);
}

// ---- huge initial overlaps ----------------------------------------------------------------

/// A specimen in which one particle sits half a diameter inside another (a corrupted or
/// hand-made file) is refused before the first step, naming the overlap and the 0.2 d limit
/// (without the check the pair is launched apart and the run goes on silently).
#[test]
fn huge_initial_overlap_is_refused_before_the_first_step() {
    let mut sp = specimen().clone();
    let p0 = sp.pos[0];
    sp.pos[1] = [p0[0] + 0.5, p0[1], p0[2]];
    let err = shear(&with_steps(base(), 1e-3, 2000), &sp, 1, false).unwrap_err();
    let msg = err.to_string();
    eprintln!("overlap 0.5 d: {msg}");
    assert!(matches!(err, EngineError::Input { .. }), "{msg}");
    assert!(
        msg.contains("overlap") && msg.contains("0.5000 d") && msg.contains("0.2 d"),
        "{msg}"
    );
}

// ---- threads ------------------------------------------------------------------------------

/// Statistics do not depend on the thread count: mean p* and Z over a sheared run at 1, 2 and 3
/// threads agree within 2 % and 0.05; each thread count is bit-for-bit reproducible.
#[test]
fn statistics_independent_of_threads_and_bits_reproducible() {
    let sp = specimen();
    let sc = with_steps(base(), 1e-2, 3000);
    let runs: Vec<Vec<Sample>> = [1, 2, 3]
        .iter()
        .map(|&t| shear(&sc, sp, t, false).unwrap().0)
        .collect();
    let again = shear(&sc, sp, 2, false).unwrap().0;
    for (a, b) in runs[1].iter().zip(&again) {
        assert_eq!(a.p.to_bits(), b.p.to_bits());
        assert_eq!(a.sxz.to_bits(), b.sxz.to_bits());
    }
    let p1 = mean(&runs[0][3..], |s| s.p);
    let z1 = mean(&runs[0][3..], |s| s.z);
    for (k, r) in runs.iter().enumerate() {
        let (p, z) = (mean(&r[3..], |s| s.p), mean(&r[3..], |s| s.z));
        eprintln!("{} threads: mean p* {p:.5e}, Z {z:.4}", k + 1);
        assert!((p / p1 - 1.0).abs() < 0.02);
        assert!((z - z1).abs() < 0.05);
    }
}

// ---- long runs (by hand) ------------------------------------------------------------------

/// 1e7 steps of an elastic frictionless gas (e = 1, mu = 0, N = 250, nu = 0.3, dt = t_c / 50):
/// no blow-up and the total energy (kinetic + elastic) within 1 % of its start. Measured
/// 2026-12-13 (1780 s on the loaded team machine): worst |dE/E| = 4.6e-3, mean over the first
/// tenth 4.9e-4, over the last tenth 3.8e-3: the error grows (velocity Verlet is not exactly
/// energy-conserving across the kinks of the piecewise-linear contact force; each contact
/// onset/end adds an O((dt/t_c)^2) error), it does not stay at the 1e-4..1e-3 level of 1e5 steps.
/// A broken integrator (e.g. a missing half kick) fails this at once.
#[test]
#[ignore]
fn long_elastic_gas_1e7_steps_conserves_energy() {
    let mut sc = deck("small_gas_nu059_r1e-3");
    sc.particles.count = 250;
    sc.contact.en = 1.0;
    sc.contact.et = Some(1.0);
    sc.contact.mu = 0.0;
    sc.preparation.nu0 = 0.3;
    sc.preparation.nu = 0.3;
    sc.preparation.mu0 = 0.0;
    sc.preparation.gas_temperature = 1e-3;
    sc.validate("stress").unwrap();
    let gas = granshear_engine::random_gas(&sc).unwrap();
    let mut sim = sim_from_specimen(&sc, &gas, 0.0, 1).unwrap();
    let energy = |sim: &granshear_engine::sim::Sim| {
        sim.kinetic_energy() + sim.elastic_energy_and_max_overlap().0
    };
    let e0 = energy(&sim);
    let steps = 10_000_000u64;
    let mut trace = Vec::new();
    let t0 = std::time::Instant::now();
    for k in 1..=steps {
        sim.step(false);
        if k % 100_000 == 0 {
            trace.push(energy(&sim) / e0 - 1.0);
            sim.check_blowup("long", k, 1.0).unwrap();
        }
    }
    let n = trace.len();
    let head: f64 = trace[..n / 10].iter().sum::<f64>() / (n / 10) as f64;
    let tail: f64 = trace[n - n / 10..].iter().sum::<f64>() / (n / 10) as f64;
    let worst = trace.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    eprintln!(
        "1e7 steps in {:.0} s: worst |dE/E| {worst:.2e}, mean first tenth {head:.2e}, last tenth {tail:.2e}",
        t0.elapsed().as_secs_f64()
    );
    assert!(worst < 1e-2, "worst |dE/E| = {worst:e}");
    assert!(tail.abs() < 1e-2, "last tenth mean dE/E = {tail:e}");
}

/// 1e7 steps of a sheared frictional packing (N = 500, nu = 0.60, mu = 0.3, gamma_dot* = 1e-3,
/// strain ~ 324): completes without a blow-up, and the steady
/// mean p* of the first and second halves agree within 10 %; ~5-10 minutes in release.
#[test]
#[ignore]
fn long_sheared_run_1e7_steps_is_steady() {
    let sp = specimen();
    let mut sc = with_steps(base(), 1e-3, 10_000_000);
    sc.shear.sample_interval = Some(0.05);
    sc.shear.window = 0.5;
    let t0 = std::time::Instant::now();
    let (s, meta) = shear(&sc, sp, 1, false).unwrap();
    let half = s.len() / 2;
    let (p1, p2) = (mean(&s[20..half], |x| x.p), mean(&s[half..], |x| x.p));
    let (z1, z2) = (mean(&s[20..half], |x| x.z), mean(&s[half..], |x| x.z));
    eprintln!(
        "{} steps in {:.0} s ({:.3e} particle-steps/s): strain {:.1}, p* halves {p1:.4e} {p2:.4e}, Z halves {z1:.3} {z2:.3}",
        meta.steps,
        t0.elapsed().as_secs_f64(),
        meta.particle_steps_per_s,
        s.last().unwrap().strain
    );
    assert!(meta.complete);
    assert!((p2 / p1 - 1.0).abs() < 0.1);
    assert!((z2 - z1).abs() < 0.2);
}
