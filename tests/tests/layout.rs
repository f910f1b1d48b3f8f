//! The shape of every crate's source tree (`gpbrdf_tests::layout` reads it): no file longer
//! than 500 lines (Rust sources of every target, and the Python package's modules and tests),
//! no two modules of one crate that use each other, and in gp-train no stage that uses a later
//! one (the data-flow order README and `docs/DESIGN.md` describe).

use std::path::{Path, PathBuf};

use gpbrdf_tests::layout::{
    code_only, crate_roots, cycles, files, long_files, module_graph, paths, MAX_LINES,
};
use gpbrdf_tests::repository_root;

/// Every crate of the repository: the workspace's members, the no_std link check and the fuzz
/// targets.
const CRATES: [&str; 7] = [
    "gp-core",
    "gp-train",
    "gp-ffi",
    "gp-py",
    "tests",
    "ci/nostd-check",
    "fuzz",
];

/// gp-train's stages in data-flow order; a stage may use earlier stages and the shared modules
/// (`error`, `progress`, `random`) only.
const STAGES: [&str; 10] = [
    "io",
    "brdf",
    "synth",
    "model_file",
    "fit",
    "project",
    "picture",
    "report",
    "serve",
    "cli",
];

/// Every Rust source of a crate's targets (and, for gp-py, its Python files; for gp-train, the
/// explorer page's scripts).
fn sources(crate_dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["src", "tests", "benches", "examples", "fuzz_targets"] {
        out.extend(files(&crate_dir.join(dir), "rs"));
        out.extend(files(&crate_dir.join(dir), "js"));
    }
    if crate_dir.ends_with("gp-py") {
        out.extend(files(crate_dir, "py"));
    }
    out
}

#[test]
fn no_source_file_is_longer_than_500_lines() {
    let root = repository_root();
    let mut problems = Vec::new();
    let mut seen = 0;
    for name in CRATES {
        let all = sources(&root.join(name));
        seen += all.len();
        for (file, n) in long_files(&all) {
            let file = file
                .strip_prefix(&root)
                .unwrap_or(&file)
                .display()
                .to_string();
            problems.push(format!("{file} has {n} lines (at most {MAX_LINES})"));
        }
    }
    assert!(seen > 100, "only {seen} source files found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn no_two_modules_of_one_crate_use_each_other() {
    let root = repository_root();
    let mut problems = Vec::new();
    let mut trees = 0;
    for name in CRATES {
        for tree in crate_roots(&root.join(name)) {
            trees += 1;
            let at = tree
                .strip_prefix(&root)
                .unwrap_or(&tree)
                .display()
                .to_string();
            problems.extend(
                cycles(&module_graph(&tree))
                    .into_iter()
                    .map(|c| format!("{at}: {c} use each other")),
            );
        }
    }
    assert!(trees >= 7, "only {trees} module trees found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

fn stage(module: &str) -> Option<usize> {
    let top = module.split("::").next()?;
    STAGES.iter().position(|s| *s == top)
}

#[test]
fn gp_train_stages_use_only_earlier_stages() {
    let graph = module_graph(&repository_root().join("gp-train/src"));
    // The scanner sees what it should: a known use, across stages and within one.
    assert!(graph["cli::fit"].contains("fit"), "{:?}", graph["cli::fit"]);
    assert!(graph["fit::placement"].contains("fit::gram"));
    assert!(graph.len() > 40, "only {} modules found", graph.len());
    let mut problems = Vec::new();
    for (a, used) in &graph {
        for b in used {
            if let (Some(sa), Some(sb)) = (stage(a), stage(b)) {
                if sb > sa {
                    problems.push(format!("{a} (stage {}) uses the later {b}", STAGES[sa]));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_scanner_finds_paths_groups_and_their_starts() {
    let p = paths("use crate::fit::gram::{gram_pass, X}; let y = super::options::A::new(); a::b");
    let joined: Vec<String> = p.iter().map(|s| s.join("::")).collect();
    assert_eq!(
        joined,
        [
            "crate::fit::gram::gram_pass",
            "crate::fit::gram::X",
            "super::options::A::new",
            "a::b"
        ]
    );
    let p = paths("use crate::{a, b::{c::D, e as f}, g::*};");
    let joined: Vec<String> = p.iter().map(|s| s.join("::")).collect();
    assert_eq!(
        joined,
        ["crate::a", "crate::b::c::D", "crate::b::e", "crate::g"]
    );
    // Comments, strings and characters are not code; lifetimes are.
    let code = code_only("let s = \"crate::a\"; // crate::b\nlet c = '{'; fn f<'a>(x: &'a str) {}");
    assert!(!code.contains("crate::"), "{code}");
    assert_eq!(
        code.matches('{').count(),
        code.matches('}').count(),
        "{code}"
    );
    assert!(code.contains("<'a>"), "{code}");
}

/// Writes `files` (path, text) under a fresh folder and returns it.
fn tree_of(tag: &str, files: &[(&str, String)]) -> PathBuf {
    let dir = gpbrdf_tests::scratch_dir(tag);
    for (path, text) in files {
        let path = dir.join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

#[test]
fn the_checks_catch_a_cycle_and_a_long_file() {
    let long: String = (0..=MAX_LINES).map(|i| format!("// line {i}\n")).collect();
    let dir = tree_of(
        "layout-mutants",
        &[
            (
                "src/lib.rs",
                "mod a;\nmod b;\nmod c;\nmod d;\nmod e;\n".into(),
            ),
            // a and b use each other: one through a `use` group, one in code.
            ("src/a.rs", "use crate::{b::Thing, c};\n".into()),
            ("src/b.rs", "fn f() { super::a::g() }\n".into()),
            // A facade is not a use: c re-exports d, d uses c.
            ("src/c.rs", "pub use crate::d::Other;\n".into()),
            ("src/d.rs", "use crate::c::Item;\n".into()),
            // An inline test module's `super` is its own file: e uses nothing.
            (
                "src/e.rs",
                "#[cfg(test)]\nmod tests {\n    use super::x;\n    fn t() { super::y() }\n}\n"
                    .into(),
            ),
            ("src/long.rs", long),
            ("tests/short.rs", "// short\n".into()),
        ],
    );
    let graph = module_graph(&dir.join("src"));
    assert_eq!(cycles(&graph), ["a <-> b"], "{graph:?}");
    assert!(graph["e"].is_empty(), "{graph:?}");
    let long = long_files(&sources(&dir));
    assert_eq!(long.len(), 1, "{long:?}");
    assert!(long[0].0.ends_with("src/long.rs") && long[0].1 == MAX_LINES + 1);
    let _ = std::fs::remove_dir_all(dir);
}
