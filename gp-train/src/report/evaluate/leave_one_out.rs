//! Leave-one-out from Gram quantities alone: the N − 1 materials' Gram matrix and products
//! with the held-out one, the GP fit without it (warm-started and refined), its projection, and
//! PCA with as many components as the comparison.

use crate::error::Result;
use crate::fit::likelihood::{factor_with_ladder, Likelihood};
use crate::fit::optimize::{hooke_jeeves, lbfgs, OptimizeOptions};
use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::options::EvaluateOptions;
use super::projection::{refine, BinSample};

/// Gram matrices of the N − 1 materials other than j, centred on their own mean, and their
/// products with j: with Σᵢ Zcᵢ = 0, `Yᵢ = Zcᵢ + Zcⱼ/(N−1)` and `y = Zcⱼ · N/(N−1)`.
fn leave_out(g: &[f64], n: usize, j: usize) -> (Vec<f64>, Vec<f64>, f64) {
    let m = (n - 1) as f64;
    let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
    let gjj = g[j * n + j];
    let mut b = Vec::with_capacity(others.len() * others.len());
    for &i in &others {
        for &k in &others {
            b.push(g[i * n + k] + (g[i * n + j] + g[k * n + j]) / m + gjj / (m * m));
        }
    }
    let scale = n as f64 / m;
    let by: Vec<f64> = others
        .iter()
        .map(|&i| scale * (g[i * n + j] + gjj / m))
        .collect();
    (b, by, gjj * scale * scale)
}

/// ‖Σ wᵢ Yᵢ − y‖² from Gram quantities.
fn residual(b: &DMatrix<f64>, by: &DVector<f64>, yy: f64, w: &DVector<f64>) -> f64 {
    ((w.transpose() * b * w)[(0, 0)] - 2.0 * w.dot(by) + yy).max(0.0)
}

/// PCA with `dim` components of the N − 1 materials: the squared residual of y.
fn pca_residual(b: &DMatrix<f64>, by: &DVector<f64>, yy: f64, dim: usize) -> f64 {
    let eig = SymmetricEigen::new(b.clone());
    let mut order: Vec<usize> = (0..b.nrows()).collect();
    order.sort_by(|&p, &q| eig.eigenvalues[q].total_cmp(&eig.eigenvalues[p]));
    let top = eig.eigenvalues[order[0]].max(0.0);
    let mut explained = 0.0;
    for &e in order.iter().take(dim) {
        let l = eig.eigenvalues[e];
        if l > 1e-12 * top {
            explained += eig.eigenvectors.column(e).dot(by).powi(2) / l;
        }
    }
    (yy - explained).max(0.0)
}

/// One held-out material.
pub(super) struct HeldOut {
    /// Squared GP residual in the weighted norm of the space's values.
    pub(super) residual: f64,
    /// Squared PCA residual, same norm.
    pub(super) pca: f64,
    /// The latent point j was projected to (Gram-based, in the space's values).
    pub(super) latent: Vec<f64>,
    /// The point after the refinement in physical units (the same point without a sample).
    pub(super) physical_latent: Vec<f64>,
    /// The kriging weights there, over the other materials in order.
    pub(super) physical_weights: Vec<f64>,
}

/// Leave-one-out of material j: the N − 1 fit, j's projection on Gram quantities, and with a
/// bin sample its refinement on the physical error ([`super::projection`]).
pub(super) fn leave_one_out(
    pass: &crate::fit::gram::GramPass,
    gw: &[f64],
    fit: &crate::fit::Placement,
    dim: usize,
    j: usize,
    options: &EvaluateOptions,
    sample: Option<&BinSample>,
) -> Result<HeldOut> {
    let n = pass.n;
    // The leave-one-out fit optimises the same data the full fit did.
    let (b_raw, _, _) = leave_out(pass.placement(), n, j);
    let (b, by, yy) = leave_out(gw, n, j);
    let (b, by) = (
        DMatrix::from_row_slice(n - 1, n - 1, &b),
        DVector::from_vec(by),
    );
    let pca = pca_residual(&b, &by, yy, dim);

    // The fit without j: the other points, refined on their own likelihood.
    let mut x: Vec<f64> = (0..n)
        .filter(|&i| i != j)
        .flat_map(|i| fit.latent[i * dim..(i + 1) * dim].iter().copied())
        .collect();
    if options.loo_evals > 0 {
        let lik = Likelihood::new(&b_raw, n - 1, pass.d(), dim, options.nugget);
        let budget = OptimizeOptions {
            max_evals: options.loo_evals,
        };
        x = lbfgs::maximize(&lik, &x, budget, &|_, _| {}).x;
    }
    let (chol, jitter) = factor_with_ladder(&x, dim, options.nugget)?;
    let diagonal = options.nugget + jitter;
    let error = |q: &[f64]| {
        residual(
            &b,
            &by,
            yy,
            &crate::fit::likelihood::weights_with(&chol, &x, dim, diagonal, q),
        )
    };
    // Starts: j's own full-fit point, and the three training points that reproduce j best.
    let mut starts: Vec<(f64, Vec<f64>)> = (0..n - 1)
        .map(|i| {
            let p = x[i * dim..(i + 1) * dim].to_vec();
            (error(&p), p)
        })
        .collect();
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    starts.truncate(3);
    let own = fit.latent[j * dim..(j + 1) * dim].to_vec();
    starts.push((error(&own), own));
    let budget = OptimizeOptions {
        max_evals: options.projection_evals.max(1),
    };
    let mut ends: Vec<(f64, Vec<f64>)> = starts
        .iter()
        .map(|(_, s)| {
            let (q, v, _) = hooke_jeeves::maximize_fn(&mut |q| -error(q), s, 0.25, budget);
            (-v, q)
        })
        .collect();
    ends.sort_by(|a, b| a.0.total_cmp(&b.0));
    let best = ends[0].clone();
    let (physical_latent, physical_weights) = match sample {
        Some(sample) => refine(
            sample,
            pass,
            j,
            &x,
            &chol,
            diagonal,
            dim,
            &ends.iter().map(|e| e.1.clone()).collect::<Vec<_>>(),
            options.projection_evals,
        ),
        None => (
            best.1.clone(),
            crate::fit::likelihood::weights_with(&chol, &x, dim, diagonal, &best.1)
                .iter()
                .copied()
                .collect(),
        ),
    };
    Ok(HeldOut {
        residual: best.0,
        pca,
        latent: best.1,
        physical_latent,
        physical_weights,
    })
}
