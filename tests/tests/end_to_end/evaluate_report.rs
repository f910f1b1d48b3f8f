//! `gp-train evaluate` against a dense f64 recomputation from the files: leave-one-out errors of
//! the GP at the reported latent points, PCA leave-one-out by an SVD of the data itself, the
//! nugget limit, and the negative fraction at the reported random points.

use gp_core::host::ModelExt;
use gp_core::{Interpolation, Model, TableBrdf, TableShape};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::inputs::InputSet;
use gp_train::io::merl::MerlFile;
use gp_train::picture::render::render;
use gp_train::progress::Progress;
use gp_train::report::evaluate::{evaluate, EvaluateOptions, LIMIT_STEP};
use gpbrdf_tests::dense::{dense_z_and_bins, kernel_matrix, kernel_vector, lu_logdet_solve};
use gpbrdf_tests::{database, latent_of};
use nalgebra::DMatrix;

const NUGGET: f64 = 1e-4;

/// m(q) = μ + Σ wᵢ (Zᵢ − μ) over `rows` at latent `points`, w = (K + δI)⁻¹ k(q), by LU, with
/// the nugget's bump in k(q) (`bump: false` leaves it out, as the paper's `δ·[x = x']` does away
/// from the training points).
fn predict(rows: &[&Vec<f64>], points: &[Vec<f64>], q: &[f64], bump: bool) -> Vec<f64> {
    let n = rows.len();
    let k = kernel_matrix(points, NUGGET);
    let kq = kernel_vector(points, q, if bump { NUGGET } else { 0.0 });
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

/// What both dense checks start from: a database of `count` materials at 16 × 16 × 32, the model
/// `fit` writes with `fit`, `evaluate`'s report with `evaluate` (one dimension, the fit's), the
/// files' dense Z, its valid bins and their cosine weights, and the model's latent points.
struct Evaluated {
    dir: std::path::PathBuf,
    paths: Vec<std::path::PathBuf>,
    report: gp_train::report::evaluate::EvaluationReport,
    z: Vec<Vec<f64>>,
    bins: Vec<usize>,
    w: Vec<f64>,
    latents: Vec<Vec<f64>>,
}

fn evaluated(tag: &str, count: usize, fit: FitOptions, options: EvaluateOptions) -> Evaluated {
    let (dir, paths) = database(tag, count, "16x16x32");
    fit_to_file(
        &[dir.join("db")],
        &dir.join("m.gpb"),
        &fit,
        &Progress::hidden(),
    )
    .unwrap();
    let bytes = std::fs::read(dir.join("m.gpb")).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let set = InputSet::open(&[dir.join("db")]).unwrap();
    let report = evaluate(&set, &options, &Progress::hidden()).unwrap();
    // The same fit as `fit` with the same options.
    assert_eq!(
        report.dims[0].log_likelihood,
        model.header().fit.log_likelihood
    );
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
    let latents = (0..model.material_count())
        .map(|i| latent_of(&model, i))
        .collect();
    Evaluated {
        dir,
        paths,
        report,
        z,
        bins,
        w,
        latents,
    }
}

#[test]
fn evaluate_matches_a_dense_recomputation() {
    let e = evaluated(
        "evaluate-dense",
        6,
        FitOptions {
            dim: 2,
            max_evals: 300,
            ..FitOptions::paper()
        },
        EvaluateOptions {
            dims: vec![2],
            max_evals: 300,
            loo_evals: 0,
            random_points: 5,
            ..EvaluateOptions::paper()
        },
    );
    let Evaluated {
        dir,
        paths,
        report,
        z,
        bins,
        w,
        latents,
    } = e;
    let d = &report.dims[0];
    assert!(d.exact_max_relative < 1e-6, "{}", d.exact_max_relative);
    let shape = TableShape::new(16, 16, 32, 3).unwrap();
    let n = z.len();
    for j in 0..n {
        let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
        let rows: Vec<&Vec<f64>> = others.iter().map(|&i| &z[i]).collect();
        let pts: Vec<Vec<f64>> = others.iter().map(|&i| latents[i].clone()).collect();
        // GP: the error at the reported projection.
        let m = predict(&rows, &pts, &d.loo_latent[j], true);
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
    // Image space: sphere renders of the same reconstructions, made from dense tables.
    let view = gp_train::report::evaluate::view();
    let image_errors: Vec<f64> = (0..n)
        .map(|j| {
            let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
            let rows: Vec<&Vec<f64>> = others.iter().map(|&i| &z[i]).collect();
            let pts: Vec<Vec<f64>> = others.iter().map(|&i| latents[i].clone()).collect();
            let m = predict(&rows, &pts, &d.loo_physical_latent[j], true);
            let mut values = vec![0.0; 3 * shape.bins()];
            for c in 0..3 {
                for (k, &b) in bins.iter().enumerate() {
                    values[c * shape.bins() + b] = m[c * bins.len() + k].max(0.0);
                }
            }
            let table = gp_core::MerlTable::new(shape, [1.0; 3], &values).unwrap();
            let got = render(&view, &TableBrdf::new(table, Interpolation::Nearest));
            let input = MerlFile::read(&paths[j]).unwrap();
            let want = render(
                &view,
                &TableBrdf::new(input.table(), Interpolation::Nearest),
            );
            // Relative RMSE over pixels and channels.
            let num: f64 = got
                .iter()
                .zip(&want)
                .map(|(g, t)| (0..3).map(|c| (g[c] - t[c]).powi(2)).sum::<f64>())
                .sum();
            let den: f64 = want
                .iter()
                .map(|t| t.iter().map(|v| v * v).sum::<f64>())
                .sum();
            (num / den).sqrt()
        })
        .collect();
    let mean = image_errors.iter().sum::<f64>() / n as f64;
    assert!(
        (d.loo_image.mean - mean).abs() <= 1e-4 * mean,
        "image-space LOO {} vs {mean}",
        d.loo_image.mean
    );
    // Next to each material (a step of LIMIT_STEP along the first axis), averaged: the bump
    // makes the model continuous, so it is the material itself up to the step.
    let all: Vec<&Vec<f64>> = z.iter().collect();
    let beside = |i: usize, bump: bool| {
        let mut q = latents[i].clone();
        q[0] += LIMIT_STEP;
        weighted_relative(&predict(&all, &latents, &q, bump), &z[i], &w)
    };
    let limit: f64 = (0..n).map(|i| beside(i, true)).sum::<f64>() / n as f64;
    assert!(
        (d.limit.mean - limit).abs() <= 1e-6 * limit + 1e-12,
        "{} vs {limit}",
        d.limit.mean
    );
    assert!(
        d.limit.max < 1e-4,
        "a jump next to a material: {:?}",
        d.limit
    );
    // Without the bump (the paper's nugget) the same step jumps by far more.
    let paper: f64 = (0..n).map(|i| beside(i, false)).sum::<f64>() / n as f64;
    assert!(paper > 10.0 * d.limit.max, "{paper} vs {:?}", d.limit);
    // And exactly at the material: the input itself.
    let at = predict(&all, &latents, &latents[0], true);
    assert!(weighted_relative(&at, &z[0], &w) < 1e-9);
    // Negative fraction at the random points.
    for (p, q) in d.random_latents.iter().enumerate() {
        let m = predict(&all, &latents, q, true);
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
            let m = predict(&all, &latents, q, true);
            m.iter().filter(|v| **v < 0.0).count() as f64 / m.len() as f64
        })
        .collect();
    let mean = fractions.iter().sum::<f64>() / fractions.len() as f64;
    assert!(
        (d.negative_fraction.mean - mean).abs() <= 2.0 / z[0].len() as f64,
        "{} vs {mean}",
        d.negative_fraction.mean
    );
    // Plausibility, measured through gp-core on the model, at the same points: the negative
    // share of values and of cosine-weighted energy of the dense prediction.
    let pl = &d.plausibility;
    assert_eq!(pl.points.len(), d.random_latents.len());
    for (p, (point, q)) in pl.points.iter().zip(&d.random_latents).enumerate() {
        let between: Vec<f64> = latents[point.from]
            .iter()
            .zip(&latents[point.to])
            .map(|(a, b)| a + point.t * (b - a))
            .collect();
        assert!(between.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-12));
        let m = predict(&all, &latents, q, true);
        let negative = m.iter().filter(|v| **v < 0.0).count() as f64 / m.len() as f64;
        let (neg, tot) = m.iter().zip(&w).fold((0.0, 0.0), |(n, t), (v, w)| {
            (n + if *v < 0.0 { w * v * v } else { 0.0 }, t + w * v * v)
        });
        assert!(
            (point.negative_values - negative).abs() <= 2.0 / m.len() as f64,
            "point {p}: {} vs {negative}",
            point.negative_values
        );
        assert!(
            (point.negative_energy - neg / tot).abs() <= 1e-5 * (neg / tot) + 1e-9,
            "point {p}: {} vs {}",
            point.negative_energy,
            neg / tot
        );
        assert!(point.albedo > 0.0 && point.brightest_contributing > 0.0);
    }
    // The physical leave-one-out pass is a second, streamed computation of the same errors in
    // the linear space.
    let loo_mean = d.loo.iter().sum::<f64>() / n as f64;
    assert!(
        (d.loo_physical.mean - loo_mean).abs() <= 1e-6 * loo_mean,
        "{} vs {loo_mean}",
        d.loo_physical.mean
    );
    assert!((d.loo_physical.max - d.loo_summary.max).abs() <= 1e-6 * d.loo_summary.max);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Plausibility in closed form: Lambertian materials of albedo aᵢ (ρ = aᵢ/π everywhere), whose
/// interpolant is Lambertian with albedo ā + Σ wᵢ (aᵢ − ā) at every point, in the linear space.
#[test]
fn plausibility_of_lambertian_materials_has_its_closed_form() {
    use gp_train::io::merl::MerlFile;
    use gp_train::report::plausibility::CONTRIBUTING_WEIGHT;
    let dir = gpbrdf_tests::scratch_dir("evaluate-lambert");
    let db = dir.join("db");
    std::fs::create_dir_all(&db).unwrap();
    let shape = TableShape::new(8, 8, 16, 3).unwrap();
    let albedo = [0.15, 0.3, 0.45, 0.9, 0.6];
    for (i, a) in albedo.iter().enumerate() {
        // Channels differ a little, so that no two tables are proportional.
        let values = (0..shape.values())
            .map(|k| {
                let c = k / shape.bins();
                a * (1.0 - 0.1 * c as f64 * (i as f64 / 5.0))
                    / std::f64::consts::PI
                    / gp_core::MERL_SCALES[c]
            })
            .collect();
        MerlFile::new(shape, values)
            .unwrap()
            .write(&db.join(format!("lambert-{i}.binary")))
            .unwrap();
    }
    let set = InputSet::open(&[db]).unwrap();
    let options = EvaluateOptions {
        dims: vec![2],
        max_evals: 300,
        loo_evals: 0,
        random_points: 12,
        ..EvaluateOptions::paper()
    };
    let r = evaluate(&set, &options, &Progress::hidden()).unwrap();
    let pl = &r.dims[0].plausibility;
    // The brightest channel (red) carries each material's albedo aᵢ.
    let a_bar = albedo.iter().sum::<f64>() / albedo.len() as f64;
    let close = |a: f64, b: f64| (a - b).abs() < 3e-3;
    let mut outside = 0;
    assert_eq!(pl.points.len(), 12);
    for point in &pl.points {
        assert_eq!(point.negative_values, 0.0);
        assert_eq!(point.negative_energy, 0.0);
        assert!(close(point.endpoints[0], albedo[point.from]), "{point:?}");
        assert!(close(point.endpoints[1], albedo[point.to]), "{point:?}");
        // albedo(x) = ā + Σ wᵢ (aᵢ − ā), to the quadrature's accuracy.
        let w = &point.weights;
        let want = a_bar
            + w.iter()
                .zip(&albedo)
                .map(|(w, a)| w * (a - a_bar))
                .sum::<f64>();
        assert!(close(point.albedo, want), "{} vs {want}", point.albedo);
        let brightest = w
            .iter()
            .zip(&albedo)
            .filter(|(w, _)| w.abs() >= CONTRIBUTING_WEIGHT)
            .map(|(_, a)| *a)
            .reduce(f64::max)
            .unwrap_or(albedo[point.from].max(albedo[point.to]));
        assert!(close(point.brightest_contributing, brightest), "{point:?}");
        let [a, b] = point.endpoints;
        let (lo, hi) = (a.min(b), a.max(b));
        outside += usize::from(point.albedo < 0.9 * lo || point.albedo > 1.1 * hi);
    }
    assert_eq!(
        pl.outside_endpoints,
        outside as f64 / pl.points.len() as f64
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
        ..EvaluateOptions::paper()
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
        // The points lie between the inputs, so some albedo is positive; the paper's
        // construction may overshoot the inputs, but not without bound.
        assert!(
            d.max_albedo > 0.0 && d.max_albedo <= 10.0 * r.input_max_albedo,
            "{} against the inputs' {}",
            d.max_albedo,
            r.input_max_albedo
        );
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
    let e = evaluate(&two, &options, &Progress::hidden())
        .unwrap_err()
        .to_string();
    eprintln!("two materials: {e}");
    assert!(e.contains("materials"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// In the softplus space, `loo_physical` is the dense physical error at `loo_physical_latent`,
/// and refining the projection on that error lowers it from the Gram-based point's.
#[test]
fn softplus_leave_one_out_is_projected_on_the_physical_error() {
    use gpbrdf_tests::dense::softplus;
    let e = evaluated(
        "evaluate-softplus",
        8,
        FitOptions {
            dim: 2,
            max_evals: 300,
            ..FitOptions::default()
        },
        EvaluateOptions {
            dims: vec![2],
            max_evals: 300,
            loo_evals: 0,
            random_points: 4,
            ..EvaluateOptions::default()
        },
    );
    let Evaluated {
        dir,
        report,
        z,
        w,
        latents,
        ..
    } = e;
    let d = &report.dims[0];
    let tau = softplus::scales(&z, 1.0);
    let y: Vec<Vec<f64>> = z
        .iter()
        .map(|r| {
            r.iter()
                .zip(&tau)
                .map(|(v, t)| softplus::forward(*v, *t))
                .collect()
        })
        .collect();
    let n = z.len();
    let error = |j: usize, q: &[f64]| {
        let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
        let rows: Vec<&Vec<f64>> = others.iter().map(|&i| &y[i]).collect();
        let pts: Vec<Vec<f64>> = others.iter().map(|&i| latents[i].clone()).collect();
        let m: Vec<f64> = predict(&rows, &pts, q, true)
            .iter()
            .zip(&tau)
            .map(|(v, t)| softplus::inverse(*v, *t))
            .collect();
        weighted_relative(&m, &z[j], &w)
    };
    let refined: Vec<f64> = (0..n)
        .map(|j| error(j, &d.loo_physical_latent[j]))
        .collect();
    let gram: Vec<f64> = (0..n).map(|j| error(j, &d.loo_latent[j])).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        (d.loo_physical.mean - mean(&refined)).abs() <= 1e-6 * mean(&refined),
        "{} vs {}",
        d.loo_physical.mean,
        mean(&refined)
    );
    assert!(
        mean(&refined) < mean(&gram),
        "refined {} vs Gram-based {}",
        mean(&refined),
        mean(&gram)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
