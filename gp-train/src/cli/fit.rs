//! `gp-train fit`: fits a model and reports what it did.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::args::{LayoutArg, OptimizerArg, PlacementArg, PrecisionArg, SpaceArgs};
use crate::cli::output::report;
use crate::error::Result;
use crate::fit::{fit_to_file_from, FitOptions, FitSummary};
use crate::model_file::open::with_model;
use crate::progress::Progress;

/// `gp-train fit`.
#[derive(clap::Args)]
pub struct Args {
    /// MERL .binary files, or folders of them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Model file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Latent dimension (1..=16).
    #[arg(long, default_value_t = 2)]
    pub dim: usize,
    /// Nugget added to the kernel's diagonal.
    #[arg(long, default_value_t = 1e-4)]
    pub nugget: f64,
    /// Seed (0: no tie-breaking perturbation of the PCA start).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Optimiser.
    #[arg(long, value_enum, default_value = "lbfgs")]
    pub optimizer: OptimizerArg,
    /// Likelihood evaluation budget.
    #[arg(long, default_value_t = 20_000)]
    pub max_evals: usize,
    /// Data transform the latent points are optimised on (the model stays linear in the raw data).
    #[arg(long, value_enum, default_value = "cosine")]
    pub placement_weight: PlacementArg,
    /// Payload precision.
    #[arg(long, value_enum, default_value = "f32")]
    pub precision: PrecisionArg,
    /// Payload layout.
    #[arg(long, value_enum, default_value = "bin-major")]
    pub layout: LayoutArg,
    /// Stream the input files twice instead of holding the rows in memory.
    #[arg(long)]
    pub low_memory: bool,
    /// The data space.
    #[command(flatten)]
    pub space: SpaceArgs,
    /// Warm-start from this model: its materials (matched by name) start at their latent
    /// points, new ones at their projections.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Store a truncated basis of K vectors of the centred rows (1 to N; N − 1 is exact):
    /// lookups read K × 3 values a bin instead of N × 3, within the error bound each material
    /// reports. Without it the model holds its exact rows only.
    #[arg(long, value_name = "K")]
    pub basis: Option<usize>,
    /// With --basis, keep the exact rows in the model too (materials read them with
    /// `use_rows`; projections and leave-one-out need them).
    #[arg(long)]
    pub keep_rows: bool,
}

/// Runs `gp-train fit`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    let opts = FitOptions {
        dim: a.dim,
        nugget: a.nugget,
        seed: a.seed,
        optimizer: a.optimizer.into(),
        max_evals: a.max_evals,
        placement: a.placement_weight.into(),
        precision: a.precision.into(),
        layout: a.layout.into(),
        low_memory: a.low_memory,
        space: a.space.space(),
        basis: a.basis,
        keep_rows: a.keep_rows,
    };
    match &a.init {
        Some(init) => with_model(init, true, |model| {
            fit_from(&a.inputs, &a.out, &opts, Some(model), progress, out)
        }),
        None => fit(&a.inputs, &a.out, &opts, progress, out),
    }
    .map(drop)
}

/// Fits a model of `inputs` to the file `model` and reports what it did.
pub fn fit(
    inputs: &[PathBuf],
    model: &Path,
    opts: &FitOptions,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<FitSummary> {
    fit_from(inputs, model, opts, None, progress, out)
}

/// As [`fit`], warm-started from `init` when given, reporting how far its materials moved.
pub fn fit_from(
    inputs: &[PathBuf],
    model: &Path,
    opts: &FitOptions,
    init: Option<&gp_core::Model<'_>>,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<FitSummary> {
    let s = fit_to_file_from(inputs, model, opts, init, progress)?;
    if let Some(m) = &s.moved {
        report(
            out,
            format_args!(
                "warm start: {} materials at their old points, {} projected; the old points moved {:.3e} RMS, at most {:.3e} ({})\n",
                m.kept, m.projected, m.rms, m.max.0, m.max.1
            ),
        )?;
    }
    let r = &s.placement.report;
    let shape = s.inputs.shape;
    report(
        out,
        format_args!(
            "fit {} materials ({}x{}x{}, {} valid bins, D = {}), d = {}, {:?}, placement {:?}, space {:?}\n\
             log-likelihood: {} {:.9e} -> final {:.9e} ({} evaluations)\n\
             cond(K) = {:.3e}, jitter = {:e}\n\
             time: reading (Gram, albedo) {:.2} s, optimising {:.2} s, writing {:.2} s\n\
             wrote {} ({} bytes, {:?}, {:?})\n",
            s.inputs.len(),
            shape.theta_h,
            shape.theta_d,
            shape.phi_d,
            s.valid_bins,
            3 * s.valid_bins,
            opts.dim,
            r.optimizer,
            r.placement_weight,
            opts.space,
            if s.moved.is_some() {
                "warm start"
            } else {
                "PCA start"
            },
            r.initial_log_likelihood,
            r.log_likelihood,
            r.evaluations,
            r.cond_k,
            r.jitter,
            s.gram_seconds,
            s.optimize_seconds,
            s.write_seconds,
            model.display(),
            s.model_bytes,
            opts.precision,
            opts.layout
        ),
    )?;
    Ok(s)
}
