//! Load: `tests/c/soak.c` runs evaluator threads (eval, eval_batch, sample and pdf of a shared
//! unbaked, fully baked and lazily baked material, each result compared bit for bit with a
//! single-threaded evaluation made first) beside churn threads that open and free models and
//! create and free materials of every bake kind, for a bounded time. Natively with 4 + 2 threads
//! for 2 s; under valgrind memcheck at 2 + 1 threads for 0.3 s; and under helgrind at 2 + 1
//! threads for 0.3 s without the shared lazy material, which must report no race.
//!
//! helgrind does not model atomics: the lazy bake's blocks are claimed and published with
//! compare-and-swap and acquire/release, so every cross-thread read of a lazily filled block
//! looks like a race to it (207,351 reports from 48 contexts in a 0.5 s run). The shared lazy
//! material is checked natively (bit-exact against one thread) and under memcheck instead; the
//! churn threads still create and use lazy materials of their own under helgrind.

mod common;

use common::*;

fn summary(stdout: &[u8]) -> (u64, u64) {
    let text = String::from_utf8_lossy(stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("soak:"))
        .unwrap_or_else(|| panic!("no summary in {text}"));
    // "… s: R evaluation rounds (C results compared), K create/free rounds"
    let numbers: Vec<u64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|w| w.parse().ok())
        .collect();
    eprintln!("{line}");
    let n = numbers.len();
    (numbers[n - 3], numbers[n - 1])
}

#[test]
fn threads_agree_with_one_thread_while_others_create_and_free() {
    let lib_dir = build_library();
    let dir = scratch("soak");
    let (model, _) = small_model(&dir, 6, 2);
    let exe = dir.join("soak");
    compile(
        "cc",
        &["-std=c11", "-O2"],
        &[root().join("gp-ffi/tests/c/soak.c")],
        &lib_dir,
        &exe,
    );
    let out = std::process::Command::new(&exe)
        .arg(&model)
        .args(["2", "4", "2"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (evaluated, churned) = summary(&out.stdout);
    assert!(evaluated >= 4 && churned >= 2, "every thread ran");
    if valgrind_available() {
        let out = run_under_valgrind(&exe, &[model.clone(), "0.3".into(), "2".into(), "1".into()]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        summary(&out.stdout);
        let out = run_under_helgrind(
            &exe,
            &[
                model.clone(),
                "0.3".into(),
                "2".into(),
                "1".into(),
                "0".into(),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        summary(&out.stdout);
    } else {
        eprintln!("SKIPPED: valgrind not installed; memcheck and helgrind not run");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
