//! `gp-core`: evaluate measured BRDFs without `std` and without allocation.
//!
//! This crate is what a renderer links. It never allocates, never panics on bad input, and holds
//! no locks: every type here is `Sync` and can be shared by any number of shading threads.
//!
//! Which module to use:
//! - [`geometry`] turns a direction pair (ωi, ωo) into Rusinkiewicz half/difference angles
//!   ([`HalfDiff`]) exactly as the MERL reference reader does, and back.
//! - [`table`] is a borrowed view of a tabulated BRDF ([`MerlTable`]) with nearest-bin lookup (the
//!   reference behaviour) and trilinear lookup.
//! - [`brdf`] is the one lookup interface ([`Brdf`]) of tables, materials and closures.
//! - [`material`] makes a [`Material`] at a latent point (top-M rows, error bounds) and
//!   evaluates or bakes it; [`kernel`] computes the kriging weights; [`dense`] is the lookup
//!   kernel that blends one bin's block of all rows.
//! - [`attachment`]: per-material vectors (albedo, images, coefficients) a model carries,
//!   interpolated with a material's weights.
//! - [`lazy`] bakes a material block by block on first touch, lock-free ([`lazy::LazyBake`]).
//! - [`sampling`] draws ωi in proportion to `f cos θi` for any [`Brdf`] ([`Sampler`]), from a
//!   table in caller-provided storage, and gives its pdf.
//! - [`space`] maps values between physical units and a model's data space.
//! - [`model`] is a validated, zero-copy view of a `.gpb` model file ([`Model`]); [`format`]
//!   describes the file's bytes.
//! - [`merl`] is the MERL `.binary` byte layout (parse and encode over byte slices).
//! - `atomic` (feature `std`, off by default) writes files atomically, for the host tools.
//! - [`error`] holds the one error enum, [`Error`].
//!
//! ```
//! use gp_core::{Interpolation, MerlTable, TableShape, MERL_SCALES};
//!
//! // A 2×2×2 constant table, RGB planar: every stored value 1500 → red = 1.0 sr⁻¹.
//! let shape = TableShape::new(2, 2, 2, 3).unwrap();
//! let data = [1500.0f64; 24];
//! let table = MerlTable::new(shape, MERL_SCALES, &data).unwrap();
//! let rgb = table.eval([0.0, 0.0, 1.0], [0.3, 0.0, 0.9], Interpolation::Nearest);
//! assert!((rgb[0] - 1.0).abs() < 1e-12);
//! assert!((rgb[1] - 1.15).abs() < 1e-12);
//! // Below the horizon the BRDF is zero.
//! assert_eq!(table.eval([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], Interpolation::Nearest), [0.0; 3]);
//! ```
#![no_std]
// One audited exception, `dense::prefetch` (a cache hint); everything else is safe code.
#![deny(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
pub mod atomic;
pub mod attachment;

pub mod brdf;
pub mod dense;
pub mod error;
pub mod format;
pub mod geometry;
pub mod kernel;
pub mod lazy;
pub mod material;
pub mod merl;
pub mod model;
pub mod sampling;
pub mod space;
pub mod table;

pub use brdf::{Brdf, FnBrdf, TableBrdf};
pub use error::Error;
pub use geometry::{HalfDiff, Vec3};
pub use material::{BakedMaterial, Material, MaterialOptions};
pub use model::{LatentPoint, Model};
pub use sampling::{BrdfSample, Sampler, SamplerOptions};
pub use space::{DataSpace, ScaleScope};
pub use table::{BinIndex, Interpolation, MerlTable, Sample, TableShape, MERL_SCALES, MERL_SHAPE};
