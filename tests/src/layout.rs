//! The workspace's layout rules, read from the sources as text (`tests/tests/layout.rs` applies
//! them): no source file longer than [`MAX_LINES`], and no two modules of one crate that use
//! each other.
//!
//! A module uses another when its code names it by a path: `crate::a::…`, `super::…`,
//! `self::…`, or a child module's name, inside `use` trees (`use crate::{a, b::C}` counts both)
//! or in code. A `pub use` (a facade) and a `mod` declaration are not uses. Inline modules
//! (`mod tests { … }`) belong to their file's module, but their own `super::` is resolved from
//! where they are. Comments, strings and character literals are not read.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The most lines a source file may have.
pub const MAX_LINES: usize = 500;

/// Module → the modules it uses.
pub type Graph = BTreeMap<String, BTreeSet<String>>;

/// Every file under `dir` whose name ends with `.{ext}`, sorted; skips `target` and hidden or
/// virtual-environment folders.
pub fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for entry in entries {
        let path = entry.expect("directory entry").path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        if path.is_dir() {
            let skip = name.starts_with('.')
                || name == "target"
                || name == "__pycache__"
                || name.contains("venv");
            if !skip {
                out.extend(files(&path, ext));
            }
        } else if name.ends_with(&format!(".{ext}")) {
            out.push(path);
        }
    }
    out.sort();
    out
}

/// Each file among `files` longer than [`MAX_LINES`], with its length.
pub fn long_files(files: &[PathBuf]) -> Vec<(PathBuf, usize)> {
    files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).ok()?.lines().count();
            (n > MAX_LINES).then(|| (f.clone(), n))
        })
        .collect()
}

/// `lib.rs`/`main.rs` → `` (the root), `fit/mod.rs` → `fit`, `fit/gram.rs` → `fit::gram`,
/// relative to the crate root's folder `src`. `None` for a second root (`main.rs` beside
/// `lib.rs`: the binary, a crate of its own) and for `src/bin/*`.
pub fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?.with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.first().is_some_and(|p| p == "bin") {
        return None;
    }
    match parts.last().map(String::as_str) {
        Some("main") if parts.len() == 1 => {
            if src.join("lib.rs").exists() {
                return None;
            }
            parts.clear();
        }
        Some("lib") if parts.len() == 1 => parts.clear(),
        Some("mod") => {
            parts.pop();
        }
        _ => {}
    }
    Some(parts.join("::"))
}

/// `code` with comments, string literals and character literals blanked (newlines kept).
pub fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |out: &mut String, ch: char| out.push(if ch == '\n' { '\n' } else { ' ' });
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            i += 2;
            while i < c.len() && !(c[i] == '*' && c.get(i + 1) == Some(&'/')) {
                blank(&mut out, c[i]);
                i += 1;
            }
            i += 2;
        } else if c[i] == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&c, i) {
            // A raw string: r"…", r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (0..hashes).all(|h| c.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                blank(&mut out, c[j]);
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                if i < c.len() {
                    blank(&mut out, c[i]);
                }
                i += 1;
            }
            out.push_str("\"\"");
            i += 1;
        } else if c[i] == '\'' && (next == Some('\\') || c.get(i + 2) == Some(&'\'')) {
            // A character literal ('x', '\n', '\u{..}'); a lifetime has no closing quote.
            let mut j = i + 1;
            if c[j] == '\\' {
                j += 1;
            }
            j += 1;
            while j < c.len() && c[j] != '\'' {
                j += 1;
            }
            out.push_str("' '");
            i = j + 1;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn ident_before(c: &[char], i: usize) -> bool {
    i > 0 && is_ident(c[i - 1])
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Paths in `code` that start a path (`a::b::c`, not preceded by `::`), as segment lists; a
/// `use` tree's braces are expanded (`a::{b, c::d}` → `a::b`, `a::c::d`).
pub fn paths(code: &str) -> Vec<Vec<String>> {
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
        i = tree(&chars, i, Vec::new(), &mut out);
    }
    out
}

/// Reads one path (and, after `::{`, its group) from `at`, pushing every path of two or more
/// segments (prefixed by `prefix`); returns where it ended.
fn tree(c: &[char], at: usize, prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
    let mut segments = prefix;
    let mut j = at;
    loop {
        let s = j;
        while j < c.len() && is_ident(c[j]) {
            j += 1;
        }
        if j > s {
            segments.push(c[s..j].iter().collect());
        }
        let sep = j + 1 < c.len() && c[j] == ':' && c[j + 1] == ':';
        if sep && c.get(j + 2).is_some_and(|&x| is_ident(x)) {
            j += 2;
        } else if sep && c.get(j + 2) == Some(&'{') {
            // A group: each member is a path under `segments`.
            j += 3;
            loop {
                while j < c.len() && (c[j].is_whitespace() || c[j] == ',') {
                    j += 1;
                }
                if j >= c.len() || c[j] == '}' {
                    return j + 1;
                }
                if is_ident(c[j]) {
                    j = tree(c, j, segments.clone(), out);
                    // Skip an `as name` rename or a `*`.
                    while j < c.len() && !matches!(c[j], ',' | '}') {
                        j += 1;
                    }
                } else {
                    j += 1;
                }
            }
        } else {
            break;
        }
    }
    if segments.len() > 1 {
        out.push(segments);
    }
    j.max(at + 1)
}

/// The modules of the crate whose root folder is `src`, and every module each uses.
pub fn module_graph(src: &Path) -> Graph {
    let modules: BTreeMap<String, PathBuf> = files(src, "rs")
        .into_iter()
        .filter_map(|f| module_of(src, &f).map(|m| (m, f)))
        .collect();
    let mut graph = Graph::new();
    for (module, file) in &modules {
        let text = code_only(&std::fs::read_to_string(file).expect("readable source"));
        let file_path: Vec<String> = module
            .split("::")
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        // Inline modules open here: (name, the brace depth inside them).
        let mut inline: Vec<(String, i64)> = Vec::new();
        let mut depth = 0i64;
        let mut used = BTreeSet::new();
        let mut statement = String::new();
        for line in text.lines() {
            let t = line.trim_start();
            let declaration = t.starts_with("mod ") || t.starts_with("pub mod ");
            if declaration && t.trim_end().ends_with('{') {
                let name = t.trim_start_matches("pub ").trim_start_matches("mod ");
                let name: String = name.chars().take_while(|c| is_ident(*c)).collect();
                inline.push((name, depth + 1));
            }
            // A `pub use` statement (a facade) may span lines: skip to its `;`.
            if t.starts_with("pub use ") || !statement.is_empty() {
                statement.push_str(t);
                if t.contains(';') {
                    statement.clear();
                }
                depth += braces(line);
                continue;
            }
            if !declaration {
                let mut here = file_path.clone();
                here.extend(inline.iter().map(|(n, _)| n.clone()));
                for segments in paths(line) {
                    if let Some(t) = resolve(&segments, &here, &modules) {
                        if &t != module {
                            used.insert(t);
                        }
                    }
                }
            }
            depth += braces(line);
            while inline.last().is_some_and(|(_, d)| depth < *d) {
                inline.pop();
            }
        }
        graph.insert(module.clone(), used);
    }
    graph
}

fn braces(line: &str) -> i64 {
    line.chars()
        .map(|c| match c {
            '{' => 1,
            '}' => -1,
            _ => 0,
        })
        .sum()
}

/// The module a path names, seen from the module `here`: the longest module prefix of the
/// path it resolves to.
fn resolve(
    segments: &[String],
    here: &[String],
    modules: &BTreeMap<String, PathBuf>,
) -> Option<String> {
    let (mut base, rest): (Vec<String>, &[String]) = match segments[0].as_str() {
        "crate" => (Vec::new(), &segments[1..]),
        "super" => {
            // `super::super::…` climbs once per `super`.
            let ups = segments.iter().take_while(|s| *s == "super").count();
            let keep = here.len().saturating_sub(ups);
            (here[..keep].to_vec(), &segments[ups..])
        }
        "self" => (here.to_vec(), &segments[1..]),
        child => {
            let mut p = here.to_vec();
            p.push(child.to_string());
            if !modules.contains_key(&p.join("::")) {
                return None;
            }
            (here.to_vec(), segments)
        }
    };
    let mut target = None;
    for s in rest {
        base.push(s.clone());
        if modules.contains_key(&base.join("::")) {
            target = Some(base.join("::"));
        }
    }
    target
}

/// Each pair of modules in `graph` that use each other, as "a ↔ b" (a < b).
pub fn cycles(graph: &Graph) -> Vec<String> {
    let mut out = Vec::new();
    for (a, used) in graph {
        for b in used {
            if a < b && graph.get(b).is_some_and(|u| u.contains(a)) {
                out.push(format!("{a} <-> {b}"));
            }
        }
    }
    out
}

/// The folders of the crate at `crate_dir` that each hold one crate's module tree: `src`, and
/// each multi-file test, bench or example target (`tests/NAME/main.rs`).
pub fn crate_roots(crate_dir: &Path) -> Vec<PathBuf> {
    let mut roots = vec![crate_dir.join("src")];
    for targets in ["tests", "benches", "examples"] {
        let Ok(entries) = std::fs::read_dir(crate_dir.join(targets)) else {
            continue;
        };
        let mut dirs: Vec<PathBuf> = entries
            .map(|e| e.expect("directory entry").path())
            .filter(|p| p.join("main.rs").exists())
            .collect();
        dirs.sort();
        roots.extend(dirs);
    }
    roots.retain(|r| r.is_dir());
    roots
}
