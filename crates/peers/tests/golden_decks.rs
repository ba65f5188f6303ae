//! Regenerating the decks of the shipped scenes gives the committed bytes (decks/lammps,
//! decks/liggghts), so that every change to a deck shows in a diff. `GRANSHEAR_BLESS=1` rewrites
//! them instead.

use granshear_peers::golden;
use std::path::Path;

#[test]
fn golden_decks_match() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap();
    if std::env::var_os("GRANSHEAR_BLESS").is_some() {
        let n = golden::bless(&root).unwrap();
        eprintln!("blessed {n} golden decks");
        return;
    }
    let exp = golden::expected(&root).unwrap();
    assert!(!exp.is_empty(), "no scenes found under decks/");
    let mut bad = Vec::new();
    for g in &exp {
        match std::fs::read_to_string(&g.path) {
            Ok(t) if t == g.text => {}
            Ok(_) => bad.push(format!(
                "{} differs from the regenerated deck",
                g.path.display()
            )),
            Err(_) => bad.push(format!("{} is missing", g.path.display())),
        }
    }
    for p in golden::stale(&root, &exp) {
        bad.push(format!("{} is stale (no scene generates it)", p.display()));
    }
    assert!(
        bad.is_empty(),
        "golden decks out of date (regenerate with `GRANSHEAR_BLESS=1 cargo test -p granshear-peers --release --test golden_decks`, then review the diff):\n{}",
        bad.join("\n")
    );
}
