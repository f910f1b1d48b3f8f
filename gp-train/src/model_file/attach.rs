//! A user's per-material vectors attached to an existing model (`gp-train attach`): an N × K
//! `.npy` array (f32 or f64, C order, rows in the model's material order, the order `inspect`
//! lists), checked, then the model written again with it.

use std::path::Path;

use gp_core::Model;

use crate::error::{Error, Result};
use crate::io::npy::{read_npy_up_to, MAX_ATTACHMENT_NPY_BYTES};
use crate::model_file::contents::Attachment;

/// Reads `values` as attachment `name` for `model`: N rows (N = the model's materials), at least
/// one column, every value finite in f32, the name new to the model. Errors name the file.
pub fn read_attachment(model: &Model<'_>, name: &str, values: &Path) -> Result<Attachment> {
    let n = model.material_count();
    let array = read_npy_up_to(values, MAX_ATTACHMENT_NPY_BYTES)?;
    let bad = |msg: String| Error::format(values, 0, msg);
    let len = match array.shape[..] {
        [rows] if n == 1 => rows,
        [rows, len] if rows == n => len,
        [rows, _] | [rows] => {
            return Err(bad(format!(
                "has {rows} rows but the model has {n} materials (one row per material, in the order `gp-train inspect` lists)"
            )))
        }
        _ => {
            return Err(bad(format!(
                "has shape {:?}; an attachment is an N × K array (N = {n} materials)",
                array.shape
            )))
        }
    };
    if len == 0 || len > u32::MAX as usize {
        return Err(bad(format!(
            "has {len} columns; an attachment needs 1 to 2^32 − 1"
        )));
    }
    if let Some(k) = array.data.iter().position(|v| !(*v as f32).is_finite()) {
        return Err(bad(format!(
            "value at row {}, column {} is {} (not finite in f32)",
            k / len,
            k % len,
            array.data[k]
        )));
    }
    if name.is_empty() || name.contains('\0') {
        return Err(Error::InvalidArgument(format!(
            "--name {name:?}: an attachment name is non-empty and holds no NUL"
        )));
    }
    if model.attachment_index(name).is_some() {
        return Err(Error::InvalidArgument(format!(
            "{}: --name {name:?}: the model already has an attachment of that name; names must be unique",
            values.display()
        )));
    }
    Ok(Attachment::new(name, len, array.data))
}
