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

use gp_core::EXACT_CAPACITY;
use gp_core::{Interpolation, Material, MaterialOptions, MerlTable, Model, TableBrdf};
use rayon::prelude::*;
use serde::Serialize;

use crate::brdf::albedo::{check_angles, directional_albedo, Quadrature};
use crate::fit::gram::cosine_weight;
use crate::report::probes::point_between;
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
/// largest directional albedo (over channels and [`check_angles`]), measured like the points'.
pub fn measure(
    model: &Model<'_>,
    pairs: &[(usize, usize, f64)],
    input_albedo: &[f64],
) -> Result<Plausibility, gp_core::Error> {
    let (n, dim) = (model.material_count(), model.latent_dim());
    let latent: Vec<f64> = (0..n)
        .flat_map(|i| model.latent_point(i).unwrap_or_default())
        .collect();
    let shape = model.table_shape();
    let bins = shape.bins();
    let cc: Vec<f64> = (0..bins).map(|b| cosine_weight(shape, b)).collect();
    let options = MaterialOptions {
        capacity: EXACT_CAPACITY,
        threshold: 0.0,
        interpolation: Interpolation::Trilinear,
        clamp_negative: false,
    };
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
        let m: Material<'_, EXACT_CAPACITY> =
            Material::new_with_scratch(model, &x, options, &mut scratch)?;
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
        points.push(PointPlausibility {
            from,
            to,
            t,
            negative_values: negative as f64 / values.max(1) as f64,
            negative_energy: if energy > 0.0 {
                neg_energy / energy
            } else {
                0.0
            },
            albedo,
            brightest_contributing,
            endpoints: [input_albedo[from], input_albedo[to]],
            weights,
        });
    }
    let of = |f: &dyn Fn(&PointPlausibility) -> f64| {
        Summary::of(&points.iter().map(f).collect::<Vec<_>>())
    };
    let outside = points
        .iter()
        .filter(|p| {
            let (lo, hi) = (
                p.endpoints[0].min(p.endpoints[1]),
                p.endpoints[0].max(p.endpoints[1]),
            );
            p.albedo < 0.9 * lo || p.albedo > 1.1 * hi
        })
        .count();
    Ok(Plausibility {
        negative_values: of(&|p| p.negative_values),
        negative_energy: of(&|p| p.negative_energy),
        albedo_ratio: of(&|p| p.albedo / p.brightest_contributing.max(1e-12)),
        outside_endpoints: outside as f64 / points.len().max(1) as f64,
        max_albedo: points.iter().map(|p| p.albedo).fold(0.0, f64::max),
        points,
    })
}
