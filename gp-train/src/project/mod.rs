//! Placing new measurements in a model's manifold: for each input table, the latent point whose
//! material best reproduces it, and how well it does, in sr⁻¹.
//!
//! Three steps, for each batch of [`INPUTS_AT_ONCE`] inputs (so that memory stays bounded
//! whatever the number of inputs):
//!
//! 1. **Gram search** (`gram`): one pass over the model's stored rows and the inputs
//!    accumulates their products in the model's data space, cosine-weighted over the model's
//!    valid bins, leaving out the bins an input did not measure; then
//!    [`crate::fit::latent_search`] finds the point that minimises that data-space error, as
//!    `evaluate`'s leave-one-out does. Its relative error is `data_space_error`.
//! 2. **Physical refinement** ([`crate::fit::physical_refinement`], the one `evaluate` and
//!    `fit --init` use): outside the linear space, each end of the search is refined on the
//!    physical error at a fixed sample of bins (the model's rows there are read once). In the
//!    linear space the data-space error is the physical one and nothing is refined.
//! 3. **Physical errors** (`physical`): a pass over every bin measures, against each file, the
//!    material gp-core makes at the Gram optimum and at the refined point (default options:
//!    kept rows, negatives clamped to 0) and every training material as it is. The better of
//!    the two points is reported, so the refinement never makes a projection worse; `error`
//!    and `nearest_error` are cosine-weighted relative RMSEs of the BRDF in sr⁻¹ over the bins
//!    both the model and the file measure.
//!
//! A training material's own file comes back at its latent point with its storage rounding as
//! the error (f32: ~1e-7; f16: ~3e-4).

mod gram;
mod physical;

use std::path::PathBuf;

use gp_core::host::ModelExt;
use gp_core::Model;
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::fit::latent_search::Projector;
use crate::fit::physical_refinement::{read_at, refine, PhysicalTarget};
use crate::io::inputs::InputSet;
use crate::progress::Progress;

pub use crate::fit::latent_search::EVALS;

/// Inputs projected together: each batch is one Gram pass, one sample read and one pass of
/// physical errors; the rows' own Gram matrix is computed once.
pub const INPUTS_AT_ONCE: usize = 32;

/// A training material near a projection, in latent space.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Neighbour {
    /// Its name in the model.
    pub name: String,
    /// Its index in the model's material order.
    pub index: usize,
    /// Euclidean distance from the projection.
    pub distance: f64,
}

/// One projected input.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProjectedInput {
    /// The input file.
    pub input: String,
    /// The latent point found.
    pub latent: Vec<f64>,
    /// The physical error there: the cosine-weighted relative RMSE of the material's BRDF
    /// (sr⁻¹) against the file's, over the bins both measure.
    pub error: f64,
    /// The Gram search's optimum, before the physical refinement.
    pub data_space_latent: Vec<f64>,
    /// The relative error there in the model's data space: what the Gram search minimised.
    pub data_space_error: f64,
    /// The training material whose own BRDF reproduces the input best, physically.
    pub nearest_material: String,
    /// Its physical error, as `error`.
    pub nearest_error: f64,
    /// The 3 training materials nearest to `latent`, nearest first.
    pub neighbours: Vec<Neighbour>,
    /// Share of the input's cosine-weighted energy (Σ W ρ², physical) in bins the model has
    /// no data for: what no point of the model can reproduce.
    pub outside_valid: f64,
    /// Share of the model's valid bins the input did not measure (left out of its error).
    pub unmeasured: f64,
}

/// Projects every input of `inputs` into `model` with `evals` Hooke–Jeeves evaluations per
/// start (in the search and in the refinement). The inputs must have the model's table shape.
pub fn project(
    model: &Model<'_>,
    inputs: &InputSet,
    evals: usize,
    progress: &Progress,
) -> Result<Vec<ProjectedInput>> {
    if !model.has_rows() {
        return Err(Error::InvalidArgument(
            "projection reads the model's exact rows, and this basis model was written without \
             them (fit or convert with --keep-rows)"
                .into(),
        ));
    }
    let shape = model.table_shape();
    if inputs.shape != shape {
        return Err(Error::format(
            &inputs.paths[0],
            0,
            format!(
                "table is {}x{}x{} but the model's is {}x{}x{}",
                inputs.shape.theta_h,
                inputs.shape.theta_d,
                inputs.shape.phi_d,
                shape.theta_h,
                shape.theta_d,
                shape.phi_d
            ),
        ));
    }
    let sample =
        (model.space() != gp_core::DataSpace::Linear).then(|| physical::model_sample(model));
    let mut rows_gram: Option<Vec<f64>> = None;
    let mut found = Vec::with_capacity(inputs.len());
    for start in (0..inputs.len()).step_by(INPUTS_AT_ONCE) {
        let end = (start + INPUTS_AT_ONCE).min(inputs.len());
        let batch = InputSet {
            names: inputs.names[start..end].to_vec(),
            paths: inputs.paths[start..end].to_vec(),
            shape,
        };
        found.extend(project_batch(
            model,
            &batch,
            sample.as_ref(),
            &mut rows_gram,
            evals,
            progress,
        )?);
    }
    Ok(found)
}

/// [`project`] of one batch; `rows_gram` is the rows' Gram matrix once a batch has computed it.
fn project_batch(
    model: &Model<'_>,
    inputs: &InputSet,
    sample: Option<&physical::ModelSample>,
    rows_gram: &mut Option<Vec<f64>>,
    evals: usize,
    progress: &Progress,
) -> Result<Vec<ProjectedInput>> {
    let n = model.material_count();
    let p = inputs.len();
    let mut totals = gram::gram_pass(model, inputs, rows_gram.is_none(), progress)?;
    if let Some(rows) = totals.rows.take() {
        *rows_gram = Some(rows);
    }
    let rows = rows_gram.as_deref().unwrap_or_default();
    let dim = model.latent_dim();
    let latent: Vec<f64> = (0..n)
        .flat_map(|i| (0..dim).map(move |k| (i, k)))
        .map(|(i, k)| model.latent(i, k))
        .collect();
    let targets = match sample {
        Some(s) => Some(read_at(inputs, &s.bins, progress)?),
        None => None,
    };
    let bar = progress.bar(p as u64, "projection, search and refinement");
    // Per input: the candidate points and the Gram optimum's data-space error.
    let searched: Vec<(Vec<Vec<f64>>, f64)> = (0..p)
        .into_par_iter()
        .map(|q| {
            let projector =
                Projector::new(totals.target(rows, q), &latent, dim, model.header().nugget)?;
            let found = projector.project(evals);
            let data_space_error = (found.residual / totals.norm2[q].max(f64::MIN_POSITIVE)).sqrt();
            // The candidates: the Gram optimum, then the refined point where there is one.
            let mut points = vec![found.latent];
            if let (Some(s), Some(t)) = (sample, &targets) {
                let target = PhysicalTarget::new(&s.sample, &s.centre[..], &t[q]);
                points.push(refine(&target, &|x| projector.weights(x), &found.ends, evals).0);
            }
            bar.inc(1);
            Ok((points, data_space_error))
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    let (points, data_space_errors): (Vec<Vec<Vec<f64>>>, Vec<f64>) = searched.into_iter().unzip();
    let errors = physical::physical_errors(model, inputs, &points, progress)?;
    let name = |i: usize| model.material_name(i).unwrap_or("").to_string();
    let valid_bins = model.header().valid_bins.max(1) as f64;
    Ok(points
        .into_iter()
        .zip(data_space_errors)
        .enumerate()
        .map(|(q, (candidates, data_space_error))| {
            let e = &errors.candidates[q];
            let mut candidates = candidates.into_iter();
            let gram_latent = candidates.next().unwrap_or_default();
            // The refined point only where it is better over every bin, by more than the f32
            // rows' rounding (so a training material's own file keeps its point): never worse
            // than the search.
            let (point, error) = match candidates.next() {
                Some(refined) if e[1] < e[0] * (1.0 - 1e-6) - 1e-7 => (refined, e[1]),
                _ => (gram_latent.clone(), e[0]),
            };
            let nearest = (0..n)
                .min_by(|&a, &b| errors.materials[q][a].total_cmp(&errors.materials[q][b]))
                .unwrap_or(0);
            let mut neighbours: Vec<Neighbour> = (0..n)
                .map(|i| Neighbour {
                    name: name(i),
                    index: i,
                    distance: (0..dim)
                        .map(|k| (latent[i * dim + k] - point[k]).powi(2))
                        .sum::<f64>()
                        .sqrt(),
                })
                .collect();
            neighbours.sort_by(|a, b| a.distance.total_cmp(&b.distance));
            neighbours.truncate(3);
            ProjectedInput {
                input: inputs.paths[q].display().to_string(),
                latent: point,
                error,
                data_space_latent: gram_latent,
                data_space_error,
                nearest_material: name(nearest),
                nearest_error: errors.materials[q]
                    .get(nearest)
                    .copied()
                    .unwrap_or(f64::INFINITY),
                neighbours,
                outside_valid: totals.energy_outside[q] / totals.energy[q].max(f64::MIN_POSITIVE),
                unmeasured: totals.unmeasured[q] as f64 / valid_bins,
            }
        })
        .collect())
}

/// The input paths a projection reads, opened as one set (any number ≥ 1).
pub fn open_inputs(paths: &[PathBuf]) -> Result<InputSet> {
    InputSet::open_at_least(paths, 1)
}
