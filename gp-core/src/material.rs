//! [`Material`]: one point of the material manifold, ready for lookups (docs/DESIGN.md §5).
//!
//! A scene uses a few latent points. For each, make a `Material` once: the kriging weights are
//! computed in f64 from the model's Cholesky factor, then only the rows whose |wᵢ| matter are
//! kept: at most `capacity` (≤ the const generic `M`) rows, and none with |wᵢ| ≤ `threshold`.
//! The weight mass that was dropped and the error bounds it implies are reported. Lookups then
//! cost O(kept rows), read only those rows of the model, and never allocate.
//!
//! When to use what:
//! - [`Material::eval`] for point queries (shaders, CPU callbacks); `Material` is `Sync`, so any
//!   number of threads can share one.
//! - [`Material::bake`] into a caller's buffer, then [`Brdf::eval`] on the [`BakedMaterial`], for heavy use: a
//!   baked lookup costs the same as a plain MERL table lookup.
//!
//! ```no_run
//! use gp_core::{material::{Material, MaterialOptions}, Model};
//! # fn demo(bytes: &[u8]) -> Result<(), gp_core::Error> {
//! let model = Model::from_bytes(bytes)?;
//! let m: Material<'_, 32> = Material::new(&model, &[0.1, -0.4], MaterialOptions::default())?;
//! let rgb = m.eval([0.0, 0.3, 0.95], [0.2, -0.1, 0.97]);
//! # let _ = rgb; Ok(()) }
//! ```

use heapless::Vec;

use crate::brdf::{Brdf, TableBrdf};
use crate::error::Error;
use crate::format::Layout;
use crate::geometry::HalfDiff;
use crate::kernel::kriging_weights;
use crate::model::Model;
use crate::space::DataSpace;
use crate::table::{trilinear_blend, Interpolation, MerlTable};

/// A capacity that keeps every row of any model with up to 256 materials: the default of the
/// C API and of `gp-train`'s renders and bakes. Chosen from `gp-train bench` (the README's
/// Performance section has the figures): between materials the kriging weights are spread over
/// many rows, so truncation costs far more accuracy than keeping every row costs time.
pub const EXACT_CAPACITY: usize = 256;

/// Largest N that [`Material::new`] handles with its own stack scratch (16 KiB); larger models
/// need [`Material::new_with_scratch`].
pub const STACK_SCRATCH: usize = 2048;

/// Bins a bake computes at once (and a lazy bake fills on first touch).
pub const BAKE_BLOCK: usize = 256;

/// Pairs [`Material::eval_batch`] looks ahead: enough outstanding blocks to cover a miss's
/// latency, few enough that their lines stay in L1 until they are blended.
const BATCH_AHEAD: usize = 8;

/// Bins a bake's sequential pass asks for ahead of the one it blends: 38 KB, several pages, at
/// N = 100 (the hardware prefetcher stops at page ends). 8 bins gave no measurable gain.
const BAKE_AHEAD: usize = 32;

/// How a material is made and evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialOptions {
    /// Most rows to keep (clamped to the const capacity `M`). The default, `usize::MAX`, keeps
    /// as many as `M` holds: exact whenever N ≤ M.
    pub capacity: usize,
    /// Rows with |wᵢ| at or below this are dropped.
    pub threshold: f64,
    /// Lookup mode.
    pub interpolation: Interpolation,
    /// Clamp negative values (possible between materials) to 0; in trilinear mode each sample
    /// is clamped before blending, as in a baked table.
    pub clamp_negative: bool,
}

impl Default for MaterialOptions {
    fn default() -> Self {
        MaterialOptions {
            capacity: usize::MAX,
            threshold: 1e-6,
            interpolation: Interpolation::Nearest,
            clamp_negative: true,
        }
    }
}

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
#[derive(Clone, Debug)]
pub struct Material<'a, const M: usize> {
    model: Model<'a>,
    rows: Vec<WeightedRow, M>,
    /// Per value of a bin's block, the row's coefficient (0 for dropped rows), for the dense
    /// kernel; empty when lookups gather the kept rows instead.
    dense: Vec<[f32; 3], M>,
    mean_weight: f64,
    mean_coefficient: f64,
    dropped_mass: f64,
    error_bound_max: f64,
    error_bound_rms: f64,
    options: MaterialOptions,
}

impl MaterialOptions {
    /// A finite threshold ≥ 0 and a capacity ≥ 1.
    fn check(&self) -> Result<(), Error> {
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return Err(Error::InvalidOption {
                option: "threshold",
            });
        }
        if self.capacity == 0 {
            return Err(Error::InvalidOption { option: "capacity" });
        }
        Ok(())
    }
}

impl<'a, const M: usize> Material<'a, M> {
    /// A material at `latent` (length = the model's latent dimension, finite).
    pub fn new(model: &Model<'a>, latent: &[f64], options: MaterialOptions) -> Result<Self, Error> {
        let mut scratch = [0.0f64; STACK_SCRATCH];
        Self::new_with_scratch(model, latent, options, &mut scratch)
    }

    /// As [`new`](Self::new), with caller-provided scratch of at least N elements.
    pub fn new_with_scratch(
        model: &Model<'a>,
        latent: &[f64],
        options: MaterialOptions,
        scratch: &mut [f64],
    ) -> Result<Self, Error> {
        options.check()?;
        kriging_weights(model, latent, scratch)?;
        let n = model.material_count();
        Self::from_weights(model, &scratch[..n], options)
    }

    /// A material from explicit weights on the model's N training materials (`weights.len()` =
    /// N, every weight finite): `μ (1 − Σ kept wᵢ) + Σ kept wᵢ Zᵢ` in the model's data space, the
    /// mean taking the rest. [`new`](Self::new) is this with the kriging weights at a latent
    /// point. Use it for materials the latent space does not name, such as a leave-one-out
    /// reconstruction or a mix a user dials in; weights far outside [0, 1] extrapolate and need
    /// not give a plausible BRDF. The options apply as in `new`.
    pub fn from_weights(
        model: &Model<'a>,
        weights: &[f64],
        options: MaterialOptions,
    ) -> Result<Self, Error> {
        options.check()?;
        let n = model.material_count();
        if weights.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                actual: weights.len(),
            });
        }
        if !weights.iter().all(|w| w.is_finite()) {
            return Err(Error::InvalidOption { option: "weights" });
        }
        let limit = options.capacity.min(M);
        // Keep the `limit` largest |wᵢ| above the threshold, sorted by decreasing |wᵢ| (ties by index).
        let mut rows: Vec<WeightedRow, M> = Vec::new();
        for (i, &w) in weights.iter().enumerate() {
            if libm::fabs(w) <= options.threshold {
                continue;
            }
            let pos = rows
                .iter()
                .position(|r| libm::fabs(r.weight) < libm::fabs(w))
                .unwrap_or(rows.len());
            if pos >= limit {
                continue;
            }
            if rows.len() == limit {
                rows.pop();
            }
            // Cannot fail: the length is below `limit` ≤ M here.
            let coefficient = w * model.row_scale(i);
            let _ = rows.insert(
                pos,
                WeightedRow {
                    index: i as u32,
                    weight: w,
                    coefficient,
                },
            );
        }
        let mut kept_sum = 0.0;
        for r in &rows {
            kept_sum += r.weight;
        }
        let (mut dropped, mut bound_max, mut bound_rms) = (0.0, 0.0, 0.0);
        for (i, &w) in weights.iter().enumerate() {
            if !rows.iter().any(|r| r.index as usize == i) {
                dropped += libm::fabs(w);
                bound_max += libm::fabs(w) * model.deviation_max(i);
                bound_rms += libm::fabs(w) * model.deviation_norm(i);
            }
        }
        let valid_values = 3.0 * model.header().valid_bins as f64;
        // Blending a whole block beats gathering the kept rows unless few are kept.
        let mut dense: Vec<[f32; 3], M> = Vec::new();
        if model.layout() == Layout::BinMajor && n <= M && 4 * rows.len() >= n {
            // Cannot fail: n ≤ M.
            let _ = dense.resize(n, [0.0; 3]);
            for r in &rows {
                dense[r.index as usize] = [r.coefficient as f32; 3];
            }
        }
        Ok(Material {
            model: *model,
            rows,
            dense,
            // m̃ = μ (1 − Σ_kept wᵢ) + Σ_kept wᵢ Zᵢ: exactly μ + Σ_kept wᵢ Zcᵢ.
            mean_weight: 1.0 - kept_sum,
            mean_coefficient: (1.0 - kept_sum) * model.row_scale(n),
            dropped_mass: dropped,
            error_bound_max: bound_max,
            error_bound_rms: if valid_values > 0.0 {
                bound_rms / libm::sqrt(valid_values)
            } else {
                0.0
            },
            options,
        })
    }

    /// The kept rows, by decreasing |wᵢ|.
    pub fn rows(&self) -> &[WeightedRow] {
        &self.rows
    }

    /// Whether lookups blend each bin's whole block with the dense kernel ([`crate::dense`]):
    /// in a bin-major model with N ≤ `M`, when at least a quarter of the rows are kept.
    /// Otherwise they gather the kept rows one by one.
    pub fn uses_dense_kernel(&self) -> bool {
        !self.dense.is_empty()
    }

    /// Weight on the mean material: 1 − Σ kept wᵢ.
    pub fn mean_weight(&self) -> f64 {
        self.mean_weight
    }

    /// Σ |wᵢ| over the dropped rows.
    pub fn dropped_mass(&self) -> f64 {
        self.dropped_mass
    }

    /// Bound on |m̃ − m| at any valid value (sr⁻¹): Σ_dropped |wᵢ| · max |Zcᵢ|.
    pub fn error_bound_max(&self) -> f64 {
        self.error_bound_max
    }

    /// Bound on the RMS of m̃ − m over all valid values (sr⁻¹): Σ_dropped |wᵢ| ‖Zcᵢ‖₂ / √D.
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

    /// Physical RGB at bin `b` (within-channel offset), `None` where the model has no data:
    /// interpolated in the model's data space and mapped back, not clamped.
    #[inline]
    pub fn bin_value(&self, b: usize) -> Option<[f64; 3]> {
        if !self.model.is_valid_bin(b) {
            return None;
        }
        // The scales are read before the sum, so that their cache miss overlaps the rows'.
        let space = self.model.space();
        let mut scales = [1.0f64; 3];
        if space != DataSpace::Linear {
            for (c, s) in scales.iter_mut().enumerate() {
                *s = self.model.space_scale(c, b);
            }
        }
        let mut rgb = [0.0f64; 3];
        match self.dense_value(b) {
            Some(v) => rgb = v,
            None => {
                for (c, v) in rgb.iter_mut().enumerate() {
                    let mut s = if self.mean_coefficient != 0.0 {
                        self.mean_coefficient * self.model.mean_value(c, b) as f64
                    } else {
                        0.0
                    };
                    for r in &self.rows {
                        s += r.coefficient * self.model.row_value(r.index as usize, c, b) as f64;
                    }
                    *v = s;
                }
            }
        }
        if space != DataSpace::Linear {
            for (c, v) in rgb.iter_mut().enumerate() {
                *v = space.to_physical(*v, scales[c]);
            }
        }
        Some(rgb)
    }

    /// Bin `b` in the data space through the dense kernel, when the material uses it.
    #[inline]
    fn dense_value(&self, b: usize) -> Option<[f64; 3]> {
        if self.dense.is_empty() {
            return None;
        }
        let block = self.model.bin_block(b)?;
        // The mean first, so that its cache miss overlaps the block's.
        let mut mean = [0.0f64; 3];
        if self.mean_coefficient != 0.0 {
            for (c, m) in mean.iter_mut().enumerate() {
                *m = self.mean_coefficient * self.model.mean_value(c, b) as f64;
            }
        }
        let rows = crate::dense::blend(block, self.dense.as_flattened());
        Some(core::array::from_fn(|c| rows[c] as f64 + mean[c]))
    }

    fn finish(&self, rgb: [f64; 3]) -> [f32; 3] {
        let mut out = [0.0f32; 3];
        for c in 0..3 {
            let v = if self.options.clamp_negative {
                rgb[c].max(0.0)
            } else {
                rgb[c]
            };
            out[c] = finite_or_zero(v);
        }
        out
    }

    /// The BRDF at angles `hd` with the material's interpolation.
    pub fn lookup(&self, hd: &HalfDiff) -> [f32; 3] {
        let shape = self.model.shape();
        let rgb = match self.options.interpolation {
            Interpolation::Nearest => self
                .bin_value(shape.bin_offset(shape.bin_of(hd)))
                .unwrap_or([0.0; 3]),
            // Samples are clamped before blending (when clamping), so that a lookup equals the
            // lookup of the baked table, whose samples are clamped.
            Interpolation::Trilinear => trilinear_blend(shape, hd, |b| match self.bin_value(b) {
                Some(v) => v.map(|x| {
                    Some(if self.options.clamp_negative {
                        x.max(0.0)
                    } else {
                        x
                    })
                }),
                None => [None; 3],
            }),
        };
        self.finish(rgb)
    }

    /// The BRDF (linear RGB, sr⁻¹) for ωi towards the light and ωo towards the viewer in the
    /// local frame (z = normal). Below the horizon, zero-length or non-finite directions give 0.
    pub fn eval(&self, wi: [f32; 3], wo: [f32; 3]) -> [f32; 3] {
        if self.options.interpolation == Interpolation::Nearest {
            return self.nearest(self.model.shape().nearest_offset(wi, wo));
        }
        let wi = [wi[0] as f64, wi[1] as f64, wi[2] as f64];
        let wo = [wo[0] as f64, wo[1] as f64, wo[2] as f64];
        match HalfDiff::from_directions(wi, wo) {
            Ok(hd) => self.lookup(&hd),
            Err(_) => [0.0; 3],
        }
    }

    /// The nearest lookup at bin offset `bin` (0 without a bin: no direction pair maps there).
    #[inline]
    fn nearest(&self, bin: Option<usize>) -> [f32; 3] {
        match bin {
            Some(b) => self.finish(self.bin_value(b).unwrap_or([0.0; 3])),
            None => [0.0; 3],
        }
    }

    /// [`eval`](Self::eval) for many pairs; `out.len()` must equal `wi.len()` and `wo.len()`.
    /// Same values as `eval` pair by pair; faster, since the lookups of a few pairs ahead are
    /// requested from memory while the current one is blended.
    pub fn eval_batch(
        &self,
        wi: &[[f32; 3]],
        wo: &[[f32; 3]],
        out: &mut [[f32; 3]],
    ) -> Result<(), Error> {
        if wi.len() != out.len() || wo.len() != out.len() {
            return Err(Error::LengthMismatch {
                expected: out.len(),
                actual: if wi.len() != out.len() {
                    wi.len()
                } else {
                    wo.len()
                },
            });
        }
        if self.options.interpolation != Interpolation::Nearest {
            for ((a, b), o) in wi.iter().zip(wo).zip(out.iter_mut()) {
                *o = self.eval(*a, *b);
            }
            return Ok(());
        }
        // The bins of the next AHEAD pairs are found and their lines requested before the
        // current pair is blended, so that up to AHEAD lookups' misses overlap.
        let shape = self.model.shape();
        let mut ahead = [None; BATCH_AHEAD];
        let request = |k: usize| {
            let b = wi
                .get(k)
                .zip(wo.get(k))
                .and_then(|(a, b)| shape.nearest_offset(*a, *b));
            if let Some(b) = b {
                self.model.prefetch_bin(b);
            }
            b
        };
        for (k, slot) in ahead.iter_mut().enumerate() {
            *slot = request(k);
        }
        for (k, o) in out.iter_mut().enumerate() {
            let bin = core::mem::replace(&mut ahead[k % BATCH_AHEAD], request(k + BATCH_AHEAD));
            *o = self.nearest(bin);
        }
        Ok(())
    }

    /// Number of f32 values [`bake`](Self::bake) writes: bins × 3.
    pub fn baked_len(&self) -> usize {
        self.model.shape().values()
    }

    /// The baked values of bins `start .. start + acc.len() / 3` into `acc`, bin-interleaved
    /// (`acc[(b − start)·3 + c]`): physical, clamped at 0 and finite at valid bins, −1 (missing,
    /// as a MERL table reads it) at bins the model has no data for. Each bin's sum runs over the
    /// mean and the kept rows in the same order whatever the block, so a block of one bin gives
    /// the same bits as the same bin in any larger block. `bake` and
    /// [`LazyBake`](crate::lazy::LazyBake) both fill their tables with it.
    pub fn bake_block(&self, start: usize, acc: &mut [f64]) {
        let len = acc.len() / 3;
        let n = self.model.material_count();
        let acc = &mut acc[..3 * len];
        acc.fill(0.0);
        if start
            .checked_add(len)
            .is_none_or(|end| end > self.model.shape().bins())
        {
            return;
        }
        if !self.dense.is_empty() {
            // Bin-major blocks are contiguous: one sequential pass, the lookups' own sums.
            for (k, group) in acc.chunks_exact_mut(3).enumerate() {
                self.model.prefetch_bin(start + k + BAKE_AHEAD);
                if let Some(v) = self.dense_value(start + k) {
                    group.copy_from_slice(&v);
                }
            }
        } else {
            // Each kept row (and the mean) is read sequentially within the block.
            if self.mean_coefficient != 0.0 {
                self.model
                    .accumulate_block(n, self.mean_coefficient, start, acc);
            }
            for r in &self.rows {
                self.model
                    .accumulate_block(r.index as usize, r.coefficient, start, acc);
            }
        }
        let space = self.model.space();
        for (k, group) in acc.chunks_exact_mut(3).enumerate() {
            let b = start + k;
            let valid = self.model.is_valid_bin(b);
            for (c, v) in group.iter_mut().enumerate() {
                if !valid {
                    *v = -1.0;
                    continue;
                }
                if space != DataSpace::Linear {
                    *v = space.to_physical(*v, self.model.space_scale(c, b));
                }
                // A MERL-layout table reads negative values as "missing", so a bake always clamps.
                *v = finite_or_zero(v.max(0.0)) as f64;
            }
        }
    }

    /// Tabulates the material into `out` (physical values, MERL channel-planar layout; bins with
    /// no data are −1, "missing"; negative values are clamped to 0 whatever `clamp_negative`
    /// says, since the layout reads them as missing) and returns a table view of it.
    pub fn bake<'b>(&self, out: &'b mut [f32]) -> Result<BakedMaterial<'b>, Error> {
        let shape = self.model.shape();
        let bins = shape.bins();
        if out.len() != 3 * bins {
            return Err(Error::BufferTooSmall {
                needed: 3 * bins,
                actual: out.len(),
            });
        }
        let mut acc = [0.0f64; 3 * BAKE_BLOCK];
        for start in (0..bins).step_by(BAKE_BLOCK) {
            let end = (start + BAKE_BLOCK).min(bins);
            let acc = &mut acc[..3 * (end - start)];
            self.bake_block(start, acc);
            for b in start..end {
                for c in 0..3 {
                    out[c * bins + b] = acc[(b - start) * 3 + c] as f32;
                }
            }
        }
        let table = MerlTable::new(shape, [1.0; 3], &*out)?;
        Ok(TableBrdf::new(table, self.options.interpolation))
    }
}

/// A material baked into a plain f32 table of physical values (unit channel scales): lookups
/// cost what a MERL table lookup costs. Make one with [`Material::bake`], or with
/// [`TableBrdf::new`] over any physical-unit table; evaluate it through [`Brdf`].
pub type BakedMaterial<'b> = TableBrdf<'b, f32>;

impl<const M: usize> Brdf for Material<'_, M> {
    fn eval(&self, wi: [f32; 3], wo: [f32; 3]) -> [f32; 3] {
        Material::eval(self, wi, wo)
    }
}
