//! `gp-train bake`: the material at a latent point written as a MERL `.binary`.

use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::MaterialOptions;
use gp_core::EXACT_CAPACITY;

use crate::cli::args::parse_latent;
use crate::cli::output::report;
use crate::error::{Error, Result};
use crate::io::merl::MerlFile;
use crate::model_file::open::with_material;

/// `gp-train bake`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Latent point, comma-separated.
    #[arg(long, allow_hyphen_values = true)]
    pub latent: String,
    /// Output .binary file.
    #[arg(long)]
    pub out: PathBuf,
    /// Most model rows to keep.
    #[arg(long, default_value_t = 256)]
    pub capacity: usize,
}

/// Runs `gp-train bake`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    bake(&a.model, &a.latent, &a.out, a.capacity, out)
}

/// Bakes the material at `latent` (comma-separated) of the model at `path`, keeping at most
/// `capacity` rows, into the MERL file `out_path`.
pub fn bake(
    path: &Path,
    latent: &str,
    out_path: &Path,
    capacity: usize,
    out: &mut dyn Write,
) -> Result<()> {
    if !(1..=EXACT_CAPACITY).contains(&capacity) {
        return Err(Error::InvalidArgument(format!(
            "--capacity {capacity} is not in 1..={EXACT_CAPACITY}"
        )));
    }
    let options = MaterialOptions {
        capacity,
        ..Default::default()
    };
    with_material(path, &parse_latent(latent)?, options, |m| {
        MerlFile::baked(m, &path.display().to_string())?.write(out_path)?;
        report(
            out,
            format_args!(
                "baked {} rows (dropped weight {:.3e}, error bound {:.3e} sr^-1) to {}\n",
                m.rows().len(),
                m.dropped_mass(),
                m.error_bound_max(),
                out_path.display()
            ),
        )
    })
}
