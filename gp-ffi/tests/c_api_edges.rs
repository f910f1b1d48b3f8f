//! The C API's edges, called from Rust: NULL arrays with a live material, empty and NULL
//! batches, MERL paths that are NULL or not UTF-8, zero-length bytes; and the table written to a
//! file against the material's own evaluations, read back through an independent MERL reader
//! (gp-train's) and the MERL reference lookup.

mod common;

use std::ffi::CString;
use std::os::unix::ffi::OsStrExt;

use gp_core::{Interpolation, MerlTable};
use gp_train::io::merl::MerlFile;
use gpbrdf::error::*;
use gpbrdf::material::*;
use gpbrdf::model::*;

use common::*;

#[test]
fn null_arrays_empty_batches_bad_paths_and_the_bake_file() {
    let dir = scratch("c-api-edges");
    let (model_path, _) = small_model(&dir, 4, 2);
    let path = CString::new(model_path.as_os_str().as_bytes()).unwrap();
    let mut model: *mut GpbModel = std::ptr::null_mut();
    // SAFETY: NUL-terminated path, valid out-pointer.
    assert_eq!(unsafe { gpb_model_open(path.as_ptr(), &mut model) }, GPB_OK);

    // Zero bytes, from a valid pointer.
    let mut other: *mut GpbModel = std::ptr::null_mut();
    let byte = [0u8; 1];
    // SAFETY: a valid pointer with length 0.
    let status = unsafe { gpb_model_from_bytes(byte.as_ptr(), 0, &mut other) };
    assert_eq!(status, GPB_FORMAT);
    assert!(other.is_null());
    assert!(last_error().contains("truncated"), "{}", last_error());

    let mut latent = [0.0f64; 2];
    // SAFETY: live model, two writable doubles.
    let status = unsafe { gpb_model_latent_point(model, 1, latent.as_mut_ptr(), 2) };
    assert_eq!(status, GPB_OK);
    latent[0] += 0.2;
    let mut m: *mut GpbMaterial = std::ptr::null_mut();
    // SAFETY: live model, 2 latent doubles, default options (NULL), valid out-pointer.
    let status = unsafe { gpb_material_new(model, latent.as_ptr(), 2, std::ptr::null(), &mut m) };
    assert_eq!(status, GPB_OK);

    let (wi, wo) = ([0.1f32, 0.2, 0.97], [-0.3f32, 0.1, 0.95]);
    let null = std::ptr::null::<f32>();
    // NULL directions give 0; NULL rgb does nothing (and does not crash).
    for (o, i) in [(null, wi.as_ptr()), (wo.as_ptr(), null), (null, null)] {
        let mut rgb = [7.0f32; 3];
        // SAFETY: live material; non-NULL arrays hold 3 floats.
        unsafe { gpb_material_eval(m, o, i, rgb.as_mut_ptr()) };
        assert_eq!(rgb, [0.0; 3]);
    }
    // SAFETY: as above, with rgb NULL.
    unsafe { gpb_material_eval(m, wo.as_ptr(), wi.as_ptr(), std::ptr::null_mut()) };
    let mut rgb = [0.0f32; 3];
    // SAFETY: live material, 3 floats each.
    unsafe { gpb_material_eval(m, wo.as_ptr(), wi.as_ptr(), rgb.as_mut_ptr()) };
    assert!(rgb.iter().all(|v| *v > 0.0), "{rgb:?}");

    // Batches: n = 0 is a no-op; NULL arrays are refused whatever n is.
    let mut out = [9.0f32; 3];
    // SAFETY: live material, n = 0 (nothing read or written).
    let status =
        unsafe { gpb_material_eval_batch(m, 0, wo.as_ptr(), wi.as_ptr(), out.as_mut_ptr()) };
    assert_eq!((status, out), (GPB_OK, [9.0; 3]));
    for n in [0, 1] {
        for k in 0..3 {
            let arrays = [wo.as_ptr(), wi.as_ptr(), out.as_ptr()];
            let mut p = arrays;
            p[k] = null;
            // SAFETY: live material; the non-NULL arrays hold 3 floats.
            let status = unsafe { gpb_material_eval_batch(m, n, p[0], p[1], p[2].cast_mut()) };
            assert_eq!(status, GPB_NULL_POINTER, "n {n}, array {k}");
            assert!(last_error().contains("NULL"), "{}", last_error());
        }
    }
    // SAFETY: live material, n so large that 12·n bytes overflow.
    let status = unsafe {
        gpb_material_eval_batch(
            m,
            usize::MAX / 4,
            wo.as_ptr(),
            wi.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    assert_eq!(status, GPB_INVALID_ARGUMENT);
    assert!(last_error().contains("too large"), "{}", last_error());

    // MERL paths: NULL, not UTF-8, a folder that does not exist.
    // SAFETY: live material, NULL path.
    let status = unsafe { gpb_material_write_merl(m, std::ptr::null()) };
    assert_eq!(status, GPB_NULL_POINTER);
    let not_utf8 = CString::new(b"bake-\xff.binary".to_vec()).unwrap();
    // SAFETY: live material, NUL-terminated path.
    let status = unsafe { gpb_material_write_merl(m, not_utf8.as_ptr()) };
    assert_eq!(status, GPB_INVALID_ARGUMENT);
    assert!(last_error().contains("UTF-8"), "{}", last_error());
    let missing = CString::new("/nonexistent/folder/bake.binary").unwrap();
    // SAFETY: as above.
    let status = unsafe { gpb_material_write_merl(m, missing.as_ptr()) };
    assert_eq!(status, GPB_IO);
    assert!(
        last_error().contains("/nonexistent/folder"),
        "{}",
        last_error()
    );

    // The MERL file against eval: read by gp-train's reader, looked up with the MERL
    // reference formulas (f64), at a pair inside every bin.
    let bake_path = dir.join("bake.binary");
    let c_bake = CString::new(bake_path.as_os_str().as_bytes()).unwrap();
    // SAFETY: live material, NUL-terminated path.
    let status = unsafe { gpb_material_write_merl(m, c_bake.as_ptr()) };
    assert_eq!(status, GPB_OK, "{}", last_error());
    let bytes = std::fs::read(&bake_path).unwrap();
    let file = MerlFile::parse(&bytes, &bake_path).unwrap();
    let table = MerlTable::new(file.shape, gp_core::MERL_SCALES, &file.values).unwrap();
    let (mut compared, mut worst) = (0usize, 0.0f64);
    let shape = table.shape();
    let pairs = (0..shape.bins()).filter_map(|b| bin_pair(shape, shape.bin_at(b)));
    for (wi, wo) in pairs {
        let want = table.eval(wo.map(f64::from), wi.map(f64::from), Interpolation::Nearest);
        let mut got = [0.0f32; 3];
        // SAFETY: live material, 3 floats each.
        unsafe { gpb_material_eval(m, wo.as_ptr(), wi.as_ptr(), got.as_mut_ptr()) };
        for c in 0..3 {
            let e = (got[c] as f64 - want[c]).abs() / want[c].abs().max(1e-3);
            worst = worst.max(e);
            compared += 1;
        }
    }
    assert!(compared >= 3000);
    // f32 rounding of the stored value, and pairs within rounding of a bin edge.
    assert!(
        worst <= 1e-5,
        "MERL file against eval: worst relative error {worst:e}"
    );

    // SAFETY: made above, freed once each.
    unsafe {
        gpb_material_free(m);
        gpb_model_free(model);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The baked table into the caller's memory: the same values the MERL file holds (read back
/// through gp-train's MERL reader), the table's shape, and the bad calls.
#[test]
fn bake_and_table_shape() {
    let dir = scratch("c-api-bake-values");
    let (model_path, _) = small_model(&dir, 4, 2);
    let path = CString::new(model_path.as_os_str().as_bytes()).unwrap();
    let mut model: *mut GpbModel = std::ptr::null_mut();
    // SAFETY: NUL-terminated path, valid out-pointer.
    assert_eq!(unsafe { gpb_model_open(path.as_ptr(), &mut model) }, GPB_OK);
    let mut shape = [0usize; 3];
    // SAFETY: live model, 3 writable values; then NULLs.
    unsafe {
        assert_eq!(gpb_model_table_shape(model, shape.as_mut_ptr()), GPB_OK);
        assert_eq!(
            gpb_model_table_shape(std::ptr::null(), shape.as_mut_ptr()),
            GPB_NULL_POINTER
        );
        assert_eq!(
            gpb_model_table_shape(model, std::ptr::null_mut()),
            GPB_NULL_POINTER
        );
    }
    assert_eq!(shape, [10, 10, 20]);
    let latent = [0.1f64, -0.2];
    let mut m: *mut GpbMaterial = std::ptr::null_mut();
    // SAFETY: live model, 2 latent doubles, default options, valid out-pointer.
    let status = unsafe { gpb_material_new(model, latent.as_ptr(), 2, std::ptr::null(), &mut m) };
    assert_eq!(status, GPB_OK);
    // SAFETY: a live material.
    let len = unsafe { gpb_material_baked_len(m) };
    // SAFETY: NULL.
    assert_eq!(unsafe { gpb_material_baked_len(std::ptr::null()) }, 0);
    assert_eq!(len, 3 * 10 * 10 * 20);
    let mut values = vec![0.0f32; len];
    // SAFETY: live material, `len` writable floats; then a wrong length and NULLs.
    unsafe {
        assert_eq!(gpb_material_bake(m, values.as_mut_ptr(), len), GPB_OK);
        assert_eq!(
            gpb_material_bake(m, values.as_mut_ptr(), len - 1),
            GPB_INVALID_ARGUMENT
        );
        assert!(
            last_error().contains("holds 6000 values"),
            "{}",
            last_error()
        );
        assert_eq!(
            gpb_material_bake(std::ptr::null(), values.as_mut_ptr(), len),
            GPB_NULL_POINTER
        );
        assert_eq!(
            gpb_material_bake(m, std::ptr::null_mut(), len),
            GPB_NULL_POINTER
        );
    }
    let file = dir.join("baked.binary");
    let c_file = CString::new(file.as_os_str().as_bytes()).unwrap();
    // SAFETY: live material, NUL-terminated path.
    let status = unsafe { gpb_material_write_merl(m, c_file.as_ptr()) };
    assert_eq!(status, GPB_OK);
    let merl = MerlFile::read(&file).unwrap();
    let bins = 10 * 10 * 20;
    for (k, v) in values.iter().enumerate() {
        let stored = merl.values[k];
        if *v < 0.0 {
            assert!(
                stored < 0.0,
                "value {k}: missing in memory, not in the file"
            );
        } else {
            let physical = stored * gp_core::MERL_SCALES[k / bins];
            assert!(
                (physical - *v as f64).abs() <= 1e-7 * physical.abs().max(1e-6),
                "value {k}"
            );
        }
    }
    // SAFETY: live objects, freed once.
    unsafe {
        gpb_material_free(m);
        gpb_model_free(model);
    }
    std::fs::remove_dir_all(dir).unwrap();
}
