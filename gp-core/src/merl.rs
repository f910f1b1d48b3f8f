//! The MERL `.binary` byte layout, over byte slices: the one codec that gp-train's reader and
//! writer and libgpbrdf's bake use (see `docs/DESIGN.md`, "Data formats").
//!
//! A file is a 12-byte header of three little-endian `i32` (nθh, nθd, nφd), then 3 · n
//! little-endian `f64`, all red, then all green, then all blue, φd fastest. Stored values are
//! physical values divided by [`MERL_SCALES`]; a negative stored value means "not measured"
//! (written as [`MISSING`]). The MERL reference reader only checks that the dimensions multiply
//! to 1,458,000; [`parse_header`] accepts any positive dimensions (reduced-resolution tables, a
//! documented extension) and checks them against the file's length before anything is sized by
//! them.
//!
//! Use [`parse_header`] and [`decode_values`] to read (in one piece or chunk by chunk), and
//! [`encode`] to write a table through any byte sink, with no allocation.
//!
//! ```
//! use gp_core::merl::{decode_values, encode, parse_header, stored_value, HEADER_BYTES};
//! use gp_core::TableShape;
//!
//! let shape = TableShape::new(2, 2, 2, 3).unwrap();
//! // Physical red 1.0 sr⁻¹ is stored as 1500.
//! let stored: Vec<f64> = (0..shape.values()).map(|k| stored_value(1.0, k / shape.bins())).collect();
//! let mut bytes = Vec::new();
//! encode(shape, stored.iter().copied(), |chunk| {
//!     bytes.extend_from_slice(chunk);
//!     Ok::<(), ()>(())
//! })
//! .unwrap();
//! let header: [u8; 12] = bytes[..12].try_into().unwrap();
//! assert_eq!(parse_header(&header, bytes.len() as u64).unwrap(), shape);
//! let mut back = vec![0.0; shape.values()];
//! decode_values(&bytes[HEADER_BYTES..], 0, &mut back).unwrap();
//! assert_eq!(back[0], 1500.0);
//! assert_eq!(back, stored);
//! ```

use crate::error::Error;
use crate::table::{BinIndex, TableShape, MERL_SCALES};

/// Size of the header in bytes.
pub const HEADER_BYTES: usize = 12;

/// The stored value written for a bin without data ("not measured").
pub const MISSING: f64 = -1.0;

/// The header of a table of `shape`.
fn encode_header(shape: TableShape) -> [u8; HEADER_BYTES] {
    let mut h = [0u8; HEADER_BYTES];
    for (k, d) in [shape.theta_h, shape.theta_d, shape.phi_d]
        .into_iter()
        .enumerate()
    {
        h[4 * k..4 * k + 4].copy_from_slice(&(d as i32).to_le_bytes());
    }
    h
}

/// The exact file size of a table of this shape.
pub fn file_size(shape: TableShape) -> u64 {
    HEADER_BYTES as u64 + 8 * shape.values() as u64
}

/// Validates a header against the file's length and returns the table shape.
///
/// Errors: [`Error::MerlDimension`] for a dimension ≤ 0 (with its byte offset),
/// [`Error::MerlFileSize`] when the length is not what the dimensions need (truncated, padded or
/// not a MERL file), [`Error::InvalidShape`] when the shape is too large for this platform.
pub fn parse_header(header: &[u8; HEADER_BYTES], file_len: u64) -> Result<TableShape, Error> {
    let mut dims = [0u32; 3];
    for (k, d) in dims.iter_mut().enumerate() {
        let mut word = [0u8; 4];
        word.copy_from_slice(&header[4 * k..4 * k + 4]);
        let v = i32::from_le_bytes(word);
        if v <= 0 {
            return Err(Error::MerlDimension {
                axis: k as u8,
                value: v,
            });
        }
        *d = v as u32;
    }
    let expected = (dims[0] as u64)
        .checked_mul(dims[1] as u64)
        .and_then(|b| b.checked_mul(dims[2] as u64))
        .and_then(|b| b.checked_mul(3 * 8))
        .and_then(|b| b.checked_add(HEADER_BYTES as u64));
    if expected != Some(file_len) {
        return Err(Error::MerlFileSize {
            dims,
            file_len,
            expected,
        });
    }
    TableShape::new(dims[0], dims[1], dims[2], 3)
}

/// Decodes little-endian f64 stored values into `out` (`bytes` holds `out.len()` values; the
/// first has index `first` in the channel-planar table of `shape`).
///
/// Errors: [`Error::LengthMismatch`] when `bytes` does not hold exactly `out.len()` values,
/// [`Error::NonFiniteValue`] with the value's index in the table (its byte offset in the file is
/// `HEADER_BYTES + 8 · index`; [`value_position`] names its channel and bin).
pub fn decode_values(bytes: &[u8], first: usize, out: &mut [f64]) -> Result<(), Error> {
    if bytes.len() != 8 * out.len() {
        return Err(Error::LengthMismatch {
            expected: 8 * out.len(),
            actual: bytes.len(),
        });
    }
    for (k, (v, b)) in out.iter_mut().zip(bytes.chunks_exact(8)).enumerate() {
        let mut word = [0u8; 8];
        word.copy_from_slice(b);
        *v = f64::from_le_bytes(word);
        if !v.is_finite() {
            return Err(Error::NonFiniteValue {
                index: (first + k) as u64,
                bits: v.to_bits(),
            });
        }
    }
    Ok(())
}

/// The stored value of a physical value of `channel`: physical / scale, or [`MISSING`] for a
/// negative value (a bin without data).
pub fn stored_value(physical: f64, channel: usize) -> f64 {
    if physical < 0.0 {
        MISSING
    } else {
        physical / MERL_SCALES[channel]
    }
}

/// The stored values of a table of physical values (channel-planar, negative for "no data", as
/// a bake makes them), in order: what [`encode`] writes for a baked material.
pub fn stored_from_physical(shape: TableShape, physical: &[f32]) -> impl Iterator<Item = f64> + '_ {
    let bins = shape.bins().max(1);
    physical
        .iter()
        .enumerate()
        .map(move |(k, v)| stored_value(*v as f64, k / bins))
}

/// The channel (0 = red) and bin of the value at `index` of a channel-planar table.
pub fn value_position(shape: TableShape, index: usize) -> (usize, BinIndex) {
    let bins = shape.bins().max(1);
    (index / bins, shape.bin_at(index % bins))
}

/// Writes a table of `shape` to `sink`: the header, then the stored values (channel-planar;
/// the caller gives exactly `shape.values()` of them, or the file will not parse), in chunks of
/// at most 8 KiB from a stack buffer. Returns the sink's first error.
pub fn encode<E>(
    shape: TableShape,
    stored: impl IntoIterator<Item = f64>,
    mut sink: impl FnMut(&[u8]) -> Result<(), E>,
) -> Result<(), E> {
    sink(&encode_header(shape))?;
    let mut buf = [0u8; 8192];
    let mut used = 0;
    for v in stored {
        buf[used..used + 8].copy_from_slice(&v.to_le_bytes());
        used += 8;
        if used == buf.len() {
            sink(&buf)?;
            used = 0;
        }
    }
    if used > 0 {
        sink(&buf[..used])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_dimensions_are_checked_before_the_size() {
        let shape = TableShape::new(3, 2, 4, 3).unwrap();
        let h = encode_header(shape);
        assert_eq!(h, [3, 0, 0, 0, 2, 0, 0, 0, 4, 0, 0, 0]);
        assert_eq!(parse_header(&h, file_size(shape)), Ok(shape));
        assert_eq!(
            parse_header(&h, file_size(shape) - 1),
            Err(Error::MerlFileSize {
                dims: [3, 2, 4],
                file_len: 12 + 24 * 24 - 1,
                expected: Some(12 + 24 * 24)
            })
        );
        let mut bad = h;
        bad[4..8].copy_from_slice(&(-2i32).to_le_bytes());
        assert_eq!(
            parse_header(&bad, 0),
            Err(Error::MerlDimension { axis: 1, value: -2 })
        );
        let huge = [0xff, 0xff, 0xff, 0x7f].repeat(3);
        let e = parse_header(&huge.try_into().unwrap(), 100).unwrap_err();
        assert!(matches!(e, Error::MerlFileSize { expected: None, .. }));
    }

    #[test]
    fn non_finite_values_are_located() {
        let shape = TableShape::new(1, 1, 2, 3).unwrap();
        let mut bytes = [0u8; 16];
        bytes[8..].copy_from_slice(&f64::NAN.to_le_bytes());
        let mut out = [0.0; 2];
        let e = decode_values(&bytes, 3, &mut out).unwrap_err();
        assert_eq!(
            e,
            Error::NonFiniteValue {
                index: 4,
                bits: f64::NAN.to_bits()
            }
        );
        let (channel, bin) = value_position(shape, 4);
        assert_eq!((channel, bin.theta_h, bin.theta_d, bin.phi_d), (2, 0, 0, 0));
    }
}
