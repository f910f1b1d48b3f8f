//! `gp-train attach`: a user's per-material vectors added to a model ([`crate::model_file::attach`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::output::report;
use crate::error::Result;
use crate::model_file::attach::read_attachment;
use crate::model_file::convert::write_attached;
use crate::model_file::open::with_model;

/// `gp-train attach`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// The attachment's name (unique in the model).
    #[arg(long)]
    pub name: String,
    /// An N × K .npy array (f32 or f64), one row per material in the order `inspect` lists.
    #[arg(long)]
    pub values: PathBuf,
    /// The new model file (may be the input's path: it is replaced atomically).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gp-train attach`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    attach(&a.model, &a.name, &a.values, &a.out, out).map(drop)
}

/// Writes the model at `model_path` with `values` attached as `name` to `out_path`; returns the
/// new file's size.
pub fn attach(
    model_path: &Path,
    name: &str,
    values: &Path,
    out_path: &Path,
    out: &mut dyn Write,
) -> Result<u64> {
    let (size, len) = with_model(model_path, true, |model| {
        let a = read_attachment(model, name, values)?;
        let len = a.len;
        Ok((write_attached(out_path, model, a)?, len))
    })?;
    report(
        out,
        format_args!(
            "wrote {} with attachment {name:?} ({len} values per material, {size} bytes)\n",
            out_path.display()
        ),
    )?;
    Ok(size)
}
