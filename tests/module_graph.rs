//! The crate's module import graph has no cycles, by the project's definition: for every `.rs`
//! file under `src/`, its top-level module is the first path component (`src/foo.rs` → foo,
//! `src/foo/bar.rs` → foo; `main` and `lib` skipped); every `crate::NAME` in the file's text
//! before its first `#[cfg(test)]` (doc comments and strings included) is an edge foo → NAME.
//! A strongly connected component of more than one module is a cycle. The solver also imports
//! nothing from the request layer or anything above it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in all {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "main" || module == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        let text = text.split("#[cfg(test)]").next().unwrap();
        let edges = g.entry(module.clone()).or_default();
        let mut rest = text;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() && name != module {
                edges.insert(name);
            }
        }
    }
    g
}

/// Tarjan's strongly connected components.
fn components(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct T<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        t.index.insert(v, t.next);
        t.low.insert(v, t.next);
        t.next += 1;
        t.stack.push(v);
        t.on.insert(v);
        if let Some(es) = t.g.get(v) {
            for w in es {
                let w = w.as_str();
                if !t.index.contains_key(w) {
                    visit(t, w);
                    let l = t.low[w].min(t.low[v]);
                    t.low.insert(v, l);
                } else if t.on.contains(w) {
                    let l = t.index[w].min(t.low[v]);
                    t.low.insert(v, l);
                }
            }
        }
        if t.low[v] == t.index[v] {
            let mut c = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on.remove(w);
                c.push(w.to_string());
                if w == v {
                    break;
                }
            }
            t.out.push(c);
        }
    }
    let mut t = T {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        next: 0,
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
fn the_module_import_graph_is_acyclic() {
    let g = graph();
    let cycles: Vec<Vec<String>> = components(&g).into_iter().filter(|c| c.len() > 1).collect();
    assert!(
        cycles.is_empty(),
        "import cycles: {cycles:?}\ngraph: {g:#?}"
    );
    let above = [
        "request",
        "resolve",
        "scenario",
        "conditions",
        "presets",
        "catalogue",
        "plan",
        "permit",
        "jobs",
        "api",
        "store",
        "config",
    ];
    assert!(
        above.iter().all(|m| !g["fem"].contains(*m)),
        "the solver imports nothing from the request layer or above: {:?}",
        g["fem"]
    );
    // Capacity studies sit on the planner, below the service.
    assert!(
        ["jobs", "store", "api"]
            .iter()
            .all(|m| !g["study"].contains(*m)),
        "study imports the planner and below only: {:?}",
        g["study"]
    );
    // Data flows one way: the planner sits above validation, below the service.
    for (from, to) in [
        ("plan", "resolve"),
        ("resolve", "request"),
        ("jobs", "plan"),
        ("api", "jobs"),
        ("study", "plan"),
        ("jobs", "study"),
    ] {
        assert!(
            g[from].contains(to),
            "{from} → {to} expected: {:?}",
            g[from]
        );
    }
}

/// The checker itself finds a cycle when there is one.
#[test]
fn the_checker_sees_a_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    g.entry("c".into()).or_default().insert("a".into());
    g.entry("d".into()).or_default().insert("a".into());
    let c: Vec<Vec<String>> = components(&g).into_iter().filter(|c| c.len() > 1).collect();
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].len(), 3);
}
