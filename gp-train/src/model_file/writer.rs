//! Writing a `.gpb` model (the format is [`gp_core::host::format`]): preamble, postcard header, then
//! the arrays at 64-byte-aligned offsets, written sequentially (into a temporary file renamed
//! into place, or into memory). Same contents and options ⇒ the same bytes.

use std::io::{self, Cursor, Seek, SeekFrom, Write};
use std::path::Path;

use gp_core::host::format::{
    align_up, header_checksum, ArrayRef, DType, Header, Kernel, Layout, PayloadHasher, Precision,
    FORMAT_VERSION, MAGIC, MAX_HEADER_BYTES, PREAMBLE_BYTES,
};
use gp_core::MERL_SCALES;

use crate::error::{Error, Result};
use crate::io::atomic::write_atomically;
use crate::io::inputs::bin_chunks;
use crate::model_file::contents::{Attachment, ModelContents, RowSource};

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

/// A value the payload stores as its little-endian bytes.
trait LittleEndian: Copy {
    /// Its bytes.
    type Bytes: AsRef<[u8]>;
    /// Its little-endian bytes.
    fn le(self) -> Self::Bytes;
}

impl LittleEndian for f64 {
    type Bytes = [u8; 8];
    fn le(self) -> [u8; 8] {
        self.to_le_bytes()
    }
}

impl LittleEndian for f32 {
    type Bytes = [u8; 4];
    fn le(self) -> [u8; 4] {
        self.to_le_bytes()
    }
}

impl LittleEndian for u32 {
    type Bytes = [u8; 4];
    fn le(self) -> [u8; 4] {
        self.to_le_bytes()
    }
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

    /// Pads to `array`'s offset and writes `values` there, one value at a time.
    fn put_array<T: LittleEndian>(&mut self, array: &ArrayRef, values: &[T]) -> io::Result<()> {
        self.pad_to(array.offset)?;
        for v in values {
            self.put(v.le().as_ref())?;
        }
        Ok(())
    }

    /// Pads to `array`'s offset and writes `bytes` there.
    fn put_bytes(&mut self, array: &ArrayRef, bytes: &[u8]) -> io::Result<()> {
        self.pad_to(array.offset)?;
        self.put(bytes)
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
    contents: &ModelContents<'_>,
    precision: Precision,
) {
    let n = contents.names.len() as u64;
    let d = contents.latent_dim as u64;
    let bins = contents.shape.bins() as u64;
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
    header.rows = next(
        if contents.keep_rows { 3 * bins * n } else { 0 },
        precision.dtype(),
    );
    header.deviation_norms = next(n, DType::F64);
    header.deviation_max = next(n, DType::F64);
    header.row_scales = next(n + 1, DType::F64);
    header.space_scales = next(contents.space_scales.len() as u64, DType::F32);
    let a = contents.attachments;
    header.attachments = a.len() as u32;
    header.attachment_names = next(a.iter().map(|x| x.name.len() as u64 + 1).sum(), DType::U8);
    header.attachment_lens = next(a.len() as u64, DType::U32);
    header.attachment_values = next(a.iter().map(|x| (n + 1) * x.len as u64).sum(), DType::F32);
    header.attachment_deviation_max = next(a.len() as u64 * n, DType::F64);
    let (k, full) = match contents.basis {
        Some(b) => (b.vectors.len() as u64, n),
        None => (0, 0),
    };
    header.basis_len = k as u32;
    header.basis = next(3 * bins * k, precision.dtype());
    header.basis_scales = next(k, DType::F64);
    header.basis_projection = next(full * full, DType::F64);
    header.singular_values = next(full, DType::F64);
    header.component_max = next(full, DType::F64);
}

/// Writes the model to `path` atomically; returns its size in bytes.
pub fn write_model(
    path: &Path,
    contents: &ModelContents,
    rows: &RowSource<'_>,
    precision: Precision,
    layout: Layout,
) -> Result<u64> {
    let mut total = 0;
    write_atomically(path, |file| {
        total = encode_model(file, contents, rows, precision, layout).map_err(Error::into_io)?;
        Ok(())
    })?;
    Ok(total)
}

/// The model's bytes, in memory (a twin in another precision, a test's model).
pub fn model_bytes(
    contents: &ModelContents,
    rows: &RowSource<'_>,
    precision: Precision,
    layout: Layout,
) -> Result<Vec<u8>> {
    let mut out = Cursor::new(Vec::new());
    encode_model(&mut out, contents, rows, precision, layout)?;
    Ok(out.into_inner())
}

/// Writes the model to `file` from its start; returns its size in bytes. Errors of the row
/// source keep their origin (an input's path and offset); errors of `file` are `Error::Write`
/// with the path "<model>" until the caller names it.
fn encode_model<W: Write + Seek>(
    file: &mut W,
    contents: &ModelContents,
    rows: &RowSource<'_>,
    precision: Precision,
    layout: Layout,
) -> Result<u64> {
    contents.check()?;
    let (names, name_offsets) = name_table(contents.names)?;
    let mut header = empty_header(contents, precision, layout);
    let (start, encoded) = encode_header(&mut header, names.len() as u64, contents, precision)?;
    let io_error = |e: io::Error| Error::from_io(e, |e| Error::write("<model>", e));
    let total = (|| -> io::Result<u64> {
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
        w.put_array(&header.name_offsets, &name_offsets)?;
        write_arrays(&mut w, &header, contents, rows, precision, layout)?;
        let total = w.written;
        let payload_hash = w.hash.finish();
        preamble[24..32].copy_from_slice(&payload_hash.to_le_bytes());
        let mut fixed = [0u8; PREAMBLE_BYTES];
        fixed.copy_from_slice(&preamble);
        let checksum = header_checksum(&fixed, &encoded);
        file.seek(SeekFrom::Start(16))?;
        file.write_all(&checksum.to_le_bytes())?;
        file.write_all(&payload_hash.to_le_bytes())?;
        file.seek(SeekFrom::End(0))?;
        Ok(total)
    })()
    .map_err(io_error)?;
    Ok(total)
}

/// The names array (each name NUL-terminated) and each name's offset in it.
fn name_table(names: &[String]) -> Result<(Vec<u8>, Vec<u32>)> {
    let mut bytes = Vec::new();
    let mut offsets = Vec::new();
    for name in names {
        if name.as_bytes().contains(&0) {
            return Err(Error::InvalidArgument(format!(
                "material name {name:?} contains NUL"
            )));
        }
        offsets.push(bytes.len() as u32);
        bytes.extend_from_slice(name.as_bytes());
        bytes.push(0);
    }
    Ok((bytes, offsets))
}

/// The header of `contents`, every array still empty ([`layout_arrays`] places them).
fn empty_header(contents: &ModelContents, precision: Precision, layout: Layout) -> Header {
    let empty = ArrayRef {
        offset: 0,
        len: 0,
        dtype: DType::U8,
    };
    Header {
        latent_dim: contents.latent_dim as u32,
        materials: contents.names.len() as u32,
        table: contents.shape,
        scales: MERL_SCALES,
        kernel: Kernel::SquaredExponential,
        nugget: contents.nugget,
        precision,
        layout,
        valid_bins: contents.valid.iter().filter(|v| **v).count() as u64,
        fit: contents.report,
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
        space: contents.space,
        space_scales: empty,
        attachments: 0,
        attachment_names: empty,
        attachment_lens: empty,
        attachment_values: empty,
        attachment_deviation_max: empty,
        basis_len: 0,
        basis: empty,
        basis_scales: empty,
        basis_projection: empty,
        singular_values: empty,
        component_max: empty,
    }
}

/// Places the arrays after the header and encodes it; returns the payload's start and the
/// encoded header. Offsets depend on the header length, which depends (postcard varints) on the
/// offsets: iterates until the encoded length is stable.
fn encode_header(
    header: &mut Header,
    names_len: u64,
    contents: &ModelContents,
    precision: Precision,
) -> Result<(u64, Vec<u8>)> {
    let mut start = align_up(PREAMBLE_BYTES as u64);
    let encoded = loop {
        layout_arrays(header, start, names_len, contents, precision);
        let bytes = postcard::to_stdvec(&*header)
            .map_err(|e| Error::Internal(format!("model header: {e}")))?;
        let needed = align_up((PREAMBLE_BYTES + bytes.len()) as u64);
        if needed == start {
            break bytes;
        }
        start = needed;
    };
    if encoded.len() > MAX_HEADER_BYTES {
        return Err(Error::Internal(format!(
            "model header of {} bytes exceeds its bound of {MAX_HEADER_BYTES}",
            encoded.len()
        )));
    }
    Ok((start, encoded))
}

/// The arrays after the name offsets, each at its offset in `header`.
fn write_arrays<W: Write>(
    w: &mut Hashing<W>,
    header: &Header,
    contents: &ModelContents,
    rows: &RowSource<'_>,
    precision: Precision,
    layout: Layout,
) -> io::Result<()> {
    let (n, bins) = (contents.names.len(), contents.shape.bins());
    w.put_array(&header.latent, contents.latent)?;
    w.put_array(&header.factor, contents.factor)?;
    let mut valid_mask = vec![0u8; bins.div_ceil(8)];
    for (b, v) in contents.valid.iter().enumerate() {
        if *v {
            valid_mask[b / 8] |= 1 << (b % 8);
        }
    }
    w.put_bytes(&header.valid, &valid_mask)?;
    let scales: Vec<f64> = contents
        .value_max
        .iter()
        .map(|m| row_scale(*m, precision))
        .collect();
    let mut buf = Vec::new();
    let mean = |c: usize, b: usize| (contents.mean[c * bins + b] / scales[n]) as f32;
    // The mean is channel-interleaved per bin in both layouts.
    encode_values(
        (0..3 * bins).map(|bc| mean(bc % 3, bc / 3)),
        precision,
        &mut buf,
    )?;
    w.put_bytes(&header.mean, &buf)?;
    if contents.keep_rows {
        w.pad_to(header.rows.offset)?;
        write_rows(w, n, contents, rows, &scales, precision, layout)?;
    }
    w.put_array(&header.deviation_norms, contents.deviation_norms)?;
    w.put_array(&header.deviation_max, contents.deviation_max)?;
    w.put_array(&header.row_scales, &scales)?;
    if !contents.space_scales.is_empty() {
        w.put_array(&header.space_scales, contents.space_scales)?;
    }
    write_attachments(w, header, contents.attachments)?;
    if let Some(basis) = contents.basis {
        let k = basis.vectors.len();
        let basis_scales: Vec<f64> = basis.component_max[..k]
            .iter()
            .map(|m| row_scale(*m, precision))
            .collect();
        w.pad_to(header.basis.offset)?;
        let vectors = RowSource::Memory(&basis.vectors);
        write_rows(w, k, contents, &vectors, &basis_scales, precision, layout)?;
        w.put_array(&header.basis_scales, &basis_scales)?;
        w.put_array(&header.basis_projection, &basis.projection)?;
        w.put_array(&header.singular_values, &basis.singular_values)?;
        w.put_array(&header.component_max, &basis.component_max)?;
    }
    Ok(())
}

/// The attachment arrays, when there are any.
fn write_attachments<W: Write>(
    w: &mut Hashing<W>,
    header: &Header,
    attachments: &[Attachment],
) -> io::Result<()> {
    if attachments.is_empty() {
        return Ok(());
    }
    w.pad_to(header.attachment_names.offset)?;
    for a in attachments {
        w.put(a.name.as_bytes())?;
        w.put(&[0])?;
    }
    let lens: Vec<u32> = attachments.iter().map(|a| a.len as u32).collect();
    w.put_array(&header.attachment_lens, &lens)?;
    w.pad_to(header.attachment_values.offset)?;
    let mut buf = Vec::new();
    for a in attachments {
        buf.clear();
        for v in a.rows.iter().chain(&a.mean) {
            buf.extend_from_slice(&(*v as f32).to_le_bytes());
        }
        w.put(&buf)?;
    }
    w.pad_to(header.attachment_deviation_max.offset)?;
    for a in attachments {
        for v in a.deviation_max() {
            w.put(&v.to_le_bytes())?;
        }
    }
    Ok(())
}

/// `n` rows (or basis vectors) in the chosen layout, from the row source (in memory, the inputs
/// again, or a model).
fn write_rows<W: Write>(
    w: &mut Hashing<W>,
    n: usize,
    contents: &ModelContents,
    rows: &RowSource<'_>,
    scales: &[f64],
    precision: Precision,
    layout: Layout,
) -> io::Result<()> {
    let bins = contents.shape.bins();
    let mut buf = Vec::new();
    match layout {
        Layout::RowMajor => {
            for (i, scale) in scales.iter().take(n).enumerate() {
                let row = rows.row(i, contents).map_err(Error::into_io)?;
                buf.clear();
                // Rows are channel-planar; the layout interleaves channels per bin.
                let values =
                    (0..3 * bins).map(|bc| (row[(bc % 3) * bins + bc / 3] as f64 / scale) as f32);
                encode_values(values, precision, &mut buf)?;
                w.put(&buf)?;
            }
        }
        Layout::BinMajor => {
            for range in bin_chunks(bins) {
                let len = range.len();
                let chunk = rows.chunk(range, contents).map_err(Error::into_io)?;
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
