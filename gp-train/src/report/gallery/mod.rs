//! The gallery: "can you tell which are measured?" (after Soler et al. 2018's figure of eleven
//! manifold materials and four measured ones rendered alike), and a classifier that asks the
//! same question of a few hundred materials.
//!
//! Fifteen spheres in a 5 × 3 grid: [`MANIFOLD_TILES`] at interior points that pass the
//! plausibility rule ([`plausible_points`]) and [`MEASURED_TILES`] training materials drawn at
//! random, shuffled with the seed. Every tile is rendered with [`view`] (studio lights and the
//! overcast `dome`, importance-sampled: [`SAMPLING`]) at the gallery's size, through the model's
//! material at its latent point with the map's lookups (at a training point that is the stored
//! row), and tone-mapped. The
//! answer key lists every tile's kind, and its name or latent point.
//!
//! The classifier ([`classifier`]) compares the [`features`] of every training material with
//! those of `classifier_points` plausible interior points.

pub mod classifier;
pub mod features;

use gp_core::{Interpolation, Material, MaterialOptions, Model, EXACT_CAPACITY};
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::picture::canvas::Canvas;
use crate::picture::render::{render_with, tone_map, EnvironmentSampling, View};
use crate::progress::Progress;
use crate::random::SplitMix64;
use crate::report::plausibility::{material_albedos, plausible_points};
use classifier::{cross_validate, CrossValidation, FOLDS, LAMBDA};
use features::{Features, FEATURE_NAMES};

/// Tiles per row.
pub const COLUMNS: usize = 5;
/// Rows of tiles.
pub const ROWS: usize = 3;
/// Tiles at interior points of the manifold.
pub const MANIFOLD_TILES: usize = 11;
/// Tiles of training materials.
pub const MEASURED_TILES: usize = 4;
/// The most interior points the classifier compares (each is measured over every bin).
pub const MAX_CLASSIFIER_POINTS: usize = 4096;

/// What to draw and measure.
#[derive(Clone, Copy, Debug)]
pub struct GalleryOptions {
    /// Seed of the points, the measured tiles, the tile order and the folds.
    pub seed: u64,
    /// Width and height of each tile, in pixels.
    pub size: usize,
    /// Interior points the classifier compares with the training materials.
    pub classifier_points: usize,
}

impl Default for GalleryOptions {
    fn default() -> Self {
        GalleryOptions {
            seed: 1,
            size: 128,
            classifier_points: 100,
        }
    }
}

/// What a tile shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TileKind {
    /// A training material.
    Measured,
    /// A point between two training materials.
    Manifold,
}

/// One entry of the answer key (`key.json`).
#[derive(Clone, Debug, Serialize)]
pub struct KeyTile {
    /// Position in the grid, row by row from 0.
    pub tile: usize,
    /// Measured or manifold.
    pub kind: TileKind,
    /// A measured tile's material name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A manifold tile's latent point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latent: Option<Vec<f64>>,
    /// A manifold tile's endpoints' names: latent = x_from + t (x_to − x_from).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
    /// The second endpoint's name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub to: Option<String>,
    /// Where between the endpoints.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
}

/// The classifier's report (`classifier.json`).
#[derive(Clone, Debug, Serialize)]
pub struct ClassifierReport {
    /// The cross-validation's figures; class 0 is measured, class 1 manifold.
    #[serde(flatten)]
    pub cross_validation: CrossValidation,
    /// Training materials compared.
    pub measured: usize,
    /// Interior points compared.
    pub manifold: usize,
    /// Candidate points measured to find the plausible ones.
    pub candidates: usize,
    /// The seed of the folds (and of the points).
    pub seed: u64,
    /// The features' names, in the classifier's order.
    pub features: Vec<String>,
}

/// A drawn gallery.
#[derive(Clone, Debug)]
pub struct Gallery {
    /// The grid of tiles.
    pub image: Canvas,
    /// The answer key, in tile order.
    pub key: Vec<KeyTile>,
    /// The classifier check.
    pub classifier: ClassifierReport,
}

/// The lookups of every tile and feature: the map's ([`crate::picture::render::render_latent`]).
const LOOKUP: MaterialOptions = MaterialOptions {
    capacity: usize::MAX,
    threshold: 1e-6,
    interpolation: Interpolation::Trilinear,
    clamp_negative: true,
    use_rows: false,
};

/// The gallery's view: [`crate::report::evaluate::view`]'s studio lights and samples at `size`
/// pixels under the overcast `dome`. The `sky`'s small sun (radiance 40) is found by few of
/// the 16 directions per sub-pixel, which speckles every sphere on its side with white dots.
pub fn view(size: usize) -> View {
    View {
        size,
        environment: Some(std::sync::Arc::new(crate::picture::environments::dome())),
        ..crate::report::evaluate::view()
    }
}

/// How every tile integrates the environment: by the BRDF's own importance sampling. With
/// cosine-weighted directions few land in a glossy lobe, which speckles glossy spheres.
pub const SAMPLING: EnvironmentSampling = EnvironmentSampling::Importance;

/// Draws the gallery of `model` and runs the classifier check.
pub fn gallery(
    model: &Model<'_>,
    options: &GalleryOptions,
    progress: &Progress,
) -> Result<Gallery> {
    let n = model.material_count();
    if n < MEASURED_TILES {
        return Err(Error::InvalidArgument(format!(
            "a gallery shows {MEASURED_TILES} training materials; the model has {n}"
        )));
    }
    if !(8..=1024).contains(&options.size) {
        return Err(Error::InvalidArgument(format!(
            "--size {} must be in 8..=1024",
            options.size
        )));
    }
    if !(2..=MAX_CLASSIFIER_POINTS).contains(&options.classifier_points) {
        return Err(Error::InvalidArgument(format!(
            "--classifier-points {} must be in 2..={MAX_CLASSIFIER_POINTS}",
            options.classifier_points
        )));
    }
    let core = |e| Error::core("gallery", e);
    let spinner = progress.spinner("albedo of the training materials");
    let albedos = material_albedos(model).map_err(core)?;
    spinner.finish_and_clear();
    let spinner = progress.spinner("plausible points");
    let wanted = MANIFOLD_TILES.max(options.classifier_points);
    let plausible = plausible_points(model, wanted, options.seed, &albedos)?;
    spinner.finish_and_clear();
    let latent_of = |i: usize| model.latent_point(i).unwrap_or_default().to_vec();
    let name_of = |i: usize| model.material_name(i).unwrap_or_default().to_string();
    let between = |from: usize, to: usize, t: f64| -> Vec<f64> {
        let (a, b) = (latent_of(from), latent_of(to));
        a.iter().zip(&b).map(|(x, y)| x + t * (y - x)).collect()
    };

    // The tiles: four training materials and eleven plausible points, shuffled.
    let mut r = SplitMix64::new(options.seed, 0x6A11);
    let mut materials: Vec<usize> = (0..n).collect();
    r.shuffle(&mut materials);
    let mut tiles: Vec<(KeyTile, Vec<f64>)> = materials[..MEASURED_TILES]
        .iter()
        .map(|&i| {
            let tile = KeyTile {
                tile: 0,
                kind: TileKind::Measured,
                name: Some(name_of(i)),
                latent: None,
                from: None,
                to: None,
                t: None,
            };
            (tile, latent_of(i))
        })
        .chain(plausible.points[..MANIFOLD_TILES].iter().map(|p| {
            let x = between(p.from, p.to, p.t);
            let tile = KeyTile {
                tile: 0,
                kind: TileKind::Manifold,
                name: None,
                latent: Some(x.clone()),
                from: Some(name_of(p.from)),
                to: Some(name_of(p.to)),
                t: Some(p.t),
            };
            (tile, x)
        }))
        .collect();
    r.shuffle(&mut tiles);
    let (mut key, latents): (Vec<KeyTile>, Vec<Vec<f64>>) = tiles.into_iter().unzip();
    for (k, tile) in key.iter_mut().enumerate() {
        tile.tile = k;
    }

    let bar = progress.bar(key.len() as u64, "gallery");
    let view = view(options.size);
    let mut image = Canvas::new(COLUMNS * options.size, ROWS * options.size, [0; 3]);
    let mut scratch = vec![0.0; n];
    for (k, x) in latents.iter().enumerate() {
        let m: Material<'_, EXACT_CAPACITY> =
            Material::new_with_scratch(model, x, LOOKUP, &mut scratch).map_err(core)?;
        let radiance = render_with(&view, &m, SAMPLING);
        let (col, row) = (k % COLUMNS, k / COLUMNS);
        image.blit(
            (col * options.size) as i64,
            (row * options.size) as i64,
            options.size,
            options.size,
            &tone_map(&radiance),
        );
        bar.inc(1);
    }
    bar.finish_and_clear();

    // The classifier: every training material against the plausible points.
    let bar = progress.bar(
        (n + options.classifier_points) as u64,
        "classifier features",
    );
    let points: Vec<Vec<f64>> = (0..n)
        .map(latent_of)
        .chain(
            plausible.points[..options.classifier_points]
                .iter()
                .map(|p| between(p.from, p.to, p.t)),
        )
        .collect();
    let samples = points
        .par_iter()
        .map(|x| {
            let mut scratch = vec![0.0; n];
            let m: Material<'_, EXACT_CAPACITY> =
                Material::new_with_scratch(model, x, LOOKUP, &mut scratch).map_err(core)?;
            bar.inc(1);
            Ok(Features::of(&m).vector())
        })
        .collect::<Result<Vec<_>>>()?;
    bar.finish_and_clear();
    let labels: Vec<bool> = (0..samples.len()).map(|i| i >= n).collect();
    let cross_validation = cross_validate(&samples, &labels, FOLDS, options.seed, LAMBDA)?;
    Ok(Gallery {
        image,
        key,
        classifier: ClassifierReport {
            cross_validation,
            measured: n,
            manifold: options.classifier_points,
            candidates: plausible.candidates,
            seed: options.seed,
            features: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
        },
    })
}
