//! What the explorer computes, independent of HTTP: the model opened once for the server's
//! lifetime, and one method per API call, each checking its arguments and returning what the
//! call answers (JSON values, PNG bytes, MERL bytes). Errors are [`ApiError`]s whose message
//! names the parameter at fault.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use gp_core::host::{kriging_weights, predictive_variance, ModelExt};
use gp_core::{DataSpace, Interpolation, Material, MaterialOptions, Model, EXACT_CAPACITY};
use serde::Serialize;

use crate::brdf::albedo::{directional_albedo, Quadrature};
use crate::fit::gram::cosine_weight;
use crate::io::atomic::write_bytes_atomically;
use crate::io::merl::MerlFile;
use crate::model_file::albedo::{albedo_angle, ALBEDO as ALBEDO_ATTACHMENT, ALBEDO_ANGLES};
use crate::model_file::open::ModelFile;
use crate::picture::latent_map::{principal_axes, PrincipalAxes};
use crate::picture::render::{encode_png, render_with, tone_map, EnvironmentSampling, View};
use crate::progress::Progress;
use crate::project::{open_inputs, project, ProjectedInput, EVALS};
use crate::report::plausibility::CONTRIBUTING_WEIGHT;
use crate::serve::ApiError;

/// The largest render the API makes.
pub const MAX_RENDER_SIZE: usize = 1024;
/// The albedo curve's quadrature: coarser than [`Quadrature::STANDARD`] so that a material's
/// panel answers while the user browses (errors below 1e-2 for lobes down to GGX α ≈ 0.05).
pub const ALBEDO_QUADRATURE: Quadrature = Quadrature {
    theta_steps: 64,
    phi_steps: 32,
};
/// Valid bins `negative_energy` visits for a material (an even stride beyond).
pub const MATERIAL_ENERGY_BINS: usize = 65_536;
/// Valid bins `negative_energy` visits per cell of a map layer.
pub const FIELD_ENERGY_BINS: usize = 4_096;
/// Weights and nearest materials listed by `/api/material`.
const LISTED_WEIGHTS: usize = 8;
const LISTED_NEAREST: usize = 5;

/// The model being explored, held for the server's lifetime.
pub struct Explorer {
    file_name: String,
    file: ModelFile,
    names: Vec<String>,
    latent: Vec<Vec<f64>>,
    axes: PrincipalAxes,
    upload_dir: PathBuf,
    uploads: AtomicU64,
}

/// A training material in a list, with a number (a weight or a distance).
#[derive(Clone, Debug, Serialize)]
pub struct Listed {
    /// Its name.
    pub name: String,
    /// Its index in the model.
    pub index: usize,
    /// The weight (in `weights`) or the latent distance (in `nearest`).
    #[serde(flatten)]
    pub value: ListedValue,
}

/// The number a [`Listed`] material carries.
#[derive(Clone, Debug, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ListedValue {
    /// A kriging weight.
    Weight(f64),
    /// A latent distance.
    Distance(f64),
}

/// `/api/material`'s answer.
#[derive(Clone, Debug, Serialize)]
pub struct MaterialReport {
    /// The point.
    pub latent: Vec<f64>,
    /// The predictive standard deviation there, relative to the prior's.
    pub sigma: f64,
    /// The largest |weights|.
    pub weights: Vec<Listed>,
    /// The nearest training materials in latent space.
    pub nearest: Vec<Listed>,
    /// The outgoing angles of `albedo`, degrees.
    pub albedo_theta_o: Vec<f64>,
    /// Directional albedo per channel at each angle.
    pub albedo: Vec<[f64; 3]>,
    /// Negative share of the cosine-weighted energy.
    pub negative_energy: f64,
    /// The material's error bound (sr⁻¹; 0: every row kept).
    pub error_bound_max: f64,
}

/// `/api/lobe`'s answer.
#[derive(Clone, Debug, Serialize)]
pub struct Lobe {
    /// θi, degrees.
    pub theta_i: f64,
    /// Signed θo in the plane of incidence, degrees.
    pub theta_o: Vec<f64>,
    /// The BRDF (sr⁻¹) at each.
    pub rgb: Vec<[f64; 3]>,
}

impl Explorer {
    /// Opens the model at `path`; uploads for projection go to `upload_dir` (created).
    pub fn open(path: &Path, upload_dir: PathBuf) -> crate::Result<Self> {
        let file = ModelFile::open(path)?;
        let model =
            Model::from_bytes(file.bytes()).map_err(|e| crate::Error::core(path.display(), e))?;
        let names = (0..model.material_count())
            .map(|i| model.material_name(i).unwrap_or("").to_string())
            .collect();
        let latent: Vec<Vec<f64>> = (0..model.material_count())
            .map(|i| model.latent_point(i).unwrap_or_default().to_vec())
            .collect();
        let axes = principal_axes(&latent);
        std::fs::create_dir_all(&upload_dir).map_err(|e| crate::Error::write(&upload_dir, e))?;
        Ok(Explorer {
            file_name: path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            file,
            names,
            latent,
            axes,
            upload_dir,
            uploads: AtomicU64::new(0),
        })
    }

    /// The model (validated when the file was opened).
    pub fn model(&self) -> Result<Model<'_>, ApiError> {
        Model::from_bytes(self.file.bytes()).map_err(|e| ApiError::internal(format!("model: {e}")))
    }

    /// The principal axes of the training materials' latent points.
    pub fn principal_axes(&self) -> &PrincipalAxes {
        &self.axes
    }

    /// The latent dimension.
    pub fn latent_dim(&self) -> usize {
        self.axes.center.len()
    }

    /// The size of a MERL file of the model's table shape.
    pub fn merl_bytes(&self) -> Result<u64, ApiError> {
        Ok(MerlFile::file_size(self.model()?.table_shape()))
    }

    /// `/api/model`.
    pub fn summary(&self) -> Result<serde_json::Value, ApiError> {
        let model = self.model()?;
        let shape = model.table_shape();
        let attachments: Vec<_> = (0..model.attachment_count())
            .map(|a| {
                serde_json::json!({
                    "name": model.attachment_name(a).unwrap_or(""),
                    "len": model.attachment_len(a),
                })
            })
            .collect();
        Ok(serde_json::json!({
            "file": self.file_name,
            "names": self.names,
            "latent": self.latent,
            "latent_dim": self.latent_dim(),
            "table_shape": [shape.theta_h, shape.theta_d, shape.phi_d],
            "space": space_name(model.space()),
            "space_detail": format!("{:?}", model.space()),
            "attachments": attachments,
            "environments": crate::picture::environments::NAMES,
            "center": self.axes.center,
            "principal_axes": self.axes.axes,
            "limits": {
                "max_render_size": MAX_RENDER_SIZE,
                "max_body_bytes": self.merl_bytes()?,
            },
        }))
    }

    /// The material at `latent` with every row, trilinear: what `gp-train render` and `bake`
    /// make (`clamp_negative` as given).
    fn with_material<T>(
        &self,
        latent: &[f64],
        options: MaterialOptions,
        use_it: impl FnOnce(&Material<'_, EXACT_CAPACITY>) -> Result<T, ApiError>,
    ) -> Result<T, ApiError> {
        let model = self.model()?;
        let mut scratch = vec![0.0; model.material_count()];
        let m = Material::new_with_scratch(&model, latent, options, &mut scratch)
            .map_err(|e| ApiError::bad_request(format!("latent: {e}")))?;
        use_it(&m)
    }

    /// `/api/material`.
    pub fn material(&self, latent: &[f64]) -> Result<MaterialReport, ApiError> {
        let model = self.model()?;
        let n = model.material_count();
        let mut weights = vec![0.0; n];
        kriging_weights(&model, latent, &mut weights)
            .map_err(|e| ApiError::bad_request(format!("latent: {e}")))?;
        let sigma = self.sigma(&model, latent)?;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| weights[b].abs().total_cmp(&weights[a].abs()));
        let listed_weights = order
            .iter()
            .take(LISTED_WEIGHTS)
            .map(|&i| self.listed(i, ListedValue::Weight(weights[i])))
            .collect();
        let distances: Vec<f64> = self.latent.iter().map(|p| distance(p, latent)).collect();
        order.sort_by(|&a, &b| distances[a].total_cmp(&distances[b]));
        let nearest = order
            .iter()
            .take(LISTED_NEAREST)
            .map(|&i| self.listed(i, ListedValue::Distance(distances[i])))
            .collect();
        // The albedo attachment's angles, so that the two can be compared.
        let angles: Vec<f64> = (0..ALBEDO_ANGLES)
            .map(|t| albedo_angle(t).to_degrees())
            .collect();
        let looked_up = MaterialOptions {
            interpolation: Interpolation::Trilinear,
            ..Default::default()
        };
        // One material for the albedo (looked up as a renderer does) and the negative energy
        // (`bin_value` is unclamped whatever the options).
        let (albedo, negative_energy, error_bound_max) =
            self.with_material(latent, looked_up, |m| {
                let albedo = angles
                    .iter()
                    .map(|t| directional_albedo(m, t.to_radians(), ALBEDO_QUADRATURE))
                    .collect();
                Ok((
                    albedo,
                    negative_energy_share(m, MATERIAL_ENERGY_BINS),
                    m.error_bound_max(),
                ))
            })?;
        Ok(MaterialReport {
            latent: latent.to_vec(),
            sigma,
            weights: listed_weights,
            nearest,
            albedo_theta_o: angles,
            albedo,
            negative_energy,
            error_bound_max,
        })
    }

    fn listed(&self, i: usize, value: ListedValue) -> Listed {
        Listed {
            name: self.names[i].clone(),
            index: i,
            value,
        }
    }

    pub(super) fn sigma(&self, model: &Model<'_>, latent: &[f64]) -> Result<f64, ApiError> {
        let mut scratch = vec![0.0; model.material_count()];
        predictive_variance(model, latent, &mut scratch)
            .map(f64::sqrt)
            .map_err(|e| ApiError::bad_request(format!("latent: {e}")))
    }

    /// [`negative_energy_share`] of the material at `latent`.
    pub(super) fn negative_energy(&self, latent: &[f64], bins: usize) -> Result<f64, ApiError> {
        self.with_material(latent, MaterialOptions::default(), |m| {
            Ok(negative_energy_share(m, bins))
        })
    }

    /// The largest entry of the `albedo` attachment at `latent` over that of the brightest
    /// training material with |wᵢ| ≥ [`CONTRIBUTING_WEIGHT`], minus 1, at least 0: where the
    /// manifold reflects more light than anything it interpolates. The attachment is exact in the
    /// linear space (albedo is linear in the BRDF); elsewhere it is the interpolated albedo.
    pub(super) fn albedo_excess(&self, latent: &[f64]) -> Result<f64, ApiError> {
        let model = self.model()?;
        let a = model.attachment_index(ALBEDO_ATTACHMENT).ok_or_else(|| {
            ApiError::bad_request(format!(
                "layer: albedo_excess needs the model's {ALBEDO_ATTACHMENT:?} attachment, which this model lacks"
            ))
        })?;
        let len = model.attachment_len(a);
        let brightest = |i: usize| {
            (0..len)
                .map(|k| f64::from(model.attachment_value(a, i, k)))
                .fold(0.0f64, f64::max)
        };
        self.with_material(latent, MaterialOptions::default(), |m| {
            let mut values = vec![0.0f32; len];
            m.attachment(a, &mut values)
                .map_err(|e| ApiError::internal(format!("albedo attachment: {e}")))?;
            let here = values.iter().map(|v| f64::from(*v)).fold(0.0f64, f64::max);
            let contributors = m
                .rows()
                .iter()
                .filter(|r| r.weight.abs() >= CONTRIBUTING_WEIGHT)
                .map(|r| brightest(r.index as usize))
                .fold(0.0f64, f64::max);
            Ok(if contributors > 0.0 {
                (here / contributors - 1.0).max(0.0)
            } else {
                0.0
            })
        })
    }

    /// `/api/render.png`: `gp-train render --model … --latent … --size S`'s PNG.
    pub fn render_png(&self, latent: &[f64], size: usize) -> Result<Vec<u8>, ApiError> {
        let view = View {
            size,
            ..Default::default()
        };
        let options = MaterialOptions {
            interpolation: Interpolation::Trilinear,
            clamp_negative: true,
            ..Default::default()
        };
        let radiance = self.with_material(latent, options, |m| {
            Ok(render_with(&view, m, EnvironmentSampling::Cosine))
        })?;
        encode_png(size, size, &tone_map(&radiance)).map_err(|e| ApiError::internal(e.to_string()))
    }

    /// `/api/bake`: the bytes `gp-train bake` writes.
    pub fn bake(&self, latent: &[f64], capacity: usize) -> Result<Vec<u8>, ApiError> {
        let options = MaterialOptions {
            capacity,
            ..Default::default()
        };
        self.with_material(latent, options, |m| {
            MerlFile::baked(m, &self.file_name)
                .map(|f| f.encode())
                .map_err(|e| ApiError::internal(e.to_string()))
        })
    }

    /// `/api/project`: `gp-train project --json`'s object for the MERL file `body`, named `name`.
    pub fn project(&self, name: &str, body: &[u8]) -> Result<ProjectedInput, ApiError> {
        let model = self.model()?;
        let shown = Path::new(name);
        let merl = MerlFile::parse(body, shown)
            .map_err(|e| ApiError::bad_request(format!("body: {e}")))?;
        if merl.shape != model.table_shape() {
            let (s, t) = (merl.shape, model.table_shape());
            return Err(ApiError::bad_request(format!(
                "body: table is {}x{}x{} but the model's is {}x{}x{}",
                s.theta_h, s.theta_d, s.phi_d, t.theta_h, t.theta_d, t.phi_d
            )));
        }
        // The projection streams its inputs from files; the upload becomes one, removed after.
        let k = self.uploads.fetch_add(1, Ordering::Relaxed);
        let path = self.upload_dir.join(format!("upload-{k}.binary"));
        write_bytes_atomically(&path, body).map_err(|e| ApiError::internal(e.to_string()))?;
        let found = open_inputs(std::slice::from_ref(&path))
            .and_then(|set| project(&model, &set, EVALS, &Progress::hidden()));
        let _ = std::fs::remove_file(&path);
        let mut found = found.map_err(|e| ApiError::bad_request(format!("body: {e}")))?;
        let mut p = found
            .pop()
            .ok_or_else(|| ApiError::internal("projection returned nothing".into()))?;
        p.input = name.to_string();
        Ok(p)
    }

    /// `/api/lobe`.
    pub fn lobe(&self, latent: &[f64], theta_i: f64) -> Result<Lobe, ApiError> {
        let options = MaterialOptions {
            interpolation: Interpolation::Trilinear,
            ..Default::default()
        };
        self.with_material(latent, options, |m| {
            let (si, ci) = theta_i.to_radians().sin_cos();
            let wi = [-si, 0.0, ci];
            let theta_o: Vec<f64> = (-89..=89).map(f64::from).collect();
            let rgb = theta_o
                .iter()
                .map(|t| {
                    let (so, co) = t.to_radians().sin_cos();
                    gp_core::Brdf::eval_f64(m, [so, 0.0, co], wi)
                })
                .collect();
            Ok(Lobe {
                theta_i,
                theta_o,
                rgb,
            })
        })
    }
}

/// `Σ min(ρ,0)² cc / Σ ρ² cc` over (an even stride of) at most `bins` valid bins of `m`,
/// unclamped (`bin_value` is the interpolated value itself, before any clamping).
fn negative_energy_share(m: &Material<'_, EXACT_CAPACITY>, bins: usize) -> f64 {
    let model = m.model();
    let shape = model.table_shape();
    let valid = model.header().valid_bins.max(1) as usize;
    let stride = valid.div_ceil(bins).max(1);
    let (mut negative, mut total) = (0.0, 0.0);
    for b in (0..shape.bins())
        .filter(|&b| model.is_valid_bin(b))
        .step_by(stride)
    {
        let Some(rho) = m.bin_value(b) else { continue };
        let cc = cosine_weight(shape, b);
        for v in rho {
            total += v * v * cc;
            negative += v.min(0.0).powi(2) * cc;
        }
    }
    if total > 0.0 {
        negative / total
    } else {
        0.0
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The data space's kind, for the page (`space_detail` has its parameters).
pub fn space_name(space: DataSpace) -> &'static str {
    match space {
        DataSpace::Linear => "linear",
        DataSpace::Softplus { .. } => "softplus",
        DataSpace::Power { .. } => "power",
        DataSpace::Log { .. } => "log",
    }
}
