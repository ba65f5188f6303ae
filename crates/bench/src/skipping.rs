//! Skip what a scene does not need, measured: each skip is timed by running the *same physics*
//! through the specialised kernel and through the general one (the kernel flags of
//! `granshear_engine::sim::Sim::spec` forced on), from the same prepared specimen, so the
//! difference is the saving alone:
//! * frictionless (mu = 0): no tangential history, no spins, against the frictional kernel
//!   with mu = 0 (whose tangential force is capped to zero: same trajectory);
//! * elastic (e = 1): no dashpot, against the damped kernel with zero dashpots;
//! * no shear: no Lees-Edwards image shift, against the LE kernel at rate 0;
//! * observables only at sampling steps (every `sample_every`), against observing every step;
//! * prepared specimen reused across shear rates: reading `specimen.json` against preparing.
//!
//! Times are CPU seconds of the calling thread (the machine is shared) for `steps` steps, best
//! of `repeat`, one thread.

use crate::common::{load_average, quick_preparation, specimen, thread_cpu_seconds, write_text};
use anyhow::Result;
use granshear_engine::observe::{Observer, Region};
use granshear_engine::prepare::sim_from_specimen;
use granshear_engine::sim::Sim;
use granshear_scene::Scene;
use granshear_series::Specimen;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, Clone)]
pub struct Saving {
    pub skip: String,
    pub specialised_s: f64,
    pub general_s: f64,
    /// Largest |difference| of the final positions between the two runs (d), a check that the
    /// general kernel ran the same physics.
    pub max_dx: f64,
    pub load: f64,
}

impl Saving {
    pub fn saving(&self) -> f64 {
        1.0 - self.specialised_s / self.general_s
    }
}

fn timed(
    mk: &dyn Fn() -> Result<Sim>,
    steps: u64,
    repeat: usize,
    observe_every: Option<(u64, f64, &Scene)>,
) -> Result<(f64, Vec<[f64; 3]>)> {
    let mut best = f64::INFINITY;
    let mut pos = Vec::new();
    for _ in 0..repeat.max(1) {
        let mut sim = mk()?;
        let mut obs = Observer::default();
        let c0 = thread_cpu_seconds();
        for k in 1..=steps {
            match observe_every {
                Some((every, rate, scene)) if k % every == 0 => {
                    sim.step(true);
                    let _ = obs.measure(&sim, rate, Region::whole(), &scene.scales());
                }
                _ => sim.step(false),
            }
        }
        best = best.min(thread_cpu_seconds() - c0);
        pos = sim.st.by_id(&sim.st.pos);
        eprintln!(
            "    {steps} steps: {:.3} CPU s, {} neighbour-list builds, {} pairs",
            thread_cpu_seconds() - c0,
            sim.nl.builds,
            sim.nl.pairs.len()
        );
    }
    Ok((best, pos))
}

/// A variant to time: how to build its simulation, and (every, rate, scene) when it observes.
type Variant<'a> = (&'a dyn Fn() -> Result<Sim>, Option<(u64, f64, &'a Scene)>);

/// Time the specialised (`a`) and the general (`b`) variant alternately, `repeat` times each,
/// so that both see the same machine load; best of each.
fn interleaved(
    a: Variant<'_>,
    b: Variant<'_>,
    steps: u64,
    repeat: usize,
) -> Result<(f64, f64, f64)> {
    let (mut ta, mut tb) = (f64::INFINITY, f64::INFINITY);
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    for _ in 0..repeat.max(1) {
        let (t, p) = timed(a.0, steps, 1, a.1)?;
        ta = ta.min(t);
        pa = p;
        let (t, p) = timed(b.0, steps, 1, b.1)?;
        tb = tb.min(t);
        pb = p;
    }
    Ok((ta, tb, max_dx(&pa, &pb)))
}

fn max_dx(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
}

/// Measure every skip for N particles of the base scene.
pub fn measure(
    base: &Scene,
    n: usize,
    steps: u64,
    repeat: usize,
    cache: &Path,
) -> Result<Vec<Saving>> {
    let mut scene = base.clone();
    scene.particles.count = n;
    quick_preparation(&mut scene);
    let (sp, file) = specimen(&scene, cache)?;
    let rate = scene.shear.rate / scene.scales().time;
    let mut out = Vec::new();
    let mut push = |s: Saving| {
        eprintln!(
            "  {:<40} specialised {:>8.3} s general {:>8.3} s saving {:>5.1} % (max dx {:.1e} d, load {:.1})",
            s.skip, s.specialised_s, s.general_s, 100.0 * s.saving(), s.max_dx, s.load
        );
        out.push(s);
    };
    // frictionless
    {
        let mk = || -> Result<Sim> {
            let mut sim = sim_from_specimen(&scene, &sp, 0.0, 1)?;
            sim.set_shear_rate(rate);
            Ok(sim)
        };
        let gen = || -> Result<Sim> {
            let mut b = mk()?;
            b.spec.fric = true;
            Ok(b)
        };
        let load = load_average();
        let (ta, tb, dx) = interleaved((&mk, None), (&gen, None), steps, repeat)?;
        push(Saving {
            skip: "frictionless: no history, no spins".into(),
            specialised_s: ta,
            general_s: tb,
            max_dx: dx,
            load,
        });
    }
    // elastic: e = 1 -> zero dashpots
    {
        let mut el = scene.clone();
        el.contact.en = 1.0;
        el.contact.et = Some(1.0);
        let mk = || -> Result<Sim> {
            let mut sim = sim_from_specimen(&el, &sp, el.contact.mu, 1)?;
            sim.set_shear_rate(rate);
            Ok(sim)
        };
        let gen = || -> Result<Sim> {
            let mut b = mk()?;
            b.spec.damp = true;
            Ok(b)
        };
        let load = load_average();
        let (ta, tb, dx) = interleaved((&mk, None), (&gen, None), steps, repeat)?;
        push(Saving {
            skip: "elastic (e = 1): no dashpot".into(),
            specialised_s: ta,
            general_s: tb,
            max_dx: dx,
            load,
        });
    }
    // no shear: no LE shift
    {
        let mk = || -> Result<Sim> { Ok(sim_from_specimen(&scene, &sp, scene.contact.mu, 1)?) };
        let gen = || -> Result<Sim> {
            let mut b = mk()?;
            b.spec.le = true;
            Ok(b)
        };
        let load = load_average();
        let (ta, tb, dx) = interleaved((&mk, None), (&gen, None), steps, repeat)?;
        push(Saving {
            skip: "no shear: no Lees-Edwards shift".into(),
            specialised_s: ta,
            general_s: tb,
            max_dx: dx,
            load,
        });
    }
    // observables only at sampling steps
    {
        let every = scene.derived().sample_every;
        let mk = || -> Result<Sim> {
            let mut sim = sim_from_specimen(&scene, &sp, scene.contact.mu, 1)?;
            sim.set_shear_rate(rate);
            Ok(sim)
        };
        let load = load_average();
        let (ta, tb, dx) = interleaved(
            (&mk, Some((every, rate, &scene))),
            (&mk, Some((1, rate, &scene))),
            steps,
            repeat,
        )?;
        push(Saving {
            skip: format!("observables every {every} steps, not every step"),
            specialised_s: ta,
            general_s: tb,
            max_dx: dx,
            load,
        });
    }
    // specimen reuse
    {
        let load = load_average();
        let c0 = thread_cpu_seconds();
        let _ = Specimen::read(&file)?;
        let tread = thread_cpu_seconds() - c0;
        let mut s = scene.clone();
        s.integration.threads = 1;
        let c0 = thread_cpu_seconds();
        let _ = granshear_engine::prepare(&s, 1, false)?;
        let tprep = thread_cpu_seconds() - c0;
        push(Saving {
            skip: "specimen reused (read) instead of prepared (shortened preparation)".into(),
            specialised_s: tread,
            general_s: tprep,
            max_dx: 0.0,
            load,
        });
    }
    Ok(out)
}

pub fn to_markdown(rows: &[Saving], n: usize, steps: u64) -> String {
    let mut s = format!("| skip (N = {n}, {steps} steps, 1 thread) | with skip (CPU s) | without (CPU s) | saving | same trajectory (max dx, d) | load |\n|---|---:|---:|---:|---:|---:|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.4} | {:.1} % | {:.1e} | {:.1} |",
            r.skip,
            r.specialised_s,
            r.general_s,
            100.0 * r.saving(),
            r.max_dx,
            r.load
        );
    }
    s
}

pub fn write_all(rows: &[Saving], n: usize, steps: u64, dir: &Path) -> Result<()> {
    let mut csv = String::from("skip,specialised_s,general_s,saving,max_dx,load\n");
    for r in rows {
        let _ = writeln!(
            csv,
            "\"{}\",{:.6},{:.6},{:.4},{:.3e},{:.2}",
            r.skip,
            r.specialised_s,
            r.general_s,
            r.saving(),
            r.max_dx,
            r.load
        );
    }
    write_text(&dir.join("skipping.csv"), &csv)?;
    write_text(&dir.join("skipping_table.md"), &to_markdown(rows, n, steps))
}
