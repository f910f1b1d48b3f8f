//! `gp-train bench`: run time against error (docs/DESIGN.md §6–7). For every lookup setting (payload
//! f32/f16, capacity M, nearest/trilinear, baked, and basis twins of K vectors) it measures the
//! median time per lookup on a fixed random set of direction pairs and latent points, the ratio
//! to a plain nearest-bin MERL lookup timed in the same rounds, and the cosine-weighted relative
//! RMSE against an f64, untruncated evaluation of the model, at the latent points and at some
//! training points.
//!
//! The reference is computed here, independently of [`gp_core::Material`]: all N kriging weights
//! in f64, every row of the f32 model accumulated in f64 (the f16 settings are measured against
//! the f32 reference too, so their error includes the f16 rounding). Like the lookups, the
//! reference clamps negative samples to 0 (before blending, for trilinear), since that is what a
//! renderer receives. Time and error are measured on the same pairs. Materials are made with
//! threshold 0, so the capacity alone decides which rows are kept.
//!
//! Timing: each round times the baseline and then every setting over all pairs and latent
//! points; the report gives the median over rounds of ns per lookup and of the per-round ratio,
//! so drift on a shared machine cancels in the ratio.
//!
//! Basis twins: the rows are factored once, at the largest K asked for, and for each K the f32
//! and f16 twins (K basis vectors, no rows: what a renderer would ship) are made in memory one
//! at a time after the other settings, measured and dropped, so that at most one twin is held
//! at once. Each twin's settings are timed in rounds of their own that time the baseline too,
//! and their errors are against the same reference: the model given, every row.

mod basis;
mod settings;

pub use settings::{Setting, CAPACITIES};

use gp_core::host::ModelExt;
use std::hint::black_box;
use std::time::Instant;

use gp_core::host::format::Precision;
use gp_core::host::trilinear_blend;
use gp_core::{HalfDiff, Interpolation, Material, MaterialOptions, Model, TableBrdf};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::model_file::convert::converted_bytes;
use crate::report::probes::{direction_pairs, latent_points, DirectionPair};
use crate::report::statistics::{cosine_weighted_error, median};

use settings::{bake_all, row_settings, time_rounds, Candidate, INTERPOLATIONS};

/// How much to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Direction pairs per latent point.
    pub pairs: usize,
    /// Random latent points, and at most as many training points.
    pub latents: usize,
    /// Timing rounds (the median is reported).
    pub rounds: usize,
    /// Seed of the pairs and latent points.
    pub seed: u64,
    /// Basis sizes K of the basis twins: None for the default (8, 16, 32, 64 and N − 1, each
    /// at most N − 1, without repeats); an empty list measures no basis twin.
    pub basis: Option<Vec<usize>>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            pairs: 4096,
            latents: 8,
            rounds: 9,
            seed: 1,
            basis: None,
        }
    }
}

/// What one setting measured.
#[derive(Clone, Debug, Serialize)]
pub struct SettingResult {
    /// The setting.
    pub setting: Setting,
    /// Its label.
    pub label: String,
    /// Median ns per lookup over the rounds.
    pub median_ns: f64,
    /// Median over rounds of (this setting's time / the baseline's time).
    pub ratio: f64,
    /// Cosine-weighted relative RMSE against the f64 reference, mean over latent points.
    pub error_mean: f64,
    /// The same, worst latent point.
    pub error_max: f64,
    /// Cosine-weighted relative RMSE against the f64 reference at the training points, mean.
    pub training_error_mean: f64,
    /// The same, worst training point.
    pub training_error_max: f64,
    /// Rows (basis components, for a basis twin) the lookups read, mean over latent points (N,
    /// or K, for baked tables: the rows the bake read).
    pub rows_mean: f64,
    /// The materials' [`Material::error_bound_rms`] (data space), mean over latent points (of
    /// the material baked, for a baked table).
    pub bound_rms_mean: f64,
    /// The same, mean over the training points.
    pub training_bound_rms_mean: f64,
    /// Size in bytes of the model the setting reads (for a baked table: bakes from).
    pub model_bytes: u64,
    /// For a baked table: ms per material to make and bake it (None otherwise).
    pub bake_ms: Option<f64>,
}

/// The whole report.
#[derive(Clone, Debug, Serialize)]
pub struct ParetoReport {
    /// Materials in the model.
    pub materials: usize,
    /// Latent dimension.
    pub latent_dim: usize,
    /// Table shape (θh, θd, φd).
    pub table: [u32; 3],
    /// Payload precision of the model given.
    pub model_precision: Precision,
    /// Size of the model given, bytes.
    pub model_bytes: u64,
    /// Pairs per latent point.
    pub pairs: usize,
    /// The latent points.
    pub latents: Vec<Vec<f64>>,
    /// The training materials whose latent points are measured too (errors only).
    pub training_materials: Vec<usize>,
    /// Their latent points.
    pub training_latents: Vec<Vec<f64>>,
    /// Timing rounds.
    pub rounds: usize,
    /// Median ns of the baseline: a nearest-bin lookup in an f64 MERL table.
    pub baseline_ns: f64,
    /// Median µs to make one material with M = 32 (weights and row selection).
    pub material_new_us: f64,
    /// Mean ms to make and bake one material at full N.
    pub bake_ms: f64,
    /// Median ms to open (validate) the model.
    pub open_ms: f64,
    /// The basis sizes K of the basis twins measured (ascending; empty: none).
    pub basis_sizes: Vec<usize>,
    /// Seconds to factor the basis once, at the largest K (None without basis twins).
    pub basis_factor_s: Option<f64>,
    /// Every setting: the model given and its f16 twin in measurement order, then the basis
    /// twins by K, f32 before f16.
    pub settings: Vec<SettingResult>,
    /// Sampling, pdf, full and lazy bakes and the memory bandwidth (the material at the first
    /// latent point, every row).
    pub renderer: crate::report::render_cost::RendererCosts,
}

fn half_diff(wi: [f32; 3], wo: [f32; 3]) -> Option<HalfDiff> {
    HalfDiff::from_directions(wi.map(f64::from), wo.map(f64::from)).ok()
}

/// The f64, untruncated, clamped model value at each pair for the material at `latent`.
pub fn reference(
    model: &Model<'_>,
    latent: &[f64],
    pairs: &[([f32; 3], [f32; 3])],
    interpolation: Interpolation,
) -> Result<Vec<[f64; 3]>, gp_core::Error> {
    let n = model.material_count();
    let mut w = vec![0.0; n];
    gp_core::host::kriging_weights(model, latent, &mut w)?;
    let mean_weight = 1.0 - w.iter().sum::<f64>();
    let shape = model.table_shape();
    let value = |b: usize| -> [Option<f64>; 3] {
        if !model.is_valid_bin(b) {
            return [None; 3];
        }
        let mut rgb = [0.0; 3];
        for (c, v) in rgb.iter_mut().enumerate() {
            let mut s = mean_weight * model.mean_value(c, b) as f64 * model.row_scale(n);
            for (i, wi) in w.iter().enumerate() {
                s += wi * model.row_value(i, c, b) as f64 * model.row_scale(i);
            }
            *v = model
                .space()
                .to_physical(s, model.space_scale(c, b))
                .max(0.0);
        }
        rgb.map(Some)
    };
    Ok(pairs
        .iter()
        .map(|&(wi, wo)| {
            let Some(hd) = half_diff(wi, wo) else {
                return [0.0; 3];
            };
            match interpolation {
                Interpolation::Nearest => {
                    value(shape.bin_offset(shape.bin_of(&hd))).map(|v| v.unwrap_or(0.0))
                }
                Interpolation::Trilinear => trilinear_blend(shape, &hd, value),
            }
        })
        .collect())
}

/// What every group of settings is measured on: the pairs, the points (the latent points
/// first, then the training points), their references, and the baseline.
struct Probes<'a> {
    pairs: &'a [DirectionPair],
    /// The points: `interior` latent points, then the training points.
    points: &'a [Vec<f64>],
    interior: usize,
    /// `references[interpolation][point]`.
    references: &'a [Vec<Vec<[f64; 3]>>],
    merl: &'a TableBrdf<'a>,
    rounds: usize,
    materials: usize,
}

/// The training materials measured: up to `count` of `n`, evenly spaced, the first one set by
/// `seed`.
fn training_materials(n: usize, count: usize, seed: u64) -> Vec<usize> {
    let count = count.min(n);
    let first = (seed % n.max(1) as u64) as usize;
    (0..count).map(|j| (first + j * n / count) % n).collect()
}

/// Measures every setting of `model` (`source` names it in errors): its rows, those of its f16
/// twin (made in memory when it is f32) and its basis twins. The reference is made from
/// `model`. `progress` is told each step as it starts.
pub fn measure(
    model: &Model<'_>,
    options: &BenchOptions,
    source: &str,
    progress: &mut dyn FnMut(&str),
) -> Result<ParetoReport> {
    let core = |e| Error::core(source, e);
    if !model.has_rows() {
        return Err(Error::InvalidArgument(format!(
            "{source}: bench needs the model's rows (it is a basis model written without them)"
        )));
    }
    let n = model.material_count();
    let basis_sizes = basis::sizes(options.basis.as_deref(), n)?;
    let shape = model.table_shape();
    let pairs = direction_pairs(options.pairs.max(1), options.seed);
    let latents = latent_points(model, options.latents.max(1), options.seed);
    let training = training_materials(n, options.latents.max(1), options.seed);
    let training_latents: Vec<Vec<f64>> = training
        .iter()
        .map(|&i| model.latent_point(i).unwrap_or_default().to_vec())
        .collect();
    let points: Vec<Vec<f64>> = latents.iter().chain(&training_latents).cloned().collect();
    let mut scratch = vec![0.0; n];
    progress("reference (f64, all rows)");
    let references: Vec<Vec<Vec<[f64; 3]>>> = INTERPOLATIONS
        .iter()
        .map(|&i| {
            points
                .iter()
                .map(|x| reference(model, x, &pairs, i))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()
        .map_err(core)?;

    // An f32 model is also measured as f16: its twin is made in memory.
    let twin_bytes = match model.precision() {
        Precision::F32 => Some(converted_bytes(model, Precision::F16, model.layout())?),
        Precision::F16 => None,
    };
    let twin = twin_bytes
        .as_deref()
        .map(Model::from_bytes)
        .transpose()
        .map_err(|e| Error::core(format!("{source} (f16 twin)"), e))?;
    let mut models = vec![model];
    models.extend(twin.as_ref());
    // A model with a basis is measured through its rows here; its basis twins follow.
    let use_rows = model.basis_len() > 0;
    let mut baked = Vec::new();
    for m in &models {
        progress("baking");
        baked.push(bake_all(m, &points, use_rows, &mut scratch).map_err(core)?);
    }
    // The baseline: a plain f64 MERL table (the baked f32 material at the first latent point).
    let merl_values: Vec<f64> = baked[0].tables[0].iter().map(|v| *v as f64).collect();
    let merl = TableBrdf::new(
        gp_core::MerlTable::new(shape, [1.0; 3], &merl_values).map_err(core)?,
        Interpolation::Nearest,
    );
    let probes = Probes {
        pairs: &pairs,
        points: &points,
        interior: latents.len(),
        references: &references,
        merl: &merl,
        rounds: options.rounds.max(1),
        materials: n,
    };
    let mut candidates = Vec::new();
    for (m, b) in models.iter().zip(&baked) {
        candidates.extend(row_settings(m, b, &points, use_rows, &mut scratch).map_err(core)?);
    }
    let (mut settings, baseline) = measure_group(&probes, &candidates, progress);
    drop(candidates);
    let (creation, opening) =
        creation_and_open(model, &latents[0], options.rounds, &mut scratch).map_err(core)?;

    progress("sampling and lazy bakes");
    let first_bake = TableBrdf::new(
        gp_core::MerlTable::new(shape, [1.0; 3], &baked[0].tables[0]).map_err(core)?,
        Interpolation::Nearest,
    );
    let renderer = crate::report::render_cost::measure(
        model,
        &latents[0],
        &first_bake,
        &merl,
        &pairs,
        options.rounds,
    )
    .map_err(core)?;
    let bake_ms = baked[0].ms;
    // Only the model given stays: the basis twins are made and measured one at a time.
    drop(baked);
    drop(twin_bytes);
    let basis_factor_s = if basis_sizes.is_empty() {
        None
    } else {
        let (seconds, results) =
            basis::measure_twins(model, &basis_sizes, &probes, source, &mut scratch, progress)?;
        settings.extend(results);
        Some(seconds)
    };
    Ok(ParetoReport {
        materials: n,
        latent_dim: model.latent_dim(),
        table: [shape.theta_h, shape.theta_d, shape.phi_d],
        model_precision: model.precision(),
        model_bytes: model.bytes().len() as u64,
        pairs: pairs.len(),
        latents,
        training_materials: training,
        training_latents,
        rounds: options.rounds.max(1),
        baseline_ns: median(baseline),
        material_new_us: median(creation),
        bake_ms,
        open_ms: median(opening),
        basis_sizes,
        basis_factor_s,
        settings,
        renderer,
    })
}

/// Mean and largest of some figures (0 for none).
fn mean_max(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    (
        v.iter().sum::<f64>() / v.len() as f64,
        v.iter().copied().fold(0.0, f64::max),
    )
}

/// Measures a group of settings: errors at every point, then timing rounds (each with the
/// baseline) over the latent points; returns the results and the baseline's ns per round.
fn measure_group(
    probes: &Probes<'_>,
    candidates: &[Candidate<'_>],
    progress: &mut dyn FnMut(&str),
) -> (Vec<SettingResult>, Vec<f64>) {
    let errors = setting_errors(probes, candidates, progress);
    progress("timing");
    let rounds = time_rounds(probes, candidates);
    let interior = probes.interior;
    let results = candidates
        .iter()
        .zip(errors)
        .zip(rounds.times.into_iter().zip(rounds.ratios))
        .map(|((c, e), (t, r))| {
            let (error_mean, error_max) = mean_max(&e[..interior]);
            let (training_error_mean, training_error_max) = mean_max(&e[interior..]);
            let rows = &c.lookups.rows[..interior];
            let bounds = &c.lookups.bounds;
            SettingResult {
                setting: c.setting,
                label: c.setting.label(probes.materials),
                median_ns: median(t),
                ratio: median(r),
                error_mean,
                error_max,
                training_error_mean,
                training_error_max,
                rows_mean: rows.iter().sum::<usize>() as f64 / interior as f64,
                bound_rms_mean: mean_max(&bounds[..interior]).0,
                training_bound_rms_mean: mean_max(&bounds[interior..]).0,
                model_bytes: c.model_bytes,
                bake_ms: c.bake_ms,
            }
        })
        .collect();
    (results, rounds.baseline)
}

/// Each setting's error at every point against the reference of its interpolation (untimed);
/// `progress` is told each setting's label.
fn setting_errors(
    probes: &Probes<'_>,
    candidates: &[Candidate<'_>],
    progress: &mut dyn FnMut(&str),
) -> Vec<Vec<f64>> {
    let mut out = vec![[0.0f32; 3]; probes.pairs.len()];
    let mut errors = Vec::new();
    for c in candidates {
        progress(&c.setting.label(probes.materials));
        let k = INTERPOLATIONS
            .iter()
            .position(|i| *i == c.setting.interpolation)
            .unwrap_or(0);
        let e: Vec<f64> = (0..probes.points.len())
            .map(|l| {
                c.lookups.eval_all(l, probes.pairs, &mut out);
                cosine_weighted_error(probes.pairs, &out, &probes.references[k][l])
            })
            .collect();
        errors.push(e);
    }
    errors
}

/// Per round: µs to make the material at `latent` (M = 32), ms to open (validate) the model.
fn creation_and_open(
    model: &Model<'_>,
    latent: &[f64],
    rounds: usize,
    scratch: &mut [f64],
) -> Result<(Vec<f64>, Vec<f64>), gp_core::Error> {
    let mut creation = Vec::new();
    let mut opening = Vec::new();
    for _ in 0..rounds.max(1) {
        let start = Instant::now();
        let m: Material<'_, 32> =
            Material::new_with_scratch(model, latent, MaterialOptions::default(), scratch)?;
        black_box(&m);
        creation.push(start.elapsed().as_secs_f64() * 1e6);
        let start = Instant::now();
        black_box(Model::from_bytes(model.bytes())?);
        opening.push(start.elapsed().as_secs_f64() * 1e3);
    }
    Ok((creation, opening))
}

/// The settings that no other setting among `results` beats in both time and error (sorted by
/// time).
pub fn pareto_front<'r>(
    results: impl IntoIterator<Item = &'r SettingResult>,
) -> Vec<&'r SettingResult> {
    let results: Vec<&SettingResult> = results.into_iter().collect();
    let mut front: Vec<&SettingResult> = results
        .iter()
        .copied()
        .filter(|a| {
            !results.iter().any(|b| {
                b.median_ns <= a.median_ns
                    && b.error_mean <= a.error_mean
                    && (b.median_ns < a.median_ns || b.error_mean < a.error_mean)
            })
        })
        .collect();
    front.sort_by(|a, b| a.median_ns.total_cmp(&b.median_ns));
    front
}
