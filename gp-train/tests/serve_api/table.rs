//! `/api/table` against the input tables (independent of the model) and `/api/bake`;
//! `/api/environment` against what the command line renders with; `gp-train render --light`
//! and the camera orbit against closed forms; the new calls' errors.

use gp_core::{MerlTable, TableShape, MERL_SCALES};
use gp_train::io::npy::read_npy;
use gp_train::picture::environments;
use gp_train::picture::render::{render, Environment, View};

use crate::*;

/// f16 keeps 11 significant bits: rounding is within 2⁻¹¹ relative (plus the subnormal step).
const F16_TOLERANCE: f64 = 1.0 / 2048.0;

fn decode(r: &Response) -> (TableShape, Vec<f64>) {
    let dims: Vec<u32> = r
        .header("x-table-shape")
        .expect("X-Table-Shape")
        .split(',')
        .map(|d| d.parse().unwrap())
        .collect();
    let shape = TableShape::new(dims[0], dims[1], dims[2], 3).unwrap();
    assert_eq!(r.header("content-type"), Some("application/octet-stream"));
    let values: Vec<f64> = match r.header("x-table-encoding") {
        Some("f16") => r
            .body
            .chunks_exact(2)
            .map(|c| f64::from(half::f16::from_le_bytes([c[0], c[1]]).to_f32()))
            .collect(),
        Some("f32") => r
            .body
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect(),
        other => panic!("X-Table-Encoding {other:?}"),
    };
    assert_eq!(values.len(), 3 * shape.bins(), "bins × 3 values");
    (shape, values)
}

fn close(got: f64, want: f64, relative: f64, what: &str) {
    assert!(
        (got - want).abs() <= relative * want.abs() + 1e-6,
        "{what}: {got} vs {want}"
    );
}

#[test]
fn a_reduced_table_at_a_training_point_is_its_input_table_looked_up() {
    let f = fixture("serve-api-table", 2, "linear");
    let points = latents(&f.summary);
    let names = names(&f.summary);
    for i in [0, 5] {
        let input = input_table(&f.tables, &names[i]);
        let table: MerlTable<'_> = input.table();
        let p = text(&points[i]);
        let served = ok(get(
            f.server.addr,
            &format!("/api/table?latent={p}&resolution=8x6x10"),
        ));
        let (shape, values) = decode(&served);
        assert_eq!((shape.theta_h, shape.theta_d, shape.phi_d), (8, 6, 10));
        let f32s = decode(&ok(get(
            f.server.addr,
            &format!("/api/table?latent={p}&resolution=8x6x10&encoding=f32"),
        )))
        .1;
        for b in 0..shape.bins() {
            let want = table.trilinear(&shape.bin_angles(shape.bin_at(b)));
            for c in 0..3 {
                let what = format!("{} bin {b} channel {c}", names[i]);
                // The model reproduces its inputs to f32 rounding of the fit; f16 on top.
                close(f32s[3 * b + c], want[c], 1e-4, &what);
                close(values[3 * b + c], f32s[3 * b + c], F16_TOLERANCE, &what);
            }
        }
    }
}

#[test]
fn the_full_table_is_the_bake_and_the_default_is_clamped_to_the_model() {
    let f = fixture("serve-api-table-full", 2, "softplus");
    let points = latents(&f.summary);
    let p = text(&midpoint(&points[1], &points[2], 0.3));
    let bake = ok(get(f.server.addr, &format!("/api/bake?latent={p}")));
    let baked = MerlFile::parse(&bake.body, Path::new("bake.binary")).unwrap();
    let bins = baked.shape.bins();
    // The model is 16 × 16 × 32: the default 45 × 45 × 90 is clamped to it, i.e. full.
    for query in ["resolution=full&encoding=f32", "", "resolution=16x16x32"] {
        let served = ok(get(
            f.server.addr,
            &format!("/api/table?latent={p}&{query}"),
        ));
        assert_eq!(served.header("x-table-shape"), Some("16,16,32"), "{query}");
        let (_, values) = decode(&served);
        let tolerance = if query.contains("f32") {
            1e-6
        } else {
            F16_TOLERANCE
        };
        for b in 0..bins {
            for c in 0..3 {
                let stored = baked.values[c * bins + b];
                let got = values[3 * b + c];
                if stored < 0.0 {
                    assert_eq!(got, -1.0, "missing bin {b} is −1");
                } else {
                    close(got, stored * MERL_SCALES[c], tolerance, &format!("bin {b}"));
                }
            }
        }
    }
}

#[test]
fn environments_are_what_the_command_line_renders_with() {
    let f = fixture("serve-api-environment", 2, "linear");
    let m = f.model.to_str().unwrap();
    let latent = format!("--latent={}", text(&latents(&f.summary)[2]));
    for name in environments::NAMES {
        let r = ok(get(f.server.addr, &format!("/api/environment?name={name}")));
        assert_eq!(r.header("x-environment-size"), Some("64,32"));
        let texels: Vec<[f64; 3]> = r
            .body
            .chunks_exact(12)
            .map(|t| {
                [0, 1, 2].map(|c| {
                    let b = &t[4 * c..4 * c + 4];
                    f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                })
            })
            .collect();
        assert_eq!(texels.len(), 64 * 32);
        // The library's environment, texel for texel (the sky's sun is 40).
        let library = environments::by_name(name).unwrap();
        for (a, b) in texels.iter().zip(library.texels()) {
            for c in 0..3 {
                close(a[c], b[c], 1e-7, name);
            }
        }
        // The CLI with --environment NAME --no-lights renders the served texels.
        let npy = f.dir.join(format!("env-{name}.npy"));
        common::ok(&[
            "render",
            "--model",
            m,
            &latent,
            "--size",
            "24",
            "--npy",
            npy.to_str().unwrap(),
            "--environment",
            name,
            "--no-lights",
        ]);
        let cli = read_npy(&npy).unwrap().data;
        let view = View {
            size: 24,
            lights: Vec::new(),
            environment: Some(std::sync::Arc::new(
                Environment::from_texels(64, 32, texels).unwrap(),
            )),
            ..Default::default()
        };
        let bytes = std::fs::read(&f.model).unwrap();
        let model = gp_core::Model::from_bytes(&bytes).unwrap();
        let point = latents(&f.summary)[2].clone();
        let mut scratch = vec![0.0; model.material_count()];
        let options = gp_core::MaterialOptions {
            interpolation: gp_core::Interpolation::Trilinear,
            ..Default::default()
        };
        let mat: gp_core::Material<'_, { gp_core::EXACT_CAPACITY }> =
            gp_core::Material::new_with_scratch(&model, &point, options, &mut scratch).unwrap();
        let own: Vec<f64> = render(&view, &mat).into_iter().flatten().collect();
        assert!(own.iter().any(|v| *v > 0.0));
        for (a, b) in cli.iter().zip(&own) {
            close(*a, *b, 1e-6, &format!("{name} render"));
        }
    }
}

/// A constant table: ρ/π in every bin and channel (a Lambertian material of albedo ρ).
fn lambertian(dir: &Path, rho: f64) -> PathBuf {
    let shape = TableShape::new(4, 4, 8, 3).unwrap();
    let values = (0..shape.values())
        .map(|k| rho / std::f64::consts::PI / MERL_SCALES[k / shape.bins()])
        .collect();
    let path = dir.join("lambertian.binary");
    MerlFile::new(shape, values).unwrap().write(&path).unwrap();
    path
}

/// `--light` against ρ/π · E · cos θ averaged over each pixel's 3 × 3 sub-samples, and the camera
/// orbit against the same light turned with it.
#[test]
fn lights_and_the_camera_follow_the_closed_form() {
    let dir = common::tempdir("serve-api-lights");
    let merl = lambertian(&dir, 0.6);
    let size = 16;
    let run = |name: &str, extra: &[&str]| {
        let npy = dir.join(format!("{name}.npy"));
        let mut args = vec!["render", "--merl", merl.to_str().unwrap(), "--size", "16"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--npy", npy.to_str().unwrap()]);
        common::ok(&args);
        read_npy(&npy).unwrap().data
    };
    let l = [0.3f64, 0.5, 0.8];
    let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
    let l = l.map(|v| v / n);
    let got = run(
        "light",
        &["--light", "0.3,0.5,0.8", "--light-irradiance", "2.5"],
    );
    for y in 0..size {
        for x in 0..size {
            let mut sum = 0.0;
            for sy in 0..3 {
                for sx in 0..3 {
                    let u = (x as f64 + (sx as f64 + 0.5) / 3.0) / size as f64 * 2.0 - 1.0;
                    let v = 1.0 - (y as f64 + (sy as f64 + 0.5) / 3.0) / size as f64 * 2.0;
                    let r2 = u * u + v * v;
                    if r2 < 1.0 {
                        let cos = u * l[0] + v * l[1] + (1.0 - r2).sqrt() * l[2];
                        sum += (0.6 / std::f64::consts::PI * 2.5 * cos).max(0.0);
                    }
                }
            }
            for c in 0..3 {
                close(
                    got[(y * size + x) * 3 + c],
                    sum / 9.0,
                    1e-5,
                    &format!("pixel {x},{y}"),
                );
            }
        }
    }
    // No lights, no environment: black. An orbit to +x sees a +x light head-on.
    assert!(run("none", &["--no-lights"]).iter().all(|v| *v == 0.0));
    let head_on = run("head-on", &["--light", "0,0,1"]);
    let orbit = run("orbit", &["--light", "1,0,0", "--camera-azimuth", "90"]);
    for (a, b) in orbit.iter().zip(&head_on) {
        close(*a, *b, 1e-9, "orbit");
    }
}

#[test]
fn table_and_environment_errors_name_their_parameter() {
    let f = fixture("serve-api-table-errors", 2, "linear");
    let p = text(&latents(&f.summary)[0]);
    for (path, starts) in [
        (
            format!("/api/table?latent={p}&resolution=1x4x4"),
            "resolution: ",
        ),
        (
            format!("/api/table?latent={p}&resolution=17x16x32"),
            "resolution: ",
        ),
        (
            format!("/api/table?latent={p}&resolution=8x8"),
            "resolution: ",
        ),
        (
            format!("/api/table?latent={p}&resolution=axbxc"),
            "resolution: ",
        ),
        (format!("/api/table?latent={p}&encoding=f64"), "encoding: "),
        ("/api/table?latent=nan,0".to_string(), "latent: "),
        ("/api/table?latent=1".to_string(), "latent: "),
        ("/api/table".to_string(), "latent: "),
        (format!("/api/table?latent={p}&size=3"), "size: "),
        ("/api/environment".to_string(), "name: "),
        ("/api/environment?name=moon".to_string(), "name: "),
        ("/api/environment?name=sky&scale=2".to_string(), "scale: "),
    ] {
        let r = get(f.server.addr, &path);
        assert_eq!(r.status, 400, "{path}: {}", r.text());
        let e = r.json()["error"].as_str().unwrap().to_string();
        assert!(e.starts_with(starts), "{path}: {e}");
    }
    let m = f.model.to_str().unwrap();
    for (args, says) in [
        (vec!["--light", "0,0,0"], "--light"),
        (vec!["--light", "1,2"], "--light"),
        (vec!["--camera-elevation", "95"], "--camera-elevation"),
        (vec!["--environment", "nosuch.png"], "nosuch.png"),
    ] {
        let mut all = vec!["render", "--model", m, "--latent=0,0", "--out", "/dev/null"];
        all.extend_from_slice(&args);
        let out = common::gp_train(&all);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

/// Relative RMSE of two linear images over every pixel and channel.
fn relative_rmse(got: &[[f64; 3]], want: &[[f64; 3]]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (g, w) in got.iter().zip(want) {
        for c in 0..3 {
            num += (g[c] - w[c]).powi(2);
            den += w[c] * w[c];
        }
    }
    (num / den.max(f64::MIN_POSITIVE)).sqrt()
}

/// Measures what a shader reading `/api/table` loses: f16 against f32 (the values' max and RMS
/// relative error) and a reduced table against the material (the relative RMSE of a light-only
/// 128-pixel sphere under the studio lights, trilinear lookups of the table against those of
/// the bake, which equal the material's to f32 rounding). `GPBRDF_TABLE_MODEL` names the model
/// (default: the synthetic fixture's), `GPBRDF_TABLE_RESOLUTION` the reduced shape (45x45x90).
/// `cargo test -p gp-train --test serve_api measure_table_error -- --ignored --nocapture`
#[test]
#[ignore = "a measurement: prints the errors"]
fn measure_table_error() {
    use gp_core::{Interpolation, Material, MaterialOptions, TableBrdf};
    use gp_train::serve::table::{encode, parse_resolution, table_values, Encoding};
    let path = match std::env::var_os("GPBRDF_TABLE_MODEL") {
        Some(p) => PathBuf::from(p),
        None => small_model(&common::tempdir("serve-api-measure"), 2, "softplus").0,
    };
    let resolution = std::env::var("GPBRDF_TABLE_RESOLUTION").ok();
    let bytes = std::fs::read(&path).unwrap();
    let model = gp_core::Model::from_bytes(&bytes).unwrap();
    let own = model.table_shape();
    let reduced = parse_resolution(resolution.as_deref(), own).unwrap();
    let n = model.material_count();
    let point = |i: usize| model.latent_point(i).unwrap().to_vec();
    let mid: Vec<f64> = midpoint(&point(0), &point(n / 2), 0.5);
    let view = View {
        size: 128,
        ..Default::default()
    };
    println!(
        "model {} ({} materials, {}x{}x{}), reduced {}x{}x{}",
        path.display(),
        n,
        own.theta_h,
        own.theta_d,
        own.phi_d,
        reduced.theta_h,
        reduced.theta_d,
        reduced.phi_d
    );
    let options = MaterialOptions {
        interpolation: Interpolation::Trilinear,
        clamp_negative: true,
        ..Default::default()
    };
    let planar = |shape: TableShape, v: &[f32]| -> Vec<f32> {
        let bins = shape.bins();
        (0..3 * bins)
            .map(|k| v[3 * (k % bins) + k / bins])
            .collect()
    };
    let f16_round = |v: &[f32]| -> Vec<f32> {
        encode(v, Encoding::F16)
            .chunks_exact(2)
            .map(|c| half::f16::from_le_bytes([c[0], c[1]]).to_f32())
            .collect()
    };
    for (label, latent) in [("training point 0", point(0)), ("midpoint 0–N/2", mid)] {
        let mut scratch = vec![0.0; n];
        let m: Material<'_, { gp_core::EXACT_CAPACITY }> =
            Material::new_with_scratch(&model, &latent, options, &mut scratch).unwrap();
        let full = table_values(&m, own).unwrap();
        let small = table_values(&m, reduced).unwrap();
        let small16 = f16_round(&small);
        let (mut max, mut sum, mut count) = (0.0f64, 0.0f64, 0usize);
        for (a, b) in small.iter().zip(&small16) {
            if *a > 0.0 {
                let e = f64::from((b - a).abs() / a);
                max = max.max(e);
                sum += e * e;
                count += 1;
            }
        }
        let image = |shape: TableShape, v: &[f32]| {
            let p = planar(shape, v);
            let t = MerlTable::new(shape, [1.0; 3], &p[..]).unwrap();
            render(&view, &TableBrdf::new(t, Interpolation::Trilinear))
        };
        let truth = image(own, &full);
        let direct = render(&view, &m);
        println!(
            "{label}: f16 vs f32 values: max rel {max:.3e}, RMS rel {:.3e} ({count} values); \
             render rel RMSE vs material: full f32 table {:.3e}, full f16 {:.3e}, \
             reduced f32 {:.3e}, reduced f16 {:.3e}",
            (sum / count.max(1) as f64).sqrt(),
            relative_rmse(&truth, &direct),
            relative_rmse(&image(own, &f16_round(&full)), &direct),
            relative_rmse(&image(reduced, &small), &direct),
            relative_rmse(&image(reduced, &small16), &direct),
        );
    }
}

/// The explorer serves a basis model like any other: with N − 1 vectors and no rows, the table
/// at a training point is that input table, looked up, to f32 rounding of the sums.
#[test]
fn a_basis_model_serves_its_inputs_at_training_points() {
    let dir = common::tempdir("serve-api-basis");
    let (exact, tables) = common::server::small_model(&dir, 2, "softplus");
    let model = dir.join("basis.gpb");
    common::ok(&[
        "--quiet",
        "convert",
        exact.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
        "--basis",
        "7",
    ]);
    let server = common::server::Server::start(&model, &[]);
    let summary = ok(get(server.addr, "/api/model")).json();
    let points = latents(&summary);
    let names = names(&summary);
    for i in [0, 5] {
        let input = input_table(&tables, &names[i]);
        let table: MerlTable<'_> = input.table();
        let served = ok(get(
            server.addr,
            &format!(
                "/api/table?latent={}&resolution=8x6x10&encoding=f32",
                text(&points[i])
            ),
        ));
        let (shape, values) = decode(&served);
        let wants: Vec<[f64; 3]> = (0..shape.bins())
            .map(|b| table.trilinear(&shape.bin_angles(shape.bin_at(b))))
            .collect();
        // The basis sums round against the brightest material's values at a bin, not this one's.
        let peak = wants.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for (b, want) in wants.iter().enumerate() {
            for c in 0..3 {
                let got = values[3 * b + c];
                assert!(
                    (got - want[c]).abs() <= 1e-4 * want[c].abs() + 1e-6 * peak,
                    "{} bin {b} channel {c}: {got} vs {}",
                    names[i],
                    want[c]
                );
            }
        }
    }
}
