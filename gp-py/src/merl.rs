//! `gpbrdf.read_merl` and `gpbrdf.write_merl`: MERL `.binary` tables as numpy arrays of
//! physical values (sr⁻¹), shape (3, θh, θd, φd) in the file's own order, negative where a bin
//! was not measured. Read and written through `gp_core::merl`, the codec gp-train and libgpbrdf
//! use; files are written atomically.

use std::io::{Read, Write};
use std::path::PathBuf;

use gp_core::{TableShape, MERL_SCALES};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;

use crate::error::value_error;

fn os_error(path: &std::path::Path, e: std::io::Error) -> PyErr {
    PyOSError::new_err(format!("{}: {e}", path.display()))
}

/// Reads a MERL `.binary` file: physical values, float64, shape (3, θh, θd, φd).
#[pyfunction]
pub fn read_merl(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyArrayDyn<f64>>> {
    let mut file = std::fs::File::open(&path).map_err(|e| os_error(&path, e))?;
    let len = file.metadata().map_err(|e| os_error(&path, e))?.len();
    let mut header = [0u8; gp_core::merl::HEADER_BYTES];
    file.read_exact(&mut header)
        .map_err(|e| os_error(&path, e))?;
    // The header is checked against the file's length before anything is allocated.
    let shape = gp_core::merl::parse_header(&header, len)
        .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes)
        .map_err(|e| os_error(&path, e))?;
    let mut values = vec![0.0f64; shape.values()];
    gp_core::merl::decode_values(&bytes, 0, &mut values)
        .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
    let bins = shape.bins();
    for (k, v) in values.iter_mut().enumerate() {
        *v *= MERL_SCALES[k / bins];
    }
    values
        .into_pyarray(py)
        .reshape(vec![
            3,
            shape.theta_h as usize,
            shape.theta_d as usize,
            shape.phi_d as usize,
        ])
        .map_err(|e| value_error(e.to_string()))
}

/// Writes `table` (physical values, shape (3, θh, θd, φd); negative = not measured) as a MERL
/// `.binary` file, atomically.
#[pyfunction]
pub fn write_merl(path: PathBuf, table: PyArrayLikeDyn<'_, f64, AllowTypeChange>) -> PyResult<()> {
    let (shape, values) = table_values(&table)?;
    write_table(&path, shape, &values).map_err(|e| os_error(&path, e))
}

/// A table as `read_merl` returns it and `write_merl` takes it (physical values, shape
/// (3, θh, θd, φd), negative = not measured), checked: its shape, and its values in the file's
/// order (channel-planar), every one finite. `ValueError` names what is wrong.
pub(crate) fn table_values(
    table: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
) -> PyResult<(TableShape, Vec<f64>)> {
    let dims = table.shape().to_vec();
    let [3, h, d, p] = dims[..] else {
        return Err(value_error(format!(
            "a MERL table has shape (3, theta_h, theta_d, phi_d), not {dims:?}"
        )));
    };
    let dim =
        |v: usize| u32::try_from(v).map_err(|_| value_error(format!("dimension {v} is too large")));
    let shape = TableShape::new(dim(h)?, dim(d)?, dim(p)?, 3)
        .map_err(|e| value_error(format!("table shape {dims:?}: {e}")))?;
    // In logical (C) order whatever the array's memory layout.
    let values: Vec<f64> = table.as_array().iter().copied().collect();
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(value_error(format!("table value {k} is NaN or infinite")));
    }
    Ok((shape, values))
}

/// Writes the checked table `values` of `shape` (from [`table_values`]) to `path` as a MERL
/// `.binary` file, atomically.
pub(crate) fn write_table(
    path: &std::path::Path,
    shape: TableShape,
    values: &[f64],
) -> std::io::Result<()> {
    let bins = shape.bins();
    let stored = values
        .iter()
        .enumerate()
        .map(|(k, v)| gp_core::merl::stored_value(*v, k / bins));
    gp_core::host::write_atomically(path, |out| {
        gp_core::merl::encode(shape, stored, |b| out.write_all(b))
    })
}
