//! `gp-train bench`: run time against error (DESIGN.md §6–7). For every lookup setting (payload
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

use std::hint::black_box;
use std::time::Instant;

use gp_core::format::Precision;
use gp_core::table::trilinear_blend;
use gp_core::{BakedMaterial, HalfDiff, Interpolation, Material, MaterialOptions, Model};
use serde::Serialize;

use crate::synth::random::SplitMix64;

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

/// The capacities measured; 0 stands for "all N rows".
pub const CAPACITIES: [usize; 6] = [4, 8, 16, 32, 64, 0];

/// Largest N measured as "all rows" (the stack scratch of [`gp_core::Material::new`]).
const ALL_ROWS: usize = gp_core::material::STACK_SCRATCH;

/// One lookup setting.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Setting {
    /// Payload precision of the model used.
    pub precision: Precision,
    /// Rows kept (None: a baked table).
    pub capacity: Option<usize>,
    /// Lookup mode.
    pub interpolation: Interpolation,
}

impl Setting {
    /// A short label: "f32 M=8 nearest", "f16 baked trilinear".
    pub fn label(&self, n: usize) -> String {
        let p = match self.precision {
            Precision::F32 => "f32",
            Precision::F16 => "f16",
        };
        let i = match self.interpolation {
            Interpolation::Nearest => "nearest",
            Interpolation::Trilinear => "trilinear",
        };
        match self.capacity {
            None => format!("{p} baked {i}"),
            Some(m) if m >= n => format!("{p} M=N({n}) {i}"),
            Some(m) => format!("{p} M={m} {i}"),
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
}

/// A fixed set of `count` direction pairs, both uniform over the upper hemisphere (f32, since
/// that is what renderers pass).
pub fn direction_pairs(count: usize, seed: u64) -> Vec<([f32; 3], [f32; 3])> {
    let mut r = SplitMix64::new(seed, 0x9A1B);
    let mut dir = || {
        let z = r.unit().max(1e-3);
        let phi = r.unit() * std::f64::consts::TAU;
        let s = (1.0 - z * z).sqrt();
        [(s * phi.cos()) as f32, (s * phi.sin()) as f32, z as f32]
    };
    (0..count).map(|_| (dir(), dir())).collect()
}

/// `count` latent points between materials: each is `x_i + t (x_j − x_i)` for a random pair of
/// distinct training points and t uniform in [0.25, 0.75]. A bounding box is mostly empty space
/// in d ≥ 3 (where the GP returns the mean material); segments between materials are where a
/// designer browses, and they lie inside the data's convex hull.
pub fn latent_points(model: &Model<'_>, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let (n, d) = (model.material_count(), model.latent_dim());
    let latent: Vec<f64> = (0..n)
        .flat_map(|i| model.latent_point(i).unwrap_or_default())
        .collect();
    points_between(&latent, n, d, count, seed)
}

/// [`latent_points`] for latent points given as an N × d row-major array.
pub fn points_between(
    latent: &[f64],
    n: usize,
    dim: usize,
    count: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let mut r = SplitMix64::new(seed, 0x1A7E);
    (0..count)
        .map(|_| {
            let i = r.index(n);
            let j = if n > 1 {
                (i + 1 + r.index(n - 1)) % n
            } else {
                i
            };
            let t = r.uniform(0.25, 0.75);
            (0..dim)
                .map(|k| latent[i * dim + k] + t * (latent[j * dim + k] - latent[i * dim + k]))
                .collect()
        })
        .collect()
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
    gp_core::kernel::kriging_weights(model, latent, &mut w)?;
    let mean_weight = 1.0 - w.iter().sum::<f64>();
    let shape = model.shape();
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
            *v = s.max(0.0);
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

/// `sqrt(Σ (ρ−ρ*)² cosθi cosθo) / sqrt(Σ ρ*² cosθi cosθo)` over pairs and channels.
pub fn cosine_weighted_error(
    pairs: &[([f32; 3], [f32; 3])],
    got: &[[f32; 3]],
    reference: &[[f64; 3]],
) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for ((&(wi, wo), g), r) in pairs.iter().zip(got).zip(reference) {
        let li = (wi.iter().map(|x| (*x as f64).powi(2)).sum::<f64>()).sqrt();
        let lo = (wo.iter().map(|x| (*x as f64).powi(2)).sum::<f64>()).sqrt();
        let w = (wi[2] as f64 / li * wo[2] as f64 / lo).max(0.0);
        for c in 0..3 {
            num += w * (g[c] as f64 - r[c]).powi(2);
            den += w * r[c] * r[c];
        }
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    }
}

/// Materials of one capacity (const M) at every latent point.
enum Materials<'a> {
    M4(Vec<Material<'a, 4>>),
    M8(Vec<Material<'a, 8>>),
    M16(Vec<Material<'a, 16>>),
    M32(Vec<Material<'a, 32>>),
    M64(Vec<Material<'a, 64>>),
    All(Vec<Material<'a, ALL_ROWS>>),
    Baked(Vec<BakedMaterial<'a>>),
}

fn make<'a, const M: usize>(
    model: &Model<'a>,
    latents: &[Vec<f64>],
    options: MaterialOptions,
    scratch: &mut [f64],
) -> Result<Vec<Material<'a, M>>, gp_core::Error> {
    latents
        .iter()
        .map(|x| Material::new_with_scratch(model, x, options, scratch))
        .collect()
}

/// Runs every lookup of one material over the pairs into `out`; returns the elapsed seconds.
fn run(
    eval: impl Fn([f32; 3], [f32; 3]) -> [f32; 3],
    pairs: &[([f32; 3], [f32; 3])],
    out: &mut [[f32; 3]],
) -> f64 {
    let start = Instant::now();
    for (o, &(wi, wo)) in out.iter_mut().zip(pairs) {
        *o = eval(black_box(wi), black_box(wo));
    }
    black_box(&out);
    start.elapsed().as_secs_f64()
}

impl Materials<'_> {
    /// Evaluates material `l` at every pair; returns the seconds it took.
    fn eval_all(&self, l: usize, pairs: &[([f32; 3], [f32; 3])], out: &mut [[f32; 3]]) -> f64 {
        match self {
            Materials::M4(m) => run(|a, b| m[l].eval(a, b), pairs, out),
            Materials::M8(m) => run(|a, b| m[l].eval(a, b), pairs, out),
            Materials::M16(m) => run(|a, b| m[l].eval(a, b), pairs, out),
            Materials::M32(m) => run(|a, b| m[l].eval(a, b), pairs, out),
            Materials::M64(m) => run(|a, b| m[l].eval(a, b), pairs, out),
            Materials::All(m) => run(|a, b| m[l].eval(a, b), pairs, out),
            Materials::Baked(m) => run(|a, b| m[l].eval(a, b), pairs, out),
        }
    }

    fn rows(&self, l: usize, n: usize) -> usize {
        match self {
            Materials::M4(m) => m[l].rows().len(),
            Materials::M8(m) => m[l].rows().len(),
            Materials::M16(m) => m[l].rows().len(),
            Materials::M32(m) => m[l].rows().len(),
            Materials::M64(m) => m[l].rows().len(),
            Materials::All(m) => m[l].rows().len(),
            Materials::Baked(_) => n,
        }
    }
}

/// The median (NaN for no values).
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        k if k % 2 == 1 => v[k / 2],
        k => 0.5 * (v[k / 2 - 1] + v[k / 2]),
    }
}

/// Baked tables of one model at every latent point (f32 values, one Vec per point).
fn bake_all(
    model: &Model<'_>,
    latents: &[Vec<f64>],
    scratch: &mut [f64],
) -> Result<Vec<Vec<f32>>, gp_core::Error> {
    let options = MaterialOptions {
        capacity: ALL_ROWS,
        threshold: 0.0,
        ..Default::default()
    };
    latents
        .iter()
        .map(|x| {
            let m: Material<'_, ALL_ROWS> = Material::new_with_scratch(model, x, options, scratch)?;
            let mut values = vec![0.0f32; m.baked_len()];
            m.bake(&mut values)?;
            Ok(values)
        })
        .collect()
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
    let shape = base.shape();
    let pairs = direction_pairs(options.pairs.max(1), options.seed);
    let latents = latent_points(base, options.latents.max(1), options.seed);
    let mut scratch = vec![0.0; n];
    let interps = [Interpolation::Nearest, Interpolation::Trilinear];
    progress("reference (f64, all rows)");
    let references: Vec<Vec<Vec<[f64; 3]>>> = interps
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
    let merl = gp_core::MerlTable::new(shape, [1.0; 3], &merl_values)?;

    let mut settings: Vec<(Setting, Materials<'_>)> = Vec::new();
    for (model, tables) in models.iter().zip(&baked) {
        let precision = model.precision();
        for &interpolation in &interps {
            // Capacities at or above N all keep every row: measure them once, as "N".
            let capacities = CAPACITIES.iter().filter(|&&m| m == 0 || m < n);
            for &capacity in capacities {
                // Threshold 0: the capacity alone decides which rows are kept.
                let options = MaterialOptions {
                    capacity: if capacity == 0 { ALL_ROWS } else { capacity },
                    interpolation,
                    threshold: 0.0,
                    ..Default::default()
                };
                let s = &mut scratch;
                let materials = match capacity {
                    4 => Materials::M4(make(model, &latents, options, s)?),
                    8 => Materials::M8(make(model, &latents, options, s)?),
                    16 => Materials::M16(make(model, &latents, options, s)?),
                    32 => Materials::M32(make(model, &latents, options, s)?),
                    64 => Materials::M64(make(model, &latents, options, s)?),
                    _ => Materials::All(make(model, &latents, options, s)?),
                };
                let capacity = if capacity == 0 {
                    n.min(ALL_ROWS)
                } else {
                    capacity
                };
                settings.push((
                    Setting {
                        precision,
                        capacity: Some(capacity),
                        interpolation,
                    },
                    materials,
                ));
            }
            let tables = tables
                .iter()
                .map(|t| BakedMaterial::new(shape, t, interpolation))
                .collect::<Result<Vec<_>, _>>()?;
            settings.push((
                Setting {
                    precision,
                    capacity: None,
                    interpolation,
                },
                Materials::Baked(tables),
            ));
        }
    }

    // Errors (untimed).
    let mut out = vec![[0.0f32; 3]; pairs.len()];
    let mut errors = Vec::new();
    for (setting, materials) in &settings {
        progress(&setting.label(n));
        let k = interps
            .iter()
            .position(|i| *i == setting.interpolation)
            .unwrap_or(0);
        let e: Vec<f64> = (0..latents.len())
            .map(|l| {
                materials.eval_all(l, &pairs, &mut out);
                cosine_weighted_error(&pairs, &out, &references[k][l])
            })
            .collect();
        let rows = (0..latents.len())
            .map(|l| materials.rows(l, n) as f64)
            .sum::<f64>()
            / latents.len() as f64;
        errors.push((e, rows));
    }

    // Timing rounds: the baseline, then every setting, each over all latent points and pairs.
    progress("timing");
    let lookups = (pairs.len() * latents.len()) as f64;
    let mut baseline = Vec::new();
    let mut times = vec![Vec::new(); settings.len()];
    let mut ratios = vec![Vec::new(); settings.len()];
    for _ in 0..options.rounds.max(1) {
        let mut t0 = 0.0;
        for _ in &latents {
            t0 += run(
                |a, b| {
                    let v = merl.eval(a.map(f64::from), b.map(f64::from), Interpolation::Nearest);
                    v.map(|x| x as f32)
                },
                &pairs,
                &mut out,
            );
        }
        baseline.push(t0 / lookups * 1e9);
        for (k, (_, materials)) in settings.iter().enumerate() {
            let t: f64 = (0..latents.len())
                .map(|l| materials.eval_all(l, &pairs, &mut out))
                .sum();
            times[k].push(t / lookups * 1e9);
            ratios[k].push(t / t0);
        }
    }

    // Material creation and model open.
    let mut creation = Vec::new();
    let mut opening = Vec::new();
    for _ in 0..options.rounds.max(1) {
        let start = Instant::now();
        let m: Material<'_, 32> = Material::new_with_scratch(
            base,
            &latents[0],
            MaterialOptions::default(),
            &mut scratch,
        )?;
        black_box(&m);
        creation.push(start.elapsed().as_secs_f64() * 1e6);
        let start = Instant::now();
        black_box(Model::from_bytes(base.bytes())?);
        opening.push(start.elapsed().as_secs_f64() * 1e3);
    }

    let results = settings
        .iter()
        .zip(errors)
        .zip(times.into_iter().zip(ratios))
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
        baseline_ns: median(baseline),
        material_new_us: median(creation),
        bake_ms: bake_times[0] * 1e3,
        open_ms: median(opening),
        settings: results,
    })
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
