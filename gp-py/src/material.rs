//! `gpbrdf.Material`: a point of the manifold, evaluated and sampled in batches from numpy.
//!
//! Directions are in the local shading frame (z = normal), `wi` towards the light and `wo`
//! towards the viewer, as in the C API; neither needs unit length. Batch calls take `(n, 3)`
//! arrays (f32 or f64; one `(3,)` row also works) and release the GIL while libgpbrdf works.

use std::ffi::CString;

use gpbrdf::material::*;
use gpbrdf::model::*;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods};
use pyo3::prelude::*;

use crate::arrays::row_pairs;
use crate::error::{check, value_error};

/// A libgpbrdf material pointer. Its calls are thread-safe (no locks, no allocation per lookup;
/// the sampling table is built once behind a `OnceLock`), so it may be used from any thread.
struct MaterialHandle(*mut GpbMaterial);

// SAFETY: see the type's docs.
unsafe impl Send for MaterialHandle {}
// SAFETY: see the type's docs.
unsafe impl Sync for MaterialHandle {}

impl Drop for MaterialHandle {
    fn drop(&mut self) {
        // SAFETY: from gpb_material_new, freed once, here.
        unsafe { gpb_material_free(self.0) };
    }
}

/// A material at a latent point. Made by `Model.material`.
#[pyclass(module = "gpbrdf", frozen)]
pub struct Material {
    handle: MaterialHandle,
    shape: [usize; 3],
    attachments: Vec<(String, usize)>,
}

/// The material at `latent` of the live model `m`, made with `options`; `attachments` are the
/// model's, as (name, length) in its order.
pub(crate) fn new_material(
    m: *mut GpbModel,
    latent: &[f64],
    options: &GpbMaterialOptions,
    attachments: Vec<(String, usize)>,
) -> PyResult<Material> {
    let mut raw: *mut GpbMaterial = std::ptr::null_mut();
    // SAFETY: a live model, `latent.len()` readable doubles, valid options and out-pointer.
    check(unsafe { gpb_material_new(m, latent.as_ptr(), latent.len(), options, &mut raw) })?;
    let handle = MaterialHandle(raw);
    let mut shape = [0usize; 3];
    // SAFETY: a live model, 3 writable values.
    check(unsafe { gpb_model_table_shape(m, shape.as_mut_ptr()) })?;
    Ok(Material {
        handle,
        shape,
        attachments,
    })
}

/// What `sample` returns: (wi, pdf, weight).
type Samples<'py> = (
    Bound<'py, PyArrayDyn<f32>>,
    Bound<'py, PyArrayDyn<f32>>,
    Bound<'py, PyArrayDyn<f32>>,
);

/// `values` (n rows of `width`) as an `(n, width)` array, or `(width,)` for one row given so.
fn shaped<'py>(
    py: Python<'py>,
    values: Vec<f32>,
    n: usize,
    width: usize,
    single: bool,
) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let dims: Vec<usize> = match (single, width) {
        (true, 1) => vec![],
        (true, _) => vec![width],
        (false, 1) => vec![n],
        (false, _) => vec![n, width],
    };
    values
        .into_pyarray(py)
        .reshape(dims)
        .map_err(|e| value_error(e.to_string()))
}

impl Material {
    /// The C API's index and the length of attachment `name`, or a `ValueError` naming those
    /// the model has.
    fn attachment_index(&self, name: &str) -> PyResult<(usize, usize)> {
        self.attachments
            .iter()
            .position(|(n, _)| n == name)
            .map(|i| (i, self.attachments[i].1))
            .ok_or_else(|| {
                let names: Vec<&str> = self.attachments.iter().map(|(n, _)| n.as_str()).collect();
                value_error(format!(
                    "no attachment named {name:?} (the model has {names:?})"
                ))
            })
    }
}

#[pymethods]
impl Material {
    /// RGB BRDF values (sr⁻¹), f32, for `wo` (towards the viewer) and `wi` (towards the light),
    /// in that order, of shape (n, 3): `gpb_material_eval_batch`.
    fn eval<'py>(
        &self,
        py: Python<'py>,
        wo: PyArrayLikeDyn<'py, f32, AllowTypeChange>,
        wi: PyArrayLikeDyn<'py, f32, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let (wo, wi) = row_pairs((&wo, 3, "wo"), (&wi, 3, "wi"))?;
        let n = wo.n;
        let (o, i) = (&wo.values[..], &wi.values[..]);
        let handle = &self.handle;
        let out = py.allow_threads(|| {
            let mut rgb = vec![0.0f32; 3 * n];
            // SAFETY: a live material; each array holds n × 3 floats, rgb writable.
            let status = unsafe {
                gpb_material_eval_batch(handle.0, n, o.as_ptr(), i.as_ptr(), rgb.as_mut_ptr())
            };
            (status, rgb)
        });
        check(out.0)?;
        shaped(py, out.1, n, 3, wo.single && wi.single)
    }

    /// Importance-samples ωi for each `wo` (n, 3) from `u` (n, 2) in [0, 1): returns
    /// `(wi (n, 3), pdf (n,), weight (n, 3))`, weight = f·cos θi / pdf; pdf 0 means no sample.
    /// One `gpb_material_sample_batch` call.
    fn sample<'py>(
        &self,
        py: Python<'py>,
        wo: PyArrayLikeDyn<'py, f32, AllowTypeChange>,
        u: PyArrayLikeDyn<'py, f32, AllowTypeChange>,
    ) -> PyResult<Samples<'py>> {
        let (wo, u) = row_pairs((&wo, 3, "wo"), (&u, 2, "u"))?;
        let n = wo.n;
        let (a, b) = (&wo.values[..], &u.values[..]);
        let handle = &self.handle;
        let (status, wi, pdf, weight) = py.allow_threads(|| {
            let (mut wi, mut pdf, mut weight) =
                (vec![0.0f32; 3 * n], vec![0.0f32; n], vec![0.0f32; 3 * n]);
            // SAFETY: a live material; wo and wi hold n × 3 floats, u n × 2, pdf n, weight
            // n × 3, the outputs writable and apart from the inputs.
            let status = unsafe {
                gpb_material_sample_batch(
                    handle.0,
                    n,
                    a.as_ptr(),
                    b.as_ptr(),
                    wi.as_mut_ptr(),
                    pdf.as_mut_ptr(),
                    weight.as_mut_ptr(),
                )
            };
            (status, wi, pdf, weight)
        });
        check(status)?;
        let single = wo.single && u.single;
        Ok((
            shaped(py, wi, n, 3, single)?,
            shaped(py, pdf, n, 1, single)?,
            shaped(py, weight, n, 3, single)?,
        ))
    }

    /// The density over solid angle with which `sample` draws `wi` for `wo`, (n,) f32: one
    /// `gpb_material_pdf_batch` call.
    fn pdf<'py>(
        &self,
        py: Python<'py>,
        wo: PyArrayLikeDyn<'py, f32, AllowTypeChange>,
        wi: PyArrayLikeDyn<'py, f32, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let (wo, wi) = row_pairs((&wo, 3, "wo"), (&wi, 3, "wi"))?;
        let n = wo.n;
        let (a, b) = (&wo.values[..], &wi.values[..]);
        let handle = &self.handle;
        let (status, pdf) = py.allow_threads(|| {
            let mut pdf = vec![0.0f32; n];
            // SAFETY: a live material; wo and wi hold n × 3 floats, pdf n writable ones.
            let status = unsafe {
                gpb_material_pdf_batch(handle.0, n, a.as_ptr(), b.as_ptr(), pdf.as_mut_ptr())
            };
            (status, pdf)
        });
        check(status)?;
        shaped(py, pdf, n, 1, wo.single && wi.single)
    }

    /// The material tabulated: physical values, float32, shape (3, θh, θd, φd) as in a MERL
    /// file (−1 where the model has no data; negative values clamped to 0).
    fn bake<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let handle = &self.handle;
        // SAFETY: a live material.
        let len = unsafe { gpb_material_baked_len(handle.0) };
        let (status, values) = py.allow_threads(|| {
            let mut values = vec![0.0f32; len];
            // SAFETY: a live material, `len` writable floats.
            let status = unsafe { gpb_material_bake(handle.0, values.as_mut_ptr(), len) };
            (status, values)
        });
        check(status)?;
        let [h, d, p] = self.shape;
        values
            .into_pyarray(py)
            .reshape(vec![3, h, d, p])
            .map_err(|e| value_error(e.to_string()))
    }

    /// Attachment `name` at this material's point, (K,) float32: the material's own weights.
    fn attachment<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let (index, len) = self.attachment_index(name)?;
        let mut values = vec![0.0f32; len];
        // SAFETY: a live material, `len` writable floats.
        check(unsafe { gpb_material_attachment(self.handle.0, index, values.as_mut_ptr(), len) })?;
        Ok(values.into_pyarray(py))
    }

    /// Bound on the error the dropped rows cause at any value of attachment `name` (0 when the
    /// material kept every row).
    fn attachment_error_bound(&self, name: &str) -> PyResult<f64> {
        let (index, _) = self.attachment_index(name)?;
        // SAFETY: a live material; an index below the model's attachment count.
        Ok(unsafe { gpb_material_attachment_error_bound(self.handle.0, index) })
    }

    /// Rows of the model the material kept.
    #[getter]
    fn row_count(&self) -> usize {
        // SAFETY: a live material.
        unsafe { gpb_material_row_count(self.handle.0) }
    }

    /// Bound on the error the dropped rows cause at any bin, sr⁻¹ (0 when every row is kept).
    #[getter]
    fn error_bound_max(&self) -> f64 {
        // SAFETY: a live material.
        unsafe { gpb_material_error_bound_max(self.handle.0) }
    }

    /// Bound on the RMS over the bins of the error the dropped rows cause, sr⁻¹ (0 when every
    /// row is kept).
    #[getter]
    fn error_bound_rms(&self) -> f64 {
        // SAFETY: a live material.
        unsafe { gpb_material_error_bound_rms(self.handle.0) }
    }

    /// Writes the baked table as a MERL `.binary` file (atomically).
    fn write_merl(&self, path: std::path::PathBuf) -> PyResult<()> {
        let c = CString::new(path.as_os_str().as_encoded_bytes())
            .map_err(|_| value_error("the path holds a NUL byte"))?;
        // SAFETY: a live material and a NUL-terminated path.
        check(unsafe { gpb_material_write_merl(self.handle.0, c.as_ptr()) })
    }
}
