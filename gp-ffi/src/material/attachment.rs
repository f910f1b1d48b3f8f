//! A material's attachments: the per-material vectors of the model (such as `"albedo"`) at the
//! material's latent point.

use super::{material_and_buffer, GpbMaterial};
use crate::error::{fail, fail_core, GpbStatus, GPB_INVALID_ARGUMENT, GPB_OK};
use crate::panic_boundary::ffi_query;
use crate::panic_boundary::ffi_status;

/// Writes attachment `index` at the material's point into `out[0]` to `out[len - 1]`; `len`
/// must equal `gpb_model_attachment_len`. The material's kept rows and weights apply, as for
/// its BRDF, so a training material's own attachment comes back (to float rounding) and a
/// truncated material's stays consistent with its lookups;
/// `gpb_material_attachment_error_bound` bounds the truncation's effect.
///
/// # Safety
/// `material` is NULL or live; `out` is NULL or writable for `len` floats.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_attachment(
    material: *const GpbMaterial,
    index: usize,
    out: *mut f32,
    len: usize,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_attachment";
        // SAFETY: the contract above is the helper's.
        let found = unsafe {
            material_and_buffer(call, material, out, len, |m| {
                let model = m.material.model();
                let count = model.attachment_count();
                if index >= count {
                    return Err(fail(
                        GPB_INVALID_ARGUMENT,
                        format!("{call}: index {index}, but the model has {count} attachments"),
                    ));
                }
                Ok((model.attachment_len(index), format!("attachment {index}")))
            })
        };
        match found {
            Ok((m, out)) => match m.material.attachment(index, out) {
                Ok(()) => GPB_OK,
                Err(e) => fail_core(call, &e),
            },
            Err(status) => status,
        }
    })
}

/// Bound on the error the dropped rows cause at any value of attachment `index` (0 for NULL,
/// an index out of range, or a material that kept every row).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_attachment_error_bound(
    material: *const GpbMaterial,
    index: usize,
) -> f64 {
    // SAFETY: NULL or live by the contract.
    unsafe { ffi_query(material, 0.0, |m| m.material.attachment_error_bound(index)) }
}
