//! `gp-train eval`: the BRDF of a model's material or of a MERL file at one direction pair.

use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::{Brdf, Interpolation, MaterialOptions, TableBrdf, Vec3};

use crate::cli::args::parse_latent;
use crate::cli::args::{vec3_arg, InterpArg};
use crate::cli::output::report;
use crate::error::Result;
use crate::io::merl::MerlFile;
use crate::model_file::open::with_material;

/// `gp-train eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file (with --latent).
    #[arg(required_unless_present = "merl", conflicts_with = "merl")]
    pub model: Option<PathBuf>,
    /// Latent point, comma-separated (with MODEL).
    #[arg(long, allow_hyphen_values = true, requires = "model")]
    pub latent: Option<String>,
    /// MERL .binary file.
    #[arg(long)]
    pub merl: Option<PathBuf>,
    /// Direction towards the light, x,y,z in the local frame (z = normal).
    #[arg(long, value_parser = vec3_arg, allow_hyphen_values = true)]
    pub wi: Vec3,
    /// Direction towards the viewer, x,y,z.
    #[arg(long, value_parser = vec3_arg, allow_hyphen_values = true)]
    pub wo: Vec3,
    /// Lookup mode.
    #[arg(long, value_enum, default_value = "nearest")]
    pub interp: InterpArg,
}

/// Runs `gp-train eval`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    let interp = a.interp.into();
    match (a.merl, a.model) {
        (Some(merl), _) => eval_merl(&merl, a.wo, a.wi, interp, out).map(drop),
        (None, model) => eval_model(
            &model.unwrap_or_default(),
            a.latent.as_deref().unwrap_or(""),
            a.wo,
            a.wi,
            interp,
            out,
        )
        .map(drop),
    }
}

/// Describes a MERL file as read: shape, extension flag, missing bins.
pub fn describe_merl(path: &Path, m: &MerlFile) -> String {
    let s = m.shape;
    let kind = if m.is_standard() {
        "standard MERL".to_string()
    } else {
        "reduced-resolution (gpbrdf extension, not readable by the MERL reference code)".to_string()
    };
    format!(
        "{}: {}x{}x{} {kind}, {} of {} bins missing",
        path.display(),
        s.theta_h,
        s.theta_d,
        s.phi_d,
        m.missing_bins(),
        s.bins()
    )
}

/// The BRDF of a MERL file at one direction pair, ωo (towards the viewer) first.
pub fn eval_merl(
    path: &Path,
    wo: Vec3,
    wi: Vec3,
    interp: Interpolation,
    out: &mut dyn Write,
) -> Result<[f64; 3]> {
    let m = MerlFile::read(path)?;
    if !m.is_standard() {
        eprintln!("note: {}", describe_merl(path, &m));
    }
    let rgb = TableBrdf::new(m.table(), interp).eval_f64(wo, wi);
    report(
        out,
        format_args!("{:.9e} {:.9e} {:.9e}\n", rgb[0], rgb[1], rgb[2]),
    )?;
    Ok(rgb)
}

/// The BRDF of the material at a latent point (comma-separated) at one direction pair, ωo
/// (towards the viewer) first.
pub fn eval_model(
    path: &Path,
    latent: &str,
    wo: Vec3,
    wi: Vec3,
    interp: Interpolation,
    out: &mut dyn Write,
) -> Result<[f32; 3]> {
    let options = MaterialOptions {
        interpolation: interp,
        ..Default::default()
    };
    let rgb = with_material(path, &parse_latent(latent)?, options, |m| {
        Ok(m.eval(wo.map(|v| v as f32), wi.map(|v| v as f32)))
    })?;
    report(
        out,
        format_args!("{:.9e} {:.9e} {:.9e}\n", rgb[0], rgb[1], rgb[2]),
    )?;
    Ok(rgb)
}
