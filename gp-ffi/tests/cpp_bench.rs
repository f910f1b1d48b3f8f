//! The C++ benchmark (examples/cpp-bench) built against libgpbrdf and run on a small model: its
//! own MERL reader (the reference formulas over an fp32 interleaved copy of an input file) must
//! agree with the model at that material's latent point, and every measure must be reported as
//! a finite time with its ratio. Times are not checked; docs/PERFORMANCE.md has the full-resolution run.

mod common;

use common::*;

#[test]
fn cpp_bench_agrees_with_its_own_merl_reader_and_reports_every_measure() {
    let lib_dir = build_library();
    let dir = scratch("cpp-bench");
    let (model, tables) = small_model(&dir, 6, 2);
    let exe = dir.join("bench");
    compile(
        "c++",
        &["-std=c++17", "-O2"],
        &[root().join("examples/cpp-bench/bench.cpp")],
        &lib_dir,
        &exe,
    );
    let output = std::process::Command::new(&exe)
        .arg(&model)
        .arg(&tables[2])
        .args(["4096", "3"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout).to_string();
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    eprintln!("{stdout}");
    // "agreement at …: D of C values differ by more than 1e-5 relative (largest E)"
    let agreement = stdout
        .lines()
        .find(|l| l.starts_with("agreement at"))
        .expect("the material was found by name");
    let numbers: Vec<f64> = agreement
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    let (differing, compared) = (numbers[0], numbers[1]);
    assert!(compared > 4096.0, "{agreement}");
    // Only pairs within rounding of a bin edge may fall in another bin than the reader's.
    assert!(differing <= 1e-3 * compared, "{agreement}");
    for measure in [
        "client MERL nearest",
        "eval, GPB_BAKE_NONE",
        "eval_batch of 64, GPB_BAKE_NONE",
        "eval, GPB_BAKE_FULL",
        "sample, GPB_BAKE_NONE",
        "sample, GPB_BAKE_FULL",
        "pdf, GPB_BAKE_FULL",
        "sample_batch of 64, GPB_BAKE_NONE",
        "sample_batch of 64, GPB_BAKE_FULL",
        "pdf_batch of 64, GPB_BAKE_FULL",
    ] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(measure))
            .unwrap_or_else(|| panic!("no line for {measure}"));
        let values: Vec<f64> = line
            .split_whitespace()
            .rev()
            .take(2)
            .map(|w| w.parse().unwrap())
            .collect();
        assert!(values.iter().all(|v| v.is_finite() && *v > 0.0), "{line}");
    }
    for line in [
        "full bake",
        "first 256^2 sphere",
        "sample =",
        "batch = per-element loop",
    ] {
        assert!(stdout.contains(line), "no {line} line");
    }
    // Bad arguments are errors with a message, not crashes.
    let bad = std::process::Command::new(&exe)
        .arg(&model)
        .arg(dir.join("missing.binary"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("cannot open"));
    std::fs::remove_dir_all(&dir).unwrap();
}
