//! `gp-train convert`: the same model in another precision and/or layout, or with a truncated
//! basis.

use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::host::format::{Layout, Precision};
use gp_core::host::ModelExt;

use crate::cli::args::{LayoutArg, PrecisionArg};
use crate::cli::output::report;
use crate::error::{Error, Result};
use crate::fit::basis::factor_basis;
use crate::model_file::convert::{with_contents, write_converted, write_with_basis};
use crate::model_file::open::with_model;
use crate::model_file::RowSource;

/// `gp-train convert`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Output model.
    #[arg(long)]
    pub out: PathBuf,
    /// Payload precision (default: the model's).
    #[arg(long, value_enum)]
    pub precision: Option<PrecisionArg>,
    /// Payload layout.
    #[arg(long, value_enum, default_value = "bin-major")]
    pub layout: LayoutArg,
    /// Store a truncated basis of K vectors of the model's centred rows (1 to N; N − 1 is
    /// exact) in place of its rows; the model needs its rows.
    #[arg(long, value_name = "K")]
    pub basis: Option<usize>,
    /// With --basis, keep the exact rows too.
    #[arg(long)]
    pub keep_rows: bool,
}

/// Runs `gp-train convert`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    let basis = match a.basis {
        Some(k) => Some((k, a.keep_rows)),
        None if a.keep_rows => {
            return Err(Error::InvalidArgument(
                "--keep-rows applies with --basis K".into(),
            ))
        }
        None => None,
    };
    convert(
        &a.model,
        &a.out,
        a.precision.map(Into::into),
        a.layout.into(),
        basis,
        out,
    )
    .map(drop)
}

/// Writes the model at `model_path` again to `out_path` in `precision` (None: the model's) and
/// `layout`, with a new basis of `basis.0` vectors (its rows kept when `basis.1`) when given;
/// returns the new file's size.
pub fn convert(
    model_path: &Path,
    out_path: &Path,
    precision: Option<Precision>,
    layout: Layout,
    basis: Option<(usize, bool)>,
    out: &mut dyn Write,
) -> Result<u64> {
    let (size, precision, k) = with_model(model_path, true, |model| {
        let precision = precision.unwrap_or(model.precision());
        let size = match basis {
            None => write_converted(out_path, model, precision, layout)?,
            Some((k, keep_rows)) => {
                if !model.has_rows() {
                    return Err(Error::InvalidArgument(format!(
                        "{}: a basis model without its rows cannot be factored again",
                        model_path.display()
                    )));
                }
                let factored = with_contents(model, |contents| {
                    factor_basis(contents, &RowSource::Model(model), k, precision)
                })?;
                write_with_basis(out_path, model, precision, layout, factored, keep_rows)?
            }
        };
        Ok((size, precision, model.basis_len()))
    })?;
    let basis = match basis {
        Some((k, true)) => format!(", basis of {k} vectors and the rows"),
        Some((k, false)) => format!(", basis of {k} vectors"),
        None if k > 0 => format!(", its basis of {k} vectors"),
        None => String::new(),
    };
    report(
        out,
        format_args!(
            "wrote {} ({precision:?}, {layout:?}{basis}, {size} bytes)\n",
            out_path.display()
        ),
    )?;
    Ok(size)
}
