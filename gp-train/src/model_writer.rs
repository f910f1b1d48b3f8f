//! Writing a `.gpb` model (the format is [`gp_core::format`]): preamble, postcard header, then
//! the arrays at 64-byte-aligned offsets, written sequentially into a temporary file that is
//! renamed into place. Same inputs and options ⇒ the same bytes.

use std::io::{self, Seek, SeekFrom, Write};
use std::path::Path;

use gp_core::format::{
    align_up, header_checksum, ArrayRef, DType, Header, Kernel, Layout, PayloadHasher, Precision,
    FORMAT_VERSION, MAGIC, MAX_HEADER_BYTES, PREAMBLE_BYTES,
};
use gp_core::MERL_SCALES;

use crate::atomic::write_atomically;
use crate::error::{Error, Result};
use crate::fit::Placement;
use crate::gram::GramPass;
use crate::inputs::InputSet;

/// Largest value f16 can hold.
pub const F16_MAX: f32 = 65504.0;

/// Largest stored magnitude a scaled f16 row may have.
pub const F16_SCALED_MAX: f64 = 32768.0;

/// The power-of-two storage scale of a row whose largest magnitude is `max`: 1 for f32; for f16
/// the smallest power of two (≥ 1) that brings `max` to at most [`F16_SCALED_MAX`].
pub fn row_scale(max: f64, precision: Precision) -> f64 {
    let mut scale = 1.0f64;
    if precision == Precision::F16 {
        while max / scale > F16_SCALED_MAX {
            scale *= 2.0;
        }
    }
    scale
}

/// A writer that hashes what it writes and counts bytes.
struct Hashing<W: Write> {
    inner: W,
    hash: PayloadHasher,
    written: u64,
}

impl<W: Write> Hashing<W> {
    fn put(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.hash.update(bytes);
        self.written += bytes.len() as u64;
        self.inner.write_all(bytes)
    }

    fn pad_to(&mut self, offset: u64) -> io::Result<()> {
        let zeros = [0u8; 64];
        while self.written < offset {
            let k = ((offset - self.written) as usize).min(64);
            self.put(&zeros[..k])?;
        }
        Ok(())
    }
}

/// Encodes values in the model precision, failing on values f16 cannot hold.
fn encode_values(
    values: impl Iterator<Item = f32>,
    precision: Precision,
    out: &mut Vec<u8>,
) -> io::Result<()> {
    for v in values {
        match precision {
            Precision::F32 => out.extend_from_slice(&v.to_le_bytes()),
            Precision::F16 => {
                if v.abs() > F16_MAX {
                    return Err(io::Error::other(format!(
                        "value {v} exceeds the f16 range (±{F16_MAX}); use --precision f32"
                    )));
                }
                out.extend_from_slice(&half::f16::from_f32(v).to_bits().to_le_bytes());
            }
        }
    }
    Ok(())
}

fn layout_arrays(
    header: &mut Header,
    start: u64,
    names_len: u64,
    n: u64,
    d: u64,
    bins: u64,
    precision: Precision,
) {
    let mut at = start;
    let mut next = |len: u64, dtype: DType| {
        let a = ArrayRef {
            offset: at,
            len,
            dtype,
        };
        at = align_up(at + len * dtype.size() as u64);
        a
    };
    header.names = next(names_len, DType::U8);
    header.name_offsets = next(n, DType::U32);
    header.latent = next(n * d, DType::F64);
    header.factor = next(n * n, DType::F64);
    header.valid = next(bins.div_ceil(8), DType::U8);
    header.mean = next(3 * bins, precision.dtype());
    header.rows = next(3 * bins * n, precision.dtype());
    header.deviation_norms = next(n, DType::F64);
    header.deviation_max = next(n, DType::F64);
    header.row_scales = next(n + 1, DType::F64);
}

/// Writes the model; returns its size in bytes.
pub fn write_model(
    path: &Path,
    inputs: &InputSet,
    pass: &GramPass,
    placement: &Placement,
    precision: Precision,
    layout: Layout,
) -> Result<u64> {
    let shape = pass.shape;
    let (n, bins) = (pass.n, shape.bins());
    let dim = placement.latent.len() / n;
    let mut names = Vec::new();
    let mut name_offsets = Vec::new();
    for name in &inputs.names {
        if name.as_bytes().contains(&0) {
            return Err(Error::InvalidArgument(format!(
                "material name {name:?} contains NUL"
            )));
        }
        name_offsets.push(names.len() as u32);
        names.extend_from_slice(name.as_bytes());
        names.push(0);
    }
    let empty = ArrayRef {
        offset: 0,
        len: 0,
        dtype: DType::U8,
    };
    let mut header = Header {
        latent_dim: dim as u32,
        materials: n as u32,
        table: shape,
        scales: MERL_SCALES,
        kernel: Kernel::SquaredExponential,
        nugget: 0.0,
        precision,
        layout,
        valid_bins: pass.valid_bins as u64,
        fit: placement.report,
        names: empty,
        name_offsets: empty,
        latent: empty,
        factor: empty,
        valid: empty,
        mean: empty,
        rows: empty,
        deviation_norms: empty,
        deviation_max: empty,
        row_scales: empty,
    };
    header.nugget = placement.nugget;
    // Offsets depend on the header length, which depends (postcard varints) on the offsets:
    // iterate until the encoded length is stable.
    let mut start = align_up(PREAMBLE_BYTES as u64);
    let encoded = loop {
        layout_arrays(
            &mut header,
            start,
            names.len() as u64,
            n as u64,
            dim as u64,
            bins as u64,
            precision,
        );
        let bytes = postcard::to_stdvec(&header)
            .map_err(|e| Error::InvalidArgument(format!("header: {e}")))?;
        let needed = align_up((PREAMBLE_BYTES + bytes.len()) as u64);
        if needed == start {
            break bytes;
        }
        start = needed;
    };
    assert!(
        encoded.len() <= MAX_HEADER_BYTES,
        "fixed-size header exceeds its bound"
    );

    let mut valid_mask = vec![0u8; bins.div_ceil(8)];
    for (b, v) in pass.valid.iter().enumerate() {
        if *v {
            valid_mask[b / 8] |= 1 << (b % 8);
        }
    }
    let mut total = 0u64;
    write_atomically(path, |file| {
        let mut preamble = Vec::with_capacity(PREAMBLE_BYTES);
        preamble.extend_from_slice(&MAGIC);
        preamble.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        preamble.extend_from_slice(&(encoded.len() as u32).to_le_bytes());
        // Both checksums are patched in once the payload hash is known.
        preamble.extend_from_slice(&[0u8; 16]);
        file.write_all(&preamble)?;
        file.write_all(&encoded)?;
        let mut w = Hashing {
            inner: &mut *file,
            hash: PayloadHasher::new(),
            written: start,
        };
        let mut at = (PREAMBLE_BYTES + encoded.len()) as u64;
        // Padding before the payload is not hashed: write it directly.
        while at < start {
            w.inner.write_all(&[0])?;
            at += 1;
        }
        w.put(&names)?;
        w.pad_to(header.name_offsets.offset)?;
        for o in &name_offsets {
            w.put(&o.to_le_bytes())?;
        }
        w.pad_to(header.latent.offset)?;
        for v in &placement.latent {
            w.put(&v.to_le_bytes())?;
        }
        w.pad_to(header.factor.offset)?;
        for v in &placement.factor {
            w.put(&v.to_le_bytes())?;
        }
        w.pad_to(header.valid.offset)?;
        w.put(&valid_mask)?;
        let scales: Vec<f64> = pass
            .value_max
            .iter()
            .map(|m| row_scale(*m, precision))
            .collect();
        w.pad_to(header.mean.offset)?;
        let mut buf = Vec::new();
        let mean = |c: usize, b: usize| (pass.mean[c * bins + b] / scales[n]) as f32;
        // The mean is channel-interleaved per bin in both layouts.
        encode_values(
            (0..3 * bins).map(|bc| mean(bc % 3, bc / 3)),
            precision,
            &mut buf,
        )?;
        w.put(&buf)?;
        w.pad_to(header.rows.offset)?;
        write_rows(&mut w, inputs, pass, &scales, precision, layout)?;
        w.pad_to(header.deviation_norms.offset)?;
        for v in pass.deviation_norms() {
            w.put(&v.to_le_bytes())?;
        }
        w.pad_to(header.deviation_max.offset)?;
        for v in &pass.deviation_max {
            w.put(&v.to_le_bytes())?;
        }
        w.pad_to(header.row_scales.offset)?;
        for v in &scales {
            w.put(&v.to_le_bytes())?;
        }
        total = w.written;
        let payload_hash = w.hash.finish();
        preamble[24..32].copy_from_slice(&payload_hash.to_le_bytes());
        let mut fixed = [0u8; PREAMBLE_BYTES];
        fixed.copy_from_slice(&preamble);
        let checksum = header_checksum(&fixed, &encoded);
        file.seek(SeekFrom::Start(16))?;
        file.write_all(&checksum.to_le_bytes())?;
        file.write_all(&payload_hash.to_le_bytes())?;
        file.seek(SeekFrom::End(0))?;
        Ok(())
    })?;
    Ok(total)
}

/// Rows in the chosen layout: from memory, or read from the files again (`--low-memory`).
fn write_rows<W: Write>(
    w: &mut Hashing<W>,
    inputs: &InputSet,
    pass: &GramPass,
    scales: &[f64],
    precision: Precision,
    layout: Layout,
) -> io::Result<()> {
    let bins = pass.shape.bins();
    let n = pass.n;
    let to_io = |e: Error| io::Error::other(e.to_string());
    let mut buf = Vec::new();
    match (layout, &pass.rows) {
        (Layout::RowMajor, Some(rows)) => {
            for (row, scale) in rows.iter().zip(scales) {
                buf.clear();
                // Rows are held channel-planar; the layout interleaves channels per bin.
                let values =
                    (0..3 * bins).map(|bc| (row[(bc % 3) * bins + bc / 3] as f64 / scale) as f32);
                encode_values(values, precision, &mut buf)?;
                w.put(&buf)?;
            }
        }
        (Layout::RowMajor, None) => {
            for i in 0..n {
                let m = crate::merl::MerlFile::read(&inputs.paths[i]).map_err(to_io)?;
                buf.clear();
                let values = (0..3 * bins).map(|bc| {
                    let (b, c) = (bc / 3, bc % 3);
                    if pass.valid[b] {
                        ((m.values[c * bins + b] * MERL_SCALES[c]) as f32 as f64 / scales[i]) as f32
                    } else {
                        0.0
                    }
                });
                encode_values(values, precision, &mut buf)?;
                w.put(&buf)?;
            }
        }
        (Layout::BinMajor, rows) => {
            for start in (0..bins).step_by(crate::gram::CHUNK_BINS) {
                let end = (start + crate::gram::CHUNK_BINS).min(bins);
                let len = end - start;
                let chunk: Vec<Vec<f32>> = match rows {
                    Some(rows) => rows
                        .iter()
                        .map(|r| {
                            (0..3)
                                .flat_map(|c| r[c * bins + start..c * bins + end].iter().copied())
                                .collect()
                        })
                        .collect(),
                    None => inputs
                        .read_chunk(start..end)
                        .map_err(to_io)?
                        .into_iter()
                        .map(|r| {
                            (0..3 * len)
                                .map(|ck| {
                                    if pass.valid[start + ck % len] {
                                        r[ck] as f32
                                    } else {
                                        0.0
                                    }
                                })
                                .collect()
                        })
                        .collect(),
                };
                // Transpose in blocks of 64 bins: each row is read sequentially, and the
                // block being filled (64 × N × 3 values) stays in cache.
                const BLOCK: usize = 64;
                for k0 in (0..len).step_by(BLOCK) {
                    let k1 = (k0 + BLOCK).min(len);
                    let mut block = vec![0.0f32; (k1 - k0) * n * 3];
                    for (i, row) in chunk.iter().enumerate() {
                        for c in 0..3 {
                            for k in k0..k1 {
                                block[((k - k0) * n + i) * 3 + c] =
                                    (row[c * len + k] as f64 / scales[i]) as f32;
                            }
                        }
                    }
                    buf.clear();
                    encode_values(block.into_iter(), precision, &mut buf)?;
                    w.put(&buf)?;
                }
            }
        }
    }
    Ok(())
}

/// Writes `model` again in another precision and/or layout (`gp-train convert`, and the f16 twin
/// `gp-train bench` measures). Latent points, factor and fit report are copied; rows are the
/// model's stored values in physical units, so converting an f32 model to f16 rounds once.
pub fn write_converted(
    path: &Path,
    model: &gp_core::Model<'_>,
    precision: Precision,
    layout: Layout,
) -> Result<u64> {
    let (n, shape) = (model.material_count(), model.shape());
    let bins = shape.bins();
    let dim = model.latent_dim();
    let valid: Vec<bool> = (0..bins).map(|b| model.is_valid_bin(b)).collect();
    let physical = |i: usize, c: usize, b: usize| {
        let stored = if i == n {
            model.mean_value(c, b)
        } else {
            model.row_value(i, c, b)
        };
        (stored as f64 * model.row_scale(i)) as f32
    };
    let rows: Vec<Vec<f32>> = (0..n)
        .map(|i| {
            (0..3 * bins)
                .map(|cb| physical(i, cb / bins, cb % bins))
                .collect()
        })
        .collect();
    let mean: Vec<f64> = (0..3 * bins)
        .map(|cb| physical(n, cb / bins, cb % bins) as f64)
        .collect();
    let abs_max = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, |m, x| m.max(x.abs()));
    let mut value_max: Vec<f64> = rows
        .iter()
        .map(|r| abs_max(&mut r.iter().map(|x| *x as f64)))
        .collect();
    value_max.push(abs_max(&mut mean.iter().copied()));
    let mut gram = vec![0.0; n * n];
    for i in 0..n {
        gram[i * n + i] = model.deviation_norm(i).powi(2);
    }
    let pass = GramPass {
        n,
        shape,
        valid_bins: valid.iter().filter(|v| **v).count(),
        valid,
        mean,
        gram,
        placement_gram: None,
        rows: Some(rows),
        deviation_max: (0..n).map(|i| model.deviation_max(i)).collect(),
        value_max,
    };
    let placement = Placement {
        latent: (0..n * dim)
            .map(|k| model.latent(k / dim, k % dim))
            .collect(),
        factor: (0..n * n).map(|k| model.factor(k / n, k % n)).collect(),
        nugget: model.header().nugget,
        report: model.header().fit,
    };
    let inputs = InputSet {
        names: (0..n)
            .map(|i| model.material_name(i).unwrap_or("").to_string())
            .collect(),
        paths: Vec::new(),
        shape,
    };
    write_model(path, &inputs, &pass, &placement, precision, layout)
}
