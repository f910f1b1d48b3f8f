//! Every conversion between a C pointer and a Rust value, in one place: borrowing objects,
//! handing them out and taking them back, reading and writing rows of floats, and slices. The
//! entry points check for NULL and lengths first, then call these; each function's contract is
//! what the C caller promises in the header, restated here for the compiler's reader.

use std::ffi::{c_char, CStr};
use std::sync::Arc;

/// Whether `n` elements of `size` bytes fit in one Rust slice (at most `isize::MAX` bytes).
pub(crate) fn fits(n: usize, size: usize) -> bool {
    n.checked_mul(size)
        .is_some_and(|bytes| bytes <= isize::MAX as usize)
}

/// Borrows the object at `p`; None for NULL.
///
/// # Safety
/// `p` is NULL or points to a live `T` that outlives `'a` and is not written meanwhile.
pub(crate) unsafe fn try_ref<'a, T>(p: *const T) -> Option<&'a T> {
    // SAFETY: by this function's contract.
    unsafe { p.as_ref() }
}

/// Hands a new object to C as an owning pointer (taken back by [`free_box`]).
pub(crate) fn publish_box<T>(value: T) -> *mut T {
    Box::into_raw(Box::new(value))
}

/// Drops an object handed out by [`publish_box`]; NULL is ignored.
///
/// # Safety
/// `p` is NULL or from [`publish_box`] for the same `T`, and is not used again.
pub(crate) unsafe fn free_box<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: from Box::into_raw (publish_box), released once by the contract.
        drop(unsafe { Box::from_raw(p) });
    }
}

/// Hands a new reference-counted object to C (released by [`free_arc`]).
pub(crate) fn publish_arc<T>(value: T) -> *mut T {
    Arc::into_raw(Arc::new(value)).cast_mut()
}

/// A new reference to an object handed out by [`publish_arc`] (for another object to hold).
///
/// # Safety
/// `p` is non-null, from [`publish_arc`] for the same `T`, and its C reference is not yet
/// released.
pub(crate) unsafe fn clone_arc<T>(p: *const T) -> Arc<T> {
    // SAFETY: the pointer came from Arc::into_raw and its count is ≥ 1 while the caller's
    // reference lives; incrementing first makes the from_raw below own a new reference.
    unsafe {
        Arc::increment_strong_count(p);
        Arc::from_raw(p)
    }
}

/// Releases C's reference to an object from [`publish_arc`]; NULL is ignored.
///
/// # Safety
/// `p` is NULL or from [`publish_arc`] for the same `T`, and C's reference is released once.
pub(crate) unsafe fn free_arc<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: from Arc::into_raw (publish_arc); this is the caller's one release.
        drop(unsafe { Arc::from_raw(p.cast_const()) });
    }
}

/// Writes `value` to `*p`.
///
/// # Safety
/// `p` is non-null, aligned and writable for one `T`.
pub(crate) unsafe fn write<T>(p: *mut T, value: T) {
    // SAFETY: by this function's contract; `T` here is always a plain C value (no drop of the
    // old contents is needed, and `write` does none).
    unsafe { p.write(value) }
}

/// Row `k` of `N` floats from an array of rows at `p`.
///
/// # Safety
/// `p` is non-null and readable for `(k + 1) · N` floats.
pub(crate) unsafe fn read_row<const N: usize>(p: *const f32, k: usize) -> [f32; N] {
    // SAFETY: by this function's contract; an `[f32; N]` has f32's alignment and no padding,
    // and the read copies (the caller's array may be written afterwards).
    unsafe { p.cast::<[f32; N]>().add(k).read() }
}

/// Writes row `k` of `N` floats into an array of rows at `p`.
///
/// # Safety
/// `p` is non-null and writable for `(k + 1) · N` floats.
pub(crate) unsafe fn write_row<const N: usize>(p: *mut f32, k: usize, row: [f32; N]) {
    // SAFETY: by this function's contract (as for read_row).
    unsafe { p.cast::<[f32; N]>().add(k).write(row) }
}

/// `n` rows of `N` floats at `p` as a slice.
///
/// # Safety
/// `p` is non-null and readable for `n · N` floats, [`fits`]`(n, 4 · N)`, and nothing writes
/// them while the slice lives.
pub(crate) unsafe fn rows<'a, const N: usize>(p: *const f32, n: usize) -> &'a [[f32; N]] {
    // SAFETY: by this function's contract; `[f32; N]` has f32's alignment and no padding.
    unsafe { std::slice::from_raw_parts(p.cast::<[f32; N]>(), n) }
}

/// `n` writable rows of `N` floats at `p`.
///
/// # Safety
/// `p` is non-null and writable for `n · N` floats, [`fits`]`(n, 4 · N)`, and no other slice
/// or pointer reaches them while the slice lives.
pub(crate) unsafe fn rows_mut<'a, const N: usize>(p: *mut f32, n: usize) -> &'a mut [[f32; N]] {
    // SAFETY: by this function's contract (as for rows).
    unsafe { std::slice::from_raw_parts_mut(p.cast::<[f32; N]>(), n) }
}

/// `len` values at `p` as a slice.
///
/// # Safety
/// `p` is non-null and readable for `len` values, [`fits`]`(len, size_of::<T>())`, and
/// nothing writes them while the slice lives.
pub(crate) unsafe fn slice<'a, T>(p: *const T, len: usize) -> &'a [T] {
    // SAFETY: by this function's contract.
    unsafe { std::slice::from_raw_parts(p, len) }
}

/// `len` writable values at `p`.
///
/// # Safety
/// `p` is non-null and writable for `len` values, [`fits`]`(len, size_of::<T>())`, and no
/// other slice or pointer reaches them while the slice lives.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, len: usize) -> &'a mut [T] {
    // SAFETY: by this function's contract.
    unsafe { std::slice::from_raw_parts_mut(p, len) }
}

/// The first `len` bytes of the object at `p`.
///
/// # Safety
/// `p` is non-null and readable for `len` bytes (at most `isize::MAX`), each of them initialised
/// (no padding among them, or padding the caller wrote), and unchanged meanwhile.
pub(crate) unsafe fn bytes_of<'a, T>(p: *const T, len: usize) -> &'a [u8] {
    // SAFETY: by this function's contract: `len` readable, initialised bytes; u8 has no
    // alignment or validity requirement beyond being initialised.
    unsafe { std::slice::from_raw_parts(p.cast::<u8>(), len) }
}

/// The first `len` bytes of the object at `p`, writable.
///
/// # Safety
/// `p` is non-null and writable for `len` bytes (at most `isize::MAX`), and nothing else reaches
/// them while the slice lives.
pub(crate) unsafe fn bytes_of_mut<'a, T>(p: *mut T, len: usize) -> &'a mut [u8] {
    // SAFETY: by this function's contract; any byte may be written as a u8.
    unsafe { std::slice::from_raw_parts_mut(p.cast::<u8>(), len) }
}

/// A NUL-terminated string the library owns, as C's `const char *` (no copy).
pub(crate) fn c_chars(nul_terminated: &[u8]) -> *const c_char {
    debug_assert_eq!(nul_terminated.last(), Some(&0));
    nul_terminated.as_ptr().cast()
}

/// The NUL-terminated string at `p`.
///
/// # Safety
/// `p` is non-null and points to a NUL-terminated string that outlives `'a`.
pub(crate) unsafe fn c_str<'a>(p: *const c_char) -> &'a CStr {
    // SAFETY: by this function's contract.
    unsafe { CStr::from_ptr(p) }
}
