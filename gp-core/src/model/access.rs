//! The accessors of a validated model: header fields, names, latent points, the kernel factor,
//! deviations, and the stored values of the mean and the rows.

use super::{f64_at, le, u32_at, LatentPoint, Model};
use crate::error::Error;
use crate::format::{ArrayRef, Layout, PayloadHasher, Precision};
use crate::space::DataSpace;
use crate::table::TableShape;

impl<'a> Model<'a> {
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
    pub fn table_shape(&self) -> TableShape {
        self.header.table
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

    /// Material `i`'s stored value at channel `c`, bin `b` (physical = stored ×
    /// [`row_scale`](Self::row_scale)(i)); 0 in a model without rows.
    #[inline]
    pub fn row_value(&self, i: usize, c: usize, b: usize) -> f32 {
        let index = match self.header.layout {
            Layout::RowMajor => (i * self.table_shape().bins() + b) * 3 + c,
            Layout::BinMajor => (b * self.material_count() + i) * 3 + c,
        };
        self.value(self.header.rows, index)
    }

    /// Whether the model stores its exact rows: every model but a basis model written without
    /// them.
    pub fn has_rows(&self) -> bool {
        self.header.rows.len != 0
    }

    /// Basis vectors the model stores, K (0: no basis; then materials read the rows).
    pub fn basis_len(&self) -> usize {
        self.header.basis_len as usize
    }

    /// Basis vector `k`'s stored value at channel `c`, bin `b` (in the data space: stored ×
    /// [`basis_scale`](Self::basis_scale)(k)).
    #[inline]
    pub fn basis_value(&self, k: usize, c: usize, b: usize) -> f32 {
        let index = match self.header.layout {
            Layout::RowMajor => (k * self.table_shape().bins() + b) * 3 + c,
            Layout::BinMajor => (b * self.basis_len() + k) * 3 + c,
        };
        self.value(self.header.basis, index)
    }

    /// Factor basis vector `k`'s stored values are multiplied by (1 out of range).
    pub fn basis_scale(&self, k: usize) -> f64 {
        if k >= self.basis_len() {
            return 1.0;
        }
        f64_at(self.bytes, self.header.basis_scales.offset as usize + 8 * k)
    }

    /// Component `k`'s weight on material `i`, `Uᵀ[k][i]` (0 out of range or without a
    /// basis): `c_k = Σᵢ Uᵀ[k][i] wᵢ`.
    pub fn basis_projection(&self, k: usize, i: usize) -> f64 {
        let n = self.material_count();
        if self.basis_len() == 0 || k >= n || i >= n {
            return 0.0;
        }
        f64_at(
            self.bytes,
            self.header.basis_projection.offset as usize + 8 * (k * n + i),
        )
    }

    /// Singular value S_k of the centred rows (0 out of range or without a basis).
    pub fn singular_value(&self, k: usize) -> f64 {
        self.per_component(self.header.singular_values, k)
    }

    /// max |B_k| over the valid values of component `k`, stored or not (0 out of range or
    /// without a basis).
    pub fn component_max(&self, k: usize) -> f64 {
        self.per_component(self.header.component_max, k)
    }

    fn per_component(&self, a: ArrayRef, k: usize) -> f64 {
        if self.basis_len() == 0 || k >= self.material_count() {
            return 0.0;
        }
        f64_at(self.bytes, a.offset as usize + 8 * k)
    }
}
