//! Importance sampling a material: one direction or a batch, and the pdf of either. The single
//! calls are the batch code at n = 1, so both give the same bits.

use gp_core::{Sampler, SamplerOptions};

use super::{check_len, Baked, GpbMaterial};
use crate::error::{fail, GpbStatus, GPB_NULL_POINTER, GPB_NUMERIC, GPB_OK};
use crate::panic_boundary::{ffi_boundary, ffi_status};
use crate::ptr;

/// The sampling table's size: gp-core's defaults.
const SAMPLER: SamplerOptions = SamplerOptions::DEFAULT;

impl GpbMaterial {
    /// The sampler, built from the material's lookups on first use (callers arriving while it
    /// is built wait for it, once). None only if the table could not be built.
    fn sampler(&self) -> Option<Sampler<'_>> {
        let table = self.sampler.get_or_init(|| {
            let mut storage = vec![0.0f32; SAMPLER.storage_len()].into_boxed_slice();
            // A lazy material samples from its unbaked values, so that building the table does
            // not fill the whole lazy bake.
            let built = match &self.baked {
                Baked::Lazy(_) => Sampler::build(&self.material, SAMPLER, &mut storage).is_ok(),
                _ => self.with_brdf(|b| Sampler::build(b, SAMPLER, &mut storage).is_ok()),
            };
            if built {
                storage
            } else {
                Box::new([])
            }
        });
        Sampler::from_table(SAMPLER, table).ok()
    }
}

/// What `gpb_material_sample` and `gpb_material_sample_batch` do: row k of the outputs from row
/// k of `wo` and `u`; GPB_NUMERIC (recorded under `call`) if the material has no sampling
/// table. Reads and writes one row at a time through the pointers, so overlapping arrays are
/// no undefined behaviour (only unspecified results).
///
/// # Safety
/// `material` is non-null and live; `wo`, `wi`, `weight` are non-null and valid for `n` × 3
/// floats, `u` for `n` × 2, `pdf` for `n` (outputs writable); [`ptr::fits`]`(n, 12)`.
unsafe fn sample_rows(
    (call, material): (&str, &GpbMaterial),
    n: usize,
    wo: *const f32,
    u: *const f32,
    wi: *mut f32,
    pdf: *mut f32,
    weight: *mut f32,
) -> GpbStatus {
    let Some(sampler) = material.sampler() else {
        return fail(GPB_NUMERIC, format!("{call}: no sampling table"));
    };
    material.with_brdf(|brdf| {
        for k in 0..n {
            // SAFETY: row k < n of each array, valid by this function's contract.
            unsafe {
                let s = sampler.sample(brdf, ptr::read_row(wo, k), ptr::read_row(u, k));
                ptr::write_row(wi, k, s.wi);
                ptr::write_row(pdf, k, [s.pdf]);
                ptr::write_row(weight, k, s.weight);
            }
        }
    });
    GPB_OK
}

/// What `gpb_material_pdf` and `gpb_material_pdf_batch` do: `pdf[k]` for row k of `wo` and
/// `wi` (0 everywhere if the material has no sampling table).
///
/// # Safety
/// `material` is non-null and live; `wo`, `wi` are non-null and valid for `n` × 3 floats,
/// `pdf` writable for `n`; [`ptr::fits`]`(n, 12)`.
unsafe fn pdf_rows(
    material: &GpbMaterial,
    n: usize,
    wo: *const f32,
    wi: *const f32,
    pdf: *mut f32,
) {
    let sampler = material.sampler();
    for k in 0..n {
        // SAFETY: row k < n of each array, valid by this function's contract.
        unsafe {
            let p = sampler
                .as_ref()
                .map_or(0.0, |s| s.pdf(ptr::read_row(wo, k), ptr::read_row(wi, k)));
            ptr::write_row(pdf, k, [p]);
        }
    }
}

/// Draws ωi for `wo` (3 floats, towards the viewer, local frame) from `u` (2 floats in [0, 1);
/// others are clamped, NaN read as 0), in proportion to the luminance of f·cos θi
/// (docs/DESIGN.md, "Importance sampling"). Writes ωi (3 floats, unit), its pdf over solid angle
/// and `weight` = f(ωo, ωi)·cos θi / pdf per channel (3 floats), what a path tracer multiplies
/// its throughput by. `wo` below the horizon, zero or non-finite gives GPB_OK with `*pdf` = 0,
/// zero `wi` and `weight`. The sampling table (270 KB) is built from the material's own
/// lookups on the first sample or pdf call; other calls never allocate or lock.
///
/// # Safety
/// `material` is NULL or live; `wo`, `wi`, `weight` are NULL or valid for 3 floats, `u` for 2,
/// `pdf` for 1 (outputs writable).
#[no_mangle]
pub unsafe extern "C" fn gpb_material_sample(
    material: *const GpbMaterial,
    wo: *const f32,
    u: *const f32,
    wi: *mut f32,
    pdf: *mut f32,
    weight: *mut f32,
) -> GpbStatus {
    // SAFETY: the contract of `sample_call` at n = 1 is this function's.
    ffi_status(|| unsafe {
        sample_call("gpb_material_sample", material, 1, wo, u, wi, pdf, weight)
    })
}

/// Samples `n` directions at once: row k (floats 3k to 3k + 2 of `wo`, `wi`, `weight`; 2k and
/// 2k + 1 of `u`; `pdf[k]`) is exactly what `gpb_material_sample` gives for row k of `wo` and
/// `u`, bit for bit: one call instead of n for callers whose every call costs (Python, a
/// wavefront renderer); per row it costs what the single call does. The outputs must not
/// overlap each other or the inputs. NULL arrays are GPB_NULL_POINTER, even for n = 0; an `n`
/// whose arrays would exceed the address space is GPB_INVALID_ARGUMENT.
///
/// # Safety
/// `material` is NULL or live; `wo`, `wi`, `weight` are NULL or valid for `n` × 3 floats, `u`
/// for `n` × 2, `pdf` for `n` (outputs writable).
#[no_mangle]
pub unsafe extern "C" fn gpb_material_sample_batch(
    material: *const GpbMaterial,
    n: usize,
    wo: *const f32,
    u: *const f32,
    wi: *mut f32,
    pdf: *mut f32,
    weight: *mut f32,
) -> GpbStatus {
    // SAFETY: `sample_call`'s contract is this function's.
    ffi_status(|| unsafe {
        sample_call(
            "gpb_material_sample_batch",
            material,
            n,
            wo,
            u,
            wi,
            pdf,
            weight,
        )
    })
}

/// The body of `gpb_material_sample` (n = 1) and `gpb_material_sample_batch`: NULL pointers and
/// an `n` too large fail under `call`'s name; else [`sample_rows`].
///
/// # Safety
/// `material` is NULL or live; `wo`, `wi`, `weight` are NULL or valid for `n` × 3 floats, `u`
/// for `n` × 2, `pdf` for `n` (outputs writable).
#[allow(clippy::too_many_arguments)]
unsafe fn sample_call(
    call: &str,
    material: *const GpbMaterial,
    n: usize,
    wo: *const f32,
    u: *const f32,
    wi: *mut f32,
    pdf: *mut f32,
    weight: *mut f32,
) -> GpbStatus {
    // SAFETY: NULL or live by the contract.
    let m = unsafe { ptr::try_ref(material) };
    let Some(m) = m.filter(|_| {
        ![wo, u].iter().any(|p| p.is_null()) && ![wi, pdf, weight].iter().any(|p| p.is_null())
    }) else {
        return fail(
            GPB_NULL_POINTER,
            format!("{call}: pointers must not be NULL"),
        );
    };
    if let Err(status) = check_len(call, n) {
        return status;
    }
    // SAFETY: live; the arrays hold n rows by the contract, and n fits (checked).
    unsafe { sample_rows((call, m), n, wo, u, wi, pdf, weight) }
}

/// The density over solid angle with which `gpb_material_sample` draws `wi` for `wo` (3 floats
/// each, local frame). 0 for NULL pointers and for directions below the horizon, zero or
/// non-finite.
///
/// # Safety
/// `material` is NULL or live; `wo` and `wi` are NULL or valid for 3 floats.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_pdf(
    material: *const GpbMaterial,
    wo: *const f32,
    wi: *const f32,
) -> f32 {
    ffi_boundary(0.0, || {
        // SAFETY: NULL or live by the contract.
        match unsafe { ptr::try_ref(material) } {
            Some(m) if !wo.is_null() && !wi.is_null() => {
                let mut pdf = 0.0f32;
                // SAFETY: live; one row of each input, and one writable float.
                unsafe { pdf_rows(m, 1, wo, wi, &mut pdf) };
                pdf
            }
            _ => 0.0,
        }
    })
}

/// The densities of `n` direction pairs at once: `pdf[k]` is exactly what `gpb_material_pdf`
/// gives for row k of `wo` and `wi` (floats 3k to 3k + 2), bit for bit. `pdf` must not overlap
/// the inputs. NULL arrays are GPB_NULL_POINTER, even for n = 0; an `n` whose arrays would
/// exceed the address space is GPB_INVALID_ARGUMENT.
///
/// # Safety
/// `material` is NULL or live; `wo` and `wi` are NULL or valid for `n` × 3 floats, `pdf` NULL
/// or writable for `n`.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_pdf_batch(
    material: *const GpbMaterial,
    n: usize,
    wo: *const f32,
    wi: *const f32,
    pdf: *mut f32,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_pdf_batch";
        // SAFETY: NULL or live by the contract.
        let m = unsafe { ptr::try_ref(material) };
        let Some(m) = m.filter(|_| !wo.is_null() && !wi.is_null() && !pdf.is_null()) else {
            return fail(
                GPB_NULL_POINTER,
                format!("{call}: pointers must not be NULL"),
            );
        };
        if let Err(status) = check_len(call, n) {
            return status;
        }
        // SAFETY: live; the arrays hold n rows by the contract, and n fits (checked).
        unsafe { pdf_rows(m, n, wo, wi, pdf) };
        GPB_OK
    })
}
