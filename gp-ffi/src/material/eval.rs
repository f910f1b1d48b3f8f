//! Evaluating a material: one direction pair, or a batch.

use super::{check_len, GpbMaterial};
use crate::error::{fail, fail_core, GpbStatus, GPB_NULL_POINTER, GPB_OK};
use crate::panic_boundary::{ffi_boundary, ffi_status};
use crate::ptr;

impl GpbMaterial {
    /// The BRDF at (ωo, ωi), ωo first, from the bake when there is one.
    fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3] {
        match self.lazy() {
            Some(lazy) => lazy.eval(wo, wi),
            None => self.material.eval(wo, wi),
        }
    }
}

/// Evaluates the BRDF (linear RGB, sr⁻¹) for `wo` (towards the viewer) and `wi` (towards the
/// light), in that order (as `gpb_material_sample(material, wo, u, ...)` and
/// `gpb_material_pdf(material, wo, wi)`), 3 floats each, in the local shading frame
/// (z = normal), into `rgb` (3 floats).
/// Directions below the horizon, of zero length or with NaN give 0; NULL `material`, `wo` or
/// `wi` give 0; NULL `rgb` does nothing. Never allocates, never locks: call it from any thread.
///
/// # Safety
/// Each pointer is NULL or valid for 3 floats (`rgb` writable); `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_eval(
    material: *const GpbMaterial,
    wo: *const f32,
    wi: *const f32,
    rgb: *mut f32,
) {
    ffi_boundary((), || {
        if rgb.is_null() {
            return;
        }
        // SAFETY: NULL or live by the contract.
        let value = match unsafe { ptr::try_ref(material) } {
            Some(m) if !wo.is_null() && !wi.is_null() => {
                // SAFETY: non-null and readable for 3 floats by the contract.
                let (o, i) = unsafe { (ptr::read_row(wo, 0), ptr::read_row(wi, 0)) };
                m.eval(o, i)
            }
            _ => [0.0; 3],
        };
        // SAFETY: non-null and writable for 3 floats by the contract.
        unsafe { ptr::write_row(rgb, 0, value) };
    })
}

/// Evaluates `n` direction pairs: `wo`, `wi` and `rgb` each hold `n` × 3 floats (row k is
/// floats 3k to 3k + 2), ωo first as in `gpb_material_eval`; row k of `rgb` is what
/// `gpb_material_eval` gives for row k of `wo` and `wi`. `rgb` must not overlap the inputs
/// (an overlap is undefined behaviour).
/// NULL arrays are GPB_NULL_POINTER, even for n = 0.
///
/// # Safety
/// `material` is NULL or live; each array is NULL or valid for `n` × 3 floats (`rgb` writable).
#[no_mangle]
pub unsafe extern "C" fn gpb_material_eval_batch(
    material: *const GpbMaterial,
    n: usize,
    wo: *const f32,
    wi: *const f32,
    rgb: *mut f32,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_eval_batch";
        // SAFETY: NULL or live by the contract.
        let m = unsafe { ptr::try_ref(material) };
        let Some(m) = m.filter(|_| !wo.is_null() && !wi.is_null() && !rgb.is_null()) else {
            return fail(
                GPB_NULL_POINTER,
                format!("{call}: pointers must not be NULL"),
            );
        };
        if let Err(status) = check_len(call, n) {
            return status;
        }
        // SAFETY: each array is non-null and valid for 3·n floats (at most isize::MAX bytes,
        // checked above) by the contract; `rgb` overlaps neither input (the contract).
        let (wo, wi, rgb) = unsafe {
            (
                ptr::rows::<3>(wo, n),
                ptr::rows::<3>(wi, n),
                ptr::rows_mut::<3>(rgb, n),
            )
        };
        match m.lazy() {
            Some(lazy) => {
                for ((o, i), out) in wo.iter().zip(wi).zip(rgb.iter_mut()) {
                    *out = lazy.eval(*o, *i);
                }
            }
            // The lengths are equal by construction, so this cannot fail.
            None => {
                if let Err(e) = m.material.eval_batch(wo, wi, rgb) {
                    return fail_core(call, &e);
                }
            }
        }
        GPB_OK
    })
}
