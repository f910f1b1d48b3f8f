//! Refining a projection on the physical error: the cosine-weighted relative RMSE of the
//! material in sr⁻¹, `‖ρ̂ − ρ‖_W / ‖ρ‖_W` with ρ̂ clamped at 0 (as gp-core's lookups clamp).
//!
//! [`crate::fit::latent_search`] minimises the error in whatever norm its Gram matrix was
//! accumulated in: the data space's values. Outside the linear space that is not the error a
//! user reads, and `fit`'s placement Gram is not even cosine-weighted. Every caller that places
//! a material and reports or keeps its point refines it here, with one implementation:
//! `gp-train project` (a model's rows against a user's file), `evaluate`'s leave-one-out (the
//! N − 1 inputs against the held-out one) and `fit --init` (the old model's materials against
//! a new input).
//!
//! The error is evaluated on a fixed sample of bins, [`choose_bins`]: the `SAMPLED_BINS / 2`
//! valid bins where the centre (the mean material) carries most cosine-weighted energy (the
//! specular peaks that dominate the metric), and every k-th of the others, weighted by k.
//! [`refine`] runs Hooke–Jeeves from each end of the Gram search and keeps the lowest.

use std::borrow::Cow;

use gp_core::host::DataSpaceExt;
use gp_core::{DataSpace, TableShape};
use nalgebra::{DMatrix, DVector};

use crate::error::Result;
use crate::fit::gram::{cosine_weight, GramPass};
use crate::fit::optimize::{hooke_jeeves, OptimizeOptions};
use crate::io::inputs::{bin_chunks, InputSet};
use crate::model_file::contents::scale_at;
use crate::progress::Progress;

/// Bins in the sample the refinement evaluates the error on.
pub const SAMPLED_BINS: usize = 16_384;

/// Hooke–Jeeves's first step, in latent units: the Gram optimum is already close.
const FIRST_STEP: f64 = 0.05;

/// The sample of the module docs over the bins where `valid` holds, ranked by `energy`: in bin
/// order, each with its weight (1 for the heaviest half, the stride for the rest).
pub fn choose_bins(
    bins: usize,
    valid: impl Fn(usize) -> bool,
    energy: impl Fn(usize) -> f64,
) -> Vec<(usize, f64)> {
    let mut ranked: Vec<(f64, usize)> = (0..bins)
        .filter(|&b| valid(b))
        .map(|b| (energy(b), b))
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let heavy = (SAMPLED_BINS / 2).min(ranked.len());
    let rest = ranked.len() - heavy;
    let stride = rest.div_ceil(SAMPLED_BINS / 2).max(1);
    let mut chosen: Vec<(usize, f64)> = ranked[..heavy].iter().map(|&(_, b)| (b, 1.0)).collect();
    let mut others: Vec<usize> = ranked[heavy..].iter().map(|&(_, b)| b).collect();
    others.sort_unstable();
    chosen.extend(others.iter().step_by(stride).map(|&b| (b, stride as f64)));
    chosen.sort_by_key(|c| c.0);
    chosen
}

/// The physical values of every input at `bins` (from [`choose_bins`]): `[input][s · 3 + c]`,
/// negative where the input did not measure. One pass over the files.
pub fn read_at(
    inputs: &InputSet,
    bins: &[(usize, f64)],
    progress: &Progress,
) -> Result<Vec<Vec<f64>>> {
    let mut out = vec![Vec::with_capacity(3 * bins.len()); inputs.len()];
    let bar = progress.bar(bins.len() as u64, "refinement, bin sample");
    let mut next = 0;
    for r in bin_chunks(inputs.shape.bins()) {
        let end = next + bins[next..].iter().take_while(|c| c.0 < r.end).count();
        if end == next {
            continue;
        }
        let physical = inputs.read_chunk(r.clone())?;
        let len = r.len();
        for &(b, _) in &bins[next..end] {
            for (row, values) in out.iter_mut().zip(&physical) {
                row.extend((0..3).map(|c| values[c * len + b - r.start]));
            }
        }
        bar.inc((end - next) as u64);
        next = end;
    }
    bar.finish_and_clear();
    Ok(out)
}

/// The members of a GP (the materials a projection mixes) at the sampled bins.
pub struct BinSample {
    /// Per value (`s · 3 + c`): cosine weight × the bin's sampling weight.
    weight: Vec<f64>,
    /// Per value: the data space's scale.
    scale: Vec<f64>,
    space: DataSpace,
    /// The members' values in the data space, one column each, in f32: each evaluation streams
    /// the whole matrix, so its size is the refinement's cost (the reported errors are measured
    /// in f64 elsewhere).
    members: DMatrix<f32>,
}

impl BinSample {
    /// The sample at `bins` of a table of `shape`: `scale(c, b)` the space's scale and
    /// `members` the members' data-space values (`3 · bins.len()` rows, one column each).
    pub fn new(
        bins: &[(usize, f64)],
        shape: TableShape,
        space: DataSpace,
        scale: impl Fn(usize, usize) -> f64,
        members: DMatrix<f32>,
    ) -> Self {
        let mut weight = Vec::with_capacity(3 * bins.len());
        let mut scales = Vec::with_capacity(3 * bins.len());
        for &(b, w) in bins {
            let cc = w * cosine_weight(shape, b);
            for c in 0..3 {
                weight.push(cc);
                scales.push(scale(c, b));
            }
        }
        BinSample {
            weight,
            scale: scales,
            space,
            members,
        }
    }

    /// The members' data-space values (rounded to f32), one column each.
    pub fn members(&self) -> &DMatrix<f32> {
        &self.members
    }
}

/// One material to reproduce: its physical values at the sample and the centre the GP's
/// weights are taken about (`m = centre (1 − Σ wᵢ) + Σ wᵢ Zᵢ`).
pub struct PhysicalTarget<'a> {
    sample: &'a BinSample,
    centre: Cow<'a, [f64]>,
    physical: &'a [f64],
}

impl<'a> PhysicalTarget<'a> {
    /// The target `physical` (negative values: not measured, left out) about `centre`, both
    /// per value of `sample`.
    pub fn new(
        sample: &'a BinSample,
        centre: impl Into<Cow<'a, [f64]>>,
        physical: &'a [f64],
    ) -> Self {
        PhysicalTarget {
            sample,
            centre: centre.into(),
            physical,
        }
    }

    /// The squared relative error on the sample with weights `w` over every member (0 for the
    /// ones a GP leaves out).
    pub fn error2(&self, w: &DVector<f64>) -> f64 {
        let s = self.sample;
        let kept = w.sum();
        let mixed = &s.members * w.map(|v| v as f32);
        let (mut num, mut den) = (0.0, 0.0);
        for v in 0..s.weight.len() {
            let want = self.physical[v];
            if want < 0.0 {
                continue;
            }
            let m = self.centre[v] * (1.0 - kept) + mixed[v] as f64;
            let got = s.space.to_physical(m, s.scale[v]).max(0.0);
            num += s.weight[v] * (got - want).powi(2);
            den += s.weight[v] * want * want;
        }
        num / den.max(f64::MIN_POSITIVE)
    }
}

/// Starts closer than this (in latent units) to an earlier one are the same optimum of the
/// Gram search, reached from two of its starts: refined once.
const SAME_START: f64 = 1e-3;

/// Hooke–Jeeves on `target`'s error from each end of the Gram search (`ends`, as
/// [`crate::fit::latent_search::Projection::ends`] holds them) with `evals` evaluations each; `weights(q)` gives the
/// members' weights at latent q. Returns the lowest end and its squared relative error on the
/// sample.
pub fn refine(
    target: &PhysicalTarget<'_>,
    weights: &dyn Fn(&[f64]) -> DVector<f64>,
    ends: &[(f64, Vec<f64>)],
    evals: usize,
) -> (Vec<f64>, f64) {
    let mut best = (f64::INFINITY, Vec::new());
    for (k, (_, start)) in ends.iter().enumerate() {
        let distance = |other: &[f64]| {
            let d2: f64 = other.iter().zip(start).map(|(a, b)| (a - b).powi(2)).sum();
            d2.sqrt()
        };
        if ends[..k].iter().any(|(_, s)| distance(s) < SAME_START) {
            continue;
        }
        let (q, v, _) = hooke_jeeves::maximize_fn(
            &mut |q| -target.error2(&weights(q)),
            start,
            FIRST_STEP,
            OptimizeOptions {
                max_evals: evals.max(1),
            },
        );
        if -v < best.0 {
            best = (-v, q);
        }
    }
    (best.1, best.0)
}

/// A fit's inputs at the sample: the ones in `columns` as the members of the GPs to come,
/// every one a possible target (the leave-one-out's held-out material, a new material of
/// `fit --init`).
pub struct InputsSample {
    sample: BinSample,
    /// Per input: its column in the sample's members, if it is one.
    column: Vec<Option<usize>>,
    /// Physical values, `[input][value]`.
    physical: Vec<Vec<f64>>,
}

impl InputsSample {
    /// The sample of the inputs of the Gram pass `pass`, ranked by the energy of their mean,
    /// with the inputs `columns` as members.
    pub fn new(
        inputs: &InputSet,
        pass: &GramPass,
        columns: &[usize],
        progress: &Progress,
    ) -> Result<Self> {
        let shape = pass.shape;
        let bins = shape.bins();
        let scale = |c: usize, b: usize| scale_at(&pass.space_scales, c, b);
        let energy = |b: usize| -> f64 {
            let cc = cosine_weight(shape, b);
            (0..3)
                .map(|c| {
                    cc * pass
                        .space
                        .to_physical(pass.mean[c * bins + b], scale(c, b))
                        .powi(2)
                })
                .sum()
        };
        let chosen = choose_bins(bins, |b| pass.valid[b], energy);
        let physical = read_at(inputs, &chosen, progress)?;
        let scales: Vec<f64> = chosen
            .iter()
            .flat_map(|&(b, _)| (0..3).map(move |c| scale(c, b)))
            .collect();
        let members = DMatrix::from_fn(scales.len(), columns.len(), |v, k| {
            pass.space.from_physical(physical[columns[k]][v], scales[v]) as f32
        });
        let mut column = vec![None; inputs.len()];
        for (k, &i) in columns.iter().enumerate() {
            column[i] = Some(k);
        }
        Ok(InputsSample {
            sample: BinSample::new(&chosen, shape, pass.space, scale, members),
            column,
            physical,
        })
    }

    /// Input `j` as the target of the GP of `members` (input indices, all of them columns),
    /// about their mean.
    pub fn target(&self, j: usize, members: &[usize]) -> PhysicalTarget<'_> {
        let z = self.sample.members();
        let mut centre = vec![0.0f64; z.nrows()];
        for k in members.iter().filter_map(|&i| self.column[i]) {
            centre
                .iter_mut()
                .zip(z.column(k).iter())
                .for_each(|(a, b)| *a += f64::from(*b));
        }
        let m = members.len().max(1) as f64;
        centre.iter_mut().for_each(|a| *a /= m);
        PhysicalTarget::new(&self.sample, centre, &self.physical[j])
    }

    /// Weights over `members` (in their order) as weights over the sample's columns, 0 for the
    /// columns that are not members.
    pub fn spread(&self, members: &[usize], w: &DVector<f64>) -> DVector<f64> {
        let mut all = DVector::zeros(self.sample.members().ncols());
        for (&i, &wi) in members.iter().zip(w.iter()) {
            if let Some(k) = self.column[i] {
                all[k] = wi;
            }
        }
        all
    }
}
