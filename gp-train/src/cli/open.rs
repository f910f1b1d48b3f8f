//! Opening a model file: the one place that reads a `.gpb`, validates it once and lends the
//! [`gp_core::Model`] (which borrows the bytes) to a command, and that makes the material at a
//! latent point for commands that need one.

use std::path::Path;

use gp_core::material::EXACT_CAPACITY;
use gp_core::{Material, MaterialOptions, Model};

use crate::cli::args::parse_latent;
use crate::error::{Error, Result};

/// Reads the model at `path` whole, validates it (`verify`: also the payload checksum) and runs
/// `use_it` on it.
pub fn with_model<T>(
    path: &Path,
    verify: bool,
    use_it: impl FnOnce(&Model<'_>) -> Result<T>,
) -> Result<T> {
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    let model = Model::from_bytes(&bytes).map_err(|e| Error::core(path.display(), e))?;
    if verify {
        model
            .verify_payload()
            .map_err(|e| Error::core(path.display(), e))?;
    }
    use_it(&model)
}

/// Reads the model at `path`, makes the material at `latent` (comma-separated) and runs
/// `use_it` on it.
pub fn with_material<T>(
    path: &Path,
    latent: &str,
    options: MaterialOptions,
    use_it: impl FnOnce(&Material<'_, EXACT_CAPACITY>) -> Result<T>,
) -> Result<T> {
    let latent = parse_latent(latent)?;
    with_model(path, false, |model| {
        let mut scratch = vec![0.0; model.material_count()];
        let m = Material::new_with_scratch(model, &latent, options, &mut scratch)
            .map_err(|e| Error::core(path.display(), e))?;
        use_it(&m)
    })
}
