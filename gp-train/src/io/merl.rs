//! MERL `.binary` files: read and write, bit-exact.
//!
//! The byte layout is [`gp_core::merl`]'s (the one codec, shared with libgpbrdf): three
//! little-endian `i32` (nθh, nθd, nφd), then 3 · n little-endian `f64`, all red, then all green,
//! then all blue, φd fastest. The MERL reference reader only checks
//! that the product of the dimensions is 1,458,000; this reader accepts any positive dimensions
//! as a documented extension (reduced-resolution tables for tests) and says so through
//! [`MerlFile::is_standard`]. It checks the file size against the header *before* allocating, so a
//! hostile header cannot make it allocate more than the file holds.
//!
//! Negative stored values mean "not measured": they are kept as they are (the round trip is
//! bit-exact) and counted in [`MerlFile::missing_bins`]; lookups treat them as missing.

use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

use gp_core::{MerlTable, TableShape, MERL_SCALES};

use crate::error::{Error, Result};
use crate::io::atomic::write_atomically;

/// Size of the header in bytes.
pub const HEADER_BYTES: u64 = gp_core::merl::HEADER_BYTES as u64;

/// A MERL table read from, or to be written to, a `.binary` file.
#[derive(Clone, Debug, PartialEq)]
pub struct MerlFile {
    /// Table dimensions (always 3 channels).
    pub shape: TableShape,
    /// Stored (unscaled) values, channel-planar, exactly as in the file.
    pub values: Vec<f64>,
}

impl MerlFile {
    /// A table of the given shape and stored values.
    pub fn new(shape: TableShape, values: Vec<f64>) -> Result<Self> {
        if shape.channels != 3 {
            return Err(Error::InvalidArgument(format!(
                "a MERL file has 3 channels, not {}",
                shape.channels
            )));
        }
        if values.len() != shape.values() {
            return Err(Error::InvalidArgument(format!(
                "a {}x{}x{} MERL table holds {} values, not {}",
                shape.theta_h,
                shape.theta_d,
                shape.phi_d,
                shape.values(),
                values.len()
            )));
        }
        Ok(MerlFile { shape, values })
    }

    /// A lookup view with the MERL channel scales.
    pub fn table(&self) -> MerlTable<'_, f64> {
        MerlTable::new(self.shape, MERL_SCALES, &self.values)
            .expect("MerlFile's shape and length are validated on construction")
    }

    /// Whether the table has the standard 90 × 90 × 180 dimensions.
    pub fn is_standard(&self) -> bool {
        self.shape.is_standard()
    }

    /// Bins with a negative stored value in any channel ("not measured").
    pub fn missing_bins(&self) -> usize {
        let bins = self.shape.bins();
        (0..bins)
            .filter(|&b| (0..3).any(|c| self.values[c * bins + b] < 0.0))
            .count()
    }

    /// The exact file size of a table of this shape.
    pub fn file_size(shape: TableShape) -> u64 {
        gp_core::merl::file_size(shape)
    }

    /// The file's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(Self::file_size(self.shape) as usize);
        let _: std::result::Result<(), std::convert::Infallible> =
            gp_core::merl::encode(self.shape, self.values.iter().copied(), |chunk| {
                out.extend_from_slice(chunk);
                Ok(())
            });
        out
    }

    /// Writes the table to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_atomically(path, |out| {
            gp_core::merl::encode(self.shape, self.values.iter().copied(), |c| {
                out.write_all(c)
            })
        })
    }

    /// A table of physical values (channel-planar, as [`gp_core::Material::bake`] makes them;
    /// negative means "no data") in stored units, missing bins as [`gp_core::merl::MISSING`].
    pub fn from_physical(shape: TableShape, physical: &[f32]) -> Result<Self> {
        Self::new(
            shape,
            gp_core::merl::stored_from_physical(shape, physical).collect(),
        )
    }

    /// The material `m` baked (every kept row, clamped as its options say) as a MERL table;
    /// `context` names the model in errors. What `gp-train bake` writes.
    pub fn baked<const M: usize>(m: &gp_core::Material<'_, M>, context: &str) -> Result<Self> {
        let mut values = vec![0.0f32; m.baked_len()];
        m.bake(&mut values).map_err(|e| Error::core(context, e))?;
        Self::from_physical(m.model().table_shape(), &values)
    }

    /// Parses a `.binary` file held in memory; `path` is used in error messages only.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Self> {
        let header: [u8; 12] = bytes
            .get(..12)
            .and_then(|h| h.try_into().ok())
            .ok_or_else(|| truncated_header(path, bytes.len() as u64))?;
        let shape = shape_from_header(&header, bytes.len() as u64, path)?;
        let mut values = vec![0.0; shape.values()];
        decode_values(&bytes[12..], 0, shape, &mut values, path)?;
        Ok(MerlFile { shape, values })
    }

    /// Reads and validates only the header (shape and file size) of a `.binary` file.
    pub fn read_shape(path: &Path) -> Result<TableShape> {
        open_header(path).map(|(_, shape)| shape)
    }

    /// Reads a `.binary` file.
    pub fn read(path: &Path) -> Result<Self> {
        // The size check comes before any allocation: `values` is bounded by the file's size.
        let (mut file, shape) = open_header(path)?;
        let mut values = vec![0.0; shape.values()];
        let mut buf = vec![0u8; 8 << 16];
        let mut done = 0usize;
        while done < shape.values() {
            let n = (shape.values() - done).min(buf.len() / 8);
            let chunk = &mut buf[..8 * n];
            file.read_exact(chunk).map_err(|e| {
                Error::format(
                    path,
                    HEADER_BYTES + 8 * done as u64,
                    format!("file ended early while reading values ({e})"),
                )
            })?;
            decode_values(chunk, done, shape, &mut values[done..done + n], path)?;
            done += n;
        }
        Ok(MerlFile { shape, values })
    }
}

/// Opens a `.binary` file and validates its header against its size; the file is left just
/// after the header.
fn open_header(path: &Path) -> Result<(File, TableShape)> {
    let mut file = File::open(path).map_err(|e| Error::read(path, e))?;
    let len = file.metadata().map_err(|e| Error::read(path, e))?.len();
    let mut header = [0u8; 12];
    if len < HEADER_BYTES {
        return Err(truncated_header(path, len));
    }
    file.read_exact(&mut header)
        .map_err(|e| Error::read(path, e))?;
    Ok((file, shape_from_header(&header, len, path)?))
}

fn truncated_header(path: &Path, len: u64) -> Error {
    Error::format(
        path,
        len,
        format!("file is {len} bytes, shorter than the 12-byte MERL header"),
    )
}

/// Validates the header against the file length and returns the table shape.
fn shape_from_header(header: &[u8; 12], file_len: u64, path: &Path) -> Result<TableShape> {
    use gp_core::Error as Core;
    gp_core::merl::parse_header(header, file_len).map_err(|e| match e {
        Core::MerlDimension { axis, .. } => Error::format(path, 4 * axis as u64, e.to_string()),
        Core::MerlFileSize {
            file_len, expected, ..
        } => Error::format(
            path,
            file_len.min(expected.unwrap_or(u64::MAX)),
            e.to_string(),
        ),
        source => Error::core(format!("{}: header", path.display()), source),
    })
}

/// Decodes stored values into `out` (the first has index `first`), rejecting non-finite ones
/// with the channel, bin and byte offset.
pub(crate) fn decode_values(
    chunk: &[u8],
    first: usize,
    shape: TableShape,
    out: &mut [f64],
    path: &Path,
) -> Result<()> {
    gp_core::merl::decode_values(chunk, first, out).map_err(|e| match e {
        gp_core::Error::NonFiniteValue { index, bits } => {
            let (channel, bin) = gp_core::merl::value_position(shape, index as usize);
            Error::format(
                path,
                HEADER_BYTES + 8 * index,
                format!(
                    "value {} (channel {}, bin θh {} θd {} φd {}) is not finite",
                    f64::from_bits(bits),
                    ["red", "green", "blue"][channel.min(2)],
                    bin.theta_h,
                    bin.theta_d,
                    bin.phi_d
                ),
            )
        }
        source => Error::core(path.display(), source),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> MerlFile {
        let shape = TableShape::new(3, 2, 4, 3).unwrap();
        let values = (0..shape.values()).map(|i| i as f64 * 0.37 - 2.0).collect();
        MerlFile::new(shape, values).unwrap()
    }

    #[test]
    fn encode_has_the_documented_layout() {
        let m = small();
        let bytes = m.encode();
        assert_eq!(bytes.len() as u64, 12 + 3 * 24 * 8);
        assert_eq!(&bytes[..12], &[3, 0, 0, 0, 2, 0, 0, 0, 4, 0, 0, 0]);
        // Second value of green = index 24 + 1.
        let at = 12 + 8 * 25;
        assert_eq!(
            f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()),
            25.0 * 0.37 - 2.0
        );
        assert_eq!(MerlFile::parse(&bytes, Path::new("x")).unwrap(), m);
        assert_eq!(m.missing_bins(), 6); // values < 0 are indices 0..=5 (red)
    }

    #[test]
    fn bad_headers_are_errors() {
        let mut bytes = small().encode();
        bytes[4..8].copy_from_slice(&(-2i32).to_le_bytes());
        let e = MerlFile::parse(&bytes, Path::new("bad.binary")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("bad.binary") && msg.contains("theta_d = -2"),
            "{msg}"
        );
        // Huge dimensions: the size check fails before any allocation.
        let mut bytes = small().encode();
        for i in 0..3 {
            bytes[4 * i..4 * i + 4].copy_from_slice(&i32::MAX.to_le_bytes());
        }
        let msg = MerlFile::parse(&bytes, Path::new("huge"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("needs"), "{msg}");
    }
}
