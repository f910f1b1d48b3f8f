//! Status codes (stable: never renumbered) and the thread-local last error message.

use std::cell::RefCell;
use std::ffi::{c_char, CString};

/// Result of a libgpbrdf call: `GPB_OK` or one of the error codes below.
pub type GpbStatus = u32;

/// Success.
pub const GPB_OK: GpbStatus = 0;
/// A required pointer was NULL.
pub const GPB_NULL_POINTER: GpbStatus = 1;
/// A file could not be opened, read, mapped or written.
pub const GPB_IO: GpbStatus = 2;
/// A model file is malformed, truncated or corrupt.
pub const GPB_FORMAT: GpbStatus = 3;
/// A model file has a format version this library does not read.
pub const GPB_VERSION: GpbStatus = 4;
/// A latent point has the wrong dimension.
pub const GPB_DIMENSION: GpbStatus = 5;
/// An argument is out of range (options, lengths, paths).
pub const GPB_INVALID_ARGUMENT: GpbStatus = 6;
/// A requested capacity exceeds what the library holds (`GPB_MAX_CAPACITY` rows).
pub const GPB_CAPACITY: GpbStatus = 7;
/// A number is NaN or infinite where it must be finite.
pub const GPB_NUMERIC: GpbStatus = 8;
/// The library panicked (a bug); the call had no effect.
pub const GPB_PANIC: GpbStatus = 9;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Records `message` as this thread's last error and returns `status`.
pub(crate) fn fail(status: GpbStatus, message: impl Into<String>) -> GpbStatus {
    let text = message.into().replace('\0', " ");
    let c = CString::new(text).unwrap_or_default();
    // try_with and try_borrow_mut: never a panic, even in a thread's teardown (where the message
    // is then lost), since this also runs in the panic boundary's handler.
    let _ = LAST_ERROR.try_with(|e| e.try_borrow_mut().map(|mut m| *m = c));
    status
}

/// The status for a gp-core error.
pub(crate) fn status_of(e: &gp_core::Error) -> GpbStatus {
    use gp_core::Error as E;
    match e {
        E::UnsupportedVersion { .. } => GPB_VERSION,
        E::DimensionMismatch { .. } => GPB_DIMENSION,
        E::NonFiniteLatent | E::NonFiniteDirection => GPB_NUMERIC,
        E::Truncated { .. }
        | E::BadMagic
        | E::HeaderTooLarge { .. }
        | E::HeaderChecksum
        | E::HeaderDecode
        | E::InvalidHeader { .. }
        | E::BadArray { .. }
        | E::InvalidValue { .. }
        | E::PayloadChecksum => GPB_FORMAT,
        _ => GPB_INVALID_ARGUMENT,
    }
}

/// Records a gp-core error (with `context`, e.g. a file name) and returns its status.
pub(crate) fn fail_core(context: &str, e: &gp_core::Error) -> GpbStatus {
    fail(status_of(e), format!("{context}: {e}"))
}

/// The message of the last failed call on this thread ("" if none). NUL-terminated, owned by the
/// library, valid until the next failing call on the same thread.
#[no_mangle]
pub extern "C" fn gpb_last_error_message() -> *const c_char {
    // Outside the panic boundary, so it must not panic: in a thread's teardown, "".
    LAST_ERROR
        .try_with(|e| e.try_borrow().map(|m| m.as_ptr()).ok())
        .ok()
        .flatten()
        .unwrap_or(c"".as_ptr())
}
