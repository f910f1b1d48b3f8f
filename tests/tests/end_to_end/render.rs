//! Sphere renders checked for structure, not bytes: the same image through a model and through
//! the MERL file it was fitted from; the cosine law on a white diffuse sphere; a near-mirror
//! highlight where the reflection law puts it.

use gp_core::{
    Brdf, FnBrdf, Interpolation, Material, MaterialOptions, MerlTable, Model, MERL_SHAPE,
};
use gp_train::brdf::tabulate::tabulate;
use gp_train::fit::FitOptions;
use gp_train::io::merl::MerlFile;
use gp_train::picture::render::{render, sphere_normal, Environment, Light, View};
use gp_train::synth::lobes::Distribution;
use gp_train::synth::material::{Diffuse, Fresnel, MaterialParams, SpecularLobe};
use gpbrdf_tests::{fitted, latent_of};

/// A table looked up in f64 at the f32-rounded directions that a material sees.
fn seen_as_f32<'a>(t: &'a MerlTable<'a, f64>, interp: Interpolation) -> impl Brdf + Sync + 'a {
    FnBrdf::new(move |wo: [f64; 3], wi: [f64; 3]| {
        t.eval(
            wo.map(|v| v as f32 as f64),
            wi.map(|v| v as f32 as f64),
            interp,
        )
    })
}

#[test]
fn a_training_material_renders_the_same_through_the_model_and_its_file() {
    let opts = FitOptions {
        max_evals: 300,
        ..FitOptions::paper()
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
        let via_model = render(
            &view,
            &FnBrdf::new(|wo, wi| {
                m.eval(wo.map(|v| v as f32), wi.map(|v| v as f32))
                    .map(|v| v as f64)
            }),
        );
        // The file lookup sees the same f32-rounded directions the material does.
        let via_file = render(&view, &seen_as_f32(&t, Interpolation::Nearest));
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

/// The renderer evaluates `f(ωo, ωi)` with ωo towards the camera and ωi towards the light: a BRDF
/// of the light direction only, f = cos θi, lit from the side, gives radiance (n·L)² E, where
/// the swapped order would give (n·V)(n·L) E.
#[test]
fn the_renderer_passes_the_view_direction_first() {
    let l = [0.6f64, 0.0, 0.8];
    let view = View {
        size: 64,
        samples: 1,
        lights: vec![Light {
            direction: l,
            irradiance: 2.0,
        }],
        ..View::default()
    };
    let image = render(&view, &FnBrdf::new(|_wo, wi: [f64; 3]| [wi[2]; 3]));
    let mut discriminating = 0;
    for (k, p) in image.iter().enumerate() {
        let (x, y) = (k % 64, k / 64);
        let (u, v) = ((x as f64 + 0.5) / 32.0 - 1.0, 1.0 - (y as f64 + 0.5) / 32.0);
        let Some(n) = sphere_normal(u, v) else {
            continue;
        };
        let n_l = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
        if n_l <= 0.05 || n[2] <= 0.05 {
            continue;
        }
        let want = n_l * n_l * 2.0;
        assert!(
            (p[0] - want).abs() <= 1e-6 * want,
            "pixel ({x},{y}): {} vs (n·L)² E = {want}",
            p[0]
        );
        if (n_l - n[2]).abs() > 0.1 {
            discriminating += 1;
        }
    }
    assert!(discriminating > 500, "{discriminating}");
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
        ..View::default()
    };
    let image = render(
        &view,
        &FnBrdf::new(|wo, wi| t.eval(wo, wi, Interpolation::Nearest)),
    );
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
    let table = tabulate(MERL_SHAPE, |s| mirror.eval(s.wo, s.wi));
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
        ..View::default()
    };
    let image = render(
        &view,
        &FnBrdf::new(|wo, wi| t.eval(wo, wi, Interpolation::Trilinear)),
    );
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
        ..FitOptions::paper()
    };
    let (dir, paths, _) = fitted("render-path", 5, "16x16x32", opts);
    let model_path = dir.join("m.gpb");
    let name = |i: usize| paths[i].file_stem().unwrap().to_str().unwrap().to_string();
    let png = dir.join("path.png");
    let mut text = Vec::new();
    let report =
        gp_train::cli::path::path(&model_path, &name(0), &name(2), 5, 24, &png, &mut text).unwrap();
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
        let want = render(&view, &seen_as_f32(&t, Interpolation::Trilinear));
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
    assert!(gp_train::cli::path::path(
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

#[test]
fn a_uniform_environment_lights_a_white_diffuse_sphere_to_its_albedo() {
    // ∫ (ρ/π) L cos θ dω = ρ L for any stratification of the cosine-weighted directions.
    let (rho, l) = (0.7, [0.5, 1.0, 2.0]);
    let view = View {
        size: 32,
        samples: 2,
        lights: Vec::new(),
        environment: Some(std::sync::Arc::new(Environment::uniform(l))),
        environment_samples: 3,
    };
    let image = render(&view, &FnBrdf::new(|_, _| [rho / std::f64::consts::PI; 3]));
    let mut inside = 0;
    for (k, p) in image.iter().enumerate() {
        let (x, y) = (k % 32, k / 32);
        // Only pixels whose every sub-sample is on the sphere carry the full value.
        let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
        let on = corners.iter().all(|(dx, dy)| {
            let u = (x as f64 + dx) / 16.0 - 1.0;
            let v = 1.0 - (y as f64 + dy) / 16.0;
            u * u + v * v < 1.0
        });
        if on {
            inside += 1;
            for c in 0..3 {
                assert!((p[c] - rho * l[c]).abs() < 1e-12, "pixel ({x},{y}): {p:?}");
            }
        }
    }
    assert!(inside > 500);
}

#[test]
fn sky_light_from_above_brightens_the_top_of_the_sphere() {
    // Top half of the latitude-longitude image white, bottom black.
    let (w, h) = (16, 8);
    let texels = (0..w * h)
        .map(|k| if k / w < h / 2 { [1.0; 3] } else { [0.0; 3] })
        .collect();
    let view = View {
        size: 32,
        samples: 1,
        lights: Vec::new(),
        environment: Some(std::sync::Arc::new(
            Environment::from_texels(w, h, texels).unwrap(),
        )),
        environment_samples: 8,
    };
    let image = render(&view, &FnBrdf::new(|_, _| [1.0 / std::f64::consts::PI; 3]));
    let at = |x: usize, y: usize| image[y * 32 + x][0];
    // Normal straight up sees the whole sky; straight down sees none of it.
    assert!(at(16, 1) > 0.9, "top {}", at(16, 1));
    assert!(at(16, 30) < 0.1, "bottom {}", at(16, 30));
    // Facing the camera, half the hemisphere is sky: about one half.
    assert!((at(16, 16) - 0.5).abs() < 0.1, "centre {}", at(16, 16));
}

#[test]
fn an_environment_png_decodes_to_linear_radiance_and_bad_files_are_errors() {
    let dir = gpbrdf_tests::scratch_dir("env-png");
    let png = dir.join("grey.png");
    gp_train::picture::render::write_png(&png, 4, 2, &[128; 24]).unwrap();
    let env = Environment::read_png(&png, 2.0).unwrap();
    let want = 2.0 * (128.0f64 / 255.0).powf(2.2);
    let got = env.radiance([0.0, 0.0, -1.0]);
    assert!(
        (got[0] - want).abs() < 1e-12 && got == [got[0]; 3],
        "{got:?}"
    );
    // Truncated, not a PNG, missing, bad scale: errors naming the file.
    let bytes = std::fs::read(&png).unwrap();
    let cut = dir.join("cut.png");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let text = dir.join("text.png");
    std::fs::write(&text, b"not an image").unwrap();
    for (path, scale) in [(&cut, 1.0), (&text, 1.0), (&dir.join("none.png"), 1.0)] {
        let e = Environment::read_png(path, scale).unwrap_err().to_string();
        assert!(
            e.contains(path.file_name().unwrap().to_str().unwrap()),
            "{e}"
        );
    }
    let e = Environment::read_png(&png, f64::NAN)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--environment-scale NaN must be finite"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_latent_map_shows_each_training_material_at_its_latent_position() {
    let opts = FitOptions {
        max_evals: 300,
        ..FitOptions::paper()
    };
    let (dir, paths, _) = fitted("render-map", 5, "16x16x32", opts);
    let model_path = dir.join("m.gpb");
    let png = dir.join("map.png");
    let options = gp_train::picture::latent_map::MapOptions { grid: 4, cell: 32 };
    let map = gp_train::cli::map::map(&model_path, options, &png, &mut Vec::new()).unwrap();
    assert_eq!(map.grid_latents.len(), 16);
    assert!(!map.plane.principal);
    let bytes = std::fs::read(&model_path).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let s = map.sphere;
    let view = View {
        size: s,
        ..View::default()
    };
    let mut checked = 0;
    for (i, c) in map.centres.iter().enumerate() {
        // The training sphere's pixels are its file's render, where no later sphere covers it.
        let covered = map.centres[i + 1..]
            .iter()
            .any(|d| (d[0] - c[0]).hypot(d[1] - c[1]) < s as f64 + 2.0);
        if covered {
            continue;
        }
        let t = MerlFile::read(&paths[i]).unwrap();
        let t = t.table();
        let want = gp_train::picture::render::tone_map(&render(
            &view,
            &seen_as_f32(&t, Interpolation::Trilinear),
        ));
        let corner = |x: f64| (x - s as f64 / 2.0).round() as usize;
        let (x0, y0) = (corner(c[0]), corner(c[1]));
        let mut worst = 0u8;
        for (y, x) in [
            (s / 2, s / 2),
            (s / 3, s / 2),
            (s / 2, s / 3),
            (2 * s / 3, s / 2),
        ] {
            let want = &want[(y * s + x) * 3..][..3];
            let at = ((y0 + y) * map.canvas.width + x0 + x) * 3;
            let got = &map.canvas.rgb[at..at + 3];
            for k in 0..3 {
                worst = worst.max(want[k].abs_diff(got[k]));
            }
        }
        assert!(
            worst <= 1,
            "material {i}: sphere pixels differ by {worst} levels at {c:?} of {:?}",
            map.centres
        );
        // And its latent point projects to where it was drawn.
        let p = map.plane.coordinates(&latent_of(&model, i));
        assert_eq!(p, map.coordinates[i]);
        checked += 1;
    }
    assert!(checked >= 2, "only {checked} uncovered spheres");
    assert!(gp_train::cli::map::map(
        &model_path,
        gp_train::picture::latent_map::MapOptions { grid: 0, cell: 32 },
        &png,
        &mut Vec::new()
    )
    .unwrap_err()
    .to_string()
    .contains("--grid"));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn decode_png(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The README's pictures are what `gp-train demo` draws now. `GPBRDF_BLESS=1` rewrites them.
#[test]
fn the_readme_images_are_what_demo_draws() {
    let dir = gpbrdf_tests::scratch_dir("demo-images");
    gp_train::cli::demo::demo(
        &dir,
        &gp_train::progress::Progress::hidden(),
        &mut Vec::new(),
    )
    .unwrap();
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/images");
    for name in ["map.png", "path.png", "map-linear.png", "path-linear.png"] {
        let (made, committed) = (dir.join(name), docs.join(name));
        if std::env::var_os("GPBRDF_BLESS").is_some() {
            std::fs::create_dir_all(&docs).unwrap();
            std::fs::copy(&made, &committed).unwrap();
        }
        let (w, h, a) = decode_png(&made);
        let (cw, ch, b) = decode_png(&committed);
        assert_eq!(
            (w, h),
            (cw, ch),
            "{name}: size changed; rerun with GPBRDF_BLESS=1"
        );
        // Allow last-bit differences from another libm; anything more is a changed picture.
        let off = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.abs_diff(**y) > 2)
            .count();
        assert!(
            off * 1000 <= a.len(),
            "{name}: {off} of {} bytes differ; rerun with GPBRDF_BLESS=1",
            a.len()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
