//! The shipped scenes `decks/paper/*.toml` and `decks/small/*.toml` are the output of
//! `crates/engine/tools/make_decks.py`: the generator is run into a temporary directory and every
//! file it writes must equal the shipped one byte for byte, and no shipped scene may be missing
//! from its output. Needs `python3` (standard library only); under CI (env `CI` set) a missing
//! python3 fails the test, elsewhere it is skipped with a message.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn toml_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn make_decks_py_writes_the_shipped_scenes() {
    if Command::new("python3").arg("--version").output().is_err() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but python3 is missing (apt-get install -y python3)"
        );
        eprintln!("skipped: python3 not found");
        return;
    }
    let script = root().join("crates/engine/tools/make_decks.py");
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new("python3")
        .arg(&script)
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{} failed: {}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    for group in ["paper", "small"] {
        let made = tmp.path().join("decks").join(group);
        let shipped = root().join("decks").join(group);
        let names = toml_files(&made);
        assert_eq!(
            names,
            toml_files(&shipped),
            "decks/{group}: the generator's scenes and the shipped ones differ"
        );
        for n in &names {
            let a = std::fs::read(made.join(n)).unwrap();
            let b = std::fs::read(shipped.join(n)).unwrap();
            assert!(
                a == b,
                "decks/{group}/{n} is not what {} writes: rerun it from the repository root (python3 crates/engine/tools/make_decks.py) or change the generator",
                script.display()
            );
        }
    }
}
