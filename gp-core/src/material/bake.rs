//! Baking a material: its values block by block, into a caller's table or a lazy bake.

use super::{finite_or_zero, BakedMaterial, Material, BAKE_BLOCK};
use crate::brdf::TableBrdf;
use crate::error::Error;
use crate::space::DataSpace;
use crate::table::MerlTable;

/// Bins a bake's sequential pass asks for ahead of the one it blends: 38 KB, several pages, at
/// N = 100 (the hardware prefetcher stops at page ends). 8 bins gave no measurable gain.
const BAKE_AHEAD: usize = 32;

impl<const M: usize> Material<'_, M> {
    /// Number of f32 values [`bake`](Self::bake) writes: bins × 3.
    pub fn baked_len(&self) -> usize {
        self.model.table_shape().values()
    }

    /// The baked values of bins `start .. start + acc.len() / 3` into `acc`, bin-interleaved
    /// (`acc[(b − start)·3 + c]`): physical, clamped at 0 and finite at valid bins, −1 (missing,
    /// as a MERL table reads it) at bins the model has no data for. Each bin's sum runs over the
    /// mean and the kept rows in the same order whatever the block, so a block of one bin gives
    /// the same bits as the same bin in any larger block. `bake` and
    /// [`LazyBake`](crate::lazy::LazyBake) both fill their tables with it.
    pub(crate) fn bake_block(&self, start: usize, acc: &mut [f64]) {
        let len = acc.len() / 3;
        let acc = &mut acc[..3 * len];
        acc.fill(0.0);
        if start
            .checked_add(len)
            .is_none_or(|end| end > self.model.table_shape().bins())
        {
            return;
        }
        if !self.dense.is_empty() {
            // Bin-major blocks are contiguous: one sequential pass, the lookups' own sums.
            for (k, group) in acc.chunks_exact_mut(3).enumerate() {
                self.model
                    .prefetch_bin(self.vectors, start + k + BAKE_AHEAD);
                if let Some(v) = self.dense_value(start + k) {
                    group.copy_from_slice(&v);
                }
            }
        } else {
            // Each kept vector (and the mean) is read sequentially within the block.
            if self.mean_coefficient != 0.0 {
                self.model
                    .accumulate_vector(self.vectors, None, self.mean_coefficient, start, acc);
            }
            for r in self.terms() {
                self.model.accumulate_vector(
                    self.vectors,
                    Some(r.index as usize),
                    r.coefficient,
                    start,
                    acc,
                );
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
        let shape = self.model.table_shape();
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
