//! `gp-train evaluate`: the accuracy report of docs/DESIGN.md §6, for several latent dimensions.
//!
//! Errors are the cosine-weighted relative RMSE over all valid bins,
//! `‖ρ − ρ*‖_W / ‖ρ*‖_W` with `W = cos θi cos θo` at each bin's sample angles. Everything except
//! exactness and the negative fraction comes from N × N Gram matrices, so the data is streamed
//! only three times (Gram, per-material albedo, one evaluation pass) whatever the number of
//! dimensions:
//!
//! - **Exactness**: the model at each training point, with weights solved in f64 (no snapping
//!   to eᵢ, which gp-core does), against the stored input: the largest per-value relative error
//!   `|m − Z| / max(|Z|, 1e-4 sr⁻¹)`. Also the *limit*: the model a step of [`LIMIT_STEP`] away
//!   from xᵢ against the material, the jump a user would see next to it. The nugget's bump
//!   (`gp_core::host::nugget_bump`) makes the interpolant continuous, so it is of the order
//!   of the step; the paper's `δ·[x = x']` would leave `(δ + jitter) K⁻¹ eᵢ`.
//! - **Placement**: on the raw data by default, as `fit` does, or on the cosine-weighted data.
//! - **Leave-one-out**: for each material j, the fit without j (warm-started from the full fit's
//!   other points and refined with `loo_evals` L-BFGS evaluations; a fit from scratch per j would
//!   cost N times the whole fit), then the latent point that best reproduces j: the projection
//!   `gp-train project` makes ([`crate::fit::projection`]; outside the linear space each of its
//!   ends is then refined on the physical error, `projection`), and its error. PCA with d
//!   components on the same N − 1 materials, in the same weighted norm, is the comparison.
//! - **Plausibility**: at random latent points between materials (as `gp-train bench` picks
//!   them), the fraction of negative values over all valid bins and channels, and the largest
//!   directional albedo. Albedo is linear in the table, so it is interpolated from the inputs'
//!   albedos with the same weights (negative values included, i.e. before any clamping).

mod albedo_gap;
mod images;
mod leave_one_out;
mod options;
mod pass;
mod projection;

pub use images::{environment, view, IMAGE_SIZE};
pub use projection::SAMPLED_BINS;

pub use options::EvaluateOptions;

use std::time::Instant;

use gp_core::host::format::{Layout, Optimizer, PlacementWeight, Precision};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::fit::gram::gram_pass;
use crate::fit::likelihood::factor_with_ladder;
use crate::fit::FitOptions;
use crate::io::inputs::InputSet;
use crate::model_file::model_bytes;
use crate::progress::Progress;
use crate::report::plausibility::{self, Plausibility};
use crate::report::sampling::pairs_between;
pub use crate::report::statistics::Summary;

use leave_one_out::{leave_one_out, HeldOut};
use pass::{evaluation_pass, input_albedos, physical_loo};

/// How far from a training point `limit` looks, in latent units.
pub const LIMIT_STEP: f64 = 1e-6;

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
    /// Cosine-weighted relative RMSE of the model [`LIMIT_STEP`] away from each training point
    /// against the material, per material.
    pub limit: Summary,
    /// Leave-one-out error of the GP, per material.
    pub loo: Vec<f64>,
    /// Its summary.
    pub loo_summary: Summary,
    /// The latent point each held-out material was projected to.
    pub loo_latent: Vec<Vec<f64>>,
    /// The point each held-out material was projected to for `loo_physical`: `loo_latent`
    /// refined on its error in physical units (the same in the linear space).
    pub loo_physical_latent: Vec<Vec<f64>>,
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
    /// Plausibility at the random points, through gp-core in the model's space.
    pub plausibility: Plausibility,
    /// Leave-one-out error in physical units (cosine-weighted relative RMSE of the
    /// reconstruction mapped back from the model's space); equals `loo_summary` in the linear
    /// space.
    pub loo_physical: Summary,
    /// Leave-one-out error in image space: relative RMSE of sphere renders of the reconstruction
    /// (`loo_physical`'s) against the input's, under [`environment`] and the studio lights.
    pub loo_image: Summary,
    /// Leave-one-out error in a log metric: cosine-weighted RMS of ln((ρ̂ + κ)/(ρ + κ)),
    /// κ = 0.01 sr⁻¹ (reconstructions clamped at 0).
    pub loo_log: Summary,
    /// At the random points: the albedo attachment against the albedo of the interpolated
    /// material, relative to the latter's largest value (rounding in the linear space; the cost
    /// of interpolating albedo linearly in any other).
    pub albedo_gap: Summary,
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
    let mut pass = gram_pass(
        inputs,
        if options.placement == PlacementWeight::CosineLinear {
            PlacementWeight::CosineLinear
        } else {
            PlacementWeight::Cosine
        },
        options.space,
        false,
        progress,
    )?;
    // The raw Gram places the points (as `fit` does by default); the cosine-weighted one measures.
    let gw = pass
        .placement_gram
        .take()
        .unwrap_or_else(|| pass.gram.clone());
    if matches!(
        options.placement,
        PlacementWeight::Cosine | PlacementWeight::CosineLinear
    ) {
        pass.placement_gram = Some(gw.clone());
    }
    seconds[0] = start.elapsed().as_secs_f64();
    if pass.valid_bins == 0 {
        return Err(Error::Inputs("no bin is measured in every input".into()));
    }

    let start = Instant::now();
    let (albedos, albedo) = input_albedos(inputs, &pass.valid, progress)?;
    let input_max_albedo = albedos
        .iter()
        .flatten()
        .flat_map(|a| a.iter().copied())
        .fold(0.0f64, f64::max);
    let input_albedo: Vec<f64> = albedos
        .iter()
        .map(|a| {
            a.iter()
                .flat_map(|v| v.iter().copied())
                .fold(0.0f64, f64::max)
        })
        .collect();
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
            space: options.space,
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
        let (chol, extra) = factor_with_ladder(&fit.latent, dim, diagonal)?;
        let diagonal = diagonal + extra;
        let k = crate::fit::likelihood::kernel_matrix(&fit.latent, dim, diagonal);
        // Weights minus eᵢ at the training points: (K⁻¹ Kᵢ) − eᵢ, solved, not snapped.
        let w = chol.solve(&k);
        training.push(DMatrix::from_fn(n, n, |i, j| {
            w[(j, i)] - f64::from(u8::from(i == j))
        }));
        // The jump next to xᵢ: the weights a step of 1e-6 away (along the first axis), minus eᵢ.
        // The nugget's bump makes it vanish; `δ·[x = xᵢ]` would leave `(δ + jitter) K⁻¹ eᵢ`.
        let mut limit = DMatrix::zeros(n, n);
        for i in 0..n {
            let mut q = fit.latent[i * dim..(i + 1) * dim].to_vec();
            q[0] += LIMIT_STEP;
            let w0 = crate::fit::likelihood::weights_with(&chol, &fit.latent, dim, diagonal, &q);
            for j in 0..n {
                limit[(i, j)] = w0[j] - f64::from(u8::from(i == j));
            }
        }
        limits.push(limit);
        let points = crate::report::sampling::points_between(
            &fit.latent,
            n,
            dim,
            options.random_points,
            options.seed,
        );
        let rw: Vec<DVector<f64>> = points
            .iter()
            .map(|q| crate::fit::likelihood::weights_with(&chol, &fit.latent, dim, diagonal, q))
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
    // The physical refinement of the projections, for spaces other than linear.
    let sample = match options.space {
        gp_core::DataSpace::Linear => None,
        _ => Some(projection::sample_bins(inputs, &pass, progress)?),
    };
    let view = images::view();
    let input_images = images::input_images(inputs, &view, progress)?;
    let bar = progress.bar((n * fits.len()) as u64, "leave-one-out");
    let mut dims = Vec::new();
    let mut loo_weights: Vec<Vec<Vec<f64>>> = Vec::new();
    for (k, (fit, &dim)) in fits.iter().zip(&options.dims).enumerate() {
        let limit: Vec<f64> = (0..n)
            .map(|i| {
                let e = limits[k].row(i).transpose();
                let r = (e.transpose() * &gwm * &e)[(0, 0)].max(0.0).sqrt();
                r / norms[i].max(f64::MIN_POSITIVE)
            })
            .collect();
        let per_material: Vec<HeldOut> = (0..n)
            .into_par_iter()
            .map(|j| -> Result<HeldOut> {
                let r = leave_one_out(&pass, &gw, fit, dim, j, options, sample.as_ref())?;
                bar.inc(1);
                Ok(r)
            })
            .collect::<Result<_>>()?;
        let loo: Vec<f64> = per_material
            .iter()
            .enumerate()
            .map(|(j, m)| m.residual.sqrt() / norms[j])
            .collect();
        let pca: Vec<f64> = per_material
            .iter()
            .enumerate()
            .map(|(j, m)| m.pca.sqrt() / norms[j])
            .collect();
        loo_weights.push(
            per_material
                .iter()
                .map(|m| m.physical_weights.clone())
                .collect(),
        );
        let loo_physical_latent: Vec<Vec<f64>> = per_material
            .iter()
            .map(|m| m.physical_latent.clone())
            .collect();
        let loo_latent: Vec<Vec<f64>> = per_material.into_iter().map(|m| m.latent).collect();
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
        // Plausibility through gp-core, on the model this fit writes (held in memory).
        let bytes = model_bytes(
            &crate::fit::contents(inputs, &pass, fit, std::slice::from_ref(&albedo)),
            &crate::fit::rows(inputs, &pass),
            Precision::F32,
            Layout::BinMajor,
        )?;
        let model = gp_core::Model::from_bytes(&bytes).map_err(|e| Error::core("evaluate", e))?;
        let pairs = pairs_between(n, options.random_points, options.seed);
        let plausibility = plausibility::measure(&model, &pairs, &input_albedo)
            .map_err(|e| Error::core("evaluate", e))?;
        let loo_image =
            images::loo_image_errors(&model, &loo_weights[k], &input_images, &view, progress)?;
        let albedo_gap = Summary::of(&albedo_gap::albedo_gaps(&model, &random_latents[k])?);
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
            loo_physical_latent,
            pca,
            random_latents: random_latents[k].clone(),
            negative_fraction: Summary::of(&negative),
            max_albedo,
            plausibility,
            loo_image: Summary::of(&loo_image),
            loo_physical: Summary::default(),
            loo_log: Summary::default(),
            albedo_gap,
        });
    }
    bar.finish_and_clear();
    let physical = physical_loo(inputs, &pass, &loo_weights, progress)?;
    for (d, errors) in dims.iter_mut().zip(physical) {
        d.loo_physical = Summary::of(&errors.iter().map(|e| e.0).collect::<Vec<_>>());
        d.loo_log = Summary::of(&errors.iter().map(|e| e.1).collect::<Vec<_>>());
    }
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
