//! NBRDF networks (Sztrajman et al. 2021): load the `.npy` weights and tabulate them into MERL
//! tables (docs/DESIGN.md §3).
//!
//! A network maps `(sin θh, 0, cos θh, sin θd cos φd, sin θd sin φd, cos θd)` through two ReLU
//! layers to `y`, and the BRDF is `exp(y) − 1` in physical units, clamped below at 0. Weights are
//! stored input→output, row-major: `fc1` is 6 × H, `fc2` H × H, `fc3` H × 3. Evaluation here is in
//! f64 (the weights are f32), so that tabulation adds no rounding of its own.

use std::path::{Path, PathBuf};

use gp_core::TableShape;

use crate::brdf::tabulate::tabulate;
use crate::error::{Error, Result};
use crate::io::merl::MerlFile;
use crate::io::npy::{read_npy, NpyArray};

/// Largest hidden width accepted (NBRDF uses 21).
pub const MAX_HIDDEN: usize = 64;

const PARTS: [&str; 6] = ["fc1", "b1", "fc2", "b2", "fc3", "b3"];

/// One material's network.
#[derive(Clone, Debug)]
pub struct NbrdfNetwork {
    /// Material name (file prefix).
    pub name: String,
    hidden: usize,
    fc1: Vec<f64>,
    b1: Vec<f64>,
    fc2: Vec<f64>,
    b2: Vec<f64>,
    fc3: Vec<f64>,
    b3: Vec<f64>,
}

/// Names of the materials in `dir` that have all six weight files, sorted.
pub fn discover(dir: &Path) -> Result<Vec<String>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::read(dir, e))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::read(dir, e))?;
        let file = entry.file_name().to_string_lossy().into_owned();
        if let Some(name) = file.strip_suffix("_fc1.npy") {
            if PARTS
                .iter()
                .all(|p| dir.join(format!("{name}_{p}.npy")).is_file())
            {
                names.push(name.to_string());
            }
        }
    }
    names.sort();
    Ok(names)
}

fn expect_shape(array: &NpyArray, want: &[usize], path: &Path) -> Result<()> {
    if array.shape != want {
        return Err(Error::format(
            path,
            0,
            format!("array has shape {:?}, expected {want:?}", array.shape),
        ));
    }
    if let Some(i) = array.data.iter().position(|v| !v.is_finite()) {
        return Err(Error::format(path, 0, format!("weight {i} is not finite")));
    }
    Ok(())
}

impl NbrdfNetwork {
    /// Loads `<dir>/<name>_{fc1,b1,fc2,b2,fc3,b3}.npy`, checking every shape.
    pub fn load(dir: &Path, name: &str) -> Result<Self> {
        let path = |p: &str| -> PathBuf { dir.join(format!("{name}_{p}.npy")) };
        let fc1_path = path("fc1");
        let fc1 = read_npy(&fc1_path)?;
        let hidden = match fc1.shape.as_slice() {
            [6, h] if (1..=MAX_HIDDEN).contains(h) => *h,
            s => {
                return Err(Error::format(
                    &fc1_path,
                    0,
                    format!("array has shape {s:?}, expected [6, H] with 1 <= H <= {MAX_HIDDEN}"),
                ))
            }
        };
        expect_shape(&fc1, &[6, hidden], &fc1_path)?;
        let load = |p: &str, want: &[usize]| -> Result<Vec<f64>> {
            let file = path(p);
            let a = read_npy(&file)?;
            expect_shape(&a, want, &file)?;
            Ok(a.data)
        };
        Ok(NbrdfNetwork {
            name: name.to_string(),
            hidden,
            b1: load("b1", &[hidden])?,
            fc2: load("fc2", &[hidden, hidden])?,
            b2: load("b2", &[hidden])?,
            fc3: load("fc3", &[hidden, 3])?,
            b3: load("b3", &[3])?,
            fc1: fc1.data,
        })
    }

    /// Physical RGB (sr⁻¹, clamped at 0) at the given angles (φh = 0).
    pub fn eval(&self, theta_h: f64, theta_d: f64, phi_d: f64) -> [f64; 3] {
        let (sh, ch) = theta_h.sin_cos();
        let (sd, cd) = theta_d.sin_cos();
        let (sp, cp) = phi_d.sin_cos();
        let input = [sh, 0.0, ch, sd * cp, sd * sp, cd];
        let h = self.hidden;
        let mut a = [0.0f64; MAX_HIDDEN];
        let mut b = [0.0f64; MAX_HIDDEN];
        dense_relu(&input, &self.fc1, &self.b1, &mut a[..h]);
        dense_relu(&a[..h], &self.fc2, &self.b2, &mut b[..h]);
        let mut rgb = [0.0; 3];
        for (c, out) in rgb.iter_mut().enumerate() {
            let mut y = self.b3[c];
            for (i, x) in b[..h].iter().enumerate() {
                y += x * self.fc3[3 * i + c];
            }
            *out = (y.exp() - 1.0).max(0.0);
        }
        rgb
    }

    /// The network tabulated at every bin's sample angles; bins below the horizon are missing.
    pub fn tabulate(&self, shape: TableShape) -> MerlFile {
        tabulate(shape, |s| {
            self.eval(s.angles.theta_h, s.angles.theta_d, s.angles.phi_d)
        })
    }
}

/// `out = relu(Wᵀ x + bias)` with W stored input-major (`W[i][j]` at `i · out.len() + j`).
fn dense_relu(x: &[f64], w: &[f64], bias: &[f64], out: &mut [f64]) {
    out.copy_from_slice(bias);
    let n = out.len();
    for (i, xi) in x.iter().enumerate() {
        for (o, wij) in out.iter_mut().zip(&w[i * n..(i + 1) * n]) {
            *o += xi * wij;
        }
    }
    for o in out.iter_mut() {
        *o = o.max(0.0);
    }
}

/// Tabulates every network in `npy_dir` into `<out>/<name>.binary` (parallel over materials).
/// Returns the written paths, sorted by name.
pub fn import_dir(
    npy_dir: &Path,
    out: &Path,
    shape: TableShape,
    progress: &crate::progress::Progress,
) -> Result<Vec<PathBuf>> {
    use rayon::prelude::*;
    let names = discover(npy_dir)?;
    if names.is_empty() {
        return Err(Error::InvalidArgument(format!(
            "{}: no NBRDF networks (<name>_fc1.npy … <name>_b3.npy) found",
            npy_dir.display()
        )));
    }
    crate::io::atomic::create_dir(out)?;
    let bar = progress.bar(names.len() as u64, "importing");
    let paths = names
        .par_iter()
        .map(|name| {
            let net = NbrdfNetwork::load(npy_dir, name)?;
            let path = out.join(format!("{name}.binary"));
            net.tabulate(shape).write(&path)?;
            bar.inc(1);
            Ok(path)
        })
        .collect::<Result<Vec<_>>>()?;
    bar.finish_and_clear();
    Ok(paths)
}
