//! gp-core's public items are the list in `docs/DESIGN.md` ("Public API of gp-core"), no more
//! and no fewer. The items are read from the source text: the crate root's `pub` items and
//! re-exports, and, for each public module (`pub mod`, in its own file or inline), its `pub`
//! items, with a glob re-export (`pub use crate::m::*`) standing for `m`'s `pub` items.
//! `pub(crate)` items and items inside `impl` blocks (methods) are not counted.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// `code` with comments removed and the insides of string and character literals blanked, so
/// that braces and `pub` are only seen where they are code.
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            i += 2;
            while i + 1 < c.len() && !(c[i] == '*' && c[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if c[i] == '"' {
            out.push_str("\"\"");
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
        } else if c[i] == '\'' && (c.get(i + 2) == Some(&'\'') || c.get(i + 1) == Some(&'\\')) {
            // A character literal ('x' or '\x…'), not a lifetime.
            out.push_str("' '");
            i += 1;
            while i < c.len() && c[i] != '\'' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The items at brace depth 0 of `code`, each as its text up to its `;` or its body's `{`, and
/// the body (for inline modules).
fn top_level_items(code: &str) -> Vec<(String, Option<String>)> {
    let mut items = Vec::new();
    let mut depth = 0usize;
    let mut start = 0;
    let mut body_start = None;
    let mut head = String::new();
    for (k, ch) in code.char_indices() {
        match ch {
            '{' => {
                if depth == 0 {
                    head = code[start..k].to_string();
                    body_start = Some(k + 1);
                }
                depth += 1;
            }
            '}' => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    // A `use a::{b, c};` group closes here but its item ends at the `;`.
                    if !head.trim_start().contains("use ") {
                        let body = body_start.map(|b| code[b..k].to_string());
                        items.push((head.clone(), body));
                        start = k + 1;
                    }
                    body_start = None;
                }
            }
            ';' if depth == 0 => {
                items.push((code[start..k].to_string(), None));
                start = k + 1;
            }
            _ => {}
        }
    }
    items
}

/// Drops attributes (`#[…]`, possibly several) from the start of an item's text.
fn without_attributes(item: &str) -> &str {
    let mut s = item.trim_start();
    while let Some(rest) = s.strip_prefix("#[") {
        let mut depth = 1;
        let mut end = rest.len();
        for (k, ch) in rest.char_indices() {
            match ch {
                '[' => depth += 1,
                ']' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        s = rest[end..].trim_start();
    }
    s
}

/// The names a `use` tree brings in: `a::b` → b, `a::{b, c as d}` → b, d, `a::*` → the glob's
/// module path (marked with a trailing `::*`).
fn use_names(tree: &str) -> Vec<String> {
    let tree: String = tree.split_whitespace().collect::<Vec<_>>().join(" ");
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let prefix = &tree[..open];
        let inner = &tree[open + 1..tree.rfind('}').unwrap()];
        let mut names = Vec::new();
        let (mut depth, mut from) = (0, 0);
        for (k, ch) in inner.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    names.extend(use_names(&format!("{prefix}{}", &inner[from..k])));
                    from = k + 1;
                }
                _ => {}
            }
        }
        if !inner[from..].trim().is_empty() {
            names.extend(use_names(&format!("{prefix}{}", &inner[from..])));
        }
        return names;
    }
    if tree.ends_with('*') {
        return vec![tree.to_string()];
    }
    let last = match tree.split_once(" as ") {
        Some((_, alias)) => alias,
        None => tree.rsplit("::").next().unwrap(),
    };
    vec![last.trim().to_string()]
}

/// The file of module `path` (`["host"]` → src/host.rs or src/host/mod.rs).
fn module_file(src: &Path, path: &[&str]) -> PathBuf {
    let rel = path.join("/");
    let flat = src.join(format!("{rel}.rs"));
    if flat.exists() {
        flat
    } else {
        src.join(rel).join("mod.rs")
    }
}

/// The public items of the module whose code is `code`, named under `prefix`; `file_path` is
/// the module's path from the crate root, where nested module files are looked for.
fn public_items(
    src: &Path,
    code: &str,
    prefix: &str,
    file_path: &[&str],
    out: &mut BTreeSet<String>,
) {
    for (head, body) in top_level_items(code) {
        let item = without_attributes(&head);
        let Some(rest) = item.strip_prefix("pub ") else {
            continue;
        };
        let rest = rest.trim_start();
        if let Some(tree) = rest.strip_prefix("use ") {
            for name in use_names(tree) {
                match name.strip_suffix("::*") {
                    Some(glob) => {
                        let module: Vec<&str> = glob
                            .trim_start_matches("crate::")
                            .split("::")
                            .filter(|s| !s.is_empty())
                            .collect();
                        let file = module_file(src, &module);
                        let text = code_only(&std::fs::read_to_string(&file).unwrap());
                        let mut inner = BTreeSet::new();
                        public_items(src, &text, "", &module, &mut inner);
                        out.extend(inner.into_iter().map(|n| format!("{prefix}::{n}")));
                    }
                    None => {
                        out.insert(format!("{prefix}::{name}"));
                    }
                }
            }
            continue;
        }
        let words: Vec<&str> = rest
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .filter(|w| !w.is_empty())
            .collect();
        let keyword = words
            .iter()
            .position(|w| {
                [
                    "fn", "struct", "enum", "type", "trait", "const", "static", "mod",
                ]
                .contains(w)
                    && !(*w == "const" && words.get(1) == Some(&"fn"))
            })
            .expect("a public item");
        let name = words[keyword + 1];
        let full = format!("{prefix}::{name}");
        let full = full.trim_start_matches("::").to_string();
        out.insert(full.clone());
        if words[keyword] == "mod" {
            let mut path: Vec<&str> = file_path.to_vec();
            path.push(name);
            match body {
                Some(body) => public_items(src, &body, &full, &path, out),
                None => {
                    let file = module_file(src, &path);
                    let text = code_only(&std::fs::read_to_string(&file).unwrap());
                    public_items(src, &text, &full, &path, out);
                }
            }
        }
    }
}

/// The crate's public items, as `gp_core::…` paths.
fn items_in_code(root: &Path) -> BTreeSet<String> {
    let src = root.join("src");
    let lib = code_only(&std::fs::read_to_string(src.join("lib.rs")).unwrap());
    let mut out = BTreeSet::new();
    public_items(&src, &lib, "gp_core", &[], &mut out);
    out
}

/// The items listed in docs/DESIGN.md's section: every list line that starts with a path in
/// backticks.
fn items_in_design(root: &Path) -> BTreeSet<String> {
    let design = std::fs::read_to_string(root.join("../docs/DESIGN.md")).unwrap();
    let section = design
        .split("\n## Public API of gp-core")
        .nth(1)
        .expect("docs/DESIGN.md has a section \"## Public API of gp-core\"");
    let section = section.split("\n## ").next().unwrap();
    section
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("- `"))
        .filter_map(|l| l.split('`').next())
        .filter(|p| p.starts_with("gp_core"))
        .map(String::from)
        .collect()
}

#[test]
fn design_lists_every_public_item_and_no_other() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let code = items_in_code(root);
    let design = items_in_design(root);
    // The reader sees what it should: a root re-export, a root alias, a module's own item, an
    // inline module's glob re-export, a feature-gated re-export; not a crate-private item.
    for known in [
        "gp_core::Model",
        "gp_core::ExactMaterial",
        "gp_core::merl::parse_header",
        "gp_core::host::format::FitReport",
        "gp_core::host::write_atomically",
    ] {
        assert!(code.contains(known), "{known} not found in {code:#?}");
    }
    assert!(!code.iter().any(|p| p.contains("fnv1a64_continue")));
    let missing: Vec<_> = code.difference(&design).collect();
    let extra: Vec<_> = design.difference(&code).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "public in the code but not in docs/DESIGN.md: {missing:#?}\n\
         in docs/DESIGN.md but not public in the code: {extra:#?}"
    );
}
