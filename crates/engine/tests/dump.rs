//! The run's LAMMPS dump is the sheared cell: a triclinic box whose xz tilt is the Lees-Edwards
//! offset, every particle inside it, and the coordination number recomputed from the dump (by
//! the triclinic minimum image here, by OVITO's own reader in the second test) equal to the
//! series' Z at every frame. Frames are streamed to a part file while the run goes on and
//! renamed when it ends.

use granshear_engine::dump::{tilt, DUMP_FILE, PART_FILE};
use granshear_engine::{run, run_resumable, CheckpointOptions, Resume, RunOptions, RunStatus};
use granshear_scene::Scene;
use std::collections::HashMap;
use std::path::Path;

fn deck(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../decks/small")
        .join(format!("{name}.toml"));
    Scene::load(&p).unwrap()
}

/// A dense frictional packing (N = 500, nu = 0.62) sheared to strain 0.7: the offset passes
/// L/2, where the tilt wraps.
fn sheared_packing() -> Scene {
    let mut sc = deck("small_packing_nu062_r1e-3");
    sc.preparation.compression_time = 200.0;
    sc.preparation.max_relax_time = 200.0;
    sc.shear.rate = 1e-2;
    sc.shear.strain = 0.7;
    sc.shear.window = 0.05;
    sc
}

struct Frame {
    step: u64,
    /// xlo_bound xhi_bound xy / ylo yhi xz / zlo zhi yz
    bounds: [[f64; 3]; 3],
    triclinic: bool,
    /// id, radius, position
    atoms: Vec<(u64, f64, [f64; 3])>,
}

fn parse(text: &str) -> Vec<Frame> {
    let mut lines = text.lines();
    let mut frames = Vec::new();
    while let Some(l) = lines.next() {
        assert_eq!(l, "ITEM: TIMESTEP");
        let step = lines.next().unwrap().parse().unwrap();
        assert_eq!(lines.next().unwrap(), "ITEM: NUMBER OF ATOMS");
        let n: usize = lines.next().unwrap().parse().unwrap();
        let head = lines.next().unwrap();
        assert!(head.starts_with("ITEM: BOX BOUNDS"), "{head}");
        let triclinic = head.starts_with("ITEM: BOX BOUNDS xy xz yz");
        let mut bounds = [[0.0; 3]; 3];
        for b in &mut bounds {
            let v: Vec<f64> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            assert_eq!(v.len(), if triclinic { 3 } else { 2 });
            b[..v.len()].copy_from_slice(&v);
        }
        assert_eq!(
            lines.next().unwrap(),
            "ITEM: ATOMS id type radius x y z vx vy vz omegax omegay omegaz"
        );
        let atoms = (0..n)
            .map(|_| {
                let v: Vec<f64> = lines
                    .next()
                    .unwrap()
                    .split_whitespace()
                    .map(|x| x.parse().unwrap())
                    .collect();
                assert_eq!(v.len(), 12);
                (v[0] as u64, v[2], [v[3], v[4], v[5]])
            })
            .collect();
        frames.push(Frame {
            step,
            bounds,
            triclinic,
            atoms,
        });
    }
    frames
}

/// The cell of a frame: edges lx, ly, lz and tilt xz (LAMMPS: xlo = xlo_bound - min(0, xz)).
fn cell(f: &Frame) -> (f64, f64, f64, f64) {
    let xz = if f.triclinic { f.bounds[1][2] } else { 0.0 };
    let xlo = f.bounds[0][0] - xz.min(0.0);
    let xhi = f.bounds[0][1] - xz.max(0.0);
    (
        xhi - xlo,
        f.bounds[1][1] - f.bounds[1][0],
        f.bounds[2][1] - f.bounds[2][0],
        xz,
    )
}

/// Mean coordination 2C/N of a frame: pairs closer than the sum of their radii under the
/// minimum image of the cell with tilt `xz` (image above displaced by xz along x).
fn coordination(f: &Frame, xz: f64) -> f64 {
    let (lx, ly, lz, _) = cell(f);
    let a = &f.atoms;
    let mut c = 0u64;
    for i in 0..a.len() {
        for j in i + 1..a.len() {
            let mut d = [
                a[j].2[0] - a[i].2[0],
                a[j].2[1] - a[i].2[1],
                a[j].2[2] - a[i].2[2],
            ];
            let iz = (d[2] / lz).round();
            d[2] -= iz * lz;
            d[0] -= iz * xz;
            d[0] -= (d[0] / lx).round() * lx;
            d[1] -= (d[1] / ly).round() * ly;
            let s = a[i].1 + a[j].1;
            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < s * s {
                c += 1;
            }
        }
    }
    2.0 * c as f64 / a.len() as f64
}

#[test]
fn dump_is_the_sheared_cell_and_its_contacts_are_the_series() {
    let sc = sheared_packing();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    run(
        &sc,
        &RunOptions {
            out: out.clone(),
            dump: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!out.join(PART_FILE).exists(), "the part file is renamed");
    let frames = parse(&std::fs::read_to_string(out.join(DUMP_FILE)).unwrap());
    let series = granshear_series::read_run(&out).unwrap().samples;
    let z_at: HashMap<u64, f64> = series.iter().map(|s| (s.step, s.z)).collect();
    let l = sc.derived().l;
    let d = sc.derived();
    assert!(frames.len() >= 14, "{} frames", frames.len());
    let mut tilt_matters = 0;
    for f in &frames {
        assert!(f.triclinic, "Lees-Edwards dumps a triclinic box");
        let (lx, ly, lz, xz) = cell(f);
        for e in [lx, ly, lz] {
            assert!((e - l).abs() < 1e-12 * l, "edge {e} vs L {l}");
        }
        // the tilt is the offset rate L t = strain L, reduced into [-L/2, L/2)
        let strain = d.rate * d.dt * f.step as f64;
        let want = tilt(strain * l, l);
        assert!(
            (xz - want).abs() < 1e-9 * l,
            "step {}: xz {xz} vs {want}",
            f.step
        );
        assert!((-0.5 * l..0.5 * l).contains(&xz));
        // every particle inside the parallelepiped
        for &(id, _, p) in &f.atoms {
            let lo = xz * p[2] / lz;
            assert!(
                (0.0..lz).contains(&p[2])
                    && (0.0..ly).contains(&p[1])
                    && p[0] >= lo - 1e-9
                    && p[0] < lo + lx + 1e-9,
                "step {}: atom {id} at {p:?} outside the cell",
                f.step
            );
        }
        let z = coordination(f, xz);
        let want = z_at[&f.step];
        assert!(
            (z - want).abs() < 1e-12,
            "step {}: Z from the dump {z} vs the series {want}",
            f.step
        );
        if (coordination(f, 0.0) - want).abs() > 1e-3 {
            tilt_matters += 1;
        }
    }
    // the test has teeth: read as an orthogonal box, the sheared frames give another Z
    assert!(
        tilt_matters >= frames.len() / 2,
        "{tilt_matters} of {} frames",
        frames.len()
    );
}

#[test]
fn dump_frames_are_streamed_and_a_resumed_run_writes_the_same_dump() {
    let mut sc = sheared_packing();
    sc.shear.strain = 0.35;
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let opts = |out: &Path| RunOptions {
        out: out.to_path_buf(),
        dump: true,
        ..Default::default()
    };
    run(&sc, &opts(&whole)).unwrap();
    let expect = std::fs::read_to_string(whole.join(DUMP_FILE)).unwrap();
    // frames every window: a whole number of samples
    let every = 10 * sc.derived().sample_every;
    let stop = 5 * every + every / 2;
    let cut = dir.path().join("cut");
    let mut ck = CheckpointOptions::disabled();
    ck.every_steps = Some(every);
    ck.stop_after = Some(stop);
    let st = run_resumable(&sc, &opts(&cut), &ck).unwrap();
    assert!(matches!(st, RunStatus::Stopped { .. }));
    // while the run is going (here: stopped), the frames made so far are in the part file
    assert!(!cut.join(DUMP_FILE).exists());
    let part = std::fs::read_to_string(cut.join(PART_FILE)).unwrap();
    let frames = parse(&part);
    assert_eq!(
        frames.iter().map(|f| f.step).collect::<Vec<_>>(),
        (0..=5).map(|k| k * every).collect::<Vec<_>>()
    );
    assert!(expect.starts_with(&part));
    ck.stop_after = None;
    ck.resume = Resume::Require;
    let st = run_resumable(&sc, &opts(&cut), &ck).unwrap();
    assert!(matches!(
        st,
        RunStatus::Complete {
            resumed_from: Some(_),
            ..
        }
    ));
    assert!(!cut.join(PART_FILE).exists());
    assert_eq!(
        std::fs::read_to_string(cut.join(DUMP_FILE)).unwrap(),
        expect
    );
}

/// OVITO's Python module reads the dump (its own LAMMPS reader and cell) and its coordination
/// analysis with cutoff d gives the series' Z at every frame. Needs `python3 -c "import ovito"`
/// (`pip install ovito`, as .ci/run does); skipped without it, except under CI.
#[test]
fn ovito_reads_the_dump_and_finds_the_series_coordination() {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import ovito"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have OVITO's Python module (pip install ovito)"
        );
        eprintln!("skipped: python3 cannot import ovito");
        return;
    }
    let sc = sheared_packing();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    run(
        &sc,
        &RunOptions {
            out: out.clone(),
            dump: true,
            ..Default::default()
        },
    )
    .unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/ovito_coordination.py");
    let o = std::process::Command::new("python3")
        .arg(&script)
        .arg(out.join(DUMP_FILE))
        .arg(sc.particles.diameter.to_string())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let series = granshear_series::read_run(&out).unwrap().samples;
    let z_at: HashMap<u64, f64> = series.iter().map(|s| (s.step, s.z)).collect();
    let text = String::from_utf8(o.stdout).unwrap();
    let mut n = 0;
    for line in text.lines() {
        let v: Vec<&str> = line.split_whitespace().collect();
        let step: u64 = v[0].parse().unwrap();
        let z: f64 = v[1].parse().unwrap();
        let xz: f64 = v[3].parse().unwrap();
        eprintln!(
            "step {step}: OVITO Z {z:.6}, series Z {:.6}, xz {xz:.4}",
            z_at[&step]
        );
        assert!(
            (z - z_at[&step]).abs() < 1e-9,
            "step {step}: OVITO {z} vs series {}",
            z_at[&step]
        );
        n += 1;
    }
    assert!(n >= 14, "{n} frames");
}
