//! The panic boundary: every `extern "C"` function body runs inside `ffi_boundary`, so a
//! panic (a bug) becomes `GPB_PANIC` and a message instead of unwinding into C or aborting the host.

use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::error::{fail, GpbStatus, GPB_PANIC};

/// Runs `body`; a panic returns `on_panic` after recording `GPB_PANIC` and its message.
pub(crate) fn ffi_boundary<T>(on_panic: T, body: impl FnOnce() -> T) -> T {
    // AssertUnwindSafe: after a panic the only state touched is the thread-local message; the
    // caller's objects are only read by lookups, and constructors publish nothing until done.
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(v) => v,
        Err(payload) => {
            let what = panic_message(payload.as_ref());
            fail(GPB_PANIC, format!("internal error (please report): {what}"));
            on_panic
        }
    }
}

/// The text of a panic's payload (`&str` or `String`; "unknown panic" otherwise). Rust only,
/// for the other panic boundaries over this library (the Python package's).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// [`ffi_boundary`] for functions that return a status.
pub(crate) fn ffi_status(body: impl FnOnce() -> GpbStatus) -> GpbStatus {
    ffi_boundary(GPB_PANIC, body)
}

/// `f` of the live object at `object`, or `neutral` for NULL, inside the panic boundary: the
/// body of every getter.
///
/// # Safety
/// `object` is NULL or points to a live object.
pub(crate) unsafe fn ffi_query<O, T: Copy>(
    object: *const O,
    neutral: T,
    f: impl FnOnce(&O) -> T,
) -> T {
    ffi_boundary(neutral, || {
        // SAFETY: NULL or live by this function's contract.
        unsafe { crate::ptr::try_ref(object) }.map_or(neutral, f)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::{gpb_last_error_message, GPB_OK};

    /// A panic inside the boundary comes out as GPB_PANIC (or the neutral value) with its
    /// message, and the next call still works: the test-only entry point is this body.
    #[test]
    fn a_panic_becomes_gpb_panic_and_a_message() {
        let message = || {
            // SAFETY: the message pointer is a live, NUL-terminated thread-local string.
            unsafe { std::ffi::CStr::from_ptr(gpb_last_error_message()) }
                .to_string_lossy()
                .into_owned()
        };
        assert_eq!(ffi_status(|| panic!("probe {}", 7)), GPB_PANIC);
        assert_eq!(message(), "internal error (please report): probe 7");
        assert_eq!(ffi_boundary(-1.0f64, || panic!("static probe")), -1.0);
        assert_eq!(message(), "internal error (please report): static probe");
        assert_eq!(ffi_status(|| GPB_OK), GPB_OK);
    }
}
