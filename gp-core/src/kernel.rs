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
    let n = model.material_count();
    if let Covariance::AtTrainingPoint(i) = covariance_vector(model, latent, out)? {
        out[..n].fill(0.0);
        out[i] = 1.0;
        return Ok(());
    }
    let out = &mut out[..n];
    forward_solve(model, out);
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

/// The GP's predictive variance at `latent`, relative to the prior's:
/// `σ²(x) = c(x, x) − k(x)ᵀ K⁻¹ k(x)`, for the covariance with the nugget's bump
/// (`c(x, x) = 1 + (δ + jitter) b(x)²`, [`nugget_bump`]), clamped at 0. It is 0 at a training
/// point and tends to 1 far from all of them: where the data supports the manifold.
/// `scratch` needs at least N elements.
///
/// ```
/// # fn demo(model: &gp_core::Model<'_>) -> Result<(), gp_core::Error> {
/// let mut scratch = vec![0.0; model.material_count()];
/// let far = [100.0, -100.0]; // a d = 2 model
/// let sigma2 = gp_core::host::predictive_variance(model, &far, &mut scratch)?;
/// assert!((sigma2 - 1.0).abs() < 1e-12);
/// # Ok(()) }
/// ```
pub fn predictive_variance(
    model: &Model<'_>,
    latent: &[f64],
    scratch: &mut [f64],
) -> Result<f64, Error> {
    let prior = match covariance_vector(model, latent, scratch)? {
        Covariance::AtTrainingPoint(_) => return Ok(0.0),
        Covariance::Vector { prior } => prior,
    };
    let y = &mut scratch[..model.material_count()];
    forward_solve(model, y);
    let explained: f64 = y.iter().map(|v| v * v).sum();
    Ok((prior - explained).max(0.0))
}

/// What [`covariance_vector`] found.
enum Covariance {
    /// `latent` is training point i (up to f32 rounding).
    AtTrainingPoint(usize),
    /// `out[..N]` holds k(x); `prior` is c(x, x).
    Vector { prior: f64 },
}

/// k(x) into `out[..N]` with the nugget's bump, or the training point `latent` is.
fn covariance_vector(
    model: &Model<'_>,
    latent: &[f64],
    out: &mut [f64],
) -> Result<Covariance, Error> {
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
            return Ok(Covariance::AtTrainingPoint(i));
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
    let bump = nugget_bump(r2, nearest2);
    let delta = h.nugget + h.fit.jitter;
    out[i] += delta * bump;
    Ok(Covariance::Vector {
        prior: 1.0 + delta * bump * bump,
    })
}

/// Solves L y = k in place (L: the stored Cholesky factor of K).
fn forward_solve(model: &Model<'_>, out: &mut [f64]) {
    for i in 0..out.len() {
        let mut s = out[i];
        for j in 0..i {
            s -= model.factor(i, j) * out[j];
        }
        out[i] = s / model.factor(i, i);
    }
}
