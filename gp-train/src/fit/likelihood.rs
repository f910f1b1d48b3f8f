//! The GP log-likelihood of latent points and its gradient (docs/DESIGN.md §2), from the N × N Gram
//! matrix alone:
//!
//! `L(X) = −D/2 · log|K| − 1/2 · tr(K⁻¹ G) − N·D/2 · log 2π`,
//! `∂L/∂K = 1/2 · (K⁻¹ G K⁻¹ − D·K⁻¹)`, `∂K_ij/∂x_i = −(x_i − x_j) · K_ij`.
//!
//! `log|K|` comes from the Cholesky factor (a determinant over- or underflows for N ≈ 100). When
//! Cholesky fails, a jitter ladder adds 10·δ, 100·δ, … to the diagonal until it succeeds; the
//! jitter used is returned with every evaluation, never applied silently.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};

/// Largest jitter the ladder tries before giving up.
pub const MAX_JITTER: f64 = 1e-1;

/// `K(X) + (nugget + jitter) I` for latent points `x` (N × d, row-major).
pub fn kernel_matrix(x: &[f64], dim: usize, diagonal: f64) -> DMatrix<f64> {
    let n = x.len() / dim;
    DMatrix::from_fn(n, n, |i, j| {
        let r2: f64 = (0..dim)
            .map(|k| (x[i * dim + k] - x[j * dim + k]).powi(2))
            .sum();
        (-0.5 * r2).exp() + if i == j { diagonal } else { 0.0 }
    })
}

/// Cholesky of K + (δ + jitter) I with the smallest jitter on the ladder (0, 10δ, 100δ, …) that
/// works. Returns the factor and the jitter.
pub fn factor_with_ladder(
    x: &[f64],
    dim: usize,
    nugget: f64,
) -> Result<(nalgebra::Cholesky<f64, nalgebra::Dyn>, f64)> {
    let mut jitter = 0.0;
    loop {
        if let Some(c) = kernel_matrix(x, dim, nugget + jitter).cholesky() {
            return Ok((c, jitter));
        }
        jitter = if jitter == 0.0 {
            10.0 * nugget.max(1e-15)
        } else {
            10.0 * jitter
        };
        if jitter > MAX_JITTER || x.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "K is not positive definite even with jitter {MAX_JITTER} (non-finite latent points?)"
            )));
        }
    }
}

/// One evaluation.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// L(X).
    pub value: f64,
    /// Jitter the ladder needed (0 when none).
    pub jitter: f64,
    /// ∂L/∂X (N × d, row-major), when asked for.
    pub gradient: Option<Vec<f64>>,
}

/// The likelihood of one Gram matrix.
#[derive(Clone, Debug)]
pub struct Likelihood {
    gram: DMatrix<f64>,
    n: usize,
    d: f64,
    dim: usize,
    nugget: f64,
}

impl Likelihood {
    /// For Gram matrix `gram` (N × N row-major) of data with `d` columns, latent dimension `dim`.
    pub fn new(gram: &[f64], n: usize, d: usize, dim: usize, nugget: f64) -> Self {
        Likelihood {
            gram: DMatrix::from_row_slice(n, n, gram),
            n,
            d: d as f64,
            dim,
            nugget,
        }
    }

    /// Number of materials.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Latent dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// L(X), with ∂L/∂X when `gradient`.
    pub fn evaluate(&self, x: &[f64], gradient: bool) -> Result<Evaluation> {
        let (chol, jitter) = factor_with_ladder(x, self.dim, self.nugget)?;
        let l = chol.l_dirty();
        let log_det: f64 = 2.0 * (0..self.n).map(|i| l[(i, i)].ln()).sum::<f64>();
        let kinv_g = chol.solve(&self.gram);
        let trace = kinv_g.trace();
        let n = self.n as f64;
        let value = -0.5 * self.d * log_det
            - 0.5 * trace
            - 0.5 * n * self.d * (2.0 * std::f64::consts::PI).ln();
        let gradient = gradient.then(|| {
            let kinv = chol.inverse();
            // dL/dK = 1/2 (K⁻¹ G K⁻¹ − D K⁻¹)
            let b = (&kinv_g * &kinv - &kinv * self.d) * 0.5;
            let mut g = vec![0.0; self.n * self.dim];
            for i in 0..self.n {
                for j in 0..self.n {
                    if i == j {
                        continue;
                    }
                    let r2: f64 = (0..self.dim)
                        .map(|k| (x[i * self.dim + k] - x[j * self.dim + k]).powi(2))
                        .sum();
                    let kij = (-0.5 * r2).exp();
                    let s = -(b[(i, j)] + b[(j, i)]) * kij;
                    for k in 0..self.dim {
                        g[i * self.dim + k] += s * (x[i * self.dim + k] - x[j * self.dim + k]);
                    }
                }
            }
            g
        });
        Ok(Evaluation {
            value,
            jitter,
            gradient,
        })
    }
}

/// 2-norm condition number of K + (δ + jitter) I.
pub fn condition_number(x: &[f64], dim: usize, diagonal: f64) -> f64 {
    let e = kernel_matrix(x, dim, diagonal).symmetric_eigenvalues();
    let (lo, hi) = e
        .iter()
        .fold((f64::MAX, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
    hi / lo
}

/// Kriging weights `K⁻¹ k(x)` at query `q` (f64 reference, for tests and tools), with the
/// nugget's continuous bump as gp-core applies it.
pub fn weights(x: &[f64], dim: usize, diagonal: f64, q: &[f64]) -> Result<Vec<f64>> {
    let (chol, jitter) = factor_with_ladder(x, dim, diagonal)?;
    Ok(weights_with(&chol, x, dim, diagonal + jitter, q)
        .iter()
        .cloned()
        .collect())
}

/// [`weights`] from a factor of `K + diagonal·I`: `k(x)ᵢ = exp(−|x − xᵢ|²/2)` plus `diagonal` ×
/// [`gp_core::host::nugget_bump`] of the nearest point, so the weights are eᵢ at xᵢ and
/// continuous around it (not snapped: a query equal to xᵢ goes through the solve).
pub fn weights_with(
    chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>,
    x: &[f64],
    dim: usize,
    diagonal: f64,
    q: &[f64],
) -> DVector<f64> {
    let n = x.len() / dim;
    let dist2 =
        |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum() };
    let point = |i: usize| &x[i * dim..(i + 1) * dim];
    let r2: Vec<f64> = (0..n).map(|i| dist2(point(i), q)).collect();
    let mut k = DVector::from_fn(n, |i, _| (-0.5 * r2[i]).exp());
    if let Some(i) = (0..n).min_by(|&a, &b| r2[a].total_cmp(&r2[b])) {
        let nearest2 = (0..n)
            .filter(|&j| j != i)
            .map(|j| dist2(point(i), point(j)))
            .fold(f64::INFINITY, f64::min);
        k[i] += diagonal * gp_core::host::nugget_bump(r2[i], nearest2);
    }
    chol.solve(&k)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small problem: G = A Aᵀ for a fixed A, points on a spiral.
    fn problem(n: usize, dim: usize) -> (Vec<f64>, Vec<f64>, usize) {
        let d = 40;
        let a: Vec<f64> = (0..n * d)
            .map(|k| ((k * 7919) % 113) as f64 / 50.0 - 1.0)
            .collect();
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                g[i * n + j] = (0..d).map(|k| a[i * d + k] * a[j * d + k]).sum();
            }
        }
        let x = (0..n * dim)
            .map(|k| 0.3 * (k as f64 * 0.7).sin() + 0.05 * k as f64)
            .collect();
        (g, x, d)
    }

    #[test]
    fn gradient_matches_central_differences() {
        for (n, dim) in [(6, 1), (7, 2), (5, 3)] {
            let (g, x, d) = problem(n, dim);
            let lik = Likelihood::new(&g, n, d, dim, 1e-3);
            let grad = lik.evaluate(&x, true).unwrap().gradient.unwrap();
            for k in 0..x.len() {
                let h = 1e-5;
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[k] += h;
                xm[k] -= h;
                let fd = (lik.evaluate(&xp, false).unwrap().value
                    - lik.evaluate(&xm, false).unwrap().value)
                    / (2.0 * h);
                let scale = grad.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(
                    (fd - grad[k]).abs() <= 1e-6 * scale,
                    "n={n} d={dim} k={k}: {fd} vs {}",
                    grad[k]
                );
            }
        }
    }

    #[test]
    fn jitter_ladder_reports_what_it_added() {
        // Two identical points and a nugget too small to keep K numerically positive definite.
        let x = [0.0, 0.0, 0.5];
        let (_, jitter) = factor_with_ladder(&x, 1, 1e-18).unwrap();
        assert!(jitter > 0.0, "ladder was not used");
        let (_, none) = factor_with_ladder(&x, 1, 1e-3).unwrap();
        assert_eq!(none, 0.0);
    }
}
