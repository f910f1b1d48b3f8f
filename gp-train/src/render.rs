//! Sphere renders of a BRDF: what a material designer looks at.
//!
//! An orthographic camera looks down −z at a unit sphere lit by fixed directional lights
//! ([`Light`]); each pixel's radiance is `Σ f(ωi, ωo) cos θi E` in the local shading frame of
//! its surface point, averaged over `samples × samples` stratified sub-pixel positions. Rendering
//! is parallel over rows and returns linear radiance; [`tone_map`] (Reinhard, then sRGB-like
//! gamma) and [`write_png`] turn it into an image. Anything with a BRDF can be rendered: a MERL
//! table, a model's material, an analytic material.

use std::io::BufWriter;
use std::path::Path;

use gp_core::Vec3;
use rayon::prelude::*;

use crate::atomic::write_atomically;
use crate::error::{Error, Result};

/// A directional light.
#[derive(Clone, Copy, Debug)]
pub struct Light {
    /// Unit direction towards the light (world frame: +z towards the camera).
    pub direction: Vec3,
    /// Irradiance at normal incidence.
    pub irradiance: f64,
}

/// The default lights: a key light above left, a fill light at the right.
pub fn studio_lights() -> Vec<Light> {
    let n = |v: Vec3| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    vec![
        Light {
            direction: n([-0.5, 0.6, 0.8]),
            irradiance: 3.0,
        },
        Light {
            direction: n([0.7, 0.2, 0.4]),
            irradiance: 1.0,
        },
    ]
}

/// What to render.
#[derive(Clone, Debug)]
pub struct View {
    /// Image width and height in pixels.
    pub size: usize,
    /// Sub-pixel samples per axis (anti-aliasing).
    pub samples: usize,
    /// The lights.
    pub lights: Vec<Light>,
}

impl Default for View {
    fn default() -> Self {
        View {
            size: 256,
            samples: 3,
            lights: studio_lights(),
        }
    }
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The surface normal seen at image coordinates (u, v) ∈ [−1, 1]², or None off the sphere.
pub fn sphere_normal(u: f64, v: f64) -> Option<Vec3> {
    let r2 = u * u + v * v;
    (r2 < 1.0).then(|| [u, v, (1.0 - r2).sqrt()])
}

/// Image coordinates of sub-sample (sx, sy) of pixel (x, y).
fn pixel_uv(view: &View, x: usize, y: usize, sx: usize, sy: usize) -> (f64, f64) {
    let s = view.samples as f64;
    let px = x as f64 + (sx as f64 + 0.5) / s;
    let py = y as f64 + (sy as f64 + 0.5) / s;
    let size = view.size as f64;
    (px / size * 2.0 - 1.0, 1.0 - py / size * 2.0)
}

/// Linear RGB radiance of every pixel (row-major, top row first) for `brdf(ωi, ωo)` in the
/// local frame (z = normal). Off-sphere pixels are 0.
pub fn render(view: &View, brdf: &(dyn Fn(Vec3, Vec3) -> [f64; 3] + Sync)) -> Vec<[f64; 3]> {
    let camera = [0.0, 0.0, 1.0];
    let rows: Vec<Vec<[f64; 3]>> = (0..view.size)
        .into_par_iter()
        .map(|y| {
            (0..view.size)
                .map(|x| {
                    let mut sum = [0.0; 3];
                    for sy in 0..view.samples {
                        for sx in 0..view.samples {
                            let (u, v) = pixel_uv(view, x, y, sx, sy);
                            let Some(n) = sphere_normal(u, v) else {
                                continue;
                            };
                            // Tangent frame: t ⟂ n, in the plane of n and the world x axis.
                            let t = {
                                let c = cross([0.0, 1.0, 0.0], n);
                                let l = dot(c, c).sqrt();
                                [c[0] / l, c[1] / l, c[2] / l]
                            };
                            let b = cross(n, t);
                            let local = |w: Vec3| [dot(w, t), dot(w, b), dot(w, n)];
                            let wo = local(camera);
                            for light in &view.lights {
                                let wi = local(light.direction);
                                if wi[2] <= 0.0 {
                                    continue;
                                }
                                let f = brdf(wi, wo);
                                for c in 0..3 {
                                    sum[c] += f[c] * wi[2] * light.irradiance;
                                }
                            }
                        }
                    }
                    let k = (view.samples * view.samples) as f64;
                    [sum[0] / k, sum[1] / k, sum[2] / k]
                })
                .collect()
        })
        .collect();
    rows.into_iter().flatten().collect()
}

/// Reinhard tone mapping `x / (1 + x)`, then gamma 1/2.2, to 8-bit RGB.
pub fn tone_map(radiance: &[[f64; 3]]) -> Vec<u8> {
    radiance
        .iter()
        .flat_map(|p| {
            p.iter().map(|&x| {
                let m = if x.is_finite() {
                    x.max(0.0) / (1.0 + x.max(0.0))
                } else {
                    0.0
                };
                (m.powf(1.0 / 2.2) * 255.0).round().clamp(0.0, 255.0) as u8
            })
        })
        .collect()
}

/// Writes 8-bit RGB pixels as a PNG, atomically.
pub fn write_png(path: &Path, width: usize, height: usize, rgb: &[u8]) -> Result<()> {
    if rgb.len() != width * height * 3 {
        return Err(Error::InvalidArgument(format!(
            "image is {width}x{height} but holds {} bytes",
            rgb.len()
        )));
    }
    write_atomically(path, |out| {
        let mut encoder = png::Encoder::new(BufWriter::new(out), width as u32, height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(rgb)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}
