//! One streaming pass over the inputs: the mean material μ, the valid-bin mask, the Gram matrix
//! `G = Zc Zcᵀ` (N × N, f64 accumulation) of the raw physical data, the Gram matrix of the
//! placement data when it differs, and, unless streaming twice (`--low-memory`), the rows that
//! go into the model.
//!
//! A bin is valid when every channel of every input is measured there (stored value ≥ 0); Z has
//! one column per valid bin and channel, so D = 3 · valid bins (docs/DESIGN.md §2). Chunks of bins are
//! processed in parallel and their partial Gram matrices summed in chunk order, so the result
//! does not depend on the thread count.

use std::ops::Range;

pub use super::products::{gram_product, outer_gram};

use gp_core::host::format::PlacementWeight;
use gp_core::host::DataSpaceExt;
use gp_core::TableShape;
use gp_core::{DataSpace, ScaleScope};
use rayon::prelude::*;

use crate::error::Result;
use crate::io::inputs::{bin_chunks, InputSet};
use crate::progress::Progress;

/// Everything the fit needs from the big data.
#[derive(Clone, Debug)]
pub struct GramPass {
    /// Number of materials.
    pub n: usize,
    /// Table shape.
    pub shape: TableShape,
    /// Per bin: valid in every input.
    pub valid: Vec<bool>,
    /// Number of valid bins.
    pub valid_bins: usize,
    /// Mean material in the pass's data space, channel-planar (3 · bins); 0 at invalid bins.
    pub mean: Vec<f64>,
    /// `Zc Zcᵀ` of the raw data, row-major N × N.
    pub gram: Vec<f64>,
    /// The Gram matrix of the placement data (None for `PlacementWeight::None`).
    pub placement_gram: Option<Vec<f64>>,
    /// The rows, physical f32, channel-planar, 0 at invalid bins (None when not kept).
    pub rows: Option<Vec<Vec<f32>>>,
    /// max |Zc_i| over valid values, per material.
    pub deviation_max: Vec<f64>,
    /// max |Z_i| over valid values, per material, then the mean's (N + 1).
    pub value_max: Vec<f64>,
    /// The data space Z is in (its values are `space.from_physical(ρ, scale)`).
    pub space: DataSpace,
    /// The space's scale per value, channel-interleaved (`b · 3 + c`; 1 at invalid bins), already
    /// rounded to the f32 the model stores; empty for spaces without scales.
    pub space_scales: Vec<f32>,
    /// ‖Zc_i‖₂ = sqrt(G_ii), per material.
    pub deviation_norms: Vec<f64>,
}

impl GramPass {
    /// D: valid bins × 3 channels.
    pub fn d(&self) -> usize {
        3 * self.valid_bins
    }

    /// The Gram matrix the latent points are optimised on.
    pub fn placement(&self) -> &[f64] {
        self.placement_gram.as_deref().unwrap_or(&self.gram)
    }
}

struct Chunk {
    space_scales: Vec<f32>,
    valid: Vec<bool>,
    mean: Vec<f64>,
    gram: Vec<f64>,
    placement: Option<Vec<f64>>,
    rows: Option<Vec<Vec<f32>>>,
    deviation_max: Vec<f64>,
    value_max: Vec<f64>,
}

/// The mean over rows of `m` (all the same length), accumulated row by row.
fn column_mean(m: &[Vec<f64>]) -> Vec<f64> {
    let mut mu = vec![0.0; m.first().map_or(0, |r| r.len())];
    for r in m {
        for (acc, x) in mu.iter_mut().zip(r) {
            *acc += x;
        }
    }
    let n = m.len() as f64;
    for v in &mut mu {
        *v /= n;
    }
    mu
}

/// Centres the columns of `m` (subtracts the mean over rows) in place.
fn centre(m: &mut [Vec<f64>]) {
    let mu = column_mean(m);
    for r in m.iter_mut() {
        for (x, mu) in r.iter_mut().zip(&mu) {
            *x -= mu;
        }
    }
}

/// cos θi · cos θo at a bin's sample angles (0 when below the horizon).
pub fn cosine_weight(shape: TableShape, b: usize) -> f64 {
    let (wi, wo) = shape.bin_angles(shape.bin_at(b)).to_directions();
    (wi[2] * wo[2]).max(0.0)
}

/// The scale of every value of a chunk (channel-planar, `3 · len`): the space's scale of the
/// median over the materials of the value, or of the bin's three channels, at valid bins; 1
/// elsewhere. Rounded to f32, as the model stores it.
pub fn chunk_scales(space: DataSpace, data: &[Vec<f64>], valid: &[bool]) -> Vec<f32> {
    let Some(scope) = space.scope() else {
        return Vec::new();
    };
    let len = valid.len();
    let mut scales = vec![1.0f32; 3 * len];
    let mut column = Vec::with_capacity(3 * data.len());
    let scale_of = |column: &mut Vec<f64>| space.scale_for(median_in_place(column)) as f32;
    for k in (0..len).filter(|&k| valid[k]) {
        match scope {
            ScaleScope::Value => {
                for c in 0..3 {
                    column.clear();
                    column.extend(data.iter().map(|r| r[c * len + k]));
                    scales[c * len + k] = scale_of(&mut column);
                }
            }
            ScaleScope::Bin => {
                column.clear();
                column.extend((0..3).flat_map(|c| data.iter().map(move |r| r[c * len + k])));
                let scale = scale_of(&mut column);
                for c in 0..3 {
                    scales[c * len + k] = scale;
                }
            }
        }
    }
    scales
}

/// The median of `v` (reordered; NaN for none): the mean of the two middle values when even.
/// The one median of gp-train: the scales of the data spaces and the reports' summaries.
pub fn median_in_place(v: &mut [f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    let (_, hi, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    let hi = *hi;
    if n % 2 == 1 {
        return hi;
    }
    let lo = v[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lo + hi)
}

/// The values of one material's chunk (channel-planar, physical, `3 · len`) in `space`, with
/// the chunk's `scales`; values at invalid bins are kept as they are.
pub fn to_space(space: DataSpace, row: &[f64], scales: &[f32], valid: &[bool]) -> Vec<f64> {
    let len = valid.len();
    row.iter()
        .enumerate()
        .map(|(ck, &rho)| {
            if !valid[ck % len] {
                return rho;
            }
            let scale = scales.get(ck).map_or(1.0, |s| *s as f64);
            space.from_physical(rho, scale)
        })
        .collect()
}

fn process_chunk(
    inputs: &InputSet,
    bins: Range<usize>,
    placement: PlacementWeight,
    space: DataSpace,
    keep_rows: bool,
) -> Result<Chunk> {
    let physical = inputs.read_chunk(bins.clone())?;
    let len = bins.len();
    // Every pass below walks each row sequentially (rows are ~400 KB; column-first loops across
    // 100 of them miss the cache on nearly every access).
    let mut valid = vec![true; len];
    for row in &physical {
        for c in 0..3 {
            for (v, x) in valid.iter_mut().zip(&row[c * len..(c + 1) * len]) {
                *v &= *x >= 0.0;
            }
        }
    }
    let space_scales = chunk_scales(space, &physical, &valid);
    // The linear space uses the physical values as they are (no copy).
    let transformed: Vec<Vec<f64>>;
    let data: &[Vec<f64>] = if space == DataSpace::Linear {
        &physical
    } else {
        transformed = physical
            .iter()
            .map(|r| to_space(space, r, &space_scales, &valid))
            .collect();
        &transformed
    };
    // Z's columns in this chunk: the valid bins of each channel, channel-major.
    let columns: Vec<usize> = (0..3)
        .flat_map(|c| (0..len).filter(|&k| valid[k]).map(move |k| c * len + k))
        .collect();
    let raw: Vec<Vec<f64>> = data
        .iter()
        .map(|r| columns.iter().map(|&ck| r[ck]).collect())
        .collect();
    let mu = column_mean(&raw);
    let mut mean = vec![0.0; 3 * len];
    for (&ck, m) in columns.iter().zip(&mu) {
        mean[ck] = *m;
    }
    let transformed = match placement {
        PlacementWeight::None => None,
        PlacementWeight::Cosine | PlacementWeight::CosineLinear => {
            let per_bin: Vec<f64> = (0..len)
                .map(|k| {
                    if valid[k] {
                        cosine_weight(inputs.shape, bins.start + k).sqrt()
                    } else {
                        0.0
                    }
                })
                .collect();
            let w: Vec<f64> = columns.iter().map(|&ck| per_bin[ck % len]).collect();
            let mut m = if placement == PlacementWeight::CosineLinear {
                physical
                    .iter()
                    .map(|r| columns.iter().map(|&ck| r[ck]).collect())
                    .collect()
            } else {
                raw.clone()
            };
            centre(&mut m);
            for r in &mut m {
                for (x, w) in r.iter_mut().zip(&w) {
                    *x *= w;
                }
            }
            Some(m)
        }
        PlacementWeight::Log => {
            let mut m: Vec<Vec<f64>> = raw
                .iter()
                .map(|r| r.iter().map(|z| z.ln_1p()).collect())
                .collect();
            centre(&mut m);
            Some(m)
        }
    };
    let abs_max = |r: &[f64]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut value_max: Vec<f64> = raw.iter().map(|r| abs_max(r)).collect();
    value_max.push(abs_max(&mean));
    let mut centred = raw;
    for r in centred.iter_mut() {
        for (x, m) in r.iter_mut().zip(&mu) {
            *x -= m;
        }
    }
    let rows = keep_rows.then(|| {
        data.iter()
            .map(|r| {
                (0..3 * len)
                    .map(|ck| if valid[ck % len] { r[ck] as f32 } else { 0.0 })
                    .collect()
            })
            .collect()
    });
    let deviation_max = centred.iter().map(|r| abs_max(r)).collect();
    Ok(Chunk {
        space_scales,
        valid,
        mean,
        deviation_max,
        value_max,
        gram: outer_gram(&centred),
        placement: transformed.as_deref().map(outer_gram),
        rows,
    })
}

fn merge(pass: &mut GramPass, chunk: Chunk, r: &Range<usize>) {
    let bins = pass.shape.bins();
    let len = r.len();
    pass.valid.extend_from_slice(&chunk.valid);
    if !pass.space_scales.is_empty() {
        for c in 0..3 {
            for k in 0..len {
                pass.space_scales[(r.start + k) * 3 + c] = chunk.space_scales[c * len + k];
            }
        }
    }
    for (m, c) in pass.deviation_max.iter_mut().zip(&chunk.deviation_max) {
        *m = m.max(*c);
    }
    for (m, c) in pass.value_max.iter_mut().zip(&chunk.value_max) {
        *m = m.max(*c);
    }
    for c in 0..3 {
        pass.mean[c * bins + r.start..c * bins + r.end]
            .copy_from_slice(&chunk.mean[c * len..(c + 1) * len]);
    }
    for (g, p) in pass.gram.iter_mut().zip(&chunk.gram) {
        *g += p;
    }
    if let (Some(g), Some(p)) = (pass.placement_gram.as_mut(), &chunk.placement) {
        for (g, p) in g.iter_mut().zip(p) {
            *g += p;
        }
    }
    if let (Some(rows), Some(part)) = (pass.rows.as_mut(), chunk.rows) {
        for (row, part) in rows.iter_mut().zip(part) {
            for c in 0..3 {
                row[c * bins + r.start..c * bins + r.end]
                    .copy_from_slice(&part[c * len..(c + 1) * len]);
            }
        }
    }
}

/// Runs the pass. `keep_rows` holds the model rows in memory (f32); without it the writer reads
/// the files a second time.
pub fn gram_pass(
    inputs: &InputSet,
    placement: PlacementWeight,
    space: DataSpace,
    keep_rows: bool,
    progress: &Progress,
) -> Result<GramPass> {
    let shape = inputs.shape;
    let bins = shape.bins();
    let n = inputs.len();
    let ranges: Vec<Range<usize>> = bin_chunks(bins).collect();
    let bar = progress.bar(ranges.len() as u64, "reading + Gram");
    let mut pass = GramPass {
        n,
        shape,
        valid: Vec::with_capacity(bins),
        valid_bins: 0,
        mean: vec![0.0; 3 * bins],
        gram: vec![0.0; n * n],
        placement_gram: (placement != PlacementWeight::None).then(|| vec![0.0; n * n]),
        rows: keep_rows.then(|| vec![vec![0.0f32; 3 * bins]; n]),
        deviation_max: vec![0.0; n],
        value_max: vec![0.0; n + 1],
        space,
        deviation_norms: Vec::new(),
        space_scales: if space.has_scales() {
            vec![1.0; 3 * bins]
        } else {
            Vec::new()
        },
    };
    // Batches of chunks run in parallel and are merged in order as each batch ends, so peak
    // memory is the kept rows plus one batch, and the sums do not depend on the thread count.
    let batch = 2 * rayon::current_num_threads().max(1);
    for group in ranges.chunks(batch) {
        let chunks: Vec<Chunk> = group
            .par_iter()
            .map(|r| {
                let c = process_chunk(inputs, r.clone(), placement, space, keep_rows);
                bar.inc(1);
                c
            })
            .collect::<Result<_>>()?;
        for (chunk, r) in chunks.into_iter().zip(group) {
            merge(&mut pass, chunk, r);
        }
    }
    bar.finish_and_clear();
    pass.valid_bins = pass.valid.iter().filter(|v| **v).count();
    pass.deviation_norms = (0..n)
        .map(|i| pass.gram[i * n + i].max(0.0).sqrt())
        .collect();
    Ok(pass)
}
