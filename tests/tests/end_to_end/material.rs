//! Materials against independent truth: kriging weights vs a dense f64 solve, exact
//! reproduction of every training table, the reported truncation bounds, bake, concurrency and
//! bad input.

use gp_core::{BakedMaterial, Brdf, Error, Interpolation, Material, MaterialOptions, Model};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;
use gp_train::progress::Progress;
use gpbrdf_tests::dense::lu_logdet_solve;
use gpbrdf_tests::{fitted, latent_of};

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
    let k_matrix: Vec<f64> = (0..n * n)
        .map(|ij| {
            let (i, j) = (ij / n, ij % n);
            let r2: f64 = x[i].iter().zip(&x[j]).map(|(a, b)| (a - b).powi(2)).sum();
            (-r2 / 2.0).exp() + if i == j { diag } else { 0.0 }
        })
        .collect();
    for q in queries(&model, 40) {
        let k: Vec<f64> = x
            .iter()
            .map(|xi| (-xi.iter().zip(&q).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / 2.0).exp())
            .collect();
        let (_, want) = lu_logdet_solve(&k_matrix, &k, n, 1);
        let mut got = vec![0.0; n];
        gp_core::kernel::kriging_weights(&model, &q, &mut got).unwrap();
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
    std::fs::remove_dir_all(&dir).unwrap();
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
    let bins = model.shape().bins();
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
        gp_core::kernel::kriging_weights(&model, &q, &mut w).unwrap();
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
        let dirs: Vec<([f32; 3], [f32; 3])> = gpbrdf_tests::spread_half_diffs(4000, 1.4)
            .into_iter()
            .map(|hd| {
                let (wi, wo) = hd.to_directions();
                (wi.map(|v| v as f32), wo.map(|v| v as f32))
            })
            .collect();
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
        assert!(m.eval_batch(&wi[1..], &wo, &mut out).is_err());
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
    use gp_core::format::{Layout, Precision};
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
    use gpbrdf_tests::dense::dense_z_and_bins;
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
    // τ per value: the median over the materials, as the f32 the model stores.
    let tau: Vec<f64> = (0..d)
        .map(|k| {
            let mut col: Vec<f64> = z.iter().map(|r| r[k]).collect();
            col.sort_by(f64::total_cmp);
            let median = if n % 2 == 1 {
                col[n / 2]
            } else {
                0.5 * (col[n / 2 - 1] + col[n / 2])
            };
            (fraction * median).max(1e-9) as f32 as f64
        })
        .collect();
    let floor = |t: f64| t / (1u64 << 20) as f64;
    let forward = |r: f64, t: f64| {
        let r = r.max(floor(t));
        if r / t > 30.0 {
            r
        } else {
            t * ((r / t).exp() - 1.0).ln()
        }
    };
    let inverse = |y: f64, t: f64| {
        let r = if y / t > 30.0 {
            y
        } else {
            t * (1.0 + (y / t).exp()).ln()
        };
        if r <= floor(t) * (1.0 + 1.0 / 1024.0) {
            0.0
        } else {
            r
        }
    };
    let y: Vec<Vec<f64>> = z
        .iter()
        .map(|r| r.iter().zip(&tau).map(|(v, t)| forward(*v, *t)).collect())
        .collect();
    let mu: Vec<f64> = (0..d)
        .map(|k| y.iter().map(|r| r[k]).sum::<f64>() / n as f64)
        .collect();
    let h = model.header();
    let x: Vec<Vec<f64>> = (0..n).map(|i| latent_of(&model, i)).collect();
    let kernel = |a: &[f64], b: &[f64]| {
        (-a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>() / 2.0).exp()
    };
    let k_matrix: Vec<f64> = (0..n * n)
        .map(|ij| {
            let (i, j) = (ij / n, ij % n);
            kernel(&x[i], &x[j]) + if i == j { h.nugget + h.fit.jitter } else { 0.0 }
        })
        .collect();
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
        let q: Vec<f64> = x[a]
            .iter()
            .zip(&x[b])
            .map(|(p, r)| p + t * (r - p))
            .collect();
        let k: Vec<f64> = x.iter().map(|xi| kernel(xi, &q)).collect();
        let (_, w) = lu_logdet_solve(&k_matrix, &k, n, 1);
        let m: Material<'_, 16> = Material::new(&model, &q, options).unwrap();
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
