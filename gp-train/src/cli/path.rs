//! `gp-train path`: spheres along the straight latent path between two materials, as one PNG
//! strip, with how far apart neighbouring renders look.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::output::report;
use crate::error::{Error, Result};
use crate::model_file::open::with_model;
use crate::picture::canvas::Canvas;
use crate::picture::render::{render_latent, tone_map, View};

/// `gp-train path`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Name of the first material.
    #[arg(long)]
    pub from: String,
    /// Name of the last material.
    #[arg(long)]
    pub to: String,
    /// Number of spheres (2..=64).
    #[arg(long, default_value_t = 8)]
    pub steps: usize,
    /// Size of each sphere image.
    #[arg(long, default_value_t = 96)]
    pub size: usize,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gp-train path`.
pub fn run(a: Args, out: &mut dyn Write) -> Result<()> {
    path(&a.model, &a.from, &a.to, a.steps, a.size, &a.out, out).map(drop)
}

/// What `gp-train path` measured: the RMS radiance difference between neighbouring renders.
#[derive(Clone, Debug)]
pub struct PathReport {
    /// RMS difference (sr⁻¹ × irradiance units) between render k and k + 1, K − 1 values.
    pub neighbour_distances: Vec<f64>,
    /// Linear radiance of each render (row-major, `size × size`).
    pub renders: Vec<Vec<[f64; 3]>>,
}

/// Renders `steps` spheres along the straight latent path between materials `from` and `to`
/// (by name) as one PNG strip, and reports how far apart neighbours look.
pub fn path(
    model_path: &Path,
    from: &str,
    to: &str,
    steps: usize,
    size: usize,
    out_path: &Path,
    out: &mut dyn Write,
) -> Result<PathReport> {
    if !(2..=64).contains(&steps) || !(8..=1024).contains(&size) {
        return Err(Error::InvalidArgument(format!(
            "--steps {steps} must be in 2..=64 and --size {size} in 8..=1024"
        )));
    }
    let renders = with_model(model_path, false, |model| {
        let find = |name: &str| {
            (0..model.material_count())
                .find(|&i| model.material_name(i) == Some(name))
                .map(|i| model.latent_point(i).unwrap_or_default().to_vec())
                .ok_or_else(|| {
                    let names: Vec<&str> = (0..model.material_count())
                        .filter_map(|i| model.material_name(i))
                        .collect();
                    Error::InvalidArgument(format!(
                        "no material {name:?} in {}; it has: {}",
                        model_path.display(),
                        names.join(", ")
                    ))
                })
        };
        let (a, b) = (find(from)?, find(to)?);
        let view = View {
            size,
            ..Default::default()
        };
        let mut scratch = vec![0.0; model.material_count()];
        (0..steps)
            .map(|k| {
                let t = k as f64 / (steps - 1) as f64;
                let latent: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + t * (y - x)).collect();
                render_latent(&view, model, &latent, &mut scratch)
                    .map_err(|e| Error::core(model_path.display(), e))
            })
            .collect::<Result<Vec<_>>>()
    })?;
    let neighbour_distances: Vec<f64> = renders
        .windows(2)
        .map(|w| {
            let sq: f64 = w[0]
                .iter()
                .zip(&w[1])
                .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).powi(2)))
                .sum();
            (sq / (3 * w[0].len()) as f64).sqrt()
        })
        .collect();
    // One strip: render k occupies columns k·size .. (k+1)·size.
    let mut strip = Canvas::new(steps * size, size, [0; 3]);
    for (k, r) in renders.iter().enumerate() {
        strip.blit((k * size) as i64, 0, size, size, &tone_map(r));
    }
    strip.write_png(out_path)?;
    let distances: Vec<String> = neighbour_distances
        .iter()
        .map(|d| format!("{d:.4e}"))
        .collect();
    report(
        out,
        format_args!(
            "rendered {steps} steps from {from} to {to} into {}\nRMS radiance difference between neighbours: {}\n",
            out_path.display(),
            distances.join(" ")
        ),
    )?;
    Ok(PathReport {
        neighbour_distances,
        renders,
    })
}
