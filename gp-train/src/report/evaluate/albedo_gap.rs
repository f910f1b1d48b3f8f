//! How far the albedo attachment is from the albedo of the interpolated BRDF. The attachment is
//! interpolated linearly, `ā + Σ wᵢ (aᵢ − ā)`; the BRDF is interpolated in the model's data
//! space. In the linear space the two are the same integral (to rounding); in any other space
//! they are not, and this measures the gap at the random points: per point, the largest
//! |attachment − albedo of the material's own unclamped nearest lookups| over angles and
//! channels, relative to that albedo's largest value.

use gp_core::EXACT_CAPACITY;
use gp_core::{Interpolation, Material, MaterialOptions, Model};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model_file::albedo::{albedo_row, ALBEDO};

/// The relative gap at each of `points`.
pub(super) fn albedo_gaps(model: &Model<'_>, points: &[Vec<f64>]) -> Result<Vec<f64>> {
    let a = model
        .attachment_index(ALBEDO)
        .ok_or_else(|| Error::Internal("evaluate's model has no albedo attachment".into()))?;
    let options = MaterialOptions {
        interpolation: Interpolation::Nearest,
        clamp_negative: false,
        threshold: 0.0,
        ..MaterialOptions::default()
    };
    points
        .par_iter()
        .map(|q| {
            let mut scratch = vec![0.0; model.material_count()];
            let m: Material<'_, EXACT_CAPACITY> =
                Material::new_with_scratch(model, q, options, &mut scratch)
                    .map_err(|e| Error::core("evaluate", e))?;
            let mut attached = vec![0.0f32; model.attachment_len(a)];
            m.attachment(a, &mut attached)
                .map_err(|e| Error::core("evaluate", e))?;
            let own = albedo_row(&m);
            let scale = own.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let gap = attached
                .iter()
                .zip(&own)
                .fold(0.0f64, |g, (a, b)| g.max((*a as f64 - b).abs()));
            Ok(gap / scale.max(f64::MIN_POSITIVE))
        })
        .collect()
}
