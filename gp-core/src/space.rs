//! Data spaces: the values a model interpolates, `y = T(ρ)`, and the map back, `ρ = T⁻¹(m_y(x))`
//! (`docs/DESIGN.md` §2, "Data spaces").
//!
//! [`DataSpace`]'s documentation has the details and the examples.

use serde::{Deserialize, Serialize};

/// Where a space's per-value scale comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ScaleScope {
    /// The median over the materials of each value (bin and channel).
    #[default]
    Value,
    /// The median over the materials and the three channels of each bin.
    Bin,
}

/// The space a model's values are interpolated in.
///
/// Data spaces: the values a model interpolates, `y = T(ρ)`, and the map back, `ρ = T⁻¹(m_y(x))`
/// (`docs/DESIGN.md` §2, "Data spaces").
///
/// A model stores its mean and rows in its space; every lookup and bake maps each interpolated
/// value back to physical units with [`DataSpace::to_physical`], before clamping and before
/// trilinear blending. Every space is exact at the inputs (`T⁻¹(T(ρ)) = ρ` to rounding); only
/// the linear space keeps the BRDF linear in the data.
///
/// Which to use:
/// - [`DataSpace::Linear`]: the paper's; values can go negative between materials.
/// - [`DataSpace::Softplus`]: `y = τ ln(e^{ρ/τ} − 1)`, `ρ = τ ln(1 + e^{y/τ})`: linear for
///   ρ ≫ τ, logarithmic near 0, and never negative. τ is `fraction` × the median over the
///   materials of the value (or of the bin's values, see [`ScaleScope`]), stored per value.
/// - [`DataSpace::Power`]: `y = ρ^p`, `ρ = max(y, 0)^{1/p}`.
/// - [`DataSpace::Log`]: `y = ln(1 + ρ/ε)`, `ρ = ε (e^y − 1)`, ε = `fraction` × the median,
///   stored per value. That is `ln(ρ + ε)` shifted by the per-value constant `ln ε` (Nielsen et
///   al. 2015 divide by one as well), which changes no interpolant: the shift moves the mean and
///   the rows alike, and centring removes it from the Gram matrix. Stored in f32, this form
///   keeps ρ's relative precision where ρ ≪ ε, so the space is exact there too (format 3).
///
/// A value of `scale` (τ or ε) is the model's `space_scales` entry for that value.
///
/// ```
/// use gp_core::host::DataSpaceExt; // the forward map, T(ρ)
/// use gp_core::{DataSpace, ScaleScope};
/// let s = DataSpace::Softplus { fraction: 0.1, scope: ScaleScope::Value };
/// let tau = 0.02;
/// for rho in [0.0, 1e-6, 0.01, 0.5, 300.0] {
///     let y = s.from_physical(rho, tau);
///     assert!((s.to_physical(y, tau) - rho).abs() <= 1e-12 * rho);
/// }
/// // However far below the data an interpolated y falls, the BRDF value is not negative.
/// assert!(s.to_physical(-5.0, tau) >= 0.0 && s.to_physical(-1e300, tau) == 0.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub enum DataSpace {
    /// Physical values, as the paper does.
    #[default]
    Linear,
    /// `y = τ ln(e^{max(ρ, ε)/τ} − 1)` with τ = `fraction` × median, ε = 2⁻²⁰ τ.
    Softplus {
        /// τ as a fraction of the median.
        fraction: f64,
        /// What the median is taken over.
        scope: ScaleScope,
    },
    /// `y = ρ^exponent`.
    Power {
        /// The exponent p, in (0, 1].
        exponent: f64,
    },
    /// `y = ln(1 + ρ/ε)` (`ln(ρ + ε)` up to a per-value shift) with ε = `fraction` × median.
    Log {
        /// ε as a fraction of the median.
        fraction: f64,
        /// What the median is taken over.
        scope: ScaleScope,
    },
}

/// ε / τ of the softplus space: values below ε map to `T(ε) ≈ −13.9 τ`, which keeps `T(0)`
/// finite, and the inverse returns 0 for anything within 2⁻¹⁰ of ε (what f32 storage of `T(ε)`
/// can blur), so that a zero input comes back as exactly zero and no value is ever negative.
/// Values below about 1e-6 τ are the price: they come back as 0.
pub(crate) const SOFTPLUS_FLOOR: f64 = 1.0 / (1u64 << 20) as f64;

/// Smallest scale (τ or ε, sr⁻¹) a value gets, where the median of its value is 0.
pub(crate) const MIN_SCALE: f64 = 1e-9;

/// ln(1 + e^z), without overflow.
#[inline]
fn softplus(z: f64) -> f64 {
    z.max(0.0) + libm::log1p(libm::exp(-z.abs()))
}

impl DataSpace {
    /// Whether the model stores a scale per value for this space.
    pub fn has_scales(&self) -> bool {
        matches!(self, DataSpace::Softplus { .. } | DataSpace::Log { .. })
    }

    /// The scope of its per-value scales (None for spaces without them).
    pub fn scope(&self) -> Option<ScaleScope> {
        match *self {
            DataSpace::Softplus { scope, .. } | DataSpace::Log { scope, .. } => Some(scope),
            _ => None,
        }
    }

    /// Whether the parameters are in range (fractions finite and positive, exponent in (0, 1]).
    pub fn is_valid(&self) -> bool {
        match *self {
            DataSpace::Linear => true,
            DataSpace::Softplus { fraction, .. } | DataSpace::Log { fraction, .. } => {
                fraction.is_finite() && fraction > 0.0 && fraction <= 1e6
            }
            DataSpace::Power { exponent } => {
                exponent.is_finite() && exponent > 0.0 && exponent <= 1.0
            }
        }
    }

    /// `T⁻¹(y)`: an interpolated value back in physical units (sr⁻¹). Softplus and power give
    /// values ≥ 0; log gives values ≥ −ε; linear any value.
    #[inline]
    pub fn to_physical(&self, y: f64, scale: f64) -> f64 {
        match *self {
            DataSpace::Linear => y,
            DataSpace::Softplus { .. } => {
                let r = scale * softplus(y / scale);
                if r <= scale * SOFTPLUS_FLOOR * (1.0 + 1.0 / 1024.0) {
                    0.0
                } else {
                    r
                }
            }
            DataSpace::Power { exponent } => libm::pow(y.max(0.0), 1.0 / exponent),
            DataSpace::Log { .. } => scale * libm::expm1(y),
        }
    }
}

/// The forward map into a data space and the choice of its scales: what a writer needs to store
/// a model's values (lookups only map back, with [`DataSpace::to_physical`]).
pub trait DataSpaceExt {
    /// The scale of a value whose median over the materials is `median`.
    fn scale_for(&self, median: f64) -> f64;

    /// `T(ρ)`: a physical value (sr⁻¹, ≥ 0) in this space, with the value's `scale`.
    // The pair of `DataSpace::to_physical`: a map of the space, so it takes the space as `self`.
    #[allow(clippy::wrong_self_convention)]
    fn from_physical(&self, rho: f64, scale: f64) -> f64;
}

impl DataSpaceExt for DataSpace {
    fn scale_for(&self, median: f64) -> f64 {
        match *self {
            DataSpace::Softplus { fraction, .. } | DataSpace::Log { fraction, .. } => {
                libm::fmax(fraction * median, MIN_SCALE)
            }
            _ => 1.0,
        }
    }

    fn from_physical(&self, rho: f64, scale: f64) -> f64 {
        let rho = rho.max(0.0);
        match *self {
            DataSpace::Linear => rho,
            DataSpace::Softplus { .. } => {
                // τ ln(e^{r/τ} − 1) = r + τ ln(1 − e^{−r/τ}), exact for small and large r.
                let r = rho.max(scale * SOFTPLUS_FLOOR);
                r + scale * libm::log(-libm::expm1(-r / scale))
            }
            DataSpace::Power { exponent } => libm::pow(rho, exponent),
            DataSpace::Log { .. } => libm::log1p(rho / scale),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPACES: [DataSpace; 4] = [
        DataSpace::Linear,
        DataSpace::Softplus {
            fraction: 0.1,
            scope: ScaleScope::Value,
        },
        DataSpace::Power {
            exponent: 1.0 / 3.0,
        },
        DataSpace::Log {
            fraction: 0.1,
            scope: ScaleScope::Value,
        },
    ];

    /// Values from 1e-8 to 1e4 sr⁻¹ and 0, at scales from 1e-6 to 10.
    fn grid() -> impl Iterator<Item = (f64, f64)> {
        (0..=60).flat_map(|i| {
            let rho = if i == 0 {
                0.0
            } else {
                10f64.powf(-8.0 + 12.0 * i as f64 / 60.0)
            };
            (0..=7).map(move |j| (rho, 10f64.powi(j - 6)))
        })
    }

    #[test]
    fn every_space_inverts_its_map() {
        for space in SPACES {
            for (rho, scale) in grid() {
                let back = space.to_physical(space.from_physical(rho, scale), scale);
                // Softplus gives up values below its floor (they come back as 0).
                let floor = match space {
                    DataSpace::Softplus { .. } => 1.01 * scale * SOFTPLUS_FLOOR,
                    _ => 0.0,
                };
                let tol = 1e-12 * rho + if rho < floor { rho } else { 0.0 };
                let tol = tol
                    + if matches!(space, DataSpace::Log { .. }) {
                        1e-15 * scale
                    } else {
                        0.0
                    };
                assert!(
                    (back - rho).abs() <= tol,
                    "{space:?} rho {rho:e} scale {scale:e}: back {back:e}"
                );
            }
        }
    }

    #[test]
    fn softplus_and_power_never_go_negative_and_keep_order() {
        for space in &SPACES[1..3] {
            let mut last = -1.0;
            for k in 0..=4000 {
                let y = -50.0 + 0.025 * k as f64;
                let rho = space.to_physical(y, 0.3);
                assert!(rho >= 0.0 && rho.is_finite(), "{space:?} y {y}: {rho}");
                assert!(rho >= last, "{space:?} is not monotone at y {y}");
                last = rho;
            }
        }
        // Large values are nearly linear in the softplus space.
        let s = SPACES[1];
        assert!((s.from_physical(10.0, 0.01) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn parameters_are_checked() {
        assert!(SPACES.iter().all(DataSpace::is_valid));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(!DataSpace::Softplus {
                fraction: bad,
                scope: ScaleScope::Bin
            }
            .is_valid());
        }
        for bad in [0.0, 1.5, f64::NAN] {
            assert!(!DataSpace::Power { exponent: bad }.is_valid());
        }
        assert_eq!(SPACES[1].scale_for(0.0), MIN_SCALE);
        assert!((SPACES[1].scale_for(2.0) - 0.2).abs() < 1e-15);
    }
}
