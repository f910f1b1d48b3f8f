//! Leave-one-out errors in image space: what a material designer sees, not what the specular
//! peaks of a table weigh.
//!
//! Each held-out material and its reconstruction are rendered as spheres ([`render`]) under
//! the built-in `sky` ([`sky`]) and the studio lights, and compared by the relative RMSE of the linear
//! radiance over the sphere's pixels and channels. The reconstruction is the model's material
//! with explicit weights ([`Material::from_weights`]), clamped at 0 as a renderer reads it; the
//! input is its own table. Both use nearest-bin lookups.

use std::sync::Arc;

use gp_core::EXACT_CAPACITY;
use gp_core::{Interpolation, Material, MaterialOptions, Model, TableBrdf};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::io::inputs::InputSet;
use crate::io::merl::MerlFile;
use crate::picture::environments::sky;
use crate::picture::render::{render, studio_lights, View};
use crate::progress::Progress;

/// Sphere image size, in pixels.
pub const IMAGE_SIZE: usize = 48;

/// The view every image-space error uses.
pub fn view() -> View {
    View {
        size: IMAGE_SIZE,
        samples: 2,
        lights: studio_lights(),
        environment: Some(Arc::new(sky())),
        environment_samples: 4,
    }
}

/// Sphere images of every input.
pub(super) fn input_images(
    inputs: &InputSet,
    view: &View,
    progress: &Progress,
) -> Result<Vec<Vec<[f64; 3]>>> {
    let bar = progress.bar(inputs.len() as u64, "leave-one-out, input images");
    let out = inputs
        .paths
        .iter()
        .map(|p| {
            let m = MerlFile::read(p)?;
            let image = render(view, &TableBrdf::new(m.table(), Interpolation::Nearest));
            bar.inc(1);
            Ok(image)
        })
        .collect::<Result<Vec<_>>>();
    bar.finish_and_clear();
    out
}

/// Relative RMSE of two linear images over every pixel and channel.
fn image_error(got: &[[f64; 3]], want: &[[f64; 3]]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (g, w) in got.iter().zip(want) {
        for c in 0..3 {
            num += (g[c] - w[c]).powi(2);
            den += w[c] * w[c];
        }
    }
    (num / den.max(f64::MIN_POSITIVE)).sqrt()
}

/// The image-space error of each held-out material j, reconstructed with `weights[j]` (kriging
/// weights over the other materials, in order) from `model` (fitted on all N).
///
/// Without j the mean is `μ₋ⱼ = (N μ − Zⱼ)/(N − 1)`, so the reconstruction
/// `μ₋ⱼ (1 − Σw) + Σ_{i≠j} wᵢ Zᵢ` is the model's material with weight
/// `−(1 − Σw)/(N − 1)` on row j and the mean taking the rest.
pub(super) fn loo_image_errors(
    model: &Model<'_>,
    weights: &[Vec<f64>],
    inputs: &[Vec<[f64; 3]>],
    view: &View,
    progress: &Progress,
) -> Result<Vec<f64>> {
    let n = model.material_count();
    let bar = progress.bar(n as u64, "leave-one-out, images");
    let options = MaterialOptions {
        capacity: EXACT_CAPACITY,
        threshold: 0.0,
        interpolation: Interpolation::Nearest,
        ..MaterialOptions::default()
    };
    let out = (0..n)
        .into_par_iter()
        .map(|j| {
            let w = &weights[j];
            let kept: f64 = w.iter().sum();
            let mut all = vec![0.0; n];
            for (wi, i) in w.iter().zip((0..n).filter(|&i| i != j)) {
                all[i] = *wi;
            }
            all[j] = -(1.0 - kept) / (n - 1) as f64;
            let m: Material<'_, EXACT_CAPACITY> = Material::from_weights(model, &all, options)
                .map_err(|e| Error::core("leave-one-out images", e))?;
            let e = image_error(&render(view, &m), &inputs[j]);
            bar.inc(1);
            Ok(e)
        })
        .collect::<Result<Vec<_>>>();
    bar.finish_and_clear();
    out
}
