//! Pre-rendered images as attachments, the paper's "anything linear in the data": render every
//! training material once ([`training_images`]), attach the stack (`gp-train attach`), and any
//! point's image is then the attachment interpolated with the material's weights instead of a
//! render. Direct lighting is linear in the BRDF, so in the linear data space, without clamping
//! negative values, the interpolated image is the direct render of the material there, to
//! rounding; [`compare_attachment`] measures that, and [`comparison_strip`] shows the pair and
//! their difference.
//!
//! Images are linear radiance (before tone mapping), `[pixel · 3 + channel]`, rows top first.

use gp_core::EXACT_CAPACITY;
use gp_core::{Material, MaterialOptions, Model};

use crate::error::{Error, Result};
use crate::picture::render::{render, tone_map, View};

fn material<'a>(
    model: &Model<'a>,
    latent: &[f64],
    options: MaterialOptions,
) -> Result<Material<'a, EXACT_CAPACITY>> {
    let mut scratch = vec![0.0; model.material_count()];
    Material::new_with_scratch(model, latent, options, &mut scratch)
        .map_err(|e| Error::InvalidArgument(format!("latent point: {e}")))
}

/// Every training material's image at its own latent point (where the material is the training
/// row itself), N × (size² · 3), in the model's material order: the stack to attach.
pub fn training_images(
    view: &View,
    model: &Model<'_>,
    options: MaterialOptions,
) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for i in 0..model.material_count() {
        let x: Vec<f64> = (0..model.latent_dim())
            .map(|k| model.latent(i, k))
            .collect();
        let m = material(model, &x, options)?;
        out.extend(render(view, &m).into_iter().flatten());
    }
    Ok(out)
}

/// A direct render and the interpolated image attachment at one latent point.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageComparison {
    /// The material rendered (linear radiance).
    pub direct: Vec<[f64; 3]>,
    /// The attachment at the material's weights.
    pub interpolated: Vec<[f64; 3]>,
    /// ‖interpolated − direct‖ / ‖direct‖ over all pixels and channels.
    pub relative_rmse: f64,
}

/// Renders the material at `latent` with `options` (unclamped, for the identity) and reads image
/// attachment `name` there; the attachment must hold `view.size² · 3` values.
pub fn compare_attachment(
    view: &View,
    model: &Model<'_>,
    latent: &[f64],
    name: &str,
    options: MaterialOptions,
) -> Result<ImageComparison> {
    let a = model.attachment_index(name).ok_or_else(|| {
        Error::InvalidArgument(format!("the model has no attachment named {name:?}"))
    })?;
    let pixels = view.size * view.size;
    if model.attachment_len(a) != 3 * pixels {
        return Err(Error::InvalidArgument(format!(
            "attachment {name:?} holds {} values, not a {}x{} RGB image ({})",
            model.attachment_len(a),
            view.size,
            view.size,
            3 * pixels
        )));
    }
    let m = material(model, latent, options)?;
    let direct = render(view, &m);
    let mut values = vec![0.0f32; 3 * pixels];
    m.attachment(a, &mut values)
        .map_err(|e| Error::InvalidArgument(format!("attachment {name:?}: {e}")))?;
    let interpolated: Vec<[f64; 3]> = values
        .chunks_exact(3)
        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        .collect();
    let (mut num, mut den) = (0.0, 0.0);
    for (d, i) in direct.iter().zip(&interpolated) {
        for c in 0..3 {
            num += (i[c] - d[c]).powi(2);
            den += d[c] * d[c];
        }
    }
    Ok(ImageComparison {
        direct,
        interpolated,
        relative_rmse: (num / den.max(f64::MIN_POSITIVE)).sqrt(),
    })
}

/// The direct render, the interpolated image and |difference| × `gain`, tone-mapped side by
/// side: 8-bit RGB, `3 · size` wide.
pub fn comparison_strip(c: &ImageComparison, size: usize, gain: f64) -> Vec<u8> {
    let difference: Vec<[f64; 3]> = c
        .direct
        .iter()
        .zip(&c.interpolated)
        .map(|(d, i)| [0, 1, 2].map(|k| gain * (i[k] - d[k]).abs()))
        .collect();
    let panels = [
        tone_map(&c.direct),
        tone_map(&c.interpolated),
        tone_map(&difference),
    ];
    let mut out = Vec::with_capacity(9 * size * size);
    for y in 0..size {
        for p in &panels {
            out.extend_from_slice(&p[3 * y * size..3 * (y + 1) * size]);
        }
    }
    out
}
