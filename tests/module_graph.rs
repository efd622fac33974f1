//! The crate's module import graphs have no cycles, by the project's definition, at every level:
//! the top-level modules of `src/`, and the rooms inside each folder (`src/fem/` and its own
//! folders, `src/api/`, `src/store/`, …).
//!
//! A file's module path follows Rust's rule (`src/fem/water/lift_off.rs` → `fem::water::lift_off`,
//! `src/fem/water/mod.rs` → `fem::water`). Every path the file's text names outside its
//! `#[cfg(test)]` items (doc comments and strings included) — `crate::…`, `super::…` (repeated),
//! `self::…`, with `{…}` groups expanded — is resolved to an absolute module path. For a folder
//! D, its rooms are its files and sub-folders (not its `mod.rs`, which declares and re-exports
//! them; at the top, not `main.rs` or `lib.rs` either); a file inside room A naming a path
//! through D's room B is an edge A → B. A strongly connected component of more than one room is
//! a cycle. A test module in a file of its own (`tests.rs`) is left out like one inline. A
//! shared type lives in a room of its own, below its users. The solver also imports
//! nothing from the request layer or anything above it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Graph = BTreeMap<String, BTreeSet<String>>;

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file relative to the source root (`fem/water/mod.rs` → [fem, water];
/// `lib.rs` and `main.rs` → []).
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if !(stem == "mod" || (parts.is_empty() && (stem == "lib" || stem == "main"))) {
        parts.push(stem.to_string());
    }
    parts
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

fn ident(s: &str) -> (&str, &str) {
    let end = s.find(|c: char| !is_ident(c)).unwrap_or(s.len());
    (&s[..end], &s[end..])
}

/// Parses the path that starts at `s` (after a `::`), pushing every full path it names onto
/// `out` (a `{…}` group gives one per item); returns the text after it.
fn paths<'a>(s: &'a str, prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> &'a str {
    let s = s.trim_start();
    if let Some(mut rest) = s.strip_prefix('{') {
        loop {
            rest = rest.trim_start();
            if let Some(r) = rest.strip_prefix('}') {
                return r;
            }
            rest = paths(rest, prefix.clone(), out).trim_start();
            if let Some(r) = rest.strip_prefix(',') {
                rest = r;
            } else if let Some(r) = rest.strip_prefix('}') {
                return r;
            } else {
                return rest;
            }
        }
    }
    let (id, rest) = ident(s);
    if id.is_empty() {
        out.push(prefix);
        return s;
    }
    let mut p = prefix;
    if id != "self" {
        p.push(id.to_string());
    }
    if let Some(r) = rest.strip_prefix("::") {
        return paths(r, p, out);
    }
    out.push(p);
    // `… as name`
    let t = rest.trim_start();
    match t.strip_prefix("as ") {
        Some(r) => ident(r.trim_start()).1,
        None => rest,
    }
}

/// Every absolute module path `text` names, for a file whose module is `here`.
fn references(text: &str, here: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let rest = &text[i..];
        let Some(j) = ["crate::", "super::", "self::"]
            .iter()
            .filter_map(|k| rest.find(k))
            .min()
        else {
            break;
        };
        let at = i + j;
        let before = text[..at].chars().next_back();
        if before.is_some_and(|c| is_ident(c) || c == ':') {
            i = at + 1;
            continue;
        }
        let mut raw = Vec::new();
        let after = paths(&text[at..], Vec::new(), &mut raw);
        i = text.len() - after.len();
        if i <= at {
            i = at + 1;
        }
        for p in raw {
            // `self` vanished in `paths`; a path that starts with neither crate nor super is
            // relative to `here`.
            let (mut base, tail): (Vec<String>, &[String]) = match p.first().map(String::as_str) {
                Some("crate") => (Vec::new(), &p[1..]),
                Some("super") => {
                    let supers = p.iter().take_while(|s| *s == "super").count();
                    let keep = here.len().saturating_sub(supers);
                    (here[..keep].to_vec(), &p[supers..])
                }
                _ => (here.to_vec(), &p[..]),
            };
            base.extend(tail.iter().cloned());
            out.push(base);
        }
    }
    out
}

/// The graph of the rooms of folder `dir` (a module path) under the source root `src`.
fn graph_of(src: &Path, dir: &[String]) -> Graph {
    let folder = dir.iter().fold(src.to_path_buf(), |p, d| p.join(d));
    let mut rooms = BTreeSet::new();
    for e in std::fs::read_dir(&folder).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            rooms.insert(name);
        } else if let Some(stem) = name.strip_suffix(".rs") {
            let top = dir.is_empty() && (stem == "lib" || stem == "main");
            if stem != "mod" && !top {
                rooms.insert(stem.to_string());
            }
        }
    }
    let mut all = Vec::new();
    files(&folder, &mut all);
    let mut g: Graph = rooms.iter().map(|r| (r.clone(), BTreeSet::new())).collect();
    for f in all {
        let here = module_path(f.strip_prefix(src).unwrap());
        if here.len() <= dir.len() {
            continue; // the folder's own mod.rs (or lib.rs, main.rs)
        }
        if here.iter().any(|m| m == "tests") {
            continue; // a test module in a file of its own (`#[cfg(test)] mod tests;`)
        }
        let room = &here[dir.len()];
        if !rooms.contains(room) {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        for p in references(&without_tests(&text), &here) {
            if p.len() > dir.len()
                && p[..dir.len()] == *dir
                && rooms.contains(&p[dir.len()])
                && p[dir.len()] != *room
            {
                g.get_mut(room).unwrap().insert(p[dir.len()].clone());
            }
        }
    }
    g
}

/// The text without its `#[cfg(test)]` items (the test module, test-only helpers and
/// imports): each from the attribute to the end of its item, the `;` of a declaration or the
/// brace that closes its body (braces counted; the code's comments and strings balance theirs).
fn without_tests(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..i]);
        let item = &rest[i + "#[cfg(test)]".len()..];
        let mut depth = 0usize;
        let mut end = item.len();
        for (k, c) in item.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        end = k + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = k + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

/// Every folder under `src` with its module path (the root first).
fn folders(src: &Path) -> Vec<Vec<String>> {
    fn walk(d: &Path, at: Vec<String>, out: &mut Vec<Vec<String>>) {
        out.push(at.clone());
        let mut subs: Vec<PathBuf> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_dir())
            .collect();
        subs.sort();
        for s in subs {
            let mut a = at.clone();
            a.push(s.file_name().unwrap().to_string_lossy().into_owned());
            walk(&s, a, out);
        }
    }
    let mut out = Vec::new();
    walk(src, Vec::new(), &mut out);
    out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The top-level modules' graph.
fn graph() -> Graph {
    graph_of(&src(), &[])
}

/// Tarjan's strongly connected components.
fn components(g: &Graph) -> Vec<Vec<String>> {
    struct T<'a> {
        g: &'a Graph,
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

fn cycles(g: &Graph) -> Vec<Vec<String>> {
    components(g).into_iter().filter(|c| c.len() > 1).collect()
}

#[test]
fn the_module_import_graph_is_acyclic() {
    let g = graph();
    let c = cycles(&g);
    assert!(c.is_empty(), "import cycles: {c:?}\ngraph: {g:#?}");
    let above = [
        "input", "scenario", "plan", "permit", "jobs", "api", "store", "config",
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
        ("plan", "input"),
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

/// Inside every folder (the solver's rooms first of all) the files import each other without
/// a circle.
#[test]
fn every_folder_s_rooms_are_acyclic() {
    let src = src();
    let mut seen = Vec::new();
    for dir in folders(&src).into_iter().filter(|d| !d.is_empty()) {
        let g = graph_of(&src, &dir);
        let c = cycles(&g);
        assert!(
            c.is_empty(),
            "import cycles inside src/{}: {c:?}\ngraph: {g:#?}",
            dir.join("/")
        );
        seen.push(dir.join("/"));
    }
    assert!(seen.iter().any(|d| d == "fem"), "{seen:?}");
    // The input layer's own order: resolution reads the request, the request the catalogue.
    let g = graph_of(&src, &["input".to_string()]);
    for (from, to) in [
        ("resolve", "request"),
        ("request", "catalogue"),
        ("presets", "request"),
        ("uncertainty", "request"),
    ] {
        assert!(g[from].contains(to), "{from} → {to} expected: {g:#?}");
    }
    assert!(g["conditions"].is_empty(), "conditions is a leaf: {g:#?}");
}

/// The solver's rooms import each other as expected (the checker reads `super::` and
/// `crate::fem::` paths alike): the driver uses the integrator and the prepared bridge, and
/// the prepared bridge does not use the driver.
#[test]
fn the_solver_s_rooms_are_read() {
    let g = graph_of(&src(), &["fem".to_string()]);
    assert!(g["analysis"].contains("integrator"), "{g:#?}");
    assert!(g["analysis"].contains("prepared"), "{g:#?}");
    assert!(!g["prepared"].contains("analysis"), "{g:#?}");
}

/// The checker itself finds a cycle when there is one.
#[test]
fn the_checker_sees_a_cycle() {
    let mut g = Graph::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    g.entry("c".into()).or_default().insert("a".into());
    g.entry("d".into()).or_default().insert("a".into());
    let c = cycles(&g);
    assert_eq!(c.len(), 1);
    assert_eq!(c[0].len(), 3);
}

/// A circle planted inside a folder of files is found, whichever way the files name each other
/// (`super::`, `crate::`, a `{…}` group, `super::super::` from a sub-folder); the same files
/// without the back edge are not a cycle.
#[test]
fn a_planted_circle_inside_fem_is_found() {
    let root = std::env::temp_dir().join(format!("pontoon-module-graph-{}", std::process::id()));
    let fem = root.join("fem");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(fem.join("water")).unwrap();
    let write = |p: &str, s: &str| std::fs::write(fem.join(p), s).unwrap();
    write(
        "mod.rs",
        "pub mod analysis;\npub mod prepared;\npub mod water;\npub use analysis::assess;\n",
    );
    write(
        "prepared.rs",
        "use super::water::lift::LiftOff;\npub struct PreparedBridge;\n",
    );
    write(
        "analysis.rs",
        "use super::{prepared::PreparedBridge, water};\npub fn assess() {}\n",
    );
    write("water/mod.rs", "pub mod lift;\n");
    write(
        "water/lift.rs",
        "#[cfg(test)]\nuse crate::fem::analysis::assess;\npub struct LiftOff;\n",
    );
    let dir = ["fem".to_string()];
    let g = graph_of(&root, &dir);
    assert!(cycles(&g).is_empty(), "{g:#?}");
    assert!(g["analysis"].contains("prepared") && g["analysis"].contains("water"));
    assert!(g["prepared"].contains("water"), "{g:#?}");
    // The back edge, through a sub-folder's `super::super::`: water → prepared → water.
    write(
        "water/lift.rs",
        "use super::super::prepared::PreparedBridge;\npub struct LiftOff;\n",
    );
    let g = graph_of(&root, &dir);
    let c = cycles(&g);
    assert_eq!(c.len(), 1, "{g:#?}");
    assert_eq!(
        c[0].iter().cloned().collect::<BTreeSet<_>>(),
        ["prepared", "water"].map(String::from).into()
    );
    // And through `crate::fem::{…}` from the other side of the circle.
    write("water/lift.rs", "pub struct LiftOff;\n");
    write(
        "water/mod.rs",
        "//! Uses [`crate::fem::{analysis::assess, x}`].\npub mod lift;\n",
    );
    let g = graph_of(&root, &dir);
    let c = cycles(&g);
    assert_eq!(c.len(), 1, "{g:#?}");
    assert_eq!(c[0].len(), 3, "{c:?}");
    let _ = std::fs::remove_dir_all(&root);
}
