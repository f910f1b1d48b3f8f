//! numpy inputs as the C API takes them: n rows of `width` f32 values, C-contiguous, finite.
//! f32 arrays that are already C-contiguous are read in place; anything else (f64, lists,
//! strided, broadcast or Fortran-ordered views) is converted once, in row order.

use std::borrow::Cow;

use numpy::{AllowTypeChange, PyArrayLikeDyn, PyUntypedArrayMethods};

use crate::error::value_error;

/// The rows of `array`: `(n, width)`, or one row `(width,)` (reported as `single`).
pub struct Rows<'a> {
    /// The values, row-major.
    pub values: Cow<'a, [f32]>,
    /// Number of rows.
    pub n: usize,
    /// Whether the input was one row without the leading axis.
    pub single: bool,
}

/// Checks `array`'s shape and values (`what` names it in errors). Zero rows are a batch too.
pub fn rows<'a>(
    array: &'a PyArrayLikeDyn<'_, f32, AllowTypeChange>,
    width: usize,
    what: &str,
) -> Result<Rows<'a>, pyo3::PyErr> {
    let shape = array.shape();
    let (n, single) = match shape {
        [w] if *w == width => (1, true),
        [n, w] if *w == width => (*n, false),
        // An empty sequence (numpy makes `[]`, and a converted (0, width) array, 1-D).
        [0] => (0, false),
        _ => {
            return Err(value_error(format!(
                "{what} must have shape (n, {width}) or ({width},), not {shape:?}"
            )))
        }
    };
    // `as_slice` also accepts Fortran order, whose memory is column by column: only a
    // C-contiguous array's memory is its rows.
    let values = match array.as_slice() {
        Ok(s) if array.is_c_contiguous() => Cow::Borrowed(s),
        _ => Cow::Owned(array.as_array().iter().copied().collect()),
    };
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(value_error(format!(
            "{what} row {} holds a NaN or infinite value",
            k / width
        )));
    }
    Ok(Rows { values, n, single })
}

/// Two inputs of one batch, `(array, width, what)` each: their rows, which must be as many.
pub fn row_pairs<'a>(
    a: (&'a PyArrayLikeDyn<'_, f32, AllowTypeChange>, usize, &str),
    b: (&'a PyArrayLikeDyn<'_, f32, AllowTypeChange>, usize, &str),
) -> Result<(Rows<'a>, Rows<'a>), pyo3::PyErr> {
    let (ra, rb) = (rows(a.0, a.1, a.2)?, rows(b.0, b.1, b.2)?);
    if ra.n != rb.n {
        return Err(value_error(format!(
            "{} has {} rows but {} {}",
            a.2, ra.n, b.2, rb.n
        )));
    }
    Ok((ra, rb))
}
