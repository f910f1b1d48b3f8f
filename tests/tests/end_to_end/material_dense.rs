//! Materials against dense f64 recomputations from the input files, in every precision,
//! layout and data space: f16 beyond its range, the softplus space, explicit weights, interior
//! points of the paper's construction.

use gp_core::host::ModelExt;
use gp_core::{Error, Interpolation, Material, MaterialOptions, Model};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;
use gp_train::progress::Progress;
use gpbrdf_tests::dense::{kernel_matrix, kernel_vector, lu_logdet_solve};
use gpbrdf_tests::{fitted, latent_of};

/// The point a fraction `t` of the way from `p` to `r`.
fn between(p: &[f64], r: &[f64], t: f64) -> Vec<f64> {
    p.iter().zip(r).map(|(p, r)| p + t * (r - p)).collect()
}

#[test]
fn f16_models_keep_their_relative_precision_beyond_the_f16_range() {
    // Tables whose values reach 1e6 sr⁻¹ (f16's largest finite value is 65504): the per-row
    // power-of-two scales must keep every value at f16's relative precision, in both layouts.
    use gp_core::host::format::{Layout, Precision};
    use gp_core::TableShape;
    let dir = gpbrdf_tests::scratch_dir("mat-f16");
    let shape = TableShape::new(24, 24, 48, 3).unwrap(); // two streaming chunks
    let bins = shape.bins();
    let mut paths = Vec::new();
    for m in 0..4 {
        let values = (0..3 * bins)
            .map(|k| {
                let b = k % bins;
                // Spans 1e-3 .. 1e6 physical, different per material and channel.
                let e = ((b * 7 + m * 13 + k / bins) % 90) as f64 / 10.0 - 3.0;
                10f64.powf(e) / gp_core::MERL_SCALES[k / bins]
            })
            .collect();
        let p = dir.join(format!("m{m}.binary"));
        MerlFile::new(shape, values).unwrap().write(&p).unwrap();
        paths.push(p);
    }
    for layout in [Layout::RowMajor, Layout::BinMajor] {
        let model_path = dir.join(format!("{layout:?}.gpb"));
        let opts = FitOptions {
            dim: 2,
            precision: Precision::F16,
            layout,
            max_evals: 200,
            ..FitOptions::paper()
        };
        fit_to_file(
            std::slice::from_ref(&dir),
            &model_path,
            &opts,
            &Progress::hidden(),
        )
        .unwrap();
        let bytes = std::fs::read(&model_path).unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        assert!(
            model.row_scale(0) > 1.0,
            "rows beyond f16's range must be scaled"
        );
        for (i, p) in paths.iter().enumerate() {
            let table = MerlFile::read(p).unwrap();
            let m: Material<'_, 8> =
                Material::new(&model, &latent_of(&model, i), MaterialOptions::default()).unwrap();
            assert_eq!(m.uses_dense_kernel(), layout == Layout::BinMajor);
            for b in (0..bins).step_by(7) {
                let got = m.bin_value(b).unwrap();
                let want = table.table().bin_value(shape.bin_at(b));
                for c in 0..3 {
                    // f16: relative 2⁻¹¹ in its normal range; below 2⁻¹⁴ (after scaling) the
                    // spacing is 2⁻²⁴, so the error is at most half of that times the row scale.
                    let tol = (2f64.powi(-11) * want[c]).max(2f64.powi(-25) * model.row_scale(i));
                    assert!(
                        (got[c] - want[c]).abs() <= tol,
                        "{layout:?} {i} {b} {c}: {} vs {}",
                        got[c],
                        want[c]
                    );
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The softplus data space against a dense f64 recomputation from the input files: the test's
/// own medians, τ, forward map, mean, kernel solve and inverse map, compared value by value
/// with `Material` at points between materials. Values are never negative there.
#[test]
fn softplus_space_matches_a_dense_recomputation_between_materials() {
    use gp_core::{DataSpace, ScaleScope};
    use gpbrdf_tests::dense::{dense_z_and_bins, softplus};
    let fraction = 0.1;
    let (dir, paths, bytes) = fitted(
        "mat-softplus",
        10,
        "8x8x16",
        FitOptions {
            dim: 2,
            max_evals: 500,
            space: DataSpace::Softplus {
                fraction,
                scope: ScaleScope::Value,
            },
            ..FitOptions::paper()
        },
    );
    let model = Model::from_bytes(&bytes).unwrap();
    let (z, bins) = dense_z_and_bins(&paths);
    let (n, d, nb) = (z.len(), z[0].len(), bins.len());
    let tau = softplus::scales(&z, fraction);
    let (forward, inverse) = (softplus::forward, softplus::inverse);
    let y: Vec<Vec<f64>> = z
        .iter()
        .map(|r| r.iter().zip(&tau).map(|(v, t)| forward(*v, *t)).collect())
        .collect();
    let mu: Vec<f64> = (0..d)
        .map(|k| y.iter().map(|r| r[k]).sum::<f64>() / n as f64)
        .collect();
    let h = model.header();
    let x: Vec<Vec<f64>> = (0..n).map(|i| latent_of(&model, i)).collect();
    let diag = h.nugget + h.fit.jitter;
    let k_matrix = kernel_matrix(&x, diag);
    let options = MaterialOptions {
        clamp_negative: false,
        threshold: 0.0,
        ..MaterialOptions::default()
    };
    let mut worst = 0.0f64;
    for (a, b, t) in [
        (0, 1, 0.5),
        (2, 7, 0.3),
        (4, 9, 0.7),
        (3, 5, 0.5),
        (8, 6, 0.4),
    ] {
        let q = between(&x[a], &x[b], t);
        let (_, w) = lu_logdet_solve(&k_matrix, &kernel_vector(&x, &q, diag), n, 1);
        let m: Material<'_, 16> = Material::new(&model, &q, options).unwrap();
        assert!(m.uses_dense_kernel());
        for (kb, &bin) in bins.iter().enumerate() {
            let got = m.bin_value(bin).unwrap();
            for c in 0..3 {
                let col = c * nb + kb;
                let my = mu[col] + (0..n).map(|i| w[i] * (y[i][col] - mu[col])).sum::<f64>();
                let want = inverse(my, tau[col]);
                let err = (got[c] - want).abs();
                assert!(got[c] >= 0.0, "negative value {} at bin {bin}", got[c]);
                assert!(
                    err <= 1e-5 * want + 1e-6 * tau[col],
                    "bin {bin} channel {c}: {} vs {want} (τ {})",
                    got[c],
                    tau[col]
                );
                worst = worst.max(err / (want + tau[col]));
            }
        }
    }
    eprintln!("softplus space: worst error {worst:.2e} of (value + τ)");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn explicit_weights_mix_the_input_files() {
    let (dir, paths, bytes) = fitted(
        "mat-mix",
        6,
        "8x8x16",
        FitOptions {
            dim: 2,
            max_evals: 500,
            ..FitOptions::paper()
        },
    );
    let model = Model::from_bytes(&bytes).unwrap();
    let n = model.material_count();
    let (z, bins) = gpbrdf_tests::dense::dense_z_and_bins(&paths);
    let nb = bins.len();
    let options = MaterialOptions {
        clamp_negative: false,
        threshold: 0.0,
        ..MaterialOptions::default()
    };
    // A mix with an extrapolating weight: m = μ (1 − Σv) + Σ vᵢ Zᵢ, μ the files' mean.
    let v = [0.7, -0.3, 0.4, 0.0, 0.1, 0.25];
    let m: Material<'_, 8> = Material::from_weights(&model, &v, options).unwrap();
    let kept: f64 = v.iter().sum();
    for (k, &bin) in bins.iter().enumerate() {
        let got = m.bin_value(bin).unwrap();
        for c in 0..3 {
            let col = c * nb + k;
            let mu = z.iter().map(|r| r[col]).sum::<f64>() / n as f64;
            let want = mu * (1.0 - kept) + (0..n).map(|i| v[i] * z[i][col]).sum::<f64>();
            let scale = z.iter().map(|r| r[col].abs()).fold(0.0, f64::max);
            assert!(
                (got[c] - want).abs() <= 1e-6 * scale + 1e-12,
                "bin {bin} channel {c}: {} vs {want}",
                got[c]
            );
        }
    }
    // The kriging weights at a latent point give the material `new` makes there.
    let q: Vec<f64> = latent_of(&model, 0)
        .iter()
        .zip(latent_of(&model, 1))
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let mut w = vec![0.0; n];
    gp_core::host::kriging_weights(&model, &q, &mut w).unwrap();
    let by_weights: Material<'_, 8> = Material::from_weights(&model, &w, options).unwrap();
    let by_point: Material<'_, 8> = Material::new(&model, &q, options).unwrap();
    for &bin in &bins {
        assert_eq!(by_weights.bin_value(bin), by_point.bin_value(bin));
    }
    // Bad weights name what is wrong.
    let short = Material::<'_, 8>::from_weights(&model, &v[..5], options).unwrap_err();
    assert_eq!(
        short,
        Error::LengthMismatch {
            expected: n,
            actual: 5
        }
    );
    let nan = [0.5, f64::NAN, 0.0, 0.0, 0.0, 0.0];
    let bad = Material::<'_, 8>::from_weights(&model, &nan, options).unwrap_err();
    assert_eq!(bad, Error::InvalidOption { option: "weights" });
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Interior materials of the paper's construction against a dense f64 recomputation from the
/// input files alone: μ as the mean of the files' values, Zc, K by the definition and w(x) by
/// an LU solve, assembled into a table at the query point; `Material`'s nearest and trilinear
/// lookups are compared with that table's (the MERL reference lookup), for both precisions and
/// both layouts. A wrong stored mean fails here, although its weight is 0 at every training
/// point.
#[test]
fn interior_materials_match_a_dense_recomputation_in_every_precision_and_layout() {
    use gp_core::host::format::{Layout, Precision};
    use gp_core::MerlTable;
    use gpbrdf_tests::dense::dense_z_and_bins;
    let (dir, paths) = gpbrdf_tests::database("mat-dense-interior", 8, "8x8x16");
    let (z, bins) = dense_z_and_bins(&paths);
    let (n, nb) = (z.len(), bins.len());
    let mu: Vec<f64> = (0..z[0].len())
        .map(|k| z.iter().map(|r| r[k]).sum::<f64>() / n as f64)
        .collect();
    let shape = gp_core::TableShape::new(8, 8, 16, 3).unwrap();
    let pairs = gpbrdf_tests::spread_pairs(600, 1.5);
    for precision in [Precision::F32, Precision::F16] {
        for layout in [Layout::BinMajor, Layout::RowMajor] {
            let opts = FitOptions {
                dim: 2,
                max_evals: 300,
                precision,
                layout,
                ..FitOptions::paper()
            };
            let path = dir.join(format!("{precision:?}-{layout:?}.gpb"));
            fit_to_file(&[dir.join("db")], &path, &opts, &Progress::hidden()).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            let model = Model::from_bytes(&bytes).unwrap();
            let h = model.header();
            let x: Vec<Vec<f64>> = (0..n).map(|i| latent_of(&model, i)).collect();
            let diag = h.nugget + h.fit.jitter;
            let k_matrix = kernel_matrix(&x, diag);
            // Relative rounding of a stored value (f16: 2⁻¹¹ ≈ 4.9e-4; f32: 6e-8) and of the f32
            // sums, with margin, per unit of the rounding bound below.
            let tol = if precision == Precision::F16 {
                1e-3
            } else {
                1e-6
            };
            for (a, b, t) in [(0, 1, 0.5), (2, 7, 0.3), (5, 3, 0.6)] {
                let q = between(&x[a], &x[b], t);
                let (_, w) = lu_logdet_solve(&k_matrix, &kernel_vector(&x, &q, diag), n, 1);
                // The dense table at q: physical, clamped at 0, −1 where any input is missing.
                // Beside it, what rounding the stored values can change a value by, per unit of
                // relative rounding: |1 − Σw|·|μ| + Σ |wᵢ|·|zᵢ| (large where weights cancel).
                let mut table = vec![-1.0f64; 3 * shape.bins()];
                let mut bound = vec![-1.0f64; 3 * shape.bins()];
                let rest = 1.0 - w.iter().sum::<f64>();
                for (kb, &bin) in bins.iter().enumerate() {
                    for c in 0..3 {
                        let col = c * nb + kb;
                        let v = mu[col] + (0..n).map(|i| w[i] * (z[i][col] - mu[col])).sum::<f64>();
                        table[c * shape.bins() + bin] = v.max(0.0);
                        bound[c * shape.bins() + bin] = rest.abs() * mu[col].abs()
                            + (0..n).map(|i| (w[i] * z[i][col]).abs()).sum::<f64>();
                    }
                }
                let reference = MerlTable::new(shape, [1.0; 3], &table).unwrap();
                let bound = MerlTable::new(shape, [1.0; 3], &bound).unwrap();
                for interpolation in [Interpolation::Nearest, Interpolation::Trilinear] {
                    let options = MaterialOptions {
                        interpolation,
                        threshold: 0.0,
                        ..MaterialOptions::default()
                    };
                    let m: Material<'_, 16> = Material::new(&model, &q, options).unwrap();
                    for (wi, wo) in &pairs {
                        let got = m.eval(*wo, *wi);
                        let want =
                            reference.eval(wo.map(f64::from), wi.map(f64::from), interpolation);
                        let limit = bound.eval(wo.map(f64::from), wi.map(f64::from), interpolation);
                        for c in 0..3 {
                            let err = (got[c] as f64 - want[c]).abs();
                            assert!(
                                err <= tol * limit[c] + 1e-9,
                                "{precision:?} {layout:?} {interpolation:?} at {q:?}, channel \
                                 {c}: {} against {}",
                                got[c],
                                want[c]
                            );
                        }
                    }
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
