//! The shape of gp-core's source tree: no import circle between its modules (a module does not
//! use, directly or through others, a module that uses it) and no source file longer than 500
//! lines, tests included. Reads the sources as text; a `pub use` or `mod` line (a facade or a
//! declaration) is not a use, nor is a comment.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_LINES: usize = 500;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// `src/fit/mod.rs` → `fit`, `src/fit/gram.rs` → `fit::gram`, `src/lib.rs` → `` (the root).
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    match parts.last().map(String::as_str) {
        Some("main") if parts.len() == 1 => return None,
        Some("lib") if parts.len() == 1 => parts.clear(),
        Some("mod") => {
            parts.pop();
        }
        _ => {}
    }
    Some(parts.join("::"))
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Paths in `code` that start a path (`a::b::c`, not preceded by `::`), as segment lists; a
/// group `a::{b, c::d}` gives one path per item.
fn paths(code: &str) -> Vec<Vec<String>> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts =
            is_ident(chars[i]) && (i == 0 || !(is_ident(chars[i - 1]) || chars[i - 1] == ':'));
        if !starts {
            i += 1;
            continue;
        }
        let mut segments = Vec::new();
        let mut j = i;
        loop {
            let s = j;
            while j < chars.len() && is_ident(chars[j]) {
                j += 1;
            }
            segments.push(chars[s..j].iter().collect::<String>());
            if j + 2 < chars.len()
                && chars[j] == ':'
                && chars[j + 1] == ':'
                && is_ident(chars[j + 2])
            {
                j += 2;
            } else {
                break;
            }
        }
        // A group, `a::b::{c, d::e}` (on one line, or opening here): a path per item.
        if chars[j..].starts_with(&[':', ':', '{']) {
            let close = chars[j..]
                .iter()
                .position(|&c| c == '}')
                .map_or(chars.len(), |k| j + k);
            let group: String = chars[j + 3..close].iter().collect();
            let mut items = 0;
            for item in group.split(',') {
                let item = item.trim();
                let lead: String = item
                    .chars()
                    .take_while(|&c| is_ident(c) || c == ':')
                    .collect();
                if !lead.is_empty() {
                    let mut p = segments.clone();
                    p.extend(lead.split("::").filter(|s| !s.is_empty()).map(String::from));
                    out.push(p);
                    items += 1;
                }
            }
            if items == 0 {
                out.push(segments);
            }
            i = close.max(i + 1);
            continue;
        }
        if segments.len() > 1 {
            out.push(segments);
        }
        i = j.max(i + 1);
    }
    out
}

/// Module → the modules it uses.
type Graph = BTreeMap<String, BTreeSet<String>>;

/// Every module each module uses (by `crate::`, `super::`, `self::` or a child's name).
fn uses(src: &Path) -> (Graph, Vec<(PathBuf, usize)>) {
    let mut files = Vec::new();
    sources(src, &mut files);
    let modules: BTreeMap<String, PathBuf> = files
        .iter()
        .filter_map(|f| module_of(src, f).map(|m| (m, f.clone())))
        .collect();
    let mut graph = BTreeMap::new();
    let mut lengths = Vec::new();
    for (module, file) in &modules {
        let text = std::fs::read_to_string(file).unwrap();
        lengths.push((file.clone(), text.lines().count()));
        let here: Vec<&str> = module.split("::").filter(|s| !s.is_empty()).collect();
        let mut used = BTreeSet::new();
        for line in text.lines() {
            let t = line.trim_start();
            if t.starts_with("//") || t.starts_with("pub use ") || t.starts_with("mod ") {
                continue;
            }
            if t.starts_with("pub mod ") || t.starts_with("#[cfg(test)]") {
                continue;
            }
            for segments in paths(line) {
                let mut base: Vec<String> = match segments[0].as_str() {
                    "crate" => Vec::new(),
                    "super" => here[..here.len().saturating_sub(1)]
                        .iter()
                        .map(|s| s.to_string())
                        .collect(),
                    "self" => here.iter().map(|s| s.to_string()).collect(),
                    child => {
                        let mut p: Vec<String> = here.iter().map(|s| s.to_string()).collect();
                        p.push(child.to_string());
                        if !modules.contains_key(&p.join("::")) {
                            continue;
                        }
                        p.pop();
                        p
                    }
                };
                let rest = if matches!(segments[0].as_str(), "crate" | "super" | "self") {
                    &segments[1..]
                } else {
                    &segments[..]
                };
                // The longest module prefix of the path is the module it uses.
                let mut target = (!base.is_empty() && modules.contains_key(&base.join("::")))
                    .then(|| base.join("::"));
                for s in rest {
                    base.push(s.clone());
                    if modules.contains_key(&base.join("::")) {
                        target = Some(base.join("::"));
                    }
                }
                if let Some(t) = target {
                    if &t != module {
                        used.insert(t);
                    }
                }
            }
        }
        graph.insert(module.clone(), used);
    }
    (graph, lengths)
}

/// A module that `module` reaches back to through its uses, as the path there and back.
fn circle(graph: &Graph, module: &str) -> Option<Vec<String>> {
    let mut stack = vec![vec![module.to_string()]];
    let mut seen = BTreeSet::new();
    while let Some(path) = stack.pop() {
        let last = path.last().unwrap();
        for next in graph.get(last).into_iter().flatten() {
            if next == module {
                let mut p = path.clone();
                p.push(next.clone());
                return Some(p);
            }
            if seen.insert(next.clone()) {
                let mut p = path.clone();
                p.push(next.clone());
                stack.push(p);
            }
        }
    }
    None
}

#[test]
fn no_import_circles_and_short_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (graph, mut lengths) = uses(&root.join("src"));
    // The scanner sees what it should: known uses across modules and from a child.
    assert!(
        graph["material::new"].contains("kernel"),
        "{:?}",
        graph["material::new"]
    );
    assert!(graph["sampling::draw"].contains("sampling"));
    assert!(graph.len() > 25, "only {} modules found", graph.len());
    let mut problems = Vec::new();
    for module in graph.keys() {
        if let Some(path) = circle(&graph, module) {
            problems.push(format!("import circle: {}", path.join(" -> ")));
        }
    }
    let mut tests = Vec::new();
    sources(&root.join("tests"), &mut tests);
    for file in tests {
        lengths.push((
            file.clone(),
            std::fs::read_to_string(&file).unwrap().lines().count(),
        ));
    }
    for (file, n) in lengths {
        if n > MAX_LINES {
            problems.push(format!(
                "{} has {n} lines (at most {MAX_LINES})",
                file.display()
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
