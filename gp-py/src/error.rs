//! libgpbrdf's status codes as Python exceptions, carrying the library's message:
//! I/O failures are `OSError`; bad files, shapes, values and arguments are `ValueError`; a
//! panic caught at the C boundary (a bug) is `RuntimeError`.

use std::ffi::CStr;

use gpbrdf::error::{
    gpb_last_error_message, GpbStatus, GPB_IO, GPB_NULL_POINTER, GPB_OK, GPB_PANIC,
};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// The exception for a failed status, with the thread's last error message.
pub fn exception(status: GpbStatus) -> PyErr {
    // SAFETY: the message is NUL-terminated, owned by the library, and valid until this
    // thread's next failing call; it is copied at once.
    let message = unsafe { CStr::from_ptr(gpb_last_error_message()) }
        .to_string_lossy()
        .into_owned();
    match status {
        GPB_IO => PyOSError::new_err(message),
        GPB_NULL_POINTER | GPB_PANIC => PyRuntimeError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// `Ok` for `GPB_OK`, the exception otherwise.
pub fn check(status: GpbStatus) -> Result<(), PyErr> {
    if status == GPB_OK {
        Ok(())
    } else {
        Err(exception(status))
    }
}

/// A `ValueError` with `message`.
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}
