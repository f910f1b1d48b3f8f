//! The fit: from N MERL tables to latent points that maximise the GP log-likelihood, and the
//! model file (`docs/DESIGN.md`, "The mathematics" and "The model file").
//!
//! The stages, in data-flow order: [`gram`] streams the inputs once (μ, the valid mask, G),
//! [`likelihood`] evaluates L(X) and its gradient from G alone, [`optimize`] searches for X,
//! [`placement`] runs that search for one Gram pass, and [`fit_to_file`] hands the result to
//! [`crate::model_file`].

pub mod basis;
pub mod gram;
pub mod latent_search;
pub mod likelihood;
pub mod optimize;
pub mod options;
pub mod physical_refinement;
pub mod placement;
pub mod products;
pub mod warm_start;

pub use options::FitOptions;
pub use placement::{place, place_from, Placement};

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::Result;
use crate::fit::gram::{gram_pass, GramPass};
use crate::io::inputs::InputSet;
use crate::model_file::albedo::albedo_attachment;
use crate::model_file::{write_model, Attachment, ModelContents, RowSource};
use crate::progress::Progress;

/// What a whole fit did, for the command's report.
#[derive(Clone, Debug)]
pub struct FitSummary {
    /// The inputs.
    pub inputs: InputSet,
    /// Valid bins.
    pub valid_bins: usize,
    /// The placement.
    pub placement: Placement,
    /// Seconds reading: the Gram pass and the albedo.
    pub gram_seconds: f64,
    /// Seconds optimising.
    pub optimize_seconds: f64,
    /// Seconds writing the model.
    pub write_seconds: f64,
    /// Model file size.
    pub model_bytes: u64,
    /// With a warm start (`fit --init`): how far the model's materials moved.
    pub moved: Option<warm_start::Moved>,
}

/// Reads `inputs`, places the latent points and writes the model to `out`.
pub fn fit_to_file(
    inputs: &[PathBuf],
    out: &Path,
    opts: &FitOptions,
    progress: &Progress,
) -> Result<FitSummary> {
    fit_to_file_from(inputs, out, opts, None, progress)
}

/// As [`fit_to_file`], warm-started from the model `init` when given ([`warm_start`]).
pub fn fit_to_file_from(
    inputs: &[PathBuf],
    out: &Path,
    opts: &FitOptions,
    init: Option<&gp_core::Model<'_>>,
    progress: &Progress,
) -> Result<FitSummary> {
    opts.check()?;
    let set = InputSet::open(inputs)?;
    let t0 = Instant::now();
    let pass = gram_pass(&set, opts.placement, opts.space, !opts.low_memory, progress)?;
    // The albedo reads the inputs too, so it belongs with the reading, before anything is
    // written.
    let albedo = albedo_attachment(&set, &pass.valid, progress)?;
    let gram_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let start = match init {
        Some(model) => Some(warm_start::warm_start(&set, &pass, model, opts, progress)?),
        None => None,
    };
    let placement = place_from(&pass, opts, start.as_ref().map(|s| &s.start[..]), progress)?;
    let moved = start
        .as_ref()
        .map(|s| warm_start::moved(s, &placement.latent, &set.names, opts.dim));
    let optimize_seconds = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let model_bytes = write_fitted(out, &set, &pass, &placement, opts, &[albedo])?;
    Ok(FitSummary {
        valid_bins: pass.valid_bins,
        inputs: set,
        placement,
        gram_seconds,
        optimize_seconds,
        write_seconds: t2.elapsed().as_secs_f64(),
        model_bytes,
        moved,
    })
}

/// Writes the model of a finished placement to `out` with `attachments` (a fit's is its albedo,
/// [`crate::model_file::albedo`]): rows from memory when the Gram pass kept them, else read from
/// the inputs again. Returns the file's size.
pub fn write_fitted(
    out: &Path,
    set: &InputSet,
    pass: &GramPass,
    placement: &Placement,
    opts: &FitOptions,
    attachments: &[Attachment],
) -> Result<u64> {
    let mut contents = contents(set, pass, placement, attachments);
    let rows = rows(set, pass);
    let basis = match opts.basis {
        Some(k) => Some(basis::factor_basis(&contents, &rows, k, opts.precision)?),
        None => None,
    };
    if basis.is_some() {
        contents.basis = basis.as_ref();
        contents.keep_rows = opts.keep_rows;
    }
    write_model(out, &contents, &rows, opts.precision, opts.layout)
}

/// What the model of a finished placement holds besides its rows.
pub fn contents<'a>(
    set: &'a InputSet,
    pass: &'a GramPass,
    placement: &'a Placement,
    attachments: &'a [Attachment],
) -> ModelContents<'a> {
    ModelContents {
        names: &set.names,
        shape: pass.shape,
        latent_dim: placement.latent.len() / pass.n.max(1),
        latent: &placement.latent,
        factor: &placement.factor,
        nugget: placement.nugget,
        report: placement.report,
        valid: &pass.valid,
        mean: &pass.mean,
        deviation_norms: &pass.deviation_norms,
        deviation_max: &pass.deviation_max,
        value_max: &pass.value_max,
        space: pass.space,
        space_scales: &pass.space_scales,
        attachments,
        basis: None,
        keep_rows: true,
    }
}

/// Where its rows come from: memory when the Gram pass kept them, else the inputs again.
pub fn rows<'a>(set: &'a InputSet, pass: &'a GramPass) -> RowSource<'a> {
    match &pass.rows {
        Some(rows) => RowSource::Memory(rows),
        None => RowSource::Inputs(set),
    }
}
