//! `gp-train bench` and `gp-train convert`, checked against independent truth: the reference
//! reproduces the training files at training points, full-N materials match it to f32
//! rounding, f16 errors sit at f16 rounding, and converted models are the bytes a direct fit
//! writes.

use gp_core::host::format::{Layout, Precision};
use gp_core::{Interpolation, Model};
use gp_train::cli::bench::bench;
use gp_train::cli::convert::convert;
use gp_train::cli::output::ReportOutputs;
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;
use gp_train::progress::Progress;
use gp_train::report::bench::{reference, BenchOptions};
use gp_train::report::probes::direction_pairs;
use gp_train::report::statistics::cosine_weighted_error;
use gpbrdf_tests::{fitted, latent_of};

fn small_fit(tag: &str) -> (std::path::PathBuf, Vec<std::path::PathBuf>, Vec<u8>) {
    let opts = FitOptions {
        max_evals: 300,
        ..FitOptions::paper()
    };
    fitted(tag, 6, "16x16x32", opts)
}

#[test]
fn the_error_measure_has_its_closed_form() {
    let pairs = direction_pairs(64, 3);
    let reference: Vec<[f64; 3]> = (0..64).map(|k| [1.0 + k as f64, 2.0, 0.5]).collect();
    let scaled: Vec<[f32; 3]> = reference
        .iter()
        .map(|r| r.map(|x| (1.25 * x) as f32))
        .collect();
    // ρ = 1.25 ρ* everywhere: the relative error is 0.25 whatever the weights.
    let e = cosine_weighted_error(&pairs, &scaled, &reference);
    assert!((e - 0.25).abs() < 1e-7, "{e}");
    let exact: Vec<[f32; 3]> = reference.iter().map(|r| r.map(|x| x as f32)).collect();
    assert_eq!(cosine_weighted_error(&pairs, &exact, &reference), 0.0);
}

#[test]
fn the_reference_at_a_training_point_is_the_training_file() {
    let (dir, paths, bytes) = small_fit("bench-reference");
    let model = Model::from_bytes(&bytes).unwrap();
    let pairs = direction_pairs(500, 9);
    for i in [0, 4] {
        let t = MerlFile::read(&paths[i]).unwrap();
        let t = t.table();
        for interp in [Interpolation::Nearest, Interpolation::Trilinear] {
            let r = reference(&model, &latent_of(&model, i), &pairs, interp).unwrap();
            for (p, &(wi, wo)) in r.iter().zip(&pairs) {
                let want = t.eval(wo.map(f64::from), wi.map(f64::from), interp);
                for c in 0..3 {
                    // Rows are stored in f32.
                    let tol = 1e-6 * want[c].abs() + 1e-30;
                    assert!(
                        (p[c] - want[c]).abs() <= tol,
                        "{i} {interp:?}: {p:?} vs {want:?}"
                    );
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_reports_every_setting_with_errors_where_precision_puts_them() {
    let (dir, _, _) = small_fit("bench-report");
    let (json, png) = (dir.join("bench.json"), dir.join("bench.png"));
    let options = BenchOptions {
        pairs: 300,
        latents: 3,
        rounds: 3,
        seed: 5,
    };
    let outputs = ReportOutputs {
        json: Some(json.clone()),
        png: Some(png.clone()),
    };
    let mut text = Vec::new();
    let r = bench(
        &dir.join("m.gpb"),
        options,
        &outputs,
        &Progress::hidden(),
        &mut text,
    )
    .unwrap();
    // f32 and f16 × nearest and trilinear × (M = 4, M = N, baked): N = 6 leaves only M = 4.
    assert_eq!(r.settings.len(), 12);
    let find = |p: Precision, m: Option<usize>, i: Interpolation| {
        r.settings
            .iter()
            .find(|s| {
                s.setting.precision == p && s.setting.capacity == m && s.setting.interpolation == i
            })
            .unwrap_or_else(|| panic!("no setting {p:?} {m:?} {i:?}"))
    };
    for i in [Interpolation::Nearest, Interpolation::Trilinear] {
        // All rows in f32: only output rounding separates a material from the f64 reference.
        let e = find(Precision::F32, Some(6), i);
        assert!(e.error_max < 1e-6, "{e:?}");
        assert!(find(Precision::F32, None, i).error_max < 1e-6);
        // f16 rows: relative rounding up to 2^-11, so the RMS error is of that order.
        let f16 = find(Precision::F16, Some(6), i).error_mean;
        assert!((1e-6..1e-3).contains(&f16), "f16 error {f16}");
        // Four rows of six: truncation shows.
        assert!(
            find(Precision::F32, Some(4), i).error_mean
                > find(Precision::F32, Some(6), i).error_mean
        );
    }
    // Each ratio is the median over rounds of the setting's time over the baseline's in the
    // same round: close to the ratio of the medians (within the rounds' spread).
    for s in &r.settings {
        assert!(s.median_ns > 0.0, "{}", s.label);
        let of_medians = s.median_ns / r.baseline_ns;
        assert!(
            (0.5..=2.0).contains(&(s.ratio / of_medians)),
            "{}: ratio {} against {} / {}",
            s.label,
            s.ratio,
            s.median_ns,
            r.baseline_ns
        );
    }
    let printed = String::from_utf8(text).unwrap();
    assert!(printed.contains("f16 M=N(6) trilinear") && printed.contains("baseline"));
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(j["settings"].as_array().unwrap().len(), 12);
    assert!(j["baseline_ns"].as_f64().unwrap() > 0.0);
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    // Bad options are errors, not panics.
    let bad = BenchOptions {
        pairs: 0,
        ..options
    };
    let e = bench(
        &dir.join("m.gpb"),
        bad,
        &outputs,
        &Progress::hidden(),
        &mut Vec::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("pairs"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn converted_models_are_the_bytes_a_direct_fit_writes() {
    let (dir, _, original) = small_fit("bench-convert");
    let m = dir.join("m.gpb");
    let mut sink = Vec::new();
    // f32 → f32 in the same layout: the same file.
    convert(
        &m,
        &dir.join("same.gpb"),
        Precision::F32,
        Layout::BinMajor,
        &mut sink,
    )
    .unwrap();
    assert!(std::fs::read(dir.join("same.gpb")).unwrap() == original);
    // Through row-major and back.
    convert(
        &m,
        &dir.join("rows.gpb"),
        Precision::F32,
        Layout::RowMajor,
        &mut sink,
    )
    .unwrap();
    convert(
        &dir.join("rows.gpb"),
        &dir.join("back.gpb"),
        Precision::F32,
        Layout::BinMajor,
        &mut sink,
    )
    .unwrap();
    assert!(std::fs::read(dir.join("back.gpb")).unwrap() == original);
    // f16: the same bytes as fitting straight to f16.
    convert(
        &m,
        &dir.join("half.gpb"),
        Precision::F16,
        Layout::BinMajor,
        &mut sink,
    )
    .unwrap();
    let opts = FitOptions {
        max_evals: 300,
        precision: Precision::F16,
        ..FitOptions::paper()
    };
    fit_to_file(
        &[dir.join("db")],
        &dir.join("direct16.gpb"),
        &opts,
        &Progress::hidden(),
    )
    .unwrap();
    assert!(
        std::fs::read(dir.join("half.gpb")).unwrap()
            == std::fs::read(dir.join("direct16.gpb")).unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
