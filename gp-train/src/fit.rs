//! `gp-train fit`: from N MERL tables to latent points that maximise the GP log-likelihood, and
//! the model file (DESIGN.md §2, §4).

use std::path::{Path, PathBuf};
use std::time::Instant;

use gp_core::format::{FitReport, Layout, Optimizer, PlacementWeight, Precision};

use crate::error::{Error, Result};
use crate::gram::{gram_pass, GramPass};
use crate::inputs::InputSet;
use crate::likelihood::{condition_number, factor_with_ladder, Likelihood};
use crate::optimize::{hooke_jeeves, lbfgs, pca_init, OptimizeOptions};
use crate::progress::Progress;

/// Everything `fit` can be told.
#[derive(Clone, Copy, Debug)]
pub struct FitOptions {
    /// Latent dimension d (1..=16).
    pub dim: usize,
    /// Nugget δ (0 < δ ≤ 1).
    pub nugget: f64,
    /// Seed (0: no tie-breaking perturbation of the PCA start).
    pub seed: u64,
    /// Optimiser.
    pub optimizer: Optimizer,
    /// Likelihood evaluation budget.
    pub max_evals: usize,
    /// Data transform for placement.
    pub placement: PlacementWeight,
    /// Payload precision.
    pub precision: Precision,
    /// Payload layout.
    pub layout: Layout,
    /// Stream the files twice instead of holding the rows.
    pub low_memory: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            dim: 2,
            nugget: 1e-4,
            seed: 1,
            optimizer: Optimizer::Lbfgs,
            max_evals: 20_000,
            placement: PlacementWeight::None,
            precision: Precision::F32,
            // Measured: bin-major point queries are 1.3–3.5× faster at every capacity (README).
            layout: Layout::BinMajor,
            low_memory: false,
        }
    }
}

impl FitOptions {
    fn check(&self) -> Result<()> {
        if !(1..=gp_core::format::MAX_LATENT_DIM as usize).contains(&self.dim) {
            return Err(Error::InvalidArgument(format!(
                "--dim {} is not in 1..=16",
                self.dim
            )));
        }
        if !(self.nugget.is_finite() && self.nugget > 0.0 && self.nugget <= 1.0) {
            return Err(Error::InvalidArgument(format!(
                "--nugget {} is not in (0, 1]",
                self.nugget
            )));
        }
        if self.max_evals == 0 {
            return Err(Error::InvalidArgument(
                "--max-evals must be at least 1".into(),
            ));
        }
        Ok(())
    }
}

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

/// Places the latent points for a finished Gram pass.
pub fn place(pass: &GramPass, opts: &FitOptions, progress: &Progress) -> Result<Placement> {
    opts.check()?;
    let (n, dim) = (pass.n, opts.dim);
    if pass.valid_bins == 0 {
        return Err(Error::InvalidArgument(
            "no bin is measured in every input".into(),
        ));
    }
    let raw = Likelihood::new(&pass.gram, n, pass.d(), dim, opts.nugget);
    let placement = Likelihood::new(pass.placement(), n, pass.d(), dim, opts.nugget);
    let x0 = pca_init(pass.placement(), n, dim, opts.seed);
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
        Optimizer::None => crate::optimize::Optimum {
            value: placement.evaluate(&x0, false)?.value,
            x: x0,
            evaluations: 1,
            max_jitter: 0.0,
        },
        Optimizer::HookeJeeves => hooke_jeeves::maximize(&placement, &x0, budget, &on_eval),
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

/// What a whole fit did, for the command's report.
#[derive(Clone, Debug)]
pub struct FitSummary {
    /// The inputs.
    pub inputs: InputSet,
    /// Valid bins.
    pub valid_bins: usize,
    /// The placement.
    pub placement: Placement,
    /// Seconds reading + Gram.
    pub gram_seconds: f64,
    /// Seconds optimising.
    pub optimize_seconds: f64,
    /// Seconds writing the model.
    pub write_seconds: f64,
    /// Model file size.
    pub model_bytes: u64,
}

/// Reads `inputs`, places the latent points and writes the model to `out`.
pub fn fit_to_file(
    inputs: &[PathBuf],
    out: &Path,
    opts: &FitOptions,
    progress: &Progress,
) -> Result<FitSummary> {
    opts.check()?;
    let set = InputSet::open(inputs)?;
    let t0 = Instant::now();
    let pass = gram_pass(&set, opts.placement, !opts.low_memory, progress)?;
    let gram_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let placement = place(&pass, opts, progress)?;
    let optimize_seconds = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let model_bytes = crate::model_writer::write_model(
        out,
        &set,
        &pass,
        &placement,
        opts.precision,
        opts.layout,
    )?;
    Ok(FitSummary {
        valid_bins: pass.valid_bins,
        inputs: set,
        placement,
        gram_seconds,
        optimize_seconds,
        write_seconds: t2.elapsed().as_secs_f64(),
        model_bytes,
    })
}
