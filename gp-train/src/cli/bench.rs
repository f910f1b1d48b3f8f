//! `gp-train bench`: lookup time against error for every setting, as a table, JSON and a chart.

use gp_core::host::ModelExt;
use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::host::format::Precision;
use gp_core::Interpolation;

use crate::cli::output::{report, write_json, ReportOutputs};
use crate::error::{Error, Result};
use crate::model_file::convert::converted_bytes;
use crate::model_file::open::with_model;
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
    /// Random latent points inside the training points' bounding box.
    #[arg(long, default_value_t = 8)]
    pub latents: usize,
    /// Timing rounds (medians are reported).
    #[arg(long, default_value_t = 9)]
    pub rounds: usize,
    /// Seed of the pairs and latent points.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs `gp-train bench`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    let options = BenchOptions {
        pairs: a.pairs,
        latents: a.latents,
        rounds: a.rounds,
        seed: a.seed,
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
        // An f32 model is also measured as f16: its twin is made in memory.
        let twin_bytes = if model.precision() == Precision::F32 {
            Some(converted_bytes(model, Precision::F16, model.layout())?)
        } else {
            None
        };
        let twin = twin_bytes
            .as_deref()
            .map(gp_core::Model::from_bytes)
            .transpose()
            .map_err(|e| Error::core(format!("{} (f16 twin)", model_path.display()), e))?;
        let mut models = vec![model];
        models.extend(twin.as_ref());
        measure_and_report(model_path, &models, options, outputs, progress, out)
    })
}

fn measure_and_report(
    model_path: &Path,
    models: &[&gp_core::Model<'_>],
    options: BenchOptions,
    outputs: &ReportOutputs,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<ParetoReport> {
    let bar = progress.spinner("bench");
    let r = measure(models, options, &mut |what| {
        bar.set_message(what.to_string())
    })
    .map_err(|e| Error::core(model_path.display(), e))?;
    bar.finish_and_clear();

    report(
        out,
        format_args!(
            "{} materials, d = {}, table {}x{}x{}, {} pairs x {} latent points, median of {} rounds\n\
             baseline (nearest lookup in an f64 MERL table): {:.1} ns\n\
             open {:.3} ms, material (M = 32) {:.1} us, bake {:.1} ms\n\n\
             {:<28} {:>6} {:>9} {:>7} {:>11} {:>11}\n",
            r.materials,
            r.latent_dim,
            r.table[0],
            r.table[1],
            r.table[2],
            r.pairs,
            r.latents.len(),
            r.rounds,
            r.baseline_ns,
            r.open_ms,
            r.material_new_us,
            r.bake_ms,
            "setting",
            "rows",
            "ns",
            "x MERL",
            "error mean",
            "error max"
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
                "{:<28} {:>6.1} {:>9.1} {:>7.2} {:>11.3e} {:>11.3e}{mark}\n",
                s.label, s.rows_mean, s.median_ns, s.ratio, s.error_mean, s.error_max
            ),
        )?;
    }
    report(
        out,
        format_args!(
            "* on the Pareto front (no setting is both faster and more accurate)\n\
             + on the front of the unbaked materials (no bake, no table per material)\n"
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
        write_json(path, &r, out)?;
    }
    if let Some(path) = &outputs.png {
        pareto_chart(&r).draw(720, 480).write_png(path)?;
        report(out, format_args!("wrote {}\n", path.display()))?;
    }
    Ok(r)
}

/// Time against error: one line per (precision, interpolation) through the capacities, and the
/// baked tables as single points.
fn pareto_chart(r: &ParetoReport) -> Chart {
    let mut series: Vec<Series> = Vec::new();
    for s in &r.settings {
        let (p, i) = (s.setting.precision, s.setting.interpolation);
        let baked = s.setting.capacity.is_none();
        let name = format!(
            "{} {}{}",
            match p {
                gp_core::host::format::Precision::F32 => "f32",
                gp_core::host::format::Precision::F16 => "f16",
            },
            match i {
                Interpolation::Nearest => "nearest",
                Interpolation::Trilinear => "trilinear",
            },
            if baked { " baked" } else { "" }
        );
        let at = match series.iter().position(|x| x.name == name) {
            Some(k) => k,
            None => {
                series.push(Series {
                    colour: PALETTE[series.len() % PALETTE.len()],
                    name,
                    points: Vec::new(),
                    labels: Vec::new(),
                    line: !baked,
                });
                series.len() - 1
            }
        };
        // Errors at f32 rounding can be 0: floor them so they stay on a log axis.
        series[at]
            .points
            .push((s.median_ns, s.error_mean.max(1e-9)));
        series[at].labels.push(match s.setting.capacity {
            Some(m) if m >= r.materials => "N".into(),
            Some(m) => m.to_string(),
            None => String::new(),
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
