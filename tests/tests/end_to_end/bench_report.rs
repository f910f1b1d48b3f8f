//! `gp-train bench` and `gp-train convert`, checked against independent truth: the reference
//! reproduces the training files at training points, full-N materials match it to f32
//! rounding, f16 errors sit at f16 rounding, basis twins are exact at K = N − 1 and lose
//! accuracy monotonically as K falls, and converted models are the bytes a direct fit writes.

use gp_core::host::format::{Layout, Precision};
use gp_core::{Interpolation, Model};
use gp_train::cli::bench::{bench, parse_basis};
use gp_train::cli::convert::convert;
use gp_train::cli::output::ReportOutputs;
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;
use gp_train::progress::Progress;
use gp_train::report::bench::{reference, BenchOptions, SettingResult};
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
        basis: Some(Vec::new()),
    };
    let outputs = ReportOutputs {
        json: Some(json.clone()),
        png: Some(png.clone()),
    };
    let mut text = Vec::new();
    let r = bench(
        &dir.join("m.gpb"),
        options.clone(),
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
        ..options.clone()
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
    // So is a basis size outside 1..=N.
    let bad = BenchOptions {
        basis: Some(vec![2, 7]),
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
    assert!(e.contains("--basis 7"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn basis_twins_are_exact_at_n_minus_one_and_lose_accuracy_as_k_falls() {
    let opts = FitOptions {
        max_evals: 300,
        ..FitOptions::paper()
    };
    let (dir, _, _) = fitted("bench-basis", 12, "16x16x32", opts);
    let (json, png) = (dir.join("bench.json"), dir.join("bench.png"));
    let ks = [2, 4, 8, 11];
    let options = BenchOptions {
        pairs: 300,
        latents: 3,
        rounds: 1,
        seed: 5,
        basis: Some(vec![11, 2, 8, 4, 4]),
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
    assert_eq!(r.basis_sizes, ks, "sorted, without repeats");
    assert!(r.basis_factor_s.unwrap() >= 0.0);
    assert_eq!(r.training_materials.len(), 3);
    // Every row setting (N = 12 leaves M = 4 and 8: 2 precisions × 2 modes × 4) and, per K
    // and precision, nearest, trilinear and baked nearest.
    assert_eq!(r.settings.len(), 16 + ks.len() * 2 * 3);
    let find = |k: usize, p: Precision, i: Interpolation, baked: bool| -> &SettingResult {
        r.settings
            .iter()
            .find(|s| {
                s.setting.basis == Some(k)
                    && s.setting.precision == p
                    && s.setting.interpolation == i
                    && s.setting.capacity.is_none() == baked
            })
            .unwrap_or_else(|| panic!("no basis setting {k} {p:?} {i:?} {baked}"))
    };
    let modes = [
        (Interpolation::Nearest, false),
        (Interpolation::Trilinear, false),
        (Interpolation::Nearest, true),
    ];
    for (i, baked) in modes {
        // K = N − 1 spans the centred rows: the twin is the model, to f32 rounding, measured
        // against the bench's own f64 reference.
        let exact = find(11, Precision::F32, i, baked);
        assert!(
            exact.error_max <= 1e-5 && exact.training_error_max <= 1e-5,
            "{exact:?}"
        );
        assert!(exact.rows_mean == 11.0, "{exact:?}");
        // f16 basis vectors: f16 rounding.
        let half = find(11, Precision::F16, i, baked);
        assert!(half.error_mean < 1e-2, "{half:?}");
        // Two vectors of eleven: truncation shows.
        let small = find(2, Precision::F32, i, baked);
        assert!(small.error_mean > exact.error_mean, "{small:?}");
        assert!(small.training_error_mean > exact.training_error_mean);
        for w in ks.windows(2) {
            let (a, b) = (
                find(w[0], Precision::F32, i, baked),
                find(w[1], Precision::F32, i, baked),
            );
            // More vectors, no larger error; the reported bound (the data-space RMS of the
            // components left out, the same function of K at the same points) never grows.
            assert!(b.error_mean <= a.error_mean + 1e-6, "{a:?}\n{b:?}");
            assert!(b.training_error_mean <= a.training_error_mean + 1e-6);
            assert!(b.bound_rms_mean <= a.bound_rms_mean * (1.0 + 1e-9) + 1e-12);
            assert!(b.training_bound_rms_mean <= a.training_bound_rms_mean * (1.0 + 1e-9) + 1e-12);
        }
        assert!(small.bound_rms_mean > 0.0 && small.training_bound_rms_mean > 0.0);
        assert!(
            exact.bound_rms_mean <= 1e-3 * small.bound_rms_mean,
            "{exact:?}"
        );
        assert_eq!(exact.bake_ms.is_some(), baked);
    }
    // Sizes: a twin of K < N / 2 vectors and no rows is smaller than the exact model; f16
    // halves the vectors.
    let exact_bytes = r.model_bytes;
    let rows = r
        .settings
        .iter()
        .find(|s| s.setting.basis.is_none() && s.setting.precision == Precision::F32)
        .unwrap();
    assert_eq!(rows.model_bytes, exact_bytes);
    for k in [2, 4] {
        let (f32_twin, f16_twin) = (
            find(k, Precision::F32, Interpolation::Nearest, false).model_bytes,
            find(k, Precision::F16, Interpolation::Nearest, false).model_bytes,
        );
        assert!(
            f32_twin < exact_bytes,
            "K = {k}: {f32_twin} vs {exact_bytes}"
        );
        assert!(f16_twin < f32_twin);
    }
    // Row settings at training points: the kriging weights pick the material's own row.
    let all_rows = r
        .settings
        .iter()
        .find(|s| s.label == "f32 M=N(12) nearest")
        .unwrap();
    assert!(all_rows.training_error_max < 1e-6, "{all_rows:?}");
    let printed = String::from_utf8(text).unwrap();
    for label in ["f32 basis K=2 nearest", "f16 basis K=11 baked nearest"] {
        assert!(printed.contains(label), "{label} not in\n{printed}");
    }
    assert!(printed.contains("factored once at K = 11"));
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    for field in [
        "training_materials",
        "training_latents",
        "basis_sizes",
        "basis_factor_s",
    ] {
        assert!(!j[field].is_null(), "{field}");
    }
    assert!(j["model_bytes"].as_u64().unwrap() > 0);
    let settings = j["settings"].as_array().unwrap();
    assert_eq!(settings.len(), r.settings.len());
    for s in settings {
        for field in [
            "training_error_mean",
            "training_error_max",
            "bound_rms_mean",
            "training_bound_rms_mean",
            "model_bytes",
        ] {
            assert!(s[field].is_number(), "{field} in {s}");
        }
        assert!(s.get("bake_ms").is_some() && s["setting"].get("basis").is_some());
    }
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn basis_sizes_parse_as_the_cli_takes_them() {
    assert_eq!(parse_basis(None).unwrap(), None);
    assert_eq!(parse_basis(Some("none")).unwrap(), Some(vec![]));
    assert_eq!(parse_basis(Some("")).unwrap(), Some(vec![]));
    assert_eq!(
        parse_basis(Some("8, 16,99")).unwrap(),
        Some(vec![8, 16, 99])
    );
    assert!(parse_basis(Some("8,x")).is_err());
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
        Some(Precision::F32),
        Layout::BinMajor,
        None,
        &mut sink,
    )
    .unwrap();
    assert!(std::fs::read(dir.join("same.gpb")).unwrap() == original);
    // Through row-major and back.
    convert(
        &m,
        &dir.join("rows.gpb"),
        Some(Precision::F32),
        Layout::RowMajor,
        None,
        &mut sink,
    )
    .unwrap();
    convert(
        &dir.join("rows.gpb"),
        &dir.join("back.gpb"),
        Some(Precision::F32),
        Layout::BinMajor,
        None,
        &mut sink,
    )
    .unwrap();
    assert!(std::fs::read(dir.join("back.gpb")).unwrap() == original);
    // f16: the same bytes as fitting straight to f16.
    convert(
        &m,
        &dir.join("half.gpb"),
        Some(Precision::F16),
        Layout::BinMajor,
        None,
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
