//! `gp-train render`: a sphere image of a material (a model's, or a MERL file's), as PNG and/or
//! linear radiance; every training material's image, to attach; an image attachment against
//! the direct render.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use gp_core::{Interpolation, MaterialOptions, TableBrdf};

use crate::cli::args::parse_latent;
use crate::cli::args::{InterpArg, SamplingArg};
use crate::cli::output::report;
use crate::error::{Error, Result};
use crate::io::atomic::write_bytes_atomically;
use crate::io::merl::MerlFile;
use crate::io::npy::encode_npy_f32;
use crate::model_file::open::{with_material, with_model};
use crate::picture::attached_images::{compare_attachment, comparison_strip, training_images};
use crate::picture::render::{
    render_with, tone_map, write_png, Environment, EnvironmentSampling, View,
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
    /// Environment light: a latitude-longitude PNG (top row = up), added to the studio lights.
    #[arg(long)]
    pub environment: Option<PathBuf>,
    /// Radiance of a white environment texel.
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
    let environment = a.environment.map(|path| EnvironmentLight {
        path,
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
        out,
    )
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
    /// A latitude–longitude PNG.
    pub path: PathBuf,
    /// Radiance multiplier for its decoded [0, 1] texels.
    pub scale: f64,
    /// Directions per axis per sub-pixel.
    pub samples: usize,
    /// How they are drawn.
    pub sampling: EnvironmentSampling,
}

/// Renders a sphere of `source` to the outputs.
pub fn render(
    source: RenderSource<'_>,
    outputs: &RenderOutputs<'_>,
    size: usize,
    interp: Interpolation,
    environment: Option<&EnvironmentLight>,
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
    if let Some(env) = environment {
        if !(1..=64).contains(&env.samples) {
            return Err(Error::InvalidArgument(format!(
                "--environment-samples {} is not in 1..=64",
                env.samples
            )));
        }
        view.environment = Some(Arc::new(Environment::read_png(&env.path, env.scale)?));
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
