//! By hand: regenerate the small reference series of real peer runs in `reference/peers/`
//! (`cargo test -p granshear-peers --release --test reference -- --ignored --nocapture`).
//! Each directory holds the scene, the generated input script, the parsed series.csv and
//! run.json, and a README with the provenance. The data file (positions) is not kept: it is
//! regenerated from the scene by `granshear prepare` (deterministic for a thread count).
//! Normal test runs check that the committed references still parse and are complete.

use granshear_peers::{Code, ExternalOptions, StartFrom};
use granshear_scene::Scene;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const REFS: [(&str, &str, Code); 2] = [
    ("lammps_le500", "le500.toml", Code::Lammps),
    ("liggghts_walls1000", "walls1000.toml", Code::Liggghts),
];

#[test]
#[ignore]
fn write_reference_series() {
    for (name, scene_file, code) in REFS {
        let scene_path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/scenes")
            .join(scene_file);
        let mut s = Scene::load(&scene_path).unwrap();
        // five samples per strain window of 0.01 would be 300 rows; keep the files small
        s.shear.sample_interval = Some(0.005);
        let tmp = tempfile::tempdir().unwrap();
        let sp = granshear_peers::data::without_history(
            &granshear_engine::prepare(&s, 1, false).unwrap(),
        );
        let spec = tmp.path().join("specimen.json");
        sp.write(&spec).unwrap();
        let run = tmp.path().join("run");
        let opts = ExternalOptions {
            from: StartFrom::Specimen(spec),
            progress: false,
            threads: None,
            timeout: None,
            ranks: 1,
        };
        let meta = granshear_peers::run_external(&s, code, &run, &opts).unwrap();
        let out = root().join("reference/peers").join(name);
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("scene.toml"), s.to_toml()).unwrap();
        for f in ["series.csv", "run.json", "in.granshear"] {
            std::fs::copy(run.join(f), out.join(f)).unwrap();
        }
        let readme = format!(
            "# {name}: a real {code} run ({})\n\n\
             Scene `{}` (hash {}): `crates/peers/tests/scenes/{scene_file}` with `shear.sample_interval = 0.005`, resolved in `scene.toml`.\n\
             Start: the specimen of `granshear prepare` for this scene (1 thread, deterministic), tangential springs cleared\n\
             (the peers cannot read them), written as the deck's data file. Deck: `in.granshear` (generated, deck sha256 in run.json notes).\n\
             Produced by `cargo test -p granshear-peers --release --test reference -- --ignored` at granshear commit {}.\n\
             {} shear steps, {:.0} steps/s, wall {:.1} s. Columns the program does not measure are empty (see run.json notes).\n",
            meta.code_version, s.name, s.hash(), meta.git_commit, meta.steps, meta.steps_per_s, meta.wall_time_s
        );
        std::fs::write(out.join("README.md"), readme).unwrap();
        eprintln!("wrote {}", out.display());
    }
}

#[test]
fn reference_series_parse_and_are_complete() {
    for (name, _, code) in REFS {
        let dir = root().join("reference/peers").join(name);
        if !dir.exists() {
            eprintln!("no reference {name} yet");
            continue;
        }
        let r = granshear_series::read_run(&dir).unwrap();
        let m = r.meta.unwrap();
        assert!(m.complete && m.code == code.name(), "{name}");
        assert!(r.samples.len() > 100 && r.samples.iter().all(|s| s.p > 0.0 && s.z > 0.0));
    }
}
