//! `gp-train bench`: lookup time against error for every setting, as a table, JSON and a chart.

use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::Interpolation;

use crate::cli::output::{report, write_json, ReportOutputs};
use crate::error::{Error, Result};
use crate::model_file::open::with_model;
use crate::picture::canvas::LINE_HEIGHT;
use crate::picture::plot::{Chart, Series, PALETTE};
use crate::progress::Progress;
use crate::report::bench::{measure, pareto_front, BenchOptions, ParetoReport, SettingResult};

/// `gp-train bench`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file (an f32 model is also measured as f16).
    pub model: PathBuf,
    /// Write the report as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Plot time against error as PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Direction pairs per latent point.
    #[arg(long, default_value_t = 4096)]
    pub pairs: usize,
    /// Random latent points inside the training points' bounding box (and at most as many
    /// training points, for errors).
    #[arg(long, default_value_t = 8)]
    pub latents: usize,
    /// Timing rounds (medians are reported).
    #[arg(long, default_value_t = 9)]
    pub rounds: usize,
    /// Seed of the pairs and latent points.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Basis twins to measure, by their sizes: K1,K2,... (each in 1..=N). Default: 8, 16, 32,
    /// 64 and N − 1, each at most N − 1. `none` (or an empty list) measures none.
    #[arg(long, value_name = "K1,K2,...")]
    pub basis: Option<String>,
}

/// The basis sizes of `--basis`: None for the default, an empty list for `none` or "".
pub fn parse_basis(text: Option<&str>) -> Result<Option<Vec<usize>>> {
    let Some(text) = text.map(str::trim) else {
        return Ok(None);
    };
    if text.is_empty() || text.eq_ignore_ascii_case("none") {
        return Ok(Some(Vec::new()));
    }
    text.split(',')
        .map(|k| {
            k.trim().parse::<usize>().map_err(|_| {
                Error::InvalidArgument(format!(
                    "--basis {text}: expected sizes K1,K2,... or none, not {k:?}"
                ))
            })
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// Runs `gp-train bench`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    let options = BenchOptions {
        pairs: a.pairs,
        latents: a.latents,
        rounds: a.rounds,
        seed: a.seed,
        basis: parse_basis(a.basis.as_deref())?,
    };
    let outputs = ReportOutputs {
        json: a.json,
        png: a.png,
    };
    bench(&a.model, options, &outputs, progress, out).map(drop)
}

/// Measures lookup time against error for every setting of the model at `model_path` (see
/// [`crate::report::bench`]).
pub fn bench(
    model_path: &Path,
    options: BenchOptions,
    outputs: &ReportOutputs,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<ParetoReport> {
    if !(1..=1 << 20).contains(&options.pairs)
        || !(1..=256).contains(&options.latents)
        || !(1..=101).contains(&options.rounds)
    {
        return Err(Error::InvalidArgument(format!(
            "--pairs {} must be in 1..=1048576, --latents {} in 1..=256, --rounds {} in 1..=101",
            options.pairs, options.latents, options.rounds
        )));
    }
    with_model(model_path, true, |model| {
        let bar = progress.spinner("bench");
        let source = model_path.display().to_string();
        let r = measure(model, &options, &source, &mut |what| {
            bar.set_message(what.to_string())
        })?;
        bar.finish_and_clear();
        write_report(&r, outputs, out)?;
        Ok(r)
    })
}

/// `x` formatted in `width` columns, or "-" for None.
fn or_dash(x: Option<f64>, width: usize, precision: usize) -> String {
    match x {
        Some(x) => format!("{x:>width$.precision$}"),
        None => format!("{:>width$}", "-"),
    }
}

/// Prints the table and writes the JSON and the chart.
fn write_report(r: &ParetoReport, outputs: &ReportOutputs, out: &mut dyn Write) -> Result<()> {
    report(
        out,
        format_args!(
            "{} materials, d = {}, table {}x{}x{}, {} pairs x {} latent points ({} training \
             points for errors), median of {} rounds\n\
             baseline (nearest lookup in an f64 MERL table): {:.1} ns\n\
             open {:.3} ms, material (M = 32) {:.1} us, bake {:.1} ms\n\
             f16 decode: {}\n",
            r.materials,
            r.latent_dim,
            r.table[0],
            r.table[1],
            r.table[2],
            r.pairs,
            r.latents.len(),
            r.training_materials.len(),
            r.rounds,
            r.baseline_ns,
            r.open_ms,
            r.material_new_us,
            r.bake_ms,
            if gp_core::host::HARDWARE_F16_DECODE {
                "the F16C instructions"
            } else {
                "portable (build with -C target-feature=+f16c for the F16C instructions)"
            },
        ),
    )?;
    if let (Some(s), Some(k)) = (r.basis_factor_s, r.basis_sizes.last()) {
        report(
            out,
            format_args!(
                "basis twins (K vectors, no rows) K = {:?}: factored once at K = {k} in {s:.1} s\n",
                r.basis_sizes
            ),
        )?;
    }
    report(
        out,
        format_args!(
            "\n{:<30} {:>5} {:>8} {:>9} {:>7} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}\n",
            "setting",
            "rows",
            "MB",
            "ns",
            "x MERL",
            "error mean",
            "error max",
            "train mean",
            "train max",
            "bound rms",
            "bake ms"
        ),
    )?;
    let front = pareto_front(&r.settings);
    let live = pareto_front(r.settings.iter().filter(|s| s.setting.capacity.is_some()));
    for s in &r.settings {
        let on = |f: &[&SettingResult]| f.iter().any(|f| std::ptr::eq(*f, s));
        let mark = match (on(&front), on(&live)) {
            (true, _) => " *",
            (false, true) => " +",
            _ => "",
        };
        report(
            out,
            format_args!(
                "{:<30} {:>5.1} {:>8.1} {:>9.1} {:>7.2} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} \
                 {:>10.3e} {}{mark}\n",
                s.label,
                s.rows_mean,
                s.model_bytes as f64 / 1e6,
                s.median_ns,
                s.ratio,
                s.error_mean,
                s.error_max,
                s.training_error_mean,
                s.training_error_max,
                s.bound_rms_mean,
                or_dash(s.bake_ms, 8, 1)
            ),
        )?;
    }
    report(
        out,
        format_args!(
            "* on the Pareto front (no setting is both faster and more accurate)\n\
             + on the front of the unbaked materials (no bake, no table per material)\n\
             rows: rows (basis components) read; MB: the model read (baked: baked from)\n\
             errors: cosine-weighted relative RMSE against the f64 model, every row; mean and \
             max over the latent points, train: over the training points\n\
             bound rms: mean of the materials' error_bound_rms (data space, absolute: not the \
             errors' measure)\n"
        ),
    )?;
    let c = &r.renderer;
    report(
        out,
        format_args!(
            "\nsampling (every row): build {:.1} ms (baked {:.1} ms), sample {:.0} ns = {:.2} x eval \
             (baked {:.0} ns = {:.2} x eval), pdf {:.0} ns\n\
             baked nearest = {:.2} x the same values as an f64 MERL table\n\
             bake + 256^2 image {:.1} ms, lazy 256^2 image {:.1} ms ({} of {} blocks)\n\
             memory {:.2} GB/s; bake = {:.2} x the bandwidth bound\n",
            c.sampler_build_ms,
            c.sampler_build_baked_ms,
            c.sample_ns,
            c.sample_over_eval,
            c.sample_baked_ns,
            c.sample_baked_over_eval,
            c.pdf_ns,
            c.baked_over_merl,
            c.full_bake_and_image_ms,
            c.lazy_image_ms,
            c.lazy_blocks_filled[0],
            c.lazy_blocks_filled[1],
            c.bandwidth_gb_s,
            c.bake_over_bandwidth
        ),
    )?;
    if let Some(path) = &outputs.json {
        write_json(path, r, out)?;
    }
    if let Some(path) = &outputs.png {
        let chart = pareto_chart(r);
        // Room for every legend line beyond the first eight.
        let height = 480 + chart.series.len().saturating_sub(8) * LINE_HEIGHT;
        chart.draw(720, height).write_png(path)?;
        report(out, format_args!("wrote {}\n", path.display()))?;
    }
    Ok(())
}

/// Colours of the basis series, apart from [`PALETTE`]'s.
const BASIS_PALETTE: [[u8; 3]; 6] = [
    [255, 255, 255],
    [160, 110, 255],
    [190, 255, 60],
    [255, 180, 200],
    [150, 90, 40],
    [0, 140, 140],
];

/// Colour of the Pareto front's line.
const FRONT: [u8; 3] = [110, 110, 110];

/// Time against error: one line per (precision, interpolation) through the capacities, the
/// baked tables as single points, one line per (precision, mode) of the basis twins through K,
/// and the Pareto front over every setting (drawn first, under the points).
fn pareto_chart(r: &ParetoReport) -> Chart {
    // Errors at f32 rounding can be 0: floor them so they stay on a log axis.
    let at = |s: &SettingResult| (s.median_ns, s.error_mean.max(1e-9));
    let mut series: Vec<Series> = vec![Series {
        name: "Pareto front (every setting)".into(),
        colour: FRONT,
        points: pareto_front(&r.settings).into_iter().map(at).collect(),
        labels: Vec::new(),
        line: true,
    }];
    let (mut rows_series, mut basis_series) = (0, 0);
    for s in &r.settings {
        let (p, i) = (s.setting.precision, s.setting.interpolation);
        let baked = s.setting.capacity.is_none();
        let name = format!(
            "{}{} {}{}",
            match p {
                gp_core::host::format::Precision::F32 => "f32",
                gp_core::host::format::Precision::F16 => "f16",
            },
            if s.setting.basis.is_some() {
                " basis"
            } else {
                ""
            },
            match i {
                Interpolation::Nearest => "nearest",
                Interpolation::Trilinear => "trilinear",
            },
            if baked { " baked" } else { "" }
        );
        let k = match series.iter().position(|x| x.name == name) {
            Some(k) => k,
            None => {
                let colour = if s.setting.basis.is_some() {
                    basis_series += 1;
                    BASIS_PALETTE[(basis_series - 1) % BASIS_PALETTE.len()]
                } else {
                    rows_series += 1;
                    PALETTE[(rows_series - 1) % PALETTE.len()]
                };
                series.push(Series {
                    colour,
                    name,
                    points: Vec::new(),
                    labels: Vec::new(),
                    // Basis twins' baked tables vary with K too: a line through them.
                    line: !baked || s.setting.basis.is_some(),
                });
                series.len() - 1
            }
        };
        series[k].points.push(at(s));
        series[k]
            .labels
            .push(match (s.setting.basis, s.setting.capacity) {
                (Some(b), _) => format!("K{b}"),
                (None, Some(m)) if m >= r.materials => "N".into(),
                (None, Some(m)) => m.to_string(),
                (None, None) => String::new(),
            });
    }
    Chart {
        title: format!(
            "lookup time vs error: {} materials, d = {} (baseline MERL lookup {:.0} ns)",
            r.materials, r.latent_dim, r.baseline_ns
        ),
        x_label: "ns per lookup (median)".into(),
        y_label: "cosine-weighted relative RMSE".into(),
        x_log: true,
        y_log: true,
        series,
    }
}
