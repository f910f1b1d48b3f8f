//! `gp-train evaluate`: the accuracy report of DESIGN.md §6, for several latent dimensions.
//!
//! Errors are the cosine-weighted relative RMSE over all valid bins,
//! `‖ρ − ρ*‖_W / ‖ρ*‖_W` with `W = cos θi cos θo` at each bin's sample angles. Everything except
//! exactness and the negative fraction comes from N × N Gram matrices, so the data is streamed
//! only three times (Gram, per-material albedo, one evaluation pass) whatever the number of
//! dimensions:
//!
//! - **Exactness**: the model at each training point, with weights solved in f64 (no snapping
//!   to eᵢ, which gp-core does), against the stored input: the largest per-value relative error
//!   `|m − Z| / max(|Z|, 1e-4 sr⁻¹)`. Also the *limit* as x → xᵢ, where the nugget leaves the
//!   kernel vector (`w = eᵢ − (δ + jitter) K⁻¹ eᵢ`): the jump a user sees next to a material.
//! - **Placement**: on the raw data by default, as `fit` does, or on the cosine-weighted data.
//! - **Leave-one-out**: for each material j, the fit without j (warm-started from the full fit's
//!   other points and refined with `loo_evals` L-BFGS evaluations; a fit from scratch per j would
//!   cost N times the whole fit), then the latent point that best reproduces j (Hooke–Jeeves on
//!   the error itself, from j's full-fit point and the three best training points), and its
//!   error. PCA with d components on the same N − 1 materials, in the same weighted norm, is the
//!   comparison.
//! - **Plausibility**: at random latent points between materials (as `gp-train bench` picks
//!   them), the fraction of negative values over all valid bins and channels, and the largest
//!   directional albedo. Albedo is linear in the table, so it is interpolated from the inputs'
//!   albedos with the same weights (negative values included, i.e. before any clamping).

use std::time::Instant;

use gp_core::format::{Optimizer, PlacementWeight};
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rayon::prelude::*;
use serde::Serialize;

use crate::albedo::{check_angles, directional_albedo, Quadrature};
use crate::error::{Error, Result};
use crate::fit::FitOptions;
use crate::gram::{cosine_weight, gram_pass, CHUNK_BINS};
use crate::inputs::InputSet;
use crate::likelihood::{factor_with_ladder, Likelihood};
use crate::merl::MerlFile;
use crate::optimize::{hooke_jeeves, lbfgs, OptimizeOptions};
use crate::progress::Progress;

/// What to evaluate.
#[derive(Clone, Debug)]
pub struct EvaluateOptions {
    /// Latent dimensions.
    pub dims: Vec<usize>,
    /// Likelihood evaluations of each full fit.
    pub max_evals: usize,
    /// L-BFGS evaluations refining each leave-one-out fit (0: keep the other points as they are).
    pub loo_evals: usize,
    /// Error evaluations per start of each leave-one-out projection.
    pub projection_evals: usize,
    /// Random latent points for plausibility.
    pub random_points: usize,
    /// Nugget δ.
    pub nugget: f64,
    /// Seed (fits and random points).
    pub seed: u64,
    /// What the latent points are placed on: the raw data (`None`, as `fit` by default) or the
    /// cosine-weighted data (`Cosine`). `Log` is not offered here.
    pub placement: PlacementWeight,
}

impl Default for EvaluateOptions {
    fn default() -> Self {
        EvaluateOptions {
            dims: vec![1, 2, 3, 5, 8],
            max_evals: 5000,
            loo_evals: 200,
            projection_evals: 400,
            random_points: 16,
            nugget: 1e-4,
            seed: 1,
            placement: PlacementWeight::None,
        }
    }
}

/// Mean, median and largest of a list of errors.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Summary {
    /// Arithmetic mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Largest.
    pub max: f64,
}

impl Summary {
    fn of(v: &[f64]) -> Summary {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let k = s.len();
        Summary {
            mean: s.iter().sum::<f64>() / k.max(1) as f64,
            median: crate::pareto::median(s.clone()),
            max: s.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// The report of one latent dimension.
#[derive(Clone, Debug, Serialize)]
pub struct DimensionReport {
    /// d.
    pub dim: usize,
    /// GP log-likelihood of the full fit.
    pub log_likelihood: f64,
    /// cond(K) of the full fit.
    pub cond_k: f64,
    /// Jitter the full fit's K needed.
    pub jitter: f64,
    /// Largest relative error at the training points (f64 solve, no snapping).
    pub exact_max_relative: f64,
    /// Cosine-weighted relative RMSE of the limit x → xᵢ, per material.
    pub limit: Summary,
    /// Leave-one-out error of the GP, per material.
    pub loo: Vec<f64>,
    /// Its summary.
    pub loo_summary: Summary,
    /// The latent point each held-out material was projected to.
    pub loo_latent: Vec<Vec<f64>>,
    /// Leave-one-out error of PCA with d components, per material.
    pub pca: Vec<f64>,
    /// Its summary.
    pub pca_summary: Summary,
    /// The random latent points.
    pub random_latents: Vec<Vec<f64>>,
    /// Fraction of negative values at the random points: mean and largest.
    pub negative_fraction: Summary,
    /// Largest directional albedo at the random points (any channel, angle and point).
    pub max_albedo: f64,
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct EvaluationReport {
    /// Material names.
    pub names: Vec<String>,
    /// Table shape (θh, θd, φd).
    pub table: [u32; 3],
    /// Valid bins.
    pub valid_bins: usize,
    /// Largest directional albedo of the inputs themselves.
    pub input_max_albedo: f64,
    /// One entry per dimension.
    pub dims: Vec<DimensionReport>,
    /// Seconds spent: Gram pass, albedos, fits, evaluation pass, leave-one-out.
    pub seconds: [f64; 5],
}

/// Gram matrices of the N − 1 materials other than j, centred on their own mean, and their
/// products with j: with Σᵢ Zcᵢ = 0, `Yᵢ = Zcᵢ + Zcⱼ/(N−1)` and `y = Zcⱼ · N/(N−1)`.
fn leave_out(g: &[f64], n: usize, j: usize) -> (Vec<f64>, Vec<f64>, f64) {
    let m = (n - 1) as f64;
    let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
    let gjj = g[j * n + j];
    let mut b = Vec::with_capacity(others.len() * others.len());
    for &i in &others {
        for &k in &others {
            b.push(g[i * n + k] + (g[i * n + j] + g[k * n + j]) / m + gjj / (m * m));
        }
    }
    let scale = n as f64 / m;
    let by: Vec<f64> = others
        .iter()
        .map(|&i| scale * (g[i * n + j] + gjj / m))
        .collect();
    (b, by, gjj * scale * scale)
}

/// ‖Σ wᵢ Yᵢ − y‖² from Gram quantities.
fn residual(b: &DMatrix<f64>, by: &DVector<f64>, yy: f64, w: &DVector<f64>) -> f64 {
    ((w.transpose() * b * w)[(0, 0)] - 2.0 * w.dot(by) + yy).max(0.0)
}

/// PCA with `dim` components of the N − 1 materials: the squared residual of y.
fn pca_residual(b: &DMatrix<f64>, by: &DVector<f64>, yy: f64, dim: usize) -> f64 {
    let eig = SymmetricEigen::new(b.clone());
    let mut order: Vec<usize> = (0..b.nrows()).collect();
    order.sort_by(|&p, &q| eig.eigenvalues[q].total_cmp(&eig.eigenvalues[p]));
    let top = eig.eigenvalues[order[0]].max(0.0);
    let mut explained = 0.0;
    for &e in order.iter().take(dim) {
        let l = eig.eigenvalues[e];
        if l > 1e-12 * top {
            explained += eig.eigenvectors.column(e).dot(by).powi(2) / l;
        }
    }
    (yy - explained).max(0.0)
}

struct StreamTotals {
    /// ⟨Zcⱼ, μ⟩_W per material, then ‖μ‖²_W.
    mean_products: Vec<f64>,
    /// Per dimension, per training point: largest relative error.
    exact: Vec<Vec<f64>>,
    /// Per dimension, per random point: negative values.
    negatives: Vec<Vec<u64>>,
    /// Valid values (bins × channels).
    values: u64,
}

/// The evaluation pass: every dimension's training and random points over every bin.
fn evaluation_pass(
    inputs: &InputSet,
    pass: &crate::gram::GramPass,
    training: &[DMatrix<f64>],
    random: &[DMatrix<f64>],
    progress: &Progress,
) -> Result<StreamTotals> {
    let (n, shape) = (pass.n, pass.shape);
    let bins = shape.bins();
    let ranges: Vec<std::ops::Range<usize>> = (0..bins)
        .step_by(CHUNK_BINS)
        .map(|s| s..(s + CHUNK_BINS).min(bins))
        .collect();
    let bar = progress.bar(ranges.len() as u64, "evaluating");
    let dims = training.len();
    let part = |r: &std::ops::Range<usize>| -> Result<StreamTotals> {
        let data = inputs.read_chunk(r.clone())?;
        let len = r.len();
        let cols: Vec<(usize, usize)> = (0..3)
            .flat_map(|c| {
                (0..len)
                    .filter(|&k| pass.valid[r.start + k])
                    .map(move |k| (c, k))
            })
            .collect();
        let mu: Vec<f64> = cols
            .iter()
            .map(|&(c, k)| pass.mean[c * bins + r.start + k])
            .collect();
        let w: Vec<f64> = cols
            .iter()
            .map(|&(_, k)| cosine_weight(shape, r.start + k))
            .collect();
        let zc = DMatrix::from_fn(n, cols.len(), |i, q| {
            let (c, k) = cols[q];
            data[i][c * len + k] - mu[q]
        });
        let mut t = StreamTotals {
            mean_products: vec![0.0; n + 1],
            exact: vec![vec![0.0; n]; dims],
            negatives: random.iter().map(|m| vec![0; m.nrows()]).collect(),
            values: cols.len() as u64,
        };
        for i in 0..n {
            t.mean_products[i] = (0..cols.len()).map(|q| w[q] * zc[(i, q)] * mu[q]).sum();
        }
        t.mean_products[n] = (0..cols.len()).map(|q| w[q] * mu[q] * mu[q]).sum();
        for d in 0..dims {
            let v = &training[d] * &zc;
            for i in 0..n {
                let mut worst = 0.0f64;
                // v = (m(xᵢ) − Zᵢ) in each column.
                for q in 0..cols.len() {
                    let want = mu[q] + zc[(i, q)];
                    worst = worst.max(v[(i, q)].abs() / want.abs().max(1e-4));
                }
                t.exact[d][i] = worst;
            }
            let v = &random[d] * &zc;
            for p in 0..random[d].nrows() {
                t.negatives[d][p] =
                    (0..cols.len()).filter(|&q| mu[q] + v[(p, q)] < 0.0).count() as u64;
            }
        }
        bar.inc(1);
        Ok(t)
    };
    let parts: Vec<StreamTotals> = ranges.par_iter().map(part).collect::<Result<_>>()?;
    bar.finish_and_clear();
    let mut total = StreamTotals {
        mean_products: vec![0.0; n + 1],
        exact: vec![vec![0.0; n]; dims],
        negatives: random.iter().map(|m| vec![0; m.nrows()]).collect(),
        values: 0,
    };
    // Merged in chunk order, so the sums do not depend on the thread count.
    for p in parts {
        for (a, b) in total.mean_products.iter_mut().zip(&p.mean_products) {
            *a += b;
        }
        for (a, b) in total
            .exact
            .iter_mut()
            .flatten()
            .zip(p.exact.iter().flatten())
        {
            *a = a.max(*b);
        }
        for (a, b) in total
            .negatives
            .iter_mut()
            .flatten()
            .zip(p.negatives.iter().flatten())
        {
            *a += b;
        }
        total.values += p.values;
    }
    Ok(total)
}

/// Directional albedo of every input at [`check_angles`]: `[material][angle][channel]`.
fn input_albedos(inputs: &InputSet, progress: &Progress) -> Result<Vec<Vec<[f64; 3]>>> {
    let bar = progress.bar(inputs.len() as u64, "albedo");
    let angles = check_angles();
    let out = inputs
        .paths
        .par_iter()
        .map(|p| {
            let m = MerlFile::read(p)?;
            let t = m.table();
            let a = angles
                .iter()
                .map(|&theta| {
                    directional_albedo(
                        |wi, wo| t.eval(wi, wo, gp_core::Interpolation::Trilinear),
                        theta,
                        Quadrature::STANDARD,
                    )
                })
                .collect();
            bar.inc(1);
            Ok(a)
        })
        .collect::<Result<Vec<_>>>();
    bar.finish_and_clear();
    out
}

/// Runs the whole evaluation.
pub fn evaluate(
    inputs: &InputSet,
    options: &EvaluateOptions,
    progress: &Progress,
) -> Result<EvaluationReport> {
    let n = inputs.len();
    if n < 3 {
        return Err(Error::InvalidArgument(format!(
            "evaluate needs at least 3 materials for leave-one-out, got {n}"
        )));
    }
    if options.dims.is_empty() || options.dims.iter().any(|&d| !(1..=16).contains(&d)) {
        return Err(Error::InvalidArgument(format!(
            "--dims {:?} must list dimensions in 1..=16",
            options.dims
        )));
    }
    if options.placement == PlacementWeight::Log {
        return Err(Error::InvalidArgument(
            "evaluate places on the raw or cosine-weighted data (--placement-weight none|cosine)"
                .into(),
        ));
    }
    if options.random_points == 0 || options.random_points > 4096 {
        return Err(Error::InvalidArgument(format!(
            "--random-points {} is not in 1..=4096",
            options.random_points
        )));
    }
    let mut seconds = [0.0; 5];
    let start = Instant::now();
    let mut pass = gram_pass(inputs, PlacementWeight::Cosine, false, progress)?;
    // The raw Gram places the points (as `fit` does by default); the cosine-weighted one measures.
    let gw = pass
        .placement_gram
        .take()
        .unwrap_or_else(|| pass.gram.clone());
    if options.placement == PlacementWeight::Cosine {
        pass.placement_gram = Some(gw.clone());
    }
    seconds[0] = start.elapsed().as_secs_f64();
    if pass.valid_bins == 0 {
        return Err(Error::InvalidArgument(
            "no bin is measured in every input".into(),
        ));
    }

    let start = Instant::now();
    let albedos = input_albedos(inputs, progress)?;
    let input_max_albedo = albedos
        .iter()
        .flatten()
        .flat_map(|a| a.iter().copied())
        .fold(0.0f64, f64::max);
    seconds[1] = start.elapsed().as_secs_f64();

    // Full fits, and the weights of every evaluation point.
    let start = Instant::now();
    let mut fits = Vec::new();
    for &dim in &options.dims {
        let opts = FitOptions {
            dim,
            nugget: options.nugget,
            seed: options.seed,
            optimizer: Optimizer::Lbfgs,
            max_evals: options.max_evals,
            placement: options.placement,
            ..FitOptions::default()
        };
        fits.push(crate::fit::place(&pass, &opts, progress)?);
    }
    seconds[2] = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let mut training = Vec::new();
    let mut random = Vec::new();
    let mut random_weights = Vec::new();
    let mut random_latents = Vec::new();
    let mut limits = Vec::new();
    for (fit, &dim) in fits.iter().zip(&options.dims) {
        let diagonal = fit.nugget + fit.report.jitter;
        let (chol, _) = factor_with_ladder(&fit.latent, dim, diagonal)?;
        let k = crate::likelihood::kernel_matrix(&fit.latent, dim, diagonal);
        // Weights minus eᵢ at the training points: (K⁻¹ Kᵢ) − eᵢ, solved, not snapped.
        let w = chol.solve(&k);
        training.push(DMatrix::from_fn(n, n, |i, j| {
            w[(j, i)] - f64::from(u8::from(i == j))
        }));
        // The limit x → xᵢ: the kernel vector without the diagonal term.
        let mut limit = DMatrix::zeros(n, n);
        for i in 0..n {
            let mut k0 = k.column(i).into_owned();
            k0[i] -= diagonal;
            let w0 = chol.solve(&k0);
            for j in 0..n {
                limit[(i, j)] = w0[j] - f64::from(u8::from(i == j));
            }
        }
        limits.push(limit);
        let points =
            crate::pareto::points_between(&fit.latent, n, dim, options.random_points, options.seed);
        let rw: Vec<DVector<f64>> = points
            .iter()
            .map(|q| crate::likelihood::weights_with(&chol, &fit.latent, dim, q))
            .collect();
        // m(q) − μ = Σ wᵢ Zcᵢ.
        random.push(DMatrix::from_fn(rw.len(), n, |p, i| rw[p][i]));
        random_weights.push(rw);
        random_latents.push(points);
    }
    let totals = evaluation_pass(inputs, &pass, &training, &random, progress)?;
    seconds[3] = start.elapsed().as_secs_f64();

    // ‖Zⱼ‖²_W = ‖Zcⱼ‖²_W + 2⟨Zcⱼ, μ⟩_W + ‖μ‖²_W.
    let norms: Vec<f64> = (0..n)
        .map(|j| {
            (gw[j * n + j] + 2.0 * totals.mean_products[j] + totals.mean_products[n])
                .max(0.0)
                .sqrt()
        })
        .collect();
    let gwm = DMatrix::from_row_slice(n, n, &gw);

    let start = Instant::now();
    let bar = progress.bar((n * fits.len()) as u64, "leave-one-out");
    let mut dims = Vec::new();
    for (k, (fit, &dim)) in fits.iter().zip(&options.dims).enumerate() {
        let limit: Vec<f64> = (0..n)
            .map(|i| {
                let e = limits[k].row(i).transpose();
                let r = (e.transpose() * &gwm * &e)[(0, 0)].max(0.0).sqrt();
                r / norms[i].max(f64::MIN_POSITIVE)
            })
            .collect();
        let per_material: Vec<(f64, f64, Vec<f64>)> = (0..n)
            .into_par_iter()
            .map(|j| -> Result<(f64, f64, Vec<f64>)> {
                let r = leave_one_out(&pass, &gw, fit, dim, j, options)?;
                bar.inc(1);
                Ok((r.0.sqrt() / norms[j], r.1.sqrt() / norms[j], r.2))
            })
            .collect::<Result<_>>()?;
        let loo: Vec<f64> = per_material.iter().map(|m| m.0).collect();
        let pca: Vec<f64> = per_material.iter().map(|m| m.1).collect();
        let loo_latent: Vec<Vec<f64>> = per_material.into_iter().map(|m| m.2).collect();
        let negative: Vec<f64> = totals.negatives[k]
            .iter()
            .map(|&c| c as f64 / totals.values.max(1) as f64)
            .collect();
        // Albedo at each random point: ā + Σ wᵢ (aᵢ − ā), ā the inputs' mean albedo.
        let angles = albedos[0].len();
        let mean_albedo: Vec<[f64; 3]> = (0..angles)
            .map(|a| {
                let mut s = [0.0; 3];
                for m in &albedos {
                    for c in 0..3 {
                        s[c] += m[a][c] / n as f64;
                    }
                }
                s
            })
            .collect();
        let max_albedo = random_weights[k]
            .iter()
            .flat_map(|w| {
                let mean_albedo = &mean_albedo;
                let albedos = &albedos;
                (0..angles).flat_map(move |a| {
                    (0..3).map(move |c| {
                        mean_albedo[a][c]
                            + (0..n)
                                .map(|i| w[i] * (albedos[i][a][c] - mean_albedo[a][c]))
                                .sum::<f64>()
                    })
                })
            })
            .fold(f64::NEG_INFINITY, f64::max);
        dims.push(DimensionReport {
            dim,
            log_likelihood: fit.report.log_likelihood,
            cond_k: fit.report.cond_k,
            jitter: fit.report.jitter,
            exact_max_relative: totals.exact[k].iter().copied().fold(0.0, f64::max),
            limit: Summary::of(&limit),
            loo_summary: Summary::of(&loo),
            pca_summary: Summary::of(&pca),
            loo,
            loo_latent,
            pca,
            random_latents: random_latents[k].clone(),
            negative_fraction: Summary::of(&negative),
            max_albedo,
        });
    }
    bar.finish_and_clear();
    seconds[4] = start.elapsed().as_secs_f64();
    Ok(EvaluationReport {
        names: inputs.names.clone(),
        table: [pass.shape.theta_h, pass.shape.theta_d, pass.shape.phi_d],
        valid_bins: pass.valid_bins,
        input_max_albedo,
        dims,
        seconds,
    })
}

/// Squared leave-one-out residuals of material j (GP, PCA), in the weighted norm, and the
/// latent point j was projected to.
fn leave_one_out(
    pass: &crate::gram::GramPass,
    gw: &[f64],
    fit: &crate::fit::Placement,
    dim: usize,
    j: usize,
    options: &EvaluateOptions,
) -> Result<(f64, f64, Vec<f64>)> {
    let n = pass.n;
    // The leave-one-out fit optimises the same data the full fit did.
    let (b_raw, _, _) = leave_out(pass.placement(), n, j);
    let (b, by, yy) = leave_out(gw, n, j);
    let (b, by) = (
        DMatrix::from_row_slice(n - 1, n - 1, &b),
        DVector::from_vec(by),
    );
    let pca = pca_residual(&b, &by, yy, dim);

    // The fit without j: the other points, refined on their own likelihood.
    let mut x: Vec<f64> = (0..n)
        .filter(|&i| i != j)
        .flat_map(|i| fit.latent[i * dim..(i + 1) * dim].iter().copied())
        .collect();
    if options.loo_evals > 0 {
        let lik = Likelihood::new(&b_raw, n - 1, pass.d(), dim, options.nugget);
        let budget = OptimizeOptions {
            max_evals: options.loo_evals,
        };
        x = lbfgs::maximize(&lik, &x, budget, &|_, _| {}).x;
    }
    let (chol, _) = factor_with_ladder(&x, dim, options.nugget)?;
    let error = |q: &[f64]| {
        residual(
            &b,
            &by,
            yy,
            &crate::likelihood::weights_with(&chol, &x, dim, q),
        )
    };
    // Starts: j's own full-fit point, and the three training points that reproduce j best.
    let mut starts: Vec<(f64, Vec<f64>)> = (0..n - 1)
        .map(|i| {
            let p = x[i * dim..(i + 1) * dim].to_vec();
            (error(&p), p)
        })
        .collect();
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    starts.truncate(3);
    let own = fit.latent[j * dim..(j + 1) * dim].to_vec();
    starts.push((error(&own), own));
    let budget = OptimizeOptions {
        max_evals: options.projection_evals.max(1),
    };
    let mut best = (f64::INFINITY, Vec::new());
    for (_, s) in &starts {
        let (q, v, _) = hooke_jeeves::maximize_fn(&mut |q| -error(q), s, 0.25, budget);
        if -v < best.0 {
            best = (-v, q);
        }
    }
    Ok((best.0, pca, best.1))
}
