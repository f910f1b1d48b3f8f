//! Attachments through the C API against a dense f64 recomputation from the `.npy` the user
//! attached: `ā + Σ wᵢ (aᵢ − ā)` with kriging weights solved here in f64 from the latent points
//! (`K + (δ + jitter) I`, the nugget's bump at the nearest point, as gp-core documents), at
//! interior latent points and at the training points; a truncated material against the same sum
//! over its kept rows, within its error bound of the full one; and the names, lengths and bad
//! calls.

mod common;

use gp_core::host::ModelExt;
use std::ffi::{CStr, CString};
use std::os::unix::ffi::OsStrExt;

use gp_core::Model;
use gp_train::io::npy::encode_npy_f64;
use gpbrdf::error::*;
use gpbrdf::material::*;
use gpbrdf::model::*;

use common::*;

/// `K⁻¹ k(q)` in f64 by Gaussian elimination (no shared code with gp-core or gp-train).
fn dense_weights(model: &Model<'_>, q: &[f64]) -> Vec<f64> {
    let (n, d) = (model.material_count(), model.latent_dim());
    let x = |i: usize| -> Vec<f64> { (0..d).map(|k| model.latent(i, k)).collect() };
    let r2 = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>();
    let diagonal = model.header().nugget + model.header().fit.jitter;
    let mut a = vec![0.0; n * (n + 1)];
    for i in 0..n {
        for j in 0..n {
            a[i * (n + 1) + j] =
                (-0.5 * r2(&x(i), &x(j))).exp() + if i == j { diagonal } else { 0.0 };
        }
        a[i * (n + 1) + n] = (-0.5 * r2(&x(i), q)).exp();
    }
    // The nugget's bump at the nearest point (gp_core::host::nugget_bump, a closed form of r²
    // and the nearest-neighbour distance), which makes the weights eᵢ at xᵢ.
    let nearest = (0..n)
        .min_by(|&p, &s| r2(&x(p), q).total_cmp(&r2(&x(s), q)))
        .unwrap();
    let nn2 = (0..n)
        .filter(|&j| j != nearest)
        .map(|j| r2(&x(nearest), &x(j)))
        .fold(f64::INFINITY, f64::min);
    a[nearest * (n + 1) + n] += diagonal * gp_core::host::nugget_bump(r2(&x(nearest), q), nn2);
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| {
                a[i * (n + 1) + c]
                    .abs()
                    .total_cmp(&a[j * (n + 1) + c].abs())
            })
            .unwrap();
        for k in 0..=n {
            a.swap(c * (n + 1) + k, p * (n + 1) + k);
        }
        for i in 0..n {
            if i != c {
                let f = a[i * (n + 1) + c] / a[c * (n + 1) + c];
                for k in c..=n {
                    a[i * (n + 1) + k] -= f * a[c * (n + 1) + k];
                }
            }
        }
    }
    (0..n)
        .map(|i| a[i * (n + 1) + n] / a[i * (n + 1) + i])
        .collect()
}

fn new_material(model: *const GpbModel, latent: &[f64], capacity: usize) -> *mut GpbMaterial {
    let mut options = gpb_material_options_default();
    options.capacity = capacity;
    options.threshold = 0.0;
    material_with(model, latent, &options).unwrap_or_else(|_| panic!("{}", last_error()))
}

#[test]
fn attachments_match_a_dense_sum_over_the_npy_rows() {
    let dir = scratch("attachments");
    let (model_path, _) = small_model(&dir, 7, 2);
    let bytes = std::fs::read(&model_path).unwrap();
    let n = Model::from_bytes(&bytes).unwrap().material_count();
    // A user's vectors: smooth, of mixed sign and scale.
    let k = 37;
    let values: Vec<f64> = (0..n * k)
        .map(|ik| {
            let (i, j) = ((ik / k) as f64, (ik % k) as f64);
            (0.7 * i + 0.13 * j).sin() * (1.0 + 0.5 * i) + 0.01 * j
        })
        .collect();
    let npy = dir.join("coefficients.npy");
    std::fs::write(&npy, encode_npy_f64(&[n, k], &values)).unwrap();
    let attached = dir.join("attached.gpb");
    gp_train::cli::attach::attach(
        &model_path,
        "coefficients",
        &npy,
        &attached,
        &mut Vec::new(),
    )
    .unwrap();
    let bytes = std::fs::read(&attached).unwrap();
    let core = Model::from_bytes(&bytes).unwrap();

    let path = CString::new(attached.as_os_str().as_bytes()).unwrap();
    let mut model: *mut GpbModel = std::ptr::null_mut();
    // SAFETY: NUL-terminated path, valid out-pointer.
    assert_eq!(unsafe { gpb_model_open(path.as_ptr(), &mut model) }, GPB_OK);
    // SAFETY: live model throughout.
    unsafe {
        assert_eq!(gpb_model_attachment_count(model), 2);
        let name = |a| {
            CStr::from_ptr(gpb_model_attachment_name(model, a))
                .to_str()
                .unwrap()
        };
        assert_eq!(name(0), "albedo");
        assert_eq!(name(1), "coefficients");
        assert_eq!(gpb_model_attachment_len(model, 1), k);
        assert_eq!(gpb_model_attachment_len(model, 0), 48);
        assert!(gpb_model_attachment_name(model, 2).is_null());
        assert_eq!(gpb_model_attachment_len(model, 2), 0);
        assert_eq!(gpb_model_attachment_count(std::ptr::null()), 0);
    }

    let mean: Vec<f64> = (0..k)
        .map(|j| (0..n).map(|i| values[i * k + j]).sum::<f64>() / n as f64)
        .collect();
    let scale = values.iter().map(|v| v.abs()).sum::<f64>() / values.len() as f64;
    let lat = |i: usize| -> Vec<f64> { (0..2).map(|c| core.latent(i, c)).collect() };
    // Interior points: midpoints and a three-way blend; then the training points themselves.
    let mut points: Vec<Vec<f64>> = (0..n - 1)
        .map(|i| {
            lat(i)
                .iter()
                .zip(lat(i + 1))
                .map(|(a, b)| 0.5 * (a + b))
                .collect()
        })
        .collect();
    points.push(
        (0..2)
            .map(|c| (lat(0)[c] + lat(2)[c] + lat(4)[c]) / 3.0)
            .collect(),
    );
    let interior = points.len();
    points.extend((0..n).map(lat));
    for (p, q) in points.iter().enumerate() {
        let w = dense_weights(&core, q);
        let m = new_material(model, q, GPB_MAX_CAPACITY);
        let mut out = vec![0.0f32; k];
        // SAFETY: live material, k writable floats.
        let status = unsafe { gpb_material_attachment(m, 1, out.as_mut_ptr(), k) };
        assert_eq!(status, GPB_OK);
        for j in 0..k {
            let want = mean[j]
                + (0..n)
                    .map(|i| w[i] * (values[i * k + j] - mean[j]))
                    .sum::<f64>();
            let got = out[j] as f64;
            assert!(
                (got - want).abs() <= 1e-5 * want.abs().max(scale),
                "point {p} ({}) value {j}: {got} against {want}",
                if p < interior { "interior" } else { "training" }
            );
        }
        // SAFETY: live material.
        unsafe { gpb_material_free(m) };
    }

    // A material keeping 3 rows: its own kept rows' sum, within its bound of the full sum.
    let q = &points[0];
    let w = dense_weights(&core, q);
    let m = new_material(model, q, 3);
    let mut out = vec![0.0f32; k];
    // SAFETY: live material, k writable floats.
    let bound = unsafe {
        assert_eq!(gpb_material_attachment(m, 1, out.as_mut_ptr(), k), GPB_OK);
        gpb_material_attachment_error_bound(m, 1)
    };
    assert!(bound > 0.0);
    for j in 0..k {
        let full = mean[j]
            + (0..n)
                .map(|i| w[i] * (values[i * k + j] - mean[j]))
                .sum::<f64>();
        assert!(
            (out[j] as f64 - full).abs() <= bound * (1.0 + 1e-6) + 1e-6 * scale,
            "value {j}: truncated {} against {full}, bound {bound}",
            out[j]
        );
    }

    // Bad calls: NULL, a wrong length, an index out of range.
    // SAFETY: live material and model; NULL where the call must refuse it.
    unsafe {
        assert_eq!(
            gpb_material_attachment(std::ptr::null(), 1, out.as_mut_ptr(), k),
            GPB_NULL_POINTER
        );
        assert_eq!(
            gpb_material_attachment(m, 1, std::ptr::null_mut(), k),
            GPB_NULL_POINTER
        );
        assert_eq!(
            gpb_material_attachment(m, 1, out.as_mut_ptr(), k - 1),
            GPB_INVALID_ARGUMENT
        );
        assert!(last_error().contains("holds 37 values"), "{}", last_error());
        assert_eq!(
            gpb_material_attachment(m, 2, out.as_mut_ptr(), k),
            GPB_INVALID_ARGUMENT
        );
        assert!(last_error().contains("2 attachments"), "{}", last_error());
        gpb_material_free(m);
        gpb_model_free(model);
    }
    std::fs::remove_dir_all(dir).unwrap();
}
