//! How a specimen's deviation from its cell mean is shared across the rates that sheared it (and
//! across the nu of a seed, and across the codes), from a critical sweep's runs.
//!
//! ```sh
//! cargo run --release -p granshear-compare --example specimen_correlation -- cache/runs critical_sweep_
//! ```
//!
//! Reads every run directory under RUNS-ROOT whose name starts with PREFIX, grouped by run.json
//! `code`. Runs of one (code, seed, nu, rate) found more than once (a cache holding several runs
//! of the same specimen) count once, and only when their steady Z and p* agree bit for bit
//! (otherwise the program stops naming them). Each run's steady Z and p* are those of
//! `granshear critical` (`critical_point`'s `runs`). Per cell (rate, nu) of two or more seeds,
//! every run's residual is its steady value minus the cell mean, standardised by the cell's seed
//! sd (Z, and ln p* since p* spans decades across the step). Printed per code:
//! * **across rates**: the correlation of the standardised residuals of one specimen (seed, nu)
//!   at two rates, pooled over the specimens sheared at every rate and over the rate pairs
//!   (sum of products over the root of the product of the sums of squares; the residuals are
//!   centred in every cell), each pair of rates alone, and the same on the raw residuals
//!   (weighted by the cells' scatter);
//! * **across nu**: the correlation, between two nu of one seed, of the specimen's residual
//!   averaged over its rates (all pairs of nu, and adjacent nu of the grid);
//! * **across codes** (when two codes hold the same specimens): the correlation of the two
//!   codes' residuals of one (seed, nu, rate).
//!
//! Each with a 95 % percentile interval of 9999 cluster-bootstrap replicates with the seed as
//! the unit (seeds drawn with replacement, every residual of a drawn seed kept; the residuals are
//! those of the whole data, the statistic re-formed from the drawn seeds' sums), bootstrap
//! streams 8801-8803. Standardising by the sd of a few seeds biases the pooled correlation
//! towards zero, so the pooled across-rate and across-code figures are also given
//! bias-corrected: the estimate and its interval ends mapped through the inverse of the
//! estimator's mean over 400 simulated sets of residuals of the same runs (same cells, seeds and
//! specimens; a share rho of each standard normal effect common to the rates of a specimen, or to
//! the two codes' runs of one specimen and rate) at each rho = 0, 0.05 .. 1 (stream 8811),
//! linear between them.

use granshear_compare::critical::RunSteady;
use granshear_compare::stats::bootstrap;
use granshear_compare::stats::synth::normal;
use granshear_compare::{critical_point, runs_by_code, CriticalReference};
use rand::Rng;
use std::collections::BTreeMap;
use std::path::Path;

/// Keys in units of 1e-7 (nu) and 1e-9 (rate): the sweeps' values are given to 4 and 6 digits.
type Key = (u64, i64, i64);

fn key(r: &RunSteady) -> Key {
    (
        r.seed,
        (r.nu * 1e7).round() as i64,
        (r.rate * 1e9).round() as i64,
    )
}

/// Per seed, the sums (products, squares of the first, squares of the second) of its pairs.
#[derive(Default, Clone, Copy)]
struct Sums {
    xy: f64,
    xx: f64,
    yy: f64,
    n: usize,
}

impl Sums {
    fn add(&mut self, x: f64, y: f64) {
        self.xy += x * y;
        self.xx += x * x;
        self.yy += y * y;
        self.n += 1;
    }
    fn plus(&mut self, o: &Sums) {
        self.xy += o.xy;
        self.xx += o.xx;
        self.yy += o.yy;
        self.n += o.n;
    }
    fn corr(&self) -> f64 {
        self.xy / (self.xx * self.yy).sqrt()
    }
}

/// The pooled correlation of per-seed sums, with its seed-cluster bootstrap interval.
fn report(label: &str, per_seed: &BTreeMap<u64, Sums>, stream: u64) -> (f64, f64, f64) {
    let seeds: Vec<&Sums> = per_seed.values().collect();
    let mut all = Sums::default();
    for s in &seeds {
        all.plus(s);
    }
    if all.n == 0 {
        println!("  {label}: no pairs");
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut rng = bootstrap::rng(stream);
    let mut reps = Vec::with_capacity(9999);
    for _ in 0..9999 {
        let mut b = Sums::default();
        for _ in 0..seeds.len() {
            b.plus(seeds[rng.gen_range(0..seeds.len())]);
        }
        let c = b.corr();
        if c.is_finite() {
            reps.push(c);
        }
    }
    let (lo, hi) = bootstrap::percentile_interval(&mut reps, 0.95).unwrap_or((f64::NAN, f64::NAN));
    println!(
        "  {label}: {:+.3} [{lo:+.3}, {hi:+.3}] ({} pairs, {} seeds)",
        all.corr(),
        all.n,
        seeds.len()
    );
    (all.corr(), lo, hi)
}

/// Residuals about the cell means: per key (seed, nu, rate) the (raw, standardised) residual of
/// Z and of ln p*; cells of one seed are left out.
fn residuals(runs: &[RunSteady]) -> BTreeMap<Key, [(f64, f64); 2]> {
    let mut cells: BTreeMap<(i64, i64), Vec<&RunSteady>> = BTreeMap::new();
    for r in runs {
        let k = key(r);
        cells.entry((k.1, k.2)).or_default().push(r);
    }
    let mut out = BTreeMap::new();
    for v in cells.values() {
        if v.len() < 2 {
            continue;
        }
        let n = v.len() as f64;
        let q = |r: &RunSteady, i: usize| if i == 0 { r.z } else { r.p.abs().ln() };
        let mut res = vec![[(0.0, 0.0); 2]; v.len()];
        for i in [0usize, 1] {
            let m = v.iter().map(|r| q(r, i)).sum::<f64>() / n;
            let sd = (v.iter().map(|r| (q(r, i) - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            for (slot, r) in res.iter_mut().zip(v) {
                let e = q(r, i) - m;
                slot[i] = (e, if sd > 0.0 { e / sd } else { 0.0 });
            }
        }
        for (slot, r) in res.into_iter().zip(v) {
            out.insert(key(r), slot);
        }
    }
    out
}

/// The specimens of one code's residuals: rates, nu, seeds, and the specimens (seed, nu) that
/// were sheared at every rate.
struct Design {
    rates: Vec<i64>,
    nus: Vec<i64>,
    seeds: Vec<u64>,
    full: Vec<(u64, i64)>,
}

impl Design {
    fn of(res: &BTreeMap<Key, [(f64, f64); 2]>) -> Design {
        let mut rates: Vec<i64> = res.keys().map(|k| k.2).collect();
        let mut nus: Vec<i64> = res.keys().map(|k| k.1).collect();
        let mut seeds: Vec<u64> = res.keys().map(|k| k.0).collect();
        for v in [&mut rates, &mut nus] {
            v.sort();
            v.dedup();
        }
        seeds.sort();
        seeds.dedup();
        let full = seeds
            .iter()
            .flat_map(|&s| nus.iter().map(move |&n| (s, n)))
            .filter(|&(s, n)| rates.iter().all(|&r| res.contains_key(&(s, n, r))))
            .collect();
        Design {
            rates,
            nus,
            seeds,
            full,
        }
    }

    /// Per seed the sums of the pairs (one specimen at two rates) of quantity `qi`, all rate
    /// pairs pooled, and per pair of rates.
    #[allow(clippy::type_complexity)]
    fn across_rates(
        &self,
        res: &BTreeMap<Key, [(f64, f64); 2]>,
        qi: usize,
        standardised: bool,
    ) -> (BTreeMap<u64, Sums>, Vec<((i64, i64), BTreeMap<u64, Sums>)>) {
        let pick = |k: &Key| {
            let v = res[k][qi];
            if standardised {
                v.1
            } else {
                v.0
            }
        };
        let mut all: BTreeMap<u64, Sums> = BTreeMap::new();
        let mut pairs = Vec::new();
        for (i, &a) in self.rates.iter().enumerate() {
            for &b in &self.rates[i + 1..] {
                let mut m: BTreeMap<u64, Sums> = BTreeMap::new();
                for &(s, n) in &self.full {
                    let (x, y) = (pick(&(s, n, a)), pick(&(s, n, b)));
                    m.entry(s).or_default().add(x, y);
                    all.entry(s).or_default().add(x, y);
                }
                pairs.push(((a, b), m));
            }
        }
        (all, pairs)
    }

    /// Per seed the sums of the pairs (one seed at two nu) of the specimen's standardised
    /// residual of `qi` averaged over its rates: all pairs of nu, and adjacent ones (no nu of
    /// the seed between them).
    fn across_nu(
        &self,
        res: &BTreeMap<Key, [(f64, f64); 2]>,
        qi: usize,
    ) -> (BTreeMap<u64, Sums>, BTreeMap<u64, Sums>) {
        let mean_of = |s: u64, n: i64| {
            self.rates
                .iter()
                .map(|&r| res[&(s, n, r)][qi].1)
                .sum::<f64>()
                / self.rates.len() as f64
        };
        let (mut any, mut adjacent): (BTreeMap<u64, Sums>, BTreeMap<u64, Sums>) =
            Default::default();
        for (a, &(s, n)) in self.full.iter().enumerate() {
            for &(s2, n2) in &self.full[a + 1..] {
                if s2 != s || n2 == n {
                    continue;
                }
                let (x, y) = (mean_of(s, n), mean_of(s2, n2));
                any.entry(s).or_default().add(x, y);
                let (ia, ib) = (
                    self.nus.iter().position(|&x| x == n).unwrap(),
                    self.nus.iter().position(|&x| x == n2).unwrap(),
                );
                let between = self.nus[ia.min(ib) + 1..ia.max(ib)]
                    .iter()
                    .any(|&m| self.full.contains(&(s, m)));
                if !between {
                    adjacent.entry(s).or_default().add(x, y);
                }
            }
        }
        (any, adjacent)
    }
}

fn pooled(per_seed: &BTreeMap<u64, Sums>) -> f64 {
    let mut all = Sums::default();
    for s in per_seed.values() {
        all.plus(s);
    }
    all.corr()
}

/// The mean of an estimator over 400 simulations at every rho of 0, 0.05 .. 1 (stream 8811):
/// (rho, mean).
fn calibration(mut sim: impl FnMut(f64, &mut rand_chacha::ChaCha8Rng) -> f64) -> Vec<(f64, f64)> {
    let mut rng = bootstrap::rng(8811);
    (0..=20)
        .map(|i| {
            let rho = i as f64 * 0.05;
            let m = (0..400).map(|_| sim(rho, &mut rng)).sum::<f64>() / 400.0;
            (rho, m)
        })
        .collect()
}

/// The rho whose mean estimate is `x` (linear between the calibration's points; clamped to
/// [0, 1]).
fn invert(curve: &[(f64, f64)], x: f64) -> f64 {
    if x <= curve[0].1 {
        return 0.0;
    }
    for w in curve.windows(2) {
        let ((r0, m0), (r1, m1)) = (w[0], w[1]);
        if x <= m1 {
            return r0 + (r1 - r0) * (x - m0) / (m1 - m0);
        }
    }
    1.0
}

/// [`report`], then the estimate and interval ends mapped through the calibration's inverse.
fn report_corrected(
    label: &str,
    per_seed: &BTreeMap<u64, Sums>,
    stream: u64,
    curve: &[(f64, f64)],
) {
    let (est, lo, hi) = report(label, per_seed, stream);
    let at = |r: f64| {
        curve
            .iter()
            .find(|c| (c.0 - r).abs() < 1e-9)
            .map_or(f64::NAN, |c| c.1)
    };
    println!(
        "    bias-corrected (this design's mean estimate at rho 0.3 / 0.5 / 0.7: {:.3} / {:.3} / {:.3}): {:+.3} [{:+.3}, {:+.3}]",
        at(0.3),
        at(0.5),
        at(0.7),
        invert(curve, est),
        invert(curve, lo),
        invert(curve, hi)
    );
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [root, prefix] = args.as_slice() else {
        anyhow::bail!(
            "usage: specimen_correlation RUNS-ROOT PREFIX (e.g. cache/runs critical_sweep_)"
        );
    };
    let by_code = runs_by_code(Path::new(root), prefix)?;
    let mut reference = CriticalReference::default();
    reference.bootstrap.reps = 99;
    let mut steady: BTreeMap<String, Vec<RunSteady>> = BTreeMap::new();
    println!("runs from {root}/{prefix}*; 95% percentile intervals of 9999 seed-cluster bootstrap replicates");
    for (code, runs) in &by_code {
        // One run per specimen and rate: duplicates must carry the same series.
        let mut seen: BTreeMap<Key, usize> = BTreeMap::new();
        let mut kept = Vec::new();
        let mut dup = 0usize;
        for (i, r) in runs.iter().enumerate() {
            let m = r.meta.as_ref().unwrap();
            let k = (
                m.seed,
                (m.scene["preparation"]["nu"].as_f64().unwrap_or(f64::NAN) * 1e7).round() as i64,
                (m.scene["shear"]["rate"].as_f64().unwrap_or(f64::NAN) * 1e9).round() as i64,
            );
            match seen.get(&k) {
                Some(&j) => {
                    let same = runs[j].samples.len() == r.samples.len()
                        && runs[j].samples.iter().zip(&r.samples).all(|(a, b)| {
                            a.z.to_bits() == b.z.to_bits() && a.p.to_bits() == b.p.to_bits()
                        });
                    anyhow::ensure!(
                        same,
                        "{} and {} are the same specimen and rate with different series",
                        runs[j].dir.display(),
                        r.dir.display()
                    );
                    dup += 1;
                }
                None => {
                    seen.insert(k, i);
                    kept.push(r.clone());
                }
            }
        }
        let res = critical_point(&kept, &reference)?;
        println!(
            "{code}: {} runs, {} distinct (seed, nu, rate) ({dup} duplicates with identical series left out)",
            runs.len(),
            kept.len()
        );
        steady.insert(code.clone(), res.runs);
    }
    for (code, runs) in &steady {
        let res = residuals(runs);
        let d = Design::of(&res);
        println!(
            "\n== {code}: {} residuals in cells of >= 2 seeds; {} specimens (seed, nu) sheared at all {} rates; seeds {:?}",
            res.len(),
            d.full.len(),
            d.rates.len(),
            d.seeds
        );
        // The mean of the standardised estimator on simulated residuals of this design (every
        // run of `runs`, shared share rho across rates), for the bias correction.
        let curve = calibration(|rho, rng| {
            let mut sim = runs.clone();
            let mut u: BTreeMap<(u64, i64), f64> = BTreeMap::new();
            for r in &mut sim {
                let k = key(r);
                let shared = *u.entry((k.0, k.1)).or_insert_with(|| normal(rng));
                r.z = rho.sqrt() * shared + (1.0 - rho).sqrt() * normal(rng);
            }
            let res = residuals(&sim);
            pooled(&d.across_rates(&res, 0, true).0)
        });
        for (qi, qname) in [(0usize, "Z"), (1, "ln p*")] {
            println!("{qname}:");
            let (all, pairs) = d.across_rates(&res, qi, true);
            report_corrected(
                "across rates, standardised, all rate pairs pooled",
                &all,
                8801,
                &curve,
            );
            for ((i, j), m) in &pairs {
                let name = |k: i64| {
                    runs.iter()
                        .find(|r| key(r).2 == k)
                        .map_or(f64::NAN, |r| r.rate)
                };
                report(
                    &format!(
                        "across rates, standardised, rates {} / {}",
                        name(*i),
                        name(*j)
                    ),
                    m,
                    8801,
                );
            }
            report(
                "across rates, raw, all rate pairs pooled",
                &d.across_rates(&res, qi, false).0,
                8801,
            );
            let (any, adjacent) = d.across_nu(&res, qi);
            report("across nu of a seed, all pairs", &any, 8802);
            report("across nu of a seed, adjacent nu", &adjacent, 8802);
        }
    }
    let codes: Vec<&String> = steady.keys().collect();
    if codes.len() == 2 {
        let (ra, rb) = (&steady[codes[0]], &steady[codes[1]]);
        let across =
            |a: &BTreeMap<Key, [(f64, f64); 2]>, b: &BTreeMap<Key, [(f64, f64); 2]>, qi: usize| {
                let mut m: BTreeMap<u64, Sums> = BTreeMap::new();
                for (k, v) in a {
                    if let Some(w) = b.get(k) {
                        m.entry(k.0).or_default().add(v[qi].1, w[qi].1);
                    }
                }
                m
            };
        let curve = calibration(|kappa, rng| {
            let (mut sa, mut sb) = (ra.clone(), rb.clone());
            let mut w: BTreeMap<Key, f64> = BTreeMap::new();
            for r in sa.iter_mut().chain(sb.iter_mut()) {
                let shared = *w.entry(key(r)).or_insert_with(|| normal(rng));
                r.z = kappa.sqrt() * shared + (1.0 - kappa).sqrt() * normal(rng);
            }
            pooled(&across(&residuals(&sa), &residuals(&sb), 0))
        });
        let (a, b) = (residuals(ra), residuals(rb));
        println!(
            "\n== across codes ({} / {}), one (seed, nu, rate):",
            codes[0], codes[1]
        );
        for (qi, qname) in [(0usize, "Z"), (1, "ln p*")] {
            report_corrected(
                &format!("{qname}, standardised"),
                &across(&a, &b, qi),
                8803,
                &curve,
            );
        }
    }
    Ok(())
}
