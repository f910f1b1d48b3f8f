//! `fit` against independent truth: a dense f64 recomputation of μ, G and L straight from the
//! input files (own parsing, own LU), finite-difference-free optimiser comparisons, determinism,
//! `--low-memory`, and corruption of every header byte.

use gp_core::host::ModelExt;
use std::path::Path;

use gp_core::host::format::{Layout, Optimizer, PlacementWeight, Precision};
use gp_core::Model;
use gp_train::fit::{fit_to_file, place, FitOptions};
use gp_train::progress::Progress;
use gpbrdf_tests::dense::{dense_gram, dense_log_likelihood, dense_z};
use gpbrdf_tests::{database, raw_pass};

#[test]
fn streaming_gram_equals_dense_and_reported_likelihood_is_recomputable() {
    let (dir, paths) = database("fit-dense", 24, "quarter");
    let z = dense_z(&paths);
    let (n, d) = (z.len(), z[0].len());
    let g = dense_gram(&z);
    let (_, pass) = raw_pass(&dir.join("db"));
    assert_eq!(pass.d(), d);
    for i in 0..n {
        for j in 0..n {
            let scale = (g[i * n + i] * g[j * n + j]).sqrt();
            let err = (pass.gram[i * n + j] - g[i * n + j]).abs() / scale;
            assert!(err <= 1e-12, "G[{i},{j}] relative error {err:e}");
        }
    }
    for optimizer in [Optimizer::Lbfgs, Optimizer::None] {
        let model_path = dir.join("m.gpb");
        let opts = FitOptions {
            dim: 3,
            optimizer,
            max_evals: 3000,
            ..FitOptions::paper()
        };
        fit_to_file(&[dir.join("db")], &model_path, &opts, &Progress::hidden()).unwrap();
        let bytes = std::fs::read(&model_path).unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        let h = model.header();
        let x: Vec<f64> = (0..n)
            .flat_map(|i| (0..3).map(move |k| (i, k)))
            .map(|(i, k)| model.latent(i, k))
            .collect();
        let want = dense_log_likelihood(&g, n, d, &x, 3, h.nugget + h.fit.jitter);
        let rel = (h.fit.log_likelihood - want).abs() / want.abs();
        assert!(
            rel <= 1e-9,
            "{optimizer:?}: reported L {} vs dense {want} ({rel:e})",
            h.fit.log_likelihood
        );
        // Names and the mean round-trip through the model.
        assert_eq!(
            model.material_name(0).unwrap(),
            paths[0].file_stem().unwrap().to_str().unwrap()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn optimisers_raise_the_likelihood_and_lbfgs_needs_fewer_evaluations() {
    let (dir, _) = database("fit-optimisers", 24, "quarter");
    let (_, pass) = raw_pass(&dir.join("db"));
    let run = |optimizer| {
        let opts = FitOptions {
            dim: 2,
            optimizer,
            max_evals: 20_000,
            ..FitOptions::paper()
        };
        place(&pass, &opts, &Progress::hidden()).unwrap().report
    };
    let hj = run(Optimizer::HookeJeeves);
    let lb = run(Optimizer::Lbfgs);
    eprintln!(
        "PCA start L = {:.6e}; Hooke-Jeeves L = {:.6e} in {} evaluations; L-BFGS L = {:.6e} in {} evaluations",
        hj.initial_log_likelihood, hj.log_likelihood, hj.evaluations, lb.log_likelihood, lb.evaluations
    );
    assert_eq!(hj.initial_log_likelihood, lb.initial_log_likelihood);
    for r in [&hj, &lb] {
        // "Well above": at least a tenth of the starting magnitude gained.
        assert!(
            r.log_likelihood - r.initial_log_likelihood > 0.1 * r.initial_log_likelihood.abs(),
            "{r:?}"
        );
    }
    assert!(
        lb.log_likelihood >= hj.log_likelihood - 1e-3 * hj.log_likelihood.abs(),
        "L-BFGS {lb:?} vs HJ {hj:?}"
    );
    assert!(lb.evaluations < hj.evaluations);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn models_are_byte_identical_across_runs_memory_modes_threads_and_layouts() {
    // More than one streaming chunk of bins (16,384).
    let (dir, _) = database("fit-determinism", 8, "24x24x48");
    let inputs = [dir.join("db")];
    let pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    };
    let (one, two) = (pool(1), pool(2));
    let paper = FitOptions {
        dim: 2,
        max_evals: 500,
        ..FitOptions::paper()
    };
    let default = FitOptions {
        dim: 2,
        max_evals: 500,
        ..FitOptions::default()
    };
    for (opts, layout, precision) in [
        // The default construction: softplus space, cosine placement, bin-major f32.
        (default, Layout::BinMajor, Precision::F32),
        (
            FitOptions {
                placement: PlacementWeight::None,
                ..paper
            },
            Layout::RowMajor,
            Precision::F32,
        ),
        (
            FitOptions {
                placement: PlacementWeight::Cosine,
                ..paper
            },
            Layout::BinMajor,
            Precision::F16,
        ),
        (
            FitOptions {
                placement: PlacementWeight::Log,
                ..paper
            },
            Layout::RowMajor,
            Precision::F16,
        ),
    ] {
        let mut files = Vec::new();
        // Two runs, --low-memory, and one and two rayon threads.
        for (k, (low_memory, threads)) in
            [(false, 0), (false, 0), (true, 0), (false, 1), (false, 2)]
                .into_iter()
                .enumerate()
        {
            let path = dir.join(format!("m{k}.gpb"));
            let opts = FitOptions {
                layout,
                precision,
                low_memory,
                ..opts
            };
            let fit = || {
                fit_to_file(&inputs, &path, &opts, &Progress::hidden()).unwrap();
            };
            match threads {
                1 => one.install(fit),
                2 => two.install(fit),
                _ => fit(),
            }
            files.push(std::fs::read(&path).unwrap());
        }
        let what = format!("{layout:?} {precision:?} {:?}", opts.space);
        assert!(files[0] == files[1], "{what}: two runs differ");
        assert!(files[0] == files[2], "{what}: --low-memory differs");
        assert!(files[3] == files[4], "{what}: 1 and 2 threads differ");
        assert!(
            files[0] == files[3],
            "{what}: 1 thread differs from the default pool"
        );
        let model = Model::from_bytes(&files[0]).unwrap();
        model.verify_payload().unwrap();
        assert_eq!((model.layout(), model.precision()), (layout, precision));
        // convert to the other layout gives the bytes of a direct fit in that layout.
        let other = match layout {
            Layout::RowMajor => Layout::BinMajor,
            Layout::BinMajor => Layout::RowMajor,
        };
        let converted =
            gp_train::model_file::convert::converted_bytes(&model, precision, other).unwrap();
        let direct = dir.join("direct.gpb");
        let opts = FitOptions {
            layout: other,
            precision,
            ..opts
        };
        fit_to_file(&inputs, &direct, &opts, &Progress::hidden()).unwrap();
        assert!(
            converted == std::fs::read(&direct).unwrap(),
            "{what}: convert to {other:?} differs from a direct {other:?} fit"
        );
    }
    // The Gram matrix itself, with one and with two threads.
    let grams: Vec<Vec<f64>> = [&one, &two]
        .iter()
        .map(|pool| pool.install(|| raw_pass(&dir.join("db")).1.gram))
        .collect();
    assert!(
        grams[0]
            .iter()
            .map(|v| v.to_bits())
            .eq(grams[1].iter().map(|v| v.to_bits())),
        "the Gram matrix differs between 1 and 2 threads"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn inspect_error(bytes: &[u8], dir: &Path) -> String {
    let path = dir.join("corrupt.gpb");
    std::fs::write(&path, bytes).unwrap();
    let err = gp_train::cli::inspect::inspect(&path, false, false, &mut Vec::new())
        .expect_err("corrupt model accepted");
    let msg = err.to_string();
    assert!(msg.contains("corrupt.gpb"), "{msg}");
    msg
}

#[test]
fn every_header_byte_flip_and_truncation_is_a_clear_error() {
    let (dir, _) = database("fit-corrupt", 4, "6x6x12");
    let path = dir.join("m.gpb");
    fit_to_file(
        &[dir.join("db")],
        &path,
        &FitOptions {
            max_evals: 50,
            ..FitOptions::paper()
        },
        &Progress::hidden(),
    )
    .unwrap();
    let good = std::fs::read(&path).unwrap();
    let model = Model::from_bytes(&good).unwrap();
    let payload_start = model.header().names.offset as usize;
    let mut messages = std::collections::BTreeSet::new();
    for at in 0..payload_start {
        for mask in [0x01u8, 0x80, 0xFF] {
            let mut bad = good.clone();
            bad[at] ^= mask;
            assert!(
                Model::from_bytes(&bad).is_err(),
                "flip {mask:#x} at byte {at} accepted"
            );
        }
        let mut bad = good.clone();
        bad[at] ^= 0x10;
        messages.insert(
            inspect_error(&bad, &dir)
                .split(": ")
                .last()
                .unwrap()
                .to_string(),
        );
    }
    eprintln!("distinct messages: {messages:#?}");
    assert!(messages.iter().any(|m| m.contains("checksum")));
    assert!(messages.iter().any(|m| m.contains("magic")));
    assert!(messages.iter().any(|m| m.contains("version")));
    // Truncation anywhere (every header byte, then every 61st byte of the payload).
    for len in (0..payload_start)
        .chain((payload_start..good.len()).step_by(61))
        .chain([good.len() - 1])
    {
        let err = Model::from_bytes(&good[..len])
            .map(|_| ())
            .expect_err(&format!("truncated to {len} of {} accepted", good.len()));
        assert!(!err.to_string().is_empty());
    }
    let msg = inspect_error(&good[..good.len() - 1], &dir);
    assert!(msg.contains("truncated"), "{msg}");
    // A flipped payload byte passes structural checks but fails verification.
    let mut bad = good.clone();
    let last = bad.len() - 1;
    bad[last] ^= 1;
    let m = Model::from_bytes(&bad).unwrap();
    assert_eq!(m.verify_payload(), Err(gp_core::Error::PayloadChecksum));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--low-memory` reads the inputs again while the model is written: an input that fails then is
/// reported as that input, with its byte offset, not as a failure of the output; the output is
/// not created and no temporary is left beside it.
#[test]
fn an_input_failing_while_the_model_is_written_keeps_its_path_and_offset() {
    use gp_train::fit::write_fitted;
    use gp_train::Error;
    let (dir, _) = database("fit-origin", 5, "8x8x16");
    let (set, pass) = raw_pass(&dir.join("db"));
    let opts = FitOptions {
        max_evals: 50,
        ..FitOptions::paper()
    };
    let placement = place(&pass, &opts, &Progress::hidden()).unwrap();
    // The third input is cut short after the Gram pass read it.
    let victim = set.paths[2].clone();
    let len = std::fs::metadata(&victim).unwrap().len();
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(&victim)
        .unwrap();
    f.set_len(len - 100).unwrap();
    for layout in [Layout::BinMajor, Layout::RowMajor] {
        let out = dir.join("m.gpb");
        let opts = FitOptions { layout, ..opts };
        let err = write_fitted(&out, &set, &pass, &placement, &opts, &[]).unwrap_err();
        match &err {
            Error::Format { path, offset, .. } => {
                assert_eq!(path, &victim, "{layout:?}: {err}");
                assert!(
                    *offset > 12 && *offset <= len,
                    "{layout:?}: offset {offset}"
                );
            }
            other => panic!("{layout:?}: expected the input's format error, got {other:?}"),
        }
        assert!(
            err.to_string().contains(&*victim.to_string_lossy()),
            "{err}"
        );
        assert!(
            !out.exists(),
            "{layout:?}: a failed write created the output"
        );
        let litter: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(
            litter.is_empty(),
            "{layout:?}: temporaries left: {litter:?}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The valid mask bin by bin, and the stored mean value by value, against the input files read
/// independently (`dense_z_and_bins`). The inputs miss different bins, in different materials
/// and on each of the three channels, including runs across the chunks the Gram pass reads.
#[test]
fn valid_mask_and_mean_match_the_inputs_bin_by_bin() {
    let (dir, paths) = database("fit-mask", 5, "8x8x16");
    let bins = 8 * 8 * 16;
    // (material, channel, bins it misses)
    let holes: [(usize, usize, Vec<usize>); 5] = [
        (0, 0, vec![0, 3, 100]),
        (1, 1, vec![100, 200, 511, 512]),
        (2, 2, vec![7, bins - 1]),
        (3, 1, (300..340).collect()),
        (4, 2, vec![650, 651, 900]),
    ];
    let (_, natural) = gpbrdf_tests::dense::dense_z_and_bins(&paths);
    for (i, c, missing) in &holes {
        let mut bytes = std::fs::read(&paths[*i]).unwrap();
        for b in missing {
            let at = 12 + 8 * (c * bins + b);
            bytes[at..at + 8].copy_from_slice(&(-1.0f64).to_le_bytes());
        }
        std::fs::write(&paths[*i], bytes).unwrap();
    }
    let (z, valid) = gpbrdf_tests::dense::dense_z_and_bins(&paths);
    let expected_missing: std::collections::BTreeSet<usize> =
        holes.iter().flat_map(|h| h.2.iter().copied()).collect();
    let expected: Vec<usize> = natural
        .into_iter()
        .filter(|b| !expected_missing.contains(b))
        .collect();
    assert_eq!(valid, expected, "the set-up's own mask");
    assert!(valid.len() < bins - expected_missing.len() + 1);
    let model_path = dir.join("m.gpb");
    let opts = FitOptions {
        max_evals: 100,
        ..FitOptions::paper()
    };
    fit_to_file(&[dir.join("db")], &model_path, &opts, &Progress::hidden()).unwrap();
    let bytes = std::fs::read(&model_path).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let mask: Vec<usize> = (0..bins).filter(|&b| model.is_valid_bin(b)).collect();
    assert_eq!(mask, valid, "the model's valid bins against the inputs'");
    assert_eq!(model.header().valid_bins, valid.len() as u64);
    // The mean of the inputs (the paper's space is physical), at every valid bin and channel.
    let n = z.len();
    let mean_scale = model.row_scale(n);
    for c in 0..3 {
        for (k, &b) in valid.iter().enumerate() {
            let want = (0..n).map(|i| z[i][c * valid.len() + k]).sum::<f64>() / n as f64;
            let got = model.mean_value(c, b) as f64 * mean_scale;
            assert!(
                (got - want).abs() <= 1e-6 * want.abs().max(1e-6),
                "mean at bin {b} channel {c}: {got} against {want}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
