//! `gp-train map`: the latent map of a model as PNG.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::output::report;
use crate::error::{Error, Result};
use crate::model_file::open::with_model;
use crate::picture::latent_map::{draw, LatentMap, MapOptions};

/// `gp-train map`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Grid spheres per axis (1..=32).
    #[arg(long, default_value_t = 7)]
    pub grid: usize,
    /// Pixel size of a grid cell (16..=512).
    #[arg(long, default_value_t = 56)]
    pub cell: usize,
}

/// Runs `gp-train map`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    let options = MapOptions {
        grid: a.grid,
        cell: a.cell,
    };
    map(&a.model, options, &a.out, out).map(drop)
}

/// Draws the latent map of the model at `model_path` to the PNG `out_path`.
pub fn map(
    model_path: &Path,
    options: MapOptions,
    out_path: &Path,
    out: &mut dyn Write,
) -> Result<LatentMap> {
    if !(1..=32).contains(&options.grid) || !(16..=512).contains(&options.cell) {
        return Err(Error::InvalidArgument(format!(
            "--grid {} must be in 1..=32 and --cell {} in 16..=512",
            options.grid, options.cell
        )));
    }
    with_model(model_path, false, |model| {
        let map = draw(model, options).map_err(|e| Error::core(model_path.display(), e))?;
        map.canvas.write_png(out_path)?;
        report(
            out,
            format_args!(
                "drew the latent map ({} materials, {}x{} grid, {}x{} px) to {}\n",
                model.material_count(),
                options.grid,
                options.grid,
                map.canvas.width,
                map.canvas.height,
                out_path.display()
            ),
        )?;
        Ok(map)
    })
}
