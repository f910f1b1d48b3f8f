//! `gp-train evaluate`: exactness, leave-one-out against PCA and plausibility, per dimension, as
//! a table, JSON and a chart.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::args::{PlacementArg, SpaceArgs};
use crate::cli::output::{report, write_json, ReportOutputs};
use crate::error::Result;
use crate::io::inputs::InputSet;
use crate::picture::plot::{Chart, Series, PALETTE};
use crate::progress::Progress;
use crate::report::evaluate::{
    evaluate as evaluate_set, DimensionReport, EvaluateOptions, EvaluationReport,
};

/// `gp-train evaluate`.
#[derive(clap::Args)]
pub struct Args {
    /// MERL .binary files or folders of them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Latent dimensions, comma-separated.
    #[arg(long, default_value = "1,2,3,5,8", value_delimiter = ',')]
    pub dims: Vec<usize>,
    /// Likelihood evaluations of each full fit.
    #[arg(long, default_value_t = 5000)]
    pub max_evals: usize,
    /// L-BFGS evaluations refining each leave-one-out fit.
    #[arg(long, default_value_t = 200)]
    pub loo_evals: usize,
    /// Error evaluations per start of each leave-one-out projection (and of its refinement in
    /// physical units).
    #[arg(long, default_value_t = 400)]
    pub projection_evals: usize,
    /// Random latent points for the plausibility figures.
    #[arg(long, default_value_t = 16)]
    pub random_points: usize,
    /// Data the latent points are placed on.
    #[arg(long, value_enum, default_value = "cosine")]
    pub placement_weight: PlacementArg,
    /// Nugget.
    #[arg(long, default_value_t = 1e-4)]
    pub nugget: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The data space.
    #[command(flatten)]
    pub space: SpaceArgs,
    /// Write the report as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Plot error against dimension as PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

/// Runs `gp-train evaluate`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    let options = EvaluateOptions {
        dims: a.dims,
        max_evals: a.max_evals,
        loo_evals: a.loo_evals,
        projection_evals: a.projection_evals,
        random_points: a.random_points,
        nugget: a.nugget,
        seed: a.seed,
        placement: a.placement_weight.into(),
        space: a.space.space(),
    };
    let outputs = ReportOutputs {
        json: a.json,
        png: a.png,
    };
    evaluate(&a.inputs, &options, &outputs, progress, out).map(drop)
}

/// Evaluates `inputs` for every dimension of `options` (see [`crate::report::evaluate`]).
pub fn evaluate(
    inputs: &[PathBuf],
    options: &EvaluateOptions,
    outputs: &ReportOutputs,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<EvaluationReport> {
    let set = InputSet::open(inputs)?;
    let r = evaluate_set(&set, options, progress)?;
    print_summary(&r, set.len(), options, out)?;
    print_dimensions(&r, out)?;
    print_legend(out)?;
    if let Some(path) = &outputs.json {
        write_json(path, &r, out)?;
    }
    if let Some(path) = &outputs.png {
        write_chart(&r, set.len(), path, out)?;
    }
    Ok(r)
}

/// The inputs, the settings and the time spent, then the first table's heading.
fn print_summary(
    r: &EvaluationReport,
    materials: usize,
    options: &EvaluateOptions,
    out: &mut dyn Write,
) -> Result<()> {
    report(
        out,
        format_args!(
            "{} materials, table {}x{}x{}, {} valid bins; inputs' largest albedo {:.3}\n\
             placement on the {} data, space {:?}; errors: cosine-weighted relative RMSE; leave-one-out refits with {} L-BFGS evaluations\n\
             time: Gram {:.1} s, albedo {:.1} s, fits {:.1} s, evaluation pass {:.1} s, leave-one-out {:.1} s\n\n\
             {:>2} {:>12} {:>9} {:>9} {:>9} {:>19} {:>19} {:>15} {:>7} {:>17} {:>13} {:>7}\n",
            materials,
            r.table[0],
            r.table[1],
            r.table[2],
            r.valid_bins,
            r.input_max_albedo,
            match options.placement {
                gp_core::host::format::PlacementWeight::None => "raw",
                gp_core::host::format::PlacementWeight::Cosine => "cosine-weighted",
                gp_core::host::format::PlacementWeight::CosineLinear => "cosine-weighted physical",
                gp_core::host::format::PlacementWeight::Log => "log",
            },
            options.space,
            options.loo_evals,
            r.seconds[0],
            r.seconds[1],
            r.seconds[2],
            r.seconds[3],
            r.seconds[4],
            "d",
            "L",
            "cond K",
            "exact",
            "limit",
            "GP LOO mean/median",
            "PCA LOO mean/med.",
            "negative mean/max",
            "albedo",
            "neg. energy mean/max",
            "albedo/bright.",
            "outside"
        ),
    )?;
    Ok(())
}

/// Both tables' rows (the second with its heading): one line per dimension.
fn print_dimensions(r: &EvaluationReport, out: &mut dyn Write) -> Result<()> {
    for d in &r.dims {
        report(
            out,
            format_args!(
                "{:>2} {:>12.4e} {:>9.2e} {:>9.1e} {:>9.2e} {:>9.3e}/{:<9.3e} {:>9.3e}/{:<9.3e} {:>7.4}/{:<7.4} {:>7.3} {:>8.2e}/{:<8.2e} {:>13.3} {:>7.3}\n",
                d.dim,
                d.log_likelihood,
                d.cond_k,
                d.exact_max_relative,
                d.limit.mean,
                d.loo_summary.mean,
                d.loo_summary.median,
                d.pca_summary.mean,
                d.pca_summary.median,
                d.negative_fraction.mean,
                d.negative_fraction.max,
                d.max_albedo,
                d.plausibility.negative_energy.mean,
                d.plausibility.negative_energy.max,
                d.plausibility.albedo_ratio.max,
                d.plausibility.outside_endpoints
            ),
        )?;
    }
    report(
        out,
        format_args!(
            "\n{:>2} {:>23} {:>19} {:>19} {:>12} {:>19}\n",
            "d",
            "LOO physical mean/med.",
            "LOO log mean/med.",
            "LOO image mean/med.",
            "limit median",
            "albedo gap mean/max"
        ),
    )?;
    for d in &r.dims {
        report(
            out,
            format_args!(
                "{:>2} {:>11.3e}/{:<11.3e} {:>9.3e}/{:<9.3e} {:>9.3e}/{:<9.3e} {:>12.3e} {:>9.2e}/{:<9.2e}\n",
                d.dim,
                d.loo_physical.mean,
                d.loo_physical.median,
                d.loo_log.mean,
                d.loo_log.median,
                d.loo_image.mean,
                d.loo_image.median,
                d.limit.median,
                d.albedo_gap.mean,
                d.albedo_gap.max
            ),
        )?;
    }
    Ok(())
}

/// What each column means.
fn print_legend(out: &mut dyn Write) -> Result<()> {
    report(
        out,
        format_args!(
            "exact: largest |m(xi) - Zi| / max(|Zi|, 1e-4) with f64-solved weights (gp-core snaps to ei: 0)\n\
             limit: mean error of the model 1e-6 away from xi (the nugget's bump keeps it continuous)\n\
             negative, albedo: interpolated in the model's space; neg. energy, albedo/bright., outside: through gp-core,\n\
             physical: negative share of cosine-weighted energy, largest albedo / brightest material with |w| >= 0.05,\n\
             share of points outside [0.9 x darker, 1.1 x brighter] endpoint albedo\n\
             LOO physical: the leave-one-out reconstruction mapped back to sr^-1, projected on that error; LOO log: RMS of ln((r+0.01)/(r*+0.01));\n\
             LOO image: relative RMSE of sphere renders of it under a sky and studio lights; limit: the model 1e-6 away from xi\n\
             albedo gap: the albedo attachment (interpolated linearly) against the albedo of the interpolated material, relative\n"
        ),
    )?;
    Ok(())
}

/// Error against dimension, as a PNG chart at `path`.
fn write_chart(
    r: &EvaluationReport,
    materials: usize,
    path: &Path,
    out: &mut dyn Write,
) -> Result<()> {
    let line = |name: &str, k: usize, f: &dyn Fn(&DimensionReport) -> f64| Series {
        name: name.into(),
        colour: PALETTE[k],
        points: r
            .dims
            .iter()
            .map(|d| (d.dim as f64, f(d).max(1e-9)))
            .collect(),
        labels: Vec::new(),
        line: true,
    };
    let chart = Chart {
        title: format!("leave-one-out error vs latent dimension: {materials} materials"),
        x_label: "latent dimension d".into(),
        y_label: "cosine-weighted relative RMSE".into(),
        x_log: false,
        y_log: true,
        series: vec![
            line("GP mean", 0, &|d| d.loo_summary.mean),
            line("GP median", 6, &|d| d.loo_summary.median),
            line("PCA mean", 1, &|d| d.pca_summary.mean),
            line("PCA median", 4, &|d| d.pca_summary.median),
            line("limit next to xi (mean)", 3, &|d| d.limit.mean),
        ],
    };
    chart.draw(640, 420).write_png(path)?;
    report(out, format_args!("wrote {}\n", path.display()))?;
    Ok(())
}
