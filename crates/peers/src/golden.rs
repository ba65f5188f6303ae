//! **Golden decks**: the generated input scripts of the shipped scenes, committed under
//! `decks/lammps/` and `decks/liggghts/`, so that every change to a deck shows in a diff. A scene
//! a program cannot run gets a `.refused.txt` with the reason instead.
//!
//! Layout: scene `decks/<group>/<stem>.toml` gives `decks/<code>/<group>/<stem>.<mode>.in`
//! (mode `gas` or `specimen`), or `decks/<code>/<group>/<stem>.refused.txt`. The scenes of the
//! peers' own cross-code tests (`crates/peers/tests/scenes`) are group `peers-tests`.
//! `granshear_peers::golden::bless` rewrites them (the `golden_decks` test does with
//! `GRANSHEAR_BLESS=1`).

use crate::deck::{input_script, StartMode};
use crate::{Code, PeerError};
use granshear_scene::Scene;
use std::path::{Path, PathBuf};

/// Scene groups: (group name, directory relative to the repository root).
pub const GROUPS: [(&str, &str); 3] = [
    ("paper", "decks/paper"),
    ("small", "decks/small"),
    ("peers-tests", "crates/peers/tests/scenes"),
];

/// One expected golden file: where it goes and what it must hold.
#[derive(Debug, Clone, PartialEq)]
pub struct GoldenFile {
    pub path: PathBuf,
    pub text: String,
}

/// Every golden file the scenes under `root` imply.
pub fn expected(root: &Path) -> Result<Vec<GoldenFile>, PeerError> {
    let mut out = Vec::new();
    for (group, dir) in GROUPS {
        let dir = root.join(dir);
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut scenes: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        scenes.sort();
        for sp in scenes {
            let scene = Scene::load(&sp)?;
            let stem = sp
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .to_string();
            for &code in Code::all() {
                let base = root.join("decks").join(code.name()).join(group);
                let mut refused = None;
                for mode in [StartMode::Gas, StartMode::Specimen] {
                    match input_script(&scene, code, mode) {
                        Ok(text) => out.push(GoldenFile {
                            path: base.join(format!("{stem}.{}.in", mode.name())),
                            text,
                        }),
                        Err(e @ PeerError::Convention { .. }) => refused = Some(e.to_string()),
                        Err(e) => return Err(e),
                    }
                }
                if let Some(why) = refused {
                    out.push(GoldenFile {
                        path: base.join(format!("{stem}.refused.txt")),
                        text: format!("{why}\n"),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// Golden files present under `decks/<code>/` that no scene implies (stale).
pub fn stale(root: &Path, expected: &[GoldenFile]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for &code in Code::all() {
        for (group, _) in GROUPS {
            let dir = root.join("decks").join(code.name()).join(group);
            if let Ok(rd) = std::fs::read_dir(&dir) {
                for e in rd.flatten() {
                    let p = e.path();
                    if !expected.iter().any(|g| g.path == p) {
                        out.push(p);
                    }
                }
            }
        }
    }
    out.sort();
    out
}

/// Write every expected golden file and remove stale ones.
pub fn bless(root: &Path) -> Result<usize, PeerError> {
    let exp = expected(root)?;
    for g in &exp {
        granshear_series::atomic_write(&g.path, g.text.as_bytes())?;
    }
    for p in stale(root, &exp) {
        let _ = std::fs::remove_file(p);
    }
    Ok(exp.len())
}
