//! [`Material`]: one point of the material manifold, ready for lookups (docs/DESIGN.md §5).
//!
//! [`Material`]'s documentation has the details and the examples.

use heapless::Vec;

use crate::brdf::TableBrdf;
use crate::model::rows::Vectors;
use crate::model::Model;

mod bake;
mod lookup;
mod new;
mod options;

pub use options::MaterialOptions;

/// A capacity that keeps every row of any model with up to 256 materials: the default of the
/// C API and of `gp-train`'s renders and bakes. Chosen from `gp-train bench` (docs/PERFORMANCE.md
/// has the figures): between materials the kriging weights are spread over many rows, so
/// truncation costs far more accuracy than keeping every row costs time.
pub const EXACT_CAPACITY: usize = 256;

/// Largest N that [`Material::new`] handles with its own stack scratch (16 KiB); larger models
/// need [`Material::new_with_scratch`].
pub const STACK_SCRATCH: usize = 2048;

/// A material that keeps every row of any model with up to [`EXACT_CAPACITY`] materials: exact,
/// and the type to start with.
pub type ExactMaterial<'a> = Material<'a, EXACT_CAPACITY>;

/// Bins a bake computes at once (and a lazy bake fills on first touch).
pub(crate) const BAKE_BLOCK: usize = 256;

/// `v` as f32, or 0 when that is not finite. Valid models never produce such values; a model
/// whose payload was corrupted after it was written (which [`Model::verify_payload`] detects, and
/// `Model::from_bytes` does not read) can, and a NaN or ∞ would poison a renderer's sums.
#[inline]
fn finite_or_zero(v: f64) -> f32 {
    let f = v as f32;
    if f.is_finite() {
        f
    } else {
        0.0
    }
}

/// One kept row: material index and its kriging weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightedRow {
    /// Material (row) index in the model.
    pub index: u32,
    /// Its kriging weight wᵢ.
    pub weight: f64,
    /// wᵢ times the row's storage scale: what a lookup multiplies stored values by.
    pub coefficient: f64,
}

/// A material at a latent point, holding at most `M` weighted rows of the model.
///
/// One point of the material manifold, ready for lookups (docs/DESIGN.md §5).
///
/// A scene uses a few latent points. For each, make a `Material` once: the kriging weights are
/// computed in f64 from the model's Cholesky factor, then only the rows whose |wᵢ| matter are
/// kept: at most `capacity` (≤ the const generic `M`) rows, and none with |wᵢ| ≤ `threshold`.
/// The weight mass that was dropped and the error bounds it implies are reported. Lookups then
/// cost O(kept rows), read only those rows of the model, and never allocate.
///
/// When to use what:
/// - [`Material::eval`] for point queries (shaders, CPU callbacks); `Material` is `Sync`, so any
///   number of threads can share one.
/// - [`Material::bake`] into a caller's buffer, then [`Brdf::eval`](crate::Brdf::eval) on the
///   [`BakedMaterial`], for heavy use: a baked lookup costs the same as a plain MERL table
///   lookup.
///
/// [`ExactMaterial`] keeps every row of any model with up to [`EXACT_CAPACITY`] materials, so it
/// is exact; a smaller `M` (or [`MaterialOptions::capacity`]) truncates, and the bounds say what
/// that cost.
///
/// ```no_run
/// use gp_core::{ExactMaterial, MaterialOptions, Model};
/// # fn demo(bytes: &[u8]) -> Result<(), gp_core::Error> {
/// let model = Model::from_bytes(bytes)?;
/// let m = ExactMaterial::new(&model, &[0.1, -0.4], MaterialOptions::default())?;
/// assert_eq!(m.error_bound_max(), 0.0); // nothing dropped
/// let rgb = m.eval([0.2, -0.1, 0.97], [0.0, 0.3, 0.95]); // (ωo, ωi)
/// # let _ = rgb; Ok(()) }
/// ```
#[derive(Clone, Debug)]
pub struct Material<'a, const M: usize> {
    model: Model<'a>,
    /// The kept rows with their kriging weights: what attachments read, and lookups too unless
    /// the material reads the model's basis.
    rows: Vec<WeightedRow, M>,
    /// What lookups read: the rows, or the basis vectors.
    vectors: Vectors,
    /// The kept basis components (index k, coefficient c_k); empty when lookups read the rows.
    components: Vec<WeightedRow, M>,
    /// Per value of a bin's block, the vector's coefficient (0 for dropped vectors), for the
    /// dense kernel; empty when lookups gather the kept vectors instead.
    dense: Vec<[f32; 3], M>,
    mean_weight: f64,
    mean_coefficient: f64,
    dropped_mass: f64,
    rows_dropped_mass: f64,
    error_bound_max: f64,
    error_bound_rms: f64,
    options: MaterialOptions,
}

impl<'a, const M: usize> Material<'a, M> {
    /// The kept rows, by decreasing |wᵢ|: the training materials' kriging weights (which
    /// attachments apply, whatever the lookups read).
    pub fn rows(&self) -> &[WeightedRow] {
        &self.rows
    }

    /// The basis components lookups read, by decreasing |c_k| (`index` is k, `weight` is
    /// c_k): empty unless the material reads the model's basis ([`Self::uses_basis`]).
    pub fn components(&self) -> &[WeightedRow] {
        &self.components
    }

    /// Whether lookups read the model's basis vectors (a model with a basis, unless
    /// [`MaterialOptions::use_rows`]) rather than its rows.
    pub fn uses_basis(&self) -> bool {
        self.vectors == Vectors::Basis
    }

    /// Σ |wᵢ| over the dropped rows, whatever lookups read (the attachments' bound).
    pub(crate) fn rows_dropped_mass(&self) -> f64 {
        self.rows_dropped_mass
    }

    /// The terms lookups read: the kept rows, or the kept basis components.
    pub(crate) fn terms(&self) -> &[WeightedRow] {
        match self.vectors {
            Vectors::Rows => &self.rows,
            Vectors::Basis => &self.components,
        }
    }

    /// Whether lookups blend each bin's whole block with the dense kernel:
    /// in a bin-major model with N ≤ `M` (K ≤ `M` basis vectors), when at least a quarter of
    /// them are kept. Otherwise they gather the kept vectors one by one.
    pub fn uses_dense_kernel(&self) -> bool {
        !self.dense.is_empty()
    }

    /// Weight on the mean material: 1 − Σ kept wᵢ (attachments; a basis material's lookups
    /// give the mean weight 1, since the basis vectors are centred).
    pub fn mean_weight(&self) -> f64 {
        self.mean_weight
    }

    /// Σ |wᵢ| over the dropped rows; for a material reading a basis, Σ |c_k| over the
    /// components it does not read (the K stored ones it dropped and the N − K not stored).
    pub fn dropped_mass(&self) -> f64 {
        self.dropped_mass
    }

    /// Bound on |m̃ − m| at any valid value, in the model's data space (sr⁻¹ in the linear
    /// and the softplus space, whose map back shrinks differences): Σ_dropped |wᵢ| · max |Zcᵢ|
    /// over dropped rows, or Σ |c_k| · max |B_k| over the components not read. The storage
    /// precision's rounding of what is read comes on top.
    pub fn error_bound_max(&self) -> f64 {
        self.error_bound_max
    }

    /// Bound on the RMS of m̃ − m over all valid values, in the data space as
    /// [`error_bound_max`](Self::error_bound_max): Σ_dropped |wᵢ| ‖Zcᵢ‖₂ / √D over dropped
    /// rows; for a basis material the RMS itself, √(Σ c_k² S_k²) / √D over the components not
    /// read (the components are orthogonal).
    pub fn error_bound_rms(&self) -> f64 {
        self.error_bound_rms
    }

    /// The options it was made with.
    pub fn options(&self) -> MaterialOptions {
        self.options
    }

    /// The model it reads.
    pub fn model(&self) -> &Model<'a> {
        &self.model
    }
}

/// A material baked into a plain f32 table of physical values (unit channel scales): lookups
/// cost what a MERL table lookup costs. Make one with [`Material::bake`], or with
/// [`TableBrdf::new`] over any physical-unit table; evaluate it through [`Brdf`](crate::Brdf).
pub type BakedMaterial<'b> = TableBrdf<'b, f32>;
