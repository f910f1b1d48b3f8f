//! Placing the latent points for one Gram pass: PCA start, the chosen optimiser on the
//! placement Gram matrix, then the Cholesky factor (with the jitter ladder) and the fit report
//! on the raw data.

use gp_core::host::format::{FitReport, Optimizer};

use crate::error::{Error, Result};
use crate::fit::gram::GramPass;
use crate::fit::likelihood::{condition_number, factor_with_ladder, Likelihood};
use crate::fit::optimize::{hooke_jeeves, lbfgs, pca_init, OptimizeOptions};
use crate::fit::options::FitOptions;
use crate::progress::Progress;

/// Placed latent points and what it took.
#[derive(Clone, Debug)]
pub struct Placement {
    /// Latent points, N × d row-major.
    pub latent: Vec<f64>,
    /// Lower Cholesky factor of K + (δ + jitter) I, N × N row-major.
    pub factor: Vec<f64>,
    /// The nugget δ.
    pub nugget: f64,
    /// The fit report stored in the model.
    pub report: FitReport,
}

/// Places the latent points for a finished Gram pass, from the PCA start.
pub fn place(pass: &GramPass, opts: &FitOptions, progress: &Progress) -> Result<Placement> {
    place_from(pass, opts, None, progress)
}

/// As [`place`], from `start` (N × d) when given: a warm start (`fit --init`) that the
/// optimiser refines from that one point (L-BFGS without its rescaled restarts), or, with
/// `Optimizer::None`, keeps as it is.
pub fn place_from(
    pass: &GramPass,
    opts: &FitOptions,
    start: Option<&[f64]>,
    progress: &Progress,
) -> Result<Placement> {
    opts.check()?;
    let (n, dim) = (pass.n, opts.dim);
    if pass.valid_bins == 0 {
        return Err(Error::Inputs("no bin is measured in every input".into()));
    }
    let raw = Likelihood::new(&pass.gram, n, pass.d(), dim, opts.nugget);
    let placement = Likelihood::new(pass.placement(), n, pass.d(), dim, opts.nugget);
    let x0 = match start {
        Some(x) if x.len() != n * dim => {
            return Err(Error::InvalidArgument(format!(
                "a start needs {n} × {dim} coordinates, got {}",
                x.len()
            )))
        }
        Some(x) => match x.iter().position(|v| !v.is_finite()) {
            Some(k) => {
                return Err(Error::InvalidArgument(format!(
                    "a start needs finite coordinates, and coordinate {k} is {}",
                    x[k]
                )))
            }
            None => x.to_vec(),
        },
        None => pca_init(pass.placement(), n, dim, opts.seed),
    };
    let initial = raw.evaluate(&x0, false)?.value;
    let bar = progress.bar(opts.max_evals as u64, "optimising");
    let on_eval = |evals: usize, best: f64| {
        bar.set_position(evals as u64);
        if evals % 50 == 1 {
            bar.set_message(format!("L = {best:.6e}"));
        }
    };
    let budget = OptimizeOptions {
        max_evals: opts.max_evals,
    };
    let optimum = match opts.optimizer {
        Optimizer::None => crate::fit::optimize::Optimum {
            value: placement.evaluate(&x0, false)?.value,
            x: x0,
            evaluations: 1,
            max_jitter: 0.0,
        },
        Optimizer::HookeJeeves => hooke_jeeves::maximize(&placement, &x0, budget, &on_eval),
        Optimizer::Lbfgs if start.is_some() => lbfgs::maximize(&placement, &x0, budget, &on_eval),
        Optimizer::Lbfgs => lbfgs::maximize_from_starts(&placement, &x0, budget, &on_eval),
    };
    bar.finish_and_clear();
    let x = optimum.x;
    let (chol, jitter) = factor_with_ladder(&x, dim, opts.nugget)?;
    let l = chol.l();
    let factor = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| l[(i, j)])
        .collect();
    let final_raw = raw.evaluate(&x, false)?;
    Ok(Placement {
        report: FitReport {
            log_likelihood: final_raw.value,
            initial_log_likelihood: initial,
            placement_log_likelihood: optimum.value,
            optimizer: opts.optimizer,
            placement_weight: opts.placement,
            evaluations: optimum.evaluations as u32,
            cond_k: condition_number(&x, dim, opts.nugget + jitter),
            jitter,
            seed: opts.seed,
        },
        latent: x,
        factor,
        nugget: opts.nugget,
    })
}
