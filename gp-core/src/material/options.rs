//! [`MaterialOptions`]: how a material is made and evaluated.

use crate::error::Error;
use crate::table::Interpolation;

/// How a material is made and evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialOptions {
    /// Most rows (or basis components) to keep (clamped to the const capacity `M`). The
    /// default, `usize::MAX`, keeps as many as `M` holds: exact whenever N ≤ M (K ≤ M).
    pub capacity: usize,
    /// Rows with |wᵢ| (components with |c_k|) at or below this are dropped.
    pub threshold: f64,
    /// Lookup mode.
    pub interpolation: Interpolation,
    /// Clamp negative values (possible between materials) to 0; in trilinear mode each sample
    /// is clamped before blending, as in a baked table.
    pub clamp_negative: bool,
    /// Read the model's exact rows even when it has a basis (an error, [`Error::NoRows`], when
    /// it was written without them). Off by default: a basis model's materials read its K
    /// basis vectors, a model without a basis its rows.
    pub use_rows: bool,
}

impl Default for MaterialOptions {
    fn default() -> Self {
        MaterialOptions {
            capacity: usize::MAX,
            threshold: 1e-6,
            interpolation: Interpolation::Nearest,
            clamp_negative: true,
            use_rows: false,
        }
    }
}

impl MaterialOptions {
    /// A finite threshold ≥ 0 and a capacity ≥ 1.
    pub(super) fn check(&self) -> Result<(), Error> {
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return Err(Error::InvalidOption {
                option: "threshold",
            });
        }
        if self.capacity == 0 {
            return Err(Error::InvalidOption { option: "capacity" });
        }
        Ok(())
    }
}
