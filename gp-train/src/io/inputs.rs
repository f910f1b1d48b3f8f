//! The fit's inputs: MERL files named directly or found in folders, checked to share one table
//! shape, and read back in chunks of bins across all files at once (what the Gram matrix needs).
//!
//! Reading by chunk keeps memory at O(N · chunk): no file is ever held whole. Every chunk is
//! decoded with the same checks as [`MerlFile::read`] (non-finite values are errors naming the
//! file and byte offset).

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::ops::Range;
use std::path::PathBuf;

use gp_core::{TableShape, MERL_SCALES};

use crate::error::{Error, Result};
use crate::io::merl::{decode_values, MerlFile, HEADER_BYTES};

/// Bins per chunk when the inputs are streamed: N · 3 · 16384 f64 ≈ 39 MB for N = 100. The
/// Gram matrix sums chunk by chunk, so this also fixes its summation order.
pub const CHUNK_BINS: usize = 16384;

/// The chunks of bins `0..bins`, in order, each [`CHUNK_BINS`] long but the last.
pub fn bin_chunks(bins: usize) -> impl Iterator<Item = Range<usize>> {
    (0..bins)
        .step_by(CHUNK_BINS)
        .map(move |s| s..(s + CHUNK_BINS).min(bins))
}

/// The set of input tables of a fit.
#[derive(Clone, Debug)]
pub struct InputSet {
    /// Material names (file stems), in input order.
    pub names: Vec<String>,
    /// Files, in input order.
    pub paths: Vec<PathBuf>,
    /// The common table shape.
    pub shape: TableShape,
}

impl InputSet {
    /// Expands `inputs` (files, or folders whose `*.binary` files are taken in name order) and
    /// checks that every file's header is valid and all shapes agree.
    pub fn open(inputs: &[PathBuf]) -> Result<Self> {
        Self::open_at_least(inputs, 2)
    }

    /// As [`open`](Self::open), for `minimum` files or more (a fit needs 2, a projection 1).
    pub fn open_at_least(inputs: &[PathBuf], minimum: usize) -> Result<Self> {
        let mut paths = Vec::new();
        for input in inputs {
            if input.is_dir() {
                let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                    .map_err(|e| Error::read(input, e))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "binary"))
                    .collect();
                found.sort();
                if found.is_empty() {
                    return Err(Error::InvalidArgument(format!(
                        "{}: folder holds no .binary files",
                        input.display()
                    )));
                }
                paths.extend(found);
            } else {
                paths.push(input.clone());
            }
        }
        if paths.len() < minimum {
            return Err(Error::InvalidArgument(format!(
                "needs at least {minimum} material{}, got {}",
                if minimum == 1 { "" } else { "s" },
                paths.len()
            )));
        }
        if paths.len() > gp_core::host::format::MAX_MATERIALS as usize {
            return Err(Error::InvalidArgument(format!(
                "at most {} materials",
                gp_core::host::format::MAX_MATERIALS
            )));
        }
        let mut shape = None;
        for p in &paths {
            let s = MerlFile::read_shape(p)?;
            match shape {
                None => shape = Some(s),
                Some(first) if first != s => {
                    return Err(Error::format(
                        p,
                        0,
                        format!(
                            "table is {}x{}x{} but {} is {}x{}x{}; all inputs must share one shape",
                            s.theta_h,
                            s.theta_d,
                            s.phi_d,
                            paths[0].display(),
                            first.theta_h,
                            first.theta_d,
                            first.phi_d
                        ),
                    ))
                }
                Some(_) => {}
            }
        }
        let names = paths
            .iter()
            .map(|p| {
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            })
            .collect();
        Ok(InputSet {
            names,
            paths,
            shape: shape.ok_or_else(|| Error::InvalidArgument("no input files".into()))?,
        })
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.paths.len()
    }

    /// Whether there are no materials (never true for an opened set).
    pub fn is_empty(&self) -> bool {
        self.paths.is_empty()
    }

    /// Physical values of bins `bins` of every file: `out[i][c * len + k]` is material i,
    /// channel c, bin `bins.start + k`. Negative (missing) stored values stay negative.
    pub fn read_chunk(&self, bins: Range<usize>) -> Result<Vec<Vec<f64>>> {
        let n = bins.len();
        let total = self.shape.bins();
        let mut buf = vec![0u8; 8 * n];
        let mut stored = vec![0.0f64; n];
        self.paths
            .iter()
            .map(|path| {
                let mut file = File::open(path).map_err(|e| Error::read(path, e))?;
                let mut values = Vec::with_capacity(3 * n);
                for c in 0..3 {
                    let first = c * total + bins.start;
                    let offset = HEADER_BYTES + 8 * first as u64;
                    file.seek(SeekFrom::Start(offset))
                        .map_err(|e| Error::read(path, e))?;
                    file.read_exact(&mut buf).map_err(|e| {
                        Error::format(
                            path,
                            offset,
                            format!("file ended early ({e}); was it changed during the fit?"),
                        )
                    })?;
                    decode_values(&buf, first, self.shape, &mut stored, path)?;
                    values.extend(stored.iter().map(|v| v * MERL_SCALES[c]));
                }
                Ok(values)
            })
            .collect()
    }
}
