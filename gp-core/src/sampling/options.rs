//! [`SamplerOptions`]: a sampling table's size and share of cosine samples, and where each part
//! of the table lies in its storage.

use crate::error::Error;

/// The size of a sampling table and the share of cosine samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplerOptions {
    /// θo slices (1 ..= 256).
    pub slices: u32,
    /// θh cells per slice (1 ..= 1024).
    pub theta_cells: u32,
    /// φh cells per θh row (1 ..= 1024).
    pub phi_cells: u32,
    /// Share of cosine-distributed samples, in (0, 1].
    pub cosine_fraction: f64,
}

impl Default for SamplerOptions {
    fn default() -> Self {
        SamplerOptions::DEFAULT
    }
}

impl SamplerOptions {
    /// The defaults: 32 slices × 64 × 32 cells (270 KB), at least 5 % cosine samples.
    pub const DEFAULT: SamplerOptions = SamplerOptions {
        slices: 32,
        theta_cells: 64,
        phi_cells: 32,
        cosine_fraction: 0.05,
    };

    /// The `f32` a table needs: `slices × (theta_cells × (phi_cells + 1) + 1) + theta_cells + 1`
    /// (0 when invalid).
    pub const fn storage_len(&self) -> usize {
        if !self.sizes_valid() {
            return 0;
        }
        self.edges_start() + self.theta_cells as usize + 1
    }

    /// Where the θh cells' edges lie in the storage: `1 − cos θh` at each of the
    /// `theta_cells + 1` edges, after the slices and their shares. Stored once, so that a
    /// sample and a pdf read them instead of computing six cosines, and as `1 − cos`, so that
    /// f32 keeps the solid angle of the smallest cells (7e-8 sr at the pole).
    pub(super) const fn edges_start(&self) -> usize {
        self.slices as usize * (self.slice_len() + 1)
    }

    /// The `f32` of one slice's table: `theta_cells × (phi_cells + 1)` (each θh row's marginal
    /// CDF entry, then its conditional CDF). The slices come first, then one cosine share each.
    pub(super) const fn slice_len(&self) -> usize {
        self.theta_cells as usize * (self.phi_cells as usize + 1)
    }

    /// Where slice s's table lies in the storage.
    pub(super) const fn slice_range(&self, s: usize) -> core::ops::Range<usize> {
        s * self.slice_len()..(s + 1) * self.slice_len()
    }

    /// Where slice s's cosine share lies in the storage.
    pub(super) const fn share_index(&self, s: usize) -> usize {
        self.slices as usize * self.slice_len() + s
    }

    /// Valid options and storage of `len` f32: the length the table uses.
    pub(super) fn check_storage(&self, len: usize) -> Result<usize, Error> {
        self.validate()?;
        let needed = self.storage_len();
        if len < needed {
            return Err(Error::BufferTooSmall {
                needed,
                actual: len,
            });
        }
        Ok(needed)
    }

    pub(super) const fn sizes_valid(&self) -> bool {
        self.slices >= 1
            && self.slices <= 256
            && self.theta_cells >= 1
            && self.theta_cells <= 1024
            && self.phi_cells >= 1
            && self.phi_cells <= 1024
    }

    pub(super) fn validate(&self) -> Result<(), Error> {
        if !self.sizes_valid() {
            return Err(Error::InvalidOption {
                option: "sampler cells",
            });
        }
        if !(self.cosine_fraction > 0.0 && self.cosine_fraction <= 1.0) {
            return Err(Error::InvalidOption {
                option: "cosine_fraction",
            });
        }
        Ok(())
    }
}
