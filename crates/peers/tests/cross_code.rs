//! granshear against LAMMPS and LIGGGHTS on the same prepared specimen (N = 500, fast rate):
//! how long the trajectories stay together before chaos separates them, and whether the
//! steady-state Z and p* agree within their statistical errors. Under CI a missing program
//! fails; elsewhere it skips with a message.

use granshear_peers::{Code, ExternalOptions, StartFrom};
use granshear_scene::Scene;
use granshear_series::Sample;
use std::path::Path;

use granshear_peers::run::available_or_skip as have;

fn scene(name: &str) -> Scene {
    Scene::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/scenes")
            .join(name),
    )
    .unwrap()
}

/// First sample where |a - b| exceeds `rel` times the scale |a|+|b| (with an absolute floor).
fn separation_step(a: &[Sample], b: &[Sample], f: fn(&Sample) -> f64, rel: f64) -> Option<u64> {
    a.iter()
        .zip(b)
        .find(|(x, y)| {
            let (u, v) = (f(x), f(y));
            (u - v).abs() > rel * (u.abs() + v.abs()).max(1e-12)
        })
        .map(|(x, _)| x.step)
}

struct Side {
    mean: f64,
    se: f64,
}

fn steady(s: &[Sample], from_strain: f64, f: fn(&Sample) -> f64) -> Side {
    let x: Vec<f64> = s
        .iter()
        .filter(|q| q.strain >= from_strain)
        .map(f)
        .collect();
    let m = granshear_compare::stats::mean_estimate(&x).unwrap();
    Side {
        mean: m.mean,
        se: m.se,
    }
}

fn cross_check(scene_file: &str, code: Code) {
    if !have(code) {
        return;
    }
    let s = scene(scene_file);
    let dir = tempfile::tempdir().unwrap();
    let t = std::time::Instant::now();
    let prepared = granshear_engine::prepare(&s, 1, false).unwrap();
    eprintln!(
        "granshear prepare: Z0 = {:.3}, p0 = {:.3e}, {:.1} s",
        prepared.z0,
        prepared.p0,
        t.elapsed().as_secs_f64()
    );
    // Tangential springs cannot be given to the peers: both codes start without them.
    let sp = granshear_peers::data::without_history(&prepared);
    let spec = dir.path().join("specimen.json");
    sp.write(&spec).unwrap();
    let (gs, gmeta) = granshear_engine::shear(&s, &sp, 1, false).unwrap();
    let opts = ExternalOptions {
        from: StartFrom::Specimen(spec),
        progress: false,
        threads: None,
        timeout: None,
        ranks: 1,
    };
    let pmeta =
        granshear_peers::run_external(&s, code, &dir.path().join(code.name()), &opts).unwrap();
    let peer = granshear_series::read_run(&dir.path().join(code.name()))
        .unwrap()
        .samples;
    assert_eq!(gs.len(), peer.len(), "same sampling grid");
    for (a, b) in gs.iter().zip(&peer) {
        assert_eq!(a.step, b.step);
    }
    // Same start: the first sample agrees to rounding (p is blind to tangential forces; sxz is
    // not, and differs where the engine's first force evaluation already advances the springs).
    let (a0, b0) = (gs[0], peer[0]);
    eprintln!(
        "step 0: granshear Z {} p {:.9e} sxz {:.4e} | {code} Z {} p {:.9e} sxz {:.4e}",
        a0.z, a0.p, a0.sxz, b0.z, b0.p, b0.sxz
    );
    assert_eq!(a0.z, b0.z);
    if s.shear.driver == granshear_scene::Driver::LeesEdwards {
        assert!((a0.p / b0.p - 1.0).abs() < 1e-9);
    } else {
        // Walls: the region's contact virial is estimated differently at the region's faces
        // (granshear: contacts with the midpoint inside count whole; the deck: per-atom halves
        // of the atoms inside), so the same state gives slightly different p.
        eprintln!(
            "step 0 region estimators: p differs by {:+.2e}",
            a0.p / b0.p - 1.0
        );
        assert!((a0.p / b0.p - 1.0).abs() < 0.02);
    }
    let dt = s.derived().dt;
    for rel in [1e-3, 1e-2, 1e-1] {
        let k = separation_step(&gs, &peer, |q| q.p, rel);
        eprintln!(
            "{code}: p first differs by more than {rel:e} (relative) at step {k:?} (strain {:?})",
            k.map(|k| k as f64 * dt * s.shear.rate)
        );
        if s.shear.driver == granshear_scene::Driver::LeesEdwards {
            assert!(k.unwrap_or(u64::MAX) > 0);
        }
    }
    let kz = separation_step(&gs, &peer, |q| q.z, 1e-9);
    eprintln!("{code}: Z first differs at step {kz:?}");
    assert!(kz.unwrap_or(u64::MAX) > 0);
    let from = 0.3;
    for (name, f) in [
        ("Z", (|q: &Sample| q.z) as fn(&Sample) -> f64),
        ("p", |q: &Sample| q.p),
    ] {
        let a = steady(&gs, from, f);
        let b = steady(&peer, from, f);
        let se = (a.se * a.se + b.se * b.se).sqrt();
        let zscore = (a.mean - b.mean) / se;
        eprintln!(
            "steady {name} (strain >= {from}): granshear {:.5e} +- {:.1e} | {code} {:.5e} +- {:.1e} | diff {:+.2} sigma",
            a.mean, a.se, b.mean, b.se, zscore
        );
        assert!(zscore.abs() < 3.0, "{name}: {zscore} sigma apart");
    }
    eprintln!(
        "throughput on this scene: granshear {:.0} steps/s, {code} {:.0} steps/s",
        gmeta.steps_per_s, pmeta.steps_per_s
    );
}

/// Strain 2 (about 17 s): at strain 1 the series is too short for its correlation time (the
/// comparator says so: no blocking plateau) and the steady p came out 2.9 sigma apart; at strain 2
/// 0.8 sigma, at strain 4 (by hand, below) 0.1 sigma.
#[test]
fn lammps_and_granshear_lees_edwards_n500() {
    cross_check("le500_s2.toml", Code::Lammps);
}

/// By hand: per-step comparison of the first steps (GRANSHEAR_DEBUG_SCENE = a scene file).
#[test]
#[ignore]
fn debug_first_steps() {
    let Some(f) = std::env::var_os("GRANSHEAR_DEBUG_SCENE") else {
        return;
    };
    let s = Scene::load(Path::new(&f)).unwrap();
    let code = Code::Lammps;
    let dir = Path::new("/tmp/pp/debug");
    let prepared = granshear_engine::prepare(&s, 1, false).unwrap();
    let sp = granshear_peers::data::without_history(&prepared);
    let spec = dir.join("specimen.json");
    sp.write(&spec).unwrap();
    let (gs, _) = granshear_engine::shear(&s, &sp, 1, false).unwrap();
    let opts = ExternalOptions {
        from: StartFrom::Specimen(spec),
        progress: false,
        threads: None,
        timeout: None,
        ranks: 1,
    };
    granshear_peers::run_external(&s, code, &dir.join("peer"), &opts).unwrap();
    let peer = granshear_series::read_run(&dir.join("peer"))
        .unwrap()
        .samples;
    for (a, b) in gs.iter().zip(&peer).take(14) {
        eprintln!(
            "{:4} Z {:.4} {:.4} p {:.9e} {:.9e} rel {:+.2e} T {:.3e} {:.3e} sxz {:.3e} {:.3e}",
            a.step,
            a.z,
            b.z,
            a.p,
            b.p,
            a.p / b.p - 1.0,
            a.temp,
            b.temp,
            a.sxz,
            b.sxz
        );
    }
}

#[test]
fn lammps_and_granshear_lees_edwards_n500_frictionless() {
    cross_check("le500_mu0.toml", Code::Lammps);
}

/// By hand (about a minute): the frictional comparison to strain 4 for tighter error bars.
#[test]
#[ignore]
fn lammps_and_granshear_lees_edwards_n500_long() {
    cross_check("le500_long.toml", Code::Lammps);
}

#[test]
fn liggghts_and_granshear_walls_n1000() {
    cross_check("walls1000.toml", Code::Liggghts);
}

/// Positions of every particle, LAMMPS against granshear, every `every` steps of the shear of
/// `scene_file` from the same specimen (springs cleared): RMS and largest separation (in d,
/// minimum image through the Lees-Edwards boundary). Prints the step at which the largest
/// separation passes 1e-6, 1e-3 and 0.1 d: how long the trajectories stay together.
fn trajectory_separation(scene_file: &str, steps: u64, every: u64) -> Vec<(u64, f64, f64)> {
    let mut s = scene(scene_file);
    let dl = granshear_peers::units::dimless(&s);
    s.shear.strain = steps as f64 * s.shear.rate * dl.dt * 1.000001;
    let dir = tempfile::tempdir().unwrap();
    let sp =
        granshear_peers::data::without_history(&granshear_engine::prepare(&s, 1, false).unwrap());
    let n = sp.len();
    // LAMMPS: the deck with a position dump in the shear run
    let mut deck =
        granshear_peers::generate(&s, Code::Lammps, granshear_peers::Start::Specimen(&sp)).unwrap();
    let run_line = format!("run {}\n", s.derived().shear_steps);
    assert!(deck.input.contains(&run_line));
    deck.input = deck.input.replace(
        &run_line,
        &format!("dump gs_pos all custom {every} pos.txt id x y z\ndump_modify gs_pos sort id format float %.17g\n{run_line}"),
    );
    granshear_peers::run::run_deck(
        &s,
        Code::Lammps,
        &deck,
        "trajectory test",
        dir.path(),
        false,
        None,
    )
    .unwrap();
    let text = std::fs::read_to_string(dir.path().join("pos.txt")).unwrap();
    let mut frames: Vec<(u64, Vec<[f64; 3]>)> = Vec::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let step: u64 = lines.next().unwrap().trim().parse().unwrap();
            for _ in 0..7 {
                lines.next();
            }
            let mut pos = vec![[0.0; 3]; n];
            for _ in 0..n {
                let v: Vec<f64> = lines
                    .next()
                    .unwrap()
                    .split_whitespace()
                    .map(|x| x.parse().unwrap())
                    .collect();
                pos[v[0] as usize - 1] = [v[1], v[2], v[3]];
            }
            frames.push((step, pos));
        }
    }
    // granshear: the same set-up as its shear stage (Lees-Edwards), stepped by hand
    let mut sim = granshear_engine::prepare::sim_from_specimen(&s, &sp, s.contact.mu, 1).unwrap();
    sim.set_shear_rate(s.derived().rate);
    sim.compute_forces(true);
    let l = sp.lz;
    let mut out = Vec::new();
    let mut k = 0;
    for (step, pos) in &frames {
        while k < *step {
            sim.step(false);
            k += 1;
        }
        let off = sim.bx.offset;
        let mut sum = 0.0;
        let mut max: f64 = 0.0;
        for (p, g) in pos.iter().zip(&sim.st.pos) {
            let mut d = [p[0] - g[0], p[1] - g[1], p[2] - g[2]];
            let nz = (d[2] / l).round();
            d[2] -= nz * l;
            d[0] -= nz * off;
            d[0] -= (d[0] / l).round() * l;
            d[1] -= (d[1] / l).round() * l;
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            sum += r2;
            max = max.max(r2.sqrt());
        }
        out.push((*step, (sum / n as f64).sqrt(), max));
    }
    for thr in [1e-6, 1e-3, 1e-1] {
        let k = out.iter().find(|x| x.2 > thr).map(|x| x.0);
        eprintln!("{scene_file}: largest position difference first above {thr:e} d at step {k:?}");
    }
    for x in out.iter().step_by((out.len() / 8).max(1)) {
        eprintln!("  step {:6}: rms {:.3e} d, max {:.3e} d", x.0, x.1, x.2);
    }
    out
}

#[test]
fn lammps_and_granshear_trajectories_frictionless() {
    if !have(Code::Lammps) {
        return;
    }
    let sep = trajectory_separation("le500_mu0.toml", 4000, 50);
    // Identical at step 0; then one force evaluation per LAMMPS run sees the Lees-Edwards image
    // offset one step off (fix deform acts at the end of a step, see deck.rs): a one-time kick of
    // the boundary pairs that grows linearly (~1e-4 d after 50 steps) until chaos takes over.
    assert!(sep[0].2 < 1e-12);
    assert!(
        sep.iter().take_while(|x| x.0 <= 500).all(|x| x.2 < 1e-3),
        "{:?}",
        &sep[..3]
    );
}

#[test]
fn lammps_and_granshear_trajectories_frictional() {
    if !have(Code::Lammps) {
        return;
    }
    let sep = trajectory_separation("le500.toml", 4000, 50);
    assert!(sep[0].2 < 1e-12);
    assert!(
        sep.iter().take_while(|x| x.0 <= 500).all(|x| x.2 < 1e-3),
        "{:?}",
        &sep[..3]
    );
}
