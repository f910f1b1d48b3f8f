//! The streaming passes of `evaluate` over the inputs: the evaluation pass (every dimension's
//! training and random points over every bin) and the inputs' directional albedos.

use gp_core::host::DataSpaceExt;
use gp_core::TableBrdf;

use crate::brdf::albedo::{check_angles, directional_albedo, Quadrature};
use crate::error::Result;
use crate::fit::gram::{cosine_weight, GramPass};
use crate::io::inputs::InputSet;
use crate::io::merl::MerlFile;
use crate::model_file::albedo;
use crate::model_file::contents::{scale_at, Attachment};
use crate::progress::Progress;
use nalgebra::DMatrix;
use rayon::prelude::*;

/// A chunk of the inputs (physical, `[material][c · len + k]` for bins `r`) in the pass's data
/// space; invalid bins are 0.
pub(super) fn chunk_in_space(
    pass: &GramPass,
    physical: &[Vec<f64>],
    r: &std::ops::Range<usize>,
) -> Vec<Vec<f64>> {
    let len = r.len();
    physical
        .iter()
        .map(|row| {
            (0..3 * len)
                .map(|ck| {
                    let (c, k) = (ck / len, ck % len);
                    if pass.valid[r.start + k] {
                        let scale = scale_at(&pass.space_scales, c, r.start + k);
                        pass.space.from_physical(row[ck], scale)
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect()
}

pub(super) struct StreamTotals {
    /// ⟨Zcⱼ, μ⟩_W per material, then ‖μ‖²_W.
    pub(super) mean_products: Vec<f64>,
    /// Per dimension, per training point: largest relative error.
    pub(super) exact: Vec<Vec<f64>>,
    /// Per dimension, per random point: negative values.
    pub(super) negatives: Vec<Vec<u64>>,
    /// Valid values (bins × channels).
    pub(super) values: u64,
}

/// The evaluation pass: every dimension's training and random points over every bin.
pub(super) fn evaluation_pass(
    inputs: &InputSet,
    pass: &crate::fit::gram::GramPass,
    training: &[DMatrix<f64>],
    random: &[DMatrix<f64>],
    progress: &Progress,
) -> Result<StreamTotals> {
    let (n, shape) = (pass.n, pass.shape);
    let bins = shape.bins();
    let ranges: Vec<std::ops::Range<usize>> = crate::io::inputs::bin_chunks(bins).collect();
    let bar = progress.bar(ranges.len() as u64, "evaluating");
    let dims = training.len();
    let part = |r: &std::ops::Range<usize>| -> Result<StreamTotals> {
        let data = chunk_in_space(pass, &inputs.read_chunk(r.clone())?, r);
        let len = r.len();
        let cols: Vec<(usize, usize)> = (0..3)
            .flat_map(|c| {
                (0..len)
                    .filter(|&k| pass.valid[r.start + k])
                    .map(move |k| (c, k))
            })
            .collect();
        let mu: Vec<f64> = cols
            .iter()
            .map(|&(c, k)| pass.mean[c * bins + r.start + k])
            .collect();
        let w: Vec<f64> = cols
            .iter()
            .map(|&(_, k)| cosine_weight(shape, r.start + k))
            .collect();
        let scale: Vec<f64> = cols
            .iter()
            .map(|&(c, k)| scale_at(&pass.space_scales, c, r.start + k))
            .collect();
        let zc = DMatrix::from_fn(n, cols.len(), |i, q| {
            let (c, k) = cols[q];
            data[i][c * len + k] - mu[q]
        });
        let mut t = StreamTotals {
            mean_products: vec![0.0; n + 1],
            exact: vec![vec![0.0; n]; dims],
            negatives: random.iter().map(|m| vec![0; m.nrows()]).collect(),
            values: cols.len() as u64,
        };
        for i in 0..n {
            t.mean_products[i] = (0..cols.len()).map(|q| w[q] * zc[(i, q)] * mu[q]).sum();
        }
        t.mean_products[n] = (0..cols.len()).map(|q| w[q] * mu[q] * mu[q]).sum();
        for d in 0..dims {
            let v = &training[d] * &zc;
            for i in 0..n {
                let mut worst = 0.0f64;
                // v = (m(xᵢ) − Zᵢ) in each column.
                for q in 0..cols.len() {
                    let want = mu[q] + zc[(i, q)];
                    worst = worst.max(v[(i, q)].abs() / want.abs().max(1e-4));
                }
                t.exact[d][i] = worst;
            }
            let v = &random[d] * &zc;
            for p in 0..random[d].nrows() {
                t.negatives[d][p] = (0..cols.len())
                    .filter(|&q| pass.space.to_physical(mu[q] + v[(p, q)], scale[q]) < 0.0)
                    .count() as u64;
            }
        }
        bar.inc(1);
        Ok(t)
    };
    let parts: Vec<StreamTotals> = ranges.par_iter().map(part).collect::<Result<_>>()?;
    bar.finish_and_clear();
    let mut total = StreamTotals {
        mean_products: vec![0.0; n + 1],
        exact: vec![vec![0.0; n]; dims],
        negatives: random.iter().map(|m| vec![0; m.nrows()]).collect(),
        values: 0,
    };
    // Merged in chunk order, so the sums do not depend on the thread count.
    for p in parts {
        for (a, b) in total.mean_products.iter_mut().zip(&p.mean_products) {
            *a += b;
        }
        for (a, b) in total
            .exact
            .iter_mut()
            .flatten()
            .zip(p.exact.iter().flatten())
        {
            *a = a.max(*b);
        }
        for (a, b) in total
            .negatives
            .iter_mut()
            .flatten()
            .zip(p.negatives.iter().flatten())
        {
            *a += b;
        }
        total.values += p.values;
    }
    Ok(total)
}

/// Directional albedo of every input at [`check_angles`] (`[material][angle][channel]`, of the
/// trilinear table), and the inputs' albedo attachment (of the table as a model of `valid`
/// sees it, [`crate::model_file::albedo`]), both from one read of each input.
pub(super) fn input_albedos(
    inputs: &InputSet,
    valid: &[bool],
    progress: &Progress,
) -> Result<(Vec<Vec<[f64; 3]>>, Attachment)> {
    let bar = progress.bar(inputs.len() as u64, "albedo");
    let angles = check_angles();
    let out = inputs
        .paths
        .par_iter()
        .map(|p| {
            let m = MerlFile::read(p)?;
            let t = TableBrdf::new(m.table(), gp_core::Interpolation::Trilinear);
            let a = angles
                .iter()
                .map(|&theta| directional_albedo(&t, theta, Quadrature::STANDARD))
                .collect();
            let row = albedo::attachment_row(m, valid);
            bar.inc(1);
            Ok((a, row))
        })
        .collect::<Result<Vec<_>>>();
    bar.finish_and_clear();
    let (albedos, rows) = out?.into_iter().unzip();
    Ok((albedos, albedo::attachment_of(rows)))
}

/// The κ of the log metric: errors of ln((ρ̂ + κ) / (ρ + κ)), κ in sr⁻¹.
pub const LOG_METRIC_KAPPA: f64 = 0.01;

/// Leave-one-out errors in physical units, streamed from the inputs: for each dimension and
/// held-out material j, the reconstruction `T⁻¹(μ₋ⱼ + Σ_{i≠j} wᵢ (Zᵢ − μ₋ⱼ))` in the pass's data
/// space from `weights[k][j]` (over the other materials, in order), against j's input. Returns
/// per dimension and material (cosine-weighted relative RMSE, cosine-weighted RMS of
/// ln((ρ̂ + κ)/(ρ + κ))).
pub(super) fn physical_loo(
    inputs: &InputSet,
    pass: &GramPass,
    weights: &[Vec<Vec<f64>>],
    progress: &Progress,
) -> Result<Vec<Vec<(f64, f64)>>> {
    let n = inputs.len();
    let shape = pass.shape;
    let bins = shape.bins();
    let ranges: Vec<std::ops::Range<usize>> = crate::io::inputs::bin_chunks(bins).collect();
    let bar = progress.bar(ranges.len() as u64, "leave-one-out, physical");
    // Per dimension, per material: Σ cc (ρ̂ − ρ)², Σ cc ρ², Σ cc (log error)², Σ cc.
    let mut sums = vec![vec![[0.0f64; 4]; n]; weights.len()];
    for r in ranges {
        let len = r.len();
        let physical = inputs.read_chunk(r.clone())?;
        let valid: Vec<bool> = (0..len).map(|k| pass.valid[r.start + k]).collect();
        let scale = |c: usize, k: usize| scale_at(&pass.space_scales, c, r.start + k);
        let y = chunk_in_space(pass, &physical, &r);
        let total: Vec<f64> = (0..3 * len)
            .map(|ck| y.iter().map(|r| r[ck]).sum())
            .collect();
        let cc: Vec<f64> = (0..len)
            .map(|k| cosine_weight(shape, r.start + k))
            .collect();
        for (dim_sums, dim_weights) in sums.iter_mut().zip(weights) {
            let part: Vec<[f64; 4]> = (0..n)
                .into_par_iter()
                .map(|j| {
                    let w = &dim_weights[j];
                    let others = (0..n).filter(|&i| i != j);
                    let kept: f64 = w.iter().sum();
                    let mut acc = [0.0f64; 4];
                    for ck in 0..3 * len {
                        let (c, k) = (ck / len, ck % len);
                        if !valid[k] {
                            continue;
                        }
                        let mu = (total[ck] - y[j][ck]) / (n - 1) as f64;
                        let mut m = mu * (1.0 - kept);
                        for (wi, i) in w.iter().zip(others.clone()) {
                            m += wi * y[i][ck];
                        }
                        let got = pass.space.to_physical(m, scale(c, k));
                        let want = physical[j][ck];
                        let log =
                            ((got.max(0.0) + LOG_METRIC_KAPPA) / (want + LOG_METRIC_KAPPA)).ln();
                        acc[0] += cc[k] * (got - want).powi(2);
                        acc[1] += cc[k] * want * want;
                        acc[2] += cc[k] * log * log;
                        acc[3] += cc[k];
                    }
                    acc
                })
                .collect();
            for (s, p) in dim_sums.iter_mut().zip(part) {
                for q in 0..4 {
                    s[q] += p[q];
                }
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(sums
        .into_iter()
        .map(|dim_sums| {
            dim_sums
                .into_iter()
                .map(|s| {
                    (
                        (s[0] / s[1].max(f64::MIN_POSITIVE)).sqrt(),
                        (s[2] / s[3].max(f64::MIN_POSITIVE)).sqrt(),
                    )
                })
                .collect()
        })
        .collect())
}
