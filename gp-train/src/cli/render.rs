//! `gp-train render`: a sphere image of a material (a model's, or a MERL file's), as PNG.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use gp_core::{Interpolation, MaterialOptions, TableBrdf};

use crate::cli::args::{InterpArg, SamplingArg};
use crate::cli::open::with_material;
use crate::cli::output::report;
use crate::error::{Error, Result};
use crate::io::merl::MerlFile;
use crate::picture::render::{
    render_with, tone_map, write_png, Environment, EnvironmentSampling, View,
};

/// `gp-train render`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file (with --latent).
    #[arg(
        long,
        required_unless_present = "merl",
        conflicts_with = "merl",
        requires = "latent"
    )]
    pub model: Option<PathBuf>,
    /// Latent point, comma-separated (with --model).
    #[arg(long, allow_hyphen_values = true)]
    pub latent: Option<String>,
    /// MERL .binary file.
    #[arg(long)]
    pub merl: Option<PathBuf>,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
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
    let source = match (&a.merl, &a.model) {
        (Some(merl), _) => RenderSource::Merl(merl),
        (None, model) => RenderSource::Model(
            model.as_deref().unwrap_or(Path::new("")),
            a.latent.as_deref().unwrap_or(""),
        ),
    };
    let environment = a.environment.map(|path| EnvironmentLight {
        path,
        scale: a.environment_scale,
        samples: a.environment_samples,
        sampling: a.sampling.into(),
    });
    render(
        source,
        &a.out,
        a.size,
        a.interp.into(),
        environment.as_ref(),
        out,
    )
}

/// What `gp-train render` draws: a model's material or a MERL file.
pub enum RenderSource<'a> {
    /// The material at `latent` of the model at the path.
    Model(&'a Path, &'a str),
    /// A MERL `.binary` file.
    Merl(&'a Path),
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

/// Renders a sphere of `source` to the PNG `out_path`.
pub fn render(
    source: RenderSource<'_>,
    out_path: &Path,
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
    let radiance = match source {
        RenderSource::Merl(path) => {
            let m = MerlFile::read(path)?;
            render_with(&view, &TableBrdf::new(m.table(), interp), sampling)
        }
        RenderSource::Model(path, latent) => {
            let options = MaterialOptions {
                interpolation: interp,
                ..Default::default()
            };
            with_material(path, latent, options, |m| {
                Ok(render_with(&view, m, sampling))
            })?
        }
    };
    write_png(out_path, size, size, &tone_map(&radiance))?;
    report(
        out,
        format_args!("rendered {size}x{size} to {}\n", out_path.display()),
    )
}
