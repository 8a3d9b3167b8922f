//! No module cycles: a module never depends on a sibling that depends back on it, in the host,
//! the protocol crate, the simulator and isoc-files. A newcomer reads a folder from its
//! parent's side; a cycle means neither module can be read first.
//!
//! The dependencies are the `crate::`, `super::` and `self::` paths in each module's source
//! (`use` trees expanded; comments and `#[cfg(test)]` code left out: tests may use anything).
//! A path names the deepest module it reaches. A dependency of `a/x/...` on `a/y/...` is one
//! of `a/x` on its sibling `a/y`; one between a module and its own parent or child is not a
//! cycle (a parent re-exports its children, a child uses its parent's types).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module: its path from the crate root (`["cmd", "send"]`).
type Module = Vec<String>;

/// Cycles known and left, with why. The check fails when one is no longer there, so the list
/// cannot go stale.
const KNOWN_CYCLES: &[(&str, &[&str], &str)] = &[];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

fn module_of(root: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(root).unwrap().with_extension("");
    let mut m: Module = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        m.pop();
    }
    m
}

/// `text` without comments and without what follows its first `#[cfg(test)]`.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths of `text` that start with `crate`, `super` or `self`, `use` trees expanded.
fn paths(text: &str) -> Vec<Vec<String>> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts = ["crate", "super", "self"].iter().find(|w| {
            let w: Vec<char> = w.chars().collect();
            chars[i..].starts_with(&w)
                && (i == 0 || !is_ident(chars[i - 1]))
                && chars.get(i + w.len()).is_some_and(|&c| c == ':')
        });
        if starts.is_some() {
            let (found, end) = tree(&chars, i);
            out.extend(found);
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

/// The path (or `use` tree) starting at `i`: its expansions and where it ends.
fn tree(chars: &[char], mut i: usize) -> (Vec<Vec<String>>, usize) {
    let mut prefix = Vec::new();
    loop {
        while i < chars.len() && chars[i].is_whitespace() {
            i += 1;
        }
        if chars.get(i) == Some(&'{') {
            // A group: each comma-separated item is a tree below the prefix.
            let mut out = Vec::new();
            i += 1;
            loop {
                while i < chars.len() && (chars[i].is_whitespace() || chars[i] == ',') {
                    i += 1;
                }
                if i >= chars.len() || chars[i] == '}' {
                    return (out, i + 1);
                }
                let (items, end) = tree(chars, i);
                out.extend(items.into_iter().map(|t| [prefix.clone(), t].concat()));
                i = end;
                // Skip an `as` rename up to the item's end.
                while i < chars.len() && chars[i] != ',' && chars[i] != '}' {
                    i += 1;
                }
            }
        }
        let start = i;
        while i < chars.len() && is_ident(chars[i]) {
            i += 1;
        }
        if i == start {
            return (vec![prefix], i);
        }
        prefix.push(chars[start..i].iter().collect());
        if chars.get(i) == Some(&':') && chars.get(i + 1) == Some(&':') {
            i += 2;
        } else {
            return (vec![prefix], i);
        }
    }
}

/// The module `path`, used in `from`, names (the deepest module it reaches).
fn target(from: &Module, path: &[String], modules: &BTreeSet<Module>) -> Module {
    let mut at: Module = from.clone();
    let mut rest = path;
    match path.first().map(String::as_str) {
        Some("crate") => at.clear(),
        Some("self") => {}
        _ => {}
    }
    if path.first().map(String::as_str) != Some("super") {
        rest = &path[1..];
    }
    while rest.first().map(String::as_str) == Some("super") {
        at.pop();
        rest = &rest[1..];
    }
    for seg in rest {
        let mut next = at.clone();
        next.push(seg.clone());
        if !modules.contains(&next) {
            break;
        }
        at = next;
    }
    at
}

/// The cycles among siblings in the crate at `root`: each a set of sibling modules.
fn cycles(root: &Path) -> Vec<BTreeSet<Module>> {
    let mut files = Vec::new();
    sources(root, &mut files);
    let modules: BTreeSet<Module> = files.iter().map(|f| module_of(root, f)).collect();
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for f in &files {
        let from = module_of(root, f);
        if from.last().is_some_and(|s| s == "tests") {
            continue;
        }
        for p in paths(&code(&std::fs::read_to_string(f).unwrap())) {
            let to = target(&from, &p, &modules);
            let k = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
            if k < from.len() && k < to.len() {
                edges.entry(from[..=k].to_vec()).or_default().insert(to[..=k].to_vec());
            }
        }
    }
    // Strongly connected components by reachability (the graphs are small).
    let reach = |a: &Module| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![a.clone()];
        while let Some(m) = todo.pop() {
            for n in edges.get(&m).into_iter().flatten() {
                if seen.insert(n.clone()) {
                    todo.push(n.clone());
                }
            }
        }
        seen
    };
    let reached: BTreeMap<Module, BTreeSet<Module>> =
        edges.keys().map(|m| (m.clone(), reach(m))).collect();
    let mut out: Vec<BTreeSet<Module>> = Vec::new();
    for (a, ra) in &reached {
        if !ra.contains(a) || out.iter().any(|c| c.contains(a)) {
            continue;
        }
        let comp = ra.iter().filter(|b| reached.get(*b).is_some_and(|rb| rb.contains(a))).cloned();
        out.push(comp.collect());
    }
    out
}

fn names(c: &BTreeSet<Module>) -> Vec<String> {
    c.iter().map(|m| m.join("/")).collect()
}

#[test]
fn no_module_depends_on_a_sibling_that_depends_back() {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut unknown = Vec::new();
    for krate in ["host", "protocol", "firmware-sim", "files"] {
        let found = cycles(&workspace.join(krate).join("src"));
        for c in &found {
            let n = names(c);
            if !KNOWN_CYCLES.iter().any(|(k, m, _)| *k == krate && n == *m) {
                unknown.push(format!("{krate}: {}", n.join(" <-> ")));
            }
        }
        for (k, m, why) in KNOWN_CYCLES.iter().filter(|(k, ..)| *k == krate) {
            assert!(
                found.iter().any(|c| names(c) == *m),
                "{k}: the listed cycle {m:?} is gone ({why}): take it off KNOWN_CYCLES"
            );
        }
    }
    assert!(unknown.is_empty(), "module cycles: {unknown:#?}");
}

#[test]
fn the_paths_of_a_use_tree_are_expanded() {
    let p = paths("use crate::a::{b, c::{d, e as f}}; let x = super::super::g::h(1); selfish::x");
    let s: Vec<String> = p.iter().map(|v| v.join("::")).collect();
    assert_eq!(s, ["crate::a::b", "crate::a::c::d", "crate::a::c::e", "super::super::g::h"]);
}
