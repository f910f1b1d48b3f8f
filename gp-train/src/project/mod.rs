//! Placing new measurements in a model's manifold: for each input table, the latent point whose
//! material best reproduces it.
//!
//! One pass over the model's stored rows and the inputs accumulates the Gram matrix of the
//! model's N rows and the inputs, centred on the model's stored mean (centring first keeps the
//! mean's norm from cancelling), in the model's data space (the model's own scales),
//! cosine-weighted (`cos θi cos θo` at each bin's sample angles) over the model's valid bins.
//! Bins an input did not measure are left out of that input's norm. Then
//! [`crate::fit::latent_search`] searches each input's point, the same search `evaluate`'s
//! leave-one-out makes. Errors are relative: `‖m(x) − z‖_W / ‖z‖_W`, the RMSE `evaluate`
//! reports, in the model's data space. The Gram matrix is built from the rows as stored, so a
//! training material's own file comes back at its latent point with its storage rounding as the
//! error (f32: ~1e-7; f16: ~3e-4).

use std::path::PathBuf;

use gp_core::host::{DataSpaceExt, ModelExt};
use gp_core::Model;
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::fit::gram::{cosine_weight, outer_gram};
use crate::fit::latent_search::{Projector, Target};
use crate::io::inputs::{bin_chunks, InputSet};
use crate::progress::Progress;

pub use crate::fit::latent_search::EVALS;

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
    /// The relative error of the model's material there.
    pub error: f64,
    /// The training material that reproduces the input best as it is.
    pub nearest_material: String,
    /// Its relative error.
    pub nearest_error: f64,
    /// The 3 training materials nearest to `latent`, nearest first.
    pub neighbours: Vec<Neighbour>,
    /// Share of the input's cosine-weighted energy (Σ W ρ², physical) in bins the model has
    /// no data for: what no point of the model can reproduce.
    pub outside_valid: f64,
    /// Share of the model's valid bins the input did not measure (left out of its error).
    pub unmeasured: f64,
}

/// Per chunk: the Gram matrix of [rows, inputs] centred on the model's mean, per input the Gram
/// of the model's rows over that input's unmeasured valid values (to take out), the inputs'
/// squared norms and their energy totals.
struct ChunkGram {
    gram: Vec<f64>,
    norm2: Vec<f64>,
    missing: Vec<Option<Vec<f64>>>,
    energy_outside: Vec<f64>,
    energy: Vec<f64>,
    unmeasured: Vec<usize>,
}

fn chunk_gram(
    model: &Model<'_>,
    inputs: &InputSet,
    bins: std::ops::Range<usize>,
) -> Result<ChunkGram> {
    let n = model.material_count();
    let p = inputs.len();
    let len = bins.len();
    let shape = model.table_shape();
    let space = model.space();
    let physical = inputs.read_chunk(bins.clone())?;
    let root_w: Vec<f64> = bins
        .clone()
        .map(|b| cosine_weight(shape, b).sqrt())
        .collect();
    // Weighted model rows, channel-interleaved, 0 at invalid bins; the mean (row N) first.
    let mut rows: Vec<Vec<f64>> = [n]
        .into_iter()
        .chain(0..n)
        .map(|row| {
            let mut v = vec![0.0; 3 * len];
            model.accumulate_block(row, model.row_scale(row), bins.start, &mut v);
            for (k, group) in v.chunks_exact_mut(3).enumerate() {
                let keep = model.is_valid_bin(bins.start + k);
                for x in group {
                    *x = if keep { *x * root_w[k] } else { 0.0 };
                }
            }
            v
        })
        .collect();
    let mean = rows.remove(0);
    for r in &mut rows {
        r.iter_mut().zip(&mean).for_each(|(x, m)| *x -= m);
    }
    let mut norm2 = vec![0.0; p];
    let mut energy_outside = vec![0.0; p];
    let mut energy = vec![0.0; p];
    let mut unmeasured = vec![0usize; p];
    let mut missing: Vec<Option<Vec<f64>>> = vec![None; p];
    for (q, values) in physical.iter().enumerate() {
        let mut z = vec![0.0; 3 * len];
        let mut gaps: Vec<usize> = Vec::new();
        for k in 0..len {
            let b = bins.start + k;
            let valid = model.is_valid_bin(b);
            let rho = [0, 1, 2].map(|c| values[c * len + k]);
            let measured = rho.iter().all(|&v| v >= 0.0);
            if !measured {
                if valid {
                    unmeasured[q] += 1;
                    gaps.push(k);
                }
                continue;
            }
            let e: f64 = rho.iter().map(|v| root_w[k].powi(2) * v * v).sum();
            energy[q] += e;
            if !valid {
                energy_outside[q] += e;
                continue;
            }
            for c in 0..3 {
                let v = root_w[k] * space.from_physical(rho[c], model.space_scale(c, b));
                norm2[q] += v * v;
                z[3 * k + c] = v - mean[3 * k + c];
            }
        }
        if !gaps.is_empty() {
            let gathered: Vec<Vec<f64>> = rows
                .iter()
                .map(|r| {
                    gaps.iter()
                        .flat_map(|&k| r[3 * k..3 * k + 3].iter().copied())
                        .collect()
                })
                .collect();
            missing[q] = Some(outer_gram(&gathered));
        }
        rows.push(z);
    }
    Ok(ChunkGram {
        gram: outer_gram(&rows),
        norm2,
        missing,
        energy_outside,
        energy,
        unmeasured,
    })
}

/// Projects every input of `inputs` into `model` with `evals` Hooke–Jeeves evaluations per
/// start. The inputs must have the model's table shape.
pub fn project(
    model: &Model<'_>,
    inputs: &InputSet,
    evals: usize,
    progress: &Progress,
) -> Result<Vec<ProjectedInput>> {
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
    let n = model.material_count();
    let p = inputs.len();
    let size = n + p;
    let chunks: Vec<_> = bin_chunks(shape.bins()).collect();
    let bar = progress.bar(chunks.len() as u64, "projection, Gram pass");
    let parts: Vec<ChunkGram> = chunks
        .into_par_iter()
        .map(|r| {
            let c = chunk_gram(model, inputs, r);
            bar.inc(1);
            c
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    // Summed in chunk order: the same result whatever the thread count.
    let mut gram = vec![0.0; size * size];
    let mut missing = vec![vec![0.0; n * n]; p];
    let mut norm2 = vec![0.0; p];
    let (mut outside, mut energy, mut unmeasured) = (vec![0.0; p], vec![0.0; p], vec![0usize; p]);
    for part in &parts {
        gram.iter_mut().zip(&part.gram).for_each(|(a, b)| *a += b);
        for q in 0..p {
            if let Some(m) = &part.missing[q] {
                missing[q].iter_mut().zip(m).for_each(|(a, b)| *a += b);
            }
            outside[q] += part.energy_outside[q];
            norm2[q] += part.norm2[q];
            energy[q] += part.energy[q];
            unmeasured[q] += part.unmeasured[q];
        }
    }
    let dim = model.latent_dim();
    let latent: Vec<f64> = (0..n)
        .flat_map(|i| (0..dim).map(move |k| (i, k)))
        .map(|(i, k)| model.latent(i, k))
        .collect();
    let name = |i: usize| model.material_name(i).unwrap_or("").to_string();
    let valid_bins = model.header().valid_bins.max(1) as f64;
    (0..p)
        .into_par_iter()
        .map(|q| {
            // This input's Gram: the model's part without its unmeasured values.
            let j = n + q;
            let mut g = gram.clone();
            for a in 0..n {
                for b in 0..n {
                    g[a * size + b] -= missing[q][a * n + b];
                }
            }
            let members: Vec<usize> = (0..n).collect();
            let target = Target::centred_already(&g, size, &members, j);
            let norm2 = norm2[q].max(f64::MIN_POSITIVE);
            let projector = Projector::new(target, &latent, dim, model.header().nugget)?;
            let found = projector.project(evals);
            let relative = |r: f64| (r / norm2).sqrt();
            let mut neighbours: Vec<Neighbour> = (0..n)
                .map(|i| Neighbour {
                    name: name(i),
                    index: i,
                    distance: (0..dim)
                        .map(|k| (latent[i * dim + k] - found.latent[k]).powi(2))
                        .sum::<f64>()
                        .sqrt(),
                })
                .collect();
            neighbours.sort_by(|a, b| a.distance.total_cmp(&b.distance));
            neighbours.truncate(3);
            Ok(ProjectedInput {
                input: inputs.paths[q].display().to_string(),
                error: relative(found.residual),
                latent: found.latent,
                nearest_material: name(found.nearest.0),
                nearest_error: relative(found.nearest.1),
                neighbours,
                outside_valid: outside[q] / energy[q].max(f64::MIN_POSITIVE),
                unmeasured: unmeasured[q] as f64 / valid_bins,
            })
        })
        .collect()
}

/// The input paths a projection reads, opened as one set (any number ≥ 1).
pub fn open_inputs(paths: &[PathBuf]) -> Result<InputSet> {
    InputSet::open_at_least(paths, 1)
}
