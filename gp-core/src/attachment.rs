//! Attachments: per-material vectors a model carries besides its BRDFs (directional albedo,
//! pre-rendered images, basis coefficients), interpolated with a material's own kriging weights,
//! `a(x) = ā (1 − Σ wᵢ) + Σ wᵢ aᵢ`, so exact at the training points
//! (`docs/FORMATS.md` has the layout).
//!
//! Use [`Material::attachment`] for the value at a material's point: it applies the material's
//! kept rows, so a truncated material's attachments stay consistent with its BRDF, and
//! [`Material::attachment_error_bound`] bounds what the truncation changed. Outside the linear
//! data space an attachment is still interpolated linearly: it is then not the same function of
//! the interpolated BRDF (an interpolated albedo is not the albedo of the interpolated BRDF).
//!
//! ```
//! # fn demo(model: &gp_core::Model<'_>, m: &gp_core::ExactMaterial<'_>) -> Result<(), gp_core::Error> {
//! if let Some(a) = model.attachment_index("albedo") {
//!     let mut albedo = [0.0f32; 64];
//!     let len = model.attachment_len(a);
//!     if len <= albedo.len() {
//!         m.attachment(a, &mut albedo[..len])?;
//!     }
//! }
//! # Ok(()) }
//! ```

use crate::error::Error;
use crate::format::{DType, MAX_ATTACHMENTS, MAX_ATTACHMENT_NAME_BYTES};
use crate::material::Material;
use crate::model::rows::ModelExt;
use crate::model::{f64_at, le, u32_at, Model};

/// Values [`Material::attachment`] sums at once (an f64 accumulator on the stack).
const BLOCK: usize = 64;

impl<'a> Model<'a> {
    /// Validates the attachment arrays (called on open).
    pub(crate) fn check_attachments(&self) -> Result<(), Error> {
        let h = self.header();
        let count = h.attachments;
        if count > MAX_ATTACHMENTS {
            return Err(Error::InvalidHeader {
                field: "attachments",
            });
        }
        if count == 0 {
            // Empty arrays: their offsets are not used (and not validated).
            for (array, a) in [
                ("attachment_names", h.attachment_names),
                ("attachment_lens", h.attachment_lens),
                ("attachment_values", h.attachment_values),
                ("attachment_deviation_max", h.attachment_deviation_max),
            ] {
                if a.len != 0 {
                    return Err(Error::BadArray { array });
                }
            }
            return Ok(());
        }
        let n = h.materials as u64;
        let a = count as u64;
        if h.attachment_names.len > MAX_ATTACHMENT_NAME_BYTES {
            return Err(Error::BadArray {
                array: "attachment_names",
            });
        }
        self.check_array(
            "attachment_names",
            h.attachment_names,
            DType::U8,
            h.attachment_names.len,
        )?;
        self.check_array("attachment_lens", h.attachment_lens, DType::U32, a)?;
        let mut values = 0u64;
        for k in 0..count as usize {
            let len = self.attachment_len(k) as u64;
            let total = if len == 0 {
                None
            } else {
                len.checked_mul(n + 1).and_then(|t| t.checked_add(values))
            };
            values = total.ok_or(Error::InvalidValue {
                array: "attachment_lens",
                index: k as u64,
            })?;
        }
        // The values array's own place first; then whether the lengths add up to it (a mismatch
        // is the lengths' content, not the array's place).
        self.check_array(
            "attachment_values",
            h.attachment_values,
            DType::F32,
            h.attachment_values.len,
        )?;
        if values != h.attachment_values.len {
            return Err(Error::InvalidValue {
                array: "attachment_lens",
                index: a,
            });
        }
        self.check_array(
            "attachment_deviation_max",
            h.attachment_deviation_max,
            DType::F64,
            a * n,
        )?;
        for k in 0..a * n {
            let v = f64_at(
                self.bytes(),
                (h.attachment_deviation_max.offset + 8 * k) as usize,
            );
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidValue {
                    array: "attachment_deviation_max",
                    index: k,
                });
            }
        }
        // Names: `count` NUL-terminated, non-empty, UTF-8, unique, filling the array exactly.
        let blob = self.array_bytes(h.attachment_names);
        let mut start = 0usize;
        for k in 0..count as usize {
            let invalid = Error::InvalidValue {
                array: "attachment_names",
                index: k as u64,
            };
            let tail = blob.get(start..).ok_or(invalid)?;
            let nul = tail.iter().position(|&b| b == 0).ok_or(invalid)?;
            let name = &tail[..nul];
            core::str::from_utf8(name).map_err(|_| invalid)?;
            // The names before this one, each ended by its NUL: one scan of them per name.
            let mut earlier = blob[..start].split(|&b| b == 0);
            if name.is_empty() || earlier.any(|e| e == name) {
                return Err(invalid);
            }
            start += nul + 1;
        }
        if start != blob.len() {
            return Err(Error::InvalidValue {
                array: "attachment_names",
                index: count as u64,
            });
        }
        Ok(())
    }

    /// Number of attachments.
    pub fn attachment_count(&self) -> usize {
        self.header().attachments as usize
    }

    /// Attachment `a`'s name including its terminating NUL (for C callers); None out of range.
    pub fn attachment_name_with_nul(&self, a: usize) -> Option<&'a [u8]> {
        if a >= self.attachment_count() {
            return None;
        }
        let mut tail = self.array_bytes(self.header().attachment_names);
        for _ in 0..a {
            let nul = tail.iter().position(|&b| b == 0)?;
            tail = &tail[nul + 1..];
        }
        let nul = tail.iter().position(|&b| b == 0)?;
        Some(&tail[..=nul])
    }

    /// Attachment `a`'s name; None out of range.
    pub fn attachment_name(&self, a: usize) -> Option<&'a str> {
        let bytes = self.attachment_name_with_nul(a)?;
        core::str::from_utf8(&bytes[..bytes.len() - 1]).ok()
    }

    /// The index of the attachment called `name`.
    pub fn attachment_index(&self, name: &str) -> Option<usize> {
        (0..self.attachment_count()).find(|&a| self.attachment_name(a) == Some(name))
    }

    /// Attachment `a`'s length K (0 out of range).
    pub fn attachment_len(&self, a: usize) -> usize {
        if a >= self.attachment_count() {
            return 0;
        }
        u32_at(
            self.bytes(),
            self.header().attachment_lens.offset as usize + 4 * a,
        ) as usize
    }

    /// Element offset of attachment `a`'s first value in the values array.
    fn attachment_start(&self, a: usize) -> usize {
        let rows = self.material_count() + 1;
        (0..a).map(|k| rows * self.attachment_len(k)).sum()
    }

    /// Value `k` of attachment `a` for material `i` (`i = N`: the mean ā); 0 out of range.
    pub fn attachment_value(&self, a: usize, i: usize, k: usize) -> f32 {
        let len = self.attachment_len(a);
        if i > self.material_count() || k >= len {
            return 0.0;
        }
        let index = self.attachment_start(a) + i * len + k;
        f32::from_le_bytes(le::<4>(
            self.bytes(),
            self.header().attachment_values.offset as usize + 4 * index,
        ))
    }

    /// max over k of |aᵢ − ā| of attachment `a` for material `i` (0 out of range).
    pub fn attachment_deviation_max(&self, a: usize, i: usize) -> f64 {
        let n = self.material_count();
        if a >= self.attachment_count() || i >= n {
            return 0.0;
        }
        f64_at(
            self.bytes(),
            self.header().attachment_deviation_max.offset as usize + 8 * (a * n + i),
        )
    }
}

impl<const M: usize> Material<'_, M> {
    /// Attachment `a` at this material's point into `out` (exactly its length K): the kept
    /// rows with their weights and the mean with the rest, summed in f64. Values that are not
    /// finite (a payload corrupted after writing) come out as 0.
    pub fn attachment(&self, a: usize, out: &mut [f32]) -> Result<(), Error> {
        let model = self.model();
        let count = model.attachment_count();
        if a >= count {
            return Err(Error::NoSuchAttachment {
                index: a.min(u32::MAX as usize) as u32,
                count: count as u32,
            });
        }
        let len = model.attachment_len(a);
        if out.len() != len {
            return Err(Error::LengthMismatch {
                expected: len,
                actual: out.len(),
            });
        }
        let n = model.material_count();
        let base = model.header().attachment_values.offset as usize + 4 * model.attachment_start(a);
        let value = |i: usize, k: usize| -> f64 {
            f32::from_le_bytes(le::<4>(model.bytes(), base + 4 * (i * len + k))) as f64
        };
        for (b, chunk) in out.chunks_mut(BLOCK).enumerate() {
            let k0 = b * BLOCK;
            let mut acc = [0.0f64; BLOCK];
            for (k, v) in acc.iter_mut().enumerate().take(chunk.len()) {
                *v = self.mean_weight() * value(n, k0 + k);
            }
            for r in self.rows() {
                for (k, v) in acc.iter_mut().enumerate().take(chunk.len()) {
                    *v += r.weight * value(r.index as usize, k0 + k);
                }
            }
            for (o, v) in chunk.iter_mut().zip(acc) {
                let f = v as f32;
                *o = if f.is_finite() { f } else { 0.0 };
            }
        }
        Ok(())
    }

    /// Bound on |ã − a| at any value of attachment `a` from the rows this material dropped:
    /// Σ_dropped |wᵢ| · max over k of |aᵢ − ā| ≤ the dropped rows' Σ |wᵢ| × the largest deviation
    /// of any material (what is returned; 0 when no row was dropped). Attachments read the
    /// rows' weights whether lookups read the rows or a basis.
    pub fn attachment_error_bound(&self, a: usize) -> f64 {
        let model = self.model();
        if self.rows_dropped_mass() == 0.0 {
            return 0.0;
        }
        let largest = (0..model.material_count())
            .map(|i| model.attachment_deviation_max(a, i))
            .fold(0.0, f64::max);
        self.rows_dropped_mass() * largest
    }
}
