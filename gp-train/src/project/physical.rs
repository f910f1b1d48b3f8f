//! The physical side of a projection: the model's rows at the refinement's bin sample, and the
//! pass that measures, over every bin both the model and a file measure, the physical error of
//! candidate points and of every training material.

use gp_core::{Material, MaterialOptions, Model, EXACT_CAPACITY};
use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::fit::gram::cosine_weight;
use crate::fit::physical_refinement::{choose_bins, BinSample};
use crate::io::inputs::{bin_chunks, InputSet};
use crate::progress::Progress;

/// The model's rows at the sampled bins as the members, and their centre (the stored mean).
pub(super) struct ModelSample {
    pub(super) bins: Vec<(usize, f64)>,
    pub(super) sample: BinSample,
    pub(super) centre: Vec<f64>,
}

/// Row `i`'s value at channel `c`, bin `b` in the model's data space (row N: the mean).
fn stored_data(model: &Model<'_>, i: usize, c: usize, b: usize) -> f64 {
    let stored = if i == model.material_count() {
        model.mean_value(c, b)
    } else {
        model.row_value(i, c, b)
    };
    stored as f64 * model.row_scale(i)
}

/// The sample of [`crate::fit::physical_refinement`] over the model's valid bins, ranked by the
/// energy of its mean material.
pub(super) fn model_sample(model: &Model<'_>) -> ModelSample {
    let n = model.material_count();
    let shape = model.table_shape();
    let space = model.space();
    let data = |i: usize, c: usize, b: usize| stored_data(model, i, c, b);
    let energy = |b: usize| -> f64 {
        let cc = cosine_weight(shape, b);
        (0..3)
            .map(|c| {
                cc * space
                    .to_physical(data(n, c, b), model.space_scale(c, b))
                    .powi(2)
            })
            .sum()
    };
    let bins = choose_bins(shape.bins(), |b| model.is_valid_bin(b), energy);
    let value = |v: usize| (bins[v / 3].0, v % 3);
    let members = DMatrix::from_fn(3 * bins.len(), n, |v, i| {
        let (b, c) = value(v);
        data(i, c, b) as f32
    });
    let centre = (0..3 * bins.len())
        .map(|v| {
            let (b, c) = value(v);
            data(n, c, b)
        })
        .collect();
    let scale = |c: usize, b: usize| model.space_scale(c, b);
    ModelSample {
        sample: BinSample::new(&bins, shape, space, scale, members),
        bins,
        centre,
    }
}

/// Per input: the physical relative error at each of its candidate points, and of each
/// training material as it is.
pub(super) struct PhysicalErrors {
    pub(super) candidates: Vec<Vec<f64>>,
    pub(super) materials: Vec<Vec<f64>>,
}

/// Σ W (ρ̂ − ρ)² per candidate and per material, and Σ W ρ², of one input over one chunk.
struct Sums {
    candidates: Vec<f64>,
    materials: Vec<f64>,
    norm2: f64,
}

/// The errors of [`PhysicalErrors`] for each input of `inputs` at `points[q]` (latent points):
/// the material gp-core makes there with its default options (kept rows, negatives clamped to
/// 0), against the file, cosine-weighted over the bins the model has data for and the file
/// measured (all three channels).
pub(super) fn physical_errors(
    model: &Model<'_>,
    inputs: &InputSet,
    points: &[Vec<Vec<f64>>],
    progress: &Progress,
) -> Result<PhysicalErrors> {
    let n = model.material_count();
    let shape = model.table_shape();
    let space = model.space();
    let mut scratch = vec![0.0; n];
    let mut materials: Vec<Vec<Box<Material<'_, EXACT_CAPACITY>>>> = Vec::new();
    for (q, input_points) in points.iter().enumerate() {
        let mut made = Vec::new();
        for x in input_points {
            let m = Material::new_with_scratch(model, x, MaterialOptions::default(), &mut scratch)
                .map_err(|e| Error::core(inputs.paths[q].display(), e))?;
            made.push(Box::new(m));
        }
        materials.push(made);
    }
    let zero = || -> Vec<Sums> {
        materials
            .iter()
            .map(|m| Sums {
                candidates: vec![0.0; m.len()],
                materials: vec![0.0; n],
                norm2: 0.0,
            })
            .collect()
    };
    let chunks: Vec<_> = bin_chunks(shape.bins()).collect();
    let bar = progress.bar(chunks.len() as u64, "projection, physical errors");
    let chunk = |r: std::ops::Range<usize>| -> Result<Vec<Sums>> {
        let physical = inputs.read_chunk(r.clone())?;
        let len = r.len();
        let mut sums = zero();
        let mut rows = vec![[0.0f64; 3]; n];
        for b in r.clone().filter(|&b| model.is_valid_bin(b)) {
            let k = b - r.start;
            let cc = cosine_weight(shape, b);
            let scale = [0, 1, 2].map(|c| model.space_scale(c, b));
            for (i, row) in rows.iter_mut().enumerate() {
                for c in 0..3 {
                    row[c] = space
                        .to_physical(stored_data(model, i, c, b), scale[c])
                        .max(0.0);
                }
            }
            for ((values, s), made) in physical.iter().zip(&mut sums).zip(&materials) {
                let rho = [0, 1, 2].map(|c| values[c * len + k]);
                if !rho.iter().all(|&v| v >= 0.0) {
                    continue;
                }
                s.norm2 += cc * rho.iter().map(|v| v * v).sum::<f64>();
                for (e, m) in s.candidates.iter_mut().zip(made) {
                    let got = m.bin_value(b).unwrap_or([0.0; 3]);
                    *e += cc
                        * (0..3)
                            .map(|c| (got[c].max(0.0) - rho[c]).powi(2))
                            .sum::<f64>();
                }
                for (e, row) in s.materials.iter_mut().zip(&rows) {
                    *e += cc * (0..3).map(|c| (row[c] - rho[c]).powi(2)).sum::<f64>();
                }
            }
        }
        bar.inc(1);
        Ok(sums)
    };
    let parts: Vec<Vec<Sums>> = chunks.into_par_iter().map(chunk).collect::<Result<_>>()?;
    bar.finish_and_clear();
    // Summed in chunk order: the same result whatever the thread count.
    let mut total = zero();
    for part in parts {
        for (t, s) in total.iter_mut().zip(part) {
            t.candidates
                .iter_mut()
                .zip(&s.candidates)
                .for_each(|(a, b)| *a += b);
            t.materials
                .iter_mut()
                .zip(&s.materials)
                .for_each(|(a, b)| *a += b);
            t.norm2 += s.norm2;
        }
    }
    let relative = |e: &f64, norm2: f64| (e / norm2.max(f64::MIN_POSITIVE)).sqrt();
    Ok(PhysicalErrors {
        candidates: total
            .iter()
            .map(|t| t.candidates.iter().map(|e| relative(e, t.norm2)).collect())
            .collect(),
        materials: total
            .iter()
            .map(|t| t.materials.iter().map(|e| relative(e, t.norm2)).collect())
            .collect(),
    })
}
