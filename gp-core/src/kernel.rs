//! The covariance function and kriging weights `w(x) = K⁻¹ k(x)` (docs/DESIGN.md §2), computed in f64
//! from the model's stored Cholesky factor, without allocation.

use crate::error::Error;
use crate::model::Model;

/// `c(x, x') = exp(-|x - x'|² / 2)` for points given as slices of equal length.
pub fn covariance(a: &[f64], b: &[f64]) -> f64 {
    let r2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    libm::exp(-0.5 * r2)
}

/// Checks a latent point against the model: right dimension, every coordinate finite.
pub fn check_latent(model: &Model<'_>, latent: &[f64]) -> Result<(), Error> {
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
pub fn same_point(point: &[f64], query: &[f64]) -> bool {
    point
        .iter()
        .zip(query)
        .all(|(p, q)| libm::fabs(p - q) <= libm::fabs(*p) * f32::EPSILON as f64 + 1e-38)
}

/// Kriging weights at `latent` into `out[..N]` (`out` needs at least N elements).
///
/// `k(x)_i = exp(-|x - x_i|²/2) + (δ + jitter)·[x == x_i]`, so at a training point `k` is exactly
/// column i of K and the weights are `e_i`; that case is returned exactly rather than through
/// the solve (a material at a training point reproduces it bit for bit). "x == x_i" allows f32
/// rounding of each coordinate ([`same_point`]).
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
    for i in 0..n {
        let point = model.latent_point(i).unwrap_or_default();
        if same_point(&point, latent) {
            out.fill(0.0);
            out[i] = 1.0;
            return Ok(());
        }
        out[i] = covariance(&point, latent);
    }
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
