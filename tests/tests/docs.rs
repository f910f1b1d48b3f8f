//! The documents' links resolve: every relative link `[text](path)` or `[text](path#anchor)` in
//! README.md, CHANGELOG.md, docs/*.md and gp-py/README.md names a file that exists and, for a
//! Markdown target with an anchor, a heading whose GitHub slug is that anchor. README.md stays a
//! front door of at most 250 lines.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

use gpbrdf_tests::repository_root;

/// Longest README.md, in lines.
const README_MAX_LINES: usize = 250;

/// The documents whose links are checked, as paths relative to the repository root.
fn documents(root: &Path) -> Vec<PathBuf> {
    let mut docs = Vec::new();
    for name in ["README.md", "CHANGELOG.md", "gp-py/README.md"] {
        if root.join(name).is_file() {
            docs.push(PathBuf::from(name));
        }
    }
    let mut in_docs: Vec<PathBuf> = fs::read_dir(root.join("docs"))
        .expect("docs/ is readable")
        .map(|e| e.expect("a docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .map(|p| PathBuf::from("docs").join(p.file_name().expect("a file name")))
        .collect();
    in_docs.sort();
    docs.extend(in_docs);
    docs
}

/// The text with fenced code blocks and inline code spans blanked out, so that code such as
/// `a[i](x)` is not read as a link. Line structure is kept.
fn prose(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut fence: Option<&str> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        let marker = ["```", "~~~"].into_iter().find(|m| trimmed.starts_with(m));
        match (fence, marker) {
            (None, Some(m)) => fence = Some(m),
            (Some(f), Some(m)) if f == m => fence = None,
            _ => {}
        }
        if fence.is_some() || marker.is_some() {
            out.push('\n');
            continue;
        }
        let mut in_code = false;
        for c in line.chars() {
            if c == '`' {
                in_code = !in_code;
                out.push(' ');
            } else {
                out.push(if in_code { ' ' } else { c });
            }
        }
        out.push('\n');
    }
    out
}

/// Every inline link target `(...)` that follows `]`, with the 1-based line it is on.
fn link_targets(text: &str) -> Vec<(usize, String)> {
    let mut targets = Vec::new();
    for (number, line) in prose(text).lines().enumerate() {
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i + 1 < chars.len() {
            if chars[i] == ']' && chars[i + 1] == '(' {
                let mut depth = 1;
                let mut j = i + 2;
                while j < chars.len() {
                    match chars[j] {
                        '(' => depth += 1,
                        ')' => {
                            depth -= 1;
                            if depth == 0 {
                                break;
                            }
                        }
                        _ => {}
                    }
                    j += 1;
                }
                if j < chars.len() {
                    let inner: String = chars[i + 2..j].iter().collect();
                    // A title after the target: [text](path "title").
                    let target = inner.split_whitespace().next().unwrap_or("").to_string();
                    targets.push((number + 1, target));
                }
                i = j;
            }
            i += 1;
        }
    }
    targets
}

/// GitHub's anchor for a heading: lowercase; every character that is not a letter, a digit, a
/// space, `-` or `_` removed; spaces become `-`. Non-ASCII letters and digits (ω, θ, é) stay.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a Markdown file's ATX headings, with GitHub's `-1`, `-2` … for repeats.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut fence: Option<&str> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        if let Some(m) = ["```", "~~~"].into_iter().find(|m| trimmed.starts_with(m)) {
            fence = match fence {
                None => Some(m),
                Some(f) if f == m => None,
                other => other,
            };
            continue;
        }
        if fence.is_some() {
            continue;
        }
        let hashes = trimmed.chars().take_while(|&c| c == '#').count();
        if !(1..=6).contains(&hashes) || !trimmed[hashes..].starts_with(' ') {
            continue;
        }
        // Inline markup does not reach the slug: `code`, *emphasis*, [link](target) → link.
        let title = trimmed[hashes..].trim().trim_end_matches('#').trim();
        let mut plain = String::new();
        let mut rest = title;
        while let Some(open) = rest.find('[') {
            plain.push_str(&rest[..open]);
            let after = &rest[open + 1..];
            match (after.find("]("), after.find(')')) {
                (Some(close), Some(end)) if close < end => {
                    plain.push_str(&after[..close]);
                    rest = &after[end + 1..];
                }
                _ => {
                    plain.push('[');
                    rest = after;
                }
            }
        }
        plain.push_str(rest);
        let base = slug(&plain);
        let mut anchor = base.clone();
        let mut k = 1;
        while seen.contains(&anchor) {
            anchor = format!("{base}-{k}");
            k += 1;
        }
        seen.insert(anchor);
    }
    seen
}

/// The broken links of one document: each as "file:line: target: why".
fn broken_links(root: &Path, doc: &Path) -> Vec<String> {
    let text = fs::read_to_string(root.join(doc)).expect("a document is readable UTF-8");
    let base = doc.parent().unwrap_or(Path::new(""));
    let mut broken = Vec::new();
    for (line, target) in link_targets(&text) {
        let external = target.contains("://") || target.starts_with("mailto:");
        if target.is_empty() || external {
            continue;
        }
        let (path, anchor) = match target.split_once('#') {
            Some((p, a)) => (p, Some(a)),
            None => (target.as_str(), None),
        };
        let here = format!("{}:{line}: {target}", doc.display());
        let file = if path.is_empty() {
            root.join(doc)
        } else {
            root.join(base).join(path)
        };
        if !file.exists() {
            broken.push(format!("{here}: no file {}", file.display()));
            continue;
        }
        let Some(anchor) = anchor else { continue };
        if file.extension().is_some_and(|e| e == "md") {
            let target_text = fs::read_to_string(&file).expect("a linked document is readable");
            if !anchors(&target_text).contains(anchor) {
                broken.push(format!("{here}: no heading with the anchor #{anchor}"));
            }
        }
    }
    broken
}

#[test]
fn every_relative_link_resolves_to_a_file_and_heading() {
    let root = repository_root();
    let docs = documents(&root);
    assert!(
        docs.iter().any(|d| d == Path::new("README.md")),
        "README.md is missing"
    );
    let broken: Vec<String> = docs.iter().flat_map(|d| broken_links(&root, d)).collect();
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn readme_is_a_front_door() {
    let text = fs::read_to_string(repository_root().join("README.md")).expect("README.md");
    let lines = text.lines().count();
    assert!(
        lines <= README_MAX_LINES,
        "README.md has {lines} lines; at most {README_MAX_LINES}: put detail in docs/"
    );
}

#[test]
fn slugs_follow_github() {
    assert_eq!(
        slug("Run time against error: `gp-train bench`"),
        "run-time-against-error-gp-train-bench"
    );
    assert_eq!(slug("2. The mathematics"), "2-the-mathematics");
    assert_eq!(slug("ωo first, × 3"), "ωo-first--3");
    assert_eq!(slug("Public API of gp-core"), "public-api-of-gp-core");
    assert_eq!(slug("snake_case & more"), "snake_case--more");
    let text = "# A\n## A\n```\n# not a heading\n```\n### [Linked](x.md) `code`\n";
    let a = anchors(text);
    assert!(a.contains("a") && a.contains("a-1") && a.contains("linked-code"));
    assert!(!a.contains("not-a-heading"));
}

#[test]
fn links_are_found_outside_code_only() {
    let text = "see [a](b.md#c) and `[x](y)`\n```\n[z](w)\n```\n[t](u \"title\")\n";
    let found: Vec<String> = link_targets(text).into_iter().map(|(_, t)| t).collect();
    assert_eq!(found, ["b.md#c", "u"]);
}
