//! The modules of each crate form a directed acyclic graph: a newcomer can read a crate from
//! its lowest module up. An edge `a -> b` is a `crate::b` path in the non-test, non-comment
//! code of top-level module `a` (its file or directory); the crate root and `cli` (the
//! command-line front end, which may use everything) are left out, and no module may use
//! `cli`. The test fails naming every cycle it finds, with the edges that close it, and every
//! module that calls its crate's command line.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Graph = BTreeMap<String, BTreeSet<String>>;

/// The module edges of the crate whose sources are under `src`.
fn graph(src: &Path) -> Graph {
    let mut g = Graph::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().and_then(|e| e.to_str()) != Some("rs") {
                continue;
            }
            let rel = path.strip_prefix(src).unwrap();
            let first = rel.components().next().unwrap().as_os_str();
            let module = first.to_str().unwrap().trim_end_matches(".rs").to_string();
            if matches!(module.as_str(), "lib" | "main" | "cli") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let code = match text.find("#[cfg(test)]") {
                Some(i) => &text[..i],
                None => &text[..],
            };
            let node = g.entry(module.clone()).or_default();
            for line in code.lines() {
                if line.trim_start().starts_with("//") {
                    continue;
                }
                let mut rest = line;
                while let Some(i) = rest.find("crate::") {
                    let after = &rest[i + "crate::".len()..];
                    let name: String = after
                        .chars()
                        .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                        .collect();
                    // `crate::x` preceded by an identifier character is another crate's path
                    // (`granshear_crate::`), not this one's.
                    let prev = rest[..i].chars().last();
                    let own = !prev.is_some_and(|c| c.is_alphanumeric() || c == '_');
                    if own && !name.is_empty() && name != module {
                        node.insert(name);
                    }
                    rest = after;
                }
            }
        }
    }
    // Paths to root items (`crate::Foo`, `crate::{...}`) are not module edges; `cli` stays a
    // node so that a library module calling it shows.
    let mut modules: BTreeSet<String> = g.keys().cloned().collect();
    modules.insert("cli".into());
    for deps in g.values_mut() {
        deps.retain(|d| modules.contains(d));
    }
    g
}

/// The strongly connected components of more than one module (Tarjan).
fn cycles(g: &Graph) -> Vec<Vec<String>> {
    struct T<'a> {
        g: &'a Graph,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        t.on.insert(v);
        let g = t.g;
        for w in g.get(v).into_iter().flatten() {
            let w = w.as_str();
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                t.on.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.out
}

#[test]
fn no_crate_has_a_module_cycle() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates");
    let mut found = Vec::new();
    let mut checked = 0;
    for entry in std::fs::read_dir(&crates).unwrap() {
        let src = entry.unwrap().path().join("src");
        if !src.is_dir() {
            continue;
        }
        let g = graph(&src);
        checked += 1;
        for (a, deps) in &g {
            if deps.contains("cli") {
                found.push(format!(
                    "{}: {a} -> cli (library code calls the CLI)",
                    src.display()
                ));
            }
        }
        for comp in cycles(&g) {
            let edges: Vec<String> = comp
                .iter()
                .flat_map(|a| {
                    g[a].iter()
                        .filter(|b| comp.contains(b))
                        .map(move |b| format!("{a} -> {b}"))
                })
                .collect();
            found.push(format!("{}: {}", src.display(), edges.join(", ")));
        }
    }
    assert!(
        checked >= 8,
        "found only {checked} crates under {}",
        crates.display()
    );
    assert!(
        found.is_empty(),
        "module cycles and calls into cli:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut g = Graph::new();
    for (a, b) in [("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")] {
        g.entry(a.into()).or_default().insert(b.into());
        g.entry(b.into()).or_default();
    }
    assert_eq!(cycles(&g), vec![vec!["a", "b", "c"]]);
}

/// The module graph of every crate, printed (an ignored test, run for a look):
/// `cargo test --release --test module_cycles -- --ignored --nocapture`; with
/// `GRANSHEAR_MODULES_OF=DIR`, the crates under `DIR/crates` (e.g. another commit's tree from
/// `git archive COMMIT crates | tar -x -C DIR`). Each line: a module and the modules it uses;
/// then the cycles, if any.
#[test]
#[ignore]
fn print_module_graph() {
    let root = std::env::var_os("GRANSHEAR_MODULES_OF")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf());
    let mut srcs: Vec<_> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|s| s.is_dir())
        .collect();
    srcs.sort();
    for src in srcs {
        let g = graph(&src);
        let name = src.parent().unwrap().file_name().unwrap().to_string_lossy();
        println!("crate {name} ({} modules)", g.len());
        for (a, deps) in &g {
            let deps: Vec<&str> = deps.iter().map(String::as_str).collect();
            println!("  {a} -> {}", deps.join(", "));
        }
        for comp in cycles(&g) {
            println!("  CYCLE: {}", comp.join(", "));
        }
    }
}
