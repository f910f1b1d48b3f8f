//! `gpb_material_eval(material, wo, wi, rgb)` and `gpb_material_eval_batch(material, n, wo, wi,
//! rgb)` take ωo (towards the viewer) first.
//!
//! A table is reciprocal, so a swapped pair usually lands in the same bin; but with ωo = normal
//! and ωi in the x–z plane (y exactly 0), φd is exactly 0 while the swapped pair has φd = π, which
//! the lookup clamps into the last φd bin. At those pairs the right order reads bin (θh, θd, 0),
//! the swapped one bin (θh, θd, nφd − 1): the test compares the C calls with the bin the
//! geometry names (through `nearest_offset`, independent of any eval) and checks that the
//! swapped order gives something else at most pairs.

mod common;

use std::ffi::CString;
use std::os::unix::ffi::OsStrExt;

use gp_core::{Material, MaterialOptions, Model};
use gpbrdf::material::*;
use gpbrdf::model::*;

use common::*;

#[test]
fn eval_and_eval_batch_take_the_view_direction_first() {
    let dir = scratch("argument-order");
    let (model_path, _) = small_model(&dir, 4, 2);
    let bytes = std::fs::read(&model_path).unwrap();
    let core_model = Model::from_bytes(&bytes).unwrap();
    let shape = core_model.table_shape();
    let path = CString::new(model_path.as_os_str().as_bytes()).unwrap();
    let mut model: *mut GpbModel = std::ptr::null_mut();
    // SAFETY: NUL-terminated path, valid out-pointer.
    let status = unsafe { gpb_model_open(path.as_ptr(), &mut model) };
    assert_eq!(status, gpbrdf::error::GPB_OK);
    let latent = [0.1f64, -0.05];
    let reference: Material<'_, 16> =
        Material::new(&core_model, &latent, MaterialOptions::default()).unwrap();

    // ωo = normal, ωi tilted towards +x by θ: θh = θd = θ/2, φd = 0.
    let wo = [0.0f32, 0.0, 1.0];
    let pairs: Vec<([f32; 3], [f32; 3])> = (1..80)
        .map(|k| {
            let theta = k as f32 / 80.0 * 1.5;
            (wo, [theta.sin(), 0.0, theta.cos()])
        })
        .collect();
    // The bin each pair names, and the bin of its swap.
    let last_phi = shape.phi_d - 1;
    let mut expected = Vec::new();
    let mut discriminating = 0;
    for &(wo, wi) in &pairs {
        let bin = shape.nearest_offset(wi, wo).unwrap();
        let swapped = shape.nearest_offset(wo, wi).unwrap();
        let (b, s) = (shape.bin_at(bin), shape.bin_at(swapped));
        assert_eq!((b.phi_d, s.phi_d), (0, last_phi), "{wi:?}");
        assert_eq!((b.theta_h, b.theta_d), (s.theta_h, s.theta_d));
        let value = |b: usize| {
            reference
                .bin_value(b)
                .unwrap_or([0.0; 3])
                .map(|v| v.max(0.0) as f32)
        };
        if value(bin) != value(swapped) {
            discriminating += 1;
        }
        expected.push(value(bin));
    }
    assert!(
        discriminating >= pairs.len() / 2,
        "only {discriminating} of {} pairs tell the orders apart",
        pairs.len()
    );

    for bake in [GPB_BAKE_NONE, GPB_BAKE_FULL, GPB_BAKE_LAZY] {
        let mut options = gpb_material_options_default();
        options.bake = bake;
        let m = material_with(model, &latent, &options).unwrap();
        let mut singles = Vec::new();
        for (&(wo, wi), want) in pairs.iter().zip(&expected) {
            let mut rgb = [0.0f32; 3];
            // SAFETY: live material, 3 floats each.
            unsafe { gpb_material_eval(m, wo.as_ptr(), wi.as_ptr(), rgb.as_mut_ptr()) };
            for c in 0..3 {
                assert!(
                    (rgb[c] - want[c]).abs() <= 1e-6 * want[c].abs(),
                    "bake {bake}, ωi {wi:?}: {rgb:?} vs the bin's {want:?}"
                );
            }
            assert_eq!(rgb, reference.eval(wo, wi), "bake {bake}: against gp-core");
            singles.push(rgb);
        }
        let (wos, wis): (Vec<[f32; 3]>, Vec<[f32; 3]>) = pairs.iter().cloned().unzip();
        let mut batch = vec![[0.0f32; 3]; pairs.len()];
        // SAFETY: live material; each array holds n × 3 floats, `batch` writable.
        let status = unsafe {
            gpb_material_eval_batch(
                m,
                pairs.len(),
                wos.as_flattened().as_ptr(),
                wis.as_flattened().as_ptr(),
                batch.as_flattened_mut().as_mut_ptr(),
            )
        };
        assert_eq!(status, gpbrdf::error::GPB_OK);
        assert_eq!(batch, singles, "bake {bake}: batch against single calls");
        // SAFETY: made above, freed once.
        unsafe { gpb_material_free(m) };
    }
    // SAFETY: opened above, freed once.
    unsafe { gpb_model_free(model) };
    std::fs::remove_dir_all(&dir).unwrap();
}
