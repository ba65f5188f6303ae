//! The comparator and the critical-point analysis on synthetic series with known answers:
//! same-process pairs agree, known shifts of the steady means or of the solidification onset are
//! caught, the false-alarm share and the power are measured over many independent pairs, and a
//! sweep built with a known crossing returns it.
mod common;

use granshear_compare::critical::CheckStatus;
use granshear_compare::stats::synth::ar1;
use granshear_compare::stats::{mean_estimate, tost};
use granshear_compare::{
    agreement_study, compare_runs, critical_point, CompareOptions, CriticalReference, SteadyStart,
    Tolerances, Verdict,
};
use granshear_series::{Run, RunMeta, Sample};
use std::path::PathBuf;

fn meta(code: &str, seed: u64, nu: f64, rate: f64, mu: f64) -> RunMeta {
    common::meta(code, seed, common::scene(nu, rate, mu))
}

/// A shear run: Z relaxes from `z0` to `z_ss` with strain constant `g0` (crossing 4.6 on the way
/// when z0 < 4.6 < z_ss), AR(1) noise of sd `z_sd` (phi 0.8); p* = 1e-2 (Z - 4)^2 with 2 %
/// noise; T* ~ 1e-6 with 10 % noise; sxz = 0.3 p.
struct Spec {
    n: usize,
    ds: f64,
    z0: f64,
    z_ss: f64,
    g0: f64,
    z_sd: f64,
    /// AR(1) coefficient of the Z noise.
    phi: f64,
    seed: u64,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            n: 2000,
            ds: 0.001,
            z0: 3.0,
            z_ss: 5.0,
            g0: 0.1,
            z_sd: 0.03,
            phi: 0.8,
            seed: 1,
        }
    }
}

fn run(sp: &Spec) -> Run {
    let nz = ar1(sp.n, sp.phi, 0.0, sp.z_sd, sp.seed * 4 + 1);
    let np = ar1(sp.n, 0.8, 0.0, 0.02, sp.seed * 4 + 2);
    let nt = ar1(sp.n, 0.5, 0.0, 0.1, sp.seed * 4 + 3);
    let ns = ar1(sp.n, 0.5, 0.0, 0.02, sp.seed * 4 + 4);
    let samples = (0..sp.n)
        .map(|i| {
            let g = i as f64 * sp.ds;
            let z = sp.z_ss + (sp.z0 - sp.z_ss) * (-g / sp.g0).exp() + nz[i];
            let p = 1e-2 * (z - 4.0).max(0.05).powi(2) * (1.0 + np[i]);
            Sample {
                step: i as u64 * 100,
                t: g / 1e-4,
                strain: g,
                z,
                p,
                temp: 1e-6 * (1.0 + nt[i]),
                sxz: 0.3 * p * (1.0 + ns[i]),
                ..Sample::default()
            }
        })
        .collect();
    Run {
        dir: PathBuf::from(format!("synthetic/seed{}", sp.seed)),
        samples,
        meta: Some(meta("synthetic", sp.seed, 0.6, 1e-4, 0.3)),
    }
}

/// Default runs with the given seeds.
fn default_runs(seeds: std::ops::Range<u64>) -> Vec<Run> {
    seeds
        .map(|seed| {
            run(&Spec {
                seed,
                ..Spec::default()
            })
        })
        .collect()
}

#[test]
fn same_process_agrees_on_every_quantity() {
    let a = run(&Spec::default());
    let b = run(&Spec {
        seed: 2,
        ..Spec::default()
    });
    let c = compare_runs(
        &[a],
        &[b],
        &Tolerances::default(),
        &CompareOptions::default(),
    )
    .unwrap();
    let text = c.render_text();
    assert!(c.agree(), "{text}");
    for q in ["Z", "p", "T", "mu_eff"] {
        assert_eq!(c.steady_verdict(q), Some(Verdict::Agree), "{q}\n{text}");
    }
    // Onset: Z = 5 - 2 exp(-g/0.1) crosses 4.6 at g = 0.1 ln(5) = 0.161.
    let o = c.onset.a.strain.unwrap();
    assert!((o - 0.161).abs() < 0.02, "{o}\n{text}");
    assert_eq!(c.onset.verdict, Verdict::Agree);
    // The steady state starts after the transient (|Z - Zss| < noise after ~0.4).
    assert!(c.steady_start > 0.15 && c.steady_start < 0.8, "{text}");
    assert!(text.contains("VERDICT: AGREE"));
    let json = serde_json::to_value(&c).unwrap();
    assert_eq!(json["verdict"], "agree");
}

#[test]
fn a_shift_of_the_steady_coordination_number_is_caught() {
    let a = run(&Spec::default());
    // +4 % in steady Z (margin 2 %), and p* follows it.
    let b = run(&Spec {
        seed: 2,
        z_ss: 5.2,
        ..Spec::default()
    });
    let c = compare_runs(
        &[a],
        &[b],
        &Tolerances::default(),
        &CompareOptions::default(),
    )
    .unwrap();
    assert_eq!(
        c.steady_verdict("Z"),
        Some(Verdict::Differ),
        "{}",
        c.render_text()
    );
    assert_eq!(c.steady_verdict("p"), Some(Verdict::Differ));
    assert!(!c.agree());
    assert!(c.failures().iter().any(|f| f.starts_with("Z ")));
    let z = c.steady.iter().find(|s| s.quantity == "Z").unwrap();
    assert!((z.rel_diff + 0.04).abs() < 0.005, "{}", z.rel_diff);
}

#[test]
fn a_late_solidification_onset_is_caught() {
    let a = run(&Spec::default());
    // g0 0.1 -> 0.25: crossing at 0.40 instead of 0.16; same steady state.
    let b = run(&Spec {
        seed: 2,
        g0: 0.25,
        n: 3000,
        ..Spec::default()
    });
    let c = compare_runs(
        &[a],
        &[b],
        &Tolerances::default(),
        &CompareOptions::default(),
    )
    .unwrap();
    assert_eq!(c.onset.verdict, Verdict::Differ, "{}", c.render_text());
    assert!(!c.agree());
    let t = c.transient.iter().find(|t| t.quantity == "Z").unwrap();
    assert!(
        !t.outside.is_empty() && t.outside[0].0 < 0.4,
        "{:?}",
        t.outside
    );
}

#[test]
fn seed_ensembles_compare_and_agree() {
    let a = default_runs(10..13);
    let b = default_runs(20..23);
    let c = compare_runs(&a, &b, &Tolerances::default(), &CompareOptions::default()).unwrap();
    assert!(c.agree(), "{}", c.render_text());
    let z = c.steady.iter().find(|s| s.quantity == "Z").unwrap();
    assert_eq!(z.a.unwrap().runs, 3);
    assert_eq!(c.onset.a.per_run.len(), 3);
}

#[test]
fn unusable_inputs_are_errors() {
    let a = run(&Spec::default());
    let mut late = run(&Spec {
        seed: 2,
        ..Spec::default()
    });
    for s in &mut late.samples {
        s.strain += 5.0;
    }
    let tol = Tolerances::default();
    let o = CompareOptions::default();
    let e = compare_runs(std::slice::from_ref(&a), &[late], &tol, &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("do not overlap") && e.contains("covers"), "{e}");
    let short = Run {
        samples: a.samples[..50].to_vec(),
        ..a.clone()
    };
    let e = compare_runs(std::slice::from_ref(&a), &[short], &tol, &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("windows"), "{e}");
    let mut inc = a.clone();
    inc.meta.as_mut().unwrap().complete = false;
    let e = compare_runs(std::slice::from_ref(&a), &[inc], &tol, &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("incomplete"), "{e}");
    let bad = CompareOptions {
        window: -1.0,
        ..CompareOptions::default()
    };
    let e = compare_runs(
        std::slice::from_ref(&a),
        std::slice::from_ref(&a),
        &tol,
        &bad,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("window = -1"), "{e}");
}

/// Equivalence margin used by the power studies: 4 standard errors of the difference.
fn ar1_se(n: usize, phi: f64, sd: f64) -> f64 {
    sd * ((1.0 + phi) / ((1.0 - phi) * n as f64)).sqrt()
}

#[test]
fn false_alarms_and_power_of_tost_on_ar1_pairs() {
    // 200 pairs of independent AR(1) series (phi 0.8, n 4000); margin 4 se_diff.
    let (n, phi, sd) = (4000, 0.8, 1.0);
    let se_diff = 2f64.sqrt() * ar1_se(n, phi, sd);
    let margin = 4.0 * se_diff;
    let share = |shift: f64, want: &dyn Fn(Verdict) -> bool| {
        let pairs = 200;
        let hits = (0..pairs)
            .filter(|&k| {
                let a = mean_estimate(&ar1(n, phi, 0.0, sd, 10_000 + 2 * k)).unwrap();
                let b = mean_estimate(&ar1(n, phi, shift, sd, 10_001 + 2 * k)).unwrap();
                want(tost(&a, &b, margin, 0.05).verdict)
            })
            .count();
        hits as f64 / pairs as f64
    };
    let agree = share(0.0, &|v| v == Verdict::Agree);
    let caught4 = share(4.0 * se_diff, &|v| v != Verdict::Agree);
    let caught6 = share(6.0 * se_diff, &|v| v != Verdict::Agree);
    let differ8 = share(8.0 * se_diff, &|v| v == Verdict::Differ);
    println!("TOST on 200 AR(1) pairs: same mean agree {agree:.3}; shift 4 se_diff not-agree {caught4:.3}; shift 6 se_diff not-agree {caught6:.3}; shift 8 se_diff differ {differ8:.3}");
    assert!(agree >= 0.9, "false alarms: agree share {agree}");
    assert!(caught4 >= 0.85, "{caught4}");
    assert!(caught6 >= 0.98, "{caught6}");
    assert!(differ8 >= 0.5, "{differ8}");
}

#[test]
fn false_alarms_and_power_of_the_comparator_on_synthetic_runs() {
    // 50 pairs of independent synthetic runs through the whole comparator. Z margin set to
    // 4 standard errors of the steady difference so the test has teeth; other margins default.
    let spec = |seed, z_ss| Spec {
        seed,
        z_ss,
        n: 3000,
        ..Spec::default()
    };
    let steady_n = 2500; // samples after the transient, roughly
    let se_diff = 2f64.sqrt() * ar1_se(steady_n, 0.8, 0.03);
    let mut tol = Tolerances::default();
    tol.steady.get_mut("Z").unwrap().rel = 0.0;
    tol.steady.get_mut("Z").unwrap().abs = 4.0 * se_diff;
    let o = CompareOptions::default();
    let pairs = 50;
    let same: Vec<(Vec<Run>, Vec<Run>)> = (0..pairs)
        .map(|k| {
            (
                vec![run(&spec(1000 + 3 * k, 5.0))],
                vec![run(&spec(1001 + 3 * k, 5.0))],
            )
        })
        .collect();
    let study = agreement_study(&same, &tol, &o).unwrap();
    assert_eq!(study.pairs, pairs as usize);
    assert_eq!(study.failures.len(), study.pairs - study.agree);
    let share = study.share_agree;
    let mut caught = 0;
    for k in 0..pairs {
        let a = run(&spec(1000 + 3 * k, 5.0));
        let s = run(&spec(1002 + 3 * k, 5.0 + 6.0 * se_diff));
        if compare_runs(&[a], &[s], &tol, &o)
            .unwrap()
            .steady_verdict("Z")
            != Some(Verdict::Agree)
        {
            caught += 1;
        }
    }
    let power = caught as f64 / pairs as f64;
    println!("comparator on {pairs} synthetic pairs: all-quantities agree {share:.3}; Z shift of 6 se_diff ({:.4}) caught {power:.3}", 6.0 * se_diff);
    assert!(share >= 0.88, "agree share {share}");
    assert!(power >= 0.9, "power {power}");
}

/// A sweep with a known crossing: Z_ss = 4.6 + s_rate (nu - 0.596), slopes 60 and 110;
/// p* = 0.02 (Z - 4.6)^2 (+0.1 %) in the solid, 1e-6 (+-30 %) in the fluid.
fn sweep_run(nu: f64, rate: f64, slope: f64, seed: u64, nu_c: f64) -> Run {
    let n = 1500;
    let z_ss = 4.6 + slope * (nu - nu_c);
    let solid = z_ss > 4.6;
    let nz = ar1(n, 0.7, 0.0, if solid { 0.005 } else { 0.05 }, seed * 2);
    let np = ar1(n, 0.3, 0.0, if solid { 1e-3 } else { 0.3 }, seed * 2 + 1);
    let samples = (0..n)
        .map(|i| {
            let g = i as f64 * 1e-3;
            let z = z_ss + nz[i];
            let p = if solid {
                0.02 * (z_ss - 4.6).powi(2) * (1.0 + np[i])
            } else {
                1e-6 * (1.0 + np[i])
            };
            Sample {
                step: i as u64,
                t: g / rate,
                strain: g,
                z,
                p,
                ..Sample::default()
            }
        })
        .collect();
    Run {
        dir: PathBuf::from(format!("sweep/nu{nu}_rate{rate}")),
        samples,
        meta: Some(meta("synthetic", seed, nu, rate, 0.3)),
    }
}

/// Three seeds per cell (rate, nu).
fn sweep(nu_c: f64) -> Vec<Run> {
    sweep_seeds(nu_c, 3)
}

fn sweep_seeds(nu_c: f64, seeds: u64) -> Vec<Run> {
    let mut v = Vec::new();
    let mut seed = 1;
    for (rate, slope) in [(1e-5, 60.0), (1e-4, 110.0)] {
        for nu in [0.58, 0.59, 0.60, 0.61, 0.62] {
            for _ in 0..seeds {
                let mut r = sweep_run(nu, rate, slope, seed, nu_c);
                r.dir = PathBuf::from(format!("sweep/nu{nu}_rate{rate}_seed{seed}"));
                v.push(r);
                seed += 1;
            }
        }
    }
    v
}

#[test]
fn critical_point_of_a_known_crossing() {
    let r = critical_point(&sweep(0.596), &CriticalReference::default()).unwrap();
    let text = r.render_text();
    assert!(r.pass(), "{text}");
    assert!((r.nu_c.estimate - 0.596).abs() < 0.002, "{text}");
    assert!((r.z_c.estimate - 4.6).abs() < 0.05, "{text}");
    assert!(r.nu_c.ci_lo <= 0.596 && 0.596 <= r.nu_c.ci_hi, "{text}");
    assert!(r.bootstrap_cross_share > 0.95);
    // The fits at mu = 0.3 (0.5949, 4.563) are also met.
    assert_eq!(r.fit_nu_c.status, CheckStatus::Within);
    assert!((r.fit_z_c.reference - 4.5628).abs() < 1e-3);
    // Classes: nu <= 0.59 fluid, nu >= 0.60 solid, by both criteria.
    for s in &r.runs {
        assert!(s.consistent, "{text}");
    }
    let f = r.solid_fit.unwrap();
    assert!(
        (f.z_c - 4.6).abs() < 0.05 && (f.prefactor - 0.02).abs() < 0.002,
        "{text}"
    );
    // Deterministic bits.
    let again = critical_point(&sweep(0.596), &CriticalReference::default()).unwrap();
    assert_eq!(r.nu_c.ci_lo.to_bits(), again.nu_c.ci_lo.to_bits());
}

#[test]
fn one_seed_per_cell_gives_no_critical_verdict() {
    let r = critical_point(&sweep_seeds(0.596, 1), &CriticalReference::default()).unwrap();
    let text = r.render_text();
    assert_eq!(r.min_seeds, 1);
    assert_eq!(r.nu_c.status, CheckStatus::Inconclusive, "{text}");
    assert_eq!(r.z_c.status, CheckStatus::Inconclusive, "{text}");
    assert_eq!(r.result_word(), "INCONCLUSIVE");
    assert!(
        text.contains("cannot show the specimen-to-specimen scatter"),
        "{text}"
    );
    assert!(text.contains("one seed: no specimen scatter"), "{text}");
    // The same seed twice in a cell is one specimen, not two.
    let mut dup = sweep_seeds(0.596, 2);
    let s0 = dup[0].meta.as_ref().unwrap().seed;
    dup[1].meta.as_mut().unwrap().seed = s0;
    let e = critical_point(&dup, &CriticalReference::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("same specimen"), "{e}");
}

#[test]
fn critical_point_off_the_reference_fails() {
    let r = critical_point(&sweep(0.615), &CriticalReference::default()).unwrap();
    assert!(!r.pass(), "{}", r.render_text());
    let json = serde_json::to_string(&r).unwrap();
    let back: granshear_compare::CriticalResult = serde_json::from_str(&json).unwrap();
    assert_eq!(back.nu_c.status, r.nu_c.status);
    assert!((r.nu_c.estimate - 0.615).abs() < 0.003);
}

#[test]
fn critical_needs_two_rates_and_one_friction() {
    let one_rate: Vec<Run> = sweep(0.596).into_iter().take(15).collect();
    let e = critical_point(&one_rate, &CriticalReference::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("two shear rates"), "{e}");
    let mut mixed = sweep(0.596);
    mixed[3].meta.as_mut().unwrap().scene["contact"]["mu"] = serde_json::json!(0.25);
    let e = critical_point(&mixed, &CriticalReference::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("mu = 0.25"), "{e}");
    let mut nometa = sweep(0.596);
    nometa[0].meta = None;
    let e = critical_point(&nometa, &CriticalReference::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("run.json"), "{e}");
}

#[test]
fn reference_values_at_other_frictions_come_from_the_fits() {
    let r = CriticalReference::default();
    assert_eq!(r.at(0.3).0, 0.596);
    let (nu, z, _) = r.at(0.5);
    assert!((nu - (0.582 + 0.058 * (-2.5f64).exp())).abs() < 1e-12);
    assert!((z - (4.15 + 1.85 * (-2.5f64).exp())).abs() < 1e-12);
}

#[test]
fn comparison_is_deterministic_and_symmetric() {
    let a = run(&Spec::default());
    let b = run(&Spec {
        seed: 2,
        ..Spec::default()
    });
    let t = Tolerances::default();
    let o = CompareOptions::default();
    let c1 = compare_runs(std::slice::from_ref(&a), std::slice::from_ref(&b), &t, &o).unwrap();
    let c2 = compare_runs(std::slice::from_ref(&a), std::slice::from_ref(&b), &t, &o).unwrap();
    assert_eq!(
        serde_json::to_string(&c1).unwrap(),
        serde_json::to_string(&c2).unwrap()
    );
    // Swapping the sides flips the differences and keeps the verdicts.
    let r = compare_runs(&[b], &[a], &t, &o).unwrap();
    for (x, y) in c1.steady.iter().zip(&r.steady) {
        assert_eq!(x.verdict, y.verdict, "{}", x.quantity);
        // quantities these synthetic runs do not measure (erot_frac, ft_fn, sliding) have none
        let (Some(ex), Some(ey)) = (x.equivalence, y.equivalence) else {
            assert!(x.equivalence.is_none() && y.equivalence.is_none());
            continue;
        };
        assert!((ex.diff + ey.diff).abs() <= 1e-12 * ex.diff.abs().max(1e-300));
    }
}

#[test]
fn unmeasured_quantities_are_skipped_not_failed() {
    // A peer that prints no temperature: T is "not measured", the rest is still judged, and the
    // comparison as a whole is not an agreement (T is required: not shown is not agreement).
    let a = run(&Spec::default());
    let mut b = run(&Spec {
        seed: 2,
        ..Spec::default()
    });
    for s in &mut b.samples {
        s.temp = f64::NAN;
    }
    let c = compare_runs(
        std::slice::from_ref(&a),
        std::slice::from_ref(&b),
        &Tolerances::default(),
        &CompareOptions::default(),
    )
    .unwrap();
    assert_eq!(c.steady_verdict("T"), Some(Verdict::NotMeasured));
    // NaN fields (effect sizes of an unmeasured quantity) survive a JSON round trip as null.
    let json = serde_json::to_string(&c).unwrap();
    let back: granshear_compare::Comparison = serde_json::from_str(&json).unwrap();
    assert_eq!(back.verdict, c.verdict);
    let t = back.steady.iter().find(|s| s.quantity == "T").unwrap();
    assert!(t.rel_diff.is_nan());
    assert!(!c.agree(), "{}", c.render_text());
    assert_eq!(c.verdict, Verdict::Inconclusive, "{}", c.render_text());
    assert_eq!(c.failures(), vec!["T (not measured)".to_string()]);
    for q in ["Z", "p", "mu_eff"] {
        assert_eq!(c.steady_verdict(q), Some(Verdict::Agree), "{q}");
    }
    assert!(c.transient.iter().all(|t| t.quantity != "T"));
    // Not required: reported, and the rest decides.
    let mut tol = Tolerances::default();
    tol.steady.get_mut("T").unwrap().required = false;
    let c = compare_runs(&[a], &[b], &tol, &CompareOptions::default()).unwrap();
    assert!(c.agree(), "{}", c.render_text());
}

#[test]
fn fluctuation_drop_event_is_located() {
    // sigma_p/p: 0.2 (fluid) until strain 0.3, then 0.002 (solid); the first window below 1e-2 is
    // [0.30, 0.31), centre 0.305, and the crossing interpolates between 0.295 and 0.305.
    let mk = |seed: u64| {
        let n = 1500;
        let noise = ar1(n, 0.0, 0.0, 1.0, seed);
        let samples: Vec<Sample> = (0..n)
            .map(|i| {
                let g = i as f64 * 1e-3;
                let rel = if g < 0.3 - 1e-9 { 0.2 } else { 0.002 };
                Sample {
                    step: i as u64,
                    t: g,
                    strain: g,
                    z: 5.0,
                    p: 1e-3 * (1.0 + rel * noise[i]),
                    ..Sample::default()
                }
            })
            .collect();
        Run {
            dir: PathBuf::from(format!("drop{seed}")),
            samples,
            meta: None,
        }
    };
    let c = compare_runs(
        &[mk(1)],
        &[mk(2)],
        &Tolerances::default(),
        &CompareOptions::default(),
    )
    .unwrap();
    let e = &c.events[0];
    assert_eq!(e.name, "p_fluctuation_drop");
    let x = e.a.strain.unwrap();
    assert!((0.295..=0.305).contains(&x), "{x}");
    assert_eq!(e.verdict, Verdict::Agree);
}

#[test]
fn different_sampling_intervals_still_agree() {
    // A peer printing every 5th sample: same windows, fewer samples per window.
    let a = run(&Spec::default());
    let mut b = run(&Spec {
        seed: 2,
        ..Spec::default()
    });
    b.samples = b.samples.into_iter().step_by(5).collect();
    let c = compare_runs(
        &[a],
        &[b],
        &Tolerances::default(),
        &CompareOptions::default(),
    )
    .unwrap();
    for q in ["Z", "p", "mu_eff"] {
        assert_eq!(
            c.steady_verdict(q),
            Some(Verdict::Agree),
            "{q}\n{}",
            c.render_text()
        );
    }
    assert_eq!(c.onset.verdict, Verdict::Agree, "{}", c.render_text());
}

/// An ensemble of `seeds`, each with a seed-specific steady Z (5 + 0.15 x a fixed offset per
/// seed, as a specimen's structure can fix it), noise from `noise_base + seed`, and `shift` added.
fn seeded_ensemble(seeds: &[u64], noise_base: u64, shift: f64) -> Vec<Run> {
    let offsets = [-1.2, 0.4, 1.5, -0.6, 0.9, -1.0];
    seeds
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            let mut r = run(&Spec {
                seed: noise_base + s,
                z_ss: 5.0 + 0.15 * offsets[k % offsets.len()] + shift,
                ..Spec::default()
            });
            r.meta.as_mut().unwrap().seed = s;
            r
        })
        .collect()
}

#[test]
fn seed_pairing_removes_a_shared_specimen_effect() {
    let seeds = [1, 2, 3, 4, 5, 6];
    let a = seeded_ensemble(&seeds, 100, 0.0);
    let b = seeded_ensemble(&seeds, 200, 0.0);
    let tol = Tolerances::default();
    let c = compare_runs(&a, &b, &tol, &CompareOptions::default()).unwrap();
    let z = c.steady.iter().find(|s| s.quantity == "Z").unwrap();
    assert!(z.paired, "{}", c.render_text());
    assert_eq!(z.verdict, Verdict::Agree, "{}", c.render_text());
    // Unpaired (seeds shuffled on one side), the spread between specimens (sd 0.15) swamps the
    // 2 % margin: not decidable with 6 seeds.
    let mut b2 = b.clone();
    for (k, r) in b2.iter_mut().enumerate() {
        r.meta.as_mut().unwrap().seed = 1000 + k as u64;
    }
    let c2 = compare_runs(&a, &b2, &tol, &CompareOptions::default()).unwrap();
    let z2 = c2.steady.iter().find(|s| s.quantity == "Z").unwrap();
    assert!(!z2.paired);
    assert_eq!(z2.verdict, Verdict::Inconclusive, "{}", c2.render_text());
    // A real +4 % shift is still caught when paired.
    let b3 = seeded_ensemble(&seeds, 200, 0.2);
    let c3 = compare_runs(&a, &b3, &tol, &CompareOptions::default()).unwrap();
    assert_eq!(
        c3.steady_verdict("Z"),
        Some(Verdict::Differ),
        "{}",
        c3.render_text()
    );
}

#[test]
fn an_untrusted_standard_error_does_not_make_a_difference() {
    // Short, slowly correlated series (phi 0.995: tau_int ~ 400 samples in 1500): blocking finds
    // no plateau, the standard error is underestimated. A shift just beyond the margin must
    // then be inconclusive, not "differ"; a gross shift is still a difference.
    let spec = |seed: u64, z_ss: f64| Spec {
        n: 1500,
        phi: 0.995,
        z_sd: 0.03,
        seed,
        z_ss,
        ..Spec::default()
    };
    let tol = Tolerances::default();
    let a = run(&spec(1, 5.0));
    let b = run(&spec(2, 5.18));
    let c = compare_runs(
        std::slice::from_ref(&a),
        &[b],
        &tol,
        &CompareOptions::default(),
    )
    .unwrap();
    let z = c.steady.iter().find(|s| s.quantity == "Z").unwrap();
    assert_eq!(z.verdict, Verdict::Inconclusive, "{}", c.render_text());
    assert!(
        z.notes.iter().any(|n| n.contains("worst case")),
        "{}",
        c.render_text()
    );
    let far = run(&spec(2, 5.6));
    let c = compare_runs(&[a], &[far], &tol, &CompareOptions::default()).unwrap();
    assert_eq!(
        c.steady_verdict("Z"),
        Some(Verdict::Differ),
        "{}",
        c.render_text()
    );
}

#[test]
fn steady_start_modes() {
    let a = default_runs(10..13);
    let b = default_runs(20..23);
    let tol = Tolerances::default();
    let opts = |m| CompareOptions {
        steady_start: m,
        ..CompareOptions::default()
    };
    // Declared: every run from strain 1.2, whatever MSER-5 says.
    let c = compare_runs(&a, &b, &tol, &opts(SteadyStart::From(1.2))).unwrap();
    assert!(c
        .runs_a
        .iter()
        .chain(&c.runs_b)
        .all(|r| r.steady_from == 1.2));
    assert!(c.agree(), "{}", c.render_text());
    let z = c.steady.iter().find(|s| s.quantity == "Z").unwrap();
    // 2000 samples of 0.001: strain >= 1.2 keeps samples 1200..1999 of each run.
    assert_eq!(z.a.unwrap().n, 3 * 800);
    // Common: one start for all, the largest per-run truncation.
    let c = compare_runs(&a, &b, &tol, &opts(SteadyStart::Common)).unwrap();
    let max = c
        .runs_a
        .iter()
        .chain(&c.runs_b)
        .map(|r| r.mser_strain)
        .fold(0.0, f64::max);
    assert!(c
        .runs_a
        .iter()
        .chain(&c.runs_b)
        .all(|r| r.steady_from == max));
    // Per run: each from its own truncation, none later than the common start.
    let c = compare_runs(&a, &b, &tol, &opts(SteadyStart::PerRun)).unwrap();
    assert!(c
        .runs_a
        .iter()
        .chain(&c.runs_b)
        .all(|r| r.steady_from == r.mser_strain && r.steady_from <= max));
    // A declared start beyond the data is unusable input.
    let e = compare_runs(&a, &b, &tol, &opts(SteadyStart::From(5.0))).unwrap_err();
    assert!(e.to_string().contains("steady start = 5"), "{e}");
}
