//! `gp-train demo`: the README's main job on the built-in synthetic database: synthesise, read
//! back, fit d = 2, evaluate and bake materials, draw the map and a path.

use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::{Brdf, Interpolation, TableBrdf};

use crate::brdf::tabulate::parse_resolution;
use crate::cli::bake::bake;
use crate::cli::eval::describe_merl;
use crate::cli::fit::fit;
use crate::cli::map::map;
use crate::cli::output::report;
use crate::cli::path::path;
use crate::cli::synth::synth;
use crate::error::{Error, Result};
use crate::io::merl::MerlFile;
use crate::model_file::open::with_model;
use crate::picture::latent_map::MapOptions;
use crate::progress::Progress;

/// `gp-train demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "target/gpbrdf-demo")]
    pub out: PathBuf,
}

/// Runs `gp-train demo`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    demo(&a.out, progress, out)
}

/// The README's main job on the built-in synthetic database, written to `out_dir`.
pub fn demo(out_dir: &Path, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    let shape = parse_resolution("quarter")?;
    let (count, seed) = (12, 1);
    // Tables in their own folder, so that a second run's outputs never become fit inputs.
    let tables = out_dir.join("tables");
    let paths = synth(&tables, count, seed, shape, progress, out)?;
    // Read every table back and check it against a fresh tabulation, bit for bit.
    for (i, path) in paths.iter().enumerate() {
        let read = MerlFile::read(path)?;
        let again = crate::synth::material(seed, i as u64, shape).table;
        if read
            .values
            .iter()
            .map(|v| v.to_bits())
            .ne(again.values.iter().map(|v| v.to_bits()))
        {
            return Err(Error::format(
                path,
                12,
                "read-back differs from the generated table",
            ));
        }
    }
    report(
        out,
        format_args!(
            "read back {} tables: bit-identical to the generator\n",
            paths.len()
        ),
    )?;
    let first = &paths[0];
    let table = MerlFile::read(first)?;
    report(out, format_args!("{}\n", describe_merl(first, &table)))?;
    let (wi, wo) = ([0.3, 0.1, 0.948_683_3], [-0.25, -0.05, 0.966_953_0]);
    for interp in [Interpolation::Nearest, Interpolation::Trilinear] {
        let rgb = TableBrdf::new(table.table(), interp).eval_f64(wo, wi);
        report(
            out,
            format_args!(
                "{interp:?} lookup at wi={wi:?} wo={wo:?}: {:.6} {:.6} {:.6} sr^-1\n",
                rgb[0], rgb[1], rgb[2]
            ),
        )?;
    }

    // Fit a 2-D manifold, then evaluate and bake materials from the model.
    let model_path = out_dir.join("demo.gpb");
    let opts = crate::fit::FitOptions {
        dim: 2,
        max_evals: 5000,
        ..Default::default()
    };
    fit(
        std::slice::from_ref(&tables),
        &model_path,
        &opts,
        progress,
        out,
    )?;
    let far = with_model(&model_path, true, |model| {
        pictures(out_dir, &model_path, model, (wi, wo), out)
    })?;
    // The paper's construction beside it: the same materials, the same path.
    let linear_path = out_dir.join("demo-linear.gpb");
    let linear = crate::fit::FitOptions {
        dim: 2,
        max_evals: 5000,
        ..crate::fit::FitOptions::paper()
    };
    fit(&[tables], &linear_path, &linear, progress, out)?;
    map_and_path(out_dir, &linear_path, &far, "-linear", out)?;
    report(
        out,
        format_args!(
            "everything is in {}: tables/ (with materials.json), demo.gpb (the default softplus space), \
             halfway.binary, map.png, path.png, and demo-linear.gpb, map-linear.png, path-linear.png \
             (the paper's linear space)\n",
            out_dir.display()
        ),
    )
}

/// The latent map and the path between two materials (by name) of the model at `model_path`,
/// as `map{suffix}.png` and `path{suffix}.png`.
fn map_and_path(
    out_dir: &Path,
    model_path: &Path,
    (from, to): &(String, String),
    suffix: &str,
    out: &mut dyn Write,
) -> Result<()> {
    map(
        model_path,
        MapOptions::default(),
        &out_dir.join(format!("map{suffix}.png")),
        out,
    )?;
    path(
        model_path,
        from,
        to,
        8,
        80,
        &out_dir.join(format!("path{suffix}.png")),
        out,
    )
    .map(drop)
}

/// The demo's second half: materials from the model, a bake, the map and a path from the first
/// material to the one farthest from it, whose names it returns.
fn pictures(
    out_dir: &Path,
    model_path: &Path,
    model: &gp_core::Model<'_>,
    (wi, wo): ([f64; 3], [f64; 3]),
    out: &mut dyn Write,
) -> Result<(String, String)> {
    let point = |i: usize| model.latent_point(i).unwrap_or_default().to_vec();
    let (a, b) = (point(0), point(1));
    let mid: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect();
    let (wi32, wo32) = (wi.map(|v| v as f32), wo.map(|v| v as f32));
    for (what, latent) in [
        (model.material_name(0).unwrap_or("?"), &a),
        ("halfway to the next material", &mid),
    ] {
        let m: gp_core::Material<'_, 32> =
            gp_core::Material::new(model, latent, gp_core::MaterialOptions::default())
                .map_err(|e| Error::core(model_path.display(), e))?;
        let rgb = m.eval(wo32, wi32);
        report(
            out,
            format_args!(
                "model at {what} ({:+.3}, {:+.3}): {:.6} {:.6} {:.6} sr^-1 from {} rows\n",
                latent[0],
                latent[1],
                rgb[0],
                rgb[1],
                rgb[2],
                m.rows().len()
            ),
        )?;
    }
    let baked = out_dir.join("halfway.binary");
    let mid_text = format!("{},{}", mid[0], mid[1]);
    bake(model_path, &mid_text, &baked, 32, out)?;

    // Pictures: the latent map, and a path from the first material to the one farthest from it.
    let distance = |i: usize| {
        let p = point(i);
        p.iter().zip(&a).map(|(x, y)| (x - y).powi(2)).sum::<f64>()
    };
    let far = (1..model.material_count())
        .max_by(|&i, &j| distance(i).total_cmp(&distance(j)))
        .unwrap_or(0);
    let name = |i: usize| model.material_name(i).unwrap_or("?").to_string();
    let ends = (name(0), name(far));
    map_and_path(out_dir, model_path, &ends, "", out)?;
    Ok(ends)
}
