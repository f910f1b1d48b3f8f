//! Leave-one-out from Gram quantities alone: the N − 1 materials' Gram matrix and products
//! with the held-out one, the GP fit without it (warm-started and refined), its projection, and
//! PCA with as many components as the comparison.

use crate::error::Result;
use crate::fit::latent_search::{Projector, Target};
use crate::fit::likelihood::Likelihood;
use crate::fit::optimize::{lbfgs, OptimizeOptions};
use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::options::EvaluateOptions;
use crate::fit::physical_refinement::{refine, InputsSample};

/// The Gram matrix of the N − 1 materials other than j, centred on their own mean (row-major).
fn others_gram(g: &[f64], n: usize, j: usize) -> Vec<f64> {
    let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
    // Symmetric, so its column-major storage is its row-major one.
    Target::from_gram(g, n, &others, j)
        .members_gram()
        .as_slice()
        .to_vec()
}

/// The likelihood of the N − 1 materials other than j on the placement data.
fn others_likelihood(
    pass: &crate::fit::gram::GramPass,
    j: usize,
    dim: usize,
    nugget: f64,
) -> Likelihood {
    let n = pass.n;
    Likelihood::new(
        &others_gram(pass.placement(), n, j),
        n - 1,
        pass.d(),
        dim,
        nugget,
    )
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
    let lik = others_likelihood(pass, j, dim, options.nugget);
    let budget = OptimizeOptions {
        max_evals: options.loo_evals,
    };
    lbfgs::maximize(&lik, &x, budget, &|_, _| {}).x
}

/// Leave-one-out of material j: the N − 1 fit, j's projection on Gram quantities, and with a
/// bin sample its refinement on the physical error ([`crate::fit::physical_refinement`]).
pub(super) fn leave_one_out(
    pass: &crate::fit::gram::GramPass,
    gw: &[f64],
    fit: &crate::fit::Placement,
    dim: usize,
    j: usize,
    options: &EvaluateOptions,
    sample: Option<&InputsSample>,
) -> Result<HeldOut> {
    let n = pass.n;
    let x = fit_without(pass, fit, dim, j, options);
    let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
    let error = Projector::new(
        Target::from_gram(gw, n, &others, j),
        &x,
        dim,
        options.nugget,
    )?;
    let target = error.target();
    let pca = pca_residual(
        target.members_gram(),
        target.products(),
        target.target_norm2(),
        dim,
    );
    let best = error.project(options.projection_evals);
    let (physical_latent, physical_weights) = match sample {
        Some(sample) => {
            let target = sample.target(j, &others);
            let weights = |q: &[f64]| sample.spread(&others, &error.weights(q));
            let (q, _) = refine(&target, &weights, &best.ends, options.projection_evals);
            let w = error.weights(&q).iter().copied().collect();
            (q, w)
        }
        None => (
            best.latent.clone(),
            error.weights(&best.latent).iter().copied().collect(),
        ),
    };
    drop(error); // it borrows x, which HeldOut takes
    Ok(HeldOut {
        residual: best.residual,
        pca,
        latent: best.latent,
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
    use gp_core::host::format::PlacementWeight;
    use gp_core::host::DataSpaceExt;
    use gp_core::DataSpace;

    /// `count` synthetic materials of `seed` at 8x8x16 in a fresh folder named after `tag`.
    fn synthetic(tag: &str, count: usize, seed: u64) -> (std::path::PathBuf, InputSet) {
        let dir = std::env::temp_dir().join(format!("{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let shape = crate::brdf::tabulate::parse_resolution("8x8x16").unwrap();
        crate::synth::write_database(&dir, count, seed, shape, &Progress::hidden()).unwrap();
        let inputs = InputSet::open(std::slice::from_ref(&dir)).unwrap();
        (dir, inputs)
    }

    /// On a small synthetic database in the paper's space: the N − 1 refinement never lowers
    /// the N − 1 likelihood below that of its start (the full fit's points), and the projection
    /// is a local minimum of j's error: no step of ±h along any axis or diagonal lowers it by
    /// more than a part in 10⁶.
    #[test]
    fn refinement_raises_the_likelihood_and_projections_are_local_minima() {
        let (dir, inputs) = synthetic("gpbrdf-loo", 8, 5);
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
            let lik = others_likelihood(&pass, j, dim, options.nugget);
            let start = fit_without(&pass, &fit, dim, j, &unrefined);
            let before = lik.evaluate(&start, false).unwrap().value;
            let after = lik.evaluate(&held.others, false).unwrap().value;
            assert!(
                after >= before,
                "j {j}: refinement lowered L from {before} to {after}"
            );

            let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
            let target = Target::from_gram(&pass.gram, n, &others, j);
            let error = Projector::new(target, &held.others, dim, options.nugget).unwrap();
            let at = error.residual(&held.latent);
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
                        let e = error.residual(&q);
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

    /// Leave-one-out through `gp-train project`: a model file of the N − 1 fit (the points the
    /// leave-one-out refined, the other materials' files) and material j's own file projected
    /// into it give leave-one-out's error as `data_space_error`, to the f32 rounding, in the
    /// linear and a power space. The norm ‖Zⱼ‖_W is recomputed from the file. (Spaces whose
    /// scales come from the data, softplus and log, are defined by all N materials in
    /// `evaluate` and by the N − 1 in the refit, so there the two differ by that.)
    #[test]
    fn leave_one_out_through_project_gives_the_same_error() {
        let (dir, inputs) = synthetic("gpbrdf-loo-project", 10, 3);
        let shape = inputs.shape;
        for space in [DataSpace::Linear, DataSpace::Power { exponent: 0.5 }] {
            let pass = gram_pass(
                &inputs,
                PlacementWeight::Cosine,
                space,
                false,
                &Progress::hidden(),
            )
            .unwrap();
            let gw = pass.placement_gram.clone().unwrap();
            let dim = 2;
            let fit_options = FitOptions {
                dim,
                max_evals: 300,
                space,
                ..FitOptions::paper()
            };
            let fit = place(&pass, &fit_options, &Progress::hidden()).unwrap();
            let options = EvaluateOptions {
                loo_evals: 100,
                ..EvaluateOptions::paper()
            };
            let n = pass.n;
            for j in [0, 4, 9] {
                let held = leave_one_out(&pass, &gw, &fit, dim, j, &options, None).unwrap();
                let others: Vec<std::path::PathBuf> = (0..n)
                    .filter(|&i| i != j)
                    .map(|i| inputs.paths[i].clone())
                    .collect();
                let set = InputSet::open(&others).unwrap();
                let without = gram_pass(
                    &set,
                    PlacementWeight::None,
                    space,
                    true,
                    &Progress::hidden(),
                )
                .unwrap();
                let keep = FitOptions {
                    optimizer: gp_core::host::format::Optimizer::None,
                    nugget: options.nugget,
                    ..fit_options
                };
                let placement = crate::fit::place_from(
                    &without,
                    &keep,
                    Some(&held.others),
                    &Progress::hidden(),
                )
                .unwrap();
                let path = dir.join(format!("without-{j}.gpb"));
                crate::fit::write_fitted(&path, &set, &without, &placement, &keep, &[]).unwrap();
                let bytes = std::fs::read(&path).unwrap();
                let model = gp_core::Model::from_bytes(&bytes).unwrap();
                let held_out = InputSet::open_at_least(&inputs.paths[j..=j], 1).unwrap();
                let projected = crate::project::project(
                    &model,
                    &held_out,
                    options.projection_evals,
                    &Progress::hidden(),
                )
                .unwrap();
                // ‖Zⱼ‖_W from the file, in the model's space.
                let z = held_out.read_chunk(0..shape.bins()).unwrap();
                let mut norm2 = 0.0;
                for b in (0..shape.bins()).filter(|&b| model.is_valid_bin(b)) {
                    for c in 0..3 {
                        let v = space
                            .from_physical(z[0][c * shape.bins() + b], model.space_scale(c, b));
                        norm2 += crate::fit::gram::cosine_weight(shape, b) * v * v;
                    }
                }
                let loo = (held.residual / norm2).sqrt();
                let got = projected[0].data_space_error;
                assert!(
                    (got - loo).abs() <= 1e-5 * loo,
                    "{space:?} j {j}: project {got} against leave-one-out {loo}"
                );
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
