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
//!   `gp-train project` makes ([`crate::fit::latent_search`]; outside the linear space each of its
//!   ends is then refined on the physical error, [`crate::fit::physical_refinement`]), and its
//!   error. PCA with d components on the same N − 1 materials, in the same weighted norm, is the
//!   comparison.
//! - **Plausibility**: at random latent points between materials (as `gp-train bench` picks
//!   them), the fraction of negative values over all valid bins and channels, and the largest
//!   directional albedo. Albedo is linear in the table, so it is interpolated from the inputs'
//!   albedos with the same weights (negative values included, i.e. before any clamping).

mod albedo_gap;
mod dimension;
mod images;
mod leave_one_out;
mod options;
mod pass;

pub use crate::fit::physical_refinement::SAMPLED_BINS;
/// The sky the image-space errors light with (now [`crate::picture::environments::sky`]).
pub use crate::picture::environments::sky as environment;
pub use images::{view, IMAGE_SIZE};

pub use dimension::{DimensionReport, LIMIT_STEP};
pub use options::EvaluateOptions;

use std::time::Instant;

use gp_core::host::format::{Optimizer, PlacementWeight};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::fit::gram::{gram_pass, GramPass};
use crate::fit::physical_refinement::InputsSample;
use crate::fit::{FitOptions, Placement};
use crate::io::inputs::InputSet;
use crate::progress::Progress;
pub use crate::report::statistics::Summary;

use dimension::{dimension_report, fit_weights, Shared};
use pass::{evaluation_pass, input_albedos, physical_loo};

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
    check(n, options)?;
    let mut seconds = [0.0; 5];
    let start = Instant::now();
    let (pass, gw) = measuring_gram_pass(inputs, options, progress)?;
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

    let start = Instant::now();
    let fits = full_fits(&pass, options, progress)?;
    seconds[2] = start.elapsed().as_secs_f64();

    // The weights of every evaluation point, applied in one pass over the inputs.
    let start = Instant::now();
    let mut training = Vec::new();
    let mut random = Vec::new();
    let mut probes = Vec::new();
    for (fit, &dim) in fits.iter().zip(&options.dims) {
        let w = fit_weights(fit, dim, n, options)?;
        training.push(w.training);
        random.push(w.random);
        probes.push(w.probes);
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

    let start = Instant::now();
    // The physical refinement of the projections, for spaces other than linear.
    let sample = match options.space {
        gp_core::DataSpace::Linear => None,
        _ => Some(InputsSample::new(
            inputs,
            &pass,
            &(0..n).collect::<Vec<_>>(),
            progress,
        )?),
    };
    let view = images::view();
    let input_images = images::input_images(inputs, &view, progress)?;
    let shared = Shared {
        inputs,
        pass: &pass,
        gw: &gw,
        norms: &norms,
        totals: &totals,
        albedos: &albedos,
        albedo: &albedo,
        input_albedo: &input_albedo,
        sample: sample.as_ref(),
        view: &view,
        input_images: &input_images,
        options,
    };
    let bar = progress.bar((n * fits.len()) as u64, "leave-one-out");
    let mut dims = Vec::new();
    let mut loo_weights: Vec<Vec<Vec<f64>>> = Vec::new();
    for (k, (fit, &dim)) in fits.iter().zip(&options.dims).enumerate() {
        let (report, weights) = dimension_report(&shared, k, fit, dim, &probes[k], &bar, progress)?;
        dims.push(report);
        loo_weights.push(weights);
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

/// The evaluation's own preconditions on `n` materials and the options.
fn check(n: usize, options: &EvaluateOptions) -> Result<()> {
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
    Ok(())
}

/// The Gram pass, with the Gram matrix that places the points as the pass's placement Gram and
/// the cosine-weighted one, which measures, returned (row-major).
fn measuring_gram_pass(
    inputs: &InputSet,
    options: &EvaluateOptions,
    progress: &Progress,
) -> Result<(GramPass, Vec<f64>)> {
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
    Ok((pass, gw))
}

/// The full fit of every dimension in `options.dims`.
fn full_fits(
    pass: &GramPass,
    options: &EvaluateOptions,
    progress: &Progress,
) -> Result<Vec<Placement>> {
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
        fits.push(crate::fit::place(pass, &opts, progress)?);
    }
    Ok(fits)
}
