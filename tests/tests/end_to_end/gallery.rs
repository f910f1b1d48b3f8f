//! `gp-train gallery` against independent truth: every tile of gallery.png is the render its
//! answer key says (a measured tile is its own MERL file rendered through `TableBrdf`, a manifold
//! tile the model's material at the key's latent point); the key holds 11 manifold points that
//! pass the plausibility rule, re-measured here from the input files, and 4 real materials; the
//! same seed draws the same bytes; bad paths are named. The classifier tells two separated
//! Gaussian clouds apart and not two draws of one cloud, and a Lambertian material's features
//! are their closed form.

use std::path::{Path, PathBuf};

use gp_core::{Brdf, FnBrdf, Interpolation, Material, MaterialOptions, Model, TableBrdf};
use gp_train::brdf::albedo::{check_angles, directional_albedo, Quadrature};
use gp_train::cli::gallery::gallery;
use gp_train::fit::gram::cosine_weight;
use gp_train::fit::FitOptions;
use gp_train::io::merl::MerlFile;
use gp_train::picture::render::{render_with, tone_map};
use gp_train::progress::Progress;
use gp_train::random::SplitMix64;
use gp_train::report::gallery::classifier::cross_validate;
use gp_train::report::gallery::features::{Features, ALBEDO_ANGLES};
use gp_train::report::gallery::{view, GalleryOptions, COLUMNS, ROWS, SAMPLING};
use gpbrdf_tests::{fitted, latent_of, scratch_dir};

const SIZE: usize = 24;

fn options(seed: u64) -> GalleryOptions {
    GalleryOptions {
        seed,
        size: SIZE,
        classifier_points: 12,
    }
}

/// A default-construction model of 8 synthetic materials: (folder, tables, model path).
fn model(tag: &str) -> (PathBuf, Vec<PathBuf>, PathBuf) {
    let opts = FitOptions {
        max_evals: 300,
        ..FitOptions::default()
    };
    let (dir, paths, _) = fitted(tag, 8, "16x16x32", opts);
    let model = dir.join("m.gpb");
    (dir, paths, model)
}

fn read_png(path: &Path) -> (usize, usize, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width as usize, info.height as usize, buf)
}

/// Tile k of a grid image, as tone-mapped RGB bytes.
fn tile(image: &[u8], width: usize, k: usize) -> Vec<u8> {
    let (x0, y0) = ((k % COLUMNS) * SIZE, (k / COLUMNS) * SIZE);
    (0..SIZE)
        .flat_map(|y| {
            let at = ((y0 + y) * width + x0) * 3;
            image[at..at + 3 * SIZE].to_vec()
        })
        .collect()
}

fn largest_albedo(brdf: &(impl Brdf + ?Sized)) -> f64 {
    check_angles()
        .into_iter()
        .flat_map(|t| directional_albedo(brdf, t, Quadrature::STANDARD))
        .fold(0.0, f64::max)
}

#[test]
fn the_answer_key_matches_the_images() {
    let (dir, paths, model_path) = model("gallery-key");
    let out = dir.join("g");
    gallery(
        &model_path,
        &out,
        &options(5),
        &Progress::hidden(),
        &mut Vec::new(),
    )
    .unwrap();
    let key: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("key.json")).unwrap()).unwrap();
    let key = key.as_array().unwrap();
    let (width, height, image) = read_png(&out.join("gallery.png"));
    assert_eq!((width, height), (COLUMNS * SIZE, ROWS * SIZE));
    assert_eq!(key.len(), 15);
    let classifier: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("classifier.json")).unwrap()).unwrap();
    assert_eq!(classifier["counts"], serde_json::json!([8, 12]));

    let bytes = std::fs::read(&model_path).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let file_of = |name: &str| {
        paths
            .iter()
            .find(|p| p.file_stem().unwrap() == name)
            .cloned()
    };
    let index_of = |name: &str| {
        (0..model.material_count())
            .find(|&i| model.material_name(i) == Some(name))
            .unwrap()
    };
    let lookups = MaterialOptions {
        interpolation: Interpolation::Trilinear,
        ..MaterialOptions::default()
    };
    let view = view(SIZE);
    let (mut measured, mut manifold) = (Vec::new(), 0);
    for (k, entry) in key.iter().enumerate() {
        assert_eq!(entry["tile"], k);
        let got = tile(&image, width, k);
        match entry["kind"].as_str().unwrap() {
            "measured" => {
                let name = entry["name"].as_str().unwrap();
                let file = file_of(name).unwrap_or_else(|| panic!("{name} is no input"));
                let merl = MerlFile::read(&file).unwrap();
                let want = tone_map(&render_with(
                    &view,
                    &TableBrdf::new(merl.table(), Interpolation::Trilinear),
                    SAMPLING,
                ));
                // The model stores the row in f32 (in its data space): at most one 8-bit level.
                let worst = got
                    .iter()
                    .zip(&want)
                    .map(|(a, b)| a.abs_diff(*b))
                    .max()
                    .unwrap();
                assert!(worst <= 1, "tile {k} ({name}) differs by {worst} levels");
                assert!(entry.get("latent").is_none());
                measured.push(name.to_string());
            }
            "manifold" => {
                manifold += 1;
                let x: Vec<f64> = entry["latent"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap())
                    .collect();
                let m: Material<'_, 256> = Material::new(&model, &x, lookups).unwrap();
                assert_eq!(got, tone_map(&render_with(&view, &m, SAMPLING)), "tile {k}");
                // On the segment between its endpoints, t in [0.25, 0.75].
                let (from, to) = (
                    index_of(entry["from"].as_str().unwrap()),
                    index_of(entry["to"].as_str().unwrap()),
                );
                let t = entry["t"].as_f64().unwrap();
                assert!((0.25..=0.75).contains(&t));
                let (a, b) = (latent_of(&model, from), latent_of(&model, to));
                for d in 0..x.len() {
                    assert!((x[d] - (a[d] + t * (b[d] - a[d]))).abs() < 1e-12);
                }
                // The plausibility rule, measured here: the endpoints' albedos from their files,
                // the point's of its clamped trilinear lookups, negative energy from bin values.
                let albedo_of = |i: usize| {
                    let f = MerlFile::read(&paths[i]).unwrap();
                    largest_albedo(&TableBrdf::new(f.table(), Interpolation::Trilinear))
                };
                let (ea, eb) = (albedo_of(from), albedo_of(to));
                let albedo = largest_albedo(&m);
                assert!(albedo <= 1.0 + 1e-3, "tile {k}: albedo {albedo}");
                assert!(
                    albedo >= 0.9 * ea.min(eb) * 0.99 && albedo <= 1.1 * ea.max(eb) * 1.01,
                    "tile {k}: albedo {albedo} against endpoints {ea}, {eb}"
                );
                let raw: Material<'_, 256> = Material::new(
                    &model,
                    &x,
                    MaterialOptions {
                        clamp_negative: false,
                        threshold: 0.0,
                        ..lookups
                    },
                )
                .unwrap();
                let shape = model.table_shape();
                let (mut neg, mut all) = (0.0, 0.0);
                for b in 0..shape.bins() {
                    let Some(rgb) = raw.bin_value(b) else {
                        continue;
                    };
                    for v in rgb {
                        let e = v * v * cosine_weight(shape, b);
                        all += e;
                        neg += if v < 0.0 { e } else { 0.0 };
                    }
                }
                assert!(neg <= 0.01 * all, "tile {k}: negative energy {}", neg / all);
            }
            other => panic!("tile {k}: kind {other}"),
        }
    }
    assert_eq!((manifold, measured.len()), (11, 4));
    measured.sort();
    measured.dedup();
    assert_eq!(measured.len(), 4, "four different materials");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_same_seed_draws_the_same_gallery_on_any_thread_count() {
    let (dir, _, model_path) = model("gallery-seed");
    let run = |seed: u64, name: &str| {
        let out = dir.join(name);
        gallery(
            &model_path,
            &out,
            &options(seed),
            &Progress::hidden(),
            &mut Vec::new(),
        )
        .unwrap();
        let read = |f: &str| std::fs::read(out.join(f)).unwrap();
        (
            read("gallery.png"),
            read("key.json"),
            read("classifier.json"),
        )
    };
    let (a, c) = (run(2, "a"), run(3, "c"));
    // Again on one thread: the same bytes whatever the thread count.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = pool.install(|| run(2, "b"));
    assert!(a == b, "the same seed gives byte-identical outputs");
    assert_ne!(a.1, c.1, "another seed, another key");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_paths_are_named() {
    let dir = scratch_dir("gallery-bad");
    let missing = dir.join("no-such-model.gpb");
    let e = gallery(
        &missing,
        &dir.join("g"),
        &options(1),
        &Progress::hidden(),
        &mut Vec::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("no-such-model.gpb"), "{e}");
    let (mdir, _, model_path) = model("gallery-bad-out");
    // A folder below a regular file cannot be made, even by root.
    let file = mdir.join("plain-file");
    std::fs::write(&file, b"x").unwrap();
    // A classifier sample beyond the bound is refused before anything is measured.
    let e = gallery(
        &model_path,
        &mdir.join("g"),
        &GalleryOptions {
            classifier_points: 5000,
            ..options(1)
        },
        &Progress::hidden(),
        &mut Vec::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("--classifier-points 5000"), "{e}");
    for out in [file.join("g"), file.clone()] {
        let e = gallery(
            &model_path,
            &out,
            &options(1),
            &Progress::hidden(),
            &mut Vec::new(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("plain-file"), "{e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&mdir).unwrap();
}

/// `count` points of a Gaussian cloud of `dim` coordinates centred at `centre` (unit variance).
fn cloud(r: &mut SplitMix64, count: usize, dim: usize, centre: f64) -> Vec<Vec<f64>> {
    (0..count)
        .map(|_| {
            (0..dim)
                .map(|_| {
                    // Box–Muller.
                    let (u, v) = (r.unit().max(1e-300), r.unit());
                    centre + (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
                })
                .collect()
        })
        .collect()
}

#[test]
fn the_classifier_tells_separated_clouds_apart() {
    let mut r = SplitMix64::new(11, 0);
    // Centres 4 standard deviations apart along each of 3 axes: a Bayes accuracy above 0.999.
    let mut samples = cloud(&mut r, 100, 3, -2.0);
    samples.extend(cloud(&mut r, 100, 3, 2.0));
    let labels: Vec<bool> = (0..200).map(|i| i >= 100).collect();
    let cv = cross_validate(&samples, &labels, 10, 1, 1.0).unwrap();
    assert!(cv.accuracy >= 0.95, "{cv:?}");
    assert_eq!((cv.total, cv.counts, cv.folds), (200, [100, 100], 10));
}

#[test]
fn the_classifier_cannot_tell_one_distribution_from_itself() {
    // Cross-validated accuracies scatter more than a binomial count (the predictions of one
    // fold share a fit): for this set-up, 0.497 ± 0.047 over 300 draws against a binomial
    // 0.035. So the mean of 10 draws is held to 0.5 ± 3 standard errors of that mean, each
    // draw's reported error to the binomial one, and each draw to 0.5 ± 3 of its own scatter.
    let draws: Vec<f64> = (0..10)
        .map(|seed| {
            let mut r = SplitMix64::new(seed, 0);
            let samples = cloud(&mut r, 200, 5, 0.0);
            let labels: Vec<bool> = (0..200).map(|i| i % 2 == 1).collect();
            let cv = cross_validate(&samples, &labels, 10, seed, 1.0).unwrap();
            let binomial = (cv.accuracy * (1.0 - cv.accuracy) / 200.0).sqrt();
            assert!((cv.standard_error - binomial).abs() < 1e-12, "{cv:?}");
            assert_eq!(cv.chance, 0.5);
            cv.accuracy
        })
        .collect();
    let k = draws.len() as f64;
    let mean = draws.iter().sum::<f64>() / k;
    let sd = (draws.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (k - 1.0)).sqrt();
    assert!((mean - 0.5).abs() <= 3.0 * sd / k.sqrt(), "{draws:?}");
    for a in &draws {
        assert!((a - 0.5).abs() <= 3.0 * 0.047, "{draws:?}");
    }
    // Too few of a class for two folds is an error, not a panic.
    assert!(cross_validate(&[vec![0.0], vec![1.0]], &[false, false], 10, 1, 1.0).is_err());
}

#[test]
fn a_lambertian_material_has_its_closed_form_features() {
    let a = [0.6, 0.3, 0.1];
    let lambert = FnBrdf::new(move |_wo, _wi| a.map(|v| v / std::f64::consts::PI));
    let f = Features::of(&lambert);
    let lum = 0.2126 * a[0] + 0.7152 * a[1] + 0.0722 * a[2];
    for (k, got) in f.albedo.iter().enumerate() {
        assert!(
            (got - lum).abs() <= 1e-3 * lum,
            "albedo at {}°: {got} against {lum}",
            ALBEDO_ANGLES[k]
        );
    }
    assert!((f.fresnel_rise - 1.0).abs() < 1e-12, "{f:?}");
    assert!((f.specular_strength - 1.0).abs() < 1e-12, "{f:?}");
    assert_eq!(
        f.lobe_width,
        std::f64::consts::FRAC_PI_2,
        "no lobe above the floor"
    );
    let sum: f64 = a.iter().sum();
    assert!((f.chromaticity[0] - a[0] / sum).abs() < 1e-9, "{f:?}");
    assert!((f.chromaticity[1] - a[2] / sum).abs() < 1e-9, "{f:?}");
}
