//! `gp-train convert`: the same model in another precision and/or layout.

use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::host::format::{Layout, Precision};

use crate::cli::args::{LayoutArg, PrecisionArg};
use crate::cli::output::report;
use crate::error::Result;
use crate::model_file::convert::write_converted;
use crate::model_file::open::with_model;

/// `gp-train convert`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Output model.
    #[arg(long)]
    pub out: PathBuf,
    /// Payload precision.
    #[arg(long, value_enum)]
    pub precision: PrecisionArg,
    /// Payload layout.
    #[arg(long, value_enum, default_value = "bin-major")]
    pub layout: LayoutArg,
}

/// Runs `gp-train convert`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    convert(&a.model, &a.out, a.precision.into(), a.layout.into(), out).map(drop)
}

/// Writes the model at `model_path` again to `out_path`; returns the new file's size.
pub fn convert(
    model_path: &Path,
    out_path: &Path,
    precision: Precision,
    layout: Layout,
    out: &mut dyn Write,
) -> Result<u64> {
    let size = with_model(model_path, true, |model| {
        write_converted(out_path, model, precision, layout)
    })?;
    report(
        out,
        format_args!(
            "wrote {} ({precision:?}, {layout:?}, {size} bytes)\n",
            out_path.display()
        ),
    )?;
    Ok(size)
}
