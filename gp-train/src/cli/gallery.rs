//! `gp-train gallery`: fifteen spheres, eleven of them manifold materials and four measured
//! ones, with the answer key, and a classifier's attempt at telling the two kinds apart
//! ([`crate::report::gallery`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::output::{report, write_json};
use crate::error::{Error, Result};
use crate::io::atomic::create_dir;
use crate::model_file::open::with_model;
use crate::progress::Progress;
use crate::report::gallery::{gallery as draw, Gallery, GalleryOptions, TileKind};

/// `gp-train gallery`.
#[derive(clap::Args)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Output folder: gallery.png, key.json, classifier.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the points, the measured tiles, their order and the classifier's folds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Width and height of each tile, in pixels (8..=1024).
    #[arg(long, default_value_t = 128)]
    pub size: usize,
    /// Interior points the classifier compares with the training materials.
    #[arg(long, default_value_t = 100)]
    pub classifier_points: usize,
}

/// Runs `gp-train gallery`.
pub fn run(a: Args, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    let options = GalleryOptions {
        seed: a.seed,
        size: a.size,
        classifier_points: a.classifier_points,
    };
    gallery(&a.model, &a.out, &options, progress, out).map(drop)
}

/// Draws the gallery of the model at `model_path` into `dir` (`gallery.png`, `key.json`,
/// `classifier.json`) and prints the classifier's figures.
pub fn gallery(
    model_path: &Path,
    dir: &Path,
    options: &GalleryOptions,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<Gallery> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::InvalidArgument(format!(
            "--out {} is a file, not a folder",
            dir.display()
        )));
    }
    // A folder that cannot be made fails before the work.
    create_dir(dir)?;
    let g = with_model(model_path, false, |model| {
        draw(model, options, progress).map_err(|e| match e {
            // Say which model the points or the classifier failed on.
            Error::Inputs(m) => Error::Inputs(format!("{}: {m}", model_path.display())),
            Error::InvalidArgument(m) => {
                Error::InvalidArgument(format!("{}: {m}", model_path.display()))
            }
            other => other,
        })
    })?;
    let png = dir.join("gallery.png");
    g.image.write_png(&png)?;
    report(out, format_args!("wrote {}\n", png.display()))?;
    write_json(&dir.join("key.json"), &g.key, out)?;
    write_json(&dir.join("classifier.json"), &g.classifier, out)?;
    let c = &g.classifier;
    let cv = &c.cross_validation;
    let measured = g
        .key
        .iter()
        .filter(|t| t.kind == TileKind::Measured)
        .count();
    report(
        out,
        format_args!(
            "gallery: {} tiles ({} manifold, {measured} measured); {} plausible points from {} candidates\n\
             classifier ({} measured against {} manifold, {}-fold logistic regression, λ = {}): \
             accuracy {:.3} ± {:.3} ({} of {}; chance {:.3})\nfeatures: {}\n",
            g.key.len(),
            g.key.len() - measured,
            c.manifold.max(crate::report::gallery::MANIFOLD_TILES),
            c.candidates,
            c.measured,
            c.manifold,
            cv.folds,
            cv.lambda,
            cv.accuracy,
            cv.standard_error,
            cv.correct,
            cv.total,
            cv.chance,
            c.features.join(", ")
        ),
    )?;
    Ok(g)
}
