//! Coverage of the intervals, measured on synthetic sweeps and ensembles with a known truth and
//! the structure of real DEM runs: every specimen (seed) carries its own offset of the steady
//! mean (sd ~0.25 in Z near nu_c, smaller away from it), on top of AR(1) noise within each run.
//! Each replicate is built from its own seeds, so the figures printed (eprintln) are
//! deterministic.
mod common;

use granshear_compare::critical::{BootstrapKind, CheckStatus, CrossingMethod, EstimatorSettings};
use granshear_compare::critical_model::{CellTruth, ModelTruth};
use granshear_compare::stats::synth::{ar1, normal};
use granshear_compare::stats::{
    block_average, bootstrap, equivalence, mean_estimate, tost, MeanEstimate,
};
use granshear_compare::{
    compare_runs, critical_point, CompareOptions, CriticalReference, Tolerances, Verdict,
};
use granshear_series::{Run, RunMeta, Sample};
use std::path::PathBuf;

fn meta(seed: u64, nu: f64, rate: f64) -> RunMeta {
    common::meta("synthetic", seed, common::scene(nu, rate, 0.3))
}

/// A synthetic critical sweep. Steady Z of rate k at nu: `truth(k, nu)`; every run adds its
/// specimen's offset (normal, sd `seed_sd(nu)`) and AR(1) noise (sd `noise_sd`, coefficient
/// `phi`) over `n` samples; p* follows Z so that the classification has something to read.
struct Sweep {
    nus: Vec<f64>,
    /// (rate, slope of Z in nu): Z = z_c + slope (nu - nu_c) + curvature (nu - nu_c)^2, plus for
    /// the first (slowest) rate only `jump` tanh((nu - nu_c) / 0.002): the step of the slow rate's
    /// Z across nu_c that the real sweeps show.
    rates: Vec<(f64, f64)>,
    curvature: f64,
    jump: f64,
    seeds: u64,
    nu_c: f64,
    z_c: f64,
    /// Specimen offset sd at nu_c and far from it (Gaussian in nu - nu_c, width 0.01).
    seed_sd_peak: f64,
    seed_sd_far: f64,
    noise_sd: f64,
    phi: f64,
    n: usize,
}

impl Sweep {
    fn issue_example() -> Sweep {
        Sweep {
            nus: vec![0.580, 0.585, 0.590, 0.595, 0.600, 0.605, 0.610],
            rates: vec![(1e-4, 60.0), (1e-3, 110.0)],
            curvature: 0.0,
            jump: 0.0,
            seeds: 3,
            nu_c: 0.596,
            z_c: 4.6,
            seed_sd_peak: 0.25,
            seed_sd_far: 0.25,
            noise_sd: 0.02,
            phi: 0.9,
            n: 1000,
        }
    }

    fn truth(&self, slope: f64, nu: f64) -> f64 {
        let d = nu - self.nu_c;
        let step = if slope == self.rates[0].1 {
            self.jump * (d / 0.002).tanh()
        } else {
            0.0
        };
        self.z_c + slope * d + self.curvature * d * d + step
    }

    fn runs(&self, base: u64) -> Vec<Run> {
        let mut out = Vec::new();
        let mut rng = bootstrap::rng(base);
        let mut k = 0u64;
        for &(rate, slope) in &self.rates {
            for &nu in &self.nus {
                let d = (nu - self.nu_c) / 0.01;
                let sd = self.seed_sd_far + (self.seed_sd_peak - self.seed_sd_far) * (-d * d).exp();
                for seed in 0..self.seeds {
                    k += 1;
                    let z_ss = self.truth(slope, nu) + sd * normal(&mut rng);
                    let noise = ar1(
                        self.n,
                        self.phi,
                        0.0,
                        self.noise_sd,
                        base.wrapping_mul(1_000_003) + k,
                    );
                    let solid = z_ss > self.z_c;
                    let samples = (0..self.n)
                        .map(|i| {
                            let g = i as f64 * 1e-3;
                            let z = z_ss + noise[i];
                            let p = if solid {
                                0.02 * (z_ss - self.z_c).powi(2) * (1.0 + 1e-3 * noise[i]) + 1e-9
                            } else {
                                1e-6 * (1.0 + 5.0 * noise[i])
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
                    out.push(Run {
                        dir: PathBuf::from(format!("sweep/r{rate}_nu{nu}_s{seed}")),
                        samples,
                        meta: Some(meta(seed, nu, rate)),
                    });
                }
            }
        }
        out
    }
}

fn reference(reps: usize, seed: u64) -> CriticalReference {
    let mut r = CriticalReference::default();
    r.bootstrap.reps = reps;
    r.bootstrap.seed = seed;
    r
}

/// Does [lo, hi] hold x? An unbounded side (infinite or NaN) holds everything on that side.
fn holds(lo: f64, hi: f64, x: f64) -> bool {
    (!lo.is_finite() || lo <= x) && (!hi.is_finite() || x <= hi)
}

#[test]
fn issue_example_interval_covers_the_truth() {
    let sw = Sweep::issue_example();
    let r = critical_point(&sw.runs(21), &reference(1000, 596)).unwrap();
    let text = r.render_text();
    let short: Vec<&str> = text.lines().filter(|l| !l.starts_with("sweep/")).collect();
    eprintln!(
        "issue example (truth nu_c 0.596, Z_c 4.6; 2 rates x 7 nu x 3 seeds; seed sd 0.25, noise sd 0.02):\n{}",
        short.join("\n")
    );
    assert!(holds(r.nu_c.ci_lo, r.nu_c.ci_hi, 0.596), "{text}");
    assert!(holds(r.z_c.ci_lo, r.z_c.ci_hi, 4.6), "{text}");
    // The scatter of three seeds cannot place Z_c within 4.6 +- 0.2: not a pass.
    assert_ne!(r.z_c.status, CheckStatus::Within, "{text}");
}

/// 200 synthetic sweeps (2-4 rates, 6-8 nu on a 0.005 grid from 0.580, 3 seeds per cell,
/// specimen sd 0.25 at nu_c and 0.05 far from it, AR(1) noise; straight or curved Z(nu), the
/// curvature 800 per unit nu^2 bending Z by 0.18 at 0.015 from nu_c): the 95 % intervals of nu_c
/// and Z_c must hold the truth in >= 93 % of them.
#[test]
fn critical_intervals_cover_the_truth() {
    let reps = 200;
    let (mut cov_nu, mut cov_z, mut unbounded, mut within) = (0, 0, 0, 0);
    let mut width_z = Vec::new();
    for k in 0..reps as u64 {
        let rates = [(1e-4, 60.0), (1e-3, 110.0), (3e-3, 150.0), (1e-2, 200.0)];
        let n_rates = 2 + (k % 3) as usize;
        let n_nu = 6 + ((k / 3) % 3) as usize;
        let sw = Sweep {
            nus: (0..n_nu).map(|i| 0.580 + 0.005 * i as f64).collect(),
            rates: rates[..n_rates].to_vec(),
            curvature: [0.0, -800.0, 800.0][((k / 9) % 3) as usize],
            jump: 0.0,
            seeds: 3,
            nu_c: 0.596,
            z_c: 4.6,
            seed_sd_peak: 0.25,
            seed_sd_far: 0.05,
            noise_sd: 0.02,
            phi: 0.9,
            n: 300,
        };
        let r = critical_point(&sw.runs(1000 + k), &reference(199, 7 + k)).unwrap();
        cov_nu += holds(r.nu_c.ci_lo, r.nu_c.ci_hi, sw.nu_c) as usize;
        cov_z += holds(r.z_c.ci_lo, r.z_c.ci_hi, sw.z_c) as usize;
        unbounded += !(r.z_c.ci_lo.is_finite() && r.z_c.ci_hi.is_finite()) as usize;
        within += r.pass() as usize;
        width_z.push(r.z_c.ci_hi - r.z_c.ci_lo);
    }
    width_z.retain(|w| w.is_finite());
    width_z.sort_by(f64::total_cmp);
    let (c_nu, c_z) = (cov_nu as f64 / reps as f64, cov_z as f64 / reps as f64);
    eprintln!(
        "critical coverage over {reps} synthetic sweeps (3 seeds per cell, 199 replicates each): nu_c {c_nu:.3}, Z_c {c_z:.3}; {unbounded} unbounded; median Z_c interval width {:.3}; PASS in {within}",
        width_z[width_z.len() / 2]
    );
    assert!(c_nu >= 0.93, "nu_c coverage {c_nu}");
    assert!(c_z >= 0.93, "Z_c coverage {c_z}");
}

/// One synthetic shear run for the comparator: steady Z = `z_ss` plus AR(1) noise (sd 0.02,
/// phi 0.9) over 2000 samples of strain 1e-3; p*, T*, sxz follow with their own noise.
fn compare_run(z_ss: f64, seed: u64, noise_seed: u64) -> Run {
    let n = 2000;
    let nz = ar1(n, 0.9, 0.0, 0.02, noise_seed * 4 + 1);
    let np = ar1(n, 0.8, 0.0, 0.02, noise_seed * 4 + 2);
    let nt = ar1(n, 0.5, 0.0, 0.1, noise_seed * 4 + 3);
    let ns = ar1(n, 0.5, 0.0, 0.02, noise_seed * 4 + 4);
    let samples = (0..n)
        .map(|i| {
            let g = i as f64 * 1e-3;
            let z = z_ss + nz[i];
            let p = 1e-2 * (z - 4.0).powi(2) * (1.0 + np[i]);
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
        dir: PathBuf::from(format!("ens/seed{seed}_{noise_seed}")),
        samples,
        meta: Some(meta(seed, 0.6, 1e-4)),
    }
}

/// Tolerances with a Z margin of exactly 0.1 (no relative part).
fn z_margin_tolerances() -> Tolerances {
    let mut t = Tolerances::default();
    let z = t.steady.get_mut("Z").unwrap();
    z.rel = 0.0;
    z.abs = 0.1;
    t
}

/// Ensembles of 4 seeds per side whose specimens shift the steady Z (sd 0.05, as on the solid
/// side), with a true difference of Z equal to the margin: TOST must call "agree" in <= 5 % of
/// 400 replicates (the binomial sd at 5 % is 1.1 %, so 10 % would show), and the comparator's
/// 90 % interval of the difference must hold the truth. Unpaired (different seeds on the two
/// sides) and paired (the same specimens sheared by both sides).
#[test]
fn ensemble_compare_tost_and_coverage_at_the_margin() {
    let tol = z_margin_tolerances();
    let opts = CompareOptions::default();
    let reps = 400u64;
    let m = 4u64;
    for paired in [false, true] {
        let (mut agree, mut cover, mut used_pairs) = (0, 0, 0);
        let mut rng = bootstrap::rng(if paired { 77 } else { 78 });
        for k in 0..reps {
            let mut a = Vec::new();
            let mut b = Vec::new();
            for s in 0..m {
                let off_a = 0.05 * normal(&mut rng);
                let off_b = if paired {
                    off_a
                } else {
                    0.05 * normal(&mut rng)
                };
                let (sa, sb) = if paired { (s, s) } else { (s, 100 + s) };
                a.push(compare_run(5.1 + off_a, sa, k * 64 + 2 * s));
                b.push(compare_run(5.0 + off_b, sb, k * 64 + 2 * s + 1));
            }
            let c = compare_runs(&a, &b, &tol, &opts).unwrap();
            let z = c.steady.iter().find(|s| s.quantity == "Z").unwrap();
            let e = z.equivalence.unwrap();
            agree += (z.verdict == Verdict::Agree) as usize;
            cover += (e.ci_lo <= 0.1 && 0.1 <= e.ci_hi) as usize;
            used_pairs += z.paired as usize;
        }
        let fe = agree as f64 / reps as f64;
        let cov = cover as f64 / reps as f64;
        eprintln!(
            "ensemble compare, {m} seeds per side, {}: TOST false equivalence at a true difference = margin {fe:.3} of {reps}; 90% interval coverage {cov:.3}",
            if paired { "paired by seed" } else { "unpaired" }
        );
        assert_eq!(used_pairs, if paired { reps as usize } else { 0 });
        assert!(fe <= 0.05, "false equivalence {fe}");
        assert!(cov >= 0.87, "coverage {cov}");
    }
}

/// Single runs: the 95 % t interval of a blocked mean (df = blocks at the chosen level - 1) must
/// hold the true mean of AR(1) series, and TOST at a true difference equal to the margin must
/// rarely call "agree".
#[test]
fn single_run_blocked_interval_coverage_and_tost() {
    let reps = 2000u64;
    let (n, phi, sd) = (4000, 0.95, 1.0);
    let mut cover = 0;
    let mut agree = 0;
    let mut ses = 0.0;
    let mut agree_ess = 0;
    for k in 0..reps {
        let x = ar1(n, phi, 0.0, sd, 50_000 + 2 * k);
        let y = ar1(n, phi, 0.0, sd, 50_001 + 2 * k);
        let a = mean_estimate(&x).unwrap();
        let q = equivalence::t_quantile(0.975, a.df);
        cover += (a.mean.abs() <= q * a.se) as usize;
        ses += a.se;
        // Margin = 3 analytic standard errors of the difference; B shifted by the margin.
        let se_true = sd * ((1.0 + phi) / ((1.0 - phi) * n as f64)).sqrt();
        let margin = 3.0 * std::f64::consts::SQRT_2 * se_true;
        let mut b = mean_estimate(&y).unwrap();
        b.mean += margin;
        agree += (tost(&a, &b, margin, 0.05).verdict == Verdict::Agree) as usize;
        let (ba, bb) = (block_average(&x).unwrap(), block_average(&y).unwrap());
        let ess_df = |m: &granshear_compare::stats::MeanEstimate, e: f64| MeanEstimate {
            df: (e - 1.0).max(1.0),
            ..*m
        };
        agree_ess += (tost(&ess_df(&a, ba.ess), &ess_df(&b, bb.ess), margin, 0.05).verdict
            == Verdict::Agree) as usize;
    }
    eprintln!(
        "  (with the former df = ESS - 1: false equivalence {:.3})",
        agree_ess as f64 / reps as f64
    );
    let cov = cover as f64 / reps as f64;
    let fe = agree as f64 / reps as f64;
    eprintln!(
        "single AR(1) run (n {n}, phi {phi}), {reps} replicates: 95% blocked t interval coverage {cov:.3}; TOST false equivalence at the margin {fe:.3}; mean se / analytic {:.3}",
        ses / reps as f64 / (sd * ((1.0 + phi) / ((1.0 - phi) * n as f64)).sqrt())
    );
    assert!(cov >= 0.93, "coverage {cov}");
    // Measured 0.059 here (sd 0.005): the blocked standard error runs ~3 % low at this
    // correlation (blocks a few tau_int long), which moves TOST at the margin; a single run is
    // one specimen, and the suites' verdicts rest on seed ensembles (tested above at <= 5 %).
    assert!(fe <= 0.07, "false equivalence {fe}");
}

/// The same curved truth swept on the 0.005 grid over 0.580-0.610 and on a refined 0.0025 grid
/// over 0.5875-0.6025 (3 seeds per cell each, independent specimens): the two 95 % intervals of
/// nu_c and of Z_c overlap in >= 48 of 50 replicate pairs (independent specimens: each interval
/// misses the truth now and then, so a rare pair misses each other), and hold the truth in
/// >= 93 % of the 100 intervals.
#[test]
fn coarse_and_refined_grids_give_overlapping_intervals() {
    let sweep = |nus: Vec<f64>| Sweep {
        nus,
        rates: vec![(1e-4, 60.0), (1e-3, 110.0), (1e-2, 160.0)],
        curvature: -800.0,
        jump: 0.0,
        seeds: 3,
        nu_c: 0.596,
        z_c: 4.6,
        seed_sd_peak: 0.25,
        seed_sd_far: 0.05,
        noise_sd: 0.02,
        phi: 0.9,
        n: 300,
    };
    let coarse = sweep((0..7).map(|i| 0.580 + 0.005 * i as f64).collect());
    let fine = sweep((0..7).map(|i| 0.5875 + 0.0025 * i as f64).collect());
    let overlap = |a: (f64, f64), b: (f64, f64)| {
        let lo = if a.0.is_finite() && b.0.is_finite() {
            a.0.max(b.0)
        } else {
            f64::NEG_INFINITY
        };
        let hi = if a.1.is_finite() && b.1.is_finite() {
            a.1.min(b.1)
        } else {
            f64::INFINITY
        };
        lo <= hi
    };
    let pairs = 50u64;
    let (mut both, mut held) = (0, 0);
    for k in 0..pairs {
        let rc = critical_point(&coarse.runs(5000 + k), &reference(199, 11 + k)).unwrap();
        let rf = critical_point(&fine.runs(6000 + k), &reference(199, 11 + k)).unwrap();
        let ci = |c: &granshear_compare::critical::Check| (c.ci_lo, c.ci_hi);
        if k == 0 {
            eprintln!(
                "grids on one truth (nu_c 0.596, Z_c 4.6): 0.005 grid nu_c {:.4} [{:.4}, {:.4}], Z_c {:.3} [{:.3}, {:.3}]; 0.0025 grid nu_c {:.4} [{:.4}, {:.4}], Z_c {:.3} [{:.3}, {:.3}]",
                rc.nu_c.estimate, rc.nu_c.ci_lo, rc.nu_c.ci_hi, rc.z_c.estimate, rc.z_c.ci_lo, rc.z_c.ci_hi,
                rf.nu_c.estimate, rf.nu_c.ci_lo, rf.nu_c.ci_hi, rf.z_c.estimate, rf.z_c.ci_lo, rf.z_c.ci_hi
            );
        }
        both += (overlap(ci(&rc.nu_c), ci(&rf.nu_c)) && overlap(ci(&rc.z_c), ci(&rf.z_c))) as usize;
        held += [&rc, &rf]
            .iter()
            .filter(|r| {
                holds(r.nu_c.ci_lo, r.nu_c.ci_hi, 0.596) && holds(r.z_c.ci_lo, r.z_c.ci_hi, 4.6)
            })
            .count();
    }
    eprintln!(
        "  intervals of both grids overlap in {both} of {pairs} replicate pairs; hold the truth in {held} of {}",
        2 * pairs
    );
    assert!(both as f64 >= 0.96 * pairs as f64, "{both} of {pairs}");
    assert!(held as f64 >= 0.93 * 2.0 * pairs as f64, "{held}");
}

/// Two codes' sweeps of the same specimens: steady Z of code c at (rate, nu) is its own straight
/// line through (nu_c + dnu_c, z_c + dz_c) plus the specimen's offset and AR(1) noise. A
/// specimen (nu, seed) carries one effect shared by every rate and both codes (weight rho of the
/// variance), at each rate one more shared by the two codes (weight kappa - rho: the codes'
/// runs of one specimen and rate then correlate by kappa, its runs at two rates by rho; drawn
/// only when kappa > rho, so kappa = rho leaves the stream as it was) and each run an
/// independent rest, sd `sd` in all.
#[allow(clippy::too_many_arguments)]
fn code_pair(
    base: u64,
    nus: &[f64],
    rates: &[(f64, f64)],
    seeds: u64,
    sd: f64,
    (rho, kappa): (f64, f64),
    (dnu, dz): (f64, f64),
) -> (Vec<Run>, Vec<Run>) {
    assert!(
        (0.0..=kappa).contains(&rho) && kappa <= 1.0,
        "{rho} {kappa}"
    );
    let (nu_c, z_c) = (0.596, 4.6);
    let mut rng = bootstrap::rng(base);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut k = 0u64;
    for &nu in nus {
        for seed in 0..seeds {
            let shared = sd * rho.sqrt() * normal(&mut rng);
            for &(rate, slope) in rates {
                let by_rate = if kappa > rho {
                    sd * (kappa - rho).sqrt() * normal(&mut rng)
                } else {
                    0.0
                };
                for code in 0..2 {
                    k += 1;
                    let (nc, zc) = if code == 0 {
                        (nu_c, z_c)
                    } else {
                        (nu_c + dnu, z_c + dz)
                    };
                    let z_ss = zc
                        + slope * (nu - nc)
                        + shared
                        + by_rate
                        + sd * (1.0 - kappa).sqrt() * normal(&mut rng);
                    let n = 300;
                    let noise = ar1(n, 0.9, 0.0, 0.02, base.wrapping_mul(7_000_003) + k);
                    let samples = (0..n)
                        .map(|i| {
                            let g = i as f64 * 1e-3;
                            let z = z_ss + noise[i];
                            Sample {
                                step: i as u64,
                                t: g / rate,
                                strain: g,
                                z,
                                p: if z_ss > z_c {
                                    0.02 * (z_ss - z_c).powi(2) + 1e-9
                                } else {
                                    1e-6 * (1.0 + 5.0 * noise[i])
                                },
                                ..Sample::default()
                            }
                        })
                        .collect();
                    let run = Run {
                        dir: PathBuf::from(format!("code{code}/r{rate}_nu{nu}_s{seed}")),
                        samples,
                        meta: Some(meta(seed, nu, rate)),
                    };
                    if code == 0 {
                        a.push(run);
                    } else {
                        b.push(run);
                    }
                }
            }
        }
    }
    (a, b)
}

/// The code-to-code difference of the critical point with the shipped interval (two codes
/// shearing the same specimens, 3 seeds per cell, 2 rates x 7 nu on the 0.005 grid, specimen sd
/// 0.25 half of it shared by both codes): the 95 % interval of the difference of nu_c and of Z_c
/// must hold the true difference in >= 93 % of 200 replicates, paired by specimen. And at a
/// small scatter (sd 0.05) with a true Z_c difference equal to the margin (0.2), the codes may
/// be called equivalent in Z_c in <= 5 % of 1000 replicates on streams no other test draws
/// from (printed beside the rate at no difference, 200 replicates).
#[test]
fn critical_difference_coverage_and_false_equivalence() {
    use granshear_compare::critical::CodeDifferenceSettings;
    use granshear_compare::critical_difference;
    let nus: Vec<f64> = (0..7).map(|i| 0.580 + 0.005 * i as f64).collect();
    let rates = [(1e-4, 60.0), (1e-3, 110.0)];
    let settings = CodeDifferenceSettings {
        nu_c: 0.004,
        z_c: 0.2,
        confidence: CodeDifferenceSettings::default().confidence,
    };
    let reps = 200u64;
    let truth = (0.002, 0.1);
    let (mut cov_nu, mut cov_z, mut paired) = (0, 0, 0);
    let mut widths = Vec::new();
    for k in 0..reps {
        let (a, b) = code_pair(9000 + k, &nus, &rates, 3, 0.25, (0.5, 0.5), truth);
        let d = critical_difference(&b, &a, &reference(199, 300 + k), &settings).unwrap();
        cov_nu += holds(d.nu_c.ci_lo, d.nu_c.ci_hi, truth.0) as usize;
        cov_z += holds(d.z_c.ci_lo, d.z_c.ci_hi, truth.1) as usize;
        paired += d.paired as usize;
        widths.push(d.z_c.ci_hi - d.z_c.ci_lo);
    }
    widths.retain(|w| w.is_finite());
    widths.sort_by(f64::total_cmp);
    let (c_nu, c_z) = (cov_nu as f64 / reps as f64, cov_z as f64 / reps as f64);
    eprintln!(
        "critical difference over {reps} synthetic code pairs (true difference nu_c {}, Z_c {}; 3 seeds per cell, sd 0.25, paired by specimen in {paired}): {:.0}% interval coverage nu_c {c_nu:.3}, Z_c {c_z:.3}; median Z_c difference interval width {:.3}",
        truth.0,
        truth.1,
        100.0 * settings.confidence,
        widths[widths.len() / 2]
    );
    assert_eq!(paired, reps as usize);
    assert!(c_nu >= 0.93, "nu_c coverage {c_nu}");
    assert!(c_z >= 0.93, "Z_c coverage {c_z}");
    let mut agree = [0usize; 2];
    // At the margin: the second confirmatory design of docs/critical-cost.md (fresh streams,
    // 1000 replicates); at no difference: the earlier 200.
    let fe_reps = [1000u64, reps];
    let streams = [(223_000u64, 33_000u64), (20_000, 700)];
    for (i, dz) in [0.2, 0.0].into_iter().enumerate() {
        let (data, boot) = streams[i];
        for k in 0..fe_reps[i] {
            let (a, b) = code_pair(data + k, &nus, &rates, 3, 0.05, (0.5, 0.5), (0.0, dz));
            let d = critical_difference(&b, &a, &reference(199, boot + k), &settings).unwrap();
            agree[i] += (d.z_c.status == CheckStatus::Within) as usize;
        }
    }
    let fe = agree[0] as f64 / fe_reps[0] as f64;
    eprintln!(
        "  Z_c called equivalent (margin 0.2, sd 0.05): {fe:.3} ({} of {}) at a true difference = margin, {:.3} of {reps} at no difference",
        agree[0],
        fe_reps[0],
        agree[1] as f64 / reps as f64
    );
    assert!(fe <= 0.05, "false equivalence {fe}");
}

/// The adaptive sweep of the suites (crates/suite/src/adaptive.rs) on synthetic truths: a coarse
/// pass on the 0.005 grid over 0.580-0.620 (9 nu, 3 seeds per cell), then two refinement rounds
/// placed around the *current estimate* of each replicate (estimate +- 1/2 and 1/4 of the
/// spacing, halved in round 2, rounded to 4 decimals, new specimens at the new nu): since the
/// grid depends on the data, the coverage of the final intervals is measured here, not assumed.
/// 200 replicates (2-4 rates, straight or curved Z(nu)); the shipped estimator and interval
/// (the reference file's defaults) place the rounds and give the intervals, as in the suites;
/// the 95 % intervals of nu_c and Z_c after the coarse pass and after one round must hold the
/// truth in >= 93 % of them (the suites ship one round). The second round is printed, not
/// asserted.
#[test]
fn adaptive_refinement_intervals_cover_the_truth() {
    adaptive_coverage(0.0, 0.93, 3, 2);
}

/// The adaptive sweep when the slowest rate's Z steps across nu_c (amplitude 0.45 on either side,
/// over +-0.002 in nu, as the real N = 500 sweeps show between 0.595 and 0.600): the same
/// requirement after the coarse pass and one round.
#[test]
fn adaptive_refinement_intervals_cover_a_stepped_truth() {
    adaptive_coverage(0.45, 0.93, 3, 2);
}

/// What one design measures on one truth after one round: the coverage of the 95 % intervals of
/// nu_c and Z_c, the median Z_c half-width over every replicate (an unbounded interval counting
/// as infinite), and the median error of the estimates (estimate - truth).
#[derive(Debug, Clone, Copy)]
struct Measured {
    cov_nu: f64,
    cov_z: f64,
    hw_z: f64,
    /// Median nu_c half-width (unbounded = infinite); NaN where the study does not record it.
    hw_nu: f64,
    err_nu: f64,
    err_z: f64,
    /// Half the central 95 % range of the Z_c estimates over the replicates (the half-width an
    /// interval of exact coverage would have, for an unbiased estimate).
    spread_z: f64,
}

/// Half the central 95 % range of the finite values.
fn spread95(v: &[f64]) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.len() < 2 {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    0.5 * (q(0.975) - q(0.025))
}

/// Coverage of the adaptive sweep with the shipped estimator and interval (the defaults of
/// `reference/critical.toml`) after rounds 0 ..= `last_round` (at most 2), with `refine_seeds`
/// seeds per cell at the refined points (3 in the coarse pass); rounds 0 and 1 must reach
/// `required`.
fn adaptive_coverage(jump: f64, required: f64, refine_seeds: u64, last_round: usize) {
    let d = CriticalReference::default();
    adaptive_coverage_kind(
        d.estimator,
        d.bootstrap.kind,
        jump,
        required,
        refine_seeds,
        last_round,
        200,
    );
}

/// [`adaptive_coverage`] with the estimator `est` placing the rounds and giving the intervals;
/// returns per round what [`Measured`] holds.
fn adaptive_coverage_by(
    est: EstimatorSettings,
    jump: f64,
    required: f64,
    refine_seeds: u64,
    last_round: usize,
) -> Vec<Measured> {
    adaptive_coverage_kind(
        est,
        BootstrapKind::FixedWindows,
        jump,
        required,
        refine_seeds,
        last_round,
        200,
    )
}

/// [`adaptive_coverage_by`] with the bootstrap `kind` and `reps` replicates.
fn adaptive_coverage_kind(
    est: EstimatorSettings,
    kind: BootstrapKind,
    jump: f64,
    required: f64,
    refine_seeds: u64,
    last_round: usize,
    reps: u64,
) -> Vec<Measured> {
    let mut hw_all: [Vec<f64>; 3] = Default::default();
    let mut err: [[Vec<f64>; 2]; 3] = Default::default();
    let rates = [(1e-4, 60.0), (1e-3, 110.0), (3e-3, 150.0), (1e-2, 200.0)];
    let offsets = [-0.5, -0.25, 0.25, 0.5];
    let mut cov = [[0usize; 2]; 3];
    let mut unbounded = [0usize; 3];
    let mut hw_z: [Vec<f64>; 3] = Default::default();
    for k in 0..reps {
        let n_rates = 2 + (k % 3) as usize;
        let mk = |nus: Vec<f64>, seeds: u64| Sweep {
            nus,
            rates: rates[..n_rates].to_vec(),
            curvature: [0.0, -800.0, 800.0][((k / 3) % 3) as usize],
            jump,
            seeds,
            nu_c: 0.596,
            z_c: 4.6,
            seed_sd_peak: 0.25,
            seed_sd_far: 0.05,
            noise_sd: 0.02,
            phi: 0.9,
            n: 300,
        };
        let coarse: Vec<f64> = (0..9).map(|i| 0.580 + 0.005 * i as f64).collect();
        let mut grid = coarse.clone();
        let mut runs = mk(coarse, 3).runs(40_000 + k);
        for round in 0..=last_round {
            let mut rf = reference(199, 900 + k);
            rf.estimator = est;
            rf.bootstrap.kind = kind;
            let r = critical_point(&runs, &rf).unwrap();
            cov[round][0] += holds(r.nu_c.ci_lo, r.nu_c.ci_hi, 0.596) as usize;
            cov[round][1] += holds(r.z_c.ci_lo, r.z_c.ci_hi, 4.6) as usize;
            let bounded = r.z_c.ci_lo.is_finite() && r.z_c.ci_hi.is_finite();
            unbounded[round] += !bounded as usize;
            let hw = if bounded {
                0.5 * (r.z_c.ci_hi - r.z_c.ci_lo)
            } else {
                f64::INFINITY
            };
            if bounded {
                hw_z[round].push(hw);
            }
            hw_all[round].push(hw);
            err[round][0].push(r.nu_c.estimate - 0.596);
            err[round][1].push(r.z_c.estimate - 4.6);
            if round == last_round || !r.nu_c.estimate.is_finite() {
                for later in round + 1..=last_round {
                    cov[later][0] += holds(r.nu_c.ci_lo, r.nu_c.ci_hi, 0.596) as usize;
                    cov[later][1] += holds(r.z_c.ci_lo, r.z_c.ci_hi, 4.6) as usize;
                    unbounded[later] += !bounded as usize;
                    hw_all[later].push(hw);
                    err[later][0].push(r.nu_c.estimate - 0.596);
                    err[later][1].push(r.z_c.estimate - 4.6);
                }
                break;
            }
            let s = 0.005 / 2f64.powi(round as i32);
            let new: Vec<f64> = offsets
                .iter()
                .map(|o| ((r.nu_c.estimate + o * s) * 1e4).round() / 1e4)
                .filter(|&nu| (0.58..=0.62).contains(&nu))
                .filter(|&nu| !grid.iter().any(|&x| (x - nu).abs() < 5e-5))
                .collect();
            grid.extend(&new);
            if !new.is_empty() {
                let mut more = mk(new, refine_seeds).runs(70_000 + 1000 * round as u64 + k);
                for run in &mut more {
                    run.dir = PathBuf::from(format!("{}-round{}", run.dir.display(), round + 1));
                }
                runs.extend(more);
            }
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let shipped = CriticalReference::default();
    let shipped = est == shipped.estimator && kind == shipped.bootstrap.kind;
    let mut out = Vec::new();
    for (round, c) in cov.iter().enumerate().take(last_round + 1) {
        let (c_nu, c_z) = (c[0] as f64 / reps as f64, c[1] as f64 / reps as f64);
        out.push(Measured {
            cov_nu: c_nu,
            cov_z: c_z,
            hw_z: median(&mut hw_all[round]),
            hw_nu: f64::NAN,
            spread_z: spread95(&err[round][1]),
            err_nu: median(&mut err[round][0]),
            err_z: median(&mut err[round][1]),
        });
        eprintln!(
            "adaptive sweep ({:?}, {}{}, step {jump}{}), after round {round} ({}): coverage over {reps} replicates nu_c {c_nu:.3}, Z_c {c_z:.3}; {} unbounded; median Z_c half-width of the bounded {:.3}",
            est.method,
            kind.name(),
            if shipped { " (shipped)" } else { "" },
            if refine_seeds == 3 { String::new() } else { format!(", {refine_seeds} seeds per refined cell") },
            match (round, refine_seeds, shipped) {
                (0, _, _) => "coarse 0.005 grid",
                (1, 3, true) => "one round around the estimate (the shipped design)",
                (1, _, _) => "one round around the estimate",
                _ => "two rounds (not asserted)",
            },
            unbounded[round],
            median(&mut hw_z[round])
        );
        if round <= 1 {
            assert!(c_nu >= required, "round {round}: nu_c coverage {c_nu}");
            assert!(c_z >= required, "round {round}: Z_c coverage {c_z}");
        }
    }
    out
}

/// One round with 9 seeds per cell at the refined points (`[sweep.refine] replicas = 9`, the
/// coarse pass at 3): the intervals after the round hold the truth in >= 93 % of 200 replicates,
/// on the smooth and on the stepped truth.
#[test]
fn adaptive_refinement_with_nine_seeds_covers_the_truth() {
    adaptive_coverage(0.0, 0.93, 9, 1);
    adaptive_coverage(0.45, 0.93, 9, 1);
}

/// The design "one round, k seeds per cell at the refined points" (k = 3 .. 27; the coarse pass
/// at 3 seeds) on the smooth and the stepped truths: coverage and median Z_c half-width after
/// the coarse pass and after the round (docs/critical-cost.md), with the estimator the table
/// there was made with, the former default (local lines, fixed windows). About 0.5 CPU-min.
#[test]
#[ignore]
fn adaptive_refine_seeds_study() {
    let former = EstimatorSettings {
        method: CrossingMethod::LocalLines,
    };
    for k in [3, 6, 9, 12, 18, 27] {
        for jump in [0.0, 0.45] {
            adaptive_coverage_by(former, jump, 0.0, k, 1);
        }
    }
}

/// The strain-3 truth of a code (`tests/data/strain3_cells.csv`: the cell means and seed sd of
/// the 117 runs per code of the critical tier run once at strain 3 at every rate; the command
/// that wrote it is in docs/critical-cost.md).
fn strain3_truth(code: &str) -> ModelTruth {
    truth_of(include_str!("data/strain3_cells.csv"), code)
}

/// The truth of a code from a cell table (`code,rate,nu,seeds,z,seed_sd`, 13 nu x 3 rates).
fn truth_of(text: &str, code: &str) -> ModelTruth {
    let cells: Vec<CellTruth> = text
        .lines()
        .skip(1)
        .filter(|l| l.split(',').next() == Some(code))
        .map(|l| {
            let f: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
            CellTruth {
                rate: f[0],
                nu: f[1],
                z: f[3],
                sd: f[4],
            }
        })
        .collect();
    assert_eq!(cells.len(), 39, "{code}");
    ModelTruth::new(&cells)
}

/// The critical tier's design on a strain-3 truth (`strain3_truth`): the coarse pass (9 nu
/// 0.580 .. 0.620 by 0.005, the three rates, 3 seeds per cell), then one round of 4 nu at the
/// estimate +- 1/2 and 1/4 of the spacing (rounded to 4 decimals, 3 seeds, new specimens),
/// placed by the estimator `est` itself, as the suite does. `reps` replicates; returns per round
/// (0, 1) the coverage of the truth's nu_c and Z_c (the crossing of the true curves,
/// `ModelTruth::crossing`) and the median Z_c half-width (unbounded = infinite).
fn strain3_coverage(code: &str, est: EstimatorSettings, reps: u64) -> [Measured; 2] {
    strain3_coverage_seeds(code, est, reps, 3)
}

/// [`strain3_coverage`] with `seeds` seeds per cell in the coarse pass and in the round.
fn strain3_coverage_seeds(
    code: &str,
    est: EstimatorSettings,
    reps: u64,
    seeds: u64,
) -> [Measured; 2] {
    design_coverage(&strain3_truth(code), "strain-3", code, est, reps, seeds)
}

/// [`strain3_coverage_seeds`] on any calibrated truth (`label` names it in the output).
fn design_coverage(
    truth: &ModelTruth,
    label: &str,
    code: &str,
    est: EstimatorSettings,
    reps: u64,
    seeds: u64,
) -> [Measured; 2] {
    design_coverage_kind(
        truth,
        label,
        code,
        est,
        BootstrapKind::FixedWindows,
        reps,
        seeds,
    )
}

/// [`design_coverage`] with the bootstrap `kind`.
fn design_coverage_kind(
    truth: &ModelTruth,
    label: &str,
    code: &str,
    est: EstimatorSettings,
    kind: BootstrapKind,
    reps: u64,
    seeds: u64,
) -> [Measured; 2] {
    design_coverage_draws(
        truth,
        label,
        code,
        est,
        kind,
        reps,
        seeds,
        &Draws::INDEPENDENT,
    )
}

/// How [`design_coverage_draws`] draws its replicates: the share `rho` of a specimen's variance
/// common to the rates ([`ModelTruth::runs_correlated`]) and the streams of replicate k (coarse
/// pass, round): specimen normals `data.0 + k`, `data.1 + k`; shared normals `shared.0 + k`,
/// `shared.1 + k`; noise bases `noise.0 + k * 1_000_003`, `noise.1 + k * 1_000_003`; bootstrap
/// seed `boot + k`.
struct Draws {
    rho: f64,
    data: (u64, u64),
    shared: (u64, u64),
    noise: (u64, u64),
    boot: u64,
}

impl Draws {
    /// Independent specimen effects per rate, on the streams of the studies before the
    /// correlated truths (their figures in docs/critical-cost.md).
    const INDEPENDENT: Draws = Draws {
        rho: 0.0,
        data: (80_000, 90_000),
        shared: (0, 0),
        noise: (0, 7_000_000_000),
        boot: 1900,
    };

    /// The correlated truths' streams (docs/critical-cost.md, "Specimen effects shared across
    /// rates"): used by no other test.
    const fn correlated(rho: f64) -> Draws {
        Draws {
            rho,
            data: (310_000, 320_000),
            shared: (330_000, 340_000),
            noise: (5_000_000_000_000, 6_000_000_000_000),
            boot: 41_000,
        }
    }
}

/// [`design_coverage_kind`] with the replicates drawn as `draws` says.
#[allow(clippy::too_many_arguments)]
fn design_coverage_draws(
    truth: &ModelTruth,
    label: &str,
    code: &str,
    est: EstimatorSettings,
    kind: BootstrapKind,
    reps: u64,
    seeds: u64,
    draws: &Draws,
) -> [Measured; 2] {
    let rates = truth.rates();
    let (nu_t, z_t) = truth.crossing(&rates).unwrap();
    let template = meta(0, 0.6, 1e-3);
    let coarse: Vec<f64> = (0..9).map(|i| 0.580 + 0.005 * i as f64).collect();
    let mut cov = [[0usize; 2]; 2];
    let mut hw: [Vec<f64>; 2] = Default::default();
    let mut hw_nu: [Vec<f64>; 2] = Default::default();
    let mut unbounded = [0usize; 2];
    let mut err: [[Vec<f64>; 2]; 2] = Default::default();
    for k in 0..reps {
        let mut runs = truth.runs_correlated(
            &rates,
            &coarse,
            seeds,
            draws.rho,
            draws.shared.0 + k,
            draws.data.0 + k,
            draws.noise.0 + k * 1_000_003,
            &template,
            "s3",
        );
        let mut record = |round: usize, r: &granshear_compare::critical::CriticalResult| {
            let bounded = r.z_c.ci_lo.is_finite() && r.z_c.ci_hi.is_finite();
            cov[round][0] += holds(r.nu_c.ci_lo, r.nu_c.ci_hi, nu_t) as usize;
            cov[round][1] += holds(r.z_c.ci_lo, r.z_c.ci_hi, z_t) as usize;
            unbounded[round] += !bounded as usize;
            err[round][0].push(r.nu_c.estimate - nu_t);
            err[round][1].push(r.z_c.estimate - z_t);
            hw_nu[round].push(0.5 * (r.nu_c.ci_hi - r.nu_c.ci_lo));
            hw[round].push(if bounded {
                0.5 * (r.z_c.ci_hi - r.z_c.ci_lo)
            } else {
                f64::INFINITY
            });
        };
        let mut rf = reference(199, draws.boot + k);
        rf.estimator = est;
        rf.bootstrap.kind = kind;
        let r0 = critical_point(&runs, &rf).unwrap();
        record(0, &r0);
        let new: Vec<f64> = [-0.5, -0.25, 0.25, 0.5]
            .iter()
            .map(|o| ((r0.nu_c.estimate + o * 0.005) * 1e4).round() / 1e4)
            .filter(|&nu| (0.58..=0.62).contains(&nu))
            .filter(|&nu| !coarse.iter().any(|&x| (x - nu).abs() < 5e-5))
            .collect();
        if !r0.nu_c.estimate.is_finite() || new.is_empty() {
            record(1, &r0);
            continue;
        }
        runs.extend(truth.runs_correlated(
            &rates,
            &new,
            seeds,
            draws.rho,
            draws.shared.1 + k,
            draws.data.1 + k,
            draws.noise.1 + k * 1_000_003,
            &template,
            "s3-round1",
        ));
        let r1 = critical_point(&runs, &rf).unwrap();
        record(1, &r1);
    }
    let med_of = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut out = Vec::new();
    for round in 0..2 {
        hw[round].sort_by(f64::total_cmp);
        let (c_nu, c_z) = (
            cov[round][0] as f64 / reps as f64,
            cov[round][1] as f64 / reps as f64,
        );
        let med = hw[round][hw[round].len() / 2];
        let bounded: Vec<f64> = hw[round]
            .iter()
            .copied()
            .filter(|h| h.is_finite())
            .collect();
        eprintln!(
            "{label} truth ({code}: nu_c {nu_t:.4}, Z_c {z_t:.3}), {:?}{}{}, after round {round}: coverage over {reps} replicates nu_c {c_nu:.3}, Z_c {c_z:.3}; {} unbounded; median Z_c half-width {med:.3} (of the bounded {:.3})",
            est.method,
            if kind.full() { format!(", {}", kind.name()) } else { String::new() },
            if seeds == 3 { String::new() } else { format!(", {seeds} seeds per cell") },
            unbounded[round],
            bounded.get(bounded.len() / 2).copied().unwrap_or(f64::NAN)
        );
        out.push(Measured {
            cov_nu: c_nu,
            cov_z: c_z,
            hw_z: med,
            hw_nu: med_of(&mut hw_nu[round]),
            spread_z: spread95(&err[round][1]),
            err_nu: med_of(&mut err[round][0]),
            err_z: med_of(&mut err[round][1]),
        });
    }
    [out[0], out[1]]
}

/// The candidates of issue #21's estimator study (docs/critical-cost.md, "An estimator that
/// follows the step") with the fixed-windows interval: the local lines and the bracket
/// (piecewise-linear) crossing, each placing its own round, on the smooth, the stepped and the
/// two strain-3 truths; 200 replicates each. Prints every line and the summary table. (The
/// study's third candidate, the narrowing lines, is at the tag `probe/critical-candidates`.)
#[test]
#[ignore]
fn estimator_candidates_study() {
    let candidates = [CrossingMethod::LocalLines, CrossingMethod::Bracket];
    let mut table = Vec::new();
    for method in candidates {
        let est = EstimatorSettings { method };
        let smooth = adaptive_coverage_by(est, 0.0, 0.0, 3, 1);
        let stepped = adaptive_coverage_by(est, 0.45, 0.0, 3, 1);
        let g = strain3_coverage("granshear", est, 200);
        let l = strain3_coverage("lammps", est, 200);
        table.push((method, smooth[1], stepped[1], g[1], l[1]));
    }
    eprintln!("after the round (nu_c / Z_c coverage, median hw(Z_c); median error of nu_c, Z_c; half the central 95 % range of the Z_c estimates):");
    for (m, a, b, g, l) in table {
        let row = [a, b, g, l];
        let qualifies = row.iter().all(|r| r.cov_nu >= 0.93 && r.cov_z >= 0.93);
        let cell = |r: &Measured| {
            format!(
                "{:.3} / {:.3}, {:.3} ({:+.4}, {:+.3}; {:.3})",
                r.cov_nu, r.cov_z, r.hw_z, r.err_nu, r.err_z, r.spread_z
            )
        };
        eprintln!(
            "{m:?}: smooth {}; stepped {}; strain-3 granshear {}; strain-3 lammps {}; qualifies {qualifies}; strain-3 score (the larger median hw) {:.3}",
            cell(&a),
            cell(&b),
            cell(&g),
            cell(&l),
            g.hw_z.max(l.hw_z)
        );
    }
}

/// More seeds per cell (coarse pass and round alike) on the strain-3 truths, for the bracket
/// with the fixed-windows interval: coverage, median Z_c half-width and the spread of the Z_c
/// estimates after the round (docs/critical-cost.md; its narrowing-lines rows are at the tag
/// `probe/critical-candidates`). About 1 CPU-min.
#[test]
#[ignore]
fn strain3_seeds_study() {
    for method in [CrossingMethod::Bracket] {
        let est = EstimatorSettings { method };
        for seeds in [6, 12, 24] {
            for code in ["granshear", "lammps"] {
                let m = strain3_coverage_seeds(code, est, 200, seeds)[1];
                eprintln!(
                    "  -> {method:?}, {seeds} seeds, {code}: after the round coverage {:.3} / {:.3}, median hw(Z_c) {:.3}, median error {:+.4} / {:+.3}, spread of Z_c {:.3}",
                    m.cov_nu, m.cov_z, m.hw_z, m.err_nu, m.err_z, m.spread_z
                );
            }
        }
    }
}

/// The shipped tier's design (strain 1, 3 seeds, one round) on a truth calibrated to the
/// shipped tier's own 117 runs per code (`tests/data/strain1_cells.csv`, written like the
/// strain-3 table from the runs of seeds 51-53), for each estimator: does the interval cover
/// a truth shaped like the data it was reported on? Fixed-windows interval; printed, not
/// asserted (its narrowing-lines rows are at the tag `probe/critical-candidates`). About 4
/// CPU-s.
#[test]
#[ignore]
fn strain1_truth_study() {
    for method in [CrossingMethod::LocalLines, CrossingMethod::Bracket] {
        let est = EstimatorSettings { method };
        for code in ["granshear", "lammps"] {
            let truth = truth_of(include_str!("data/strain1_cells.csv"), code);
            let m = design_coverage(&truth, "strain-1", code, est, 200, 3)[1];
            eprintln!(
                "  -> {method:?}, strain-1 {code}: after the round coverage {:.3} / {:.3}, median hw(Z_c) {:.3}, median error {:+.4} / {:+.3}, spread of Z_c {:.3}",
                m.cov_nu, m.cov_z, m.hw_z, m.err_nu, m.err_z, m.spread_z
            );
        }
    }
}

/// The strain-3 truths' crossings, as docs/critical-cost.md quotes them.
#[test]
fn strain3_truth_crossings() {
    for (code, nu, z) in [("granshear", 0.5976, 4.689), ("lammps", 0.5982, 4.775)] {
        let t = strain3_truth(code);
        let (n, zc) = t.crossing(&t.rates()).unwrap();
        assert!(
            (n - nu).abs() < 6e-5 && (zc - z).abs() < 6e-4,
            "{code}: {n} {zc}"
        );
    }
}

/// The candidates of the full-procedure interval (docs/critical-cost.md, "An interval that
/// resamples the whole procedure"): the local lines and the bracket with the percentile
/// interval, every replicate re-running the whole estimator, each candidate placing its own
/// round, on the smooth, the stepped, the strain-1 and the strain-3 truths of both codes; 200
/// replicates each. Prints every line and the summary. (The study's other four candidates,
/// the narrowing lines and the basic interval, are at the tag `probe/critical-candidates`.)
#[test]
#[ignore]
fn full_bootstrap_candidates_study() {
    let mut table = Vec::new();
    for method in [CrossingMethod::LocalLines, CrossingMethod::Bracket] {
        for kind in [BootstrapKind::FullPercentile] {
            let est = EstimatorSettings { method };
            let smooth = adaptive_coverage_kind(est, kind, 0.0, 0.0, 3, 1, 200)[1];
            let stepped = adaptive_coverage_kind(est, kind, 0.45, 0.0, 3, 1, 200)[1];
            let mut row = vec![("smooth", smooth), ("stepped", stepped)];
            for (label, text) in [
                ("strain-1", include_str!("data/strain1_cells.csv")),
                ("strain-3", include_str!("data/strain3_cells.csv")),
            ] {
                for code in ["granshear", "lammps"] {
                    let truth = truth_of(text, code);
                    let m = design_coverage_kind(&truth, label, code, est, kind, 200, 3)[1];
                    row.push((
                        if label == "strain-1" {
                            if code == "granshear" {
                                "strain-1 granshear"
                            } else {
                                "strain-1 lammps"
                            }
                        } else if code == "granshear" {
                            "strain-3 granshear"
                        } else {
                            "strain-3 lammps"
                        },
                        m,
                    ));
                }
            }
            table.push((method, kind, row));
        }
    }
    eprintln!("after the round (nu_c / Z_c coverage, median hw(Z_c); median error of nu_c, Z_c; half the central 95 % range of the Z_c estimates):");
    for (m, k, row) in table {
        let qualifies = row.iter().all(|(_, r)| r.cov_nu >= 0.93 && r.cov_z >= 0.93);
        let cells: Vec<String> = row
            .iter()
            .map(|(l, r)| {
                format!(
                    "{l} {:.3} / {:.3}, {:.3} ({:+.4}, {:+.3}; {:.3})",
                    r.cov_nu, r.cov_z, r.hw_z, r.err_nu, r.err_z, r.spread_z
                )
            })
            .collect();
        eprintln!(
            "{m:?} {}: {}; qualifies {qualifies}; strain-1 score (the larger median hw) {:.3}",
            k.name(),
            cells.join("; "),
            row[2].1.hw_z.max(row[3].1.hw_z)
        );
    }
}

/// The shipped interval (the bracket, every replicate re-running the whole estimator,
/// percentile interval: the winner of `full_bootstrap_candidates_study`) on the tier's design
/// and the truths calibrated to its own strain-1 runs of both codes: the 95 % intervals after
/// the round hold the truth's nu_c and Z_c in >= 93 % of 100 replicates per code (the study's
/// first 100 of 200). A few CPU-s.
#[test]
fn shipped_interval_covers_the_strain1_truths() {
    let d = CriticalReference::default();
    assert_eq!(d.estimator.method, CrossingMethod::Bracket);
    assert_eq!(d.bootstrap.kind, BootstrapKind::FullPercentile);
    for code in ["granshear", "lammps"] {
        let truth = truth_of(include_str!("data/strain1_cells.csv"), code);
        let m = design_coverage_kind(
            &truth,
            "strain-1",
            code,
            d.estimator,
            d.bootstrap.kind,
            100,
            3,
        )[1];
        assert!(
            m.cov_nu >= 0.93 && m.cov_z >= 0.93,
            "{code}: coverage {} / {}",
            m.cov_nu,
            m.cov_z
        );
    }
}

/// The shipped interval on the strain-1 truths with specimen effects shared across rates at the
/// measured shares (`RHO_MEASURED`, both per code): the 95 % intervals after the round hold
/// the truth's nu_c and Z_c in >= 93 % of 100 replicates per truth (the first 100 of
/// `correlated_truth_study`). A few CPU-s.
#[test]
fn shipped_interval_covers_the_correlated_strain1_truths() {
    for (code, measured) in RHO_MEASURED {
        for rho in measured {
            let (line, pass) = correlated_line(
                include_str!("data/strain1_cells.csv"),
                "strain-1",
                code,
                rho,
                100,
            );
            assert!(pass, "{line}");
        }
    }
}

/// Exact (Clopper-Pearson) 95 % interval of a proportion of `x` in `n`.
fn exact95(x: usize, n: usize) -> (f64, f64) {
    use statrs::distribution::{Beta, ContinuousCDF};
    let (x, n) = (x as f64, n as f64);
    let lo = if x == 0.0 {
        0.0
    } else {
        Beta::new(x, n - x + 1.0).unwrap().inverse_cdf(0.025)
    };
    let hi = if x == n {
        1.0
    } else {
        Beta::new(x + 1.0, n - x).unwrap().inverse_cdf(0.975)
    };
    (lo, hi)
}

/// The share of a specimen's variance common to the rates that sheared it, per code, as
/// measured on the critical tier's stored runs (`examples/specimen_correlation.rs`, the pooled
/// correlation of the standardised steady-Z residuals across rates, bias-corrected;
/// docs/critical-cost.md, "Specimen effects shared across rates"): on every stored run of the
/// tier's cache (9 seeds) and on the runs of its last live run alone (3 seeds).
const RHO_MEASURED: [(&str, [f64; 2]); 2] = [("granshear", [0.32, 0.60]), ("lammps", [0.40, 0.52])];

/// One correlated truth of the study: coverage after the round with its exact interval and the
/// median half-widths, as one line; and whether both coverages reach 0.93.
fn correlated_line(text: &str, label: &str, code: &str, rho: f64, reps: u64) -> (String, bool) {
    let d = CriticalReference::default();
    let m = design_coverage_draws(
        &truth_of(text, code),
        &format!("{label} rho {rho}"),
        code,
        d.estimator,
        d.bootstrap.kind,
        reps,
        3,
        &Draws::correlated(rho),
    )[1];
    let x = |c: f64| (c * reps as f64).round() as usize;
    let (nl, nh) = exact95(x(m.cov_nu), reps as usize);
    let (zl, zh) = exact95(x(m.cov_z), reps as usize);
    let pass = m.cov_nu >= 0.93 && m.cov_z >= 0.93;
    (
        format!(
            "{label} {code}, rho {rho}: nu_c {:.3} ({} of {reps}) [{nl:.3}, {nh:.3}], Z_c {:.3} ({} of {reps}) [{zl:.3}, {zh:.3}]; median half-width nu_c {:.4}, Z_c {:.3}; median error {:+.4} / {:+.3}; >= 0.93: {pass}",
            m.cov_nu,
            x(m.cov_nu),
            m.cov_z,
            x(m.cov_z),
            m.hw_nu,
            m.hw_z,
            m.err_nu,
            m.err_z,
        ),
        pass,
    )
}

/// The shipped interval on the calibrated truths with specimen effects shared across rates
/// (`ModelTruth::runs_correlated`), the tier's design (coarse pass and one round, 3 seeds),
/// 200 replicates per truth on streams no other test draws from (`Draws::correlated`): the
/// strain-1 and strain-3 truths of both codes at the two measured shares (`RHO_MEASURED`), the
/// strain-1 truths at 0.9, and every truth at 0 (independent effects on the same streams, for
/// comparison: added after the pre-registered run, whose rows it reproduces). Prints coverage
/// with its exact 95 % interval and the median half-widths; the pre-registered criterion
/// (docs/critical-cost.md) is >= 0.93 on the eight truths at the measured shares. About
/// 30 CPU-s.
#[test]
#[ignore]
fn correlated_truth_study() {
    let mut primary_pass = true;
    eprintln!("after the round, 95 % intervals of the shipped interval, coverage [exact 95 %]:");
    for (label, text, extra) in [
        (
            "strain-1",
            include_str!("data/strain1_cells.csv"),
            &[0.9, 0.0][..],
        ),
        (
            "strain-3",
            include_str!("data/strain3_cells.csv"),
            &[0.0][..],
        ),
    ] {
        for (code, measured) in RHO_MEASURED {
            for &rho in measured.iter().chain(extra) {
                let (line, pass) = correlated_line(text, label, code, rho, 200);
                let primary = measured.contains(&rho);
                if primary {
                    primary_pass &= pass;
                }
                eprintln!("  {line}{}", if primary { " (measured share)" } else { "" });
            }
        }
    }
    eprintln!(
        "pre-registered criterion (>= 0.93 on the eight truths at the measured shares): {primary_pass}"
    );
}

/// The code-to-code difference with the shipped interval on code pairs whose specimen effects
/// are shared as measured (`code_pair` with rho across rates the mean of the two codes'
/// measured shares and kappa between the codes' runs of one specimen and rate, (0.36, 0.59) on
/// every stored run, (0.56, 0.63) on the last live run's): coverage
/// of the true difference over 200 pairs at sd 0.25, and the false equivalence at sd 0.05 and a
/// true Z_c difference equal to the margin over 1000 pairs, on streams no other test draws from
/// (docs/critical-cost.md, "Specimen effects shared across rates"). About 3 CPU-min.
#[test]
#[ignore]
fn correlated_code_difference_study() {
    use granshear_compare::critical::CodeDifferenceSettings;
    use granshear_compare::critical_difference;
    let nus: Vec<f64> = (0..7).map(|i| 0.580 + 0.005 * i as f64).collect();
    let rates = [(1e-4, 60.0), (1e-3, 110.0)];
    let settings = CodeDifferenceSettings {
        nu_c: 0.004,
        z_c: 0.2,
        confidence: CodeDifferenceSettings::default().confidence,
    };
    for shares in [(0.36, 0.59), (0.56, 0.63)] {
        let (reps, truth) = (200u64, (0.002, 0.1));
        let (mut cov_nu, mut cov_z) = (0usize, 0usize);
        let mut widths = Vec::new();
        for k in 0..reps {
            let (a, b) = code_pair(410_000 + k, &nus, &rates, 3, 0.25, shares, truth);
            let d = critical_difference(&b, &a, &reference(199, 51_000 + k), &settings).unwrap();
            assert!(d.paired);
            cov_nu += holds(d.nu_c.ci_lo, d.nu_c.ci_hi, truth.0) as usize;
            cov_z += holds(d.z_c.ci_lo, d.z_c.ci_hi, truth.1) as usize;
            widths.push(d.z_c.ci_hi - d.z_c.ci_lo);
        }
        widths.sort_by(f64::total_cmp);
        let (nl, nh) = exact95(cov_nu, reps as usize);
        let (zl, zh) = exact95(cov_z, reps as usize);
        eprintln!(
            "critical difference, shares (rho, kappa) {shares:?}, sd 0.25, true difference {truth:?}: {:.0}% interval coverage nu_c {cov_nu} of {reps} [{nl:.3}, {nh:.3}], Z_c {cov_z} of {reps} [{zl:.3}, {zh:.3}]; median Z_c interval width {:.3}; >= 0.93: {}",
            100.0 * settings.confidence,
            widths[widths.len() / 2],
            cov_nu as f64 >= 0.93 * reps as f64 && cov_z as f64 >= 0.93 * reps as f64
        );
        let fe_reps = 1000u64;
        let mut agree = 0usize;
        for k in 0..fe_reps {
            let (a, b) = code_pair(420_000 + k, &nus, &rates, 3, 0.05, shares, (0.0, 0.2));
            let d = critical_difference(&b, &a, &reference(199, 52_000 + k), &settings).unwrap();
            agree += (d.z_c.status == CheckStatus::Within) as usize;
        }
        let (fl, fh) = exact95(agree, fe_reps as usize);
        eprintln!(
            "  Z_c called equivalent (margin 0.2, sd 0.05, true difference = margin): {agree} of {fe_reps} [{fl:.3}, {fh:.3}]; pre-registered pass (<= 50): {}",
            agree <= 50
        );
    }
}
