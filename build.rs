//! Embeds the build's provenance in the `granshear` binary (read by `src/main.rs` and recorded
//! in every run.json, report and gate baseline): the git commit, whether the source tree had
//! uncommitted changes, the rustc version and the target features compiled for. Without git
//! (a source tarball) the commit and the tree state are "unknown".

use std::path::Path;
use std::process::Command;

/// The paths whose content makes the binary: a change in any of them is a dirty tree.
const SOURCES: [&str; 5] = ["crates", "src", "Cargo.toml", "Cargo.lock", "build.rs"];

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let commit = git(root, &["rev-parse", "HEAD"]).filter(|s| !s.is_empty());
    let mut status = vec!["status", "--porcelain", "--"];
    status.extend(SOURCES);
    let dirty = match (&commit, git(root, &status)) {
        (Some(_), Some(s)) => (if s.is_empty() { "false" } else { "true" }).to_string(),
        _ => "unknown".to_string(),
    };
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let rustc_version = Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let features = std::env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_else(|_| "unknown".into());
    println!(
        "cargo:rustc-env=GRANSHEAR_BUILD_COMMIT={}",
        commit.as_deref().unwrap_or("unknown")
    );
    println!("cargo:rustc-env=GRANSHEAR_BUILD_DIRTY={dirty}");
    println!("cargo:rustc-env=GRANSHEAR_BUILD_RUSTC={rustc_version}");
    println!("cargo:rustc-env=GRANSHEAR_BUILD_FEATURES={features}");
    // Rerun when HEAD moves (checkout, commit), the index changes (staging) or a source changes.
    for p in ["HEAD", "index", "packed-refs"] {
        if let Some(f) = git(root, &["rev-parse", "--git-path", p]) {
            println!("cargo:rerun-if-changed={}", root.join(f).display());
        }
    }
    if let Some(r) = git(root, &["symbolic-ref", "-q", "HEAD"]) {
        if let Some(f) = git(root, &["rev-parse", "--git-path", &r]) {
            println!("cargo:rerun-if-changed={}", root.join(f).display());
        }
    }
    for s in SOURCES {
        println!("cargo:rerun-if-changed={}", root.join(s).display());
    }
}
