//! The Gram pass of a projection: one pass over the model's stored rows and a batch of inputs,
//! in the model's data space, cosine-weighted over the model's valid bins, centred on the
//! model's stored mean (centring first keeps the mean's norm from cancelling).

use gp_core::host::{DataSpaceExt, ModelExt};
use gp_core::Model;
use rayon::prelude::*;

use crate::error::Result;
use crate::fit::gram::{cosine_weight, gram_product, outer_gram};
use crate::fit::latent_search::Target;
use crate::io::inputs::{bin_chunks, InputSet};
use crate::progress::Progress;

/// The pass's sums over every bin.
pub(super) struct GramTotals {
    /// The N × N Gram matrix of the centred rows (row-major), when asked for.
    pub(super) rows: Option<Vec<f64>>,
    /// Per input: its products with each centred row.
    cross: Vec<Vec<f64>>,
    /// Per input: its centred squared norm.
    centred2: Vec<f64>,
    /// Per input: the Gram matrix of the rows over the input's unmeasured valid values (to take
    /// out of `rows`), when it has any.
    missing: Vec<Option<Vec<f64>>>,
    /// Per input: its squared norm in the data space (the relative errors' denominator).
    pub(super) norm2: Vec<f64>,
    /// Per input: cosine-weighted physical energy Σ W ρ² outside the valid bins, and in all.
    pub(super) energy_outside: Vec<f64>,
    pub(super) energy: Vec<f64>,
    /// Per input: valid bins it did not measure.
    pub(super) unmeasured: Vec<usize>,
}

impl GramTotals {
    fn zero(n: usize, p: usize, with_rows: bool) -> Self {
        GramTotals {
            rows: with_rows.then(|| vec![0.0; n * n]),
            cross: vec![vec![0.0; n]; p],
            centred2: vec![0.0; p],
            missing: vec![None; p],
            norm2: vec![0.0; p],
            energy_outside: vec![0.0; p],
            energy: vec![0.0; p],
            unmeasured: vec![0; p],
        }
    }

    fn add(&mut self, part: GramTotals) {
        if let (Some(a), Some(b)) = (&mut self.rows, &part.rows) {
            a.iter_mut().zip(b).for_each(|(a, b)| *a += b);
        }
        for (q, m) in part.missing.into_iter().enumerate() {
            if let Some(m) = m {
                match &mut self.missing[q] {
                    Some(a) => a.iter_mut().zip(&m).for_each(|(a, b)| *a += b),
                    slot => *slot = Some(m),
                }
            }
        }
        for q in 0..self.norm2.len() {
            self.cross[q]
                .iter_mut()
                .zip(&part.cross[q])
                .for_each(|(a, b)| *a += b);
            self.centred2[q] += part.centred2[q];
            self.norm2[q] += part.norm2[q];
            self.energy_outside[q] += part.energy_outside[q];
            self.energy[q] += part.energy[q];
            self.unmeasured[q] += part.unmeasured[q];
        }
    }

    /// Input q against the model's rows: the search's target, from `rows` (the rows' Gram
    /// matrix, this pass's or an earlier one's) without q's unmeasured values.
    pub(super) fn target(&self, rows: &[f64], q: usize) -> Target {
        let n = self.cross[q].len();
        let size = n + 1;
        let mut g = vec![0.0; size * size];
        for a in 0..n {
            for b in 0..n {
                let out = self.missing[q].as_ref().map_or(0.0, |m| m[a * n + b]);
                g[a * size + b] = rows[a * n + b] - out;
            }
            g[a * size + n] = self.cross[q][a];
            g[n * size + a] = self.cross[q][a];
        }
        g[n * size + n] = self.centred2[q];
        let members: Vec<usize> = (0..n).collect();
        Target::centred_already(&g, size, &members, n)
    }
}

/// The sums over bins `bins`.
fn chunk_gram(
    model: &Model<'_>,
    inputs: &InputSet,
    bins: std::ops::Range<usize>,
    with_rows: bool,
) -> Result<GramTotals> {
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
    let mut t = GramTotals::zero(n, p, false);
    t.rows = with_rows.then(|| outer_gram(&rows));
    for (q, values) in physical.iter().enumerate() {
        let mut z = vec![0.0; 3 * len];
        let mut gaps: Vec<usize> = Vec::new();
        for k in 0..len {
            let b = bins.start + k;
            let valid = model.is_valid_bin(b);
            let rho = [0, 1, 2].map(|c| values[c * len + k]);
            if !rho.iter().all(|&v| v >= 0.0) {
                if valid {
                    t.unmeasured[q] += 1;
                    gaps.push(k);
                }
                continue;
            }
            let e: f64 = rho.iter().map(|v| root_w[k].powi(2) * v * v).sum();
            t.energy[q] += e;
            if !valid {
                t.energy_outside[q] += e;
                continue;
            }
            for c in 0..3 {
                let v = root_w[k] * space.from_physical(rho[c], model.space_scale(c, b));
                t.norm2[q] += v * v;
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
            t.missing[q] = Some(outer_gram(&gathered));
        }
        // Rounded as the rows' own products are: see `gram_product`.
        t.cross[q] = rows.iter().map(|r| gram_product(r, &z)).collect();
        t.centred2[q] = gram_product(&z, &z);
    }
    Ok(t)
}

/// The pass over every bin, with the rows' own Gram matrix when `with_rows`.
pub(super) fn gram_pass(
    model: &Model<'_>,
    inputs: &InputSet,
    with_rows: bool,
    progress: &Progress,
) -> Result<GramTotals> {
    let chunks: Vec<_> = bin_chunks(model.table_shape().bins()).collect();
    let bar = progress.bar(chunks.len() as u64, "projection, Gram pass");
    let parts: Vec<GramTotals> = chunks
        .into_par_iter()
        .map(|r| {
            let part = chunk_gram(model, inputs, r, with_rows);
            bar.inc(1);
            part
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    // Summed in chunk order: the same result whatever the thread count.
    let mut total = GramTotals::zero(model.material_count(), inputs.len(), with_rows);
    for part in parts {
        total.add(part);
    }
    Ok(total)
}
