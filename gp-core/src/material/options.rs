//! [`MaterialOptions`]: how a material is made and evaluated.

use crate::error::Error;
use crate::table::Interpolation;

/// How a material is made and evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialOptions {
    /// Most rows to keep (clamped to the const capacity `M`). The default, `usize::MAX`, keeps
    /// as many as `M` holds: exact whenever N ≤ M.
    pub capacity: usize,
    /// Rows with |wᵢ| at or below this are dropped.
    pub threshold: f64,
    /// Lookup mode.
    pub interpolation: Interpolation,
    /// Clamp negative values (possible between materials) to 0; in trilinear mode each sample
    /// is clamped before blending, as in a baked table.
    pub clamp_negative: bool,
}

impl Default for MaterialOptions {
    fn default() -> Self {
        MaterialOptions {
            capacity: usize::MAX,
            threshold: 1e-6,
            interpolation: Interpolation::Nearest,
            clamp_negative: true,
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
