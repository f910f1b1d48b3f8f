//! The C++ benchmark (examples/cpp-bench) built against libgpbrdf and run on a small model: its
//! own MERL reader (the reference formulas over an fp32 interleaved copy of an input file) must
//! agree with the model at that material's latent point, and every measure must be reported as
//! a finite time with its ratio. Times are not checked; docs/PERFORMANCE.md has the full-resolution run.
//! Basis twins of the model (K = N − 1, exact to f32 rounding, and K = 2) passed after it are
//! timed the same way and their errors against the model reported.

mod common;

use std::path::Path;

use common::*;
use gp_core::host::format::Layout;

/// A basis twin of `model` with `k` vectors (without the rows) at `out`.
fn basis_twin(model: &Path, out: &Path, k: usize) {
    gp_train::cli::convert::convert(
        model,
        out,
        None,
        Layout::BinMajor,
        Some((k, false)),
        &mut std::io::sink(),
    )
    .unwrap();
}

/// The (rel rms, rel max) the bench reports for the model `name` at `point`
/// ("interior" or "training"): its row `name bytes bake-ms point rms max bound-rms bound-max`.
fn errors(stdout: &str, name: &str, point: &str) -> (f64, f64) {
    let line = stdout
        .lines()
        .find(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            w.len() == 8 && w[0] == name && w[3] == point
        })
        .unwrap_or_else(|| panic!("no {point} error row for {name}"));
    let w: Vec<f64> = line
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    // bytes, bake ms, rms, max, bound rms, bound max
    assert_eq!(w.len(), 6, "{line}");
    assert!(w[0] > 0.0 && w[1] > 0.0, "{line}");
    assert!(w.iter().all(|v| v.is_finite() && *v >= 0.0), "{line}");
    (w[2], w[3])
}

#[test]
fn cpp_bench_agrees_with_its_own_merl_reader_and_reports_every_measure() {
    let lib_dir = build_library();
    let dir = scratch("cpp-bench");
    let n = 6;
    let (model, tables) = small_model(&dir, n, 2);
    let (exact_twin, small_twin) = (dir.join("basis-exact.gpb"), dir.join("basis-2.gpb"));
    basis_twin(&model, &exact_twin, n - 1);
    basis_twin(&model, &small_twin, 2);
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
        .arg(&exact_twin)
        .arg(&small_twin)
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
    for twin in ["basis-exact.gpb", "basis-2.gpb"] {
        for measure in ["eval, GPB_BAKE_NONE", "eval_batch of 64, GPB_BAKE_NONE"] {
            let label = format!("{twin}: {measure}");
            let line = stdout
                .lines()
                .find(|l| l.starts_with(&label))
                .unwrap_or_else(|| panic!("no line for {label}"));
            let values: Vec<f64> = line
                .split_whitespace()
                .rev()
                .take(2)
                .map(|w| w.parse().unwrap())
                .collect();
            assert!(values.iter().all(|v| v.is_finite() && *v > 0.0), "{line}");
        }
    }
    // K = N − 1 spans the centred rows: the basis gives the rows' values to f32 rounding. That
    // rounding is of the basis vectors, whose size in a bin is the brightest material's there
    // (up to ~1000 × another's in this model), so at a dim value it is larger relative to that
    // value: rms within 1e-5, the largest within 1e-3 (about 1e-4 here).
    // K = 2 drops components: reported, and larger.
    for point in ["interior", "training"] {
        let (exact_rms, exact_max) = errors(&stdout, "basis-exact.gpb", point);
        assert!(
            exact_rms <= 1e-5 && exact_max <= 1e-3,
            "{point}: {exact_rms} {exact_max}"
        );
        let (small_rms, small_max) = errors(&stdout, "basis-2.gpb", point);
        assert!(
            small_rms > exact_rms && small_max > exact_max,
            "{point}: K = 2 gives {small_rms} {small_max}, K = N - 1 {exact_rms} {exact_max}"
        );
    }
    for line in [
        "rel rms = sqrt(sum (a~ - a)^2 / sum a^2)",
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
