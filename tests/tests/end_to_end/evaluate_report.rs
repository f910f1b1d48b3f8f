//! `gp-train evaluate` against a dense f64 recomputation from the files: leave-one-out errors of
//! the GP at the reported latent points, PCA leave-one-out by an SVD of the data itself, the
//! nugget limit, and the negative fraction at the reported random points.

use gp_core::{Model, TableShape};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::inputs::InputSet;
use gp_train::progress::Progress;
use gp_train::report::evaluate::{evaluate, EvaluateOptions};
use gpbrdf_tests::dense::{dense_z_and_bins, lu_logdet_solve};
use gpbrdf_tests::{database, latent_of};
use nalgebra::DMatrix;

const NUGGET: f64 = 1e-4;

fn kernel(a: &[f64], b: &[f64]) -> f64 {
    (-0.5 * a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>()).exp()
}

/// m(q) = μ + Σ wᵢ (Zᵢ − μ) over `rows` at latent `points`, w = (K + δI)⁻¹ k(q), by LU.
fn predict(
    rows: &[&Vec<f64>],
    points: &[Vec<f64>],
    q: &[f64],
    diagonal_k: Option<usize>,
) -> Vec<f64> {
    let n = rows.len();
    let mut k = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            k[i * n + j] = kernel(&points[i], &points[j]) + if i == j { NUGGET } else { 0.0 };
        }
    }
    let kq: Vec<f64> = (0..n)
        .map(|i| kernel(&points[i], q) + if diagonal_k == Some(i) { NUGGET } else { 0.0 })
        .collect();
    let (_, w) = lu_logdet_solve(&k, &kq, n, 1);
    let d = rows[0].len();
    let mu: Vec<f64> = (0..d)
        .map(|c| rows.iter().map(|r| r[c]).sum::<f64>() / n as f64)
        .collect();
    (0..d)
        .map(|c| mu[c] + (0..n).map(|i| w[i] * (rows[i][c] - mu[c])).sum::<f64>())
        .collect()
}

fn weighted_relative(got: &[f64], want: &[f64], w: &[f64]) -> f64 {
    let num: f64 = got
        .iter()
        .zip(want)
        .zip(w)
        .map(|((g, t), w)| w * (g - t).powi(2))
        .sum();
    let den: f64 = want.iter().zip(w).map(|(t, w)| w * t * t).sum();
    (num / den).sqrt()
}

#[test]
fn evaluate_matches_a_dense_recomputation() {
    let (dir, paths) = database("evaluate-dense", 6, "16x16x32");
    let fit = FitOptions {
        dim: 2,
        max_evals: 300,
        ..FitOptions::default()
    };
    fit_to_file(
        &[dir.join("db")],
        &dir.join("m.gpb"),
        &fit,
        &Progress::hidden(),
    )
    .unwrap();
    let bytes = std::fs::read(dir.join("m.gpb")).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let options = EvaluateOptions {
        dims: vec![2],
        max_evals: 300,
        loo_evals: 0,
        random_points: 5,
        ..EvaluateOptions::default()
    };
    let set = InputSet::open(&[dir.join("db")]).unwrap();
    let r = evaluate(&set, &options, &Progress::hidden()).unwrap();
    let d = &r.dims[0];
    // The same fit as `fit` with the same options.
    assert_eq!(d.log_likelihood, model.header().fit.log_likelihood);
    assert!(d.exact_max_relative < 1e-6, "{}", d.exact_max_relative);

    let (z, bins) = dense_z_and_bins(&paths);
    let shape = TableShape::new(16, 16, 32, 3).unwrap();
    let w: Vec<f64> = (0..3)
        .flat_map(|_| {
            bins.iter().map(|&b| {
                let (wi, wo) = shape.bin_angles(shape.bin_at(b)).to_directions();
                (wi[2] * wo[2]).max(0.0)
            })
        })
        .collect();
    let n = z.len();
    let latents: Vec<Vec<f64>> = (0..n).map(|i| latent_of(&model, i)).collect();
    for j in 0..n {
        let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
        let rows: Vec<&Vec<f64>> = others.iter().map(|&i| &z[i]).collect();
        let pts: Vec<Vec<f64>> = others.iter().map(|&i| latents[i].clone()).collect();
        // GP: the error at the reported projection.
        let m = predict(&rows, &pts, &d.loo_latent[j], None);
        let want = weighted_relative(&m, &z[j], &w);
        assert!(
            (d.loo[j] - want).abs() <= 1e-6 * want,
            "GP {j}: {} vs {want}",
            d.loo[j]
        );
        // PCA: SVD of the weighted, centred data of the others.
        let cols = z[0].len();
        let mu: Vec<f64> = (0..cols)
            .map(|c| rows.iter().map(|r| r[c]).sum::<f64>() / (n - 1) as f64)
            .collect();
        let y = DMatrix::from_fn(n - 1, cols, |i, c| (rows[i][c] - mu[c]) * w[c].sqrt());
        let svd = y.svd(false, true);
        let vt = svd.v_t.unwrap();
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
        let target: Vec<f64> = (0..cols).map(|c| (z[j][c] - mu[c]) * w[c].sqrt()).collect();
        let mut res = target.clone();
        for &k in order.iter().take(2) {
            let p: f64 = (0..cols).map(|c| vt[(k, c)] * target[c]).sum();
            for c in 0..cols {
                res[c] -= p * vt[(k, c)];
            }
        }
        let norm: f64 = (0..cols)
            .map(|c| w[c] * z[j][c] * z[j][c])
            .sum::<f64>()
            .sqrt();
        let want = res.iter().map(|r| r * r).sum::<f64>().sqrt() / norm;
        assert!(
            (d.pca[j] - want).abs() <= 1e-6 * want,
            "PCA {j}: {} vs {want}",
            d.pca[j]
        );
    }
    // The nugget limit next to each material, averaged.
    let all: Vec<&Vec<f64>> = z.iter().collect();
    let limit: f64 = (0..n)
        .map(|i| weighted_relative(&predict(&all, &latents, &latents[i], None), &z[i], &w))
        .sum::<f64>()
        / n as f64;
    assert!(
        (d.limit.mean - limit).abs() <= 1e-6 * limit,
        "{} vs {limit}",
        d.limit.mean
    );
    // And exactly at the material (the nugget in k): the input itself.
    let at = predict(&all, &latents, &latents[0], Some(0));
    assert!(weighted_relative(&at, &z[0], &w) < 1e-9);
    // Negative fraction at the random points.
    for (p, q) in d.random_latents.iter().enumerate() {
        let m = predict(&all, &latents, q, None);
        let negative = m.iter().filter(|v| **v < 0.0).count() as f64 / m.len() as f64;
        let got = d.negative_fraction.max.max(0.0);
        assert!(
            got >= negative - 1e-12,
            "point {p}: max {got} below {negative}"
        );
    }
    let fractions: Vec<f64> = d
        .random_latents
        .iter()
        .map(|q| {
            let m = predict(&all, &latents, q, None);
            m.iter().filter(|v| **v < 0.0).count() as f64 / m.len() as f64
        })
        .collect();
    let mean = fractions.iter().sum::<f64>() / fractions.len() as f64;
    assert!(
        (d.negative_fraction.mean - mean).abs() <= 2.0 / z[0].len() as f64,
        "{} vs {mean}",
        d.negative_fraction.mean
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn refitting_without_the_material_and_more_dimensions_do_not_hurt_the_gp() {
    let (dir, _) = database("evaluate-dims", 8, "16x16x32");
    let set = InputSet::open(&[dir.join("db")]).unwrap();
    let options = EvaluateOptions {
        dims: vec![1, 3],
        max_evals: 400,
        loo_evals: 50,
        random_points: 4,
        ..EvaluateOptions::default()
    };
    let r = evaluate(&set, &options, &Progress::hidden()).unwrap();
    for d in &r.dims {
        assert_eq!(d.loo.len(), 8);
        assert!(d
            .loo
            .iter()
            .chain(&d.pca)
            .all(|e| e.is_finite() && *e >= 0.0));
        assert!((0.0..=1.0).contains(&d.negative_fraction.max));
        assert!(d.max_albedo.is_finite());
    }
    // More components can only explain more: PCA's residual never grows with d.
    for j in 0..8 {
        assert!(r.dims[1].pca[j] <= r.dims[0].pca[j] * (1.0 + 1e-9));
    }
    let bad = EvaluateOptions {
        dims: vec![0],
        ..options.clone()
    };
    assert!(evaluate(&set, &bad, &Progress::hidden())
        .unwrap_err()
        .to_string()
        .contains("--dims"));
    let two = InputSet::open(&set.paths[..2]).unwrap();
    assert!(evaluate(&two, &options, &Progress::hidden()).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}
