//! Materials against independent truth: kriging weights vs a dense f64 solve, exact
//! reproduction of every training table, the reported truncation bounds, bake, concurrency and
//! bad input.

use gp_core::{BakedMaterial, Brdf, Error, Interpolation, Material, MaterialOptions, Model};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;
use gp_train::progress::Progress;
use gpbrdf_tests::dense::{kernel_matrix, kernel_vector, lu_logdet_solve};
use gpbrdf_tests::{fitted, latent_of};

/// The point a fraction `t` of the way from `p` to `r`.
fn between(p: &[f64], r: &[f64], t: f64) -> Vec<f64> {
    p.iter().zip(r).map(|(p, r)| p + t * (r - p)).collect()
}

/// A deterministic spread of query points around the training points.
fn queries(model: &Model<'_>, count: usize) -> Vec<Vec<f64>> {
    (0..count)
        .map(|q| {
            let a = latent_of(model, q % model.material_count());
            let b = latent_of(model, (q * 7 + 3) % model.material_count());
            let t = (q as f64 * 0.618).fract();
            a.iter()
                .zip(&b)
                .enumerate()
                .map(|(k, (x, y))| x + t * (y - x) + 0.05 * ((q + k) as f64).sin())
                .collect()
        })
        .collect()
}

#[test]
fn weights_match_a_dense_solve() {
    let (dir, _, bytes) = fitted(
        "mat-weights",
        16,
        "6x6x12",
        FitOptions {
            dim: 3,
            max_evals: 2000,
            ..FitOptions::paper()
        },
    );
    let model = Model::from_bytes(&bytes).unwrap();
    let n = model.material_count();
    let h = model.header();
    let x: Vec<Vec<f64>> = (0..n).map(|i| latent_of(&model, i)).collect();
    let diag = h.nugget + h.fit.jitter;
    let k_matrix = kernel_matrix(&x, diag);
    // Half-way into each training point's bump, and 40 points between materials.
    let radius = |i: usize| {
        0.5 * (0..n)
            .filter(|&j| j != i)
            .map(|j| distance(&x[i], &x[j]))
            .fold(f64::INFINITY, f64::min)
    };
    let step = |i: usize, s: f64| -> Vec<f64> {
        let u: Vec<f64> = (0..x[i].len())
            .map(|c| ((i + 3 * c) as f64).sin())
            .collect();
        let norm = u.iter().map(|v| v * v).sum::<f64>().sqrt();
        x[i].iter().zip(&u).map(|(p, v)| p + s * v / norm).collect()
    };
    let inside: Vec<Vec<f64>> = (0..n).map(|i| step(i, 0.5 * radius(i))).collect();
    for q in inside.into_iter().chain(queries(&model, 40)) {
        let k = kernel_vector(&x, &q, diag);
        let (_, want) = lu_logdet_solve(&k_matrix, &k, n, 1);
        let mut got = vec![0.0; n];
        gp_core::host::kriging_weights(&model, &q, &mut got).unwrap();
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
        for i in 0..n {
            assert!(
                (got[i] - want[i]).abs() <= 1e-10 * scale,
                "w[{i}] {} vs {}",
                got[i],
                want[i]
            );
        }
    }
    // Continuous at every training point: the weights approach eᵢ in proportion to the step
    // (a jump, as the paper's δ·[x = x'] leaves, would not shrink with it).
    for i in 0..n {
        let gap = |s: f64| {
            let mut w = vec![0.0; n];
            gp_core::host::kriging_weights(&model, &step(i, s * radius(i)), &mut w).unwrap();
            (0..n)
                .map(|j| (w[j] - f64::from(u8::from(i == j))).abs())
                .fold(0.0, f64::max)
        };
        let (near, nearer) = (gap(1e-3), gap(1e-4));
        assert!(
            nearer < 0.2 * near && nearer < 1e-2,
            "point {i}: |w − eᵢ| = {near:e} at 1e-3 rᵢ, {nearer:e} at 1e-4 rᵢ"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn every_training_point_reproduces_its_table() {
    // 24×24×48 = 27,648 bins: more than one streaming chunk (16,384 bins).
    let (dir, paths, bytes) = fitted(
        "mat-exact",
        12,
        "24x24x48",
        FitOptions {
            dim: 2,
            max_evals: 2000,
            ..FitOptions::paper()
        },
    );
    let model = Model::from_bytes(&bytes).unwrap();
    for (i, path) in paths.iter().enumerate() {
        let table = MerlFile::read(path).unwrap();
        let m: Material<'_, 8> =
            Material::new(&model, &latent_of(&model, i), MaterialOptions::default()).unwrap();
        assert_eq!(
            m.rows().len(),
            1,
            "material {i} keeps {} rows",
            m.rows().len()
        );
        assert_eq!(
            (
                m.rows()[0].index as usize,
                m.rows()[0].weight,
                m.mean_weight()
            ),
            (i, 1.0, 0.0)
        );
        let t = table.table();
        let shape = table.shape;
        for b in 0..shape.bins() {
            let want = t.bin_value(shape.bin_at(b));
            match m.bin_value(b) {
                Some(got) => {
                    // 1e-6 relative within f32's normal range; below it (< 1.2e-38 sr⁻¹) f32 flushes.
                    for c in 0..3 {
                        let tol = (1e-6 * want[c].abs()).max(f32::MIN_POSITIVE as f64);
                        assert!(
                            (got[c] - want[c]).abs() <= tol,
                            "material {i} bin {b}: {got:?} vs {want:?}"
                        );
                    }
                }
                None => assert!(
                    table.values[b] < 0.0 || model.header().valid_bins < shape.bins() as u64
                ),
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn truncation_bounds_hold_at_random_latent_points() {
    let (dir, _, bytes) = fitted(
        "mat-bounds",
        24,
        "8x8x16",
        FitOptions {
            dim: 2,
            max_evals: 2000,
            ..FitOptions::paper()
        },
    );
    let model = Model::from_bytes(&bytes).unwrap();
    let bins = model.table_shape().bins();
    let n = model.material_count();
    // Largest stored magnitude per row (and the mean, last): for the f32 rounding slack.
    let row_max: Vec<f64> = (0..=n)
        .map(|i| {
            (0..bins)
                .flat_map(|b| (0..3).map(move |c| (b, c)))
                .map(|(b, c)| {
                    if i == n {
                        model.mean_value(c, b)
                    } else {
                        model.row_value(i, c, b)
                    }
                    .abs() as f64
                })
                .fold(0.0, f64::max)
        })
        .collect();
    let mut exercised = 0;
    for q in queries(&model, 60) {
        let full: Material<'_, 64> = Material::new(
            &model,
            &q,
            MaterialOptions {
                capacity: 64,
                threshold: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(full.dropped_mass(), 0.0);
        let mut w = vec![0.0; n];
        gp_core::host::kriging_weights(&model, &q, &mut w).unwrap();
        // Each evaluation sums f32-stored values (relative rounding ≤ 2⁻²⁴) with these weights.
        let storage = (0..n).map(|i| w[i].abs() * row_max[i]).sum::<f64>()
            + (1.0 - w.iter().sum::<f64>()).abs() * row_max[n];
        let slack = 2.0 * storage * 2f64.powi(-24) + 1e-12;
        for capacity in [1, 2, 4, 8] {
            let opts = MaterialOptions {
                capacity,
                threshold: 0.0,
                clamp_negative: false,
                ..Default::default()
            };
            let m: Material<'_, 8> = Material::new(&model, &q, opts).unwrap();
            let (mut max_err, mut sq, mut count) = (0.0f64, 0.0, 0usize);
            for b in 0..bins {
                if let (Some(a), Some(r)) = (m.bin_value(b), full.bin_value(b)) {
                    for c in 0..3 {
                        let e = (a[c] - r[c]).abs();
                        max_err = max_err.max(e);
                        sq += e * e;
                        count += 1;
                    }
                }
            }
            let rms = (sq / count as f64).sqrt();
            assert!(
                max_err <= m.error_bound_max() + slack,
                "max {max_err} > bound {}",
                m.error_bound_max()
            );
            assert!(
                rms <= m.error_bound_rms() + slack,
                "rms {rms} > bound {}",
                m.error_bound_rms()
            );
            if m.dropped_mass() > 1e-3 {
                exercised += 1;
            }
        }
    }
    assert!(
        exercised > 20,
        "truncation rarely dropped anything ({exercised})"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bake_concurrency_and_bad_input() {
    let (dir, _, bytes) = fitted(
        "mat-misc",
        10,
        "10x10x20",
        FitOptions {
            dim: 2,
            max_evals: 2000,
            ..FitOptions::paper()
        },
    );
    let model = Model::from_bytes(&bytes).unwrap();
    let q = queries(&model, 1).remove(0);
    for interpolation in [Interpolation::Nearest, Interpolation::Trilinear] {
        let m: Material<'_, 16> = Material::new(
            &model,
            &q,
            MaterialOptions {
                interpolation,
                ..Default::default()
            },
        )
        .unwrap();
        let mut buf = vec![0.0f32; m.baked_len()];
        let baked: BakedMaterial<'_> = m.bake(&mut buf).unwrap();
        let dirs = gpbrdf_tests::spread_pairs(4000, 1.4);
        for (wi, wo) in &dirs {
            let a = m.eval(*wi, *wo);
            let b = baked.eval(*wi, *wo);
            for c in 0..3 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-5 * a[c].abs().max(1e-6),
                    "{interpolation:?}: {a:?} vs {b:?}"
                );
            }
        }
        let serial: Vec<[f32; 3]> = dirs.iter().map(|(a, b)| m.eval(*a, *b)).collect();
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..8)
                .map(|_| s.spawn(|| dirs.iter().map(|(a, b)| m.eval(*a, *b)).collect::<Vec<_>>()))
                .collect();
            for h in handles {
                assert!(h.join().unwrap() == serial, "threads disagree");
            }
        });
        let mut out = vec![[0.0f32; 3]; dirs.len()];
        let (wi, wo): (Vec<_>, Vec<_>) = dirs.iter().cloned().unzip();
        m.eval_batch(&wi, &wo, &mut out).unwrap();
        assert!(out == serial);
        assert_eq!(
            m.eval_batch(&wi[1..], &wo, &mut out),
            Err(Error::LengthMismatch {
                expected: out.len(),
                actual: out.len() - 1
            })
        );
        // The batch looks a few pairs ahead: pairs without a bin (NaN, below the horizon) at
        // any position, and lengths around the look-ahead, give eval's bits pair by pair.
        let mut mixed: Vec<([f32; 3], [f32; 3])> = dirs.iter().take(40).cloned().collect();
        for k in [0, 3, 8, 9, 17] {
            mixed[k].0 = if k % 2 == 0 {
                [f32::NAN, 0.0, 1.0]
            } else {
                [0.0, 0.0, -1.0]
            };
        }
        for len in [0, 1, 7, 8, 9, 16, 40] {
            let (wi, wo): (Vec<_>, Vec<_>) = mixed[..len].iter().cloned().unzip();
            let mut out = vec![[7.0f32; 3]; len];
            m.eval_batch(&wi, &wo, &mut out).unwrap();
            for k in 0..len {
                let want = m.eval(wi[k], wo[k]);
                assert!(
                    out[k].map(f32::to_bits) == want.map(f32::to_bits),
                    "{interpolation:?}, length {len}, pair {k}: {:?} against {want:?}",
                    out[k]
                );
            }
        }
        for bad in [
            [f32::NAN, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [0.0; 3],
            [f32::INFINITY, 0.0, 1.0],
        ] {
            assert_eq!(m.eval(bad, [0.0, 0.0, 1.0]), [0.0; 3]);
            assert_eq!(m.eval([0.0, 0.0, 1.0], bad), [0.0; 3]);
        }
    }
    let opts = MaterialOptions::default();
    assert_eq!(
        Material::<8>::new(&model, &[0.0], opts).unwrap_err(),
        Error::DimensionMismatch {
            expected: 2,
            actual: 1
        }
    );
    assert_eq!(
        Material::<8>::new(&model, &[f64::NAN, 0.0], opts).unwrap_err(),
        Error::NonFiniteLatent
    );
    // Far from every material: the weights vanish and the mean remains.
    let far: Material<'_, 8> = Material::new(&model, &[1e6, -1e6], opts).unwrap();
    assert!(far.rows().is_empty());
    assert_eq!(far.mean_weight(), 1.0);
    std::fs::remove_dir_all(&dir).unwrap();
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
                        let got = m.eval(*wi, *wo);
                        let want =
                            reference.eval(wi.map(f64::from), wo.map(f64::from), interpolation);
                        let limit = bound.eval(wi.map(f64::from), wo.map(f64::from), interpolation);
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
