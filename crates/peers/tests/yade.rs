//! Yade as a peer (crates/peers/src/yade.rs): binary collisions against the damped oscillator,
//! oblique impacts against granshear, and the Lees-Edwards shear of a prepared specimen against
//! granshear with the correct law (agrees) and with `Law2_ScGeom_ViscElPhys_Basic` (its
//! periodic-image bug: the comparator must say the codes differ). Under CI a missing Yade fails;
//! elsewhere the tests skip with a message.

use granshear_peers::units::{dimless, leapfrog_restitution, LeapfrogPair, YadeLaw};
use granshear_peers::{collision, yade, Code};
use granshear_scene::Scene;
use std::path::Path;

fn collision_scene(mu: f64) -> Scene {
    let text = format!(
        r#"
name = "yade-two-spheres"
[particles]
count = 500
[contact]
mu = {mu}
tangential_damping = false
[preparation]
nu0 = 0.5
mu0 = 0.0
nu = 0.6
[shear]
rate = 1e-3
strain = 0.1
"#
    );
    Scene::from_toml_str(&text, "yade-two-spheres.toml").unwrap()
}

/// Head-on: Yade's restitution equals the discrete leapfrog oscillator's at the scene's dt to
/// round-off (the same arithmetic, so 1e-9), and the continuous oscillator's e_n = 0.7 within
/// 0.6 %: the integrator's first-order error at dt = t_c/50 is -0.39 % (the value LAMMPS and
/// granshear give, PEERS.md) and FrictVisco's overlap-scaled dashpot takes another -0.13 %. A
/// wrong conversion (betan as an absolute dashpot, the series rule of ViscEl materials
/// forgotten) moves e by tens of per cent. The clipped ViscEl force gives a larger e, as its
/// discrete model says.
#[test]
fn yade_head_on_collision_matches_the_damped_oscillator() {
    if !granshear_peers::run::available_or_skip(Code::Yade) {
        return;
    }
    let s = collision_scene(0.3);
    let dl = dimless(&s);
    let sp = collision::specimen(&s);
    for law in [YadeLaw::FrictVisco, YadeLaw::ViscEl] {
        let dir = tempfile::tempdir().unwrap();
        let t = std::time::Instant::now();
        let (series, fin) = yade::run_collision(&s, law, &sp, dir.path()).unwrap();
        let e = (fin[1][0] - fin[0][0]) / (2.0 * collision::SPEED);
        let model = leapfrog_restitution(
            &LeapfrogPair {
                meff: dl.meff,
                kn: dl.kn,
                cn: dl.gamma_n_abs,
                dt: dl.dt,
                clip: law == YadeLaw::ViscEl,
                ratchet_scaling: law == YadeLaw::FrictVisco,
                rsum: dl.d,
            },
            collision::GAP,
            2.0 * collision::SPEED,
        );
        let contact_steps = series.samples.iter().filter(|x| x.z > 0.0).count();
        eprintln!(
            "yade {}: e = {e:.12} | leapfrog oscillator {model:.12} ({:+.1e}) | continuous 0.7 ({:+.3} %) | {contact_steps} contact steps, t_c/dt = {:.2} | {:.1} s wall",
            law.name(),
            e / model - 1.0,
            100.0 * (e / 0.7 - 1.0),
            dl.tc / dl.dt,
            t.elapsed().as_secs_f64()
        );
        assert!(
            (e / model - 1.0).abs() < 1e-9,
            "{}: e {e} vs {model}",
            law.name()
        );
        if law == YadeLaw::FrictVisco {
            assert!((e / 0.7 - 1.0).abs() < 0.006, "e = {e}");
            assert!((contact_steps as f64 - dl.tc / dl.dt).abs() <= 1.5);
        } else {
            assert!(e > 0.71, "clipped: e = {e}");
        }
        // no motion off the axis, no spin
        assert!(fin
            .iter()
            .all(|v| v[1] == 0.0 && v[2] == 0.0 && v[5] == 0.0));
    }
}

/// Oblique frictional impacts (impact parameter b, friction on, no tangential dashpot on either
/// side): Yade's final velocities and spins against granshear's, which the LAMMPS tests tie to
/// LAMMPS (`real_runs.rs`). mu = 10 sticks, mu = 0.05 slides throughout, mu = 0.3 does both.
/// Tolerance 5e-3 of the approach speed on v_x, v_y and w_z: Yade's torque lever arm is the
/// contact point, R - overlap/2, granshear's (and LAMMPS's) the radius R; the largest overlap of
/// these impacts is 0.009 d, so torques differ by up to 0.9 % (the spin of the sliding impact by
/// 0.6 %), and FrictVisco's normal dashpot is overlap-scaled (-0.13 % on e_n). The test also
/// shows the tolerance can fail: granshear with k_t 1.2 times larger lies outside it.
#[test]
fn yade_oblique_impacts_match_granshear() {
    if !granshear_peers::run::available_or_skip(Code::Yade) {
        return;
    }
    let mut all = Vec::new();
    for (mu, b) in [(0.3, 0.5), (10.0, 0.5), (0.05, 0.5), (0.3, 0.2)] {
        let s = collision_scene(mu);
        let mut sp = collision::specimen(&s);
        sp.pos[0][1] -= 0.5 * b;
        sp.pos[1][1] += 0.5 * b;
        // centre distance 1.1 d at the start, whatever b
        sp.pos[1][0] = sp.pos[0][0] + (1.1f64 * 1.1 - b * b).sqrt();
        let dir = tempfile::tempdir().unwrap();
        let (_, y) = yade::run_collision(&s, YadeLaw::FrictVisco, &sp, dir.path()).unwrap();
        let engine = |s: &Scene| {
            let mut sim = granshear_engine::prepare::sim_from_specimen(s, &sp, mu, 1).unwrap();
            for _ in 0..collision::steps(s) {
                sim.step(false);
            }
            [0, 1].map(|i| {
                let (v, w) = (sim.st.vel[i], sim.st.omega[i]);
                [v[0], v[1], v[2], w[0], w[1], w[2]]
            })
        };
        let g = engine(&s);
        let mut stiffer = s.clone();
        stiffer.contact.kt_over_kn = Some(1.2 * s.derived().kt / s.contact.kn);
        let g2 = engine(&stiffer);
        eprintln!(
            "mu {mu} b {b}: sphere 0 yade v = ({:.6e}, {:.6e}) wz = {:.6e} | granshear v = ({:.6e}, {:.6e}) wz = {:.6e}",
            y[0][0], y[0][1], y[0][5], g[0][0], g[0][1], g[0][5]
        );
        let diff = |g: &[[f64; 6]; 2]| {
            let mut worst: f64 = 0.0;
            for i in 0..2 {
                for k in [0, 1, 5] {
                    worst = worst.max((y[i][k] - g[i][k]).abs() / collision::SPEED);
                }
            }
            worst
        };
        let (worst, stiff) = (diff(&g), diff(&g2));
        eprintln!("  largest difference {worst:.2e} of the approach speed (granshear with k_t x 1.2: {stiff:.2e})");
        all.push((mu, b, worst, stiff));
    }
    for (mu, b, worst, stiff) in all {
        assert!(worst < 5e-3, "mu {mu} b {b}: {worst:.2e}");
        if mu > 1.0 {
            assert!(stiff > 5e-3, "k_t x 1.2 not caught: {stiff:.2e}");
        }
    }
}

fn scene(name: &str) -> Scene {
    Scene::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/scenes")
            .join(name),
    )
    .unwrap()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// granshear and Yade with `law` on the same prepared specimens (springs cleared) of `seeds`
/// (the scene's seed when empty), compared as `granshear compare --a ... --b ...` does. Prints
/// the steady results, returns the comparison, the mean profile slope over the rate from
/// strain `from` on, and the Yade wall and CPU seconds per run.
fn granshear_vs_yade(
    s: &Scene,
    law: YadeLaw,
    seeds: &[u64],
    from: f64,
    dir: &Path,
) -> (granshear_compare::Comparison, f64, Vec<f64>) {
    use granshear_compare::{compare::compare_runs, CompareOptions, Tolerances};
    let seeds = if seeds.is_empty() {
        vec![s.seed]
    } else {
        seeds.to_vec()
    };
    let (mut a, mut b, mut slopes, mut walls) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for seed in seeds {
        let mut s = s.clone();
        s.seed = seed;
        let sp = granshear_peers::data::without_history(
            &granshear_engine::prepare(&s, 1, false).unwrap(),
        );
        let gdir = dir.join(format!("granshear-{seed}"));
        if !gdir.join("run.json").exists() {
            let (gs, gmeta) = granshear_engine::shear(&s, &sp, 1, false).unwrap();
            std::fs::create_dir_all(&gdir).unwrap();
            granshear_series::write_series(&gdir.join("series.csv"), &gs).unwrap();
            granshear_series::write_meta(&gdir.join("run.json"), &gmeta).unwrap();
        }
        let gs = granshear_series::read_run(&gdir).unwrap();
        let out = dir.join(format!("yade-{}-{seed}", law.name()));
        let r = yade::run(
            &s,
            law,
            &sp,
            "start: prepared specimen, springs cleared",
            &out,
            None,
        )
        .unwrap();
        assert!(r.meta.complete && r.meta.code_version.starts_with("2023"));
        let y = &r.output.samples;
        assert_eq!(y.len(), gs.samples.len(), "the same sampling grid");
        assert!(y.iter().zip(&gs.samples).all(|(p, q)| p.step == q.step));
        // the same start: step 0 sees the same contacts and kinetic stress, and (FrictVisco) the
        // same contact stress up to its overlap-scaled normal dashpot (at rest only the contacts
        // across the boundary have a normal velocity, the image's; their dashpot is larger by
        // overlap / d < 1 %: measured 2e-6 to 2e-5 of p)
        assert_eq!(y[0].z, gs.samples[0].z);
        assert!((y[0].temp / gs.samples[0].temp - 1.0).abs() < 1e-9);
        if law == YadeLaw::FrictVisco {
            let (p, q) = (y[0].p, gs.samples[0].p);
            eprintln!(
                "seed {seed}: p(0) yade {p:.12e} granshear {q:.12e} ({:+.1e})",
                p / q - 1.0
            );
            assert!((p / q - 1.0).abs() < 1e-4, "p(0) {p} vs {q}");
        }
        let sl: Vec<f64> = r
            .output
            .slope
            .iter()
            .zip(y)
            .filter(|(_, q)| q.strain >= from)
            .map(|(v, _)| *v)
            .collect();
        slopes.push(mean(&sl));
        walls.push(r.meta.wall_time_s);
        a.push(gs);
        b.push(granshear_series::read_run(&out).unwrap());
    }
    let c = compare_runs(
        &a,
        &b,
        &Tolerances::default(),
        &CompareOptions {
            label_a: "granshear".into(),
            label_b: format!("yade-{}", law.name()),
            ..CompareOptions::default()
        },
    )
    .unwrap();
    eprintln!(
        "{} granshear vs yade-{}: {} seed(s), yade wall per run {:?} s, profile slope / rate (strain >= {from}) {:?}, verdict {:?}",
        s.name,
        law.name(),
        a.len(),
        walls.iter().map(|w| (w * 10.0).round() / 10.0).collect::<Vec<_>>(),
        slopes.iter().map(|w| (w * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
        c.verdict
    );
    for q in &c.steady {
        if let (Some(x), Some(z)) = (q.a, q.b) {
            eprintln!(
                "  {:12} granshear {:.4e} +- {:.1e} | yade {:.4e} +- {:.1e} | rel diff {:+.3} | {:?}",
                q.quantity, x.mean, x.se, z.mean, z.se, q.rel_diff, q.verdict
            );
        }
    }
    (c, mean(&slopes), walls)
}

/// By hand: `GRANSHEAR_YADE_SCENE=FILE GRANSHEAR_YADE_SEEDS=1,2,3 GRANSHEAR_YADE_LAW=viscel`
/// (law default frictvisco; run directories kept under GRANSHEAR_YADE_DIR, default a temporary one).
#[test]
#[ignore]
fn yade_study() {
    let Some(f) = std::env::var_os("GRANSHEAR_YADE_SCENE") else {
        return;
    };
    let s = Scene::load(Path::new(&f)).unwrap();
    let seeds: Vec<u64> = std::env::var("GRANSHEAR_YADE_SEEDS")
        .map(|v| v.split(',').map(|x| x.trim().parse().unwrap()).collect())
        .unwrap_or_default();
    let law = match std::env::var("GRANSHEAR_YADE_LAW").as_deref() {
        Ok("viscel") => YadeLaw::ViscEl,
        _ => YadeLaw::FrictVisco,
    };
    let tmp = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("GRANSHEAR_YADE_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| tmp.path().to_path_buf());
    let (c, _, _) = granshear_vs_yade(&s, law, &seeds, 0.3, &dir);
    eprintln!("{}", c.render_text());
}

/// The harness catches a real bug in a real code. `Law2_ScGeom_ViscElPhys_Basic` adds the
/// periodic image's velocity with the wrong sign in a sheared cell: contacts across the z
/// boundary feel a spurious relative velocity of about 2 rate L, a shear band forms there and
/// the flow inside the cell is no longer affine. Sheared from the same prepared specimens
/// (N = 256, nu = 0.60, rate 1e-2, strain 1), with the tangential dashpot off in granshear and
/// Yade, the comparator must say that granshear and Yade-ViscEl differ (one seed is enough:
/// p*, T* and mu_eff are off by 60-70 %), and must not say it of granshear and Yade-FrictVisco
/// on four seeds, where T* and mu_eff come out equivalent and Z and p* within 2 % and 8 % but
/// inconclusive (four seeds to strain 1 are too few for their margins; the by-hand
/// `yade_study` on eight seeds to strain 1.5 is in PEERS.md). The velocity profile inside
/// Yade's cell (slope of v_x(z) over the rate) shows why: about 0.9-1 with FrictVisco, about
/// 0.36 with ViscEl.
#[test]
fn yade_viscel_periodic_bug_is_caught() {
    if !granshear_peers::run::available_or_skip(Code::Yade) {
        return;
    }
    use granshear_compare::Verdict;
    let s = scene("yade_le256.toml");
    let dir = tempfile::tempdir().unwrap();
    let t = std::time::Instant::now();
    let (ve, ve_slope, _) = granshear_vs_yade(&s, YadeLaw::ViscEl, &[1], 0.3, dir.path());
    let (fv, fv_slope, _) =
        granshear_vs_yade(&s, YadeLaw::FrictVisco, &[1, 2, 3, 4], 0.3, dir.path());
    eprintln!(
        "{:.1} s wall for the five Yade runs and four granshear preparations and runs",
        t.elapsed().as_secs_f64()
    );
    assert_eq!(ve.verdict, Verdict::Differ, "ViscEl:\n{}", ve.render_text());
    for q in ["p", "T", "mu_eff"] {
        assert_eq!(
            ve.steady_verdict(q),
            Some(Verdict::Differ),
            "ViscEl {q}:\n{}",
            ve.render_text()
        );
    }
    assert!(ve_slope < 0.6, "ViscEl profile slope {ve_slope}");
    assert_ne!(
        fv.verdict,
        Verdict::Differ,
        "FrictVisco:\n{}",
        fv.render_text()
    );
    for q in ["Z", "p", "T", "mu_eff"] {
        assert_ne!(
            fv.steady_verdict(q),
            Some(Verdict::Differ),
            "FrictVisco {q}:\n{}",
            fv.render_text()
        );
    }
    for q in ["T", "mu_eff"] {
        assert_eq!(
            fv.steady_verdict(q),
            Some(Verdict::Agree),
            "FrictVisco {q}:\n{}",
            fv.render_text()
        );
    }
    assert!(fv_slope > 0.85, "FrictVisco profile slope {fv_slope}");
}
