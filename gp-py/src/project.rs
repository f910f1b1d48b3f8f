//! `gpbrdf.Model.project`: a measured table placed in the model's manifold by
//! `gp_train::project::project`, the code `gp-train project` and the explorer's `/api/project`
//! run, so Python gets the command line's results.
//!
//! The projection streams its inputs from MERL files, so the table is written as one into a
//! fresh temporary folder (removed afterwards, also on failure), as the explorer does with an
//! upload. The model is mapped again from its path by `gp_train::model_file::open::with_model`
//! (libgpbrdf's handle does not lend its `gp_core::Model`), and checked to be the one the
//! handle holds.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use gp_core::TableShape;
use gp_train::model_file::open::with_model;
use gp_train::progress::Progress;
use gp_train::project::{open_inputs, project, Neighbour, ProjectedInput};
use gpbrdf::panic_boundary::panic_message;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyOSError, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::error::value_error;
use crate::merl::write_table;

/// What the handle's model is, to recognise it when its file is mapped again.
pub(crate) struct Identity {
    /// The table shape of every material.
    pub(crate) shape: TableShape,
    /// The materials' names, in order.
    pub(crate) names: Vec<String>,
    /// Latent dimension d.
    pub(crate) dim: usize,
    /// The latent points, N × d.
    pub(crate) latent: Vec<f64>,
}

/// Why a projection failed, as the Python exception it becomes.
#[derive(Debug)]
pub(crate) enum Failure {
    /// A file could not be read or written: `OSError`.
    Os(String),
    /// The table, the model or an argument is unusable: `ValueError`.
    Value(String),
    /// A panic (a bug): `RuntimeError`.
    Panic(String),
}

impl From<Failure> for PyErr {
    fn from(f: Failure) -> PyErr {
        match f {
            Failure::Os(m) => PyOSError::new_err(m),
            Failure::Value(m) => value_error(m),
            Failure::Panic(m) => PyRuntimeError::new_err(format!(
                "Model.project panicked (a bug, please report it): {m}"
            )),
        }
    }
}

/// A fresh folder of its own under the system's temporary folder, removed with everything in
/// it when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> Result<Self, Failure> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let base = std::env::temp_dir();
        let pid = std::process::id();
        loop {
            let k = COUNTER.fetch_add(1, Ordering::Relaxed);
            let dir = base.join(format!("gpbrdf-py-project-{pid}-{k}"));
            // `create_dir`, not `create_dir_all`: a folder left by an earlier process of the
            // same id is skipped, never shared.
            match std::fs::create_dir(&dir) {
                Ok(()) => return Ok(TempDir(dir)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(Failure::Os(format!("{}: {e}", dir.display()))),
            }
        }
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Projects the checked table `values` (channel-planar physical values of `shape`, as
/// `merl::table_values` returns them) into the model file at `model_path`, which must be the
/// model `identity` describes, with `evals` Hooke–Jeeves evaluations per start. Runs without
/// the GIL; a panic comes back as [`Failure::Panic`].
pub(crate) fn project_table(
    model_path: &Path,
    identity: &Identity,
    shape: TableShape,
    values: &[f64],
    evals: usize,
) -> Result<ProjectedInput, Failure> {
    catch_unwind(AssertUnwindSafe(|| {
        run(model_path, identity, shape, values, evals)
    }))
    .unwrap_or_else(|payload| Err(Failure::Panic(panic_message(payload.as_ref()))))
}

fn run(
    model_path: &Path,
    identity: &Identity,
    shape: TableShape,
    values: &[f64],
    evals: usize,
) -> Result<ProjectedInput, Failure> {
    let dir = TempDir::new()?;
    let path = dir.0.join("table.binary");
    write_table(&path, shape, values)
        .map_err(|e| Failure::Os(format!("{}: {e}", path.display())))?;
    // Messages about the temporary file name the table instead.
    let shown = |e: gp_train::Error| {
        let message = e.to_string().replace(&path.display().to_string(), "table");
        match e {
            gp_train::Error::Read { .. } | gp_train::Error::Write { .. } => Failure::Os(message),
            _ => Failure::Value(message),
        }
    };
    let inputs = open_inputs(std::slice::from_ref(&path)).map_err(shown)?;
    let found = with_model(model_path, false, |model| {
        if !same_model(model, identity) {
            return Err(gp_train::Error::InvalidArgument(format!(
                "{}: the file is no longer the model this Model opened (it was replaced); \
                 open it again",
                model_path.display()
            )));
        }
        project(model, &inputs, evals, &Progress::hidden())
    })
    .map_err(shown);
    drop(dir);
    let mut p = found?
        .pop()
        .ok_or_else(|| Failure::Value("the projection returned nothing".into()))?;
    p.input = "table".into();
    Ok(p)
}

/// Whether `model` (the file mapped again) is the model `identity` describes: the same table
/// shape, names and latent points, bit for bit.
fn same_model(model: &gp_core::Model<'_>, identity: &Identity) -> bool {
    let (n, d) = (model.material_count(), model.latent_dim());
    model.table_shape() == identity.shape
        && d == identity.dim
        && n == identity.names.len()
        && identity.latent.len() == n * d
        && (0..n).all(|i| model.material_name(i) == Some(identity.names[i].as_str()))
        && (0..n * d).all(|j| model.latent(j / d, j % d).to_bits() == identity.latent[j].to_bits())
}

/// `p` as the Python dict `Model.project` returns: the keys of `gp-train project --json`, the
/// latent points as float64 arrays, the neighbours as a list of dicts.
pub(crate) fn to_dict<'py>(py: Python<'py>, p: ProjectedInput) -> PyResult<Bound<'py, PyDict>> {
    // Every field by name (no `..`): a field added to `ProjectedInput` fails to compile here
    // until the dict has it too.
    let ProjectedInput {
        input,
        latent,
        error,
        data_space_latent,
        data_space_error,
        nearest_material,
        nearest_error,
        neighbours,
        outside_valid,
        unmeasured,
    } = p;
    let out = PyDict::new(py);
    out.set_item("input", input)?;
    out.set_item("latent", latent.into_pyarray(py))?;
    out.set_item("error", error)?;
    out.set_item("data_space_latent", data_space_latent.into_pyarray(py))?;
    out.set_item("data_space_error", data_space_error)?;
    out.set_item("nearest_material", nearest_material)?;
    out.set_item("nearest_error", nearest_error)?;
    let list = PyList::empty(py);
    for Neighbour {
        name,
        index,
        distance,
    } in neighbours
    {
        let d = PyDict::new(py);
        d.set_item("name", name)?;
        d.set_item("index", index)?;
        d.set_item("distance", distance)?;
        list.append(d)?;
    }
    out.set_item("neighbours", list)?;
    out.set_item("outside_valid", outside_valid)?;
    out.set_item("unmeasured", unmeasured)?;
    Ok(out)
}
