//! Validation of a model on open: every header field and every array but the large mean and rows.

use super::{f64_at, u32_at, Model};
use crate::error::Error;
use crate::format::{ArrayRef, DType, MAX_LATENT_DIM, MAX_MATERIALS, MAX_NAME_BYTES};
use crate::table::TableShape;

impl Model<'_> {
    pub(super) fn validate(&self) -> Result<(), Error> {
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
        // A basis model may leave its rows out; any other model needs them.
        if h.basis_len == 0 || h.rows.len != 0 {
            self.check_array("rows", h.rows, precision, rows)?;
        }
        self.check_basis(n, values, precision)?;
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

    /// The basis arrays: all empty without a basis; with one, K ≤ N vectors and N-long
    /// projections, singular values and maxima, every number finite (scales > 0, the rest ≥ 0
    /// where they are magnitudes).
    fn check_basis(&self, n: u64, values: u64, precision: DType) -> Result<(), Error> {
        let h = &self.header;
        let k = h.basis_len as u64;
        if k > n {
            return Err(Error::InvalidHeader { field: "basis_len" });
        }
        let arrays = [
            ("basis", h.basis, precision, k * values),
            ("basis_scales", h.basis_scales, DType::F64, k),
            ("basis_projection", h.basis_projection, DType::F64, n * n),
            ("singular_values", h.singular_values, DType::F64, n),
            ("component_max", h.component_max, DType::F64, n),
        ];
        if k == 0 {
            // Empty arrays: their offsets are not used (and not validated).
            for (array, a, _, _) in arrays {
                if a.len != 0 {
                    return Err(Error::BadArray { array });
                }
            }
            return Ok(());
        }
        // k · values ≤ N · values, which the caller checked does not overflow; N² ≤ 2³².
        for (array, a, dtype, len) in arrays {
            self.check_array(array, a, dtype, len)?;
        }
        for (array, a) in [
            ("basis_scales", h.basis_scales),
            ("basis_projection", h.basis_projection),
            ("singular_values", h.singular_values),
            ("component_max", h.component_max),
        ] {
            for i in 0..a.len {
                let v = f64_at(self.bytes, (a.offset + 8 * i) as usize);
                let ok = v.is_finite()
                    && match array {
                        "basis_scales" => v > 0.0,
                        "basis_projection" => true,
                        _ => v >= 0.0,
                    };
                if !ok {
                    return Err(Error::InvalidValue { array, index: i });
                }
            }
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
}
