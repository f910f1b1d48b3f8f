//! Sphere renders checked for structure, not bytes: the same image through a model and through
//! the MERL file it was fitted from; the cosine law on a white diffuse sphere; a near-mirror
//! highlight where the reflection law puts it.

use gp_core::{Interpolation, Material, MaterialOptions, Model, MERL_SHAPE};
use gp_train::fit::FitOptions;
use gp_train::merl::MerlFile;
use gp_train::render::{render, sphere_normal, Light, View};
use gp_train::synth::lobes::Distribution;
use gp_train::synth::material::{Diffuse, Fresnel, MaterialParams, SpecularLobe};
use gp_train::tabulate::tabulate;
use gpbrdf_tests::{fitted, latent_of};

#[test]
fn a_training_material_renders_the_same_through_the_model_and_its_file() {
    let opts = FitOptions {
        max_evals: 300,
        ..FitOptions::default()
    };
    let (dir, paths, bytes) = fitted("render-same", 6, "24x24x48", opts);
    let model = Model::from_bytes(&bytes).unwrap();
    let view = View {
        size: 48,
        samples: 2,
        ..View::default()
    };
    for i in [0, 3] {
        let m: Material<'_, 8> =
            Material::new(&model, &latent_of(&model, i), MaterialOptions::default()).unwrap();
        let file = MerlFile::read(&paths[i]).unwrap();
        let t = file.table();
        let via_model = render(&view, &|wi, wo| {
            m.eval(wi.map(|v| v as f32), wo.map(|v| v as f32))
                .map(|v| v as f64)
        });
        // The file lookup sees the same f32-rounded directions the material does.
        let via_file = render(&view, &|wi, wo| {
            t.eval(
                wi.map(|v| v as f32 as f64),
                wo.map(|v| v as f32 as f64),
                Interpolation::Nearest,
            )
        });
        let worst = via_model
            .iter()
            .zip(&via_file)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-5, "material {i}: pixels differ by {worst:e}");
        assert!(via_file.iter().any(|p| p[0] > 0.0));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_white_diffuse_sphere_follows_the_cosine_law() {
    let rho = 0.8;
    let table = tabulate(MERL_SHAPE, |_| [rho / std::f64::consts::PI; 3]);
    let t = table.table();
    // One light from the camera: radiance = ρ/π · cos θ · E with cos θ = n_z.
    let view = View {
        size: 64,
        samples: 1,
        lights: vec![Light {
            direction: [0.0, 0.0, 1.0],
            irradiance: 2.0,
        }],
    };
    let image = render(&view, &|wi, wo| t.eval(wi, wo, Interpolation::Nearest));
    let mut checked = 0;
    for (k, p) in image.iter().enumerate() {
        let (x, y) = (k % 64, k / 64);
        let (u, v) = ((x as f64 + 0.5) / 32.0 - 1.0, 1.0 - (y as f64 + 0.5) / 32.0);
        if let Some(n) = sphere_normal(u, v) {
            if n[2] > 0.2 {
                let want = rho / std::f64::consts::PI * n[2] * 2.0;
                assert!(
                    (p[1] - want).abs() <= 1e-9 * want,
                    "pixel ({x},{y}): {} vs {want}",
                    p[1]
                );
                checked += 1;
            }
        } else {
            assert_eq!(*p, [0.0; 3], "background must be black");
        }
    }
    assert!(checked > 2000, "{checked}");
}

#[test]
fn a_near_mirror_highlight_sits_where_the_reflection_law_puts_it() {
    let mirror = MaterialParams {
        family: "metal".into(),
        diffuse: Diffuse::None,
        lobes: vec![SpecularLobe {
            distribution: Distribution::Ggx,
            alpha: 0.02,
            fresnel: Fresnel::Schlick { f0: 0.9 },
            tint: [1.0; 3],
        }],
        retro: None,
        sheen: None,
        energy_scale: 1.0,
    };
    let table = tabulate(MERL_SHAPE, |s| mirror.eval(s.wi, s.wo));
    let t = table.table();
    let l = [-0.4f64, 0.3, 0.866];
    let ln = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
    let light = [l[0] / ln, l[1] / ln, l[2] / ln];
    let size = 128;
    let view = View {
        size,
        samples: 1,
        lights: vec![Light {
            direction: light,
            irradiance: 1.0,
        }],
    };
    let image = render(&view, &|wi, wo| t.eval(wi, wo, Interpolation::Trilinear));
    let (best, _) =
        image.iter().enumerate().fold(
            (0, 0.0),
            |(bi, bv), (k, p)| if p[0] > bv { (k, p[0]) } else { (bi, bv) },
        );
    // The mirror normal halves the light and view directions: n* = normalize(L + V).
    let h = [light[0], light[1], light[2] + 1.0];
    let hn = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
    let (u, v) = (h[0] / hn, h[1] / hn);
    let half = size as f64 / 2.0;
    let (want_x, want_y) = ((u + 1.0) * half, (1.0 - v) * half);
    let (x, y) = ((best % size) as f64 + 0.5, (best / size) as f64 + 0.5);
    assert!(
        (x - want_x).abs() <= 2.0 && (y - want_y).abs() <= 2.0,
        "highlight at ({x},{y}), reflection law says ({want_x:.1},{want_y:.1})"
    );
    // And it is a highlight: far brighter than the sphere's average.
    let mean = image.iter().map(|p| p[0]).sum::<f64>() / image.len() as f64;
    assert!(image[best][0] > 50.0 * mean);
}

#[test]
fn a_path_strip_starts_and_ends_at_its_materials() {
    let opts = FitOptions {
        max_evals: 300,
        ..FitOptions::default()
    };
    let (dir, paths, _) = fitted("render-path", 5, "16x16x32", opts);
    let model_path = dir.join("m.gpb");
    let name = |i: usize| paths[i].file_stem().unwrap().to_str().unwrap().to_string();
    let png = dir.join("path.png");
    let mut text = Vec::new();
    let report =
        gp_train::commands::path(&model_path, &name(0), &name(2), 5, 24, &png, &mut text).unwrap();
    assert_eq!(report.neighbour_distances.len(), 4);
    assert!(report
        .neighbour_distances
        .iter()
        .all(|d| d.is_finite() && *d > 0.0));
    assert!(String::from_utf8(text)
        .unwrap()
        .contains("between neighbours"));
    // The ends are the training materials, rendered straight from their files (trilinear).
    let view = View {
        size: 24,
        ..View::default()
    };
    for (k, i) in [(0, 0), (4, 2)] {
        let file = MerlFile::read(&paths[i]).unwrap();
        let t = file.table();
        let want = render(&view, &|wi, wo| {
            t.eval(
                wi.map(|v| v as f32 as f64),
                wo.map(|v| v as f32 as f64),
                Interpolation::Trilinear,
            )
        });
        let worst = report.renders[k]
            .iter()
            .zip(&want)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-5, "end {k} differs by {worst:e}");
    }
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        5 * 24,
        "strip width"
    );
    assert!(gp_train::commands::path(
        &model_path,
        "no-such",
        &name(0),
        5,
        24,
        &png,
        &mut Vec::new()
    )
    .unwrap_err()
    .to_string()
    .contains("it has:"));
    std::fs::remove_dir_all(&dir).unwrap();
}
