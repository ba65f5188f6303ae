//! By hand (`cargo test -p granshear-peers --release --test throughput -- --ignored --nocapture`):
//! steps per second of granshear, LAMMPS and LIGGGHTS on the same prepared specimen (N = 2000,
//! nu = 0.60, mu = 0.3), measured in one run, one core each, one after the other. LIGGGHTS cannot
//! tilt a box, so the walls driver is timed for all three; Lees-Edwards for granshear and LAMMPS.
//! LIGGGHTS needs the spring-only sliding rule and LAMMPS the spring-and-dashpot one: the two
//! walls scenes differ in that rule only, which does not change the cost of a step.

use granshear_peers::{Code, ExternalOptions, StartFrom};
use granshear_scene::{Driver, Scene, SlidingRule};
use std::path::Path;

#[test]
#[ignore]
fn throughput_same_specimen() {
    let base =
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/thr2000.toml"))
            .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let t = std::time::Instant::now();
    let sp = granshear_peers::data::without_history(
        &granshear_engine::prepare(&base, 1, false).unwrap(),
    );
    eprintln!(
        "prepared N = {} in {:.1} s (Z0 = {:.3})",
        sp.len(),
        t.elapsed().as_secs_f64(),
        sp.z0
    );
    let spec = dir.path().join("specimen.json");
    sp.write(&spec).unwrap();
    let mut walls = base.clone();
    walls.shear.driver = Driver::Walls;
    let mut walls_so = walls.clone();
    walls_so.contact.sliding = SlidingRule::SpringOnly;
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    eprintln!("load before: {}", load.trim());
    let mut rows = Vec::new();
    for (label, scene, code) in [
        ("lees-edwards", &base, None),
        ("lees-edwards", &base, Some(Code::Lammps)),
        ("walls", &walls, None),
        ("walls", &walls, Some(Code::Lammps)),
        ("walls spring-only", &walls_so, None),
        ("walls spring-only", &walls_so, Some(Code::Liggghts)),
    ] {
        let (name, sps, steps) = match code {
            None => {
                let (_, m) = granshear_engine::shear(scene, &sp, 1, false).unwrap();
                ("granshear".to_string(), m.steps_per_s, m.steps)
            }
            Some(c) => {
                if !granshear_peers::run::available(c) {
                    eprintln!("skipping {c}: not installed");
                    continue;
                }
                let opts = ExternalOptions {
                    from: StartFrom::Specimen(spec.clone()),
                    progress: false,
                    threads: None,
                    timeout: None,
                    ranks: 1,
                };
                let m = granshear_peers::run_external(
                    scene,
                    c,
                    &dir.path().join(format!("{c}-{}", rows.len())),
                    &opts,
                )
                .unwrap();
                (format!("{} {}", c, m.code_version), m.steps_per_s, m.steps)
            }
        };
        eprintln!("{label:>18} | {name:<32} | {steps} steps | {sps:8.0} steps/s | {:.3e} particle-steps/s", sps * sp.len() as f64);
        rows.push((label, name, sps));
    }
    eprintln!(
        "load after: {}",
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    for w in rows.chunks(2) {
        if let [a, b] = w {
            eprintln!("{}: granshear / {} = {:.2}", a.0, b.1, a.2 / b.2);
        }
    }
}
