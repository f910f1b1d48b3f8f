//! Sphere renders of a BRDF: what a material designer looks at.
//!
//! An orthographic camera looks down −z at a unit sphere lit by fixed directional lights
//! ([`Light`]); each pixel's radiance is `Σ f(ωo, ωi) cos θi E` in the local shading frame of
//! its surface point, averaged over `samples × samples` stratified sub-pixel positions. Rendering
//! is parallel over rows and returns linear radiance; [`tone_map`] (Reinhard, then sRGB-like
//! gamma) and [`write_png`] turn it into an image. Anything with a BRDF can be rendered: a MERL
//! table, a model's material, an analytic material.
//!
//! An optional [`Environment`] (a latitude–longitude PNG) adds image-based light: each sub-pixel
//! integrates it over the hemisphere with stratified cosine-weighted directions, the strata
//! shifted per sub-pixel by a fixed hash so images stay deterministic while sub-pixels
//! cover different directions.

use std::io::{BufReader, BufWriter};
use std::path::Path;
use std::sync::Arc;

use gp_core::{Brdf, Vec3};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::io::atomic::write_atomically;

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
    /// Image-based light, if any.
    pub environment: Option<Arc<Environment>>,
    /// Environment directions per axis per sub-pixel (`n × n` cosine-weighted strata).
    pub environment_samples: usize,
}

/// Light arriving from every direction, from a latitude–longitude image: row 0 is straight up
/// (+y), the middle column looks away from the camera (−z). 8-bit sRGB pixels are decoded to
/// linear radiance in [0, 1] and multiplied by `scale`. [`rotated`](Environment::rotated) turns
/// it with an orbiting camera.
#[derive(Clone, Debug)]
pub struct Environment {
    width: usize,
    height: usize,
    texels: Vec<[f64; 3]>,
    /// World to render frame (rows: the render frame's axes in world coordinates); `None`: the
    /// identity.
    rotation: Option<[Vec3; 3]>,
}

/// The largest environment image accepted: 8192 × 4096 pixels.
const MAX_ENVIRONMENT_PIXELS: usize = 8192 * 4096;

impl Environment {
    /// The same radiance from every direction (closed-form tests, soft studio light).
    pub fn uniform(radiance: [f64; 3]) -> Self {
        Environment {
            width: 1,
            height: 1,
            texels: vec![radiance],
            rotation: None,
        }
    }

    /// An environment from linear texels, row-major, top row first.
    pub fn from_texels(width: usize, height: usize, texels: Vec<[f64; 3]>) -> Result<Self> {
        if width == 0 || height == 0 || texels.len() != width * height {
            return Err(Error::InvalidArgument(format!(
                "environment of {width}x{height} pixels needs {} texels, got {}",
                width * height,
                texels.len()
            )));
        }
        Ok(Environment {
            width,
            height,
            texels,
            rotation: None,
        })
    }

    /// Texels per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The linear texels, row-major, top row (+y) first.
    pub fn texels(&self) -> &[[f64; 3]] {
        &self.texels
    }

    /// The same environment with every texel multiplied by `scale`.
    pub fn scaled(mut self, scale: f64) -> Self {
        for t in &mut self.texels {
            *t = t.map(|v| v * scale);
        }
        self
    }

    /// The same environment seen in a rotated frame: `world_to_render`'s rows are the render
    /// frame's axes in world coordinates, and [`radiance`](Self::radiance) of a render-frame
    /// direction w reads the texel of the world direction `world_to_renderᵀ · w`.
    pub fn rotated(mut self, world_to_render: [Vec3; 3]) -> Self {
        self.rotation = Some(world_to_render);
        self
    }

    /// An environment of `width × height` texels whose radiance is `f(elevation, azimuth)` at
    /// each texel's centre, in degrees: elevation 90 at the top row, azimuth 0 to 360 from the
    /// left edge.
    pub fn from_fn(width: usize, height: usize, f: impl Fn(f64, f64) -> [f64; 3]) -> Result<Self> {
        let texels = (0..width * height)
            .map(|p| {
                let (x, y) = (p % width.max(1), p / width.max(1));
                let elevation = 90.0 - (y as f64 + 0.5) * 180.0 / height as f64;
                let azimuth = (x as f64 + 0.5) * 360.0 / width as f64;
                f(elevation, azimuth)
            })
            .collect();
        Self::from_texels(width, height, texels)
    }

    /// Reads a PNG (any colour type and bit depth), scaled by `scale`.
    pub fn read_png(path: &Path, scale: f64) -> Result<Self> {
        let bad = |what: String| Error::format(path, 0, what);
        if !scale.is_finite() || scale < 0.0 {
            return Err(Error::InvalidArgument(format!(
                "--environment-scale {scale} must be finite and non-negative"
            )));
        }
        let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
        // The limit bounds what the decoder allocates, whatever the header claims.
        let limits = png::Limits {
            bytes: 4 * MAX_ENVIRONMENT_PIXELS,
        };
        let mut decoder = png::Decoder::new_with_limits(BufReader::new(file), limits);
        decoder.set_transformations(png::Transformations::normalize_to_color8());
        let mut reader = decoder
            .read_info()
            .map_err(|e| bad(format!("not a readable PNG: {e}")))?;
        let (width, height) = reader.info().size();
        let (width, height) = (width as usize, height as usize);
        if width * height > MAX_ENVIRONMENT_PIXELS {
            return Err(bad(format!(
                "environment is {width}x{height}, more than {MAX_ENVIRONMENT_PIXELS} pixels"
            )));
        }
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| bad("image size overflows".into()))?;
        let mut buf = vec![0u8; size];
        let frame = reader
            .next_frame(&mut buf)
            .map_err(|e| bad(format!("PNG data is corrupt: {e}")))?;
        let channels = frame.color_type.samples();
        let decode = |v: u8| (f64::from(v) / 255.0).powf(2.2) * scale;
        let texels = buf[..frame.buffer_size()]
            .chunks_exact(frame.line_size)
            .flat_map(|line| {
                line[..width * channels]
                    .chunks_exact(channels)
                    .map(|p| match channels {
                        1 | 2 => [decode(p[0]); 3],
                        _ => [decode(p[0]), decode(p[1]), decode(p[2])],
                    })
            })
            .collect();
        Environment::from_texels(width, height, texels)
    }

    /// Radiance arriving from direction `w` (unit; the render frame, which is the world frame
    /// unless [`rotated`](Self::rotated)), nearest texel.
    pub fn radiance(&self, w: Vec3) -> [f64; 3] {
        let w = match &self.rotation {
            Some(r) => [0, 1, 2].map(|k| r[0][k] * w[0] + r[1][k] * w[1] + r[2][k] * w[2]),
            None => w,
        };
        let theta = w[1].clamp(-1.0, 1.0).acos();
        let phi = w[0].atan2(-w[2]);
        let u = (phi / std::f64::consts::TAU + 0.5) * self.width as f64;
        let v = theta / std::f64::consts::PI * self.height as f64;
        let x = (u.max(0.0) as usize).min(self.width - 1);
        let y = (v.max(0.0) as usize).min(self.height - 1);
        self.texels[y * self.width + x]
    }
}

impl Default for View {
    fn default() -> Self {
        View {
            size: 256,
            samples: 3,
            lights: studio_lights(),
            environment: None,
            environment_samples: 4,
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

/// How environment light is integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EnvironmentSampling {
    /// Stratified cosine-weighted directions (the default: needs nothing from the BRDF).
    #[default]
    Cosine,
    /// The BRDF's own importance sampling ([`gp_core::Sampler`], built once per render), with the
    /// same strata: what a path tracer calling `gpb_material_sample` does.
    Importance,
}

/// Linear RGB radiance of every pixel (row-major, top row first) for `brdf(ωo, ωi)` in the
/// local frame (z = normal). Off-sphere pixels are 0. The environment is integrated with
/// cosine-weighted directions ([`render_with`] chooses).
pub fn render<B: Brdf + Sync + ?Sized>(view: &View, brdf: &B) -> Vec<[f64; 3]> {
    render_with(view, brdf, EnvironmentSampling::Cosine)
}

/// [`render`] with the environment integrated by `sampling`.
pub fn render_with<B: Brdf + Sync + ?Sized>(
    view: &View,
    brdf: &B,
    sampling: EnvironmentSampling,
) -> Vec<[f64; 3]> {
    let options = gp_core::SamplerOptions::default();
    let importance = sampling == EnvironmentSampling::Importance && view.environment.is_some();
    let mut storage = vec![0.0f32; if importance { options.storage_len() } else { 0 }];
    let sampler = if importance {
        gp_core::Sampler::build(brdf, options, &mut storage).ok()
    } else {
        None
    };
    let sampler = sampler.as_ref();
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
                            if let Some(env) = &view.environment {
                                let e = integrate_environment(
                                    env,
                                    view.environment_samples,
                                    [t, b, n],
                                    wo,
                                    stratum_shift(x, y, sx, sy),
                                    brdf,
                                    sampler,
                                );
                                for c in 0..3 {
                                    sum[c] += e[c];
                                }
                            }
                            for light in &view.lights {
                                let wi = local(light.direction);
                                if wi[2] <= 0.0 {
                                    continue;
                                }
                                let f = brdf.eval_f64(wo, wi);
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

/// A fixed pseudo-random shift in [0, 1)² per sub-pixel (SplitMix64 of its coordinates).
fn stratum_shift(x: usize, y: usize, sx: usize, sy: usize) -> (f64, f64) {
    let mut r = crate::random::SplitMix64::new(
        ((x as u64) << 32) ^ y as u64,
        ((sx as u64) << 16) ^ sy as u64,
    );
    (r.unit(), r.unit())
}

/// `∫ f(ωo, ωi) L(ωi) cos θi dωi` by `n × n` stratified directions: cosine-weighted without a
/// sampler (with the pdf cos θi / π, each direction contributes `π f L / n²`), else the
/// sampler's, each contributing `weight · L / n²`.
#[allow(clippy::too_many_arguments)]
fn integrate_environment(
    env: &Environment,
    n: usize,
    frame: [Vec3; 3],
    wo: Vec3,
    shift: (f64, f64),
    brdf: &(impl Brdf + Sync + ?Sized),
    sampler: Option<&gp_core::Sampler<'_>>,
) -> [f64; 3] {
    let n = n.max(1);
    let mut sum = [0.0; 3];
    let to_world = |wi: Vec3| {
        [
            frame[0][0] * wi[0] + frame[1][0] * wi[1] + frame[2][0] * wi[2],
            frame[0][1] * wi[0] + frame[1][1] * wi[1] + frame[2][1] * wi[2],
            frame[0][2] * wi[0] + frame[1][2] * wi[1] + frame[2][2] * wi[2],
        ]
    };
    if let Some(sampler) = sampler {
        let wo32 = wo.map(|v| v as f32);
        for i in 0..n {
            for j in 0..n {
                let u = [
                    ((i as f64 + shift.0) / n as f64).fract() as f32,
                    ((j as f64 + shift.1) / n as f64).fract() as f32,
                ];
                let s = sampler.sample(brdf, wo32, u);
                if s.pdf > 0.0 {
                    let l = env.radiance(to_world(s.wi.map(f64::from)));
                    for ch in 0..3 {
                        sum[ch] += s.weight[ch] as f64 * l[ch];
                    }
                }
            }
        }
        return sum.map(|v| v / (n * n) as f64);
    }
    for i in 0..n {
        for j in 0..n {
            let r = ((i as f64 + shift.0) / n as f64).fract();
            let phi = ((j as f64 + shift.1) / n as f64).fract() * std::f64::consts::TAU;
            let (s, c) = phi.sin_cos();
            let wi = [r.sqrt() * c, r.sqrt() * s, (1.0 - r).max(0.0).sqrt()];
            if wi[2] <= 0.0 {
                continue;
            }
            let l = env.radiance(to_world(wi));
            let f = brdf.eval_f64(wo, wi);
            for ch in 0..3 {
                sum[ch] += f[ch] * l[ch];
            }
        }
    }
    let k = std::f64::consts::PI / (n * n) as f64;
    sum.map(|v| v * k)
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
    check_image(width, height, rgb)?;
    write_atomically(path, |out| {
        encode_png_to(BufWriter::new(out), width, height, rgb)
    })
}

/// The PNG file [`write_png`] writes, in memory (what the explorer serves).
pub fn encode_png(width: usize, height: usize, rgb: &[u8]) -> Result<Vec<u8>> {
    check_image(width, height, rgb)?;
    let mut bytes = Vec::new();
    encode_png_to(&mut bytes, width, height, rgb)
        .map_err(|e| Error::InvalidArgument(e.to_string()))?;
    Ok(bytes)
}

fn check_image(width: usize, height: usize, rgb: &[u8]) -> Result<()> {
    if rgb.len() != width * height * 3 {
        return Err(Error::InvalidArgument(format!(
            "image is {width}x{height} but holds {} bytes",
            rgb.len()
        )));
    }
    Ok(())
}

fn encode_png_to(
    out: impl std::io::Write,
    width: usize,
    height: usize,
    rgb: &[u8],
) -> std::io::Result<()> {
    let mut encoder = png::Encoder::new(out, width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(rgb)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

/// Renders the model's material at `latent` (every row up to
/// [`gp_core::EXACT_CAPACITY`], trilinear lookups: what the map and the path show).
/// `scratch` holds N f64 (one per material) so no allocation depends on N inside the material.
pub fn render_latent(
    view: &View,
    model: &gp_core::Model<'_>,
    latent: &[f64],
    scratch: &mut [f64],
) -> core::result::Result<Vec<[f64; 3]>, gp_core::Error> {
    let options = gp_core::MaterialOptions {
        interpolation: gp_core::Interpolation::Trilinear,
        ..Default::default()
    };
    let m: gp_core::Material<'_, { gp_core::EXACT_CAPACITY }> =
        gp_core::Material::new_with_scratch(model, latent, options, scratch)?;
    Ok(render(view, &m))
}
