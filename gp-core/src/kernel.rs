//! The covariance function `c(x, x') = exp(-|x - x'|² / 2)` and kriging weights
//! `w(x) = K⁻¹ k(x)` (docs/DESIGN.md §2), computed in f64 from the model's stored Cholesky
//! factor, without allocation.

use crate::error::Error;
use crate::model::rows::ModelExt;
use crate::model::Model;

/// Checks a latent point against the model: right dimension, every coordinate finite.
pub(crate) fn check_latent(model: &Model<'_>, latent: &[f64]) -> Result<(), Error> {
    if latent.len() != model.latent_dim() {
        return Err(Error::DimensionMismatch {
            expected: model.latent_dim() as u32,
            actual: latent.len() as u32,
        });
    }
    if !latent.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFiniteLatent);
    }
    Ok(())
}

/// Whether `query` is training point `point` up to f32 rounding: renderers and the C API pass
/// latent points as f32, and a training point must still reproduce its material exactly (the
/// nugget makes `m` discontinuous there, so "almost equal" would not be close).
pub(crate) fn same_point(point: &[f64], query: &[f64]) -> bool {
    point
        .iter()
        .zip(query)
        .all(|(p, q)| libm::fabs(p - q) <= libm::fabs(*p) * f32::EPSILON as f64 + 1e-38)
}

/// The nugget's bump around training point i: `b(s) = (1 − s²)³` for `s = |x − xᵢ| / rᵢ < 1`,
/// else 0, with `rᵢ = ½ minⱼ≠ᵢ |xᵢ − xⱼ|` (docs/DESIGN.md §2).
///
/// The paper adds the nugget as `δ·[x = x']`, which keeps K well conditioned but makes the
/// interpolant jump next to each training point. `δ·b` has the same value at the training points,
/// so K and every stored weight are unchanged, and it falls continuously (with two continuous
/// derivatives) to 0 at `rᵢ`. The radii keep bumps apart (`rᵢ + rⱼ ≤ |xᵢ − xⱼ|`), so at most one
/// is non-zero at any x: the one of the nearest training point. `r2` is `|x − xᵢ|²` and
/// `nearest2` is `minⱼ≠ᵢ |xᵢ − xⱼ|²`.
pub fn nugget_bump(r2: f64, nearest2: f64) -> f64 {
    // s² = |x − xᵢ|² / rᵢ², rᵢ² = nearest2 / 4; NaN gives no bump.
    if r2 * 4.0 >= nearest2 || r2.is_nan() || nearest2.is_nan() {
        return 0.0;
    }
    let t = 1.0 - 4.0 * r2 / nearest2;
    t * t * t
}

/// Kriging weights at `latent` into `out[..N]` (`out` needs at least N elements).
///
/// `k(x)_i = exp(-|x - x_i|²/2) + (δ + jitter)·b(|x − xᵢ| / rᵢ)` with the bump of
/// [`nugget_bump`], so at a training point `k` is exactly column i of K, the weights are `e_i`,
/// and they are continuous around it. That case is returned exactly rather than through the
/// solve (a material at a training point reproduces it bit for bit). "x == x_i" allows f32
/// rounding of each coordinate.
pub fn kriging_weights(model: &Model<'_>, latent: &[f64], out: &mut [f64]) -> Result<(), Error> {
    check_latent(model, latent)?;
    let n = model.material_count();
    if out.len() < n {
        return Err(Error::BufferTooSmall {
            needed: n,
            actual: out.len(),
        });
    }
    let out = &mut out[..n];
    let mut closest = (0, f64::INFINITY);
    for i in 0..n {
        let point = model.latent_point(i).unwrap_or_default();
        if same_point(&point, latent) {
            out.fill(0.0);
            out[i] = 1.0;
            return Ok(());
        }
        let r2: f64 = point
            .iter()
            .zip(latent)
            .map(|(p, q)| (p - q) * (p - q))
            .sum();
        if r2 < closest.1 {
            closest = (i, r2);
        }
        out[i] = libm::exp(-0.5 * r2);
    }
    // Only the nearest training point's bump can be non-zero.
    let (i, r2) = closest;
    let point = model.latent_point(i).unwrap_or_default();
    let nearest2 = (0..n)
        .filter(|&j| j != i)
        .map(|j| {
            let other = model.latent_point(j).unwrap_or_default();
            point
                .iter()
                .zip(other.iter())
                .map(|(p, q)| (p - q) * (p - q))
                .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min);
    let h = model.header();
    out[i] += (h.nugget + h.fit.jitter) * nugget_bump(r2, nearest2);
    // Forward: L y = k.
    for i in 0..n {
        let mut s = out[i];
        for j in 0..i {
            s -= model.factor(i, j) * out[j];
        }
        out[i] = s / model.factor(i, i);
    }
    // Backward: Lᵀ w = y.
    for i in (0..n).rev() {
        let mut s = out[i];
        for j in i + 1..n {
            s -= model.factor(j, i) * out[j];
        }
        out[i] = s / model.factor(i, i);
    }
    Ok(())
}
