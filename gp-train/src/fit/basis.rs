//! A truncated basis of a model's rows (`fit --basis K`, `convert --basis K`): the centred rows
//! in the data space, `Zc = U S Vᵀ`, factored through their Gram matrix. `Zc Zcᵀ = U S² Uᵀ`
//! gives U and S (an N × N eigenproblem), and one more pass over the rows gives every
//! `B_k = Zcᵀ U_k = S_k V_k`, of which the first K are stored. A material then reads
//! `μ + Σ_{k<K} c_k B_k` with `c = Uᵀ w`: exactly the GP's mean when K reaches the rank of Zc
//! (N − 1, since the rows are centred on their mean).
//!
//! The rows and the mean are taken as the writer stores them (rounded to the model's
//! precision), so that the basis reproduces the stored rows, not the inputs before rounding.
//! Two passes over the rows, in bin chunks on the rayon pool, each chunk's sums added in chunk
//! order: the same bits whatever the thread count. Memory: the K stored vectors in f32 (K / N
//! of the exact model's rows), one N × N matrix, and one chunk of rows per thread.

use gp_core::host::format::Precision;
use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::fit::products::outer_gram;
use crate::io::inputs::bin_chunks;
use crate::model_file::contents::{Basis, ModelContents, RowSource};
use crate::model_file::writer::row_scale;

/// `v` as the writer stores it in `precision` with the power-of-two storage `scale`.
fn stored(v: f64, scale: f64, precision: Precision) -> f64 {
    match precision {
        Precision::F32 => v as f32 as f64,
        Precision::F16 => half::f16::from_f32((v / scale) as f32).to_f64() * scale,
    }
}

/// The rows of bins `range`, centred on the stored mean, each channel-planar over the range
/// (`[i][c · len + k]`), 0 at invalid bins.
fn centred_chunk(
    range: std::ops::Range<usize>,
    contents: &ModelContents<'_>,
    rows: &RowSource<'_>,
    precision: Precision,
) -> Result<Vec<Vec<f64>>> {
    let (n, bins, len) = (contents.names.len(), contents.shape.bins(), range.len());
    let scales: Vec<f64> = contents
        .value_max
        .iter()
        .map(|m| row_scale(*m, precision))
        .collect();
    let chunk = rows.chunk(range.clone(), contents)?;
    Ok(chunk
        .iter()
        .enumerate()
        .map(|(i, row)| {
            (0..3 * len)
                .map(|ck| {
                    let (c, b) = (ck / len, range.start + ck % len);
                    if !contents.valid[b] {
                        return 0.0;
                    }
                    let mean = stored(contents.mean[c * bins + b], scales[n], precision);
                    stored(row[ck] as f64, scales[i], precision) - mean
                })
                .collect()
        })
        .collect())
}

/// The basis of the rows in `rows` (described by `contents`) with its first `k` vectors kept,
/// 1 ≤ k ≤ N.
pub fn factor_basis(
    contents: &ModelContents<'_>,
    rows: &RowSource<'_>,
    k: usize,
    precision: Precision,
) -> Result<Basis> {
    let (n, bins) = (contents.names.len(), contents.shape.bins());
    if k == 0 || k > n {
        return Err(Error::InvalidArgument(format!(
            "--basis {k}: a basis keeps 1 to N = {n} vectors (N − 1 = {} is exact)",
            n.saturating_sub(1)
        )));
    }
    let chunks: Vec<_> = bin_chunks(bins).collect();
    // The Gram matrix of the centred rows, chunk by chunk, added in chunk order.
    let grams = chunks
        .par_iter()
        .map(|range| {
            Ok(outer_gram(&centred_chunk(
                range.clone(),
                contents,
                rows,
                precision,
            )?))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut gram = vec![0.0; n * n];
    for g in &grams {
        gram.iter_mut().zip(g).for_each(|(a, b)| *a += b);
    }
    drop(grams);
    let eigen = SymmetricEigen::new(DMatrix::from_row_slice(n, n, &gram));
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        eigen.eigenvalues[b]
            .total_cmp(&eigen.eigenvalues[a])
            .then(a.cmp(&b))
    });
    // Uᵀ row by row, each eigenvector's sign fixed so that its largest entry is positive.
    let mut projection = vec![0.0; n * n];
    for (row, &j) in order.iter().enumerate() {
        let u = eigen.eigenvectors.column(j);
        let largest = (0..n).fold(0, |m, i| if u[i].abs() > u[m].abs() { i } else { m });
        let sign = if u[largest] < 0.0 { -1.0 } else { 1.0 };
        for i in 0..n {
            projection[row * n + i] = sign * u[i];
        }
    }
    let singular_values: Vec<f64> = order
        .iter()
        .map(|&j| eigen.eigenvalues[j].max(0.0).sqrt())
        .collect();
    if !projection
        .iter()
        .chain(&singular_values)
        .all(|v| v.is_finite())
    {
        return Err(Error::Numerical(
            "the rows' Gram matrix has no finite eigendecomposition".into(),
        ));
    }
    let ut = DMatrix::from_row_slice(n, n, &projection);
    // B = Uᵀ Zc per chunk: every component's largest magnitude, the first k stored. A few
    // chunks at a time, so that only the stored vectors are held whole.
    let mut component_max = vec![0.0f64; n];
    let mut vectors = vec![vec![0.0f32; 3 * bins]; k];
    for group in chunks.chunks(2 * rayon::current_num_threads().max(1)) {
        let parts = group
            .par_iter()
            .map(|range| {
                let centred = centred_chunk(range.clone(), contents, rows, precision)?;
                let width = centred.first().map_or(0, |r| r.len());
                let zc = DMatrix::from_fn(n, width, |i, ck| centred[i][ck]);
                drop(centred);
                Ok(&ut * zc)
            })
            .collect::<Result<Vec<_>>>()?;
        for (range, b) in group.iter().zip(parts) {
            for (j, m) in component_max.iter_mut().enumerate() {
                *m = b.row(j).iter().fold(*m, |m, v| m.max(v.abs()));
            }
            let len = range.len();
            for (j, vector) in vectors.iter_mut().enumerate() {
                for c in 0..3 {
                    for (x, v) in vector[c * bins + range.start..c * bins + range.end]
                        .iter_mut()
                        .zip(b.row(j).iter().skip(c * len))
                    {
                        *x = *v as f32;
                    }
                }
            }
        }
    }
    Ok(Basis {
        projection,
        singular_values,
        component_max,
        vectors,
    })
}
