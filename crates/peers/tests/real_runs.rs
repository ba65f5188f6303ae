//! Tests that drive the real programs. Under CI (env CI set) a missing program fails the test;
//! elsewhere it skips with a message. Each test stays well under 20 s in release.

use granshear_peers::{collision, Code};
use granshear_scene::Scene;

use granshear_peers::run::available_or_skip as have;

fn collision_scene(sliding: &str) -> Scene {
    let text = format!(
        r#"
name = "two-spheres"
[particles]
count = 500
[contact]
sliding = "{sliding}"
[preparation]
nu0 = 0.5
mu0 = 0.0
nu = 0.6
[shear]
rate = 1e-3
strain = 0.1
driver = "walls"
wall_exclusion = 0.5
"#
    );
    Scene::from_toml_str(&text, "two-spheres.toml").unwrap()
}

/// The collision in the granshear engine, measured as the peers' runs are.
fn granshear_collision(s: &Scene) -> collision::Collision {
    let sp = collision::specimen(s);
    let mut sim = granshear_engine::prepare::sim_from_specimen(s, &sp, s.contact.mu, 1).unwrap();
    collision::measure_in_process(s, |k| {
        if k > 0 {
            sim.step(false);
        }
        let (p, v) = (&sim.st.pos, &sim.st.vel);
        Ok(([p[0][0], p[1][0]], [v[0][0], v[1][0]]))
    })
    .unwrap()
}

fn check_collision(code: Code, sliding: &str) {
    if !have(code) {
        return;
    }
    let s = collision_scene(sliding);
    let dir = tempfile::tempdir().unwrap();
    let c = collision::run(&s, code, dir.path()).unwrap();
    let tc = s.derived().tc;
    let g = granshear_collision(&s);
    eprintln!(
        "granshear: e = {:.6} (rel err {:+.3} %), tc = {:.6} (rel err {:+.3} %)",
        g.e,
        100.0 * (g.e / 0.7 - 1.0),
        g.tc,
        100.0 * (g.tc / tc - 1.0)
    );
    eprintln!(
        "{code} vs granshear: e differs by {:.2e}, tc by {:.2e} (relative)",
        c.e / g.e - 1.0,
        c.tc / g.tc - 1.0
    );
    assert!(
        (c.e / g.e - 1.0).abs() < 0.005,
        "{code} e {} vs granshear {}",
        c.e,
        g.e
    );
    assert!(
        (c.tc / g.tc - 1.0).abs() < 0.005,
        "{code} tc {} vs granshear {}",
        c.tc,
        g.tc
    );
    eprintln!(
        "{code}: e = {:.6} (rel err {:+.3} %), tc = {:.6} vs analytic {tc:.6} (rel err {:+.3} %), {} contact steps",
        c.e,
        100.0 * (c.e / 0.7 - 1.0),
        c.tc,
        100.0 * (c.tc / tc - 1.0),
        c.contact_steps
    );
    assert!((c.e / 0.7 - 1.0).abs() < 0.005, "{code}: e = {}", c.e);
    assert!((c.tc / tc - 1.0).abs() < 0.005, "{code}: tc = {}", c.tc);
    // A wrong damping convention (absolute given where per-meff is expected) would give
    // e = restitution_for_dashpot(meff, 1, 0.11544 * pi/12) = 0.91: far outside the band.
}

#[test]
fn lammps_two_sphere_collision_matches_analytic() {
    check_collision(Code::Lammps, "spring-and-dashpot");
}

#[test]
fn liggghts_two_sphere_collision_matches_analytic() {
    check_collision(Code::Liggghts, "spring-only");
}

fn shear_scene(
    count: usize,
    nu: f64,
    driver: &str,
    sliding: &str,
    rate: f64,
    strain: f64,
) -> Scene {
    let text = format!(
        r#"
name = "lattice-{driver}"
[particles]
count = {count}
[contact]
sliding = "{sliding}"
[preparation]
nu0 = {nu}
mu0 = 0.0
nu = {nu}
[shear]
rate = {rate}
strain = {strain}
driver = "{driver}"
wall_exclusion = 1.0
"#
    );
    Scene::from_toml_str(&text, "lattice.toml").unwrap()
}

/// Kinetic pressure about u(z) = rate (z - L/2) of particles with zlo < z < zhi over volume v.
fn kinetic_pressure(
    s: &granshear_series::Specimen,
    rate: f64,
    zlo: f64,
    zhi: f64,
    v: f64,
) -> (f64, f64) {
    let mut sum = 0.0;
    let mut n = 0usize;
    for i in 0..s.len() {
        let z = s.pos[i][2];
        if z > zlo && z < zhi {
            let ux = s.vel[i][0] - rate * (z - 0.5 * s.lz);
            let u2 = ux * ux + s.vel[i][1].powi(2) + s.vel[i][2].powi(2);
            sum += s.mass[i] * u2;
            n += 1;
        }
    }
    (sum / (3.0 * v), n as f64)
}

fn run_lattice(
    code: Code,
    driver: &str,
    sliding: &str,
) -> Option<(
    Scene,
    granshear_series::Specimen,
    Vec<granshear_series::Sample>,
    granshear_series::RunMeta,
)> {
    if !have(code) {
        return None;
    }
    let k = if driver == "walls" { 12 } else { 8 };
    let s = shear_scene(k * k * k, 0.45, driver, sliding, 1e-2, 0.2);
    let sp = granshear_peers::specimens::jittered_lattice(&s, k, 0.45, 0.8, 0.02, 7);
    let dir = tempfile::tempdir().unwrap();
    let dir = if std::env::var_os("GRANSHEAR_KEEP").is_some() {
        Box::leak(Box::new(dir)).path().to_path_buf()
    } else {
        dir.path().to_path_buf()
    };
    eprintln!("run dir {}", dir.display());
    let spec_path = dir.join("specimen.json");
    sp.write(&spec_path).unwrap();
    let out = dir.join("run");
    let opts = granshear_peers::ExternalOptions {
        from: granshear_peers::StartFrom::Specimen(spec_path),
        progress: false,
        // more than one thread is asked for: the peer runs serially and says so
        threads: Some(2),
        timeout: None,
        ranks: 1,
    };
    let meta = granshear_peers::run_external(&s, code, &out, &opts).unwrap();
    assert_eq!(meta.threads, 1);
    assert!(meta
        .notes
        .iter()
        .any(|n| n.contains("2 threads were requested")));
    let run = granshear_series::read_run(&out).unwrap();
    let back = run.meta.unwrap();
    assert_eq!(
        (back.code.as_str(), back.steps, back.complete),
        (meta.code.as_str(), meta.steps, meta.complete)
    );
    Some((s, sp, run.samples, meta))
}

#[test]
fn lammps_lees_edwards_shear_from_specimen() {
    let Some((s, sp, samples, meta)) =
        run_lattice(Code::Lammps, "lees-edwards", "spring-and-dashpot")
    else {
        return;
    };
    let der = s.derived();
    assert!(meta.complete && meta.code == "lammps" && meta.code_version.contains("2021"));
    assert_eq!(meta.steps, der.shear_steps);
    let extra = u64::from(der.shear_steps % der.sample_every != 0);
    assert_eq!(
        samples.len() as u64,
        der.shear_steps / der.sample_every + 1 + extra
    );
    let l = sp.lz;
    // Step 0: no contacts, the pressure is the kinetic one about u(z), computed here from the
    // specimen itself: checks the streaming-profile subtraction and the volume.
    let (pk, _) = kinetic_pressure(&sp, s.shear.rate, -1.0, l + 1.0, l * l * l);
    let s0 = samples[0];
    assert_eq!(s0.z, 0.0);
    assert!((s0.p / pk - 1.0).abs() < 1e-9, "p(0) = {} vs {pk}", s0.p);
    assert!(
        (s0.temp - pk * l * l * l / (sp.len() as f64 * std::f64::consts::PI / 6.0)).abs() < 1e-12
    );
    // Then collisions happen: contacts appear and the strain is rate * t.
    let last = samples.last().unwrap();
    assert!((last.strain - s.shear.rate * last.t).abs() < 1e-12);
    assert!(samples.iter().any(|x| x.z > 0.0));
    assert!(samples
        .iter()
        .all(|x| x.p.is_finite() && x.temp > 0.0 && x.max_overlap < 0.05));
    eprintln!(
        "lammps LE: {} samples, Z(end) = {:.3}, p(end) = {:.3e}, {:.0} steps/s",
        samples.len(),
        last.z,
        last.p,
        meta.steps_per_s
    );
}

#[test]
fn liggghts_walls_shear_from_specimen() {
    let Some((s, sp, samples, meta)) = run_lattice(Code::Liggghts, "walls", "spring-only") else {
        return;
    };
    let der = s.derived();
    assert!(
        meta.complete && meta.code == "liggghts" && meta.code_version == "LIGGGHTS-PUBLIC 3.8.0"
    );
    let extra = u64::from(der.shear_steps % der.sample_every != 0);
    assert_eq!(
        samples.len() as u64,
        der.shear_steps / der.sample_every + 1 + extra
    );
    let g = granshear_peers::deck::wall_geometry(&s);
    let (pk, nreg) = kinetic_pressure(&sp, s.shear.rate, g.zlo, g.zhi, g.volume);
    let s0 = samples[0];
    assert_eq!(s0.z, 0.0);
    assert!(
        (s0.p / pk - 1.0).abs() < 1e-9,
        "p(0) = {} vs {pk} ({nreg} in region)",
        s0.p
    );
    assert!(samples.iter().any(|x| x.z > 0.0));
    assert!(samples
        .iter()
        .all(|x| x.max_overlap >= 0.0 && x.max_overlap < 0.05));
    assert_eq!(samples[0].max_overlap, 0.0); // the lattice starts without contacts
    assert!(samples.iter().any(|x| x.max_overlap > 0.0));
    // the contact dump and its per-atom velocities (the step's forces rebuilt) read back: every
    // frame with contacts in the region has a ratio and a sliding share
    let every = granshear_peers::deck::LIGGGHTS_CONTACTS_EVERY * der.sample_every;
    let framed: Vec<_> = samples.iter().filter(|x| x.step % every == 0).collect();
    assert!(framed.iter().any(|x| x.contacts > 0.0));
    for x in framed.iter().filter(|x| x.contacts > 0.0) {
        assert!(
            x.ft_fn.is_finite() && x.ft_fn >= 0.0 && (0.0..=1.0).contains(&x.sliding),
            "step {}: ft_fn {} sliding {}",
            x.step,
            x.ft_fn,
            x.sliding
        );
    }
    let last = samples.last().unwrap();
    eprintln!(
        "liggghts walls: {} samples, Z(end) = {:.3}, p(end) = {:.3e}, {:.0} steps/s",
        samples.len(),
        last.z,
        last.p,
        meta.steps_per_s
    );
}

/// The whole preparation inside the peer (gas mode): compression by affine box shrink, the
/// friction stage changes, the viscous relaxation loop, then shear. Short stages so it stays fast.
fn gas_mode(code: Code, driver: &str, sliding: &str) {
    if !have(code) {
        return;
    }
    let k = if driver == "walls" { 12 } else { 8 };
    let text = format!(
        r#"
name = "gas-mode"
[particles]
count = {n}
[contact]
sliding = "{sliding}"
[preparation]
nu0 = 0.45
mu0 = 0.5
nu = 0.6
gas_time = 20.0
compression_time = 200.0
background_damping = 0.5
ke_threshold = 1e-9
max_relax_time = 100.0
[shear]
rate = 1e-2
strain = 0.05
driver = "{driver}"
wall_exclusion = 1.0
"#,
        n = k * k * k
    );
    let s = Scene::from_toml_str(&text, "gas.toml").unwrap();
    let gas = granshear_peers::specimens::jittered_lattice(&s, k, 0.45, 0.8, 0.02, 3);
    let deck = granshear_peers::generate(&s, code, granshear_peers::Start::Gas(&gas)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let meta = granshear_peers::run::run_deck(&s, code, &deck, "test gas", dir.path(), false, None)
        .unwrap();
    let run = granshear_series::read_run(dir.path()).unwrap();
    let first = run.samples[0];
    // Compressed from 0.45 to 0.60 with friction: a contact network and a positive pressure.
    eprintln!(
        "{code} gas mode ({driver}): Z(0) = {:.3}, p(0) = {:.3e}, {} samples",
        first.z,
        first.p,
        run.samples.len()
    );
    assert!(meta.complete);
    assert!(
        first.z > 1.0 && first.p > 0.0,
        "Z(0) {} p(0) {}",
        first.z,
        first.p
    );
}

/// The deck with its parameter block substituted by hand (every `${NAME}` of an index variable
/// replaced by its text, the block removed): the numbers written in.
fn literal_deck(input: &str) -> String {
    let mut vars: Vec<(String, String)> = Vec::new();
    let mut out = String::new();
    for l in input.lines() {
        let toks: Vec<&str> = l.split_whitespace().collect();
        if toks.len() >= 4 && toks[0] == "variable" && toks[2] == "index" {
            vars.push((toks[1].to_string(), toks[3].to_string()));
            continue;
        }
        let mut l = l.to_string();
        for (k, v) in &vars {
            l = l.replace(&format!("${{{k}}}"), v);
        }
        out.push_str(&l);
        out.push('\n');
    }
    assert!(vars.len() >= 9, "{vars:?}");
    out
}

/// The thermo rows of a log (preparation and shear), the numbers as printed.
fn thermo_rows(log: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(log)
        .unwrap()
        .lines()
        .filter(|l| {
            let t: Vec<&str> = l.split_whitespace().collect();
            t.len() > 5 && t.iter().all(|x| x.parse::<f64>().is_ok())
        })
        .map(str::to_string)
        .collect()
}

/// A generated deck (parameters as index variables) and the same deck with the numbers written
/// in run to bit-identical thermo, preparation and shear: index variables substitute text.
fn parameter_block_is_verbatim(code: Code, driver: &str, sliding: &str) {
    if !have(code) {
        return;
    }
    let k = 8;
    let text = format!(
        "name = \"params\"\n[particles]\ncount = {}\n[contact]\nsliding = \"{sliding}\"\n[preparation]\nnu0 = 0.45\nmu0 = 0.5\nnu = 0.55\ngas_time = 5.0\ncompression_time = 30.0\nmax_relax_time = 10.0\n[shear]\nrate = 1e-2\nstrain = 0.03\ndriver = \"{driver}\"\nwall_thickness = 1.0\nwall_exclusion = 0.5\n",
        k * k * k
    );
    let s = Scene::from_toml_str(&text, "params.toml").unwrap();
    let gas = granshear_peers::specimens::jittered_lattice(&s, k, 0.45, 0.8, 0.02, 5);
    let deck = granshear_peers::generate(&s, code, granshear_peers::Start::Gas(&gas)).unwrap();
    let mut literal = deck.clone();
    literal.input = literal_deck(&deck.input);
    assert!(!literal.input.contains("${kn}") && deck.input.contains("${kn}"));
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("vars"), dir.path().join("literal"));
    for (d, dk) in [(&a, &deck), (&b, &literal)] {
        granshear_peers::run::run_deck(&s, code, dk, "test", d, false, None).unwrap();
    }
    let (ra, rb) = (
        thermo_rows(&a.join(code.log_name())),
        thermo_rows(&b.join(code.log_name())),
    );
    eprintln!("{code} {driver}: {} thermo rows each", ra.len());
    assert!(ra.len() > 8);
    assert_eq!(ra, rb);
    assert_eq!(
        std::fs::read(a.join("series.csv")).unwrap(),
        std::fs::read(b.join("series.csv")).unwrap()
    );
}

#[test]
fn lammps_parameter_block_is_verbatim() {
    parameter_block_is_verbatim(Code::Lammps, "lees-edwards", "spring-and-dashpot");
}

#[test]
fn liggghts_parameter_block_is_verbatim() {
    parameter_block_is_verbatim(Code::Liggghts, "walls", "spring-only");
}

#[test]
fn lammps_gas_mode_runs_the_preparation() {
    gas_mode(Code::Lammps, "lees-edwards", "spring-and-dashpot");
}

#[test]
fn liggghts_gas_mode_runs_the_preparation() {
    gas_mode(Code::Liggghts, "walls", "spring-only");
}

/// Oblique frictional impact (impact parameter 0.5 d, friction on): final velocities and spins in
/// LAMMPS against granshear. Checks the tangential law (spring with history, dashpot, cap) beyond
/// the head-on case.
#[test]
fn lammps_oblique_frictional_impact_matches_granshear() {
    if !have(Code::Lammps) {
        return;
    }
    for (mu, b) in [(0.3, 0.5), (10.0, 0.5), (0.3, 0.2)] {
        let mut s = collision_scene("spring-and-dashpot");
        s.contact.mu = mu;
        let mut sp = granshear_peers::specimens::two_spheres(&s, 10.0, 0.1, 0.01);
        sp.pos[0][1] -= 0.5 * b;
        sp.pos[1][1] += 0.5 * b;
        // centre distance 1.1 d at the start, whatever b
        sp.pos[1][0] = sp.pos[0][0] + (1.1f64 * 1.1 - b * b).sqrt();
        let dir = tempfile::tempdir().unwrap();
        let data = granshear_peers::data::data_file(
            &s,
            &sp,
            granshear_peers::data::BoxShape::Orthogonal,
            "oblique",
        );
        std::fs::write(dir.path().join("data.granshear"), data).unwrap();
        let mut script = collision::script(&s, Code::Lammps).unwrap();
        script.push_str("write_dump all custom final.txt id vx vy vz omegax omegay omegaz modify format float %.17g\n");
        std::fs::write(dir.path().join("in.granshear"), script).unwrap();
        let st =
            std::process::Command::new(granshear_peers::run::find_program(Code::Lammps).unwrap())
                .current_dir(dir.path())
                .args([
                    "-in",
                    "in.granshear",
                    "-log",
                    "log.lammps",
                    "-screen",
                    "none",
                ])
                .status()
                .unwrap();
        assert!(st.success());
        let text = std::fs::read_to_string(dir.path().join("final.txt")).unwrap();
        let mut lmp = [[0.0f64; 6]; 2];
        for l in text.lines().skip(9) {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            lmp[v[0] as usize - 1].copy_from_slice(&v[1..7]);
        }
        let mut sim = granshear_engine::prepare::sim_from_specimen(&s, &sp, mu, 1).unwrap();
        for _ in 0..collision::steps(&s) {
            sim.step(false);
        }
        let gs = [0, 1].map(|i| {
            let v = sim.st.vel[i];
            let w = sim.st.omega[i];
            [v[0], v[1], v[2], w[0], w[1], w[2]]
        });
        eprintln!("mu {mu} b {b}: sphere 0 lammps v = ({:.6e}, {:.6e}) wz = {:.6e} | granshear v = ({:.6e}, {:.6e}) wz = {:.6e}", lmp[0][0], lmp[0][1], lmp[0][5], gs[0][0], gs[0][1], gs[0][5]);
        for i in 0..2 {
            for k in [0, 1, 5] {
                let scale = 0.01;
                assert!(
                    (lmp[i][k] - gs[i][k]).abs() < 1e-3 * scale,
                    "mu {mu} b {b} sphere {i} component {k}: lammps {} granshear {}",
                    lmp[i][k],
                    gs[i][k]
                );
            }
        }
    }
}

#[test]
fn lammps_walls_shear_from_specimen() {
    let Some((s, sp, samples, meta)) = run_lattice(Code::Lammps, "walls", "spring-and-dashpot")
    else {
        return;
    };
    assert!(meta.complete && meta.driver == "walls");
    let g = granshear_peers::deck::wall_geometry(&s);
    let (pk, _) = kinetic_pressure(&sp, s.shear.rate, g.zlo, g.zhi, g.volume);
    assert!(
        (samples[0].p / pk - 1.0).abs() < 1e-9,
        "p(0) = {} vs {pk}",
        samples[0].p
    );
    assert!(samples.iter().any(|x| x.z > 0.0));
}

/// A program that crashes half way: the partial series is kept, marked incomplete, and the error
/// names the log file and line. The "program" is a script that prints a log cut in the middle of
/// the shear run and exits with status 1.
#[test]
fn crashed_run_keeps_the_partial_series() {
    let s = shear_scene(512, 0.45, "lees-edwards", "spring-and-dashpot", 1e-2, 0.05);
    let sp = granshear_peers::specimens::jittered_lattice(&s, 8, 0.45, 0.8, 0.02, 7);
    let dir = tempfile::tempdir().unwrap();
    let fake = dir.path().join("fake-lmp");
    let log = "LAMMPS (29 Sep 2021 - Update 2)\nGRANSHEAR_SHEAR_BEGIN\nStep v_Z v_C v_p v_T v_sxx v_syy v_szz v_sxy v_sxz v_syz v_ekin v_ovl v_kep\n0 0 0 1e-5 1e-5 1e-5 1e-5 1e-5 0 0 0 1e-5 0 1e-5\n3 0.1 25 1e-5 1e-5 1e-5 1e-5 1e-5 0 0 0 1e-5 0 1e-5\nERROR: Lost atoms: original 512 current 511 (src/thermo.cpp:481)\n";
    std::fs::write(dir.path().join("log.txt"), log).unwrap();
    std::fs::write(
        &fake,
        format!(
            "#!/bin/sh\ncp {} log.lammps\nexit 1\n",
            dir.path().join("log.txt").display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let deck =
        granshear_peers::generate(&s, Code::Lammps, granshear_peers::Start::Specimen(&sp)).unwrap();
    let out = dir.path().join("run");
    let err = granshear_peers::run::run_deck_with(
        &fake,
        &s,
        Code::Lammps,
        &deck,
        "test",
        &out,
        false,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("log.lammps:6") && err.contains("Lost atoms"),
        "{err}"
    );
    let run = granshear_series::read_run(&out).unwrap();
    assert_eq!(run.samples.len(), 2);
    let meta = run.meta.unwrap();
    assert!(!meta.complete);
    assert!(meta
        .notes
        .iter()
        .any(|n| n.contains("incomplete") && n.contains("Lost atoms")));
}

/// Final state (vx, vy, wz of sphere 1) of an oblique impact run from `script` in `code`.
fn oblique_final(code: Code, s: &Scene, script: &str) -> [f64; 3] {
    let mut sp = granshear_peers::specimens::two_spheres(s, 10.0, 0.1, 0.01);
    sp.pos[0][1] -= 0.25;
    sp.pos[1][1] += 0.25;
    sp.pos[1][0] = sp.pos[0][0] + (1.1f64 * 1.1 - 0.25).sqrt();
    let dir = tempfile::tempdir().unwrap();
    let data = granshear_peers::data::data_file(
        s,
        &sp,
        granshear_peers::data::BoxShape::Orthogonal,
        "oblique",
    );
    std::fs::write(dir.path().join("data.granshear"), data).unwrap();
    // the spin is read through a per-atom compute, which must be current at the last step:
    // it goes into the thermo output of the collision run
    let mut script = script.replace(
        "print \"GRANSHEAR_SHEAR_BEGIN\"",
        "compute gs_oz all property/atom omegaz\nvariable fw equal c_gs_oz[1]\nthermo_style custom step v_fw\nthermo_modify norm no format float %.17g\nprint \"GRANSHEAR_SHEAR_BEGIN\"",
    );
    script.push_str(
        "variable fx equal vx[1]\nvariable fy equal vy[1]\nprint \"FINAL ${fx} ${fy} ${fw}\"\n",
    );
    std::fs::write(dir.path().join("in.granshear"), script).unwrap();
    let prog = granshear_peers::run::find_program(code).unwrap();
    let st = std::process::Command::new(prog)
        .current_dir(dir.path())
        .args(["-in", "in.granshear", "-log", "log.txt", "-screen", "none"])
        .status()
        .unwrap();
    let log = std::fs::read_to_string(dir.path().join("log.txt")).unwrap();
    let err: Vec<&str> = log.lines().filter(|l| l.contains("ERROR")).collect();
    assert!(st.success(), "{code} failed: {err:?}");
    let line = log
        .lines()
        .find(|l| l.starts_with("FINAL "))
        .expect("FINAL line");
    let v: Vec<f64> = line
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    [v[0], v[1], v[2]]
}

/// The stage change of friction (re-issued pair style in LAMMPS, re-defined friction property in
/// LIGGGHTS) takes effect: a sliding impact after switching mu from 10 to 0.1 ends exactly as one
/// run with mu = 0.1 throughout, and differently from mu = 10.
#[test]
fn friction_stage_change_takes_effect() {
    for (code, sliding) in [
        (Code::Lammps, "spring-and-dashpot"),
        (Code::Liggghts, "spring-only"),
    ] {
        if !have(code) {
            continue;
        }
        let mut low = collision_scene(sliding);
        low.contact.mu = 0.1;
        let mut high = low.clone();
        high.contact.mu = 10.0;
        let direct = oblique_final(code, &low, &collision::script(&low, code).unwrap());
        let sticky = oblique_final(code, &high, &collision::script(&high, code).unwrap());
        let reissue = match code {
            // the low-friction contact law, its mu written out (the script's ${mu} is 10 here)
            Code::Lammps => collision::script(&low, code)
                .unwrap()
                .lines()
                .filter(|l| l.starts_with("pair_style") || l.starts_with("pair_coeff"))
                .map(|l| format!("{}\n", l.replace("${mu}", "0.1")))
                .collect::<String>(),
            Code::Liggghts => {
                "fix gs_mu all property/global coefficientFriction peratomtypepair 1 0.1\n"
                    .to_string()
            }
            other => unreachable!("{other} is not in this test"),
        };
        let switched = collision::script(&high, code).unwrap().replace(
            "print \"GRANSHEAR_SHEAR_BEGIN\"",
            &format!("run 0\n{reissue}print \"GRANSHEAR_SHEAR_BEGIN\""),
        );
        let changed = oblique_final(code, &high, &switched);
        eprintln!("{code}: mu 0.1 {direct:?} | mu 10 {sticky:?} | 10 -> 0.1 {changed:?}");
        for k in 0..3 {
            assert!(
                (changed[k] - direct[k]).abs() <= 1e-12 * direct[k].abs().max(1e-6),
                "{code} component {k}"
            );
        }
        assert!(
            (sticky[2] - direct[2]).abs() > 0.1 * direct[2].abs(),
            "{code}: mu should matter"
        );
        // granshear with the same sliding rule: LIGGGHTS checks the engine's spring-only rule,
        // LAMMPS its spring-and-dashpot rule, in a sliding impact.
        let mut sp = granshear_peers::specimens::two_spheres(&low, 10.0, 0.1, 0.01);
        sp.pos[0][1] -= 0.25;
        sp.pos[1][1] += 0.25;
        sp.pos[1][0] = sp.pos[0][0] + (1.1f64 * 1.1 - 0.25).sqrt();
        let mut sim = granshear_engine::prepare::sim_from_specimen(&low, &sp, 0.1, 1).unwrap();
        for _ in 0..collision::steps(&low) {
            sim.step(false);
        }
        let g = [sim.st.vel[0][0], sim.st.vel[0][1], sim.st.omega[0][2]];
        eprintln!("granshear ({sliding}): {g:?}");
        // LIGGGHTS takes the lever arm of the spin term and the torque as the contact radius
        // r - delta/2 (pair_gran surfacesIntersect: cri = radi - 0.5 deltan), LAMMPS and
        // granshear the radius: with overlaps of ~1e-3 d this moves the spin by ~0.5 %.
        let tol = match code {
            Code::Lammps => 1e-8,
            Code::Liggghts => 1e-2,
            other => unreachable!("{other} is not in this test"),
        };
        for k in 0..3 {
            let rel = (g[k] - direct[k]).abs() / direct[k].abs();
            eprintln!("{code} vs granshear, component {k}: relative difference {rel:.2e}");
            assert!(
                rel < tol,
                "{code} vs granshear component {k}: {} vs {}",
                direct[k],
                g[k]
            );
        }
    }
}

/// The stage change keeps the tangential springs of the contacts alive at that moment: the
/// sticking oblique impact split in the middle of the contact with the friction re-set there
/// ends bit-identical to the same split without the re-set (splitting a run alone moves the
/// result by ~1e-4: the set-up force evaluation of a run uses full-step velocities).
#[test]
fn friction_stage_change_and_contact_history() {
    for (code, sliding) in [
        (Code::Lammps, "spring-and-dashpot"),
        (Code::Liggghts, "spring-only"),
    ] {
        if !have(code) {
            continue;
        }
        let mut s = collision_scene(sliding);
        s.contact.mu = 10.0; // sticking: the spring carries the tangential force
        let whole = collision::script(&s, code).unwrap();
        let total = collision::steps(&s);
        // contact starts after ~ (1.1 - 1) / 0.02 t = 5 t* = 155 steps and lasts ~50 steps
        let split = 180;
        let reissue: String = match code {
            Code::Lammps => whole
                .lines()
                .filter(|l| l.starts_with("pair_style") || l.starts_with("pair_coeff"))
                .map(|l| format!("{l}\n"))
                .collect(),
            Code::Liggghts => {
                "fix gs_mu all property/global coefficientFriction peratomtypepair 1 10.0\n".into()
            }
            other => unreachable!("{other} is not in this test"),
        };
        let split_script = whole.replace(
            &format!("run {total}\n"),
            &format!("run {split}\n{reissue}run {}\n", total - split),
        );
        let plain_split = whole.replace(
            &format!("run {total}\n"),
            &format!("run {split}\nrun {}\n", total - split),
        );
        let a = oblique_final(code, &s, &whole);
        let b = oblique_final(code, &s, &split_script);
        let c = oblique_final(code, &s, &plain_split);
        let rel = ((a[2] - b[2]) / a[2]).abs();
        let rel_c = ((a[2] - c[2]) / a[2]).abs();
        eprintln!(
            "{code}: spin after the impact, uninterrupted {:.9e}, re-set mid-contact {:.9e} (relative {rel:.2e}), split without re-set {:.9e} (relative {rel_c:.2e})",
            a[2], b[2], c[2]
        );
        // Losing the spring of this sticking contact would change the spin by tens of percent.
        assert!(
            rel < 1e-3,
            "{code}: the stage change lost the tangential history"
        );
        assert_eq!(
            b, c,
            "{code}: re-setting the friction changed more than the friction"
        );
    }
}
