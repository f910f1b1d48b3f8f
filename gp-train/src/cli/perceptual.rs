//! `gp-train perceptual`: perceptual distance against latent distance along straight lines
//! between training materials ([`crate::report::perceptual`]), for one or more models.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::output::{report, write_json, ReportOutputs};
use crate::error::Result;
use crate::model_file::open::with_model;
use crate::picture::canvas::Canvas;
use crate::picture::plot::{Chart, Series, PALETTE};
use crate::progress::Progress;
use crate::report::perceptual::{perceptual as measure, PerceptualOptions, PerceptualReport};
use crate::report::statistics::median;

/// `gp-train perceptual`.
#[derive(clap::Args)]
pub struct Args {
    /// Model files (one row of the table each, e.g. one per dimension and construction).
    #[arg(required = true)]
    pub models: Vec<PathBuf>,
    /// Random pairs of training materials.
    #[arg(long, default_value_t = PerceptualOptions::default().pairs)]
    pub pairs: usize,
    /// Steps along each path (t = 0, 1/steps, …, 1).
    #[arg(long, default_value_t = PerceptualOptions::default().steps)]
    pub steps: usize,
    /// Seed of the pairs.
    #[arg(long, default_value_t = PerceptualOptions::default().seed)]
    pub seed: u64,
    /// The cube-root metric reads every this many bins (1: all of them).
    #[arg(long, default_value_t = PerceptualOptions::default().bin_stride)]
    pub bin_stride: usize,
    /// Also write every model's report as JSON (a list, in the models' order).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also plot both distances against the latent distance as PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

/// Runs `gp-train perceptual`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    let options = PerceptualOptions {
        pairs: a.pairs,
        steps: a.steps,
        seed: a.seed,
        bin_stride: a.bin_stride,
    };
    let outputs = ReportOutputs {
        json: a.json,
        png: a.png,
    };
    perceptual(&a.models, &options, &outputs, progress, out).map(drop)
}

/// Measures every model, prints one row each and writes the outputs.
pub fn perceptual(
    models: &[PathBuf],
    options: &PerceptualOptions,
    outputs: &ReportOutputs,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<Vec<(PathBuf, PerceptualReport)>> {
    report(
        out,
        format_args!(
            "model  d  space  placement  | ΔE: Spearman  ends  path median  monotonic  R²  | cube root: Spearman  ends  path median  monotonic  R²\n"
        ),
    )?;
    let mut reports = Vec::new();
    for path in models {
        let r = with_model(path, false, |model| measure(model, options, progress))?;
        let a = |g: &crate::report::perceptual::Agreement| {
            format!(
                "{:.3}  {:.3}  {:.3}  {:.2}  {:.3}",
                g.spearman, g.endpoints_spearman, g.path_spearman, g.monotonic_paths, g.r2
            )
        };
        report(
            out,
            format_args!(
                "{}  {}  {}  {}  | {}  | {}\n",
                path.display(),
                r.dim,
                r.space,
                r.placement,
                a(&r.delta_e),
                a(&r.cube_root)
            ),
        )?;
        reports.push((path.clone(), r));
    }
    if let Some(json) = &outputs.json {
        let list: Vec<serde_json::Value> = reports
            .iter()
            .map(|(p, r)| serde_json::json!({ "model": p.display().to_string(), "report": r }))
            .collect();
        write_json(json, &list, out)?;
    }
    if let Some(png) = &outputs.png {
        write_chart(&reports, png, out)?;
    }
    Ok(reports)
}

/// Bins of the normalised latent distance in the chart.
const CHART_BINS: usize = 10;

/// Each model's median distance in bins of latent distance / its median pair distance.
fn binned(
    r: &PerceptualReport,
    distance: impl Fn(&crate::report::perceptual::PathSample) -> f64,
) -> Vec<(f64, f64)> {
    let unit = r.median_pair_distance.max(f64::MIN_POSITIVE);
    let top = r
        .samples
        .iter()
        .map(|s| s.latent_distance / unit)
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    (0..CHART_BINS)
        .filter_map(|k| {
            let (lo, hi) = (
                top * k as f64 / CHART_BINS as f64,
                top * (k + 1) as f64 / CHART_BINS as f64,
            );
            let inside: Vec<f64> = r
                .samples
                .iter()
                .filter(|s| {
                    let x = s.latent_distance / unit;
                    x >= lo && (x < hi || (k + 1 == CHART_BINS && x <= hi))
                })
                .map(&distance)
                .collect();
            (!inside.is_empty()).then(|| ((lo + hi) / 2.0, median(inside)))
        })
        .collect()
}

/// Both distances against the normalised latent distance, one line per model, as one PNG.
fn write_chart(
    reports: &[(PathBuf, PerceptualReport)],
    path: &Path,
    out: &mut dyn Write,
) -> Result<()> {
    let chart = |title: &str,
                 y_label: &str,
                 f: &dyn Fn(&crate::report::perceptual::PathSample) -> f64| Chart {
        title: title.into(),
        x_label: "latent distance / median pair distance".into(),
        y_label: y_label.into(),
        x_log: false,
        y_log: false,
        series: reports
            .iter()
            .enumerate()
            .map(|(k, (p, r))| Series {
                name: format!(
                    "{} (d = {})",
                    p.file_stem()
                        .map(|s| s.to_string_lossy())
                        .unwrap_or_default(),
                    r.dim
                ),
                colour: PALETTE[k % PALETTE.len()],
                points: binned(r, f),
                labels: Vec::new(),
                line: true,
            })
            .collect(),
    };
    let (w, h) = (640, 420);
    let top = chart(
        "CIELAB delta E of the renders from the start of each path (median per bin)",
        "mean delta E (1976)",
        &|s| s.delta_e,
    )
    .draw(w, h);
    let bottom = chart(
        "cube-root BRDF distance from the start of each path (median per bin)",
        "cube-root distance",
        &|s| s.cube_root,
    )
    .draw(w, h);
    let mut canvas = Canvas::new(w, 2 * h, [24, 24, 28]);
    canvas.blit(0, 0, w, h, &top.rgb);
    canvas.blit(0, h as i64, w, h, &bottom.rgb);
    canvas.write_png(path)?;
    report(out, format_args!("wrote {}\n", path.display()))
}
