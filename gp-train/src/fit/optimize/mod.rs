//! Placing the latent points: PCA initialisation and the two optimisers of the likelihood.
//!
//! Use [`lbfgs`] (the default): it follows the analytic gradient and needs far fewer likelihood
//! evaluations. [`hooke_jeeves`] is the paper's derivative-free pattern search, kept as the
//! reference. Both are deterministic: same Gram matrix, options and seed ⇒ same points.

pub mod hooke_jeeves;
pub mod lbfgs;

use nalgebra::{DMatrix, SymmetricEigen};

use crate::fit::likelihood::Likelihood;
use crate::random::SplitMix64;

/// Options shared by the optimisers.
#[derive(Clone, Copy, Debug)]
pub struct OptimizeOptions {
    /// Stop after this many likelihood evaluations.
    pub max_evals: usize,
}

/// Where an optimiser stopped.
#[derive(Clone, Debug)]
pub struct Optimum {
    /// Latent points, N × d row-major.
    pub x: Vec<f64>,
    /// L there.
    pub value: f64,
    /// Likelihood evaluations used.
    pub evaluations: usize,
    /// Largest jitter any evaluation needed.
    pub max_jitter: f64,
}

/// Top-`dim` principal components of the materials from their Gram matrix (N × N row-major):
/// eigenvectors scaled by the square roots of their eigenvalues, then all points scaled so that
/// max |x| = 1. Each eigenvector's sign is fixed (largest entry positive) so the result is
/// deterministic. With `seed != 0`, a perturbation of 1e-3 breaks ties between identical inputs.
pub fn pca_init(gram: &[f64], n: usize, dim: usize, seed: u64) -> Vec<f64> {
    let g = DMatrix::from_row_slice(n, n, gram);
    let eig = SymmetricEigen::new(g);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        eig.eigenvalues[b]
            .total_cmp(&eig.eigenvalues[a])
            .then(a.cmp(&b))
    });
    let mut x = vec![0.0; n * dim];
    for (k, &e) in order.iter().take(dim).enumerate() {
        let v = eig.eigenvectors.column(e);
        let pivot = (0..n)
            .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
            .unwrap_or(0);
        let sign = if v[pivot] < 0.0 { -1.0 } else { 1.0 };
        let s = eig.eigenvalues[e].max(0.0).sqrt() * sign;
        for i in 0..n {
            x[i * dim + k] = v[i] * s;
        }
    }
    if seed != 0 {
        let mut rng = SplitMix64::new(seed, 0x5043_4120);
        for v in &mut x {
            *v += 1e-3 * rng.uniform(-1.0, 1.0);
        }
    }
    let max = (0..n)
        .map(|i| (0..dim).map(|k| x[i * dim + k].powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    if max > 0.0 {
        for v in &mut x {
            *v /= max;
        }
    }
    x
}

/// L(x), or −∞ where it cannot be evaluated (K not factorable even with jitter).
pub(crate) fn value_or_neg_inf(lik: &Likelihood, x: &[f64], max_jitter: &mut f64) -> f64 {
    match lik.evaluate(x, false) {
        Ok(e) => {
            *max_jitter = max_jitter.max(e.jitter);
            e.value
        }
        Err(_) => f64::NEG_INFINITY,
    }
}
