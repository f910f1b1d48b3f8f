//! `gp-train project`'s reported errors against the C API: at the reported point, the table
//! `gpb_material_bake` gives (default options) against the file, cosine-weighted relative RMSE
//! recomputed here in f64 over the bins both measure, is the reported `error`; the nearest
//! training material is the one whose own baked table is closest; in the default data space the
//! reported point is never worse than the Gram search's optimum, and better for most inputs; and
//! NBRDF materials left out of a fit are reproduced better than by any training material.

mod common;

use std::ffi::CString;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};

use gp_core::Model;
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;
use gp_train::progress::Progress;
use gp_train::project::{open_inputs, project, ProjectedInput, EVALS};
use gpbrdf::error::GPB_OK;
use gpbrdf::material::*;
use gpbrdf::model::*;
use gpbrdf_tests::{fitted, latent_of, nbrdf_dir, scratch_dir};

use common::material_with;

/// A model opened through the C API (freed on drop).
struct CModel(*mut GpbModel);

impl CModel {
    fn open(path: &Path) -> Self {
        let c = CString::new(path.as_os_str().as_bytes()).unwrap();
        let mut model: *mut GpbModel = std::ptr::null_mut();
        // SAFETY: NUL-terminated path, valid out-pointer.
        assert_eq!(unsafe { gpb_model_open(c.as_ptr(), &mut model) }, GPB_OK);
        CModel(model)
    }

    /// `gpb_material_bake` of the material at `latent`, default options.
    fn baked(&self, latent: &[f64]) -> Vec<f32> {
        let options = gpb_material_options_default();
        let m = material_with(self.0, latent, &options).expect("material");
        // SAFETY: `m` is live until freed below; `out` holds `len` floats.
        unsafe {
            let len = gpb_material_baked_len(m);
            let mut out = vec![0.0f32; len];
            assert_eq!(gpb_material_bake(m, out.as_mut_ptr(), len), GPB_OK);
            gpb_material_free(m);
            out
        }
    }
}

impl Drop for CModel {
    fn drop(&mut self) {
        // SAFETY: opened once by `open`, freed once here.
        unsafe { gpb_model_free(self.0) };
    }
}

/// `cos θi cos θo` at a bin's sample angles, from the MERL bin mapping written out here: θh =
/// (i / Nθh)² · 90°, θd = j / Nθd · 90°, φd = k / Nφd · 180°, with ωh tilted by θh about y and
/// ωi, ωo at ±θd from it in the plane of φd.
fn cosine_weight(shape: gp_core::TableShape, b: usize) -> f64 {
    let (nh, nd, np) = (
        shape.theta_h as usize,
        shape.theta_d as usize,
        shape.phi_d as usize,
    );
    let (i, j, k) = (b / (nd * np), (b / np) % nd, b % np);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let theta_h = (i as f64 / nh as f64).powi(2) * half_pi;
    let theta_d = j as f64 / nd as f64 * half_pi;
    let phi_d = k as f64 / np as f64 * std::f64::consts::PI;
    // The difference vector in the half vector's frame, then rotated by θh about y.
    let (sd, cd) = theta_d.sin_cos();
    let (sp, cp) = phi_d.sin_cos();
    let d = [sd * cp, sd * sp, cd];
    let (sh, ch) = theta_h.sin_cos();
    let z = |v: [f64; 3]| -sh * v[0] + ch * v[2];
    let wi_z = z(d);
    let wo_z = z([-d[0], -d[1], d[2]]);
    (wi_z * wo_z).max(0.0)
}

/// The MERL reference reader's channel scales: stored value × scale = BRDF in sr⁻¹.
const MERL_SCALES: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];

/// The cosine-weighted relative RMSE of a baked table against a file's stored values, in f64,
/// over the bins the table has data for (≥ 0) and the file measured on all three channels.
fn physical_error(baked: &[f32], file: &[f64], shape: gp_core::TableShape) -> f64 {
    let bins = shape.bins();
    let (mut num, mut den) = (0.0, 0.0);
    for b in 0..bins {
        let got = [0, 1, 2].map(|c| baked[c * bins + b] as f64);
        let want = [0, 1, 2].map(|c| file[c * bins + b] * MERL_SCALES[c]);
        if got.iter().any(|&v| v < 0.0) || want.iter().any(|&v| v < 0.0) {
            continue;
        }
        let w = cosine_weight(shape, b);
        for c in 0..3 {
            num += w * (got[c] - want[c]).powi(2);
            den += w * want[c] * want[c];
        }
    }
    (num / den).sqrt()
}

fn projected(model_path: &Path, files: &[PathBuf]) -> Vec<ProjectedInput> {
    let bytes = std::fs::read(model_path).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    project(
        &model,
        &open_inputs(files).unwrap(),
        EVALS,
        &Progress::hidden(),
    )
    .unwrap()
}

/// Checks every reported figure of `files` projected into the model at `model_path` against the
/// C API; returns how many inputs the projection reproduces better than the nearest training
/// material, and how many the refinement improved on the Gram optimum.
fn check(model_path: &Path, files: &[PathBuf], what: &str) -> (usize, usize) {
    let bytes = std::fs::read(model_path).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let shape = model.table_shape();
    let c = CModel::open(model_path);
    let n = model.material_count();
    let own: Vec<Vec<f32>> = (0..n).map(|i| c.baked(&latent_of(&model, i))).collect();
    let (mut better, mut refined) = (0, 0);
    for (p, file) in projected(model_path, files).iter().zip(files) {
        let values = MerlFile::read(file).unwrap().values;
        let at = physical_error(&c.baked(&p.latent), &values, shape);
        // 1e-6 relative, plus the floor of the bake's f32 rounding (2⁻²⁴ ≈ 6e-8 relative per
        // value, so up to ~6e-8 on a relative RMSE): what a training material's own file shows.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b + 1e-7;
        assert!(
            close(at, p.error),
            "{what} {}: the C API's error {at} against the reported {}",
            file.display(),
            p.error
        );
        let errors: Vec<f64> = own
            .iter()
            .map(|t| physical_error(t, &values, shape))
            .collect();
        let best = (0..n)
            .min_by(|&a, &b| errors[a].total_cmp(&errors[b]))
            .unwrap();
        assert!(
            close(errors[best], p.nearest_error),
            "{what}: nearest error {} against {}",
            p.nearest_error,
            errors[best]
        );
        // Its name: the closest one's, or one with the same error (a tie).
        let named = (0..n)
            .find(|&i| model.material_name(i) == Some(p.nearest_material.as_str()))
            .unwrap();
        assert!(
            close(errors[named], errors[best]),
            "{what}: nearest {} ({}) against {} ({})",
            p.nearest_material,
            errors[named],
            model.material_name(best).unwrap(),
            errors[best]
        );
        let at_gram = physical_error(&c.baked(&p.data_space_latent), &values, shape);
        assert!(
            p.error <= at_gram * (1.0 + 1e-6),
            "{what} {}: {} is worse than the Gram optimum's {at_gram}",
            file.display(),
            p.error
        );
        refined += usize::from(p.error < at_gram * (1.0 - 1e-6));
        better += usize::from(p.error < p.nearest_error);
    }
    eprintln!(
        "{what}: better than the nearest material for {better} of {}, refined for {refined}",
        files.len()
    );
    (better, refined)
}

/// Synthetic outsiders (seed 99) and a training material's own file, in the linear and the
/// default space: the reported figures are the C API's; in the default space the refinement
/// lowers the error of most outsiders (in the linear space the data-space error is the
/// physical one, up to clamping, and nothing is refined).
#[test]
fn reported_errors_are_the_c_apis_in_both_spaces() {
    for space in [
        gp_core::DataSpace::Linear,
        gp_train::fit::options::DEFAULT_SPACE,
    ] {
        let opts = FitOptions {
            dim: 3,
            max_evals: 600,
            space,
            ..FitOptions::default()
        };
        let (dir, paths, _) = fitted("ffi-project", 16, "12x12x24", opts);
        let shape = gp_train::brdf::tabulate::parse_resolution("12x12x24").unwrap();
        let out = dir.join("outsiders");
        std::fs::create_dir_all(&out).unwrap();
        let mut files: Vec<PathBuf> = (0..12u64)
            .map(|i| {
                let m = gp_train::synth::material(99, i, shape);
                let path = out.join(format!("{}.binary", m.name));
                m.table.write(&path).unwrap();
                path
            })
            .collect();
        files.push(paths[2].clone());
        let (_, refined) = check(&dir.join("m.gpb"), &files, &format!("{space:?}"));
        if space != gp_core::DataSpace::Linear {
            assert!(
                2 * refined > files.len(),
                "{space:?}: the refinement improved only {refined} of {}",
                files.len()
            );
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// NBRDF materials at 16 × 16 × 32: a model fitted on every other one of the 100 (name order),
/// the other 50 projected into it: every one is reproduced better than by its nearest training
/// material, physically.
#[test]
fn held_out_nbrdf_materials_beat_their_nearest_training_material() {
    let Some(npy) = nbrdf_dir() else { return };
    let dir = scratch_dir("ffi-project-nbrdf");
    let shape = gp_train::brdf::tabulate::parse_resolution("16x16x32").unwrap();
    let paths =
        gp_train::brdf::nbrdf::import_dir(&npy, &dir.join("all"), shape, &Progress::hidden())
            .unwrap();
    let (train, rest): (Vec<_>, Vec<_>) = paths
        .iter()
        .cloned()
        .enumerate()
        .partition(|(i, _)| i % 2 == 0);
    let train: Vec<PathBuf> = train.into_iter().map(|(_, p)| p).collect();
    let rest: Vec<PathBuf> = rest.into_iter().map(|(_, p)| p).collect();
    let model_path = dir.join("m.gpb");
    let opts = FitOptions {
        dim: 5,
        max_evals: 2000,
        ..FitOptions::default()
    };
    fit_to_file(&train, &model_path, &opts, &Progress::hidden()).unwrap();
    let (better, _) = check(&model_path, &rest, "NBRDF");
    assert_eq!(
        better,
        rest.len(),
        "only {better} of {} beat the nearest",
        rest.len()
    );
    std::fs::remove_dir_all(dir).unwrap();
}
