//! Point lookups of a material: one bin's value (through the dense kernel or the kept rows), a
//! direction pair's value with the material's interpolation, and batches that prefetch ahead.

use super::{finite_or_zero, Material};
use crate::brdf::Brdf;
use crate::error::Error;
use crate::geometry::HalfDiff;
use crate::space::DataSpace;
use crate::table::{trilinear_blend, Interpolation};

/// Pairs [`Material::eval_batch`] looks ahead: enough outstanding blocks to cover a miss's
/// latency, few enough that their lines stay in L1 until they are blended.
const BATCH_AHEAD: usize = 8;

impl<const M: usize> Material<'_, M> {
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
                    for r in self.terms() {
                        s += r.coefficient
                            * self
                                .model
                                .vector_value(self.vectors, r.index as usize, c, b)
                                as f64;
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
    pub(super) fn dense_value(&self, b: usize) -> Option<[f64; 3]> {
        if self.dense.is_empty() {
            return None;
        }
        let block = self.model.bin_block(self.vectors, b)?;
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
    fn lookup(&self, hd: &HalfDiff) -> [f32; 3] {
        let shape = self.model.table_shape();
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

    /// The BRDF (linear RGB, sr⁻¹) for ωo towards the viewer and ωi towards the light, in that
    /// order, in the local frame (z = normal). Below the horizon, zero-length or non-finite
    /// directions give 0.
    pub fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3] {
        if self.options.interpolation == Interpolation::Nearest {
            return self.nearest(self.model.table_shape().nearest_offset(wi, wo));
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

    /// [`eval`](Self::eval) for many pairs, `out[k] = eval(wo[k], wi[k])` (ωo first, as in
    /// `eval`); `out.len()` must equal `wo.len()` and `wi.len()`.
    /// Same values as `eval` pair by pair; faster, since the lookups of a few pairs ahead are
    /// requested from memory while the current one is blended.
    pub fn eval_batch(
        &self,
        wo: &[[f32; 3]],
        wi: &[[f32; 3]],
        out: &mut [[f32; 3]],
    ) -> Result<(), Error> {
        if wo.len() != out.len() || wi.len() != out.len() {
            return Err(Error::LengthMismatch {
                expected: out.len(),
                actual: if wo.len() != out.len() {
                    wo.len()
                } else {
                    wi.len()
                },
            });
        }
        if self.options.interpolation != Interpolation::Nearest {
            for ((o_dir, i_dir), o) in wo.iter().zip(wi).zip(out.iter_mut()) {
                *o = self.eval(*o_dir, *i_dir);
            }
            return Ok(());
        }
        // The bins of the next AHEAD pairs are found and their lines requested before the
        // current pair is blended, so that up to AHEAD lookups' misses overlap.
        let shape = self.model.table_shape();
        let mut ahead = [None; BATCH_AHEAD];
        let request = |k: usize| {
            // `nearest_offset` is a geometric conversion and takes (ωi, ωo).
            let b = wi
                .get(k)
                .zip(wo.get(k))
                .and_then(|(i_dir, o_dir)| shape.nearest_offset(*i_dir, *o_dir));
            if let Some(b) = b {
                self.model.prefetch_bin(self.vectors, b);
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
}

impl<const M: usize> Brdf for Material<'_, M> {
    fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3] {
        Material::eval(self, wo, wi)
    }
}
