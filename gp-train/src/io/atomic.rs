//! Atomic file writes ([`gp_core::host::write_atomically`]) with gp-train's errors: a failure of the output is an
//! [`Error::Write`] naming it, and an error that the writing closure carried out of an input
//! (see [`Error::into_io`]) comes back as it was, with the input's path and offset.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::Path;

use crate::error::{Error, Result};

/// Writes `path` atomically with the bytes `write` produces.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> Result<()> {
    gp_core::host::write_atomically(path, write)
        .map_err(|e| Error::from_io(e, |e| Error::write(path, e)))
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically(path, |out| out.write_all(bytes))
}

/// Creates `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))
}
