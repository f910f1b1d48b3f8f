//! Leave-one-out projection in physical units, for the data spaces other than linear.
//!
//! The Gram-based projection minimises a held-out material's error in the space's own values,
//! which is not the error `loo_physical` reports. It refines that point on the error itself,
//! evaluated on a fixed sample of bins: the `SAMPLED_BINS / 2` bins where the mean material
//! carries most cosine-weighted energy (the specular peaks that dominate the metric), and every
//! k-th of the others, weighted by k. In the linear space the Gram projection already minimises
//! the full-data error, so nothing is refined.

use crate::error::Result;
use crate::fit::gram::{cosine_weight, GramPass};
use crate::fit::likelihood::weights_with;
use crate::fit::optimize::{hooke_jeeves, OptimizeOptions};
use crate::io::inputs::InputSet;
use crate::model_file::contents::scale_at;
use crate::progress::Progress;

use super::pass::chunk_in_space;

/// Bins in the sample the refinement evaluates the error on.
pub const SAMPLED_BINS: usize = 16_384;

/// The inputs at the sampled bins: values `[material][s · 3 + c]`.
pub(super) struct BinSample {
    /// Per value: cosine weight × the bin's sampling weight.
    weight: Vec<f64>,
    /// Per value: the data space's scale.
    scale: Vec<f64>,
    physical: Vec<Vec<f64>>,
    space: Vec<Vec<f64>>,
    /// Σᵢ of the space values, per value.
    total: Vec<f64>,
}

/// Picks the sample and reads the inputs there (one pass over the files).
pub(super) fn sample_bins(
    inputs: &InputSet,
    pass: &GramPass,
    progress: &Progress,
) -> Result<BinSample> {
    let shape = pass.shape;
    let bins = shape.bins();
    let energy = |b: usize| -> f64 {
        let cc = cosine_weight(shape, b);
        (0..3)
            .map(|c| {
                let scale = scale_at(&pass.space_scales, c, b);
                cc * pass
                    .space
                    .to_physical(pass.mean[c * bins + b], scale)
                    .powi(2)
            })
            .sum()
    };
    let mut valid: Vec<(f64, usize)> = (0..bins)
        .filter(|&b| pass.valid[b])
        .map(|b| (energy(b), b))
        .collect();
    valid.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let heavy = (SAMPLED_BINS / 2).min(valid.len());
    let rest = valid.len() - heavy;
    let stride = rest.div_ceil(SAMPLED_BINS / 2).max(1);
    let mut chosen: Vec<(usize, f64)> = valid[..heavy].iter().map(|&(_, b)| (b, 1.0)).collect();
    let mut others: Vec<usize> = valid[heavy..].iter().map(|&(_, b)| b).collect();
    others.sort_unstable();
    chosen.extend(others.iter().step_by(stride).map(|&b| (b, stride as f64)));
    chosen.sort_by_key(|c| c.0);

    let n = inputs.len();
    let mut sample = BinSample {
        weight: Vec::new(),
        scale: Vec::new(),
        physical: vec![Vec::new(); n],
        space: vec![Vec::new(); n],
        total: Vec::new(),
    };
    let bar = progress.bar(chosen.len() as u64, "leave-one-out, bin sample");
    let mut next = 0;
    for r in crate::io::inputs::bin_chunks(bins) {
        let end = next + chosen[next..].iter().take_while(|c| c.0 < r.end).count();
        if end == next {
            continue;
        }
        let physical = inputs.read_chunk(r.clone())?;
        let space = chunk_in_space(pass, &physical, &r);
        let len = r.len();
        for &(b, w) in &chosen[next..end] {
            let k = b - r.start;
            for c in 0..3 {
                sample.weight.push(w * cosine_weight(shape, b));
                sample.scale.push(scale_at(&pass.space_scales, c, b));
                for i in 0..n {
                    sample.physical[i].push(physical[i][c * len + k]);
                    sample.space[i].push(space[i][c * len + k]);
                }
            }
        }
        bar.inc((end - next) as u64);
        next = end;
    }
    bar.finish_and_clear();
    sample.total = (0..sample.weight.len())
        .map(|v| sample.space.iter().map(|row| row[v]).sum())
        .collect();
    Ok(sample)
}

impl BinSample {
    /// Squared cosine-weighted relative error of material j's reconstruction with `weights`
    /// over the other materials (in order), on the sample, in physical units.
    fn error(&self, pass: &GramPass, j: usize, weights: &[f64]) -> f64 {
        let n = self.space.len();
        let kept: f64 = weights.iter().sum();
        let (mut num, mut den) = (0.0, 0.0);
        for v in 0..self.weight.len() {
            let mean = (self.total[v] - self.space[j][v]) / (n - 1) as f64;
            let mut m = mean * (1.0 - kept);
            for (w, i) in weights.iter().zip((0..n).filter(|&i| i != j)) {
                m += w * self.space[i][v];
            }
            let got = pass.space.to_physical(m, self.scale[v]);
            let want = self.physical[j][v];
            num += self.weight[v] * (got - want).powi(2);
            den += self.weight[v] * want * want;
        }
        num / den.max(f64::MIN_POSITIVE)
    }
}

/// Refines the projection of held-out material j on the sample: Hooke–Jeeves on the error with
/// `evals` evaluations from each of `starts`, keeping the lowest. `others` are the other
/// materials' latent points (in order) and `chol` the factor of their K + `diagonal`·I.
/// Returns the point and its weights.
#[allow(clippy::too_many_arguments)]
pub(super) fn refine(
    sample: &BinSample,
    pass: &GramPass,
    j: usize,
    others: &[f64],
    chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>,
    diagonal: f64,
    dim: usize,
    starts: &[Vec<f64>],
    evals: usize,
) -> (Vec<f64>, Vec<f64>) {
    let weights = |q: &[f64]| -> Vec<f64> {
        weights_with(chol, others, dim, diagonal, q)
            .iter()
            .copied()
            .collect()
    };
    let mut best = (f64::NEG_INFINITY, Vec::new());
    for start in starts {
        let (q, v, _) = hooke_jeeves::maximize_fn(
            &mut |q| -sample.error(pass, j, &weights(q)),
            start,
            0.05,
            OptimizeOptions {
                max_evals: evals.max(1),
            },
        );
        if v > best.0 {
            best = (v, q);
        }
    }
    let w = weights(&best.1);
    (best.1, w)
}
