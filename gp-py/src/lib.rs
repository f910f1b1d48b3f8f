//! `gpbrdf` for Python: the extension module `gpbrdf._gpbrdf` behind the `gpbrdf` package
//! (`python/gpbrdf`). It calls libgpbrdf's own C entry points, so Python gets the very values a
//! C or C++ renderer gets, bit for bit.
//!
//! - [`model`]: `gpbrdf.Model`, a memory-mapped model file.
//! - [`material`]: `gpbrdf.Material`, batch `eval`, `sample` and `pdf` on numpy arrays (the
//!   GIL released), bakes and attachments.
//! - [`options`]: `Model.material`'s keyword options as the C API's options struct.
//! - [`merl`]: `gpbrdf.read_merl` and `gpbrdf.write_merl`.
//! - [`project`]: `Model.project`, a measured table placed in the manifold by gp-train's own
//!   projection (the code `gp-train project` runs).
//! - [`error`]: libgpbrdf's status codes as Python exceptions; [`arrays`]: numpy inputs checked
//!   and viewed as f32.

// The C API's entry points take raw pointers; every block says why it is sound.
#![allow(unsafe_code)]

pub mod arrays;
pub mod error;
pub mod material;
pub mod merl;
pub mod model;
pub mod options;
pub mod project;

use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _gpbrdf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Model>()?;
    m.add_class::<material::Material>()?;
    m.add_function(wrap_pyfunction!(merl::read_merl, m)?)?;
    m.add_function(wrap_pyfunction!(merl::write_merl, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
