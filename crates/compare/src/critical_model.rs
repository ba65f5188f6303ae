//! A synthetic truth calibrated to a real sweep, for cost and coverage studies of the critical
//! point: each rate's steady Z(nu) is the piecewise-linear curve through its cells' means, each
//! cell's specimen sd its measured seed sd (floored at 0.02; 0.25 for a cell of one seed),
//! linearly interpolated in nu between cells. A synthetic run at (rate, nu) draws its specimen's
//! steady mean from a normal of that mean and sd and adds AR(1) noise (sd 0.02, coefficient 0.9)
//! over 200 samples of strain 0.005. Used by `examples/cost_table.rs` and `tests/coverage.rs`.
//!
//! [`ModelTruth::runs`] draws every run's specimen effect independently; the suites shear one
//! prepared specimen (seed, nu) at every rate, whose deviations are correlated across the rates
//! (`examples/specimen_correlation.rs` measures it). [`ModelTruth::runs_correlated`] gives the
//! specimen (seed, nu) an effect shared by the rates: the run at rate r draws
//! `sd(r, nu) (sqrt(rho) u + sqrt(1 - rho) e)`, u one standard normal per specimen from its own
//! stream, e one per run, so the cells keep their sd and two rates of one specimen correlate by
//! rho.

use crate::critical::{estimate_crossing, CellSummary};
use crate::stats::local_linear::{crossing_by_rule, WindowRule};
use crate::stats::synth::{ar1, normal};
use crate::stats::{bootstrap, interp};
use granshear_series::{Run, RunMeta, Sample};
use std::path::PathBuf;

/// One cell of the truth: its mean steady Z and specimen sd.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellTruth {
    pub rate: f64,
    pub nu: f64,
    pub z: f64,
    pub sd: f64,
}

/// The calibrated truth (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelTruth {
    /// Per rate (sorted) its cells sorted by nu.
    pub curves: Vec<(f64, Vec<CellTruth>)>,
}

fn same(a: f64, b: f64) -> bool {
    ((a - b) / b).abs() < 1e-6
}

impl ModelTruth {
    /// From cells (rate, nu, mean Z, seed sd); the sd as in the module docs.
    pub fn new(cells: &[CellTruth]) -> ModelTruth {
        let mut curves: Vec<(f64, Vec<CellTruth>)> = Vec::new();
        for c in cells {
            let sd = if c.sd.is_finite() {
                c.sd.max(0.02)
            } else {
                0.25
            };
            let c = CellTruth { sd, ..*c };
            match curves.iter_mut().find(|(r, _)| same(*r, c.rate)) {
                Some((_, v)) => v.push(c),
                None => curves.push((c.rate, vec![c])),
            }
        }
        curves.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, v) in &mut curves {
            v.sort_by(|a, b| a.nu.total_cmp(&b.nu));
        }
        ModelTruth { curves }
    }

    /// From the cells of a critical point ([`crate::critical::CriticalResult::cells`]).
    pub fn from_cells(cells: &[CellSummary]) -> ModelTruth {
        let v: Vec<CellTruth> = cells
            .iter()
            .map(|c| CellTruth {
                rate: c.rate,
                nu: c.nu,
                z: c.z,
                sd: if c.seeds >= 2 { c.seed_sd } else { f64::NAN },
            })
            .collect();
        ModelTruth::new(&v)
    }

    pub fn rates(&self) -> Vec<f64> {
        self.curves.iter().map(|c| c.0).collect()
    }

    fn curve(&self, rate: f64) -> &[CellTruth] {
        self.curves
            .iter()
            .find(|(r, _)| same(*r, rate))
            .map(|c| c.1.as_slice())
            .unwrap_or(&[])
    }

    fn at(&self, rate: f64, nu: f64, f: impl Fn(&CellTruth) -> f64) -> f64 {
        let c = self.curve(rate);
        let xs: Vec<f64> = c.iter().map(|x| x.nu).collect();
        let ys: Vec<f64> = c.iter().map(&f).collect();
        if let (Some(&lo), Some(&hi)) = (xs.first(), xs.last()) {
            interp(&xs, &ys, nu.clamp(lo, hi)).unwrap_or(f64::NAN)
        } else {
            f64::NAN
        }
    }

    /// True steady Z of `rate` at `nu` (piecewise-linear between cells, constant past the ends).
    pub fn z(&self, rate: f64, nu: f64) -> f64 {
        self.at(rate, nu, |c| c.z)
    }

    /// Specimen sd of `rate` at `nu`, interpolated like [`ModelTruth::z`].
    pub fn sd(&self, rate: f64, nu: f64) -> f64 {
        self.at(rate, nu, |c| c.sd)
    }

    /// The crossing of the true curves of `rates`: where they run closest together, by the
    /// piecewise-linear curves themselves (`WindowRule::Bracket` on the noise-free cell means,
    /// from their piecewise-linear crossing). `None` when they do not cross.
    pub fn crossing(&self, rates: &[f64]) -> Option<(f64, f64)> {
        let groups: Vec<Vec<(f64, f64)>> = rates
            .iter()
            .map(|&r| self.curve(r).iter().map(|c| (c.nu, c.z)).collect())
            .collect();
        let start = estimate_crossing(&groups)?.0;
        crossing_by_rule(&groups, start, WindowRule::Bracket).map(|r| r.0)
    }

    /// A synthetic sweep: `seeds` runs (seeds 0 ..) at every nu of `nus` for every rate of
    /// `rates` (in that order), specimen offsets from the normal stream seeded `rng_seed`, the
    /// noise of the n-th run seeded `noise_base + n`; run.json from `template` with its seed,
    /// `scene.preparation.nu` and `scene.shear.rate` set; run directories `{tag}/{rate}_{nu}_{seed}`.
    /// Every run's specimen effect is independent ([`ModelTruth::runs_correlated`] with rho 0).
    #[allow(clippy::too_many_arguments)]
    pub fn runs(
        &self,
        rates: &[f64],
        nus: &[f64],
        seeds: u64,
        rng_seed: u64,
        noise_base: u64,
        template: &RunMeta,
        tag: &str,
    ) -> Vec<Run> {
        self.runs_correlated(
            rates, nus, seeds, 0.0, 0, rng_seed, noise_base, template, tag,
        )
    }

    /// [`ModelTruth::runs`] with the specimen (seed, nu) shared by the rates (module docs): the
    /// shared normals u, one per (nu, seed) in the order of `nus` then seeds, from the stream
    /// seeded `shared_seed`; the per-run normals e from `rng_seed` in the order of
    /// [`ModelTruth::runs`], so rho = 0 gives its runs bit for bit. `rho` in [0, 1].
    #[allow(clippy::too_many_arguments)]
    pub fn runs_correlated(
        &self,
        rates: &[f64],
        nus: &[f64],
        seeds: u64,
        rho: f64,
        shared_seed: u64,
        rng_seed: u64,
        noise_base: u64,
        template: &RunMeta,
        tag: &str,
    ) -> Vec<Run> {
        assert!(
            (0.0..=1.0).contains(&rho),
            "rho = {rho}: a correlation share must lie in [0, 1]"
        );
        let mut shared_rng = bootstrap::rng(shared_seed);
        let shared: Vec<Vec<f64>> = nus
            .iter()
            .map(|_| (0..seeds).map(|_| normal(&mut shared_rng)).collect())
            .collect();
        let (a, b) = (rho.sqrt(), (1.0 - rho).sqrt());
        let mut rng = bootstrap::rng(rng_seed);
        let mut out = Vec::new();
        let mut n = 0u64;
        for &rate in rates {
            for (i, &nu) in nus.iter().enumerate() {
                let (z, sd) = (self.z(rate, nu), self.sd(rate, nu));
                for s in 0..seeds {
                    n += 1;
                    let z_ss = z + sd * (b * normal(&mut rng) + a * shared[i][s as usize]);
                    let noise = ar1(200, 0.9, 0.0, 0.02, noise_base.wrapping_add(n));
                    let samples = (0..200)
                        .map(|i| Sample {
                            step: i as u64,
                            t: i as f64 * 5e-3 / rate,
                            strain: i as f64 * 5e-3,
                            z: z_ss + noise[i],
                            p: 1e-4 * (1.0 + 0.1 * noise[i]),
                            ..Sample::default()
                        })
                        .collect();
                    let mut meta = template.clone();
                    meta.seed = s;
                    meta.scene["preparation"]["nu"] = serde_json::json!(nu);
                    meta.scene["shear"]["rate"] = serde_json::json!(rate);
                    out.push(Run {
                        dir: PathBuf::from(format!("{tag}/{rate}_{nu}_{s}")),
                        samples,
                        meta: Some(meta),
                    });
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truth_interpolates_and_crosses() {
        let cells = [
            CellTruth {
                rate: 1e-3,
                nu: 0.59,
                z: 3.0,
                sd: 0.1,
            },
            CellTruth {
                rate: 1e-3,
                nu: 0.60,
                z: 5.0,
                sd: 0.3,
            },
            CellTruth {
                rate: 1e-2,
                nu: 0.59,
                z: 4.0,
                sd: 0.01,
            },
            CellTruth {
                rate: 1e-2,
                nu: 0.60,
                z: 4.5,
                sd: f64::NAN,
            },
        ];
        let t = ModelTruth::new(&cells);
        assert!((t.z(1e-3, 0.595) - 4.0).abs() < 1e-12);
        assert!((t.sd(1e-3, 0.595) - 0.2).abs() < 1e-12);
        // Floored at 0.02, 0.25 where unknown.
        assert!((t.sd(1e-2, 0.59) - 0.02).abs() < 1e-12);
        assert!((t.sd(1e-2, 0.60) - 0.25).abs() < 1e-12);
        // 3 + 200 d = 4 + 50 d -> d = 1/150.
        let (x, y) = t.crossing(&[1e-3, 1e-2]).unwrap();
        assert!((x - (0.59 + 1.0 / 150.0)).abs() < 1e-9, "{x}");
        assert!((y - (3.0 + 200.0 / 150.0)).abs() < 1e-9, "{y}");
    }

    fn template() -> RunMeta {
        serde_json::from_value(serde_json::json!({
            "format_version": granshear_series::FORMAT_VERSION,
            "code": "synthetic", "code_version": "s", "git_commit": "unknown",
            "scene_name": "s", "scene_hash": "h",
            "scene": {"preparation": {"nu": 0.6}, "shear": {"rate": 1e-3}},
            "driver": "lees-edwards", "seed": 0, "dt": 0.02, "threads": 1,
            "particles": 1, "steps": 0, "wall_time_s": 0.0, "shear_wall_time_s": 0.0,
            "steps_per_s": 0.0, "particle_steps_per_s": 0.0, "complete": true, "notes": []
        }))
        .unwrap()
    }

    /// The specimen offset of every run (its first sample less its noise), standardised by the
    /// cell's sd, in the order of the runs.
    fn offsets(t: &ModelTruth, runs: &[Run], noise_base: u64) -> Vec<f64> {
        runs.iter()
            .enumerate()
            .map(|(n, r)| {
                let m = r.meta.as_ref().unwrap();
                let rate = m.scene["shear"]["rate"].as_f64().unwrap();
                let nu = m.scene["preparation"]["nu"].as_f64().unwrap();
                let noise = ar1(200, 0.9, 0.0, 0.02, noise_base + n as u64 + 1);
                (r.samples[0].z - noise[0] - t.z(rate, nu)) / t.sd(rate, nu)
            })
            .collect()
    }

    #[test]
    fn correlated_runs_share_the_specimen_across_rates() {
        let cells: Vec<CellTruth> = [1e-3, 1e-2]
            .iter()
            .flat_map(|&rate| {
                [0.59, 0.60].map(|nu| CellTruth {
                    rate,
                    nu,
                    z: 4.0 + 100.0 * (nu - 0.59) * rate.log10(),
                    sd: 0.1 + 10.0 * (nu - 0.59),
                })
            })
            .collect();
        let t = ModelTruth::new(&cells);
        let (rates, nus, meta) = ([1e-3, 1e-2], [0.59, 0.595, 0.60], template());
        // rho = 0: the independent draws, in order, of the `rng_seed` stream.
        let runs = t.runs(&rates, &nus, 4, 17, 500, &meta, "a");
        let mut rng = bootstrap::rng(17);
        for (o, _) in offsets(&t, &runs, 500).iter().zip(&runs) {
            let e = normal(&mut rng);
            assert!((o - e).abs() < 1e-9, "{o} {e}");
        }
        // rho = 1: one offset per specimen (seed, nu), the same at both rates.
        let runs = t.runs_correlated(&rates, &nus, 4, 1.0, 5, 17, 500, &meta, "b");
        let o = offsets(&t, &runs, 500);
        let half = o.len() / 2;
        for i in 0..half {
            assert!(
                (o[i] - o[half + i]).abs() < 1e-9,
                "{i}: {} {}",
                o[i],
                o[half + i]
            );
        }
        // rho = 0.5 over many specimens: the two rates' offsets correlate by about 0.5.
        let runs = t.runs_correlated(&rates, &nus, 2000, 0.5, 5, 17, 500, &meta, "c");
        let o = offsets(&t, &runs, 500);
        let half = o.len() / 2;
        let (xy, xx, yy) = (0..half).fold((0.0, 0.0, 0.0), |(a, b, c), i| {
            (
                a + o[i] * o[half + i],
                b + o[i] * o[i],
                c + o[half + i] * o[half + i],
            )
        });
        let r = xy / (xx * yy).sqrt();
        assert!((r - 0.5).abs() < 0.05, "{r}");
        assert!((xx / half as f64 - 1.0).abs() < 0.1, "{xx}");
    }
}
