//! `gp-train gram`: the centred Gram matrix `G = Zc Zcᵀ` (N × N, f64) as `.npy`, for baselines
//! that work from G (`bench/gpy_baseline.py`). Reports N and D.

use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::host::format::PlacementWeight;
use gp_core::DataSpace;

use crate::cli::output::report;
use crate::error::Result;
use crate::fit::gram::gram_pass;
use crate::io::inputs::InputSet;
use crate::progress::Progress;

/// `gp-train gram`.
#[derive(clap::Args)]
pub struct Args {
    /// MERL .binary files or folders of them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output .npy.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gp-train gram`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    gram(&a.inputs, &a.out, progress, out).map(drop)
}

/// Writes the Gram matrix of `inputs` to `out_path`; returns (N, D).
pub fn gram(
    inputs: &[PathBuf],
    out_path: &Path,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<(usize, usize)> {
    let set = InputSet::open(inputs)?;
    let pass = gram_pass(
        &set,
        PlacementWeight::None,
        DataSpace::Linear,
        false,
        progress,
    )?;
    let bytes = crate::io::npy::encode_npy_f64(&[pass.n, pass.n], &pass.gram);
    crate::io::atomic::write_bytes_atomically(out_path, &bytes)?;
    report(
        out,
        format_args!(
            "N = {} D = {} wrote {}\n",
            pass.n,
            pass.d(),
            out_path.display()
        ),
    )?;
    Ok((pass.n, pass.d()))
}
