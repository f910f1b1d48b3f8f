//! Can a classifier tell manifold materials from measured ones? L2-regularised logistic
//! regression on standardized features, fitted by Newton's method, under stratified k-fold
//! cross-validation with a seeded shuffle. An accuracy of 0.5 means indistinguishable.
//!
//! Logistic regression because it is the simplest classifier with a convex fit (Newton's
//! method reaches the one optimum, so the figure depends on the data and the seed alone), it
//! has no tuning beyond λ, and with a few hundred samples and a handful of features a richer
//! classifier would mostly fit noise. A linear boundary in log features already separates
//! materials that differ in brightness, lobe width, Fresnel rise or colour.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::random::SplitMix64;

/// The L2 penalty on the standardized features' weights (not on the intercept).
pub const LAMBDA: f64 = 1.0;

/// Folds of the cross-validation (fewer where a class has fewer samples).
pub const FOLDS: usize = 10;

/// Newton iterations at most.
const MAX_ITERATIONS: usize = 100;

/// What the cross-validation found.
#[derive(Clone, Debug, Serialize)]
pub struct CrossValidation {
    /// Share of held-out samples classified correctly.
    pub accuracy: f64,
    /// Binomial standard error of the accuracy, `sqrt(a (1 − a) / n)`.
    pub standard_error: f64,
    /// Held-out samples classified correctly.
    pub correct: usize,
    /// Samples (every one is held out once).
    pub total: usize,
    /// Samples of class 0 and of class 1.
    pub counts: [usize; 2],
    /// The accuracy of always answering the larger class, `max(counts) / total`: 0.5 for
    /// classes of equal size, the level "indistinguishable" means.
    pub chance: f64,
    /// Folds used.
    pub folds: usize,
    /// The L2 penalty.
    pub lambda: f64,
}

fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// A fitted logistic regression: `P(class 1 | x) = σ(w·x + b)`.
#[derive(Clone, Debug)]
pub struct Logistic {
    /// Weights, one per feature.
    pub weights: Vec<f64>,
    /// Intercept.
    pub intercept: f64,
}

impl Logistic {
    /// Fits `samples` (rows of equal length) to `labels` (true: class 1), minimising the
    /// negative log-likelihood plus `lambda/2 ‖w‖²`, by Newton's method.
    pub fn fit(samples: &[Vec<f64>], labels: &[bool], lambda: f64) -> Result<Logistic> {
        let p = samples.first().map_or(0, Vec::len);
        let x = DMatrix::from_fn(samples.len(), p + 1, |i, j| {
            if j < p {
                samples[i][j]
            } else {
                1.0
            }
        });
        let y = DVector::from_iterator(labels.len(), labels.iter().map(|&l| f64::from(l)));
        let mut w = DVector::zeros(p + 1);
        let mut converged = false;
        for _ in 0..MAX_ITERATIONS {
            let prob = (&x * &w).map(sigmoid);
            let mut gradient = x.transpose() * (&prob - &y);
            let s = prob.map(|q| q * (1.0 - q));
            // Xᵀ diag(s) X, with the rows of X scaled rather than an n × n diagonal built.
            let mut scaled = x.clone();
            for (mut row, si) in scaled.row_iter_mut().zip(s.iter()) {
                row *= *si;
            }
            let mut hessian = x.transpose() * scaled;
            for j in 0..p {
                gradient[j] += lambda * w[j];
                hessian[(j, j)] += lambda;
            }
            // The intercept is not penalised; a whisker keeps the system definite when a
            // perfectly separated class drives every probability to 0 or 1.
            hessian[(p, p)] += 1e-9;
            let step = hessian
                .cholesky()
                .map(|c| c.solve(&gradient))
                .ok_or_else(|| {
                    Error::Numerical(
                        "logistic regression: the Hessian is not positive definite".into(),
                    )
                })?;
            w -= &step;
            if step.amax() < 1e-10 {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(Error::Numerical(format!(
                "logistic regression: Newton's method did not converge in {MAX_ITERATIONS} steps"
            )));
        }
        Ok(Logistic {
            weights: w.iter().take(p).copied().collect(),
            intercept: w[p],
        })
    }

    /// Whether `x` is predicted to be of class 1.
    pub fn predicts(&self, x: &[f64]) -> bool {
        let z: f64 = self.weights.iter().zip(x).map(|(w, v)| w * v).sum::<f64>() + self.intercept;
        z >= 0.0
    }
}

/// Column means and standard deviations (1 where a column is constant) of `rows`.
fn standardizer(rows: &[&Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let p = rows.first().map_or(0, |r| r.len());
    let n = rows.len().max(1) as f64;
    let mean: Vec<f64> = (0..p)
        .map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / n)
        .collect();
    let sd = (0..p)
        .map(|j| {
            let v = rows.iter().map(|r| (r[j] - mean[j]).powi(2)).sum::<f64>() / n;
            if v > 0.0 {
                v.sqrt()
            } else {
                1.0
            }
        })
        .collect();
    (mean, sd)
}

/// Stratified `folds`-fold cross-validation of [`Logistic`] on `samples` and `labels`: each
/// class's samples are shuffled with `seed` and dealt round-robin into the folds; each fold is
/// predicted by a fit on the others, its features standardized with the others' means and
/// deviations. Folds are capped by the smaller class's count, and need at least 2.
pub fn cross_validate(
    samples: &[Vec<f64>],
    labels: &[bool],
    folds: usize,
    seed: u64,
    lambda: f64,
) -> Result<CrossValidation> {
    if samples.len() != labels.len() {
        return Err(Error::InvalidArgument(format!(
            "{} samples but {} labels",
            samples.len(),
            labels.len()
        )));
    }
    let p = samples.first().map_or(0, Vec::len);
    if samples
        .iter()
        .any(|s| s.len() != p || s.iter().any(|v| !v.is_finite()))
    {
        return Err(Error::InvalidArgument(
            "every sample needs the same number of finite features".into(),
        ));
    }
    let counts = [
        labels.iter().filter(|&&l| !l).count(),
        labels.iter().filter(|&&l| l).count(),
    ];
    let folds = folds.min(counts[0]).min(counts[1]);
    if folds < 2 {
        return Err(Error::InvalidArgument(format!(
            "cross-validation needs at least 2 samples of each class; there are {} and {}",
            counts[0], counts[1]
        )));
    }
    let mut fold_of = vec![0usize; samples.len()];
    let mut r = SplitMix64::new(seed, 0xC1A5);
    for class in [false, true] {
        let mut members: Vec<usize> = (0..samples.len()).filter(|&i| labels[i] == class).collect();
        r.shuffle(&mut members);
        for (k, i) in members.into_iter().enumerate() {
            fold_of[i] = k % folds;
        }
    }
    let mut correct = 0;
    for f in 0..folds {
        let train: Vec<usize> = (0..samples.len()).filter(|&i| fold_of[i] != f).collect();
        let rows: Vec<&Vec<f64>> = train.iter().map(|&i| &samples[i]).collect();
        let (mean, sd) = standardizer(&rows);
        let scale = |s: &[f64]| -> Vec<f64> {
            s.iter()
                .zip(mean.iter().zip(&sd))
                .map(|(v, (m, d))| (v - m) / d)
                .collect()
        };
        let x: Vec<Vec<f64>> = train.iter().map(|&i| scale(&samples[i])).collect();
        let y: Vec<bool> = train.iter().map(|&i| labels[i]).collect();
        let model = Logistic::fit(&x, &y, lambda)?;
        correct += (0..samples.len())
            .filter(|&i| fold_of[i] == f && model.predicts(&scale(&samples[i])) == labels[i])
            .count();
    }
    let total = samples.len();
    let accuracy = correct as f64 / total as f64;
    Ok(CrossValidation {
        accuracy,
        standard_error: (accuracy * (1.0 - accuracy) / total as f64).sqrt(),
        correct,
        total,
        counts,
        chance: counts[0].max(counts[1]) as f64 / total as f64,
        folds,
        lambda,
    })
}
