//! Plausibility between materials (`docs/DESIGN.md` §6), measured through gp-core as a renderer
//! sees a model, in the model's own data space: at latent points `x_i + t (x_j − x_i)`,
//! t ∈ [0.25, 0.75], every valid bin's unclamped value (`Material::bin_value`, all rows), and
//! the directional albedo of the material as looked up (clamped, trilinear, as a bake reads).
//!
//! Per point it reports the negative share of values and of cosine-weighted energy
//! `Σ min(ρ,0)² cc / Σ ρ² cc` (cc = cosθi cosθo at each bin's sample angles), the largest
//! directional albedo over channels and outgoing angles, that albedo against the brightest
//! training material with |wᵢ| ≥ 0.05 at the point, and whether it lies within
//! [0.9 × the darker, 1.1 × the brighter] of the two endpoints' albedos.
//!
//! [`plausible_points`] draws such points until enough pass the plausibility rule (albedo ≤ 1,
//! within the endpoints', negative energy ≤ 1 %): the manifold materials the gallery shows.

use gp_core::EXACT_CAPACITY;
use gp_core::{Interpolation, Material, MaterialOptions, MerlTable, Model, TableBrdf};
use rayon::prelude::*;
use serde::Serialize;

use crate::brdf::albedo::{check_angles, directional_albedo, Quadrature};
use crate::error::{Error, Result};
use crate::fit::gram::cosine_weight;
use crate::report::probes::{pairs_between, point_between};
use crate::report::statistics::Summary;

/// |wᵢ| from which a training material counts as contributing at a point.
pub const CONTRIBUTING_WEIGHT: f64 = 0.05;

/// One point between two materials.
#[derive(Clone, Debug, Serialize)]
pub struct PointPlausibility {
    /// The first endpoint (material index).
    pub from: usize,
    /// The second endpoint.
    pub to: usize,
    /// Where between them: x_from + t (x_to − x_from).
    pub t: f64,
    /// Share of negative values over valid bins and channels.
    pub negative_values: f64,
    /// Negative share of the cosine-weighted energy.
    pub negative_energy: f64,
    /// Largest directional albedo (channels, outgoing angles) of the material as looked up.
    pub albedo: f64,
    /// The same for the brightest training material with |wᵢ| ≥ 0.05 here (the brighter endpoint
    /// where none reaches 0.05).
    pub brightest_contributing: f64,
    /// The two endpoints' largest albedos.
    pub endpoints: [f64; 2],
    /// The kriging weights at the point, per training material.
    pub weights: Vec<f64>,
}

/// The plausibility of a model at points between its materials.
#[derive(Clone, Debug, Serialize)]
pub struct Plausibility {
    /// Negative share of values, over the points.
    pub negative_values: Summary,
    /// Negative share of cosine-weighted energy, over the points.
    pub negative_energy: Summary,
    /// albedo / brightest contributing material's albedo, over the points.
    pub albedo_ratio: Summary,
    /// Share of points whose albedo lies outside [0.9 × darker, 1.1 × brighter] endpoint.
    pub outside_endpoints: f64,
    /// The largest albedo at any point.
    pub max_albedo: f64,
    /// Every point.
    pub points: Vec<PointPlausibility>,
}

/// Measures `model` at the points `(i, j, t)`; `input_albedo[i]` is training material i's
/// largest directional albedo (over channels and [`check_angles`]), measured like the points'
/// (from its input file, or as [`material_albedos`] measures the model's own material).
pub fn measure(
    model: &Model<'_>,
    pairs: &[(usize, usize, f64)],
    input_albedo: &[f64],
) -> core::result::Result<Plausibility, gp_core::Error> {
    let points = measure_points(model, pairs, input_albedo)?;
    let of = |f: &dyn Fn(&PointPlausibility) -> f64| {
        Summary::of(&points.iter().map(f).collect::<Vec<_>>())
    };
    let outside = points.iter().filter(|p| !p.within_endpoints()).count();
    Ok(Plausibility {
        negative_values: of(&|p| p.negative_values),
        negative_energy: of(&|p| p.negative_energy),
        albedo_ratio: of(&|p| p.albedo / p.brightest_contributing.max(1e-12)),
        outside_endpoints: outside as f64 / points.len().max(1) as f64,
        max_albedo: points.iter().map(|p| p.albedo).fold(0.0, f64::max),
        points,
    })
}

impl PointPlausibility {
    /// Whether the point's albedo lies within [0.9 × the darker, 1.1 × the brighter] of its
    /// endpoints' albedos (what [`Plausibility::outside_endpoints`] counts the failures of).
    pub fn within_endpoints(&self) -> bool {
        let [a, b] = self.endpoints;
        self.albedo >= 0.9 * a.min(b) && self.albedo <= 1.1 * a.max(b)
    }
}

/// What a material's measurement at one latent point gives: the negative share of values and
/// of cosine-weighted energy, and the largest directional albedo as looked up.
struct Measured {
    negative_values: f64,
    negative_energy: f64,
    albedo: f64,
}

/// The options every measurement uses: every row, unclamped, trilinear.
const MEASURING: MaterialOptions = MaterialOptions {
    capacity: EXACT_CAPACITY,
    threshold: 0.0,
    interpolation: Interpolation::Trilinear,
    clamp_negative: false,
    use_rows: false,
};

/// Measures the model's material at `x`: every valid bin's unclamped value, and the directional
/// albedo of the table those values make (clamped at 0, trilinear, as a bake reads).
fn measure_material(
    model: &Model<'_>,
    x: &[f64],
    cc: &[f64],
    scratch: &mut [f64],
) -> core::result::Result<Measured, gp_core::Error> {
    let shape = model.table_shape();
    let bins = shape.bins();
    let m: Material<'_, EXACT_CAPACITY> = Material::new_with_scratch(model, x, MEASURING, scratch)?;
    // Unclamped values of every bin; the table a renderer reads clamps them (−1: no data).
    let mut table = vec![-1.0f32; 3 * bins];
    let per_bin: Vec<Option<[f64; 3]>> =
        (0..bins).into_par_iter().map(|b| m.bin_value(b)).collect();
    let (mut negative, mut values, mut neg_energy, mut energy) = (0u64, 0u64, 0.0, 0.0);
    for (b, v) in per_bin.iter().enumerate() {
        let Some(rgb) = v else { continue };
        for c in 0..3 {
            values += 1;
            let e = rgb[c] * rgb[c] * cc[b];
            energy += e;
            if rgb[c] < 0.0 {
                negative += 1;
                neg_energy += e;
            }
            table[c * bins + b] = rgb[c].max(0.0) as f32;
        }
    }
    let looked_up = TableBrdf::new(
        MerlTable::new(shape, [1.0; 3], &table)?,
        Interpolation::Trilinear,
    );
    let albedo = check_angles()
        .par_iter()
        .map(|&theta| {
            directional_albedo(&looked_up, theta, Quadrature::STANDARD)
                .into_iter()
                .fold(0.0f64, f64::max)
        })
        .reduce(|| 0.0, f64::max);
    Ok(Measured {
        negative_values: negative as f64 / values.max(1) as f64,
        negative_energy: if energy > 0.0 {
            neg_energy / energy
        } else {
            0.0
        },
        albedo,
    })
}

/// `cos θi cos θo` at each bin's sample angles.
fn cosine_weights(model: &Model<'_>) -> Vec<f64> {
    let shape = model.table_shape();
    (0..shape.bins()).map(|b| cosine_weight(shape, b)).collect()
}

/// Every training material's largest directional albedo (over channels and [`check_angles`]),
/// of the model's own material at its latent point, measured as [`measure`] measures points:
/// the `input_albedo` of a model whose input files are not at hand.
pub fn material_albedos(model: &Model<'_>) -> core::result::Result<Vec<f64>, gp_core::Error> {
    let cc = cosine_weights(model);
    let mut scratch = vec![0.0; model.material_count()];
    (0..model.material_count())
        .map(|i| {
            let x = model.latent_point(i).unwrap_or_default().to_vec();
            Ok(measure_material(model, &x, &cc, &mut scratch)?.albedo)
        })
        .collect()
}

/// [`measure`]'s points, without their summary.
pub fn measure_points(
    model: &Model<'_>,
    pairs: &[(usize, usize, f64)],
    input_albedo: &[f64],
) -> core::result::Result<Vec<PointPlausibility>, gp_core::Error> {
    let (n, dim) = (model.material_count(), model.latent_dim());
    let latent: Vec<f64> = (0..n)
        .flat_map(|i| model.latent_point(i).unwrap_or_default())
        .collect();
    let cc = cosine_weights(model);
    let mut scratch = vec![0.0; n];
    let mut points = Vec::with_capacity(pairs.len());
    for &(from, to, t) in pairs {
        let x = point_between(&latent, dim, from, to, t);
        gp_core::host::kriging_weights(model, &x, &mut scratch)?;
        // Where no material reaches the weight (spread weights at low d), the brighter endpoint.
        let brightest_contributing = scratch
            .iter()
            .zip(input_albedo)
            .filter(|(w, _)| w.abs() >= CONTRIBUTING_WEIGHT)
            .map(|(_, a)| *a)
            .reduce(f64::max)
            .unwrap_or(input_albedo[from].max(input_albedo[to]));
        let weights = scratch.clone();
        let measured = measure_material(model, &x, &cc, &mut scratch)?;
        points.push(PointPlausibility {
            from,
            to,
            t,
            negative_values: measured.negative_values,
            negative_energy: measured.negative_energy,
            albedo: measured.albedo,
            brightest_contributing,
            endpoints: [input_albedo[from], input_albedo[to]],
            weights,
        });
    }
    Ok(points)
}

/// The largest negative share of cosine-weighted energy a plausible point may have.
pub const MAX_NEGATIVE_ENERGY: f64 = 0.01;

/// Candidates drawn per point asked of [`plausible_points`] before it gives up.
pub const CANDIDATES_PER_POINT: usize = 20;

impl PointPlausibility {
    /// The rule a plausible interior point passes: its largest directional albedo is at most 1,
    /// lies within its endpoints' ([`within_endpoints`](Self::within_endpoints)), and at most
    /// [`MAX_NEGATIVE_ENERGY`] of its cosine-weighted energy is negative.
    pub fn is_plausible(&self) -> bool {
        self.albedo <= 1.0 && self.within_endpoints() && self.negative_energy <= MAX_NEGATIVE_ENERGY
    }
}

/// Interior points that pass the plausibility rule, and how many candidates it took.
#[derive(Clone, Debug, Serialize)]
pub struct PlausiblePoints {
    /// The points that pass, in the order drawn.
    pub points: Vec<PointPlausibility>,
    /// Candidates measured to find them.
    pub candidates: usize,
}

/// The first `count` candidates of [`pairs_between`]`(N, ·, seed)` that pass
/// [`PointPlausibility::is_plausible`], `input_albedo` as [`measure`] takes it. At most
/// [`CANDIDATES_PER_POINT`] × `count` candidates are drawn; fewer passing is an error that says
/// how many did. The same model, count and seed give the same points.
pub fn plausible_points(
    model: &Model<'_>,
    count: usize,
    seed: u64,
    input_albedo: &[f64],
) -> Result<PlausiblePoints> {
    let n = model.material_count();
    if n < 2 {
        return Err(Error::InvalidArgument(format!(
            "points between materials need at least 2 materials; the model has {n}"
        )));
    }
    let limit = CANDIDATES_PER_POINT * count.max(1);
    let pairs = pairs_between(n, limit, seed);
    let mut points = Vec::with_capacity(count);
    let mut candidates = 0;
    while points.len() < count && candidates < limit {
        // Measure in chunks (each point is measured in parallel inside); the points kept are the
        // first that pass in the order drawn, whatever the chunks.
        let chunk = (2 * (count - points.len())).max(4).min(limit - candidates);
        let batch = &pairs[candidates..candidates + chunk];
        candidates += chunk;
        let measured = measure_points(model, batch, input_albedo)
            .map_err(|e| Error::core("plausible points between materials", e))?;
        points.extend(measured.into_iter().filter(PointPlausibility::is_plausible));
    }
    if points.len() < count {
        return Err(Error::Inputs(format!(
            "only {} of {candidates} candidate points between materials are plausible (largest \
             albedo ≤ 1, within [0.9 × darker, 1.1 × brighter] of its endpoints', negative \
             energy ≤ {} %), and {count} are needed",
            points.len(),
            MAX_NEGATIVE_ENERGY * 100.0
        )));
    }
    points.truncate(count);
    Ok(PlausiblePoints { points, candidates })
}
