//! `gp-train render`: a sphere image of a material (a model's, or a MERL file's), as PNG and/or
//! linear radiance; every training material's image, to attach; an image attachment against
//! the direct render.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use gp_core::{Interpolation, MaterialOptions, TableBrdf};

use crate::cli::args::{parse_latent, parse_vec3};
use crate::cli::args::{InterpArg, SamplingArg};
use crate::cli::output::report;
use crate::error::{Error, Result};
use crate::io::atomic::write_bytes_atomically;
use crate::io::merl::MerlFile;
use crate::io::npy::encode_npy_f32;
use crate::model_file::open::{with_material, with_model};
use crate::picture::attached_images::{compare_attachment, comparison_strip, training_images};
use crate::picture::camera::Orbit;
use crate::picture::environments;
use crate::picture::render::{
    render_with, tone_map, write_png, Environment, EnvironmentSampling, Light, View,
};

/// `gp-train render`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file (with --latent, or --all-materials).
    #[arg(long, required_unless_present = "merl", conflicts_with = "merl")]
    pub model: Option<PathBuf>,
    /// Latent point, comma-separated (with --model).
    #[arg(long, allow_hyphen_values = true)]
    pub latent: Option<String>,
    /// MERL .binary file.
    #[arg(long)]
    pub merl: Option<PathBuf>,
    /// Output PNG (with --compare-attachment: the direct render, the interpolated image and
    /// their difference × 1000, side by side).
    #[arg(long, required_unless_present = "npy")]
    pub out: Option<PathBuf>,
    /// Also write the linear radiance (before tone mapping) as an f32 .npy: size × size × 3,
    /// or N × (size · size · 3) with --all-materials, ready for `gp-train attach`.
    #[arg(long)]
    pub npy: Option<PathBuf>,
    /// With --model: render every training material at its own latent point (needs --npy).
    #[arg(long, conflicts_with_all = ["latent", "out", "compare_attachment"], requires = "npy")]
    pub all_materials: bool,
    /// Keep the negative values a model can have between materials (the render is then linear
    /// in the BRDF).
    #[arg(long)]
    pub no_clamp: bool,
    /// With --model and --latent: compare the interpolated image attachment NAME with the
    /// direct, unclamped render there, and print their relative RMSE.
    #[arg(long, value_name = "NAME")]
    pub compare_attachment: Option<String>,
    /// Image width and height.
    #[arg(long, default_value_t = 256)]
    pub size: usize,
    /// Lookup mode.
    #[arg(long, value_enum, default_value = "trilinear")]
    pub interp: InterpArg,
    /// Environment light, added to the lights: a built-in one (sky, dome) or a latitude-longitude
    /// PNG (top row = up).
    #[arg(long, value_name = "sky|dome|FILE.png")]
    pub environment: Option<String>,
    /// A directional light towards x,y,z (world frame: +y up, +z towards the camera), replacing
    /// the studio lights; repeatable.
    #[arg(
        long,
        value_name = "X,Y,Z",
        allow_hyphen_values = true,
        conflicts_with = "no_lights"
    )]
    pub light: Vec<String>,
    /// Irradiance at normal incidence of each --light (the studio key light's by default).
    #[arg(long, value_name = "E", default_value_t = 3.0, requires = "light")]
    pub light_irradiance: f64,
    /// No directional lights: the environment alone.
    #[arg(long)]
    pub no_lights: bool,
    /// Orbit the camera around +y by this many degrees (positive: to the right, towards +x).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub camera_azimuth: f64,
    /// Raise the camera by this many degrees (−89 to 89).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub camera_elevation: f64,
    /// Radiance multiplier of the environment (a PNG's white texel; a built-in's own values).
    #[arg(long, default_value_t = 1.0)]
    pub environment_scale: f64,
    /// Environment directions per axis per sub-pixel (n x n strata).
    #[arg(long, default_value_t = 4)]
    pub environment_samples: usize,
    /// How the environment's directions are drawn: cosine-weighted, or by the material's
    /// importance sampling.
    #[arg(long, value_enum, default_value = "cosine")]
    pub sampling: SamplingArg,
}

/// Runs `gp-train render`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    let source = match (&a.merl, &a.model, &a.latent) {
        (Some(merl), _, _) => RenderSource::Merl(merl),
        (None, Some(model), _) if a.all_materials => RenderSource::TrainingMaterials(model),
        (None, Some(model), Some(latent)) => RenderSource::Model(model, latent),
        _ => {
            return Err(Error::InvalidArgument(
                "--model needs --latent or --all-materials".into(),
            ))
        }
    };
    let lighting = Lighting {
        lights: lights_of(&a.light, a.light_irradiance, a.no_lights)?,
        orbit: Orbit::new(a.camera_azimuth, a.camera_elevation)?,
    };
    let environment = a.environment.map(|source| EnvironmentLight {
        source: EnvironmentSource::parse(&source),
        scale: a.environment_scale,
        samples: a.environment_samples,
        sampling: a.sampling.into(),
    });
    let outputs = RenderOutputs {
        png: a.out.as_deref(),
        npy: a.npy.as_deref(),
        clamp_negative: !a.no_clamp,
        compare_attachment: a.compare_attachment.as_deref(),
    };
    render(
        source,
        &outputs,
        a.size,
        a.interp.into(),
        environment.as_ref(),
        &lighting,
        out,
    )
}

/// `--light`, `--light-irradiance` and `--no-lights` as lights: `None` for the studio lights.
fn lights_of(light: &[String], irradiance: f64, none: bool) -> Result<Option<Vec<Light>>> {
    if none {
        return Ok(Some(Vec::new()));
    }
    if light.is_empty() {
        return Ok(None);
    }
    if !(irradiance.is_finite() && irradiance >= 0.0) {
        return Err(Error::InvalidArgument(format!(
            "--light-irradiance {irradiance} must be finite and non-negative"
        )));
    }
    light
        .iter()
        .map(|text| {
            let v = parse_vec3(text).map_err(|_| {
                Error::InvalidArgument(format!("--light {text:?}: expected three numbers x,y,z"))
            })?;
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if !(l.is_finite() && l > 0.0) {
                return Err(Error::InvalidArgument(format!(
                    "--light {text:?}: the direction must be finite and not zero"
                )));
            }
            Ok(Light {
                direction: v.map(|x| x / l),
                irradiance,
            })
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// The directional lights and the camera of a render.
#[derive(Clone, Debug, Default)]
pub struct Lighting {
    /// The lights (world frame); `None`: the studio lights
    /// ([`studio_lights`](crate::picture::render::studio_lights)).
    pub lights: Option<Vec<Light>>,
    /// The camera: the lights and the environment are turned into its frame.
    pub orbit: Orbit,
}

/// Where an environment comes from: `--environment`'s value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EnvironmentSource {
    /// A built-in one ([`environments::by_name`]).
    Builtin(String),
    /// A latitude–longitude PNG.
    Png(PathBuf),
}

impl EnvironmentSource {
    /// A built-in's name ([`environments::NAMES`]) is that environment; anything else is a PNG's
    /// path (write `./sky` for a file named `sky`).
    pub fn parse(text: &str) -> Self {
        if environments::NAMES.contains(&text) {
            EnvironmentSource::Builtin(text.to_string())
        } else {
            EnvironmentSource::Png(PathBuf::from(text))
        }
    }

    /// The environment, scaled by `scale`.
    pub fn load(&self, scale: f64) -> Result<Environment> {
        match self {
            EnvironmentSource::Png(path) => Environment::read_png(path, scale),
            EnvironmentSource::Builtin(name) => {
                if !scale.is_finite() || scale < 0.0 {
                    return Err(Error::InvalidArgument(format!(
                        "--environment-scale {scale} must be finite and non-negative"
                    )));
                }
                let env = environments::by_name(name).ok_or_else(|| {
                    Error::InvalidArgument(format!("--environment {name:?}: no such built-in"))
                })?;
                Ok(if scale == 1.0 { env } else { env.scaled(scale) })
            }
        }
    }
}

/// Where a render goes and how it reads the material.
#[derive(Clone, Copy, Debug)]
pub struct RenderOutputs<'a> {
    /// The tone-mapped PNG.
    pub png: Option<&'a Path>,
    /// Linear radiance as an f32 .npy.
    pub npy: Option<&'a Path>,
    /// Clamp a model's negative values to 0.
    pub clamp_negative: bool,
    /// Compare this image attachment with the direct render ([`crate::picture::attached_images`]).
    pub compare_attachment: Option<&'a str>,
}

/// What `gp-train render` draws: a model's material or a MERL file.
pub enum RenderSource<'a> {
    /// The material at `latent` of the model at the path.
    Model(&'a Path, &'a str),
    /// A MERL `.binary` file.
    Merl(&'a Path),
    /// Every training material of the model at the path, at its own latent point.
    TrainingMaterials(&'a Path),
}

/// Image-based light for `gp-train render`.
#[derive(Clone, Debug)]
pub struct EnvironmentLight {
    /// A built-in environment or a latitude–longitude PNG.
    pub source: EnvironmentSource,
    /// Radiance multiplier (for a PNG, of its decoded [0, 1] texels).
    pub scale: f64,
    /// Directions per axis per sub-pixel.
    pub samples: usize,
    /// How they are drawn.
    pub sampling: EnvironmentSampling,
}

/// Renders a sphere of `source` to the outputs, lit by `lighting` and `environment`.
pub fn render(
    source: RenderSource<'_>,
    outputs: &RenderOutputs<'_>,
    size: usize,
    interp: Interpolation,
    environment: Option<&EnvironmentLight>,
    lighting: &Lighting,
    out: &mut dyn Write,
) -> Result<()> {
    if !(8..=4096).contains(&size) {
        return Err(Error::InvalidArgument(format!(
            "--size {size} is not in 8..=4096"
        )));
    }
    let mut view = View {
        size,
        ..Default::default()
    };
    if let Some(lights) = &lighting.lights {
        view.lights = lights.clone();
    }
    if !lighting.orbit.is_identity() {
        view.lights = lighting.orbit.lights(&view.lights);
    }
    if let Some(env) = environment {
        if !(1..=64).contains(&env.samples) {
            return Err(Error::InvalidArgument(format!(
                "--environment-samples {} is not in 1..=64",
                env.samples
            )));
        }
        let world = env.source.load(env.scale)?;
        view.environment = Some(Arc::new(lighting.orbit.environment(world)));
        view.environment_samples = env.samples;
    }
    let sampling = environment.map_or(EnvironmentSampling::Cosine, |e| e.sampling);
    let linear = matches!(source, RenderSource::TrainingMaterials(_))
        || outputs.compare_attachment.is_some();
    if linear && sampling == EnvironmentSampling::Importance {
        return Err(Error::InvalidArgument(
            "--all-materials and --compare-attachment sample the environment by cosine (importance sampling is not linear in the BRDF)".into(),
        ));
    }
    let options = MaterialOptions {
        interpolation: interp,
        clamp_negative: outputs.clamp_negative,
        ..Default::default()
    };
    let radiance = match source {
        RenderSource::Merl(path) => {
            let m = MerlFile::read(path)?;
            render_with(&view, &TableBrdf::new(m.table(), interp), sampling)
        }
        RenderSource::TrainingMaterials(path) => {
            let (n, images) = with_model(path, false, |model| {
                let images = training_images(&view, model, options)?;
                Ok((model.material_count(), images))
            })?;
            let npy = outputs.npy.ok_or_else(|| {
                Error::InvalidArgument("--all-materials writes the images to --npy".into())
            })?;
            let values: Vec<f32> = images.iter().map(|v| *v as f32).collect();
            write_bytes_atomically(npy, &encode_npy_f32(&[n, 3 * size * size], &values))?;
            return report(
                out,
                format_args!(
                    "rendered {n} training materials at {size}x{size} to {} ({n} x {} linear radiance)\n",
                    npy.display(),
                    3 * size * size
                ),
            );
        }
        RenderSource::Model(path, latent) => {
            if let Some(name) = outputs.compare_attachment {
                let latent = parse_latent(latent)?;
                let c = with_model(path, false, |model| {
                    compare_attachment(&view, model, &latent, name, options)
                })?;
                if let Some(png) = outputs.png {
                    write_png(png, 3 * size, size, &comparison_strip(&c, size, 1000.0))?;
                }
                report(
                    out,
                    format_args!(
                        "attachment {name:?} against the direct render: relative RMSE {:.3e}\n",
                        c.relative_rmse
                    ),
                )?;
                c.direct
            } else {
                with_material(path, &parse_latent(latent)?, options, |m| {
                    Ok(render_with(&view, m, sampling))
                })?
            }
        }
    };
    if let Some(npy) = outputs.npy {
        let values: Vec<f32> = radiance.iter().flatten().map(|v| *v as f32).collect();
        write_bytes_atomically(npy, &encode_npy_f32(&[size, size, 3], &values))?;
        report(
            out,
            format_args!("wrote {} (linear radiance)\n", npy.display()),
        )?;
    }
    if outputs.compare_attachment.is_some() {
        if let Some(png) = outputs.png {
            return report(out, format_args!("wrote {}\n", png.display()));
        }
        return Ok(());
    }
    if let Some(png) = outputs.png {
        write_png(png, size, size, &tone_map(&radiance))?;
        report(
            out,
            format_args!("rendered {size}x{size} to {}\n", png.display()),
        )?;
    }
    Ok(())
}
