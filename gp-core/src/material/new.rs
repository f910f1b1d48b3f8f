//! Making a material: kriging weights at a latent point (or explicit weights), the kept rows,
//! the dropped mass and the error bounds it implies.

use heapless::Vec;

use super::{Material, MaterialOptions, WeightedRow, STACK_SCRATCH};
use crate::error::Error;
use crate::format::Layout;
use crate::kernel::kriging_weights;
use crate::model::rows::{ModelExt, Vectors};
use crate::model::Model;

impl<'a, const M: usize> Material<'a, M> {
    /// A material at `latent` (length = the model's latent dimension, finite).
    pub fn new(model: &Model<'a>, latent: &[f64], options: MaterialOptions) -> Result<Self, Error> {
        let mut scratch = [0.0f64; STACK_SCRATCH];
        Self::new_with_scratch(model, latent, options, &mut scratch)
    }

    /// As [`new`](Self::new), with caller-provided scratch of at least N elements.
    pub fn new_with_scratch(
        model: &Model<'a>,
        latent: &[f64],
        options: MaterialOptions,
        scratch: &mut [f64],
    ) -> Result<Self, Error> {
        options.check()?;
        kriging_weights(model, latent, scratch)?;
        let n = model.material_count();
        Self::from_weights(model, &scratch[..n], options)
    }

    /// A material from explicit weights on the model's N training materials (`weights.len()` =
    /// N, every weight finite): `μ (1 − Σ kept wᵢ) + Σ kept wᵢ Zᵢ` in the model's data space, the
    /// mean taking the rest. [`new`](Self::new) is this with the kriging weights at a latent
    /// point. Use it for materials the latent space does not name, such as a leave-one-out
    /// reconstruction or a mix a user dials in; weights far outside [0, 1] extrapolate and need
    /// not give a plausible BRDF. The options apply as in `new`.
    pub fn from_weights(
        model: &Model<'a>,
        weights: &[f64],
        options: MaterialOptions,
    ) -> Result<Self, Error> {
        options.check()?;
        let n = model.material_count();
        if weights.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: weights.len(),
            });
        }
        if !weights.iter().all(|w| w.is_finite()) {
            return Err(Error::InvalidOption { option: "weights" });
        }
        let limit = options.capacity.min(M);
        let rows = keep_largest::<M>(weights.iter().copied(), limit, options.threshold, |i| {
            model.row_scale(i)
        });
        let mut kept_sum = 0.0;
        for r in &rows {
            kept_sum += r.weight;
        }
        let (mut dropped, mut bound_max, mut bound_rms) = (0.0, 0.0, 0.0);
        for (i, &w) in weights.iter().enumerate() {
            if !rows.iter().any(|r| r.index as usize == i) {
                dropped += libm::fabs(w);
                bound_max += libm::fabs(w) * model.deviation_max(i);
                bound_rms += libm::fabs(w) * model.deviation_norm(i);
            }
        }
        let valid_values = 3.0 * model.header().valid_bins as f64;
        let rms = |sum: f64| {
            if valid_values > 0.0 {
                sum / libm::sqrt(valid_values)
            } else {
                0.0
            }
        };
        let vectors = if model.basis_len() > 0 && !options.use_rows {
            Vectors::Basis
        } else if model.has_rows() {
            Vectors::Rows
        } else {
            return Err(Error::NoRows);
        };
        let mut material = Material {
            model: *model,
            rows,
            vectors,
            components: Vec::new(),
            dense: Vec::new(),
            mean_weight: 1.0 - kept_sum,
            // m̃ = μ (1 − Σ_kept wᵢ) + Σ_kept wᵢ Zᵢ: exactly μ + Σ_kept wᵢ Zcᵢ.
            mean_coefficient: (1.0 - kept_sum) * model.row_scale(n),
            dropped_mass: dropped,
            rows_dropped_mass: dropped,
            error_bound_max: bound_max,
            error_bound_rms: rms(bound_rms),
            options,
        };
        if vectors == Vectors::Basis {
            // c_k = U_kᵀ w for every component: the stored ones are candidates, the others
            // (and the dropped ones) go into the bounds. The basis vectors are centred, so the
            // mean takes weight 1.
            let k_stored = model.basis_len();
            let coefficient = |k: usize| {
                let mut c = 0.0;
                for (i, &w) in weights.iter().enumerate() {
                    c += model.basis_projection(k, i) * w;
                }
                c
            };
            let components = keep_largest::<M>(
                (0..k_stored).map(coefficient),
                limit,
                options.threshold,
                |k| model.basis_scale(k),
            );
            let (mut dropped, mut bound_max, mut square) = (0.0, 0.0, 0.0);
            for k in 0..n {
                if components.iter().any(|r| r.index as usize == k) {
                    continue;
                }
                let c = coefficient(k);
                let s = model.singular_value(k);
                dropped += libm::fabs(c);
                bound_max += libm::fabs(c) * model.component_max(k);
                square += c * c * s * s;
            }
            material.components = components;
            material.mean_coefficient = model.row_scale(n);
            material.dropped_mass = dropped;
            material.error_bound_max = bound_max;
            material.error_bound_rms = rms(libm::sqrt(square));
        }
        // Blending a whole block beats gathering the kept vectors unless few are kept.
        let count = model.vector_count(vectors);
        let kept = material.terms().len();
        if model.layout() == Layout::BinMajor && count <= M && 4 * kept >= count {
            let mut dense: Vec<[f32; 3], M> = Vec::new();
            // Cannot fail: count ≤ M.
            let _ = dense.resize(count, [0.0; 3]);
            for r in material.terms() {
                dense[r.index as usize] = [r.coefficient as f32; 3];
            }
            material.dense = dense;
        }
        Ok(material)
    }
}

/// The `limit` largest |values| above `threshold`, by decreasing magnitude (ties by index), each
/// with its coefficient `value × scale(index)`.
fn keep_largest<const M: usize>(
    values: impl Iterator<Item = f64>,
    limit: usize,
    threshold: f64,
    scale: impl Fn(usize) -> f64,
) -> Vec<WeightedRow, M> {
    let limit = limit.min(M);
    let mut rows: Vec<WeightedRow, M> = Vec::new();
    for (i, w) in values.enumerate() {
        if libm::fabs(w) <= threshold {
            continue;
        }
        let pos = rows
            .iter()
            .position(|r| libm::fabs(r.weight) < libm::fabs(w))
            .unwrap_or(rows.len());
        if pos >= limit {
            continue;
        }
        if rows.len() == limit {
            rows.pop();
        }
        // Cannot fail: the length is below `limit` ≤ M here.
        let _ = rows.insert(
            pos,
            WeightedRow {
                index: i as u32,
                weight: w,
                coefficient: w * scale(i),
            },
        );
    }
    rows
}
