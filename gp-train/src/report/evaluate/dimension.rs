//! One latent dimension of the report: the weights its full fit gives the evaluation pass
//! (training points, next to them, random points between materials), then its leave-one-out,
//! plausibility and image errors.

use gp_core::host::format::{Layout, Precision};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::fit::gram::GramPass;
use crate::fit::likelihood::{factor_with_ladder, kernel_matrix, weights_with};
use crate::fit::Placement;
use crate::io::inputs::InputSet;
use crate::model_file::contents::Attachment;
use crate::model_file::model_bytes;
use crate::picture::render::View;
use crate::progress::{Bar, Progress};
use crate::report::plausibility::{self, Plausibility};
use crate::report::probes::{pairs_between, points_between};
use crate::report::statistics::Summary;

use super::albedo_gap::albedo_gaps;
use super::images::loo_image_errors;
use super::leave_one_out::{leave_one_out, HeldOut};
use super::options::EvaluateOptions;
use super::pass::StreamTotals;
use crate::fit::physical_refinement::InputsSample;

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
    /// (`loo_physical`'s) against the input's, under [`environment`](super::environment) and the studio lights.
    pub loo_image: Summary,
    /// Leave-one-out error in a log metric: cosine-weighted RMS of ln((ρ̂ + κ)/(ρ + κ)),
    /// κ = 0.01 sr⁻¹ (reconstructions clamped at 0).
    pub loo_log: Summary,
    /// At the random points: the albedo attachment against the albedo of the interpolated
    /// material, relative to the latter's largest value (rounding in the linear space; the cost
    /// of interpolating albedo linearly in any other).
    pub albedo_gap: Summary,
}

/// The weights one full fit gives the evaluation pass, and the points they were taken at.
pub(super) struct FitWeights {
    /// Weights minus eᵢ at the training points (column i): (K⁻¹ Kᵢ) − eᵢ, solved, not snapped.
    pub(super) training: DMatrix<f64>,
    /// The weights at the random points, one row per point (m(q) − μ = Σ wᵢ Zcᵢ).
    pub(super) random: DMatrix<f64>,
    /// Where the report looks besides the training points.
    pub(super) probes: Probes,
}

/// The points next to and between the training points one fit is measured at.
pub(super) struct Probes {
    /// The weights [`LIMIT_STEP`] away from each training point, minus eᵢ (row i).
    limit: DMatrix<f64>,
    /// The weights at each random point.
    random_weights: Vec<DVector<f64>>,
    /// The random points.
    random_latents: Vec<Vec<f64>>,
}

/// The weights of every point `fit` (of dimension `dim`, over `n` materials) is evaluated at.
pub(super) fn fit_weights(
    fit: &Placement,
    dim: usize,
    n: usize,
    options: &EvaluateOptions,
) -> Result<FitWeights> {
    let diagonal = fit.nugget + fit.report.jitter;
    let (chol, extra) = factor_with_ladder(&fit.latent, dim, diagonal)?;
    let diagonal = diagonal + extra;
    let k = kernel_matrix(&fit.latent, dim, diagonal);
    // Weights minus eᵢ at the training points: (K⁻¹ Kᵢ) − eᵢ, solved, not snapped.
    let w = chol.solve(&k);
    let training = DMatrix::from_fn(n, n, |i, j| w[(j, i)] - f64::from(u8::from(i == j)));
    // The jump next to xᵢ: the weights a step of 1e-6 away (along the first axis), minus eᵢ.
    // The nugget's bump makes it vanish; `δ·[x = xᵢ]` would leave `(δ + jitter) K⁻¹ eᵢ`.
    let mut limit = DMatrix::zeros(n, n);
    for i in 0..n {
        let mut q = fit.latent[i * dim..(i + 1) * dim].to_vec();
        q[0] += LIMIT_STEP;
        let w0 = weights_with(&chol, &fit.latent, dim, diagonal, &q);
        for j in 0..n {
            limit[(i, j)] = w0[j] - f64::from(u8::from(i == j));
        }
    }
    let points = points_between(&fit.latent, n, dim, options.random_points, options.seed);
    let rw: Vec<DVector<f64>> = points
        .iter()
        .map(|q| weights_with(&chol, &fit.latent, dim, diagonal, q))
        .collect();
    // m(q) − μ = Σ wᵢ Zcᵢ.
    let random = DMatrix::from_fn(rw.len(), n, |p, i| rw[p][i]);
    Ok(FitWeights {
        training,
        random,
        probes: Probes {
            limit,
            random_weights: rw,
            random_latents: points,
        },
    })
}

/// What every dimension's leave-one-out phase reads: the inputs, their Gram pass and the
/// evaluation pass's totals, and what was computed once from them.
pub(super) struct Shared<'a> {
    pub(super) inputs: &'a InputSet,
    pub(super) pass: &'a GramPass,
    /// The cosine-weighted Gram matrix (row-major), which measures.
    pub(super) gw: &'a [f64],
    /// ‖Zⱼ‖_W per material.
    pub(super) norms: &'a [f64],
    pub(super) totals: &'a StreamTotals,
    /// The inputs' directional albedos, `[material][angle]`.
    pub(super) albedos: &'a [Vec<[f64; 3]>],
    /// The albedo attachment the model is written with.
    pub(super) albedo: &'a Attachment,
    /// Each input's largest directional albedo.
    pub(super) input_albedo: &'a [f64],
    /// The bins the physical refinement evaluates on (spaces other than linear).
    pub(super) sample: Option<&'a InputsSample>,
    pub(super) view: &'a View,
    pub(super) input_images: &'a [Vec<[f64; 3]>],
    pub(super) options: &'a EvaluateOptions,
}

/// The report of the `k`-th dimension (`dim`, full fit `fit`), but for its physical and log
/// leave-one-out errors, which one later pass over the inputs measures for every dimension;
/// and the physical leave-one-out weights that pass needs. `bar` counts held-out materials.
pub(super) fn dimension_report(
    shared: &Shared<'_>,
    k: usize,
    fit: &Placement,
    dim: usize,
    probes: &Probes,
    bar: &Bar,
    progress: &Progress,
) -> Result<(DimensionReport, Vec<Vec<f64>>)> {
    let Shared {
        inputs,
        pass,
        gw,
        norms,
        totals,
        options,
        ..
    } = *shared;
    let n = inputs.len();
    let limit = limit_errors(&probes.limit, gw, norms);
    let per_material: Vec<HeldOut> = (0..n)
        .into_par_iter()
        .map(|j| -> Result<HeldOut> {
            let r = leave_one_out(pass, gw, fit, dim, j, options, shared.sample)?;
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
    let loo_weights: Vec<Vec<f64>> = per_material
        .iter()
        .map(|m| m.physical_weights.clone())
        .collect();
    let loo_physical_latent: Vec<Vec<f64>> = per_material
        .iter()
        .map(|m| m.physical_latent.clone())
        .collect();
    let loo_latent: Vec<Vec<f64>> = per_material.into_iter().map(|m| m.latent).collect();
    let negative: Vec<f64> = totals.negatives[k]
        .iter()
        .map(|&c| c as f64 / totals.values.max(1) as f64)
        .collect();
    let max_albedo = interpolated_max_albedo(shared.albedos, &probes.random_weights);
    // Plausibility through gp-core, on the model this fit writes (held in memory).
    let bytes = model_bytes(
        &crate::fit::contents(inputs, pass, fit, std::slice::from_ref(shared.albedo)),
        &crate::fit::rows(inputs, pass),
        Precision::F32,
        Layout::BinMajor,
    )?;
    let model = gp_core::Model::from_bytes(&bytes).map_err(|e| Error::core("evaluate", e))?;
    let pairs = pairs_between(n, options.random_points, options.seed);
    let plausibility = plausibility::measure(&model, &pairs, shared.input_albedo)
        .map_err(|e| Error::core("evaluate", e))?;
    let loo_image = loo_image_errors(
        &model,
        &loo_weights,
        shared.input_images,
        shared.view,
        progress,
    )?;
    let albedo_gap = Summary::of(&albedo_gaps(&model, &probes.random_latents)?);
    let report = DimensionReport {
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
        random_latents: probes.random_latents.clone(),
        negative_fraction: Summary::of(&negative),
        max_albedo,
        plausibility,
        loo_image: Summary::of(&loo_image),
        loo_physical: Summary::default(),
        loo_log: Summary::default(),
        albedo_gap,
    };
    Ok((report, loo_weights))
}

/// Per material: the model [`LIMIT_STEP`] away from it against it, relative to its norm, from
/// the limit weights minus eᵢ (`limit`, row i) and the Gram matrix `gw`.
fn limit_errors(limit: &DMatrix<f64>, gw: &[f64], norms: &[f64]) -> Vec<f64> {
    let n = norms.len();
    let gwm = DMatrix::from_row_slice(n, n, gw);
    (0..n)
        .map(|i| {
            let e = limit.row(i).transpose();
            let r = (e.transpose() * &gwm * &e)[(0, 0)].max(0.0).sqrt();
            r / norms[i].max(f64::MIN_POSITIVE)
        })
        .collect()
}

/// The largest directional albedo (any channel, angle and point) at points with the given
/// weights: ā + Σ wᵢ (aᵢ − ā) at each, ā the inputs' mean albedo (albedo is linear in the table).
fn interpolated_max_albedo(albedos: &[Vec<[f64; 3]>], weights: &[DVector<f64>]) -> f64 {
    let n = albedos.len();
    let angles = albedos[0].len();
    let mean_albedo: Vec<[f64; 3]> = (0..angles)
        .map(|a| {
            let mut s = [0.0; 3];
            for m in albedos {
                for c in 0..3 {
                    s[c] += m[a][c] / n as f64;
                }
            }
            s
        })
        .collect();
    weights
        .iter()
        .flat_map(|w| {
            let mean_albedo = &mean_albedo;
            (0..angles).flat_map(move |a| {
                (0..3).map(move |c| {
                    mean_albedo[a][c]
                        + (0..n)
                            .map(|i| w[i] * (albedos[i][a][c] - mean_albedo[a][c]))
                            .sum::<f64>()
                })
            })
        })
        .fold(f64::NEG_INFINITY, f64::max)
}
