//! Materials against independent truth: kriging weights vs a dense f64 solve, exact
//! reproduction of every training table, the reported truncation bounds, bake, concurrency and
//! bad input (`material_dense` holds the dense recomputations in every precision, layout and
//! data space).

use gp_core::host::ModelExt;
use gp_core::{BakedMaterial, Brdf, Error, Interpolation, Material, MaterialOptions, Model};
use gp_train::fit::FitOptions;
use gp_train::io::merl::MerlFile;
use gpbrdf_tests::dense::{kernel_matrix, kernel_vector, lu_logdet_solve};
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
            let a = m.eval(*wo, *wi);
            let b = baked.eval(*wo, *wi);
            for c in 0..3 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-5 * a[c].abs().max(1e-6),
                    "{interpolation:?}: {a:?} vs {b:?}"
                );
            }
        }
        let serial: Vec<[f32; 3]> = dirs.iter().map(|(wi, wo)| m.eval(*wo, *wi)).collect();
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..8)
                .map(|_| {
                    s.spawn(|| {
                        dirs.iter()
                            .map(|(wi, wo)| m.eval(*wo, *wi))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            for h in handles {
                assert!(h.join().unwrap() == serial, "threads disagree");
            }
        });
        let mut out = vec![[0.0f32; 3]; dirs.len()];
        let (wi, wo): (Vec<_>, Vec<_>) = dirs.iter().cloned().unzip();
        m.eval_batch(&wo, &wi, &mut out).unwrap();
        assert!(out == serial);
        assert_eq!(
            m.eval_batch(&wo, &wi[1..], &mut out),
            Err(Error::LengthMismatch {
                expected: out.len(),
                actual: out.len() - 1
            })
        );
        assert_eq!(
            m.eval_batch(&wo[2..], &wi, &mut out),
            Err(Error::LengthMismatch {
                expected: out.len(),
                actual: out.len() - 2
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
            m.eval_batch(&wo, &wi, &mut out).unwrap();
            for k in 0..len {
                let want = m.eval(wo[k], wi[k]);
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
