//! A material tabulated: into the caller's memory (`gpb_material_bake`) or a MERL `.binary`
//! file (`gpb_material_write_merl`).

use std::io::Write;

use super::{material_and_buffer, GpbMaterial};
use crate::error::{
    fail, fail_core, GpbStatus, GPB_INVALID_ARGUMENT, GPB_IO, GPB_NULL_POINTER, GPB_OK,
};
use crate::panic_boundary::ffi_query;
use crate::panic_boundary::ffi_status;
use crate::ptr;

/// Floats `gpb_material_bake` writes: 3 × the bins of the model's table (0 for NULL).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_baked_len(material: *const GpbMaterial) -> usize {
    // SAFETY: NULL or live by the contract.
    unsafe { ffi_query(material, 0, |m| m.material.baked_len()) }
}

/// Tabulates the material into `out[0]` to `out[len - 1]` (`len` = `gpb_material_baked_len`):
/// physical values in the MERL file's layout (channel-planar, φd fastest), −1 at bins without
/// data, negative values clamped to 0: the table `gpb_material_write_merl` writes, in memory
/// the caller owns.
///
/// # Safety
/// `material` is NULL or live; `out` is NULL or writable for `len` floats.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_bake(
    material: *const GpbMaterial,
    out: *mut f32,
    len: usize,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_bake";
        // SAFETY: the contract above is the helper's.
        let found = unsafe {
            material_and_buffer(call, material, out, len, |m| {
                Ok((m.material.baked_len(), "the table".to_string()))
            })
        };
        match found {
            Ok((m, out)) => match m.material.bake(out) {
                Ok(_) => GPB_OK,
                Err(e) => fail_core(call, &e),
            },
            Err(status) => status,
        }
    })
}

/// Writes the material's table (what `gpb_material_bake` gives) as a MERL `.binary` file at
/// `merl_path` (NUL-terminated, UTF-8), atomically: a temporary file in the same folder, then
/// renamed. Bins without data are written as missing (-1).
///
/// # Safety
/// `material` is NULL or live; `merl_path` is NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_write_merl(
    material: *const GpbMaterial,
    merl_path: *const std::ffi::c_char,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_write_merl";
        // SAFETY: NULL or live by the contract.
        let Some(m) = (unsafe { ptr::try_ref(material) }).filter(|_| !merl_path.is_null()) else {
            return fail(
                GPB_NULL_POINTER,
                format!("{call}: material and merl_path must not be NULL"),
            );
        };
        // SAFETY: non-null and NUL-terminated by the contract.
        let Ok(path) = unsafe { ptr::c_str(merl_path) }.to_str() else {
            return fail(GPB_INVALID_ARGUMENT, format!("{call}: path is not UTF-8"));
        };
        let mut values = vec![0.0f32; m.material.baked_len()];
        if let Err(e) = m.material.bake(&mut values) {
            return fail_core(call, &e);
        }
        match write_merl(
            std::path::Path::new(path),
            m.material.model().table_shape(),
            &values,
        ) {
            Ok(()) => GPB_OK,
            Err(e) => fail(GPB_IO, format!("{path}: {e}")),
        }
    })
}

/// Writes physical values as a MERL `.binary` (stored = physical / channel scale, missing bins
/// as −1), atomically, through the codec and writer gp-train uses.
fn write_merl(
    path: &std::path::Path,
    shape: gp_core::TableShape,
    values: &[f32],
) -> std::io::Result<()> {
    gp_core::host::write_atomically(path, |out| {
        gp_core::merl::encode(
            shape,
            gp_core::merl::stored_from_physical(shape, values),
            |chunk| out.write_all(chunk),
        )
    })
}
