//! Attachments end to end, against independent truth: the albedo `fit` attaches is the albedo
//! integrated from the input files (at training points) and from the interpolated material's own
//! lookups (between them, in the linear space), and an image stack of the training materials,
//! attached, interpolates to the direct render of the material at interior latent points.

use gp_core::EXACT_CAPACITY;
use gp_core::{Interpolation, Material, MaterialOptions, Model, TableBrdf};
use gp_train::brdf::albedo::{directional_albedo, Quadrature};
use gp_train::fit::FitOptions;
use gp_train::io::merl::MerlFile;
use gp_train::model_file::albedo::{albedo_angle, albedo_row, ALBEDO, ALBEDO_ANGLES};
use gp_train::model_file::convert::write_attached;
use gp_train::model_file::Attachment;
use gp_train::picture::attached_images::{compare_attachment, training_images};
use gp_train::picture::render::View;
use gpbrdf_tests::{fitted, latent_of};

fn unclamped_nearest() -> MaterialOptions {
    MaterialOptions {
        clamp_negative: false,
        interpolation: Interpolation::Nearest,
        threshold: 0.0,
        ..MaterialOptions::default()
    }
}

/// Midpoints between consecutive materials and a three-way blend.
fn interior_points(model: &Model<'_>) -> Vec<Vec<f64>> {
    let n = model.material_count();
    let mut points: Vec<Vec<f64>> = (0..n - 1)
        .map(|i| {
            latent_of(model, i)
                .iter()
                .zip(latent_of(model, i + 1))
                .map(|(a, b)| 0.5 * (a + b))
                .collect()
        })
        .collect();
    let (a, b, c) = (
        latent_of(model, 0),
        latent_of(model, 2),
        latent_of(model, 4),
    );
    points.push((0..a.len()).map(|k| (a[k] + b[k] + c[k]) / 3.0).collect());
    points
}

fn albedo_of(m: &Material<'_, EXACT_CAPACITY>) -> Vec<f32> {
    let a = m
        .model()
        .attachment_index(ALBEDO)
        .expect("fit attaches the albedo");
    let mut out = vec![0.0f32; m.model().attachment_len(a)];
    m.attachment(a, &mut out).unwrap();
    out
}

/// In the linear space: at each training point the attachment is the albedo of the input file
/// (nearest lookups of the table read back from disk); between materials it is the albedo
/// integrated from the material's own unclamped lookups, to rounding with the same quadrature
/// and within the quadrature's error of one twice as fine.
#[test]
fn the_albedo_attachment_is_the_albedo_of_the_material() {
    let opts = FitOptions {
        dim: 2,
        max_evals: 400,
        ..FitOptions::paper()
    };
    let (dir, paths, bytes) = fitted("attach-albedo", 8, "16x16x32", opts);
    let model = Model::from_bytes(&bytes).unwrap();
    let mut scratch = vec![0.0; model.material_count()];
    for (i, path) in paths.iter().enumerate() {
        let file = MerlFile::read(path).unwrap();
        let want = albedo_row(&TableBrdf::new(file.table(), Interpolation::Nearest));
        let m = Material::new_with_scratch(
            &model,
            &latent_of(&model, i),
            unclamped_nearest(),
            &mut scratch,
        )
        .unwrap();
        for (k, (got, want)) in albedo_of(&m).iter().zip(&want).enumerate() {
            assert!(
                (*got as f64 - want).abs() <= 1e-6 * want.abs().max(1e-3),
                "material {i} value {k}: {got} against {want}"
            );
        }
    }
    // The quadrature's error, per value, on the inputs: the standard rule against one twice as
    // fine. Both rules are linear in the table, so between materials the gap is at most
    // (Σ|wᵢ| + |1 − Σwᵢ|) × the inputs' largest.
    let fine = Quadrature {
        theta_steps: 2 * Quadrature::STANDARD.theta_steps,
        phi_steps: 2 * Quadrature::STANDARD.phi_steps,
    };
    let fine_row = |brdf: &(dyn gp_core::Brdf + Sync)| -> Vec<f64> {
        (0..ALBEDO_ANGLES)
            .flat_map(|t| directional_albedo(brdf, albedo_angle(t), fine))
            .collect()
    };
    let mut input_error = vec![0.0f64; 3 * ALBEDO_ANGLES];
    for path in &paths {
        let file = MerlFile::read(path).unwrap();
        let table = TableBrdf::new(file.table(), Interpolation::Nearest);
        let (standard, finer) = (albedo_row(&table), fine_row(&table));
        for v in 0..input_error.len() {
            input_error[v] = input_error[v].max((standard[v] - finer[v]).abs());
        }
    }
    let mut worst = 0.0f64;
    for q in interior_points(&model) {
        let m: Material<'_, EXACT_CAPACITY> =
            Material::new_with_scratch(&model, &q, unclamped_nearest(), &mut scratch).unwrap();
        let mass = m.rows().iter().map(|r| r.weight.abs()).sum::<f64>() + m.mean_weight().abs();
        let got = albedo_of(&m);
        let (same, finer) = (albedo_row(&m), fine_row(&m));
        for v in 0..got.len() {
            let (g, s, f) = (got[v] as f64, same[v], finer[v]);
            assert!(
                (g - s).abs() <= 1e-5 * s.abs().max(1e-3),
                "{q:?} value {v}: {g} against {s}"
            );
            let bound = mass * input_error[v];
            assert!(
                (g - f).abs() <= bound * (1.0 + 1e-6) + 1e-6,
                "{q:?} value {v}: {g} against the finer rule's {f}, bound {bound}"
            );
            worst = worst.max((g - f).abs() / bound.max(1e-12));
        }
    }
    eprintln!("albedo attachment against a rule twice as fine: at most {worst:.2} of the bound");
    std::fs::remove_dir_all(dir).unwrap();
}

/// The paper's application: sphere images of every training material (linear radiance, no
/// clamping), attached; at interior latent points the interpolated image is the direct render
/// within 1e-4 relative RMSE.
#[test]
fn interpolated_images_are_the_direct_renders() {
    let opts = FitOptions {
        dim: 2,
        max_evals: 400,
        ..FitOptions::paper()
    };
    let (dir, _, bytes) = fitted("attach-images", 8, "16x16x32", opts);
    let model = Model::from_bytes(&bytes).unwrap();
    let view = View {
        size: 32,
        ..View::default()
    };
    let options = MaterialOptions {
        clamp_negative: false,
        interpolation: Interpolation::Trilinear,
        ..MaterialOptions::default()
    };
    let images = training_images(&view, &model, options).unwrap();
    let path = dir.join("images.gpb");
    write_attached(
        &path,
        &model,
        Attachment::new("sphere", 3 * 32 * 32, images),
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let with_images = Model::from_bytes(&bytes).unwrap();
    let mut worst = 0.0f64;
    for q in interior_points(&with_images) {
        let c = compare_attachment(&view, &with_images, &q, "sphere", options).unwrap();
        worst = worst.max(c.relative_rmse);
    }
    eprintln!("interpolated images against direct renders: worst relative RMSE {worst:.2e}");
    assert!(worst <= 1e-4, "relative RMSE {worst}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Attachment names are unique on open, and uniqueness is of whole names: a file whose payload
/// (not checked at open) renames an attachment to an earlier one's name is refused, naming the
/// attachment; names where one is a prefix of another ("alb", "albedo") open.
#[test]
fn duplicate_attachment_names_are_refused_on_open() {
    let opts = FitOptions {
        dim: 2,
        max_evals: 50,
        ..FitOptions::paper()
    };
    let (dir, _, bytes) = fitted("attach-names", 4, "8x8x16", opts);
    let model = Model::from_bytes(&bytes).unwrap();
    let n = model.material_count();
    let path = dir.join("named.gpb");
    write_attached(&path, &model, Attachment::new("alb", 1, vec![0.5; n])).unwrap();
    let once = std::fs::read(&path).unwrap();
    let model = Model::from_bytes(&once).unwrap();
    write_attached(&path, &model, Attachment::new("xyz", 1, vec![0.25; n])).unwrap();
    let three = std::fs::read(&path).unwrap();
    let model = Model::from_bytes(&three).expect("\"albedo\", \"alb\" and \"xyz\" are distinct");
    assert_eq!(
        (0..3).map(|a| model.attachment_name(a)).collect::<Vec<_>>(),
        [Some("albedo"), Some("alb"), Some("xyz")]
    );
    // "xyz" becomes "alb" in the payload: the name blob is "albedo\0alb\0xyz\0".
    let at = three
        .windows(4)
        .rposition(|w| w == b"xyz\0")
        .expect("the name blob");
    let mut renamed = three.clone();
    renamed[at..at + 3].copy_from_slice(b"alb");
    match Model::from_bytes(&renamed) {
        Err(gp_core::Error::InvalidValue {
            array: "attachment_names",
            index: 2,
        }) => {}
        other => panic!(
            "a duplicate name opened or failed otherwise: {:?}",
            other.map(|_| "opened")
        ),
    }
    std::fs::remove_dir_all(dir).unwrap();
}
