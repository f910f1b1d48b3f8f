//! `GpbModel`: an opened `.gpb` model (memory-mapped file or caller-owned bytes).

use std::ffi::c_char;
use std::fs::File;

use gp_core::Model;

use crate::error::{
    fail, fail_core, GpbStatus, GPB_DIMENSION, GPB_INVALID_ARGUMENT, GPB_IO, GPB_NULL_POINTER,
    GPB_OK,
};
use crate::panic_boundary::{ffi_boundary, ffi_query, ffi_status};
use crate::ptr;

/// What holds a model's bytes.
enum Storage {
    /// A read-only memory map of the file.
    Mapped(#[allow(dead_code)] memmap2::Mmap),
    /// Bytes the caller owns (`gpb_model_from_bytes`).
    Borrowed,
}

/// An opened model (opaque to C). Reference-counted: the caller holds one reference and every
/// material made from it another, so its bytes stay valid while anything uses them.
pub struct GpbModel {
    /// The validated view. Declared before `storage`, so it is dropped first; it borrows the
    /// bytes `storage` keeps alive (the 'static is this struct's own lifetime, never exposed).
    pub(crate) model: Model<'static>,
    #[allow(dead_code)]
    storage: Storage,
}

impl GpbModel {
    fn publish(self, out: *mut *mut GpbModel) -> GpbStatus {
        // SAFETY: `out` was checked non-null by every caller and points to writable storage for
        // one pointer (the API contract).
        unsafe { ptr::write(out, ptr::publish_arc(self)) };
        GPB_OK
    }
}

/// Borrows a model handed out by this library; None for NULL.
///
/// # Safety
/// `model` is NULL or a pointer from `gpb_model_open`/`gpb_model_from_bytes` not yet freed.
unsafe fn model_ref<'a>(model: *const GpbModel) -> Option<&'a GpbModel> {
    // SAFETY: by this function's contract the pointer is NULL or a live model.
    unsafe { ptr::try_ref(model) }
}

/// `f` of the live model, or `neutral` for NULL, inside the panic boundary.
///
/// # Safety
/// `model` is NULL or a live model.
unsafe fn query<T: Copy>(
    model: *const GpbModel,
    neutral: T,
    f: impl FnOnce(&Model<'static>) -> T,
) -> T {
    // SAFETY: NULL or live by this function's contract.
    unsafe { ffi_query(model, neutral, |m| f(&m.model)) }
}

/// Opens and validates the model file at `path` (NUL-terminated, UTF-8) by memory-mapping it.
/// On success `*out` receives the model; free it with `gpb_model_free`. The file must not be
/// modified while the model (or a material made from it) is alive.
///
/// # Safety
/// `path` is NULL or a NUL-terminated string; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_open(path: *const c_char, out: *mut *mut GpbModel) -> GpbStatus {
    ffi_status(|| {
        if path.is_null() || out.is_null() {
            return fail(
                GPB_NULL_POINTER,
                "gpb_model_open: path and out must not be NULL",
            );
        }
        // SAFETY: non-null and NUL-terminated by the contract above.
        let path = unsafe { ptr::c_str(path) };
        let Ok(path) = path.to_str() else {
            return fail(GPB_INVALID_ARGUMENT, "gpb_model_open: path is not UTF-8");
        };
        let file = match File::open(path) {
            Ok(f) => f,
            Err(e) => return fail(GPB_IO, format!("{path}: {e}")),
        };
        // SAFETY: the map is read-only and private; the documented contract is that the file is
        // not modified while mapped (as for any memory map, a concurrent writer could otherwise
        // change bytes under a validated view).
        let map = match unsafe { memmap2::Mmap::map(&file) } {
            Ok(m) => m,
            Err(e) => return fail(GPB_IO, format!("{path}: cannot map: {e}")),
        };
        // SAFETY: the mapping lives in the same GpbModel as the view and is dropped after it
        // (field order); the view is never handed out beyond that struct's lifetime.
        // A map never exceeds isize::MAX bytes.
        let bytes: &'static [u8] = unsafe { ptr::slice(map.as_ptr(), map.len()) };
        match Model::from_bytes(bytes) {
            Ok(model) => GpbModel {
                model,
                storage: Storage::Mapped(map),
            }
            .publish(out),
            Err(e) => fail_core(path, &e),
        }
    })
}

/// Validates `len` bytes at `bytes` as a model without copying them. The bytes must stay valid
/// and unchanged until the model and every material made from it are freed.
///
/// # Safety
/// `bytes` is NULL or readable for `len` bytes for that whole time; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_from_bytes(
    bytes: *const u8,
    len: usize,
    out: *mut *mut GpbModel,
) -> GpbStatus {
    ffi_status(|| {
        if bytes.is_null() || out.is_null() {
            return fail(
                GPB_NULL_POINTER,
                "gpb_model_from_bytes: bytes and out must not be NULL",
            );
        }
        if len > isize::MAX as usize {
            return fail(
                GPB_INVALID_ARGUMENT,
                "gpb_model_from_bytes: len is too large",
            );
        }
        // SAFETY: non-null, readable for `len` bytes and kept alive by the caller for the
        // model's whole life (the documented contract); len ≤ isize::MAX was checked.
        let slice: &'static [u8] = unsafe { ptr::slice(bytes, len) };
        match Model::from_bytes(slice) {
            Ok(model) => GpbModel {
                model,
                storage: Storage::Borrowed,
            }
            .publish(out),
            Err(e) => fail_core("gpb_model_from_bytes", &e),
        }
    })
}

/// Releases the caller's reference to a model (NULL is ignored). Materials made from it keep it
/// alive until they are freed too.
///
/// # Safety
/// `model` is NULL or a pointer from `gpb_model_open`/`gpb_model_from_bytes`, freed only once.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_free(model: *mut GpbModel) {
    // SAFETY: NULL or from gpb_model_open/gpb_model_from_bytes (publish_arc), released once,
    // by the contract.
    ffi_boundary((), || unsafe { ptr::free_arc(model) })
}

/// The model's latent dimension (0 for NULL).
///
/// # Safety
/// `model` is NULL or a live model.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_latent_dim(model: *const GpbModel) -> usize {
    // SAFETY: NULL or live, by the contract.
    unsafe { query(model, 0, |m| m.latent_dim()) }
}

/// Basis vectors the model stores, K (0 for NULL or a model without a basis, whose materials
/// read its N rows). A material of a basis model reads K × 3 values a bin instead of N × 3.
///
/// # Safety
/// `model` is NULL or a live model.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_basis_len(model: *const GpbModel) -> usize {
    // SAFETY: NULL or live, by the contract.
    unsafe { query(model, 0, |m| m.basis_len()) }
}

/// Whether the model stores its exact rows (false for NULL, and for a basis model written
/// without them: `use_rows` then fails).
///
/// # Safety
/// `model` is NULL or a live model.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_has_rows(model: *const GpbModel) -> bool {
    // SAFETY: NULL or live, by the contract.
    unsafe { query(model, false, |m| m.has_rows()) }
}

/// Number of materials in the model (0 for NULL).
///
/// # Safety
/// `model` is NULL or a live model.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_material_count(model: *const GpbModel) -> usize {
    // SAFETY: NULL or live, by the contract.
    unsafe { query(model, 0, |m| m.material_count()) }
}

/// A name the model owns (NUL-terminated bytes `name` picks) as a C string; NULL when `model`
/// is NULL or `name` finds none.
///
/// # Safety
/// `model` is NULL or a live model.
unsafe fn name_of(
    model: *const GpbModel,
    name: impl Fn(&Model<'static>) -> Option<&'static [u8]>,
) -> *const c_char {
    // SAFETY: NULL or live, by this function's contract.
    unsafe {
        query(model, std::ptr::null(), |m| {
            name(m).map_or(std::ptr::null(), ptr::c_chars)
        })
    }
}

/// Name of material `index` (NUL-terminated UTF-8, owned by the model, valid while it lives), or
/// NULL when `model` is NULL or `index` is out of range.
///
/// # Safety
/// `model` is NULL or a live model.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_material_name(
    model: *const GpbModel,
    index: usize,
) -> *const c_char {
    // SAFETY: NULL or live, by the contract.
    unsafe { name_of(model, |m| m.material_name_with_nul(index)) }
}

/// Number of attachments (per-material vectors such as "albedo") the model carries; 0 for
/// NULL.
///
/// # Safety
/// `model` is NULL or a live model.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_attachment_count(model: *const GpbModel) -> usize {
    // SAFETY: NULL or live, by the contract.
    unsafe { query(model, 0, |m| m.attachment_count()) }
}

/// Name of attachment `index` (NUL-terminated UTF-8, owned by the model, valid while it lives),
/// or NULL when `model` is NULL or `index` is out of range.
///
/// # Safety
/// `model` is NULL or a live model.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_attachment_name(
    model: *const GpbModel,
    index: usize,
) -> *const c_char {
    // SAFETY: NULL or live, by the contract.
    unsafe { name_of(model, |m| m.attachment_name_with_nul(index)) }
}

/// Values per material of attachment `index` (0 when `model` is NULL or `index` is out of
/// range): the `len` `gpb_material_attachment` takes.
///
/// # Safety
/// `model` is NULL or a live model.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_attachment_len(model: *const GpbModel, index: usize) -> usize {
    // SAFETY: NULL or live, by the contract.
    unsafe { query(model, 0, |m| m.attachment_len(index)) }
}

/// Writes material `index`'s latent point, `dim` doubles, into `out[0]` to `out[dim - 1]`;
/// `dim` must equal the model's latent dimension. The values are the model's own (stored as
/// double), so passing them to `gpb_material_new` gives that training material exactly.
///
/// # Safety
/// `model` is NULL or a live model; `out` is NULL or writable for `dim` doubles.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_latent_point(
    model: *const GpbModel,
    index: usize,
    out: *mut f64,
    dim: usize,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_model_latent_point";
        // SAFETY: NULL or live, by the contract.
        let Some(m) = (unsafe { model_ref(model) }) else {
            return fail(GPB_NULL_POINTER, format!("{call}: model is NULL"));
        };
        if out.is_null() {
            return fail(GPB_NULL_POINTER, format!("{call}: out is NULL"));
        }
        let m = &m.model;
        if dim != m.latent_dim() {
            return fail(
                GPB_DIMENSION,
                format!(
                    "{call}: dim {dim} but the model's latent dimension is {}",
                    m.latent_dim()
                ),
            );
        }
        if index >= m.material_count() {
            return fail(
                GPB_INVALID_ARGUMENT,
                format!(
                    "{call}: index {index} out of range (model has {})",
                    m.material_count()
                ),
            );
        }
        // SAFETY: non-null and writable for `dim` doubles by the contract; `dim` is the
        // model's dimension, so the slice is small.
        let out = unsafe { ptr::slice_mut(out, dim) };
        for (k, o) in out.iter_mut().enumerate() {
            *o = m.latent(index, k);
        }
        GPB_OK
    })
}

/// Writes the model's table shape, the bins along (θh, θd, φd), into `out[0]`, `out[1]`,
/// `out[2]`: the dimensions of the table `gpb_material_bake` writes.
///
/// # Safety
/// `model` is NULL or a live model; `out` is NULL or writable for 3 `size_t`.
#[no_mangle]
pub unsafe extern "C" fn gpb_model_table_shape(
    model: *const GpbModel,
    out: *mut usize,
) -> GpbStatus {
    ffi_status(|| {
        // SAFETY: NULL or live, by the contract.
        let Some(m) = (unsafe { model_ref(model) }) else {
            return fail(GPB_NULL_POINTER, "gpb_model_table_shape: model is NULL");
        };
        if out.is_null() {
            return fail(GPB_NULL_POINTER, "gpb_model_table_shape: out is NULL");
        }
        let t = m.model.table_shape();
        let dims = [t.theta_h, t.theta_d, t.phi_d].map(|v| v as usize);
        // SAFETY: non-null and writable for 3 values by the contract.
        unsafe { ptr::slice_mut(out, 3) }.copy_from_slice(&dims);
        GPB_OK
    })
}
