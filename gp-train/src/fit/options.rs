//! What a fit can be told, and the checks that keep it in range.

use gp_core::host::format::{Layout, Optimizer, PlacementWeight, Precision};
use gp_core::{DataSpace, ScaleScope};

use crate::error::{Error, Result};

/// Everything `fit` can be told.
#[derive(Clone, Copy, Debug)]
pub struct FitOptions {
    /// Latent dimension d (1..=16).
    pub dim: usize,
    /// Nugget δ (0 < δ ≤ 1).
    pub nugget: f64,
    /// Seed (0: no tie-breaking perturbation of the PCA start).
    pub seed: u64,
    /// Optimiser.
    pub optimizer: Optimizer,
    /// Likelihood evaluation budget.
    pub max_evals: usize,
    /// Data transform for placement.
    pub placement: PlacementWeight,
    /// Payload precision.
    pub precision: Precision,
    /// Payload layout.
    pub layout: Layout,
    /// Stream the files twice instead of holding the rows.
    pub low_memory: bool,
    /// The data space the values are interpolated in.
    pub space: DataSpace,
    /// Store a truncated basis of this many vectors ([`crate::fit::basis`]); None: exact rows
    /// only, the default.
    pub basis: Option<usize>,
    /// With a basis, keep the exact rows too.
    pub keep_rows: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            dim: 2,
            nugget: 1e-4,
            seed: 1,
            optimizer: Optimizer::Lbfgs,
            max_evals: 20_000,
            // Measured (docs/ACCURACY.md, "Data spaces and the default"): the plausible
            // construction with the lowest leave-one-out error.
            placement: PlacementWeight::Cosine,
            precision: Precision::F32,
            // Measured: bin-major point queries are faster at every capacity
            // (docs/PERFORMANCE.md, "Layout").
            layout: Layout::BinMajor,
            low_memory: false,
            space: DEFAULT_SPACE,
            basis: None,
            keep_rows: false,
        }
    }
}

/// The default data space: softplus with τ the median of each value.
pub const DEFAULT_SPACE: DataSpace = DataSpace::Softplus {
    fraction: 1.0,
    scope: ScaleScope::Value,
};

impl FitOptions {
    /// The paper's construction: the linear space, latent points placed on the raw data.
    pub fn paper() -> Self {
        FitOptions {
            placement: PlacementWeight::None,
            space: DataSpace::Linear,
            ..FitOptions::default()
        }
    }

    pub(crate) fn check(&self) -> Result<()> {
        if !(1..=gp_core::host::format::MAX_LATENT_DIM as usize).contains(&self.dim) {
            return Err(Error::InvalidArgument(format!(
                "--dim {} is not in 1..=16",
                self.dim
            )));
        }
        if !(self.nugget.is_finite() && self.nugget > 0.0 && self.nugget <= 1.0) {
            return Err(Error::InvalidArgument(format!(
                "--nugget {} is not in (0, 1]",
                self.nugget
            )));
        }
        if !self.space.is_valid() {
            return Err(Error::InvalidArgument(format!(
                "--space {:?}: --space-fraction must be in (0, 1e6] and --space-exponent in (0, 1]",
                self.space
            )));
        }
        if self.space != DataSpace::Linear && self.placement == PlacementWeight::Log {
            return Err(Error::InvalidArgument(
                "--placement-weight log maps linear values; use it with --space linear".into(),
            ));
        }
        if self.basis == Some(0) {
            return Err(Error::InvalidArgument(
                "--basis must be at least 1 (N − 1 vectors are exact)".into(),
            ));
        }
        if self.keep_rows && self.basis.is_none() {
            return Err(Error::InvalidArgument(
                "--keep-rows applies to a basis model: give --basis K too".into(),
            ));
        }
        if self.max_evals == 0 {
            return Err(Error::InvalidArgument(
                "--max-evals must be at least 1".into(),
            ));
        }
        Ok(())
    }
}
