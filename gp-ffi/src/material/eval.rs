//! Evaluating a material: one direction pair, or a batch.

use super::GpbMaterial;
use crate::error::{fail, fail_core, GpbStatus, GPB_INVALID_ARGUMENT, GPB_NULL_POINTER, GPB_OK};
use crate::panic_boundary::{ffi_boundary, ffi_status};
use crate::ptr;

impl GpbMaterial {
    /// The BRDF at (ωi, ωo), from the bake when there is one.
    fn eval(&self, wi: [f32; 3], wo: [f32; 3]) -> [f32; 3] {
        match self.lazy() {
            Some(lazy) => lazy.eval(wi, wo),
            None => self.material.eval(wi, wo),
        }
    }
}

/// Evaluates the BRDF (linear RGB, sr⁻¹) for `wi` (towards the light) and `wo` (towards the
/// viewer), 3 floats each, in the local shading frame (z = normal), into `rgb` (3 floats).
/// Directions below the horizon, of zero length or with NaN give 0; NULL `material`, `wi` or
/// `wo` give 0; NULL `rgb` does nothing. Never allocates, never locks: call it from any thread.
///
/// # Safety
/// Each pointer is NULL or valid for 3 floats (`rgb` writable); `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_eval(
    material: *const GpbMaterial,
    wi: *const f32,
    wo: *const f32,
    rgb: *mut f32,
) {
    ffi_boundary((), || {
        if rgb.is_null() {
            return;
        }
        // SAFETY: NULL or live by the contract.
        let value = match unsafe { ptr::try_ref(material) } {
            Some(m) if !wi.is_null() && !wo.is_null() => {
                // SAFETY: non-null and readable for 3 floats by the contract.
                let (a, b) = unsafe { (ptr::read_row(wi, 0), ptr::read_row(wo, 0)) };
                m.eval(a, b)
            }
            _ => [0.0; 3],
        };
        // SAFETY: non-null and writable for 3 floats by the contract.
        unsafe { ptr::write_row(rgb, 0, value) };
    })
}

/// Evaluates `n` direction pairs: `wi`, `wo` and `rgb` each hold `n` × 3 floats (row k is
/// floats 3k to 3k + 2); row k of `rgb` is what `gpb_material_eval` gives for row k of `wi`
/// and `wo`. `rgb` must not overlap the inputs. NULL arrays are GPB_NULL_POINTER, even for
/// n = 0.
///
/// # Safety
/// `material` is NULL or live; each array is NULL or valid for `n` × 3 floats (`rgb` writable).
#[no_mangle]
pub unsafe extern "C" fn gpb_material_eval_batch(
    material: *const GpbMaterial,
    n: usize,
    wi: *const f32,
    wo: *const f32,
    rgb: *mut f32,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_eval_batch";
        // SAFETY: NULL or live by the contract.
        let m = unsafe { ptr::try_ref(material) };
        let Some(m) = m.filter(|_| !wi.is_null() && !wo.is_null() && !rgb.is_null()) else {
            return fail(
                GPB_NULL_POINTER,
                format!("{call}: pointers must not be NULL"),
            );
        };
        if !ptr::fits(n, 12) {
            return fail(
                GPB_INVALID_ARGUMENT,
                format!("{call}: n = {n} is too large"),
            );
        }
        // SAFETY: each array is non-null and valid for 3·n floats (at most isize::MAX bytes,
        // checked above) by the contract; `rgb` overlaps neither input (the contract).
        let (wi, wo, rgb) = unsafe {
            (
                ptr::rows::<3>(wi, n),
                ptr::rows::<3>(wo, n),
                ptr::rows_mut::<3>(rgb, n),
            )
        };
        match m.lazy() {
            Some(lazy) => {
                for ((a, b), out) in wi.iter().zip(wo).zip(rgb.iter_mut()) {
                    *out = lazy.eval(*a, *b);
                }
            }
            // The lengths are equal by construction, so this cannot fail.
            None => {
                if let Err(e) = m.material.eval_batch(wi, wo, rgb) {
                    return fail_core(call, &e);
                }
            }
        }
        GPB_OK
    })
}
