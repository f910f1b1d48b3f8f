//! `gp-train synth`: writes the built-in synthetic database.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use gp_core::TableShape;

use crate::cli::args::resolution_arg;
use crate::cli::output::report;
use crate::error::Result;
use crate::progress::Progress;

/// `gp-train synth`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of materials.
    #[arg(long, default_value_t = 24)]
    pub count: usize,
    /// Seed: the same seed gives the same files.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// full (90x90x180), half, quarter, or THxTDxPD.
    #[arg(long, default_value = "full", value_parser = resolution_arg)]
    pub resolution: TableShape,
}

/// Runs `gp-train synth`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    synth(&a.out, a.count, a.seed, a.resolution, progress, out).map(drop)
}

/// Writes `count` synthetic materials to `out_dir`; returns their paths.
pub fn synth(
    out_dir: &Path,
    count: usize,
    seed: u64,
    shape: TableShape,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<Vec<PathBuf>> {
    let started = Instant::now();
    let paths = crate::synth::write_database(out_dir, count, seed, shape, progress)?;
    report_tables(
        out,
        "synthetic materials (and materials.json)",
        &paths,
        shape,
        out_dir,
        started,
    )?;
    Ok(paths)
}

/// "wrote N <what> (THxTDxPD) to DIR in T s".
pub(crate) fn report_tables(
    out: &mut dyn Write,
    what: &str,
    paths: &[PathBuf],
    shape: TableShape,
    dir: &Path,
    started: Instant,
) -> Result<()> {
    report(
        out,
        format_args!(
            "wrote {} {what} ({}x{}x{}) to {} in {:.1} s\n",
            paths.len(),
            shape.theta_h,
            shape.theta_d,
            shape.phi_d,
            dir.display(),
            started.elapsed().as_secs_f64()
        ),
    )
}
