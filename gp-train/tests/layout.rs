//! The shape of gp-train's source tree, as README and `docs/DESIGN.md` describe it: no two
//! modules use each other, no stage uses a later one, and no source file is longer than 500
//! lines. Reads the sources as text; a `pub use` or `mod` line (a facade or a declaration) is
//! not a use.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_LINES: usize = 500;

/// The stages in data-flow order; a stage may use earlier stages and the shared modules only.
const STAGES: [&str; 9] = [
    "io",
    "brdf",
    "synth",
    "model_file",
    "fit",
    "project",
    "picture",
    "report",
    "cli",
];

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

/// Paths in `code` that start a path (`a::b::c`, not preceded by `::`), as segment lists.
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
                let mut target = None;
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

fn stage(module: &str) -> Option<usize> {
    let top = module.split("::").next()?;
    STAGES.iter().position(|s| *s == top)
}

#[test]
fn modules_form_a_pipeline_of_short_files() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let (graph, lengths) = uses(&src);
    // The scanner sees what it should: a known use, across stages and within one.
    assert!(graph["cli::fit"].contains("fit"), "{:?}", graph["cli::fit"]);
    assert!(graph["fit::placement"].contains("fit::gram"));
    assert!(graph.len() > 40, "only {} modules found", graph.len());
    let mut problems = Vec::new();
    for (a, used) in &graph {
        for b in used {
            if graph.get(b).is_some_and(|u| u.contains(a)) && a < b {
                problems.push(format!("{a} and {b} use each other"));
            }
            if let (Some(sa), Some(sb)) = (stage(a), stage(b)) {
                if sb > sa {
                    problems.push(format!("{a} (stage {}) uses the later {b}", STAGES[sa]));
                }
            }
        }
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

#[test]
fn the_scanner_finds_paths_and_their_starts() {
    let p = paths("use crate::fit::gram::{gram_pass, X}; let y = super::options::A::new(); a::b");
    let joined: Vec<String> = p.iter().map(|s| s.join("::")).collect();
    assert_eq!(
        joined,
        ["crate::fit::gram", "super::options::A::new", "a::b"]
    );
}
