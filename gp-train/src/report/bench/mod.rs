//! `gp-train bench`: run time against error (docs/DESIGN.md §6–7). For every lookup setting (payload
//! f32/f16, capacity M, nearest/trilinear, baked) it measures the median time per lookup on a
//! fixed random set of direction pairs and latent points, the ratio to a plain nearest-bin MERL
//! lookup timed in the same rounds, and the cosine-weighted relative RMSE against an f64,
//! untruncated evaluation of the model.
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

mod settings;

pub use settings::{Setting, CAPACITIES};

use gp_core::host::ModelExt;
use std::hint::black_box;
use std::time::Instant;

use gp_core::host::format::Precision;
use gp_core::host::trilinear_blend;
use gp_core::{HalfDiff, Interpolation, Material, MaterialOptions, Model, TableBrdf};
use serde::Serialize;

use crate::report::probes::{direction_pairs, latent_points, DirectionPair};
use crate::report::statistics::{cosine_weighted_error, median};

use settings::{bake_all, lookup_settings, run, Lookups, INTERPOLATIONS};

/// How much to measure.
#[derive(Clone, Copy, Debug)]
pub struct BenchOptions {
    /// Direction pairs per latent point.
    pub pairs: usize,
    /// Random latent points.
    pub latents: usize,
    /// Timing rounds (the median is reported).
    pub rounds: usize,
    /// Seed of the pairs and latent points.
    pub seed: u64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            pairs: 4096,
            latents: 8,
            rounds: 9,
            seed: 1,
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
    /// Rows the materials kept, mean over latent points (N for baked tables).
    pub rows_mean: f64,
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
    /// Pairs per latent point.
    pub pairs: usize,
    /// The latent points.
    pub latents: Vec<Vec<f64>>,
    /// Timing rounds.
    pub rounds: usize,
    /// Median ns of the baseline: a nearest-bin lookup in an f64 MERL table.
    pub baseline_ns: f64,
    /// Median µs to make one material with M = 32 (weights and row selection).
    pub material_new_us: f64,
    /// Median ms to bake one material at full N.
    pub bake_ms: f64,
    /// Median ms to open (validate) the model.
    pub open_ms: f64,
    /// Every setting, in measurement order.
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

/// Measures every setting on `models` (the f32 model first when there is one; the reference is
/// made from `models[0]`). `progress` is told each setting's label as it starts.
pub fn measure(
    models: &[&Model<'_>],
    options: BenchOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<ParetoReport, gp_core::Error> {
    let base = models[0];
    let n = base.material_count();
    let shape = base.table_shape();
    let pairs = direction_pairs(options.pairs.max(1), options.seed);
    let latents = latent_points(base, options.latents.max(1), options.seed);
    let mut scratch = vec![0.0; n];
    progress("reference (f64, all rows)");
    let references: Vec<Vec<Vec<[f64; 3]>>> = INTERPOLATIONS
        .iter()
        .map(|&i| {
            latents
                .iter()
                .map(|x| reference(base, x, &pairs, i))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;

    // The baseline: a plain f64 MERL table (the baked f32 material at the first latent point).
    let mut baked: Vec<Vec<Vec<f32>>> = Vec::new();
    let mut bake_times = Vec::new();
    for model in models {
        progress("baking");
        let start = Instant::now();
        baked.push(bake_all(model, &latents, &mut scratch)?);
        bake_times.push(start.elapsed().as_secs_f64() / latents.len() as f64);
    }
    let merl_values: Vec<f64> = baked[0][0].iter().map(|v| *v as f64).collect();
    let merl = TableBrdf::new(
        gp_core::MerlTable::new(shape, [1.0; 3], &merl_values)?,
        Interpolation::Nearest,
    );

    let settings = lookup_settings(models, &baked, &latents, &mut scratch)?;
    let errors = setting_errors(&settings, &pairs, &latents, &references, n, progress);
    progress("timing");
    let rounds = time_rounds(&merl, &settings, &pairs, latents.len(), options.rounds);
    let (creation, opening) = creation_and_open(base, &latents[0], options.rounds, &mut scratch)?;

    progress("sampling and lazy bakes");
    let first_bake = TableBrdf::new(
        gp_core::MerlTable::new(shape, [1.0; 3], &baked[0][0])?,
        Interpolation::Nearest,
    );
    let renderer = crate::report::render_cost::measure(
        base,
        &latents[0],
        &first_bake,
        &merl,
        &pairs,
        options.rounds,
    )?;
    let results = settings
        .iter()
        .zip(errors)
        .zip(rounds.times.into_iter().zip(rounds.ratios))
        .map(|(((setting, _), (e, rows)), (t, r))| SettingResult {
            setting: *setting,
            label: setting.label(n),
            median_ns: median(t),
            ratio: median(r),
            error_mean: e.iter().sum::<f64>() / e.len() as f64,
            error_max: e.iter().copied().fold(0.0, f64::max),
            rows_mean: rows,
        })
        .collect();
    Ok(ParetoReport {
        materials: n,
        latent_dim: base.latent_dim(),
        table: [shape.theta_h, shape.theta_d, shape.phi_d],
        model_precision: base.precision(),
        pairs: pairs.len(),
        latents,
        rounds: options.rounds.max(1),
        baseline_ns: median(rounds.baseline),
        material_new_us: median(creation),
        bake_ms: bake_times[0] * 1e3,
        open_ms: median(opening),
        settings: results,
        renderer,
    })
}

/// Each setting's error at every latent point against the reference of its interpolation
/// (`references[interpolation][latent]`), and the rows it kept on average (untimed); `progress`
/// is told each setting's label.
fn setting_errors(
    settings: &[(Setting, Lookups<'_>)],
    pairs: &[DirectionPair],
    latents: &[Vec<f64>],
    references: &[Vec<Vec<[f64; 3]>>],
    n: usize,
    progress: &mut dyn FnMut(&str),
) -> Vec<(Vec<f64>, f64)> {
    let mut out = vec![[0.0f32; 3]; pairs.len()];
    let mut errors = Vec::new();
    for (setting, lookups) in settings {
        progress(&setting.label(n));
        let k = INTERPOLATIONS
            .iter()
            .position(|i| *i == setting.interpolation)
            .unwrap_or(0);
        let e: Vec<f64> = (0..latents.len())
            .map(|l| {
                lookups.eval_all(l, pairs, &mut out);
                cosine_weighted_error(pairs, &out, &references[k][l])
            })
            .collect();
        let rows = lookups.rows.iter().sum::<usize>() as f64 / latents.len() as f64;
        errors.push((e, rows));
    }
    errors
}

/// What the timing rounds measured: ns per lookup, per round.
struct Rounds {
    /// The baseline's.
    baseline: Vec<f64>,
    /// Each setting's.
    times: Vec<Vec<f64>>,
    /// Each setting's over the baseline's of the same round.
    ratios: Vec<Vec<f64>>,
}

/// The timing rounds: the baseline (`merl`), then every setting, each over all `latents` points
/// and pairs.
fn time_rounds(
    merl: &TableBrdf<'_>,
    settings: &[(Setting, Lookups<'_>)],
    pairs: &[DirectionPair],
    latents: usize,
    rounds: usize,
) -> Rounds {
    let mut out = vec![[0.0f32; 3]; pairs.len()];
    let lookups = (pairs.len() * latents) as f64;
    let mut baseline = Vec::new();
    let mut times = vec![Vec::new(); settings.len()];
    let mut ratios = vec![Vec::new(); settings.len()];
    for _ in 0..rounds.max(1) {
        let mut t0 = 0.0;
        for _ in 0..latents {
            t0 += run(merl, pairs, &mut out);
        }
        baseline.push(t0 / lookups * 1e9);
        for (k, (_, setting)) in settings.iter().enumerate() {
            let t: f64 = (0..latents)
                .map(|l| setting.eval_all(l, pairs, &mut out))
                .sum();
            times[k].push(t / lookups * 1e9);
            ratios[k].push(t / t0);
        }
    }
    Rounds {
        baseline,
        times,
        ratios,
    }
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
