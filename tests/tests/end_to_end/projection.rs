//! `gp-train project` against independent truth: a training material's own file comes back at
//! its latent point; the data-space error reported is that of the model's material at the Gram
//! search's optimum, recomputed bin by bin from the file and the model's stored values; and
//! synthetic materials from outside the training set (another seed and family mix) are
//! reproduced better than by their nearest training material. The physical `error` and
//! `nearest_error` are checked against the C API's tables in gp-ffi/tests/projection.rs.

use std::path::{Path, PathBuf};

use gp_core::host::DataSpaceExt;
use gp_core::Model;
use gp_train::fit::gram::cosine_weight;
use gp_train::fit::FitOptions;
use gp_train::io::inputs::InputSet;
use gp_train::progress::Progress;
use gp_train::project::{open_inputs, project, ProjectedInput, EVALS};
use gpbrdf_tests::{database, fitted, latent_of};

/// `‖m(x) − z‖_W / ‖z‖_W` in the model's space, from the file and the model's stored values in
/// f64: `μ (1 − Σ wᵢ) + Σ wᵢ Zᵢ` with gp-core's f64 kriging weights, nothing dropped.
fn dense_error(model: &Model<'_>, file: &Path, latent: &[f64]) -> f64 {
    let shape = model.table_shape();
    let bins = shape.bins();
    let n = model.material_count();
    let set = InputSet::open_at_least(&[file.to_path_buf()], 1).unwrap();
    let z = &set.read_chunk(0..bins).unwrap()[0];
    let mut w = vec![0.0; n];
    gp_core::host::kriging_weights(model, latent, &mut w).unwrap();
    let mean_weight = 1.0 - w.iter().sum::<f64>();
    let space = model.space();
    let (mut num, mut den) = (0.0, 0.0);
    // Bins the file did not measure are not part of its error.
    let measured = |b: usize| (0..3).all(|c| z[c * bins + b] >= 0.0);
    for b in (0..bins).filter(|&b| model.is_valid_bin(b) && measured(b)) {
        let cw = cosine_weight(shape, b);
        for c in 0..3 {
            let mut m = mean_weight * model.mean_value(c, b) as f64 * model.row_scale(n);
            for (i, wi) in w.iter().enumerate() {
                m += wi * model.row_value(i, c, b) as f64 * model.row_scale(i);
            }
            let want = space.from_physical(z[c * bins + b], model.space_scale(c, b));
            num += cw * (m - want).powi(2);
            den += cw * want * want;
        }
    }
    (num / den).sqrt()
}

fn projected(model: &Model<'_>, files: &[PathBuf]) -> Vec<ProjectedInput> {
    project(
        model,
        &open_inputs(files).unwrap(),
        EVALS,
        &Progress::hidden(),
    )
    .unwrap()
}

/// Every training material's own file: its latent point within 1e-4 per coordinate, error
/// ≤ 1e-6 (f32 rows), the nearest material itself; the reported error is the dense one to the
/// Gram form's rounding.
#[test]
fn a_training_materials_own_file_returns_its_latent_point() {
    for space in [
        gp_core::DataSpace::Linear,
        gp_train::fit::options::DEFAULT_SPACE,
    ] {
        let opts = FitOptions {
            dim: 3,
            max_evals: 400,
            space,
            ..FitOptions::default()
        };
        let (dir, paths, bytes) = fitted("project-own", 12, "8x8x16", opts);
        let model = Model::from_bytes(&bytes).unwrap();
        for (i, p) in projected(&model, &paths).iter().enumerate() {
            let want = latent_of(&model, i);
            for (a, b) in p.latent.iter().zip(&want) {
                assert!(
                    (a - b).abs() <= 1e-4,
                    "{space:?} {i}: {:?} against {want:?}",
                    p.latent
                );
            }
            assert!(p.error <= 1e-6, "{space:?} {i}: error {}", p.error);
            assert_eq!(p.nearest_material, model.material_name(i).unwrap());
            assert_eq!(p.neighbours[0].index, i);
            assert_eq!((p.outside_valid, p.unmeasured), (0.0, 0.0));
            // The Gram form's cancellation floor: ~1e-16 of ‖Zcᵢ‖², relative to ‖z‖².
            let dense = dense_error(&model, &paths[i], &p.data_space_latent);
            assert!(
                dense <= 1e-6 && (dense - p.data_space_error).abs() <= 1e-6,
                "{space:?} {i}: dense {dense} against {}",
                p.data_space_error
            );
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// Materials the fit never saw: the reported data-space errors are the dense ones at the Gram
/// optimum, and the projection beats the nearest training material for at least 80 % of them.
fn check_outsiders(model: &Model<'_>, files: &[PathBuf], what: &str) {
    let found = projected(model, files);
    let mut better = 0;
    for (p, file) in found.iter().zip(files) {
        let dense = dense_error(model, file, &p.data_space_latent);
        assert!(
            (dense - p.data_space_error).abs() <= 1e-6 * dense.max(1e-3),
            "{what} {}: dense {dense} against {}",
            file.display(),
            p.data_space_error
        );
        better += usize::from(p.error < p.nearest_error);
    }
    eprintln!(
        "{what}: projection beats the nearest material for {better} of {}",
        files.len()
    );
    assert!(
        5 * better >= 4 * files.len(),
        "{what}: only {better} of {} beat the nearest material",
        files.len()
    );
}

/// Synthetic materials of seed 99 from three of the six families (plastic, metal, coated) into
/// a model of 24 materials of seed 7 drawn from all six.
#[test]
fn synthetic_outsiders_beat_their_nearest_training_material() {
    let (dir, _, bytes) = fitted(
        "project-synth",
        24,
        "16x16x32",
        FitOptions {
            dim: 3,
            max_evals: 1000,
            ..FitOptions::default()
        },
    );
    let model = Model::from_bytes(&bytes).unwrap();
    let shape = model.table_shape();
    let out = dir.join("outsiders");
    std::fs::create_dir_all(&out).unwrap();
    let files: Vec<PathBuf> = (0..30u64)
        .filter(|i| matches!(i % 6, 0 | 1 | 3))
        .map(|i| {
            let m = gp_train::synth::material(99, i, shape);
            let path = out.join(format!("{}.binary", m.name));
            m.table.write(&path).unwrap();
            path
        })
        .collect();
    check_outsiders(&model, &files, "synthetic");
    std::fs::remove_dir_all(dir).unwrap();
}

/// An input with unmeasured bins (every 7th valid bin of a training material, on one channel):
/// they are left out of its error, so it still comes back at its point with no error, and the
/// share is reported.
#[test]
fn unmeasured_bins_are_left_out_of_the_error() {
    let (dir, paths, bytes) = fitted("project-gaps", 8, "8x8x16", FitOptions::default());
    let model = Model::from_bytes(&bytes).unwrap();
    let mut table = gp_train::io::merl::MerlFile::read(&paths[3]).unwrap();
    let bins = model.table_shape().bins();
    let valid: Vec<usize> = (0..bins).filter(|&b| model.is_valid_bin(b)).collect();
    let gaps: Vec<usize> = valid.iter().copied().step_by(7).collect();
    for &b in &gaps {
        table.values[bins + b] = -1.0;
    }
    let path = dir.join("gaps.binary");
    table.write(&path).unwrap();
    let p = &projected(&model, std::slice::from_ref(&path))[0];
    let want = gaps.len() as f64 / valid.len() as f64;
    assert!(
        (p.unmeasured - want).abs() <= 1e-12,
        "{} against {want}",
        p.unmeasured
    );
    assert!(p.error <= 1e-6, "error {}", p.error);
    assert!(p.data_space_error <= 1e-6, "error {}", p.data_space_error);
    for (a, b) in p.latent.iter().zip(latent_of(&model, 3)) {
        assert!((a - b).abs() <= 1e-4);
    }
    // A material the model never saw, with the same gaps: its error, with the gaps' Gram taken
    // out, is the dense error over the bins it measured.
    let mut outsider = gp_train::synth::material(99, 1, model.table_shape()).table;
    for &b in &gaps {
        outsider.values[bins + b] = -1.0;
    }
    let path = dir.join("outsider-gaps.binary");
    outsider.write(&path).unwrap();
    let p = &projected(&model, std::slice::from_ref(&path))[0];
    let dense = dense_error(&model, &path, &p.data_space_latent);
    assert!(
        (dense - p.data_space_error).abs() <= 1e-6 * dense,
        "dense {dense} against {}",
        p.data_space_error
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// An input whose table shape is not the model's is refused, naming the file.
#[test]
fn a_table_of_another_shape_is_refused_by_name() {
    let (dir, _, bytes) = fitted("project-shape", 4, "8x8x16", FitOptions::default());
    let model = Model::from_bytes(&bytes).unwrap();
    let (other, files) = database("project-shape-other", 2, "8x8x32");
    let err = project(
        &model,
        &open_inputs(&files[..1]).unwrap(),
        EVALS,
        &Progress::hidden(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains(&files[0].display().to_string()) && err.contains("8x8x32"),
        "{err}"
    );
    std::fs::remove_dir_all(dir).unwrap();
    std::fs::remove_dir_all(other).unwrap();
}

/// `fit --init`'s new materials, placed as `project` places a file.
mod warm_start {
    use gp_core::host::DataSpaceExt;
    use gp_core::Model;
    use gp_train::fit::gram::{cosine_weight, gram_pass};
    use gp_train::fit::latent_search::{Projector, Target, EVALS};
    use gp_train::fit::options::DEFAULT_SPACE;
    use gp_train::fit::warm_start::warm_start;
    use gp_train::fit::FitOptions;
    use gp_train::io::inputs::InputSet;
    use gp_train::progress::Progress;

    /// The physical error of input j's reconstruction at `q` by the GP of `members` (their
    /// points `points`), recomputed densely in f64 from the files: `T⁻¹(μ (1 − Σ wᵢ) + Σ wᵢ Zᵢ)`,
    /// clamped at 0, against j's values, cosine-weighted over the pass's valid bins.
    fn dense_physical_error(
        inputs: &InputSet,
        pass: &gp_train::fit::gram::GramPass,
        members: &[usize],
        projector: &Projector<'_>,
        j: usize,
        q: &[f64],
    ) -> f64 {
        let bins = pass.shape.bins();
        let rows = inputs.read_chunk(0..bins).unwrap();
        let w = projector.weights(q);
        let kept: f64 = w.sum();
        let (mut num, mut den) = (0.0, 0.0);
        for b in (0..bins).filter(|&b| pass.valid[b]) {
            let cc = cosine_weight(pass.shape, b);
            for c in 0..3 {
                // The pass's scales: per bin, channel-interleaved; none (1) for the linear space.
                let scale = pass
                    .space_scales
                    .get(b * 3 + c)
                    .map_or(1.0, |&s| f64::from(s));
                let y = |i: usize| pass.space.from_physical(rows[i][c * bins + b], scale);
                let mean = members.iter().map(|&i| y(i)).sum::<f64>() / members.len() as f64;
                let m = mean * (1.0 - kept)
                    + members
                        .iter()
                        .zip(w.iter())
                        .map(|(&i, wi)| wi * y(i))
                        .sum::<f64>();
                let got = pass.space.to_physical(m, scale).max(0.0);
                let want = rows[j][c * bins + b];
                num += cc * (got - want).powi(2);
                den += cc * want * want;
            }
        }
        (num / den).sqrt()
    }

    /// In the default space, new materials start where their physical error (recomputed densely
    /// from the files) is no higher than at the Gram search's optimum, and lower for half of
    /// them here (the others' optimum is already the physical one): at 8 × 8 × 16 the
    /// refinement's sample is every valid bin.
    #[test]
    fn new_materials_start_at_the_refined_projection() {
        let dir = std::env::temp_dir().join(format!("gpbrdf-warm-start-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let shape = gp_train::brdf::tabulate::parse_resolution("8x8x16").unwrap();
        let progress = Progress::hidden();
        let paths =
            gp_train::synth::write_database(&dir.join("db"), 9, 5, shape, &progress).unwrap();
        let opts = FitOptions {
            dim: 2,
            max_evals: 300,
            ..FitOptions::default()
        };
        assert_eq!(opts.space, DEFAULT_SPACE);
        let old = dir.join("old.gpb");
        gp_train::fit::fit_to_file(&paths[..5], &old, &opts, &progress).unwrap();
        let bytes = std::fs::read(&old).unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        let inputs = InputSet::open(&paths).unwrap();
        let pass = gram_pass(&inputs, opts.placement, opts.space, false, &progress).unwrap();
        let ws = warm_start(&inputs, &pass, &model, &opts, &progress).unwrap();
        let members: Vec<usize> = (0..5).collect();
        let points: Vec<f64> = ws.start[..5 * 2].to_vec();
        let mut lower = 0;
        for j in 5..9 {
            let target = Target::from_gram(pass.placement(), pass.n, &members, j);
            let projector = Projector::new(target, &points, 2, opts.nugget).unwrap();
            let gram = projector.project(EVALS).latent;
            let at = |q: &[f64]| dense_physical_error(&inputs, &pass, &members, &projector, j, q);
            let (refined, searched) = (at(&ws.start[j * 2..j * 2 + 2]), at(&gram));
            assert!(
                refined <= searched * (1.0 + 1e-9),
                "input {j}: the start's error {refined} is above the search's {searched}"
            );
            lower += usize::from(refined < searched * (1.0 - 1e-6));
        }
        assert!(
            lower >= 2,
            "the refinement lowered only {lower} of 4 starts"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}
