//! `gp-train project`: new measurements placed in a model's manifold ([`crate::project`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::output::{report, write_json};
use crate::error::Result;
use crate::model_file::open::with_model;
use crate::progress::Progress;
use crate::project::{open_inputs, project as project_inputs, ProjectedInput, EVALS};

/// `gp-train project`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// MERL files (or folders of them) to place, with the model's table shape.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Also write the results as JSON: a list of objects with the keys input, latent, error,
    /// data_space_latent, data_space_error, nearest_material, nearest_error, neighbours,
    /// outside_valid and unmeasured (docs/CLI.md).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Hooke–Jeeves evaluations per start, in the search and in the refinement.
    #[arg(long, default_value_t = EVALS)]
    pub evals: usize,
}

/// Runs `gp-train project`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    project(
        &a.model,
        &a.inputs,
        a.json.as_deref(),
        a.evals,
        progress,
        out,
    )
    .map(drop)
}

/// Projects `inputs` into the model at `model_path`, prints a line each and writes `json`.
pub fn project(
    model_path: &Path,
    inputs: &[PathBuf],
    json: Option<&Path>,
    evals: usize,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<Vec<ProjectedInput>> {
    let set = open_inputs(inputs)?;
    let found = with_model(model_path, false, |model| {
        project_inputs(model, &set, evals, progress)
    })?;
    for p in &found {
        let latent: Vec<String> = p.latent.iter().map(|v| format!("{v:.4}")).collect();
        let neighbours: Vec<String> = p
            .neighbours
            .iter()
            .map(|n| format!("{} ({:.3})", n.name, n.distance))
            .collect();
        report(
            out,
            format_args!(
                "{}: latent {}  error {:.4e} (BRDF; data space {:.4e})  nearest {} {:.4e}  neighbours {}  outside valid bins {:.2} %  unmeasured {:.2} %\n",
                p.input,
                latent.join(","),
                p.error,
                p.data_space_error,
                p.nearest_material,
                p.nearest_error,
                neighbours.join(", "),
                100.0 * p.outside_valid,
                100.0 * p.unmeasured
            ),
        )?;
    }
    if let Some(path) = json {
        write_json(path, &found, out)?;
    }
    Ok(found)
}
