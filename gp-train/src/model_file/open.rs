//! Opening a model file: the one place that maps a `.gpb`, validates it once and lends the
//! [`gp_core::Model`] (which borrows the bytes) to its caller (a command), and that makes the
//! material at a latent point for callers that need one.
//!
//! The file is memory-mapped, as the C API and the Python package do it, so a command reads only
//! the pages it touches: `inspect` the header, `eval` one bin's block, a truncated material its
//! rows. Where the file cannot be mapped (a pipe, a special file) it is read whole.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use gp_core::EXACT_CAPACITY;
use gp_core::{Material, MaterialOptions, Model};

use crate::error::{Error, Result};

/// The bytes of a model file: mapped, or read where mapping is refused. [`with_model`] holds
/// one for a command; the explorer's server holds one while it serves.
pub struct ModelFile(ModelBytes);

enum ModelBytes {
    Mapped(memmap2::Mmap),
    Read(Vec<u8>),
}

impl ModelFile {
    /// Maps (or reads) the file at `path` and validates it as a model once.
    pub fn open(path: &Path) -> Result<Self> {
        let file = Self(ModelBytes::open(path)?);
        Model::from_bytes(file.bytes()).map_err(|e| Error::core(path.display(), e))?;
        Ok(file)
    }

    /// The file's bytes.
    pub fn bytes(&self) -> &[u8] {
        self.0.bytes()
    }
}

impl ModelBytes {
    fn open(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|e| Error::read(path, e))?;
        // SAFETY: the map is read-only and private and lives as long as its owner: one command
        // inside `with_model`, or one server (`ModelFile`). Every file gp-train writes is written to a temporary and renamed into
        // place, which leaves an existing map on the old file intact, so gp-train never changes a
        // mapped file; as for the C API's `gpb_model_open`, another process rewriting the file in
        // place meanwhile is outside the contract (docs/CLI.md, "Conventions").
        #[allow(unsafe_code)]
        let mapped = unsafe { memmap2::Mmap::map(&file) };
        match mapped {
            Ok(map) => Ok(Self::Mapped(map)),
            Err(_) => {
                let mut bytes = Vec::new();
                (&file)
                    .read_to_end(&mut bytes)
                    .map_err(|e| Error::read(path, e))?;
                Ok(Self::Read(bytes))
            }
        }
    }

    fn bytes(&self) -> &[u8] {
        match self {
            Self::Mapped(map) => map,
            Self::Read(bytes) => bytes,
        }
    }
}

/// Maps the model at `path`, validates it (`verify`: also the payload checksum, which reads the
/// whole file) and runs `use_it` on it.
pub fn with_model<T>(
    path: &Path,
    verify: bool,
    use_it: impl FnOnce(&Model<'_>) -> Result<T>,
) -> Result<T> {
    let storage = ModelBytes::open(path)?;
    let bytes = storage.bytes();
    let model = Model::from_bytes(bytes).map_err(|e| Error::core(path.display(), e))?;
    if verify {
        model
            .verify_payload()
            .map_err(|e| Error::core(path.display(), e))?;
    }
    use_it(&model)
}

/// Maps the model at `path`, makes the material at `latent` and runs `use_it` on it.
pub fn with_material<T>(
    path: &Path,
    latent: &[f64],
    options: MaterialOptions,
    use_it: impl FnOnce(&Material<'_, EXACT_CAPACITY>) -> Result<T>,
) -> Result<T> {
    with_model(path, false, |model| {
        let mut scratch = vec![0.0; model.material_count()];
        let m = Material::new_with_scratch(model, latent, options, &mut scratch)
            .map_err(|e| Error::core(path.display(), e))?;
        use_it(&m)
    })
}
