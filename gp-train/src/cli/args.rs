//! Argument types shared by several commands: the value enums and their mappings to gp-core,
//! and the parsers of directions, latent points and resolutions.

use clap::ValueEnum;
use gp_core::host::format::{Layout, Optimizer, PlacementWeight, Precision};
use gp_core::{DataSpace, Interpolation, ScaleScope, TableShape, Vec3};

use crate::error::{Error, Result};

/// `--sampling` (render's environment light).
#[derive(Clone, Copy, Debug, ValueEnum)]
#[allow(missing_docs)]
pub enum SamplingArg {
    Cosine,
    Importance,
}

impl From<SamplingArg> for crate::picture::render::EnvironmentSampling {
    fn from(s: SamplingArg) -> Self {
        match s {
            SamplingArg::Cosine => crate::picture::render::EnvironmentSampling::Cosine,
            SamplingArg::Importance => crate::picture::render::EnvironmentSampling::Importance,
        }
    }
}

/// `--interp`.
#[derive(Clone, Copy, Debug, ValueEnum)]
// Variants carry no doc comments: clap would show them in `--help`, which stays as it was.
#[allow(missing_docs)]
pub enum InterpArg {
    // Nearest bin (the MERL reference).
    Nearest,
    // Trilinear between bin centres.
    Trilinear,
}

impl From<InterpArg> for Interpolation {
    fn from(i: InterpArg) -> Self {
        match i {
            InterpArg::Nearest => Interpolation::Nearest,
            InterpArg::Trilinear => Interpolation::Trilinear,
        }
    }
}

/// `--optimizer`.
#[derive(Clone, Copy, Debug, ValueEnum)]
// Variants carry no doc comments: clap would show them in `--help`, which stays as it was.
#[allow(missing_docs)]
pub enum OptimizerArg {
    // Multi-start L-BFGS on the analytic gradient.
    Lbfgs,
    // The paper's pattern search.
    HookeJeeves,
    // Keep the PCA start.
    None,
}

impl From<OptimizerArg> for Optimizer {
    fn from(o: OptimizerArg) -> Self {
        match o {
            OptimizerArg::Lbfgs => Optimizer::Lbfgs,
            OptimizerArg::HookeJeeves => Optimizer::HookeJeeves,
            OptimizerArg::None => Optimizer::None,
        }
    }
}

/// `--placement-weight`.
#[derive(Clone, Copy, Debug, ValueEnum)]
// Variants carry no doc comments: clap would show them in `--help`, which stays as it was.
#[allow(missing_docs)]
pub enum PlacementArg {
    // The raw physical data.
    None,
    // Values weighted by √(cosθi cosθo).
    Cosine,
    // ln(1 + value).
    Log,
    // Cosine-weighted physical values, whatever the space.
    CosineLinear,
}

impl From<PlacementArg> for PlacementWeight {
    fn from(p: PlacementArg) -> Self {
        match p {
            PlacementArg::None => PlacementWeight::None,
            PlacementArg::Cosine => PlacementWeight::Cosine,
            PlacementArg::Log => PlacementWeight::Log,
            PlacementArg::CosineLinear => PlacementWeight::CosineLinear,
        }
    }
}

/// `--precision`.
#[derive(Clone, Copy, Debug, ValueEnum)]
// Variants carry no doc comments: clap would show them in `--help`, which stays as it was.
#[allow(missing_docs)]
pub enum PrecisionArg {
    // 32-bit floats.
    F32,
    // 16-bit floats with per-row power-of-two scales.
    F16,
}

impl From<PrecisionArg> for Precision {
    fn from(p: PrecisionArg) -> Self {
        match p {
            PrecisionArg::F32 => Self::F32,
            PrecisionArg::F16 => Self::F16,
        }
    }
}

/// `--layout`.
#[derive(Clone, Copy, Debug, ValueEnum)]
// Variants carry no doc comments: clap would show them in `--help`, which stays as it was.
#[allow(missing_docs)]
pub enum LayoutArg {
    // One row per material.
    RowMajor,
    // All materials of a bin together.
    BinMajor,
}

impl From<LayoutArg> for Layout {
    fn from(l: LayoutArg) -> Self {
        match l {
            LayoutArg::RowMajor => Self::RowMajor,
            LayoutArg::BinMajor => Self::BinMajor,
        }
    }
}

/// `--space`.
#[derive(Clone, Copy, Debug, ValueEnum)]
// Variants carry no doc comments: clap would show them in `--help` as a list.
#[allow(missing_docs)]
pub enum SpaceArg {
    Linear,
    Softplus,
    Power,
    Log,
}

/// `--space-scope`.
#[derive(Clone, Copy, Debug, ValueEnum)]
#[allow(missing_docs)]
pub enum ScopeArg {
    Value,
    Bin,
}

/// The data-space flags shared by `fit` and `evaluate`.
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct SpaceArgs {
    /// Data space the values are interpolated in (docs/DESIGN.md §2): linear (the paper),
    /// softplus, power or log.
    #[arg(long, value_enum, default_value = "softplus")]
    pub space: SpaceArg,
    /// softplus: τ, and log: ε, as a fraction of the median over the materials.
    #[arg(long, default_value_t = 1.0)]
    pub space_fraction: f64,
    /// power: the exponent p (y = ρ^p), in (0, 1].
    #[arg(long, default_value_t = 1.0 / 3.0)]
    pub space_exponent: f64,
    /// What the median is taken over: each value, or each bin's three channels.
    #[arg(long, value_enum, default_value = "value")]
    pub space_scope: ScopeArg,
}

impl SpaceArgs {
    /// The space these flags describe.
    pub fn space(&self) -> DataSpace {
        let scope = match self.space_scope {
            ScopeArg::Value => ScaleScope::Value,
            ScopeArg::Bin => ScaleScope::Bin,
        };
        match self.space {
            SpaceArg::Linear => DataSpace::Linear,
            SpaceArg::Softplus => DataSpace::Softplus {
                fraction: self.space_fraction,
                scope,
            },
            SpaceArg::Power => DataSpace::Power {
                exponent: self.space_exponent,
            },
            SpaceArg::Log => DataSpace::Log {
                fraction: self.space_fraction,
                scope,
            },
        }
    }
}

/// Parses `x,y,z` into a direction.
pub fn parse_vec3(text: &str) -> Result<Vec3> {
    let parts: Vec<&str> = text.split(',').collect();
    let bad = || Error::InvalidArgument(format!("{text:?}: expected three numbers x,y,z"));
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0; 3];
    for (x, p) in v.iter_mut().zip(parts) {
        *x = p.trim().parse().map_err(|_| bad())?;
    }
    Ok(v)
}

/// Parses a comma-separated latent point.
pub fn parse_latent(text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|p| {
            p.trim().parse::<f64>().map_err(|_| {
                Error::InvalidArgument(format!(
                    "--latent {text:?}: expected comma-separated numbers"
                ))
            })
        })
        .collect()
}

/// clap's parser of `--wi`/`--wo`.
pub(crate) fn vec3_arg(s: &str) -> std::result::Result<Vec3, String> {
    parse_vec3(s).map_err(|e| e.to_string())
}

/// clap's parser of `--resolution`.
pub(crate) fn resolution_arg(s: &str) -> std::result::Result<TableShape, String> {
    crate::brdf::tabulate::parse_resolution(s).map_err(|e| e.to_string())
}
