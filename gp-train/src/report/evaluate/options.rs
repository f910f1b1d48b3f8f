//! What `evaluate` can be told.

use gp_core::host::format::PlacementWeight;
use gp_core::DataSpace;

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
    /// The data space the fits interpolate in; the Gram-based figures (exactness, limit,
    /// leave-one-out, PCA) are then measured on its values, plausibility in physical units.
    pub space: DataSpace,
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
            placement: PlacementWeight::Cosine,
            space: crate::fit::options::DEFAULT_SPACE,
        }
    }
}

impl EvaluateOptions {
    /// The paper's construction: the linear space, latent points placed on the raw data.
    pub fn paper() -> Self {
        EvaluateOptions {
            placement: PlacementWeight::None,
            space: DataSpace::Linear,
            ..EvaluateOptions::default()
        }
    }
}
