//! Perceptual distance along straight latent lines: does what a person sees change steadily as a
//! point moves from one measured material towards another?
//!
//! For `pairs` random pairs of distinct training materials (i, j) and t ∈ {0, 1/steps, …, 1},
//! the material m(xᵢ + t (xⱼ − xᵢ)) is compared with m(xᵢ) by two distances ([`metrics`]):
//! CIELAB ΔE of their sphere renders under the sky and the studio lights (the renders of
//! `evaluate`'s image errors), and the cube-root BRDF metric over the valid bins. Each is set
//! against the latent distance t‖xⱼ − xᵢ‖ ([`ranks`]): Spearman's rank correlation over all
//! samples (does a larger step look like a larger change, across pairs?), the median over pairs
//! of each path's own rank correlation with t (is the change monotonic along a path?) with the
//! share of paths that are monotonic outright, and the R² of a line through the origin (is it
//! proportional?).
//!
//! Materials are what a renderer gets from gp-core: every row above the default threshold,
//! negatives clamped to 0, nearest-bin lookups (as `evaluate`'s image errors).

pub mod metrics;
pub mod ranks;

use std::time::Instant;

use gp_core::{Interpolation, Material, MaterialOptions, Model, EXACT_CAPACITY};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::io::inputs::bin_chunks;
use crate::picture::render::{render, View};
use crate::progress::Progress;
use crate::random::SplitMix64;
use crate::report::evaluate::view;
use crate::report::probes::point_between;
use crate::report::statistics::median;

/// What to measure.
#[derive(Clone, Debug)]
pub struct PerceptualOptions {
    /// Pairs of training materials (1..=4096).
    pub pairs: usize,
    /// Steps along each path: t = k / steps for k = 0..=steps (1..=100).
    pub steps: usize,
    /// Seed of the pairs.
    pub seed: u64,
    /// The cube-root metric reads every `bin_stride`th bin (1..=64; 1: all). Bins run fastest
    /// in φd, so the default 4 reads every 4th φd of every (θh, θd), where neighbours differ
    /// little, for about a fifth of the time.
    pub bin_stride: usize,
}

impl Default for PerceptualOptions {
    fn default() -> Self {
        PerceptualOptions {
            pairs: 64,
            steps: 10,
            seed: 1,
            bin_stride: 4,
        }
    }
}

/// One point along one path.
#[derive(Clone, Debug, Serialize)]
pub struct PathSample {
    /// The path's first material (index).
    pub from: usize,
    /// Its last material.
    pub to: usize,
    /// Where along it.
    pub t: f64,
    /// t ‖x_to − x_from‖.
    pub latent_distance: f64,
    /// Mean CIELAB ΔE*ab of the renders, from the path's first material.
    pub delta_e: f64,
    /// Cube-root BRDF distance from the path's first material.
    pub cube_root: f64,
}

/// How one distance follows the latent distance.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Agreement {
    /// Spearman's rank correlation with the latent distance over all samples.
    pub spearman: f64,
    /// The same over the paths' ends only (t = 1): do materials that look alike lie close?
    pub endpoints_spearman: f64,
    /// The median over paths of each path's rank correlation with t.
    pub path_spearman: f64,
    /// The share of paths along which the distance never falls.
    pub monotonic_paths: f64,
    /// R² of the line through the origin, distance ≈ slope × latent distance.
    pub r2: f64,
    /// Its slope.
    pub slope: f64,
}

/// The whole report for one model.
#[derive(Clone, Debug, Serialize)]
pub struct PerceptualReport {
    /// Latent dimension.
    pub dim: usize,
    /// Training materials.
    pub materials: usize,
    /// The model's data space (`Linear`, `Softplus { … }`, …).
    pub space: String,
    /// What its latent points were placed on (`None`: the raw data, `Cosine`, …).
    pub placement: String,
    /// ΔE of the renders.
    pub delta_e: Agreement,
    /// The cube-root BRDF metric.
    pub cube_root: Agreement,
    /// The median latent distance between the pairs' endpoints (the plot's unit).
    pub median_pair_distance: f64,
    /// Seconds spent: making the materials, rendering, the pass over the bins.
    pub seconds: [f64; 3],
    /// Every sample, path by path.
    pub samples: Vec<PathSample>,
}

/// `count` pairs of distinct materials out of `n`, seeded.
fn pairs(n: usize, count: usize, seed: u64) -> Vec<(usize, usize)> {
    let mut r = SplitMix64::new(seed, 0x5EED_9A15);
    (0..count)
        .map(|_| {
            let i = r.index(n);
            (i, (i + 1 + r.index(n - 1)) % n)
        })
        .collect()
}

/// The most materials one evaluation holds at once, `pairs × (steps + 1)`: each holds up to
/// [`EXACT_CAPACITY`] rows' weights.
pub const MAX_MATERIALS: usize = 16_384;

/// The options every compared material is made with (module docs).
fn material_options() -> MaterialOptions {
    MaterialOptions {
        capacity: EXACT_CAPACITY,
        interpolation: Interpolation::Nearest,
        ..MaterialOptions::default()
    }
}

/// Measures `model` along `options.pairs` latent lines.
pub fn perceptual(
    model: &Model<'_>,
    options: &PerceptualOptions,
    progress: &Progress,
) -> Result<PerceptualReport> {
    let (n, dim) = (model.material_count(), model.latent_dim());
    if n < 2 {
        return Err(Error::InvalidArgument(format!(
            "the perceptual evaluation needs at least 2 materials, the model has {n}"
        )));
    }
    if !(1..=4096).contains(&options.pairs)
        || !(1..=100).contains(&options.steps)
        || !(1..=64).contains(&options.bin_stride)
    {
        return Err(Error::InvalidArgument(format!(
            "--pairs {} must be in 1..=4096, --steps {} in 1..=100 and --bin-stride {} in 1..=64",
            options.pairs, options.steps, options.bin_stride
        )));
    }
    if options.pairs * (options.steps + 1) > MAX_MATERIALS {
        return Err(Error::InvalidArgument(format!(
            "--pairs {} × (--steps {} + 1) materials is more than {MAX_MATERIALS} at once",
            options.pairs, options.steps
        )));
    }
    let latent: Vec<f64> = (0..n)
        .flat_map(|i| model.latent_point(i).unwrap_or_default())
        .collect();
    let ends = pairs(n, options.pairs, options.seed);
    let ts: Vec<f64> = (0..=options.steps)
        .map(|k| k as f64 / options.steps as f64)
        .collect();
    let start = Instant::now();
    let mut scratch = vec![0.0; n];
    let mut materials: Vec<Vec<Box<Material<'_, EXACT_CAPACITY>>>> = Vec::new();
    for &(i, j) in &ends {
        let mut path = Vec::new();
        for &t in &ts {
            let x = point_between(&latent, dim, i, j, t);
            let m = Material::new_with_scratch(model, &x, material_options(), &mut scratch)
                .map_err(|e| Error::core("perceptual evaluation", e))?;
            path.push(Box::new(m));
        }
        materials.push(path);
    }
    let mut seconds = [start.elapsed().as_secs_f64(), 0.0, 0.0];
    let start = Instant::now();
    let delta_e = image_distances(&view(), &materials, progress);
    seconds[1] = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let cube_root = brdf_distances(model, &materials, options.bin_stride, progress);
    seconds[2] = start.elapsed().as_secs_f64();
    let mut samples = Vec::new();
    for (p, &(i, j)) in ends.iter().enumerate() {
        let length = (0..dim)
            .map(|k| (latent[j * dim + k] - latent[i * dim + k]).powi(2))
            .sum::<f64>()
            .sqrt();
        for (s, &t) in ts.iter().enumerate() {
            samples.push(PathSample {
                from: i,
                to: j,
                t,
                latent_distance: t * length,
                delta_e: delta_e[p][s],
                cube_root: cube_root[p][s],
            });
        }
    }
    let lengths: Vec<f64> = samples
        .chunks(ts.len())
        .map(|path| path[ts.len() - 1].latent_distance)
        .collect();
    let header = gp_core::host::ModelExt::header(model);
    Ok(PerceptualReport {
        dim,
        materials: n,
        space: format!("{:?}", header.space),
        placement: format!("{:?}", header.fit.placement_weight),
        delta_e: agreement(&samples, ts.len(), |s| s.delta_e),
        cube_root: agreement(&samples, ts.len(), |s| s.cube_root),
        median_pair_distance: median(lengths),
        seconds,
        samples,
    })
}

/// The statistics of [`Agreement`] for one distance over paths of `per_path` samples.
pub fn agreement(
    samples: &[PathSample],
    per_path: usize,
    distance: impl Fn(&PathSample) -> f64,
) -> Agreement {
    let x: Vec<f64> = samples.iter().map(|s| s.latent_distance).collect();
    let y: Vec<f64> = samples.iter().map(&distance).collect();
    let paths: Vec<&[PathSample]> = samples.chunks(per_path).collect();
    let along: Vec<f64> = paths
        .iter()
        .map(|p| {
            let t: Vec<f64> = p.iter().map(|s| s.t).collect();
            let d: Vec<f64> = p.iter().map(&distance).collect();
            ranks::spearman(&t, &d)
        })
        // A path whose distance never changes has no rank correlation: left out of the median.
        .filter(|r: &f64| r.is_finite())
        .collect();
    let monotonic = paths
        .iter()
        .filter(|p| p.windows(2).all(|w| distance(&w[1]) >= distance(&w[0])))
        .count();
    let (slope, r2) = ranks::proportional_fit(&x, &y);
    let ends: Vec<&PathSample> = paths.iter().filter_map(|p| p.last()).collect();
    let end_x: Vec<f64> = ends.iter().map(|s| s.latent_distance).collect();
    let end_y: Vec<f64> = ends.iter().map(|s| distance(s)).collect();
    Agreement {
        spearman: ranks::spearman(&x, &y),
        endpoints_spearman: ranks::spearman(&end_x, &end_y),
        path_spearman: median(along),
        monotonic_paths: monotonic as f64 / paths.len().max(1) as f64,
        r2,
        slope,
    }
}

/// ΔE of each path's renders from its first (`[path][step]`).
fn image_distances(
    view: &View,
    materials: &[Vec<Box<Material<'_, EXACT_CAPACITY>>>],
    progress: &Progress,
) -> Vec<Vec<f64>> {
    let pixels = metrics::sphere_pixels(view.size);
    let bar = progress.bar(materials.len() as u64, "perceptual, renders");
    let out = materials
        .iter()
        .map(|path| {
            let images: Vec<Vec<[f64; 3]>> = path.iter().map(|m| render(view, &**m)).collect();
            bar.inc(1);
            images
                .iter()
                .map(|image| metrics::delta_e(&images[0], image, &pixels))
                .collect()
        })
        .collect();
    bar.finish_and_clear();
    out
}

/// The cube-root distance of each path's materials from its first over every `stride`th valid
/// bin, in one pass over the model (`[path][step]`), summed in chunk order: the same whatever
/// the threads.
fn brdf_distances(
    model: &Model<'_>,
    materials: &[Vec<Box<Material<'_, EXACT_CAPACITY>>>],
    stride: usize,
    progress: &Progress,
) -> Vec<Vec<f64>> {
    let shape = model.table_shape();
    let zero = || -> Vec<Vec<f64>> { materials.iter().map(|p| vec![0.0; p.len()]).collect() };
    let chunks: Vec<_> = bin_chunks(shape.bins()).collect();
    let bar = progress.bar(chunks.len() as u64, "perceptual, BRDF distances");
    let parts: Vec<(Vec<Vec<f64>>, usize)> = chunks
        .into_par_iter()
        .map(|r| {
            let mut sums = zero();
            let mut bins = 0;
            for b in r.filter(|&b| b % stride == 0 && model.is_valid_bin(b)) {
                bins += 1;
                let (wi, _) = shape.bin_angles(shape.bin_at(b)).to_directions();
                for (path, sum) in materials.iter().zip(&mut sums) {
                    let first = path[0].bin_value(b).unwrap_or([0.0; 3]);
                    for (m, s) in path.iter().zip(sum.iter_mut()).skip(1) {
                        let v = m.bin_value(b).unwrap_or([0.0; 3]);
                        *s += metrics::cube_root_term(first, v, wi[2]);
                    }
                }
            }
            bar.inc(1);
            (sums, bins)
        })
        .collect();
    bar.finish_and_clear();
    let mut total = zero();
    let mut bins = 0;
    for (part, count) in parts {
        bins += count;
        for (t, p) in total.iter_mut().zip(part) {
            t.iter_mut().zip(p).for_each(|(a, b)| *a += b);
        }
    }
    total
        .into_iter()
        .map(|path| {
            path.into_iter()
                .map(|s| metrics::cube_root_distance(s, bins))
                .collect()
        })
        .collect()
}
