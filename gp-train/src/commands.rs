//! What each `gp-train` command does. Each function takes plain arguments, writes its report to
//! `out`, and returns an error that names the file or argument at fault.

use std::io::Write;
use std::path::{Path, PathBuf};

use gp_core::{Interpolation, TableShape, Vec3};

use crate::error::{Error, Result};
use crate::merl::MerlFile;
use crate::progress::Progress;

fn report(out: &mut dyn Write, text: std::fmt::Arguments<'_>) -> Result<()> {
    out.write_fmt(text)
        .map_err(|e| Error::io(PathBuf::from("<stdout>"), e))
}

/// "wrote N <what> (THxTDxPD) to DIR in T s".
fn report_tables(
    out: &mut dyn Write,
    what: &str,
    paths: &[PathBuf],
    shape: TableShape,
    dir: &Path,
    started: std::time::Instant,
) -> Result<()> {
    report(
        out,
        format_args!(
            "wrote {} {what} ({}x{}x{}) to {} in {:.1} s\n",
            paths.len(),
            shape.theta_h,
            shape.theta_d,
            shape.phi_d,
            dir.display(),
            started.elapsed().as_secs_f64()
        ),
    )
}

/// Parses `x,y,z` into a direction.
pub fn parse_vec3(text: &str) -> Result<Vec3> {
    let parts: Vec<&str> = text.split(',').collect();
    let bad = || Error::InvalidArgument(format!("{text:?}: expected three numbers x,y,z"));
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0; 3];
    for (x, p) in v.iter_mut().zip(parts) {
        *x = p.trim().parse().map_err(|_| bad())?;
    }
    Ok(v)
}

/// `gp-train synth`: writes a synthetic database.
pub fn synth(
    out_dir: &Path,
    count: usize,
    seed: u64,
    shape: TableShape,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<Vec<PathBuf>> {
    let started = std::time::Instant::now();
    let paths = crate::synth::write_database(out_dir, count, seed, shape, progress)?;
    report_tables(
        out,
        "synthetic materials (and materials.json)",
        &paths,
        shape,
        out_dir,
        started,
    )?;
    Ok(paths)
}

/// `gp-train import-nbrdf`: tabulates every NBRDF network in `npy_dir`.
pub fn import_nbrdf(
    npy_dir: &Path,
    out_dir: &Path,
    shape: TableShape,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<Vec<PathBuf>> {
    let started = std::time::Instant::now();
    let paths = crate::nbrdf::import_dir(npy_dir, out_dir, shape, progress)?;
    report_tables(
        out,
        "tabulated NBRDF networks",
        &paths,
        shape,
        out_dir,
        started,
    )?;
    Ok(paths)
}

/// Describes a MERL file as read: shape, extension flag, missing bins.
pub fn describe_merl(path: &Path, m: &MerlFile) -> String {
    let s = m.shape;
    let kind = if m.is_standard() {
        "standard MERL".to_string()
    } else {
        "reduced-resolution (gpbrdf extension, not readable by the MERL reference code)".to_string()
    };
    format!(
        "{}: {}x{}x{} {kind}, {} of {} bins missing",
        path.display(),
        s.theta_h,
        s.theta_d,
        s.phi_d,
        m.missing_bins(),
        s.bins()
    )
}

/// `gp-train eval --merl`: the BRDF of a MERL file at one direction pair.
pub fn eval_merl(
    path: &Path,
    wi: Vec3,
    wo: Vec3,
    interp: Interpolation,
    out: &mut dyn Write,
) -> Result<[f64; 3]> {
    let m = MerlFile::read(path)?;
    if !m.is_standard() {
        eprintln!("note: {}", describe_merl(path, &m));
    }
    let rgb = m.table().eval(wi, wo, interp);
    report(
        out,
        format_args!("{:.9e} {:.9e} {:.9e}\n", rgb[0], rgb[1], rgb[2]),
    )?;
    Ok(rgb)
}

/// `gp-train demo`: the README's main job on the built-in synthetic database.
pub fn demo(out_dir: &Path, progress: &Progress, out: &mut dyn Write) -> Result<()> {
    let shape = crate::tabulate::parse_resolution("quarter")?;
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
        let rgb = table.table().eval(wi, wo, interp);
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
    fit(&[tables], &model_path, &opts, progress, out)?;
    let bytes = read_model(&model_path, true)?;
    let model = gp_core::Model::from_bytes(&bytes).map_err(|e| core_error(&model_path, e))?;
    let point = |i: usize| model.latent_point(i).unwrap_or_default().to_vec();
    let (a, b) = (point(0), point(1));
    let mid: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect();
    let (wi32, wo32) = (wi.map(|v| v as f32), wo.map(|v| v as f32));
    for (what, latent) in [
        (model.material_name(0).unwrap_or("?"), &a),
        ("halfway to the next material", &mid),
    ] {
        let m: gp_core::Material<'_, 32> =
            gp_core::Material::new(&model, latent, gp_core::MaterialOptions::default())
                .map_err(|e| core_error(&model_path, e))?;
        let rgb = m.eval(wi32, wo32);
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
    bake(&model_path, &mid_text, &baked, 32, out)?;

    // Pictures: the latent map, and a path from the first material to the one farthest from it.
    map(
        &model_path,
        crate::latent_map::MapOptions::default(),
        &out_dir.join("map.png"),
        out,
    )?;
    let distance = |i: usize| {
        let p = point(i);
        p.iter().zip(&a).map(|(x, y)| (x - y).powi(2)).sum::<f64>()
    };
    let far = (1..model.material_count())
        .max_by(|&i, &j| distance(i).total_cmp(&distance(j)))
        .unwrap_or(0);
    let name = |i: usize| model.material_name(i).unwrap_or("?").to_string();
    path(
        &model_path,
        &name(0),
        &name(far),
        8,
        80,
        &out_dir.join("path.png"),
        out,
    )?;
    report(
        out,
        format_args!(
            "everything is in {}: tables/ (with materials.json), demo.gpb, halfway.binary, map.png, path.png\n",
            out_dir.display()
        ),
    )?;
    Ok(())
}

/// `gp-train fit`: fits a model and reports what it did.
pub fn fit(
    inputs: &[PathBuf],
    model: &Path,
    opts: &crate::fit::FitOptions,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<crate::fit::FitSummary> {
    let s = crate::fit::fit_to_file(inputs, model, opts, progress)?;
    let r = &s.placement.report;
    let shape = s.inputs.shape;
    report(
        out,
        format_args!(
            "fit {} materials ({}x{}x{}, {} valid bins, D = {}), d = {}, {:?}, placement {:?}\n\
             log-likelihood: PCA start {:.9e} -> final {:.9e} ({} evaluations)\n\
             cond(K) = {:.3e}, jitter = {:e}\n\
             time: reading + Gram {:.2} s, optimising {:.2} s, writing {:.2} s\n\
             wrote {} ({} bytes, {:?}, {:?})\n",
            s.inputs.len(),
            shape.theta_h,
            shape.theta_d,
            shape.phi_d,
            s.valid_bins,
            3 * s.valid_bins,
            opts.dim,
            r.optimizer,
            r.placement_weight,
            r.initial_log_likelihood,
            r.log_likelihood,
            r.evaluations,
            r.cond_k,
            r.jitter,
            s.gram_seconds,
            s.optimize_seconds,
            s.write_seconds,
            model.display(),
            s.model_bytes,
            opts.precision,
            opts.layout
        ),
    )?;
    Ok(s)
}

/// Reads a model file whole and validates it (`verify`: also the payload checksum).
pub fn read_model(path: &Path, verify: bool) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let model = gp_core::Model::from_bytes(&bytes).map_err(|source| Error::Core {
        context: path.display().to_string(),
        source,
    })?;
    if verify {
        model.verify_payload().map_err(|source| Error::Core {
            context: path.display().to_string(),
            source,
        })?;
    }
    Ok(bytes)
}

/// `gp-train inspect`: prints a model's header and materials, as text or JSON.
pub fn inspect(path: &Path, json: bool, verify: bool, out: &mut dyn Write) -> Result<()> {
    let bytes = read_model(path, verify)?;
    let model = gp_core::Model::from_bytes(&bytes).expect("validated by read_model");
    let h = model.header();
    let materials: Vec<serde_json::Value> = (0..model.material_count())
        .map(|i| {
            serde_json::json!({
                "name": model.material_name(i).unwrap_or(""),
                "latent": model.latent_point(i).unwrap_or_default().to_vec(),
            })
        })
        .collect();
    let value = serde_json::json!({
        "format_version": gp_core::format::FORMAT_VERSION,
        "latent_dim": h.latent_dim,
        "material_count": h.materials,
        "nugget": h.nugget,
        "log_likelihood": h.fit.log_likelihood,
        "initial_log_likelihood": h.fit.initial_log_likelihood,
        "placement_log_likelihood": h.fit.placement_log_likelihood,
        "optimizer": format!("{:?}", h.fit.optimizer),
        "placement_weight": format!("{:?}", h.fit.placement_weight),
        "evaluations": h.fit.evaluations,
        "cond_k": h.fit.cond_k,
        "jitter": h.fit.jitter,
        "seed": h.fit.seed,
        "precision": format!("{:?}", h.precision),
        "layout": format!("{:?}", h.layout),
        "valid_bins": h.valid_bins,
        "file_size": bytes.len(),
        "payload_verified": verify,
        "table": {
            "theta_h": h.table.theta_h,
            "theta_d": h.table.theta_d,
            "phi_d": h.table.phi_d,
            "channels": h.table.channels,
        },
        "materials": materials,
    });
    if json {
        let text = serde_json::to_string_pretty(&value).expect("JSON values serialise");
        return report(out, format_args!("{text}\n"));
    }
    report(
        out,
        format_args!(
            "{}\nformat version {}, {} bytes{}\nlatent dim {}, {} materials, table {}x{}x{}x{}, {} valid bins\n\
             precision {:?}, layout {:?}, kernel {:?}, nugget {:e}, jitter {:e}\n\
             log-likelihood {:.9e} (PCA start {:.9e}), optimizer {:?}, {} evaluations, placement {:?}, seed {}\n\
             cond(K) {:.3e}\nmaterials:\n",
            path.display(),
            gp_core::format::FORMAT_VERSION,
            bytes.len(),
            if verify { ", payload checksum verified" } else { "" },
            h.latent_dim,
            h.materials,
            h.table.theta_h,
            h.table.theta_d,
            h.table.phi_d,
            h.table.channels,
            h.valid_bins,
            h.precision,
            h.layout,
            h.kernel,
            h.nugget,
            h.fit.jitter,
            h.fit.log_likelihood,
            h.fit.initial_log_likelihood,
            h.fit.optimizer,
            h.fit.evaluations,
            h.fit.placement_weight,
            h.fit.seed,
            h.fit.cond_k,
        ),
    )?;
    for i in 0..model.material_count() {
        let latent: Vec<String> = model
            .latent_point(i)
            .unwrap_or_default()
            .iter()
            .map(|x| format!("{x:+.6}"))
            .collect();
        report(
            out,
            format_args!(
                "  {:4} {:40} [{}]\n",
                i,
                model.material_name(i).unwrap_or("?"),
                latent.join(", ")
            ),
        )?;
    }
    Ok(())
}

/// Parses a comma-separated latent point.
pub fn parse_latent(text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|p| {
            p.trim().parse::<f64>().map_err(|_| {
                Error::InvalidArgument(format!(
                    "--latent {text:?}: expected comma-separated numbers"
                ))
            })
        })
        .collect()
}

fn core_error(context: &Path, source: gp_core::Error) -> Error {
    Error::Core {
        context: context.display().to_string(),
        source,
    }
}

/// Reads the model at `path`, makes the material at `latent` (comma-separated), and runs `use_it`
/// on it (the material borrows the model's bytes, so it is lent rather than returned).
fn with_material<T>(
    path: &Path,
    latent: &str,
    options: gp_core::MaterialOptions,
    use_it: impl FnOnce(&gp_core::Material<'_, { gp_core::material::EXACT_CAPACITY }>) -> Result<T>,
) -> Result<T> {
    let latent = parse_latent(latent)?;
    let bytes = read_model(path, false)?;
    let model = gp_core::Model::from_bytes(&bytes).map_err(|e| core_error(path, e))?;
    let mut scratch = vec![0.0; model.material_count()];
    let m = gp_core::Material::new_with_scratch(&model, &latent, options, &mut scratch)
        .map_err(|e| core_error(path, e))?;
    use_it(&m)
}

/// `gp-train eval MODEL --latent`: the BRDF of the material at a latent point.
pub fn eval_model(
    path: &Path,
    latent: &str,
    wi: Vec3,
    wo: Vec3,
    interp: Interpolation,
    out: &mut dyn Write,
) -> Result<[f32; 3]> {
    let options = gp_core::MaterialOptions {
        interpolation: interp,
        ..Default::default()
    };
    let rgb = with_material(path, latent, options, |m| {
        Ok(m.eval(wi.map(|v| v as f32), wo.map(|v| v as f32)))
    })?;
    report(
        out,
        format_args!("{:.9e} {:.9e} {:.9e}\n", rgb[0], rgb[1], rgb[2]),
    )?;
    Ok(rgb)
}

/// `gp-train bake`: the material at a latent point written as a MERL `.binary`.
pub fn bake(
    path: &Path,
    latent: &str,
    out_path: &Path,
    capacity: usize,
    out: &mut dyn Write,
) -> Result<()> {
    if !(1..=gp_core::material::EXACT_CAPACITY).contains(&capacity) {
        return Err(Error::InvalidArgument(format!(
            "--capacity {capacity} is not in 1..={}",
            gp_core::material::EXACT_CAPACITY
        )));
    }
    let options = gp_core::MaterialOptions {
        capacity,
        ..Default::default()
    };
    with_material(path, latent, options, |m| {
        let mut values = vec![0.0f32; m.baked_len()];
        m.bake(&mut values).map_err(|e| core_error(path, e))?;
        let shape = m.model().shape();
        let bins = shape.bins();
        let stored = values
            .iter()
            .enumerate()
            .map(|(k, v)| {
                if *v < 0.0 {
                    crate::tabulate::MISSING
                } else {
                    *v as f64 / gp_core::MERL_SCALES[k / bins]
                }
            })
            .collect();
        MerlFile::new(shape, stored)?.write(out_path)?;
        report(
            out,
            format_args!(
                "baked {} rows (dropped weight {:.3e}, error bound {:.3e} sr^-1) to {}\n",
                m.rows().len(),
                m.dropped_mass(),
                m.error_bound_max(),
                out_path.display()
            ),
        )
    })
}

/// What `gp-train render` draws: a model's material or a MERL file.
pub enum RenderSource<'a> {
    /// The material at `latent` of the model at the path.
    Model(&'a Path, &'a str),
    /// A MERL `.binary` file.
    Merl(&'a Path),
}

/// Image-based light for `gp-train render`.
#[derive(Clone, Debug)]
pub struct EnvironmentLight {
    /// A latitude–longitude PNG.
    pub path: PathBuf,
    /// Radiance multiplier for its decoded [0, 1] texels.
    pub scale: f64,
    /// Directions per axis per sub-pixel.
    pub samples: usize,
}

/// `gp-train render`: a sphere image of a material, as PNG.
pub fn render(
    source: RenderSource<'_>,
    out_path: &Path,
    size: usize,
    interp: Interpolation,
    environment: Option<&EnvironmentLight>,
    out: &mut dyn Write,
) -> Result<()> {
    if !(8..=4096).contains(&size) {
        return Err(Error::InvalidArgument(format!(
            "--size {size} is not in 8..=4096"
        )));
    }
    let mut view = crate::render::View {
        size,
        ..Default::default()
    };
    if let Some(env) = environment {
        if !(1..=64).contains(&env.samples) {
            return Err(Error::InvalidArgument(format!(
                "--environment-samples {} is not in 1..=64",
                env.samples
            )));
        }
        view.environment = Some(std::sync::Arc::new(crate::render::Environment::read_png(
            &env.path, env.scale,
        )?));
        view.environment_samples = env.samples;
    }
    let radiance = match source {
        RenderSource::Merl(path) => {
            let m = MerlFile::read(path)?;
            let t = m.table();
            crate::render::render(&view, &|wi, wo| t.eval(wi, wo, interp))
        }
        RenderSource::Model(path, latent) => {
            let options = gp_core::MaterialOptions {
                interpolation: interp,
                ..Default::default()
            };
            with_material(path, latent, options, |m| {
                Ok(crate::render::render(&view, &|wi, wo| {
                    m.eval(wi.map(|v| v as f32), wo.map(|v| v as f32))
                        .map(|v| v as f64)
                }))
            })?
        }
    };
    crate::render::write_png(out_path, size, size, &crate::render::tone_map(&radiance))?;
    report(
        out,
        format_args!("rendered {size}x{size} to {}\n", out_path.display()),
    )
}

/// `gp-train map`: the latent map of a model as PNG.
pub fn map(
    model_path: &Path,
    options: crate::latent_map::MapOptions,
    out_path: &Path,
    out: &mut dyn Write,
) -> Result<crate::latent_map::LatentMap> {
    if !(1..=32).contains(&options.grid) || !(16..=512).contains(&options.cell) {
        return Err(Error::InvalidArgument(format!(
            "--grid {} must be in 1..=32 and --cell {} in 16..=512",
            options.grid, options.cell
        )));
    }
    let bytes = read_model(model_path, false)?;
    let model = gp_core::Model::from_bytes(&bytes).map_err(|e| core_error(model_path, e))?;
    let map = crate::latent_map::draw(&model, options).map_err(|e| core_error(model_path, e))?;
    map.canvas.write_png(out_path)?;
    report(
        out,
        format_args!(
            "drew the latent map ({} materials, {}x{} grid, {}x{} px) to {}\n",
            model.material_count(),
            options.grid,
            options.grid,
            map.canvas.width,
            map.canvas.height,
            out_path.display()
        ),
    )?;
    Ok(map)
}

/// What `gp-train path` measured: the RMS radiance difference between neighbouring renders.
#[derive(Clone, Debug)]
pub struct PathReport {
    /// RMS difference (sr⁻¹ × irradiance units) between render k and k + 1, K − 1 values.
    pub neighbour_distances: Vec<f64>,
    /// Linear radiance of each render (row-major, `size × size`).
    pub renders: Vec<Vec<[f64; 3]>>,
}

/// `gp-train path`: renders `steps` spheres along the straight latent path between materials
/// `from` and `to` (by name) as one PNG strip, and reports how far apart neighbours look.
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
    let bytes = read_model(model_path, false)?;
    let model = gp_core::Model::from_bytes(&bytes).map_err(|e| core_error(model_path, e))?;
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
    let view = crate::render::View {
        size,
        ..Default::default()
    };
    let mut scratch = vec![0.0; model.material_count()];
    let mut renders = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 / (steps - 1) as f64;
        let latent: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + t * (y - x)).collect();
        renders.push(
            crate::render::render_latent(&view, &model, &latent, &mut scratch)
                .map_err(|e| core_error(model_path, e))?,
        );
    }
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
    let mut strip = crate::canvas::Canvas::new(steps * size, size, [0; 3]);
    for (k, r) in renders.iter().enumerate() {
        let rgb = crate::render::tone_map(r);
        strip.blit((k * size) as i64, 0, size, size, &rgb);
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

/// `gp-train convert`: the same model in another precision and/or layout.
pub fn convert(
    model_path: &Path,
    out_path: &Path,
    precision: gp_core::format::Precision,
    layout: gp_core::format::Layout,
    out: &mut dyn Write,
) -> Result<u64> {
    let bytes = read_model(model_path, true)?;
    let model = gp_core::Model::from_bytes(&bytes).map_err(|e| core_error(model_path, e))?;
    let size = crate::model_writer::write_converted(out_path, &model, precision, layout)?;
    report(
        out,
        format_args!(
            "wrote {} ({precision:?}, {layout:?}, {size} bytes)\n",
            out_path.display()
        ),
    )?;
    Ok(size)
}

/// Writes a report as pretty JSON, atomically, and says so.
fn write_json(path: &Path, value: &impl serde::Serialize, out: &mut dyn Write) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::InvalidArgument(format!("report: {e}")))?;
    crate::atomic::write_bytes_atomically(path, text.as_bytes())?;
    report(out, format_args!("wrote {}\n", path.display()))
}

/// Where `gp-train bench` writes besides its table.
#[derive(Clone, Debug, Default)]
pub struct BenchOutputs {
    /// JSON report.
    pub json: Option<PathBuf>,
    /// PNG plot of time against error.
    pub png: Option<PathBuf>,
}

/// `gp-train bench`: lookup time against error for every setting (see [`crate::pareto`]).
pub fn bench(
    model_path: &Path,
    options: crate::pareto::BenchOptions,
    outputs: &BenchOutputs,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<crate::pareto::ParetoReport> {
    use gp_core::format::Precision;
    if !(1..=1 << 20).contains(&options.pairs)
        || !(1..=256).contains(&options.latents)
        || !(1..=101).contains(&options.rounds)
    {
        return Err(Error::InvalidArgument(format!(
            "--pairs {} must be in 1..=1048576, --latents {} in 1..=256, --rounds {} in 1..=101",
            options.pairs, options.latents, options.rounds
        )));
    }
    let bytes = read_model(model_path, true)?;
    let model = gp_core::Model::from_bytes(&bytes).map_err(|e| core_error(model_path, e))?;
    // An f32 model is also measured as f16: its twin is written next to the temporary files
    // and removed afterwards.
    let twin_path = std::env::temp_dir().join(format!("gpbrdf-bench-{}.gpb", std::process::id()));
    let twin_bytes = if model.precision() == Precision::F32 {
        crate::model_writer::write_converted(&twin_path, &model, Precision::F16, model.layout())?;
        let b = std::fs::read(&twin_path).map_err(|e| Error::io(&twin_path, e));
        let _ = std::fs::remove_file(&twin_path);
        Some(b?)
    } else {
        None
    };
    let twin = twin_bytes
        .as_deref()
        .map(gp_core::Model::from_bytes)
        .transpose()
        .map_err(|e| core_error(&twin_path, e))?;
    let mut models = vec![&model];
    models.extend(twin.as_ref());
    let bar = progress.spinner("bench");
    let r = crate::pareto::measure(&models, options, &mut |what| {
        bar.set_message(what.to_string())
    })
    .map_err(|e| core_error(model_path, e))?;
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
    let front = crate::pareto::pareto_front(&r.settings);
    let live =
        crate::pareto::pareto_front(r.settings.iter().filter(|s| s.setting.capacity.is_some()));
    for s in &r.settings {
        let on = |f: &[&crate::pareto::SettingResult]| f.iter().any(|f| std::ptr::eq(*f, s));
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
fn pareto_chart(r: &crate::pareto::ParetoReport) -> crate::plot::Chart {
    use crate::plot::{Series, PALETTE};
    let mut series: Vec<Series> = Vec::new();
    for s in &r.settings {
        let (p, i) = (s.setting.precision, s.setting.interpolation);
        let baked = s.setting.capacity.is_none();
        let name = format!(
            "{} {}{}",
            match p {
                gp_core::format::Precision::F32 => "f32",
                gp_core::format::Precision::F16 => "f16",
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
    crate::plot::Chart {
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

/// `gp-train evaluate`: exactness, leave-one-out against PCA, plausibility (see
/// [`crate::evaluate`]).
pub fn evaluate(
    inputs: &[PathBuf],
    options: &crate::evaluate::EvaluateOptions,
    outputs: &BenchOutputs,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<crate::evaluate::EvaluationReport> {
    let set = crate::inputs::InputSet::open(inputs)?;
    let r = crate::evaluate::evaluate(&set, options, progress)?;
    report(
        out,
        format_args!(
            "{} materials, table {}x{}x{}, {} valid bins; inputs' largest albedo {:.3}\n\
             placement on the {} data; errors: cosine-weighted relative RMSE; leave-one-out refits with {} L-BFGS evaluations\n\
             time: Gram {:.1} s, albedo {:.1} s, fits {:.1} s, evaluation pass {:.1} s, leave-one-out {:.1} s\n\n\
             {:>2} {:>12} {:>9} {:>9} {:>9} {:>19} {:>19} {:>15} {:>7}\n",
            set.len(),
            r.table[0],
            r.table[1],
            r.table[2],
            r.valid_bins,
            r.input_max_albedo,
            match options.placement {
                gp_core::format::PlacementWeight::None => "raw",
                gp_core::format::PlacementWeight::Cosine => "cosine-weighted",
                gp_core::format::PlacementWeight::Log => "log",
            },
            options.loo_evals,
            r.seconds[0],
            r.seconds[1],
            r.seconds[2],
            r.seconds[3],
            r.seconds[4],
            "d",
            "L",
            "cond K",
            "exact",
            "limit",
            "GP LOO mean/median",
            "PCA LOO mean/med.",
            "negative mean/max",
            "albedo"
        ),
    )?;
    for d in &r.dims {
        report(
            out,
            format_args!(
                "{:>2} {:>12.4e} {:>9.2e} {:>9.1e} {:>9.2e} {:>9.3e}/{:<9.3e} {:>9.3e}/{:<9.3e} {:>7.4}/{:<7.4} {:>7.3}\n",
                d.dim,
                d.log_likelihood,
                d.cond_k,
                d.exact_max_relative,
                d.limit.mean,
                d.loo_summary.mean,
                d.loo_summary.median,
                d.pca_summary.mean,
                d.pca_summary.median,
                d.negative_fraction.mean,
                d.negative_fraction.max,
                d.max_albedo
            ),
        )?;
    }
    report(
        out,
        format_args!(
            "exact: largest |m(xi) - Zi| / max(|Zi|, 1e-4) with f64-solved weights (gp-core snaps to ei: 0)\n\
             limit: mean error of lim x->xi m(x) (the nugget leaves the kernel vector)\n"
        ),
    )?;
    if let Some(path) = &outputs.json {
        write_json(path, &r, out)?;
    }
    if let Some(path) = &outputs.png {
        use crate::plot::{Chart, Series, PALETTE};
        let line =
            |name: &str, k: usize, f: &dyn Fn(&crate::evaluate::DimensionReport) -> f64| Series {
                name: name.into(),
                colour: PALETTE[k],
                points: r
                    .dims
                    .iter()
                    .map(|d| (d.dim as f64, f(d).max(1e-9)))
                    .collect(),
                labels: Vec::new(),
                line: true,
            };
        let chart = Chart {
            title: format!(
                "leave-one-out error vs latent dimension: {} materials",
                set.len()
            ),
            x_label: "latent dimension d".into(),
            y_label: "cosine-weighted relative RMSE".into(),
            x_log: false,
            y_log: true,
            series: vec![
                line("GP mean", 0, &|d| d.loo_summary.mean),
                line("GP median", 6, &|d| d.loo_summary.median),
                line("PCA mean", 1, &|d| d.pca_summary.mean),
                line("PCA median", 4, &|d| d.pca_summary.median),
                line("limit next to xi (mean)", 3, &|d| d.limit.mean),
            ],
        };
        chart.draw(640, 420).write_png(path)?;
        report(out, format_args!("wrote {}\n", path.display()))?;
    }
    Ok(r)
}

/// `gp-train gram`: the centred Gram matrix `G = Zc Zcᵀ` (N × N, f64) as `.npy`, for baselines
/// that work from G (`bench/gpy_baseline.py`). Reports N and D.
pub fn gram(
    inputs: &[PathBuf],
    out_path: &Path,
    progress: &Progress,
    out: &mut dyn Write,
) -> Result<(usize, usize)> {
    let set = crate::inputs::InputSet::open(inputs)?;
    let pass = crate::gram::gram_pass(
        &set,
        gp_core::format::PlacementWeight::None,
        false,
        progress,
    )?;
    let bytes = crate::npy::encode_npy_f64(&[pass.n, pass.n], &pass.gram);
    crate::atomic::write_bytes_atomically(out_path, &bytes)?;
    report(
        out,
        format_args!(
            "N = {} D = {} wrote {}\n",
            pass.n,
            pass.d(),
            out_path.display()
        ),
    )?;
    Ok((pass.n, pass.d()))
}
