//! A strict reader for the small NumPy `.npy` arrays NBRDF weights come in.
//!
//! Accepts format versions 1–3, little-endian `f4` or `f8` data in C order; anything else
//! (big-endian, Fortran order, other dtypes, a data size that does not match the shape) is an error
//! naming the file and the offset. Files over [`MAX_NPY_BYTES`] are refused before reading.

use std::path::Path;

use crate::error::{Error, Result};

/// Largest `.npy` file read (the NBRDF weight files are a few kilobytes).
pub const MAX_NPY_BYTES: u64 = 64 << 20;

/// An array read from a `.npy` file, widened to `f64`.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyArray {
    /// Dimensions, outermost first.
    pub shape: Vec<usize>,
    /// Values in C (row-major) order.
    pub data: Vec<f64>,
}

/// Largest `.npy` file `gp-train attach` reads (a hundred materials' images at 512 × 512 in
/// f64 are 630 MB).
pub const MAX_ATTACHMENT_NPY_BYTES: u64 = 4 << 30;

/// Reads a `.npy` file of at most [`MAX_NPY_BYTES`].
pub fn read_npy(path: &Path) -> Result<NpyArray> {
    read_npy_up_to(path, MAX_NPY_BYTES)
}

/// Reads a `.npy` file of at most `limit` bytes (checked before reading).
pub fn read_npy_up_to(path: &Path, limit: u64) -> Result<NpyArray> {
    let len = std::fs::metadata(path)
        .map_err(|e| Error::read(path, e))?
        .len();
    if len > limit {
        return Err(Error::format(
            path,
            0,
            format!("file is {len} bytes; .npy files over {limit} bytes are refused here"),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    parse_npy(&bytes, path)
}

/// Parses `.npy` bytes; `path` is used in error messages only.
pub fn parse_npy(bytes: &[u8], path: &Path) -> Result<NpyArray> {
    let err = |offset: usize, msg: String| Error::format(path, offset as u64, msg);
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(err(0, "not a .npy file (missing \\x93NUMPY magic)".into()));
    }
    let major = bytes[6];
    let (header_len, start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize),
        2 | 3 => {
            let b = bytes
                .get(8..12)
                .ok_or_else(|| err(8, "truncated header length".into()))?;
            (
                u32::from_le_bytes(b.try_into().expect("4 bytes")) as usize,
                12,
            )
        }
        v => return Err(err(6, format!("unsupported .npy format version {v}"))),
    };
    let header_end = start
        .checked_add(header_len)
        .filter(|&e| e <= bytes.len())
        .ok_or_else(|| {
            err(
                start,
                format!("header of {header_len} bytes runs past the file end"),
            )
        })?;
    let header = std::str::from_utf8(&bytes[start..header_end])
        .map_err(|_| err(start, "header is not text".into()))?;

    let descr =
        dict_value(header, "descr").ok_or_else(|| err(start, "header has no 'descr'".into()))?;
    let item = match descr.trim_matches(|c| c == '\'' || c == '"') {
        "<f4" => 4,
        "<f8" => 8,
        other => {
            return Err(err(
                start,
                format!("dtype {other:?} unsupported (need little-endian float32 or float64)"),
            ))
        }
    };
    let fortran = dict_value(header, "fortran_order")
        .ok_or_else(|| err(start, "header has no 'fortran_order'".into()))?;
    if fortran.trim() != "False" {
        return Err(err(start, "Fortran-ordered arrays are unsupported".into()));
    }
    let shape_text =
        dict_value(header, "shape").ok_or_else(|| err(start, "header has no 'shape'".into()))?;
    let inner = shape_text
        .trim()
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| err(start, format!("shape {shape_text:?} is not a tuple")))?;
    let shape = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|_| {
            err(
                start,
                format!("shape {shape_text:?} is not a tuple of integers"),
            )
        })?;
    let count = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .ok_or_else(|| err(start, format!("shape {shape:?} overflows")))?;
    let data_bytes = &bytes[header_end..];
    if Some(data_bytes.len()) != count.checked_mul(item) {
        return Err(err(
            header_end,
            format!(
                "shape {shape:?} of {item}-byte values needs {} data bytes, file has {}",
                count.saturating_mul(item),
                data_bytes.len()
            ),
        ));
    }
    let data = if item == 4 {
        data_bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")) as f64)
            .collect()
    } else {
        data_bytes
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect()
    };
    Ok(NpyArray { shape, data })
}

/// The text of a value in the header's Python dict literal, up to the next top-level comma.
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let at = header
        .find(&format!("'{key}'"))
        .or_else(|| header.find(&format!("\"{key}\"")))?;
    let rest = &header[at + key.len() + 2..];
    let rest = rest.trim_start().strip_prefix(':')?;
    let mut depth = 0i32;
    for (i, c) in rest.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' | '}' if depth == 0 => return Some(rest[..i].trim()),
            _ => {}
        }
    }
    None
}

/// Encodes a little-endian float32 C-order `.npy` (version 1): for tests and tools.
pub fn encode_npy_f32(shape: &[usize], data: &[f32]) -> Vec<u8> {
    let mut out = npy_header(shape, "<f4");
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Encodes a little-endian float64 C-order `.npy` (version 1): the Gram matrix for
/// `bench/gpy_baseline.py`.
pub fn encode_npy_f64(shape: &[usize], data: &[f64]) -> Vec<u8> {
    let mut out = npy_header(shape, "<f8");
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

fn npy_header(shape: &[usize], descr: &str) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let tuple = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {tuple}, }}");
    // Pad so that the data starts at a multiple of 64 bytes, ending the header with '\n'.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_rejections() {
        let bytes = encode_npy_f32(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.5]);
        let a = parse_npy(&bytes, Path::new("a.npy")).unwrap();
        assert_eq!(a.shape, vec![2, 3]);
        assert_eq!(a.data[5], 6.5);
        let v = parse_npy(&encode_npy_f32(&[3], &[1.0, 2.0, 3.0]), Path::new("v")).unwrap();
        assert_eq!(v.shape, vec![3]);
        let short = &bytes[..bytes.len() - 1];
        let msg = parse_npy(short, Path::new("short.npy"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("short.npy") && msg.contains("data bytes"),
            "{msg}"
        );
        let msg = parse_npy(b"hello world!", Path::new("x.npy"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("x.npy") && msg.contains("magic"), "{msg}");
        // Byte by byte: a lossy UTF-8 round trip would also destroy the \x93 magic, which made
        // this case test the magic rather than the byte order.
        let mut big_endian = bytes.clone();
        let at = big_endian.windows(3).position(|w| w == b"<f4").unwrap();
        big_endian[at] = b'>';
        let msg = parse_npy(&big_endian, Path::new("x.npy"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("x.npy") && msg.contains(">f4"), "{msg}");
    }
}
