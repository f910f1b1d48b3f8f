//! A fit warm-started from an existing model (`fit --init`): inputs the model already has (by
//! name) start at their latent points; new ones start at their projections into the GP of those
//! points, placed as `gp-train project` places a file: the Gram search
//! ([`crate::fit::latent_search`], on the fit's own placement Gram matrix), then the refinement
//! on the physical error ([`crate::fit::physical_refinement`]) wherever the placement norm is
//! not that error: everywhere but the linear space with cosine-weighted placement (raw
//! placement is not cosine-weighted, so even in the linear space its optimum is not the
//! physical one). The optimiser then refines from that one start. Everything is deterministic,
//! so the same inputs, model and seed give the same file.

use gp_core::host::format::PlacementWeight;
use gp_core::{DataSpace, Model};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::fit::gram::GramPass;
use crate::fit::latent_search::{Projector, Target, EVALS};
use crate::fit::options::FitOptions;
use crate::fit::physical_refinement::{refine, InputsSample};
use crate::io::inputs::InputSet;
use crate::progress::Progress;

/// The start, and which inputs the model had.
#[derive(Clone, Debug, PartialEq)]
pub struct WarmStart {
    /// Latent points, N × d, in input order.
    pub start: Vec<f64>,
    /// Per input: its index in the model, or None for a new material (projected).
    pub in_model: Vec<Option<usize>>,
}

/// How far the refit moved the materials the model already had.
#[derive(Clone, Debug, PartialEq)]
pub struct Moved {
    /// Materials that started at their old points.
    pub kept: usize,
    /// Materials that started at their projections.
    pub projected: usize,
    /// RMS over the kept ones of |x_new − x_old|.
    pub rms: f64,
    /// The largest |x_new − x_old| and whose it is.
    pub max: (f64, String),
}

/// The start of a fit of `inputs` (their Gram pass `pass`) from `model`.
pub fn warm_start(
    inputs: &InputSet,
    pass: &GramPass,
    model: &Model<'_>,
    opts: &FitOptions,
    progress: &Progress,
) -> Result<WarmStart> {
    let names = &inputs.names;
    let dim = opts.dim;
    if model.latent_dim() != dim {
        return Err(Error::InvalidArgument(format!(
            "--init: the model's latent dimension is {} but --dim is {dim}",
            model.latent_dim()
        )));
    }
    if model.table_shape() != pass.shape {
        return Err(Error::InvalidArgument(
            "--init: the model's table shape is not the inputs'".into(),
        ));
    }
    // Matching is by name, so names must say which material is which.
    let mut in_model: Vec<Option<usize>> = Vec::with_capacity(names.len());
    for (j, name) in names.iter().enumerate() {
        if names[..j].contains(name) {
            return Err(Error::InvalidArgument(format!(
                "--init matches materials by name, and two inputs are called {name:?}"
            )));
        }
        let mut matches =
            (0..model.material_count()).filter(|&i| model.material_name(i) == Some(name));
        let first = matches.next();
        let count = first.map_or(0, |_| 1 + matches.count());
        if count > 1 {
            return Err(Error::InvalidArgument(format!(
                "--init matches materials by name, and the model has {count} called {name:?}"
            )));
        }
        in_model.push(first);
    }
    let members: Vec<usize> = (0..names.len())
        .filter(|&j| in_model[j].is_some())
        .collect();
    if members.is_empty() {
        return Err(Error::InvalidArgument(
            "--init: no input is a material of the model (materials are matched by name)".into(),
        ));
    }
    let old = |i: usize| (0..dim).map(move |k| model.latent(i, k));
    // The members' old points, in input order (the order of `members`).
    let points: Vec<f64> = in_model.iter().flatten().flat_map(|&i| old(i)).collect();
    // A refit of the same materials needs no sample, nor a placement norm that is already the
    // physical error.
    let physical_norm = opts.space == DataSpace::Linear
        && matches!(
            opts.placement,
            PlacementWeight::Cosine | PlacementWeight::CosineLinear
        );
    let sample = if members.len() < names.len() && !physical_norm {
        Some(InputsSample::new(inputs, pass, &members, progress)?)
    } else {
        None
    };
    // Each new material's start, in parallel: the search, then the refinement.
    let placed: Vec<Vec<f64>> = (0..names.len())
        .into_par_iter()
        .map(|j| -> Result<Vec<f64>> {
            if let Some(i) = in_model[j] {
                return Ok(old(i).collect());
            }
            let target = Target::from_gram(pass.placement(), pass.n, &members, j);
            let projector = Projector::new(target, &points, dim, opts.nugget)?;
            let found = projector.project(EVALS);
            let Some(sample) = &sample else {
                return Ok(found.latent);
            };
            let physical = sample.target(j, &members);
            let weights = |q: &[f64]| sample.spread(&members, &projector.weights(q));
            Ok(refine(&physical, &weights, &found.ends, EVALS).0)
        })
        .collect::<Result<_>>()?;
    let start = placed.concat();
    Ok(WarmStart { start, in_model })
}

/// How far `latent` (the refit's points, N × d in input order) moved the kept materials.
pub fn moved(ws: &WarmStart, latent: &[f64], names: &[String], dim: usize) -> Moved {
    let mut sum = 0.0;
    let mut max = (0.0, String::new());
    let mut kept = 0;
    for (j, m) in ws.in_model.iter().enumerate() {
        if m.is_none() {
            continue;
        }
        kept += 1;
        let d2: f64 = (0..dim)
            .map(|k| (latent[j * dim + k] - ws.start[j * dim + k]).powi(2))
            .sum();
        sum += d2;
        if d2.sqrt() > max.0 || max.1.is_empty() {
            max = (d2.sqrt(), names[j].clone());
        }
    }
    Moved {
        kept,
        projected: ws.in_model.len() - kept,
        rms: (sum / kept.max(1) as f64).sqrt(),
        max,
    }
}
