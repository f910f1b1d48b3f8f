//! `gp-train import-nbrdf`: tabulates NBRDF networks into MERL files.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use gp_core::TableShape;

use crate::cli::args::resolution_arg;
use crate::cli::synth::report_tables;
use crate::error::Result;
use crate::progress::Progress;

/// `gp-train import-nbrdf`.
#[derive(clap::Args)]
pub struct Args {
    /// Folder of .npy weights (e.g. ../shared/data/merl-nbrdf).
    #[arg(long)]
    pub npy: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// full (90x90x180), half, quarter, or THxTDxPD.
    #[arg(long, default_value = "full", value_parser = resolution_arg)]
    pub resolution: TableShape,
}

/// Runs `gp-train import-nbrdf`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    import_nbrdf(&a.npy, &a.out, a.resolution, progress, out).map(drop)
}

/// Tabulates every NBRDF network in `npy_dir` into `out_dir`; returns the tables' paths.
pub fn import_nbrdf(
    npy_dir: &Path,
    out_dir: &Path,
    shape: TableShape,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<Vec<PathBuf>> {
    let started = Instant::now();
    let paths = crate::brdf::nbrdf::import_dir(npy_dir, out_dir, shape, progress)?;
    report_tables(
        out,
        "tabulated NBRDF networks",
        &paths,
        shape,
        out_dir,
        started,
    )?;
    Ok(paths)
}
