//! The perceptual evaluation against truths known without it: ΔE of grey spheres under a uniform
//! sky from the CIELAB formula, the cube-root metric of Lambertian materials in closed form, and
//! a one-parameter family (one lobe's roughness) whose true order the distance must follow along
//! its fitted 1-D manifold.

use std::sync::Arc;

use gp_core::{FnBrdf, Model};
use gp_train::brdf::tabulate::{parse_resolution, tabulate};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;
use gp_train::picture::render::{render, Environment, View};
use gp_train::progress::Progress;
use gp_train::report::perceptual::metrics::{delta_e, sphere_pixels};
use gp_train::report::perceptual::{perceptual, PerceptualOptions, PerceptualReport};
use gp_train::synth::lobes::Distribution;
use gp_train::synth::material::{Diffuse, Fresnel, MaterialParams, SpecularLobe};
use gpbrdf_tests::scratch_dir;

/// L* of a grey of luminance Y (CIE 1976, Y > 216/24389).
fn lightness(y: f64) -> f64 {
    assert!(y > 216.0 / 24389.0);
    116.0 * y.cbrt() - 16.0
}

/// A sphere of a grey Lambertian material of albedo `a` under uniform radiance `sky`: every
/// pixel's centre sample is exactly a · sky with cosine-weighted sampling.
fn grey_sphere(a: f64, sky: f64) -> Vec<[f64; 3]> {
    let view = View {
        size: 24,
        samples: 1,
        lights: Vec::new(),
        environment: Some(Arc::new(Environment::uniform([sky; 3]))),
        environment_samples: 4,
    };
    render(
        &view,
        &FnBrdf::new(move |_, _| [a / std::f64::consts::PI; 3]),
    )
}

#[test]
fn delta_e_of_a_scaled_grey_sphere_is_the_lightness_difference() {
    let pixels = sphere_pixels(24);
    let (a, sky) = (0.4, 1.0);
    let base = grey_sphere(a, sky);
    assert_eq!(delta_e(&base, &base, &pixels), 0.0);
    for k in [0.5, 2.0, 3.0] {
        let scaled = grey_sphere(k * a, sky);
        // The display shows x / (1 + x) of radiance x; grey has no chroma, so ΔE = |ΔL*|.
        let shown = |x: f64| x / (1.0 + x);
        let want = (lightness(shown(k * a * sky)) - lightness(shown(a * sky))).abs();
        let got = delta_e(&base, &scaled, &pixels);
        assert!((got - want).abs() < 1e-6 * want, "k = {k}: {got} vs {want}");
        assert_eq!(got, delta_e(&scaled, &base, &pixels), "symmetric");
    }
}

#[test]
fn delta_e_is_symmetric_for_coloured_images() {
    let pixels = sphere_pixels(4);
    let a: Vec<[f64; 3]> = (0..16).map(|k| [0.1 * k as f64, 0.5, 2.0]).collect();
    let b: Vec<[f64; 3]> = (0..16).map(|k| [0.3, 0.05 * k as f64, 0.7]).collect();
    let (ab, ba) = (delta_e(&a, &b, &pixels), delta_e(&b, &a, &pixels));
    assert!(ab > 1.0);
    assert!((ab - ba).abs() <= 1e-12 * ab, "{ab} vs {ba}");
}

/// Writes `materials` as MERL files in a fresh folder and fits them (default construction).
fn fit(tag: &str, dim: usize, materials: &[MerlFile]) -> Vec<u8> {
    let dir = scratch_dir(tag);
    let db = dir.join("db");
    std::fs::create_dir_all(&db).unwrap();
    for (k, m) in materials.iter().enumerate() {
        m.write(&db.join(format!("m{k:02}.binary"))).unwrap();
    }
    let model = dir.join("m.gpb");
    let opts = FitOptions {
        dim,
        max_evals: 400,
        ..FitOptions::default()
    };
    fit_to_file(&[db], &model, &opts, &Progress::hidden()).unwrap();
    std::fs::read(&model).unwrap()
}

fn measure(bytes: &[u8], options: &PerceptualOptions) -> PerceptualReport {
    let model = Model::from_bytes(bytes).unwrap();
    perceptual(&model, options, &Progress::hidden()).unwrap()
}

#[test]
fn the_cube_root_distance_between_lambertian_materials_is_the_closed_form() {
    let shape = parse_resolution("8x8x16").unwrap();
    let albedos = [0.1, 0.3, 0.8];
    let tables: Vec<MerlFile> = albedos
        .iter()
        .map(|&a| tabulate(shape, move |_| [a / std::f64::consts::PI; 3]))
        .collect();
    let bytes = fit("perceptual-lambert", 1, &tables);
    let report = measure(
        &bytes,
        &PerceptualOptions {
            pairs: 12,
            steps: 2,
            bin_stride: 1,
            ..PerceptualOptions::default()
        },
    );
    // mean over valid bins (both directions above the horizon) of (cos θi / π)^⅔, from the
    // bins' own angles.
    let (mut sum, mut count) = (0.0, 0);
    for b in 0..shape.bins() {
        let (wi, wo) = shape.bin_angles(shape.bin_at(b)).to_directions();
        if wi[2] > 0.0 && wo[2] > 0.0 {
            sum += (wi[2] / std::f64::consts::PI).powf(2.0 / 3.0);
            count += 1;
        }
    }
    let mean = sum / count as f64;
    for s in report.samples.iter().filter(|s| s.t == 1.0) {
        let (a, b) = (albedos[s.from], albedos[s.to]);
        let want = (a.cbrt() - b.cbrt()).abs() * mean.sqrt();
        assert!(
            (s.cube_root - want).abs() < 1e-5 * want,
            "{} → {}: {} vs {want}",
            s.from,
            s.to,
            s.cube_root
        );
    }
    assert!(report
        .samples
        .iter()
        .filter(|s| s.t == 0.0)
        .all(|s| s.cube_root == 0.0 && s.delta_e == 0.0));
}

#[test]
fn distance_along_a_fitted_roughness_sweep_follows_t() {
    let shape = parse_resolution("32x32x64").unwrap();
    let count = 8;
    let tables: Vec<MerlFile> = (0..count)
        .map(|k| {
            let alpha = 0.06 * (0.5f64 / 0.06).powf(k as f64 / (count - 1) as f64);
            let m = MaterialParams {
                family: "plastic".into(),
                diffuse: Diffuse::Lambert { albedo: [0.2; 3] },
                lobes: vec![SpecularLobe {
                    distribution: Distribution::Ggx,
                    alpha,
                    fresnel: Fresnel::Schlick { f0: 0.5 },
                    tint: [1.0; 3],
                }],
                retro: None,
                sheen: None,
                energy_scale: 1.0,
            };
            tabulate(shape, move |s| m.eval(s.wo, s.wi))
        })
        .collect();
    let bytes = fit("perceptual-roughness", 1, &tables);
    let report = measure(
        &bytes,
        &PerceptualOptions {
            pairs: 16,
            ..PerceptualOptions::default()
        },
    );
    for (name, a) in [("ΔE", report.delta_e), ("cube root", report.cube_root)] {
        assert!(a.path_spearman >= 0.95, "{name}: {a:?}");
    }
}
