//! `Model.material`'s keyword options as libgpbrdf's `GpbMaterialOptions`: what is not given
//! keeps `gpb_material_options_default()`'s value, so Python's defaults are C's (and Rust's
//! `MaterialOptions::default()`). Numbers are checked by the C API itself (its message becomes
//! the `ValueError`'s); the names of `bake` and `interpolation` are translated here.

use gpbrdf::material::*;
use pyo3::PyResult;

use crate::error::value_error;

/// The options of one `Model.material` call; `None` is the library's default.
#[derive(Default)]
pub struct Options<'a> {
    /// Most model rows to keep (1 to `GPB_MAX_CAPACITY`; default every row, up to 256).
    pub capacity: Option<usize>,
    /// Rows whose |weight| is at or below this are dropped (finite, ≥ 0; default 1e-6).
    pub threshold: Option<f64>,
    /// "nearest" (default) or "trilinear".
    pub interpolation: Option<&'a str>,
    /// Clamp negative values to 0 (default true). A baked table always clamps.
    pub clamp_negative: Option<bool>,
    /// "none" (default), "full" or "lazy".
    pub bake: Option<&'a str>,
    /// Read a basis model's exact rows instead of its basis (default false).
    pub use_rows: Option<bool>,
}

impl Options<'_> {
    /// The C options: the defaults with every given option set.
    pub fn to_c(&self) -> PyResult<GpbMaterialOptions> {
        let mut o = gpb_material_options_default();
        if let Some(c) = self.capacity {
            o.capacity = c;
        }
        if let Some(t) = self.threshold {
            o.threshold = t;
        }
        if let Some(c) = self.clamp_negative {
            o.clamp_negative = c;
        }
        if let Some(r) = self.use_rows {
            o.use_rows = r;
        }
        if let Some(name) = self.interpolation {
            o.interpolation = match name {
                "nearest" => GPB_INTERP_NEAREST,
                "trilinear" => GPB_INTERP_TRILINEAR,
                other => {
                    return Err(value_error(format!(
                        "interpolation={other:?}: one of \"nearest\", \"trilinear\""
                    )))
                }
            };
        }
        if let Some(name) = self.bake {
            o.bake = match name {
                "none" => GPB_BAKE_NONE,
                "full" => GPB_BAKE_FULL,
                "lazy" => GPB_BAKE_LAZY,
                other => {
                    return Err(value_error(format!(
                        "bake={other:?}: one of \"none\", \"full\", \"lazy\""
                    )))
                }
            };
        }
        Ok(o)
    }
}
