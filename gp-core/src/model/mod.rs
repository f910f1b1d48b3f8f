//! [`Model`]: a validated, zero-copy view of a `.gpb` model file (`crate::format`).
//!
//! [`Model`]'s documentation has the details and the examples.

use crate::error::Error;
use crate::format::{
    align_up, header_checksum, Header, FORMAT_VERSION, MAGIC, MAX_HEADER_BYTES, MAX_LATENT_DIM,
    PREAMBLE_BYTES,
};

mod access;
pub(crate) mod rows;
mod validate;

/// A latent point held by value, without allocation (at most `MAX_LATENT_DIM` coordinates).
pub type LatentPoint = heapless::Vec<f64, { MAX_LATENT_DIM as usize }>;

/// A validated model over borrowed bytes. Cheap to copy; `Sync`.
///
/// Hand it the file's bytes however they are held — memory-mapped, `include_bytes!`, read into a
/// buffer, in flash — and it validates the whole structure (preamble, header checksum, every
/// header field, every array's type, length, alignment and bounds, names, latent points, the
/// kernel factor and the valid-bin mask) without copying the payload and without allocating.
/// The large mean and row arrays are *not* scanned on open, so memory-mapped rows that a scene
/// never uses are never paged in; [`Model::verify_payload`] checks them against the payload
/// checksum when wanted. A corrupt or hostile file gives an [`Error`], never a panic.
///
/// ```
/// # fn demo(bytes: &[u8]) -> Result<(), gp_core::Error> {
/// let model = gp_core::Model::from_bytes(bytes)?;
/// for i in 0..model.material_count() {
///     let _name = model.material_name(i).unwrap_or("?");
/// }
/// # Ok(()) }
/// ```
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
}
