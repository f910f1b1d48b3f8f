//! `gpbrdf.Model`: an opened, validated model file (memory-mapped by libgpbrdf).

use std::ffi::{CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

use gp_core::TableShape;
use gpbrdf::model::*;
use numpy::{AllowTypeChange, IntoPyArray, PyArray2, PyArrayLikeDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{check, value_error};
use crate::material::{new_material, Material};
use crate::merl::table_values;
use crate::options::Options;
use crate::project::{project_table, to_dict, Identity};

/// A libgpbrdf model pointer. libgpbrdf's models are reference-counted and immutable, and every
/// call on them is thread-safe, so the pointer may move between threads.
pub(crate) struct ModelHandle(pub(crate) *mut GpbModel);

// SAFETY: see the type's docs: the C API allows any thread to use (and the last owner to free)
// a model.
unsafe impl Send for ModelHandle {}

impl Drop for ModelHandle {
    fn drop(&mut self) {
        // SAFETY: the pointer came from gpb_model_open and is freed once, here; materials made
        // from it hold their own references.
        unsafe { gpb_model_free(self.0) };
    }
}

/// A model file, memory-mapped: `Model(path)`. Its materials keep what they need, so they
/// stay usable after `close()` or after the model is garbage-collected.
#[pyclass(module = "gpbrdf", frozen)]
pub struct Model {
    handle: Mutex<Option<ModelHandle>>,
    path: PathBuf,
}

impl Model {
    /// Runs `f` on the open model, or raises `ValueError` once it is closed.
    fn with<T>(&self, f: impl FnOnce(*mut GpbModel) -> PyResult<T>) -> PyResult<T> {
        let guard = self
            .handle
            .lock()
            .map_err(|_| value_error("model lock poisoned"))?;
        match guard.as_ref() {
            Some(h) => f(h.0),
            None => Err(value_error(format!(
                "{}: the model is closed",
                self.path.display()
            ))),
        }
    }
}

#[pymethods]
impl Model {
    /// Opens and validates the model file at `path`.
    #[new]
    fn new(path: PathBuf) -> PyResult<Self> {
        let c = CString::new(path.as_os_str().as_encoded_bytes())
            .map_err(|_| value_error("the path holds a NUL byte"))?;
        let mut raw: *mut GpbModel = std::ptr::null_mut();
        // SAFETY: a NUL-terminated path and a writable out-pointer.
        check(unsafe { gpb_model_open(c.as_ptr(), &mut raw) })?;
        Ok(Model {
            handle: Mutex::new(Some(ModelHandle(raw))),
            path,
        })
    }

    /// Latent dimension d.
    #[getter]
    fn latent_dim(&self) -> PyResult<usize> {
        // SAFETY: a live model.
        self.with(|m| Ok(unsafe { gpb_model_latent_dim(m) }))
    }

    /// The training materials' names, in the model's order.
    #[getter]
    fn names(&self) -> PyResult<Vec<String>> {
        self.with(names_of)
    }

    /// The training materials' latent points, (N, d) float64 (as stored, and as the C API gives
    /// them).
    #[getter]
    fn latent<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (n, d, values) = self.with(latent_points)?;
        values
            .into_pyarray(py)
            .reshape([n, d])
            .map_err(|e| value_error(e.to_string()))
    }

    /// The attachments' names (per-material vectors such as "albedo"), in the model's order.
    #[getter]
    fn attachment_names(&self) -> PyResult<Vec<String>> {
        self.with(|m| {
            Ok(attachments_of(m)
                .into_iter()
                .map(|(name, _)| name)
                .collect())
        })
    }

    /// The table shape (θh, θd, φd) of every material.
    #[getter]
    fn table_shape(&self) -> PyResult<(usize, usize, usize)> {
        self.with(|m| {
            let mut out = [0usize; 3];
            // SAFETY: a live model and 3 writable values.
            check(unsafe { gpb_model_table_shape(m, out.as_mut_ptr()) })?;
            Ok((out[0], out[1], out[2]))
        })
    }

    /// The material at `latent` (a sequence of d floats) or at the training material called
    /// `name`, with the options of Rust's `MaterialOptions` and C's `GpbMaterialOptions` (each
    /// `None` keeps the library's default): `capacity`, most model rows to keep (1 to 256;
    /// default every row, up to 256); `threshold`, rows whose |weight| is at or below it are
    /// dropped (finite, ≥ 0; default 1e-6); `interpolation`, "nearest" (default) or
    /// "trilinear"; `clamp_negative`, clamp negative values to 0 (default true); `bake`, "none"
    /// (default), "full" or "lazy" (a baked table always clamps); `use_rows`, read a basis
    /// model's exact rows instead of its basis (default false; an error for a model written
    /// without them).
    #[pyo3(signature = (
        latent=None,
        name=None,
        capacity=None,
        threshold=None,
        interpolation=None,
        clamp_negative=None,
        bake=None,
        use_rows=None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn material(
        &self,
        latent: Option<Vec<f64>>,
        name: Option<&str>,
        capacity: Option<usize>,
        threshold: Option<f64>,
        interpolation: Option<&str>,
        clamp_negative: Option<bool>,
        bake: Option<&str>,
        use_rows: Option<bool>,
    ) -> PyResult<Material> {
        let options = Options {
            capacity,
            threshold,
            interpolation,
            clamp_negative,
            bake,
            use_rows,
        }
        .to_c()?;
        self.with(|m| {
            let point: Vec<f64> = match (latent, name) {
                (Some(x), None) => x,
                (None, Some(name)) => {
                    let names = names_of(m)?;
                    let i = names.iter().position(|n| n == name).ok_or_else(|| {
                        value_error(format!(
                            "{}: no material named {name:?}",
                            self.path.display()
                        ))
                    })?;
                    let (_, d, values) = latent_points(m)?;
                    values[i * d..(i + 1) * d].to_vec()
                }
                _ => return Err(value_error("give exactly one of latent= and name=")),
            };
            new_material(m, &point, &options, attachments_of(m))
        })
    }

    /// Places a measured table in the model's manifold, as `gp-train project` does (the same
    /// Rust code): `table` as `read_merl` returns it (physical values, sr⁻¹, shape
    /// (3, θh, θd, φd) with the model's table shape, negative where not measured; any float
    /// type and memory layout), `evals` Hooke–Jeeves evaluations per start in the search and
    /// in the refinement.
    ///
    /// Returns a dict with the keys of `gp-train project --json`: `input` ("table"); `latent`,
    /// the point found ((d,) float64 array); `error`, the physical error there (the
    /// cosine-weighted relative RMSE of the material's BRDF, default options, against the
    /// table over the bins both measure); `data_space_latent` ((d,) float64) and
    /// `data_space_error`, the Gram search's optimum and its relative error in the model's
    /// data space; `nearest_material` and `nearest_error`, the training material whose own
    /// BRDF reproduces the table best and its physical error; `neighbours`, the 3 training
    /// materials nearest to `latent` as dicts of `name`, `index` and `distance`;
    /// `outside_valid`, the share of the table's cosine-weighted energy in bins the model has
    /// no data for; `unmeasured`, the share of the model's valid bins the table did not
    /// measure. The GIL is released meanwhile. The table is written to a temporary MERL file
    /// and the model file read again from its path (it must still be the same model).
    /// `ValueError` for a wrong shape, NaN or infinity, a closed model or a replaced file,
    /// `OSError` if a file cannot be written or read.
    // `evals` defaults to the command line's default, written out so that Python's signature
    // shows it (see `_EVALS_IS_THE_CLI_DEFAULT`).
    #[pyo3(signature = (table, evals=400))]
    fn project<'py>(
        &self,
        py: Python<'py>,
        table: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        evals: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let identity = self.with(identity_of)?;
        let (shape, values) = table_values(&table)?;
        if shape != identity.shape {
            let t = identity.shape;
            return Err(value_error(format!(
                "table has shape (3, {}, {}, {}) but the model's tables are (3, {}, {}, {})",
                shape.theta_h, shape.theta_d, shape.phi_d, t.theta_h, t.theta_d, t.phi_d
            )));
        }
        let path = self.path.clone();
        let found = py.allow_threads(|| project_table(&path, &identity, shape, &values, evals))?;
        to_dict(py, found)
    }

    /// Releases the model. Materials made from it keep working; the model's own methods raise
    /// `ValueError` afterwards.
    fn close(&self) -> PyResult<()> {
        let mut guard = self
            .handle
            .lock()
            .map_err(|_| value_error("model lock poisoned"))?;
        guard.take();
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!("gpbrdf.Model({:?})", self.path.display().to_string())
    }
}

/// `Model.project`'s default `evals` (the stubs and README say 400) is `gp-train project`'s.
const _EVALS_IS_THE_CLI_DEFAULT: () = assert!(gp_train::project::EVALS == 400);

/// What the live model `m` is: its table shape, names and latent points.
fn identity_of(m: *mut GpbModel) -> PyResult<Identity> {
    let mut dims = [0usize; 3];
    // SAFETY: a live model and 3 writable values.
    check(unsafe { gpb_model_table_shape(m, dims.as_mut_ptr()) })?;
    let dim = |v: usize| u32::try_from(v).map_err(|_| value_error("table shape out of range"));
    let shape = TableShape::new(dim(dims[0])?, dim(dims[1])?, dim(dims[2])?, 3)
        .map_err(|e| value_error(e.to_string()))?;
    let (_, d, latent) = latent_points(m)?;
    Ok(Identity {
        shape,
        names: names_of(m)?,
        dim: d,
        latent,
    })
}

/// (N, d, the N × d latent coordinates).
fn latent_points(m: *mut GpbModel) -> PyResult<(usize, usize, Vec<f64>)> {
    // SAFETY: a live model.
    let (n, d) = unsafe { (gpb_model_material_count(m), gpb_model_latent_dim(m)) };
    let mut values = Vec::with_capacity(n * d);
    let mut point = vec![0.0f64; d];
    for i in 0..n {
        // SAFETY: a live model and d writable doubles.
        check(unsafe { gpb_model_latent_point(m, i, point.as_mut_ptr(), d) })?;
        values.extend_from_slice(&point);
    }
    Ok((n, d, values))
}

/// The material names of the live model `m`.
fn names_of(m: *mut GpbModel) -> PyResult<Vec<String>> {
    // SAFETY: a live model.
    let n = unsafe { gpb_model_material_count(m) };
    (0..n)
        .map(|i| {
            // SAFETY: a live model; the name is NUL-terminated and owned by it.
            let p = unsafe { gpb_model_material_name(m, i) };
            if p.is_null() {
                return Err(value_error("material name missing"));
            }
            // SAFETY: non-null and NUL-terminated (above).
            Ok(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
        })
        .collect()
}

/// The attachments of the live model `m` as (name, length), in the model's order (so a
/// position is the C API's index).
fn attachments_of(m: *mut GpbModel) -> Vec<(String, usize)> {
    // SAFETY: a live model.
    let count = unsafe { gpb_model_attachment_count(m) };
    (0..count)
        .map(|a| {
            // SAFETY: a live model and an index below its count.
            let (p, len) = unsafe {
                (
                    gpb_model_attachment_name(m, a),
                    gpb_model_attachment_len(m, a),
                )
            };
            let name = if p.is_null() {
                String::new()
            } else {
                // SAFETY: a non-null name is NUL-terminated and owned by the live model.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            };
            (name, len)
        })
        .collect()
}
