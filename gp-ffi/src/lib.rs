//! `libgpbrdf`: the C API of gpbrdf (`include/gpbrdf.h`), built as `libgpbrdf.so` and
//! `libgpbrdf.a`.
//!
//! One module per C object: [`model`] (`GpbModel`), [`material`] (`GpbMaterial`,
//! `GpbMaterialOptions`); [`error`] has the status codes and the thread-local error message;
//! [`panic_boundary`] is the one boundary every entry point goes through, so no panic ever crosses into C;
//! `ptr` holds every conversion between a C pointer and a Rust value.
//!
//! Conventions: every function checks its pointers (NULL gives `GPB_NULL_POINTER` or a neutral
//! value), takes and returns lengths, counts, dimensions and indices as `size_t`, latent points
//! as `double` (table values and lookups are `float`), returns a status where it can fail (getters
//! return a neutral value such as 0 or NULL instead), and on failure leaves a message for
//! [`gpb_last_error_message`](error::gpb_last_error_message). Objects are reference-counted: a
//! material keeps its model alive, so they may be freed in any order. Every object may be used
//! from any number of threads at once (lookups take no locks and allocate nothing).

pub mod error;
pub mod material;
pub mod model;
pub mod panic_boundary;
mod ptr;

/// The library version, e.g. "gpbrdf 0.1.0" (static, NUL-terminated).
#[no_mangle]
pub extern "C" fn gpb_version() -> *const core::ffi::c_char {
    ptr::c_chars(concat!("gpbrdf ", env!("CARGO_PKG_VERSION"), "\0").as_bytes())
}
