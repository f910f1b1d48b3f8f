//! [`Model`]: a validated, zero-copy view of a `.gpb` model file ([`crate::format`]).
//!
//! Hand it the file's bytes however they are held — memory-mapped, `include_bytes!`, read into a
//! buffer, in flash — and it validates the whole structure (preamble, header checksum, every
//! header field, every array's type, length, alignment and bounds, names, latent points, the
//! kernel factor and the valid-bin mask) without copying the payload and without allocating.
//! The large mean and row arrays are *not* scanned on open, so memory-mapped rows that a scene
//! never uses are never paged in; [`Model::verify_payload`] checks them against the payload
//! checksum when wanted. A corrupt or hostile file gives an [`Error`], never a panic.
//!
//! ```
//! # fn demo(bytes: &[u8]) -> Result<(), gp_core::Error> {
//! let model = gp_core::Model::from_bytes(bytes)?;
//! for i in 0..model.material_count() {
//!     let _name = model.material_name(i).unwrap_or("?");
//! }
//! # Ok(()) }
//! ```

use crate::dense::Block;
use crate::error::Error;
use crate::format::{
    align_up, header_checksum, ArrayRef, DType, Header, Layout, PayloadHasher, Precision,
    FORMAT_VERSION, MAGIC, MAX_HEADER_BYTES, MAX_LATENT_DIM, MAX_MATERIALS, MAX_NAME_BYTES,
    PREAMBLE_BYTES,
};
use crate::space::DataSpace;
use crate::table::TableShape;

/// A latent point held by value, without allocation (at most `MAX_LATENT_DIM` coordinates).
pub type LatentPoint = heapless::Vec<f64, { MAX_LATENT_DIM as usize }>;

/// A validated model over borrowed bytes. Cheap to copy; `Sync`.
#[derive(Clone, Copy, Debug)]
pub struct Model<'a> {
    bytes: &'a [u8],
    header: Header,
    payload_start: u64,
}

/// `N` bytes at `offset`, or zeros if out of range (never the case after validation; this keeps
/// the accessors free of panics).
#[inline(always)]
pub(crate) fn le<const N: usize>(bytes: &[u8], offset: usize) -> [u8; N] {
    match bytes.get(offset..offset.wrapping_add(N)) {
        Some(s) => {
            let mut out = [0u8; N];
            out.copy_from_slice(s);
            out
        }
        None => [0u8; N],
    }
}

pub(crate) fn u32_at(bytes: &[u8], offset: usize) -> u32 {
    u32::from_le_bytes(le::<4>(bytes, offset))
}

pub(crate) fn f64_at(bytes: &[u8], offset: usize) -> f64 {
    f64::from_le_bytes(le::<8>(bytes, offset))
}

impl<'a> Model<'a> {
    /// Validates `bytes` as a model and returns a view of it.
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, Error> {
        let len = bytes.len() as u64;
        if bytes.len() < PREAMBLE_BYTES {
            return Err(Error::Truncated {
                needed: PREAMBLE_BYTES as u64,
                len,
            });
        }
        if le::<8>(bytes, 0) != MAGIC {
            return Err(Error::BadMagic);
        }
        let version = u32_at(bytes, 8);
        if version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let header_len = u32_at(bytes, 12);
        if header_len as usize > MAX_HEADER_BYTES {
            return Err(Error::HeaderTooLarge { len: header_len });
        }
        let header_end = PREAMBLE_BYTES + header_len as usize;
        let header_bytes = bytes
            .get(PREAMBLE_BYTES..header_end)
            .ok_or(Error::Truncated {
                needed: header_end as u64,
                len,
            })?;
        if header_checksum(&le::<PREAMBLE_BYTES>(bytes, 0), header_bytes)
            != u64::from_le_bytes(le::<8>(bytes, 16))
        {
            return Err(Error::HeaderChecksum);
        }
        let (header, rest) =
            postcard::take_from_bytes::<Header>(header_bytes).map_err(|_| Error::HeaderDecode)?;
        if !rest.is_empty() {
            return Err(Error::HeaderDecode);
        }
        let payload_start = align_up(header_end as u64);
        // The padding up to the payload is zero, so that every byte before the payload is checked.
        let padding = bytes
            .get(header_end..payload_start as usize)
            .ok_or(Error::Truncated {
                needed: payload_start,
                len,
            })?;
        if padding.iter().any(|&b| b != 0) {
            return Err(Error::HeaderDecode);
        }
        let model = Model {
            bytes,
            header,
            payload_start,
        };
        model.validate()?;
        Ok(model)
    }

    fn validate(&self) -> Result<(), Error> {
        let h = &self.header;
        let bad = |field| Err(Error::InvalidHeader { field });
        if h.latent_dim == 0 || h.latent_dim > MAX_LATENT_DIM {
            return bad("latent_dim");
        }
        if h.materials == 0 || h.materials > MAX_MATERIALS {
            return bad("materials");
        }
        let t = h.table;
        let shape = TableShape::new(t.theta_h, t.theta_d, t.phi_d, t.channels)
            .map_err(|_| Error::InvalidHeader { field: "table" })?;
        if shape.channels != 3 {
            return bad("table");
        }
        if !h.scales.iter().all(|s| s.is_finite() && *s > 0.0) {
            return bad("scales");
        }
        if !(h.nugget.is_finite() && h.nugget > 0.0 && h.nugget <= 1.0) {
            return bad("nugget");
        }
        if !(h.fit.jitter.is_finite() && h.fit.jitter >= 0.0 && h.fit.jitter <= 1.0) {
            return bad("fit.jitter");
        }
        if h.valid_bins > shape.bins() as u64 {
            return bad("valid_bins");
        }
        let n = h.materials as u64;
        let d = h.latent_dim as u64;
        let bins = shape.bins() as u64;
        let values = bins
            .checked_mul(3)
            .ok_or(Error::InvalidHeader { field: "table" })?;
        let rows = values
            .checked_mul(n)
            .ok_or(Error::InvalidHeader { field: "table" })?;
        let precision = h.precision.dtype();
        if h.names.len > MAX_NAME_BYTES {
            return Err(Error::BadArray { array: "names" });
        }
        self.check_array("names", h.names, DType::U8, h.names.len)?;
        self.check_array("name_offsets", h.name_offsets, DType::U32, n)?;
        self.check_array("latent", h.latent, DType::F64, n * d)?;
        self.check_array("factor", h.factor, DType::F64, n * n)?;
        self.check_array("valid", h.valid, DType::U8, bins.div_ceil(8))?;
        self.check_array("mean", h.mean, precision, values)?;
        self.check_array("rows", h.rows, precision, rows)?;
        self.check_array("deviation_norms", h.deviation_norms, DType::F64, n)?;
        self.check_array("deviation_max", h.deviation_max, DType::F64, n)?;
        self.check_array("row_scales", h.row_scales, DType::F64, n + 1)?;
        if !h.space.is_valid() {
            return bad("space");
        }
        let scales = if h.space.has_scales() { values } else { 0 };
        if scales > 0 || h.space_scales.len > 0 {
            self.check_array("space_scales", h.space_scales, DType::F32, scales)?;
        }
        for (array, a, len) in [
            ("deviation_norms", h.deviation_norms, n),
            ("deviation_max", h.deviation_max, n),
            ("row_scales", h.row_scales, n + 1),
        ] {
            for i in 0..len {
                let v = f64_at(self.bytes, (a.offset + 8 * i) as usize);
                let ok = v.is_finite()
                    && if array == "row_scales" {
                        v > 0.0
                    } else {
                        v >= 0.0
                    };
                if !ok {
                    return Err(Error::InvalidValue { array, index: i });
                }
            }
        }
        self.check_names()?;
        self.check_attachments()?;
        for k in 0..n * d {
            if !f64_at(self.bytes, (h.latent.offset + 8 * k) as usize).is_finite() {
                return Err(Error::InvalidValue {
                    array: "latent",
                    index: k,
                });
            }
        }
        for i in 0..n {
            for j in 0..n {
                let v = self.factor(i as usize, j as usize);
                let ok = if j > i {
                    v == 0.0
                } else if j == i {
                    v.is_finite() && v > 0.0
                } else {
                    v.is_finite()
                };
                if !ok {
                    return Err(Error::InvalidValue {
                        array: "factor",
                        index: i * n + j,
                    });
                }
            }
        }
        let mask = self.array_bytes(h.valid);
        let mut count = 0u64;
        for (k, byte) in mask.iter().enumerate() {
            let used = (bins - 8 * k as u64).min(8) as u32;
            if used < 8 && (byte >> used) != 0 {
                return Err(Error::InvalidValue {
                    array: "valid",
                    index: k as u64,
                });
            }
            count += byte.count_ones() as u64;
        }
        if count != h.valid_bins {
            return Err(Error::InvalidHeader {
                field: "valid_bins",
            });
        }
        Ok(())
    }

    pub(crate) fn check_array(
        &self,
        array: &'static str,
        a: ArrayRef,
        dtype: DType,
        len: u64,
    ) -> Result<(), Error> {
        let fail = Err(Error::BadArray { array });
        if a.dtype != dtype || a.len != len || a.offset % 64 != 0 || a.offset < self.payload_start {
            return fail;
        }
        let end = a
            .len
            .checked_mul(dtype.size() as u64)
            .and_then(|b| b.checked_add(a.offset));
        match end {
            Some(end) if end <= self.bytes.len() as u64 => Ok(()),
            Some(end) => Err(Error::Truncated {
                needed: end,
                len: self.bytes.len() as u64,
            }),
            None => fail,
        }
    }

    fn check_names(&self) -> Result<(), Error> {
        let blob = self.array_bytes(self.header.names);
        let mut expected_start = 0usize;
        for i in 0..self.header.materials as usize {
            let start =
                u32_at(self.bytes, self.header.name_offsets.offset as usize + 4 * i) as usize;
            let invalid = Error::InvalidValue {
                array: "names",
                index: i as u64,
            };
            // Names are stored back to back: each starts right after the previous NUL.
            if start != expected_start {
                return Err(invalid);
            }
            let tail = blob.get(start..).ok_or(invalid)?;
            let nul = tail.iter().position(|&b| b == 0).ok_or(invalid)?;
            core::str::from_utf8(&tail[..nul]).map_err(|_| invalid)?;
            expected_start = start + nul + 1;
        }
        if expected_start != blob.len() {
            return Err(Error::InvalidValue {
                array: "names",
                index: self.header.materials as u64,
            });
        }
        Ok(())
    }

    pub(crate) fn array_bytes(&self, a: ArrayRef) -> &'a [u8] {
        let start = a.offset as usize;
        let end = start + a.len as usize * a.dtype.size();
        self.bytes.get(start..end).unwrap_or(&[])
    }

    /// Checks every payload byte against the payload checksum (reads the whole file).
    pub fn verify_payload(&self) -> Result<(), Error> {
        let payload = self.bytes.get(self.payload_start as usize..).unwrap_or(&[]);
        let mut hasher = PayloadHasher::new();
        hasher.update(payload);
        if hasher.finish() == u64::from_le_bytes(le::<8>(self.bytes, 24)) {
            Ok(())
        } else {
            Err(Error::PayloadChecksum)
        }
    }

    /// The decoded header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The file's bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.bytes
    }

    /// Number of materials N.
    pub fn material_count(&self) -> usize {
        self.header.materials as usize
    }

    /// Latent dimension d.
    pub fn latent_dim(&self) -> usize {
        self.header.latent_dim as usize
    }

    /// Table shape of every material.
    pub fn shape(&self) -> TableShape {
        self.header.table
    }

    /// Precision of the mean and rows.
    pub fn precision(&self) -> Precision {
        self.header.precision
    }

    /// Layout of the mean and rows.
    pub fn layout(&self) -> Layout {
        self.header.layout
    }

    /// Name of material `i` (None when out of range).
    pub fn material_name(&self, i: usize) -> Option<&'a str> {
        let bytes = self.material_name_with_nul(i)?;
        core::str::from_utf8(&bytes[..bytes.len() - 1]).ok()
    }

    /// Name of material `i` including its terminating NUL (for C callers).
    pub fn material_name_with_nul(&self, i: usize) -> Option<&'a [u8]> {
        if i >= self.material_count() {
            return None;
        }
        let blob = self.array_bytes(self.header.names);
        let start = u32_at(self.bytes, self.header.name_offsets.offset as usize + 4 * i) as usize;
        let tail = blob.get(start..)?;
        let nul = tail.iter().position(|&b| b == 0)?;
        Some(&tail[..=nul])
    }

    /// Coordinate `k` of material `i`'s latent point (0 when out of range).
    pub fn latent(&self, i: usize, k: usize) -> f64 {
        if i >= self.material_count() || k >= self.latent_dim() {
            return 0.0;
        }
        f64_at(
            self.bytes,
            self.header.latent.offset as usize + 8 * (i * self.latent_dim() + k),
        )
    }

    /// Material `i`'s whole latent point (None when out of range): the point a training material
    /// sits at, to build a [`crate::Material`] there or to interpolate between materials.
    ///
    /// ```
    /// # fn demo(model: &gp_core::Model<'_>) {
    /// if let Some(x) = model.latent_point(0) {
    ///     assert_eq!(x.len(), model.latent_dim());
    /// }
    /// # }
    /// ```
    pub fn latent_point(&self, i: usize) -> Option<LatentPoint> {
        if i >= self.material_count() {
            return None;
        }
        let mut point = LatentPoint::new();
        for k in 0..self.latent_dim() {
            // Cannot fail: latent_dim ≤ MAX_LATENT_DIM was validated on open.
            point.push(self.latent(i, k)).ok()?;
        }
        Some(point)
    }

    /// Element (i, j) of the lower Cholesky factor L of K (L Lᵀ = K + (δ + jitter) I).
    pub fn factor(&self, i: usize, j: usize) -> f64 {
        let n = self.material_count();
        if i >= n || j >= n {
            return 0.0;
        }
        f64_at(
            self.bytes,
            self.header.factor.offset as usize + 8 * (i * n + j),
        )
    }

    /// ‖Zc_i‖₂: the norm of material `i`'s deviation from the mean over all valid values.
    pub fn deviation_norm(&self, i: usize) -> f64 {
        if i >= self.material_count() {
            return 0.0;
        }
        f64_at(
            self.bytes,
            self.header.deviation_norms.offset as usize + 8 * i,
        )
    }

    /// max |Zc_i|: the largest deviation of material `i` from the mean at any valid value.
    pub fn deviation_max(&self, i: usize) -> f64 {
        if i >= self.material_count() {
            return 0.0;
        }
        f64_at(
            self.bytes,
            self.header.deviation_max.offset as usize + 8 * i,
        )
    }

    /// Factor row `i`'s stored values are multiplied by; `i = N` is the mean's.
    pub fn row_scale(&self, i: usize) -> f64 {
        if i > self.material_count() {
            return 1.0;
        }
        f64_at(self.bytes, self.header.row_scales.offset as usize + 8 * i)
    }

    /// The data space the mean and rows are in.
    pub fn space(&self) -> DataSpace {
        self.header.space
    }

    /// The data space's scale of channel `c`, bin `b` (1 for spaces without scales).
    #[inline]
    pub fn space_scale(&self, c: usize, b: usize) -> f64 {
        if !self.header.space.has_scales() {
            return 1.0;
        }
        f32::from_le_bytes(le::<4>(
            self.bytes,
            self.header.space_scales.offset as usize + 4 * (b * 3 + c),
        )) as f64
    }

    /// Whether bin `b` (within-channel offset) was valid in every input.
    pub fn is_valid_bin(&self, b: usize) -> bool {
        let byte = self
            .bytes
            .get(self.header.valid.offset as usize + b / 8)
            .copied()
            .unwrap_or(0);
        (byte >> (b % 8)) & 1 == 1
    }

    #[inline(always)]
    fn value(&self, a: ArrayRef, index: usize) -> f32 {
        match self.header.precision {
            Precision::F32 => {
                f32::from_le_bytes(le::<4>(self.bytes, a.offset as usize + 4 * index))
            }
            Precision::F16 => half::f16::from_bits(u16::from_le_bytes(le::<2>(
                self.bytes,
                a.offset as usize + 2 * index,
            )))
            .to_f32(),
        }
    }

    /// The mean material's stored value at channel `c`, bin `b` (physical = stored ×
    /// [`row_scale`](Self::row_scale)(N)).
    #[inline]
    pub fn mean_value(&self, c: usize, b: usize) -> f32 {
        // Both layouts interleave the mean's channels per bin.
        self.value(self.header.mean, b * 3 + c)
    }

    /// Adds `coefficient` × row `i`'s stored values for bins `start..start + out.len() / 3` to
    /// `out` (channel-interleaved: `out[k · 3 + c]`): a sequential read for baking. `i = N` adds
    /// the mean. Out-of-range requests add nothing.
    pub fn accumulate_block(&self, i: usize, coefficient: f64, start: usize, out: &mut [f64]) {
        let n = self.material_count();
        let len = out.len() / 3;
        if i > n || start.saturating_add(len) > self.shape().bins() {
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

    /// Bin `b`'s stored values of every row, `[row · 3 + channel]` (physical = stored ×
    /// [`row_scale`](Self::row_scale)(row)), for the dense kernel ([`crate::dense`]); `None` in
    /// a row-major model or out of range.
    #[inline]
    pub fn bin_block(&self, b: usize) -> Option<Block<'a>> {
        if self.header.layout != Layout::BinMajor || b >= self.shape().bins() {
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
    pub fn prefetch_bin(&self, b: usize) {
        if b >= self.shape().bins() {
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

    /// Material `i`'s stored value at channel `c`, bin `b` (physical = stored ×
    /// [`row_scale`](Self::row_scale)(i)).
    #[inline]
    pub fn row_value(&self, i: usize, c: usize, b: usize) -> f32 {
        let index = match self.header.layout {
            Layout::RowMajor => (i * self.shape().bins() + b) * 3 + c,
            Layout::BinMajor => (b * self.material_count() + i) * 3 + c,
        };
        self.value(self.header.rows, index)
    }
}
