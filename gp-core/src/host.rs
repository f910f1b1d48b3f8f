//! What only the trainer and the file writers need: a renderer never imports this module.
//!
//! Why one module: a renderer's path is the crate root, and everything here would only crowd it.
//! The `.gpb` header's types (including the training report, [`format::FitReport`], with its
//! [`format::Optimizer`] and [`format::PlacementWeight`]), the format's constants and checksums
//! are what `gp-train`'s writer and the tests that forge hostile files need; the kriging weights
//! and the forward data-space map are what the trainer computes at fit and evaluation time
//! exactly as lookups do, so they are shared from here rather than written twice. Keeping them
//! in one named place says so at every import: `use gp_core::host::…` marks host-side code.
//!
//! When to use what:
//! - [`format`]: writing or inspecting a `.gpb` file byte for byte ([`Model::header`] returns
//!   its [`format::Header`]).
//! - [`kriging_weights`] and [`nugget_bump`]: the weights a [`Material`] is made with, for a
//!   trainer's leave-one-out or a report; [`Material::from_weights`] takes weights back.
//!   [`predictive_variance`]: the GP's σ²(x), how far a point is from the data's support.
//! - [`DataSpaceExt`]: the forward map `T(ρ)` into a model's data space and the choice of its
//!   per-value scales, for a writer (lookups only map back, with [`DataSpace::to_physical`]).
//! - [`ModelExt`]: the decoded header, precision and layout, for writers and reports, and
//!   sequential reads of whole rows, for a trainer's projections.
//! - [`trilinear_blend`]: the trilinear rule every tabulated lookup uses, for a host's own
//!   tabulated sources.
//! - `write_atomically` (feature `std`): atomic file writes for the host tools.
//!
//! ```
//! use gp_core::host::format::{align_up, FORMAT_VERSION, MAGIC};
//! assert_eq!(&MAGIC, b"GPBMODEL");
//! assert_eq!(FORMAT_VERSION, 5);
//! assert_eq!(align_up(65), 128);
//! ```
//!
//! [`Model::header`]: crate::Model::header
//! [`Material`]: crate::Material
//! [`Material::new`]: crate::Material::new
//! [`Material::from_weights`]: crate::Material::from_weights
//! [`DataSpace::to_physical`]: crate::DataSpace::to_physical

/// The `.gpb` model file: its constants, header types, checksums and alignment, shared by the
/// writer (`gp-train`) and the zero-copy reader ([`Model`](crate::Model)).
///
/// docs/FORMATS.md is the one spec of `.gpb`; this module is its code.
///
/// ```
/// use gp_core::host::format::PayloadHasher;
/// // The payload checksum hashes 8-byte words; fed in pieces, it gives the same value.
/// let mut a = PayloadHasher::new();
/// a.update(b"0123456789abcdef");
/// let mut b = PayloadHasher::new();
/// b.update(b"01234");
/// b.update(b"56789abcdef");
/// assert_eq!(a.finish(), b.finish());
/// ```
pub mod format {
    pub use crate::format::*;
}

#[cfg(feature = "std")]
pub use crate::atomic::write_atomically;
pub use crate::kernel::{kriging_weights, nugget_bump, predictive_variance};
pub use crate::model::rows::ModelExt;
pub use crate::space::DataSpaceExt;
pub use crate::table::trilinear_blend;

/// Whether this build decodes f16 blocks with the F16C instructions (x86-64 built with the
/// `f16c` target feature: `RUSTFLAGS="-C target-feature=+f16c"` or `-C target-cpu=native`)
/// rather than the portable decoder; both give the same bits. Reports print it beside their
/// f16 timings.
pub const HARDWARE_F16_DECODE: bool = crate::dense::HARDWARE_F16;
