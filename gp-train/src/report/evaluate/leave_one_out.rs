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
    /// The fit without j: the other materials' latent points, in order (N − 1 × d); what the
    /// tests check the refinement and the projection against.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(super) others: Vec<f64>,
}

/// The fit without j: the other materials' full-fit points (in order, N − 1 × d), refined on
/// their own likelihood with `loo_evals` L-BFGS evaluations. The leave-one-out fit optimises
/// the same data the full fit did.
fn fit_without(
    pass: &crate::fit::gram::GramPass,
    fit: &crate::fit::Placement,
    dim: usize,
    j: usize,
    options: &EvaluateOptions,
) -> Vec<f64> {
    let n = pass.n;
    let x: Vec<f64> = (0..n)
        .filter(|&i| i != j)
        .flat_map(|i| fit.latent[i * dim..(i + 1) * dim].iter().copied())
        .collect();
    if options.loo_evals == 0 {
        return x;
    }
    let (b_raw, _, _) = leave_out(pass.placement(), n, j);
    let lik = Likelihood::new(&b_raw, n - 1, pass.d(), dim, options.nugget);
    let budget = OptimizeOptions {
        max_evals: options.loo_evals,
    };
    lbfgs::maximize(&lik, &x, budget, &|_, _| {}).x
}

/// The squared error of held-out material j's reconstruction from the N − 1 fit `others`, in
/// the norm of the Gram matrix it was made from: what the projection minimises.
struct HeldOutError<'x> {
    b: DMatrix<f64>,
    by: DVector<f64>,
    yy: f64,
    others: &'x [f64],
    dim: usize,
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    diagonal: f64,
}

impl<'x> HeldOutError<'x> {
    fn new(
        g: &[f64],
        n: usize,
        j: usize,
        others: &'x [f64],
        dim: usize,
        nugget: f64,
    ) -> Result<Self> {
        let (b, by, yy) = leave_out(g, n, j);
        let (chol, jitter) = factor_with_ladder(others, dim, nugget)?;
        Ok(HeldOutError {
            b: DMatrix::from_row_slice(n - 1, n - 1, &b),
            by: DVector::from_vec(by),
            yy,
            others,
            dim,
            chol,
            diagonal: nugget + jitter,
        })
    }

    /// The kriging weights over the other materials at latent q.
    fn weights(&self, q: &[f64]) -> DVector<f64> {
        crate::fit::likelihood::weights_with(&self.chol, self.others, self.dim, self.diagonal, q)
    }

    /// The squared residual at latent q.
    fn at(&self, q: &[f64]) -> f64 {
        residual(&self.b, &self.by, self.yy, &self.weights(q))
    }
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
    let x = fit_without(pass, fit, dim, j, options);
    let error = HeldOutError::new(gw, n, j, &x, dim, options.nugget)?;
    let pca = pca_residual(&error.b, &error.by, error.yy, dim);
    // Starts: j's own full-fit point, and the three training points that reproduce j best.
    let mut starts: Vec<(f64, Vec<f64>)> = (0..n - 1)
        .map(|i| {
            let p = x[i * dim..(i + 1) * dim].to_vec();
            (error.at(&p), p)
        })
        .collect();
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    starts.truncate(3);
    let own = fit.latent[j * dim..(j + 1) * dim].to_vec();
    starts.push((error.at(&own), own));
    let budget = OptimizeOptions {
        max_evals: options.projection_evals.max(1),
    };
    let mut ends: Vec<(f64, Vec<f64>)> = starts
        .iter()
        .map(|(_, s)| {
            let (q, v, _) = hooke_jeeves::maximize_fn(&mut |q| -error.at(q), s, 0.25, budget);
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
            &error.chol,
            error.diagonal,
            dim,
            &ends.iter().map(|e| e.1.clone()).collect::<Vec<_>>(),
            options.projection_evals,
        ),
        None => (
            best.1.clone(),
            error.weights(&best.1).iter().copied().collect(),
        ),
    };
    drop(error); // it borrows x, which HeldOut takes
    Ok(HeldOut {
        residual: best.0,
        pca,
        latent: best.1,
        physical_latent,
        physical_weights,
        others: x,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::gram::gram_pass;
    use crate::fit::{place, FitOptions};
    use crate::io::inputs::InputSet;
    use crate::progress::Progress;
    use gp_core::format::PlacementWeight;
    use gp_core::DataSpace;

    /// On a small synthetic database in the paper's space: the N − 1 refinement never lowers
    /// the N − 1 likelihood below that of its start (the full fit's points), and the projection
    /// is a local minimum of j's error: no step of ±h along any axis or diagonal lowers it by
    /// more than a part in 10⁶.
    #[test]
    fn refinement_raises_the_likelihood_and_projections_are_local_minima() {
        let dir = std::env::temp_dir().join(format!("gpbrdf-loo-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let shape = crate::brdf::tabulate::parse_resolution("8x8x16").unwrap();
        crate::synth::write_database(&dir, 8, 5, shape, &Progress::hidden()).unwrap();
        let inputs = InputSet::open(std::slice::from_ref(&dir)).unwrap();
        let pass = gram_pass(
            &inputs,
            PlacementWeight::None,
            DataSpace::Linear,
            false,
            &Progress::hidden(),
        )
        .unwrap();
        let dim = 2;
        let fit_options = FitOptions {
            dim,
            max_evals: 300,
            ..FitOptions::paper()
        };
        let fit = place(&pass, &fit_options, &Progress::hidden()).unwrap();
        let options = EvaluateOptions {
            loo_evals: 200,
            projection_evals: 400,
            ..EvaluateOptions::paper()
        };
        let n = pass.n;
        let unrefined = EvaluateOptions {
            loo_evals: 0,
            ..options.clone()
        };
        for j in 0..n {
            let held = leave_one_out(&pass, &pass.gram, &fit, dim, j, &options, None).unwrap();
            let (b_raw, _, _) = leave_out(pass.placement(), n, j);
            let lik = Likelihood::new(&b_raw, n - 1, pass.d(), dim, options.nugget);
            let start = fit_without(&pass, &fit, dim, j, &unrefined);
            let before = lik.evaluate(&start, false).unwrap().value;
            let after = lik.evaluate(&held.others, false).unwrap().value;
            assert!(
                after >= before,
                "j {j}: refinement lowered L from {before} to {after}"
            );

            let error =
                HeldOutError::new(&pass.gram, n, j, &held.others, dim, options.nugget).unwrap();
            let at = error.at(&held.latent);
            assert!(
                (at - held.residual).abs() <= 1e-9 * at.max(1e-300),
                "j {j}: residual"
            );
            for h in [1e-2, 1e-3] {
                let r = std::f64::consts::FRAC_1_SQRT_2;
                for direction in [[1.0, 0.0], [0.0, 1.0], [r, r], [r, -r]] {
                    for sign in [1.0, -1.0] {
                        let q: Vec<f64> = held
                            .latent
                            .iter()
                            .zip(direction)
                            .map(|(x, d)| x + sign * h * d)
                            .collect();
                        let e = error.at(&q);
                        assert!(
                            e >= at * (1.0 - 1e-6),
                            "j {j}: a step of {h} along {direction:?}·{sign} lowers the error from {at:e} to {e:e}"
                        );
                    }
                }
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
