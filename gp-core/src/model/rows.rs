//! Block reads of the rows: a bake's sequential pass, the dense kernel's bin blocks and the
//! prefetch of a lookup's cache lines.

use super::Model;
use crate::dense::Block;
use crate::format::{Header, Layout, Precision};

impl<'a> Model<'a> {
    /// Bin `b`'s stored values of every row, `[row · 3 + channel]` (physical = stored ×
    /// [`row_scale`](Self::row_scale)(row)), for the dense kernel ([`crate::dense`]); `None` in
    /// a row-major model or out of range.
    #[inline]
    pub(crate) fn bin_block(&self, b: usize) -> Option<Block<'a>> {
        if self.header.layout != Layout::BinMajor || b >= self.table_shape().bins() {
            return None;
        }
        let values = 3 * self.material_count();
        let size = self.header.precision.dtype().size();
        let start = self.header.rows.offset as usize + b * values * size;
        let bytes = self.bytes.get(start..start + values * size)?;
        Some(match self.header.precision {
            Precision::F32 => Block::F32(bytes),
            Precision::F16 => Block::F16(bytes),
        })
    }

    /// Asks for the cache lines a lookup of bin `b` reads (its block of rows in a bin-major
    /// model, the mean's values, the space's scales and the valid mask's byte) without waiting
    /// for them ([`crate::dense::prefetch`]); out-of-range bins ask for nothing.
    #[inline]
    pub(crate) fn prefetch_bin(&self, b: usize) {
        if b >= self.table_shape().bins() {
            return;
        }
        if let Some(Block::F32(bytes) | Block::F16(bytes)) = self.bin_block(b) {
            crate::dense::prefetch(bytes);
        }
        let size = self.header.precision.dtype().size();
        let h = &self.header;
        for (array, start, len) in [
            (h.mean, 3 * b * size, 3 * size),
            (h.valid, b / 8, 1),
            (h.space_scales, 12 * b, 12),
        ] {
            // An empty array's offset is not validated (a hostile one may be near usize::MAX).
            if array.len == 0 {
                continue;
            }
            let range = (array.offset as usize)
                .checked_add(start)
                .and_then(|s| Some(s..s.checked_add(len)?));
            if let Some(bytes) = range.and_then(|r| self.bytes.get(r)) {
                crate::dense::prefetch(bytes);
            }
        }
    }
}

/// What writers, reports and the trainer read of a [`Model`]: its header, precision and layout,
/// and whole rows for projections (a renderer's lookups and
/// bakes read rows through a [`Material`](crate::Material)).
pub trait ModelExt {
    /// The decoded header.
    fn header(&self) -> &Header;

    /// Precision of the mean and rows.
    fn precision(&self) -> Precision;

    /// Layout of the mean and rows.
    fn layout(&self) -> Layout;

    /// Adds `coefficient` × row `i`'s stored values for bins `start..start + out.len() / 3` to
    /// `out` (channel-interleaved: `out[k · 3 + c]`): a sequential read. `i = N` adds the mean.
    /// Out-of-range requests add nothing.
    fn accumulate_block(&self, i: usize, coefficient: f64, start: usize, out: &mut [f64]);
}

impl ModelExt for Model<'_> {
    fn header(&self) -> &Header {
        &self.header
    }

    fn precision(&self) -> Precision {
        self.header.precision
    }

    fn layout(&self) -> Layout {
        self.header.layout
    }

    fn accumulate_block(&self, i: usize, coefficient: f64, start: usize, out: &mut [f64]) {
        let n = self.material_count();
        let len = out.len() / 3;
        if i > n || start.saturating_add(len) > self.table_shape().bins() {
            return;
        }
        for (k, group) in out.chunks_exact_mut(3).enumerate() {
            for (c, v) in group.iter_mut().enumerate() {
                let x = if i == n {
                    self.mean_value(c, start + k)
                } else {
                    self.row_value(i, c, start + k)
                };
                *v += coefficient * x as f64;
            }
        }
    }
}
