//! The `.gpb` model file format, shared by the writer (`gp-train`) and the zero-copy reader
//! ([`Model`](crate::Model)); public as [`gp_core::host::format`](crate::host::format).
//!
//! [docs/FORMATS.md](../../docs/FORMATS.md) is the one spec of `.gpb`; this module is its code,
//! and the summary below follows it.
//!
//! ```text
//! offset  size  what
//! 0       8     magic "GPBMODEL"
//! 8       4     format version (u32 LE) — checked before anything else is parsed
//! 12      4     header length H (u32 LE, at most MAX_HEADER_BYTES)
//! 16      8     header checksum (u64 LE): FNV-1a 64 of bytes 0..16, bytes 24..32 and the header,
//!               so that every byte before the payload is checked on open
//! 24      8     payload checksum (u64 LE, [`PayloadHasher`]), checked by `Model::verify_payload`
//! 32      H     postcard-encoded [`Header`] (fixed size: no variable-length fields)
//! …             zero padding to a multiple of 64, then the arrays, each at a 64-byte-aligned
//!               offset named in the header
//! ```
//!
//! Arrays: material names (NUL-terminated UTF-8, concatenated) and their start offsets; latent
//! points (f64, N × d, row-major); the lower Cholesky factor of K (f64, N × N, row-major); the
//! valid-bin bit mask (bit b of byte b/8, LSB first); the mean material and the N data rows, in
//! physical units (sr⁻¹), f32 or f16, laid out as [`Layout`] says; per material, the norm and
//! the largest magnitude of its deviation from the mean (f64), for truncation error bounds; and,
//! for spaces that have them, the data space's scale per value (f32). Rows hold the inputs Z in
//! the model's data space (not centred), so a training material is reproduced without
//! cancellation: `m(x) = T⁻¹(μ · (1 − Σ wᵢ) + Σ wᵢ Zᵢ)`.
//!
//! Attachments (version 4): named per-material vectors (directional albedo, images, basis
//! coefficients) interpolated with a material's own weights, `a(x) = ā (1 − Σ wᵢ) + Σ wᵢ aᵢ`.
//! Their names (NUL-terminated UTF-8, back to back, unique), their lengths K (u32), their values
//! (f32; per attachment the N rows aᵢ then the mean ā, each K long, row-major) and, per
//! attachment and material, max |aᵢ − ā| (f64) for truncation bounds.
//!
//! Basis (version 5): the centred rows factored, `Zc = U S Vᵀ` (N × values, in the data space),
//! and the first K components stored as vectors `B_k = S_k V_k = Zcᵀ U_k` (`basis`, laid out as
//! the rows are, with `basis_scales` as their `row_scales`), so that a material reads
//! `m(x) = T⁻¹(μ + Σ_{k<K} c_k B_k)` with `c_k = U_kᵀ w(x)`: K × 3 values a bin instead of N × 3.
//! `basis_projection` holds Uᵀ whole (N × N, row k = U_k), `singular_values` every S_k and
//! `component_max` every max |B_k|, so that a material bounds what the components it does not
//! read would add. The exact rows are then optional: `rows` is empty in a model written without
//! them.
//!
//! Version 2 added the data space (`space`, `space_scales`); version 3 stores the log space as
//! `ln(1 + ρ/ε)` instead of `ln(ρ + ε)` (the same interpolant, exact in f32 where ρ ≪ ε);
//! version 4 added attachments, version 5 the basis. Other versions are refused with
//! [`crate::Error::UnsupportedVersion`].

use serde::{Deserialize, Serialize};

use crate::space::DataSpace;
use crate::table::TableShape;

/// File magic.
pub const MAGIC: [u8; 8] = *b"GPBMODEL";
/// The format version this crate reads and writes.
pub const FORMAT_VERSION: u32 = 5;
/// Bytes before the header.
pub const PREAMBLE_BYTES: usize = 32;
/// Alignment of every array.
pub(crate) const ALIGN: usize = 64;
/// Largest accepted header (the real one is a few hundred bytes).
pub const MAX_HEADER_BYTES: usize = 4096;
/// Largest latent dimension.
pub const MAX_LATENT_DIM: u32 = 16;
/// Largest number of materials in a model.
pub const MAX_MATERIALS: u32 = 1 << 16;
/// Largest total size of the material names.
pub(crate) const MAX_NAME_BYTES: u64 = 1 << 24;
/// Largest number of attachments in a model.
pub const MAX_ATTACHMENTS: u32 = 256;
/// Largest total size of the attachment names.
pub(crate) const MAX_ATTACHMENT_NAME_BYTES: u64 = 1 << 16;

/// Element type of an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DType {
    /// Bytes.
    U8,
    /// Little-endian u32.
    U32,
    /// Little-endian IEEE binary16.
    F16,
    /// Little-endian f32.
    F32,
    /// Little-endian f64.
    F64,
}

impl DType {
    /// Bytes per element.
    pub const fn size(self) -> usize {
        match self {
            DType::U8 => 1,
            DType::F16 => 2,
            DType::U32 | DType::F32 => 4,
            DType::F64 => 8,
        }
    }
}

/// Where an array lies in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArrayRef {
    /// Byte offset from the start of the file (a multiple of 64).
    pub offset: u64,
    /// Number of elements.
    pub len: u64,
    /// Element type.
    pub dtype: DType,
}

/// Precision of the mean and the data rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Precision {
    /// 32-bit floats: exact to ~6e-8 relative.
    #[default]
    F32,
    /// 16-bit floats: half the size, ~5e-4 relative, values up to 65504.
    F16,
}

impl Precision {
    /// The element type used for this precision.
    pub const fn dtype(self) -> DType {
        match self {
            Precision::F32 => DType::F32,
            Precision::F16 => DType::F16,
        }
    }
}

/// How the mean and the rows are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Layout {
    /// Row i, bin b, channel c at `(i · bins + b) · 3 + c`; the mean at `b · 3 + c`. A material
    /// touches only the rows it uses, and one lookup reads one 3-value group per row.
    RowMajor,
    /// Bin b, row i, channel c at `(b · N + i) · 3 + c`; the mean at `b · 3 + c`. One lookup reads
    /// one contiguous block.
    BinMajor,
}

/// The covariance function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Kernel {
    /// `exp(-|x - x'|² / 2)` plus the nugget on the diagonal.
    #[default]
    SquaredExponential,
}

/// The optimiser that placed the latent points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Optimizer {
    /// PCA initialisation only.
    #[default]
    None,
    /// Hooke–Jeeves pattern search (the paper's).
    HookeJeeves,
    /// L-BFGS on the analytic gradient.
    Lbfgs,
}

/// The data transform the latent points were optimised on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum PlacementWeight {
    /// Raw physical values.
    #[default]
    None,
    /// Values weighted by sqrt(cos θi cos θo) (G weighted by cos θi cos θo).
    Cosine,
    /// Values mapped by ln(1 + z).
    Log,
    /// Physical values weighted by sqrt(cos θi cos θo), whatever the data space: points placed
    /// as the linear space's cosine placement would, values interpolated in the model's space.
    CosineLinear,
}

/// What the fit did and reached.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct FitReport {
    /// GP log-likelihood of the raw data at the final latent points (docs/DESIGN.md §2).
    pub log_likelihood: f64,
    /// Log-likelihood at the PCA initialisation (raw data).
    pub initial_log_likelihood: f64,
    /// Log-likelihood of the placement data (equals `log_likelihood` for `PlacementWeight::None`).
    pub placement_log_likelihood: f64,
    /// The optimiser.
    pub optimizer: Optimizer,
    /// The placement transform.
    pub placement_weight: PlacementWeight,
    /// Likelihood evaluations the optimiser made.
    pub evaluations: u32,
    /// Condition number of K (2-norm, from its eigenvalues).
    pub cond_k: f64,
    /// Extra diagonal added beyond the nugget because Cholesky failed (0 when none was needed).
    pub jitter: f64,
    /// The seed.
    pub seed: u64,
}

/// The model header. Fixed size, so that it decodes without allocation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Latent dimension d.
    pub latent_dim: u32,
    /// Number of materials N.
    pub materials: u32,
    /// Table shape of every material.
    pub table: TableShape,
    /// Channel scales of the source files (values in the model are already physical).
    pub scales: [f64; 3],
    /// Covariance function.
    pub kernel: Kernel,
    /// Nugget δ.
    pub nugget: f64,
    /// Precision of mean and rows.
    pub precision: Precision,
    /// Layout of mean and rows.
    pub layout: Layout,
    /// Bins valid in every input.
    pub valid_bins: u64,
    /// The fit.
    pub fit: FitReport,
    /// Names, NUL-terminated UTF-8 (U8).
    pub names: ArrayRef,
    /// Start of each name in `names` (U32, N).
    pub name_offsets: ArrayRef,
    /// Latent points (F64, N × d).
    pub latent: ArrayRef,
    /// Lower Cholesky factor of K + (δ + jitter) I (F64, N × N).
    pub factor: ArrayRef,
    /// Valid-bin mask (U8, ceil(bins / 8)).
    pub valid: ArrayRef,
    /// Mean material (F32/F16, bins × 3).
    pub mean: ArrayRef,
    /// Data rows (F32/F16, N × bins × 3); empty in a basis model written without its rows.
    pub rows: ArrayRef,
    /// ‖Zc_i‖₂ over all valid values, per material (F64, N): bounds a truncation's RMS error.
    pub deviation_norms: ArrayRef,
    /// max |Zc_i| over all valid values, per material (F64, N): bounds its pointwise error.
    pub deviation_max: ArrayRef,
    /// Power-of-two factor each stored row is multiplied by on reading (F64, N + 1; the last is
    /// the mean's). 1 for f32; for f16 chosen so that no stored value exceeds 32768, which keeps
    /// f16's relative precision whatever the data's range.
    pub row_scales: ArrayRef,
    /// The space the mean and rows are in (format version 2).
    pub space: DataSpace,
    /// The space's scale per value (F32, bins × 3, channel-interleaved; empty when the space
    /// has none).
    pub space_scales: ArrayRef,
    /// Number of attachments A (format version 4).
    pub attachments: u32,
    /// Attachment names, NUL-terminated UTF-8, back to back (U8).
    pub attachment_names: ArrayRef,
    /// Each attachment's length K (U32, A; every K ≥ 1).
    pub attachment_lens: ArrayRef,
    /// Attachment values (F32, Σ (N + 1) · K): per attachment, rows a₀ … a_{N−1} then ā.
    pub attachment_values: ArrayRef,
    /// max |aᵢ − ā| per attachment and material (F64, A × N).
    pub attachment_deviation_max: ArrayRef,
    /// Basis vectors stored, K (format version 5; 0: the model has no basis, and its rows).
    pub basis_len: u32,
    /// Basis vectors `B_k = Zcᵀ U_k` (F32/F16, K × bins × 3, in `layout` with K in place of N).
    pub basis: ArrayRef,
    /// Power-of-two factor each stored basis vector is multiplied by on reading (F64, K), as
    /// `row_scales` for the rows.
    pub basis_scales: ArrayRef,
    /// Uᵀ (F64, N × N, row-major): row k holds component k's weight on each material, so that
    /// `c_k = Σᵢ Uᵀ[k][i] wᵢ`. Empty without a basis.
    pub basis_projection: ArrayRef,
    /// The singular values S_k of Zc, decreasing (F64, N). Empty without a basis.
    pub singular_values: ArrayRef,
    /// max |B_k| over the valid values, for every component k < N, stored or not (F64, N).
    /// Empty without a basis.
    pub component_max: ArrayRef,
}

/// FNV-1a, 64-bit: a small, fully specified hash for corruption checks (not for security).
pub(crate) const fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a64_continue(0xcbf2_9ce4_8422_2325, bytes)
}

/// FNV-1a continued from a previous state (hash a stream in pieces).
pub(crate) const fn fnv1a64_continue(mut state: u64, bytes: &[u8]) -> u64 {
    let mut i = 0;
    while i < bytes.len() {
        state ^= bytes[i] as u64;
        state = state.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    state
}

/// The payload checksum: FNV-1a 64 over the payload taken as little-endian u64 words (state ^=
/// word; state *= prime), then any tail bytes one at a time: word-wise, because a payload is
/// gigabytes of rows. Feed it in pieces of any size.
#[derive(Clone, Copy, Debug)]
pub struct PayloadHasher {
    state: u64,
    pending: [u8; 8],
    pending_len: usize,
}

const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

impl Default for PayloadHasher {
    fn default() -> Self {
        PayloadHasher {
            state: 0xcbf2_9ce4_8422_2325,
            pending: [0; 8],
            pending_len: 0,
        }
    }
}

impl PayloadHasher {
    /// A fresh hasher.
    pub fn new() -> Self {
        Self::default()
    }

    fn word(&mut self, w: [u8; 8]) {
        self.state ^= u64::from_le_bytes(w);
        self.state = self.state.wrapping_mul(FNV_PRIME);
    }

    /// Hashes more bytes.
    pub fn update(&mut self, mut bytes: &[u8]) {
        if self.pending_len > 0 {
            let take = (8 - self.pending_len).min(bytes.len());
            self.pending[self.pending_len..self.pending_len + take].copy_from_slice(&bytes[..take]);
            self.pending_len += take;
            bytes = &bytes[take..];
            if self.pending_len < 8 {
                return;
            }
            self.word(self.pending);
            self.pending_len = 0;
        }
        let mut words = bytes.chunks_exact(8);
        for w in &mut words {
            let mut a = [0u8; 8];
            a.copy_from_slice(w);
            self.word(a);
        }
        let tail = words.remainder();
        self.pending[..tail.len()].copy_from_slice(tail);
        self.pending_len = tail.len();
    }

    /// The checksum of everything hashed.
    pub fn finish(&self) -> u64 {
        fnv1a64_continue(self.state, &self.pending[..self.pending_len])
    }
}

/// The header checksum of a preamble and header: covers everything but the checksum field.
pub const fn header_checksum(preamble: &[u8; PREAMBLE_BYTES], header: &[u8]) -> u64 {
    let mut head = [0u8; 24];
    let mut i = 0;
    while i < 16 {
        head[i] = preamble[i];
        i += 1;
    }
    while i < 24 {
        head[i] = preamble[i + 8];
        i += 1;
    }
    fnv1a64_continue(fnv1a64(&head), header)
}

/// Rounds `x` up to a multiple of 64, the alignment of every array.
pub const fn align_up(x: u64) -> u64 {
    x.div_ceil(ALIGN as u64) * ALIGN as u64
}
