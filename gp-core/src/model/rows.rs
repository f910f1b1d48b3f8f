//! Block reads of the stored vectors (the rows or the basis): a bake's sequential pass, the
//! dense kernel's bin blocks and the prefetch of a lookup's cache lines.

use super::Model;
use crate::dense::Block;
use crate::format::{Header, Layout, Precision};

/// Which stored vectors a material reads: the training rows, or the basis vectors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Vectors {
    /// The N rows Zᵢ, weighted by the kriging weights.
    Rows,
    /// The K basis vectors B_k, weighted by the coefficients c_k.
    Basis,
}

impl<'a> Model<'a> {
    /// How many vectors of the kind there are: N rows (0 when the model has none), K basis
    /// vectors.
    pub(crate) fn vector_count(&self, v: Vectors) -> usize {
        match v {
            Vectors::Rows if self.has_rows() => self.material_count(),
            Vectors::Rows => 0,
            Vectors::Basis => self.basis_len(),
        }
    }

    /// Vector `i`'s stored value at channel `c`, bin `b`.
    #[inline(always)]
    pub(crate) fn vector_value(&self, v: Vectors, i: usize, c: usize, b: usize) -> f32 {
        match v {
            Vectors::Rows => self.row_value(i, c, b),
            Vectors::Basis => self.basis_value(i, c, b),
        }
    }

    /// Bin `b`'s stored values of every vector of the kind, `[vector · 3 + channel]` (scaled
    /// as [`vector_scale`](Self::vector_scale) says), for the dense kernel ([`crate::dense`]);
    /// `None` in a row-major model, without such vectors, or out of range.
    #[inline]
    pub(crate) fn bin_block(&self, v: Vectors, b: usize) -> Option<Block<'a>> {
        let count = self.vector_count(v);
        if self.header.layout != Layout::BinMajor || count == 0 || b >= self.table_shape().bins() {
            return None;
        }
        let array = match v {
            Vectors::Rows => self.header.rows,
            Vectors::Basis => self.header.basis,
        };
        let values = 3 * count;
        let size = self.header.precision.dtype().size();
        let start = array.offset as usize + b * values * size;
        let bytes = self.bytes.get(start..start + values * size)?;
        Some(match self.header.precision {
            Precision::F32 => Block::F32(bytes),
            Precision::F16 => Block::F16(bytes),
        })
    }

    /// Asks for the cache lines a lookup of bin `b` reads (its block of vectors in a bin-major
    /// model, the mean's values, the space's scales and the valid mask's byte) without waiting
    /// for them ([`crate::dense::prefetch`]); out-of-range bins ask for nothing.
    #[inline]
    pub(crate) fn prefetch_bin(&self, v: Vectors, b: usize) {
        if b >= self.table_shape().bins() {
            return;
        }
        if let Some(Block::F32(bytes) | Block::F16(bytes)) = self.bin_block(v, b) {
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

    /// Adds `coefficient` × vector `i`'s stored values (or the mean's, for `i = None`) for bins
    /// `start..start + out.len() / 3` to `out`, channel-interleaved: a sequential read in a
    /// row-major model. Out-of-range requests add nothing.
    pub(crate) fn accumulate_vector(
        &self,
        v: Vectors,
        i: Option<usize>,
        coefficient: f64,
        start: usize,
        out: &mut [f64],
    ) {
        let len = out.len() / 3;
        if i.is_some_and(|i| i >= self.vector_count(v))
            || start.saturating_add(len) > self.table_shape().bins()
        {
            return;
        }
        for (k, group) in out.chunks_exact_mut(3).enumerate() {
            for (c, x) in group.iter_mut().enumerate() {
                let stored = match i {
                    None => self.mean_value(c, start + k),
                    Some(i) => self.vector_value(v, i, c, start + k),
                };
                *x += coefficient * stored as f64;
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
    /// Out-of-range requests, and rows of a model without rows, add nothing.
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
        let row = if i == n { None } else { Some(i) };
        if i > n {
            return;
        }
        self.accumulate_vector(Vectors::Rows, row, coefficient, start, out);
    }
}
