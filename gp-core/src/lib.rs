//! `gp-core`: evaluate measured BRDFs without `std` and without allocation.
//!
//! This crate is what a renderer links. It never allocates, never panics on bad input, and holds
//! no locks: every type here is `Sync` and can be shared by any number of shading threads.
//!
//! Everything a renderer needs is at the crate root. Two public modules hold the rest:
//! [`merl`], the MERL `.binary` byte layout (parse and encode over byte slices), and [`host`],
//! what only the trainer and the file writers need (the `.gpb` header types and constants,
//! checksums, kriging weights as the trainer computes them, atomic file writes).
//!
//! Which type to use:
//! - [`Model`] is a validated, zero-copy view of a `.gpb` model file (memory-mapped,
//!   `include_bytes!`, in flash): open it once with [`Model::from_bytes`].
//! - [`Material`] is one point of the material manifold, made once per latent point, then
//!   evaluated with [`Material::eval`]`(wo, wi)` (or [`Material::eval_batch`]).
//!   [`ExactMaterial`] keeps every row of any model with up to [`EXACT_CAPACITY`] materials: the type to start with.
//!   [`MaterialOptions`] chooses truncation, interpolation and clamping; the error bounds
//!   ([`Material::error_bound_max`], [`Material::error_bound_rms`]) say what a truncation cost.
//! - [`Material::bake`] tabulates a material into a caller's buffer as a [`BakedMaterial`], whose
//!   lookups cost what a plain MERL table lookup costs; [`LazyBake`] fills that table on first
//!   touch, lock-free, over caller-provided atomics ([`lazy_values_len`], [`lazy_blocks_len`]).
//! - [`Material::attachment`] interpolates the per-material vectors a model carries (albedo,
//!   images, coefficients) with the material's own weights; [`Model::attachment_index`] finds one
//!   by name and [`Material::attachment_error_bound`] bounds what a truncation changed.
//! - [`Brdf`] is the one lookup interface of materials, tables ([`TableBrdf`]) and closures
//!   ([`FnBrdf`]); [`Sampler`] draws ωi in proportion to `f cos θi` for any of them from a table
//!   in caller storage ([`SamplerOptions::storage_len`]), and gives its pdf ([`BrdfSample`]).
//! - [`MerlTable`] is a borrowed view of a tabulated BRDF in MERL layout ([`TableShape`],
//!   [`MERL_SHAPE`], [`MERL_SCALES`]) with nearest-bin (the reference) or trilinear lookup
//!   ([`Interpolation`]).
//! - [`HalfDiff`] turns a direction pair into Rusinkiewicz half/difference angles exactly as the
//!   MERL reference reader does, and back.
//! - [`DataSpace`] is the space a model interpolates in (linear, softplus, power, log).
//! - [`Error`] is the one error type.
//!
//! Argument order: every BRDF lookup takes ωo (towards the viewer) first and ωi (towards the
//! light) second, pbrt-v4's convention: [`Brdf::eval`]`(wo, wi)`, [`Material::eval`]`(wo, wi)`,
//! [`Sampler::sample`]`(wo, u)`, [`Sampler::pdf`]`(wo, wi)`, and [`FnBrdf`] closures
//! `|wo, wi| ...`. Only the geometric conversions ([`HalfDiff::from_directions`],
//! [`HalfDiff::to_directions`], [`TableShape::nearest_offset`]) keep Rusinkiewicz's (ωi, ωo).
//!
//! ```
//! use gp_core::{Interpolation, MerlTable, TableShape, MERL_SCALES};
//!
//! // A 2×2×2 constant table, RGB planar: every stored value 1500 → red = 1.0 sr⁻¹.
//! let shape = TableShape::new(2, 2, 2, 3).unwrap();
//! let data = [1500.0f64; 24];
//! let table = MerlTable::new(shape, MERL_SCALES, &data).unwrap();
//! // Every lookup takes ωo (towards the viewer) first, then ωi (towards the light).
//! let rgb = table.eval([0.3, 0.0, 0.9], [0.0, 0.0, 1.0], Interpolation::Nearest);
//! assert!((rgb[0] - 1.0).abs() < 1e-12);
//! assert!((rgb[1] - 1.15).abs() < 1e-12);
//! // Below the horizon the BRDF is zero.
//! assert_eq!(table.eval([0.0, 0.0, 1.0], [0.0, 0.0, -1.0], Interpolation::Nearest), [0.0; 3]);
//! ```
//!
//! A material of a model, evaluated and baked:
//!
//! ```no_run
//! use gp_core::{ExactMaterial, MaterialOptions, Model};
//! # fn demo(bytes: &[u8]) -> Result<(), gp_core::Error> {
//! let model = Model::from_bytes(bytes)?;
//! let m = ExactMaterial::new(&model, &[0.1, -0.4], MaterialOptions::default())?;
//! let rgb = m.eval([0.2, -0.1, 0.97], [0.0, 0.3, 0.95]); // (ωo, ωi)
//! let mut table = vec![0.0f32; m.baked_len()];
//! let baked = m.bake(&mut table)?;
//! # let _ = (rgb, baked); Ok(()) }
//! ```
#![no_std]
// Audited exceptions, all in `dense`: the prefetch hint and the F16C half-float decode;
// everything else is safe code.
#![deny(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
mod atomic;
mod attachment;
mod brdf;
mod dense;
mod error;
mod format;
mod geometry;
pub mod host;
mod kernel;
mod lazy;
mod material;
pub mod merl;
mod model;
mod sampling;
mod space;
mod table;

pub use brdf::{Brdf, FnBrdf, TableBrdf};
pub use error::Error;
pub use geometry::{HalfDiff, Vec3};
pub use lazy::{lazy_blocks_len, lazy_values_len, LazyBake};
pub use material::{
    BakedMaterial, ExactMaterial, Material, MaterialOptions, WeightedRow, EXACT_CAPACITY,
    STACK_SCRATCH,
};
pub use model::{LatentPoint, Model};
pub use sampling::{BrdfSample, Sampler, SamplerOptions};
pub use space::{DataSpace, ScaleScope};
pub use table::{BinIndex, Interpolation, MerlTable, Sample, TableShape, MERL_SCALES, MERL_SHAPE};

/// The README's Rust quick start, compiled by `cargo test --doc` so that it stays exact.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
struct ReadmeQuickStart;
