//! Helpers shared by the end-to-end tests in `tests/tests/`.

use std::path::{Path, PathBuf};

/// A fresh scratch folder for one test (removed and recreated), unique per process and tag.
pub fn scratch_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gpbrdf-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary folder is writable");
    dir
}

/// The NBRDF networks: `$GPBRDF_NBRDF_DIR`, else `../shared/data/merl-nbrdf` beside the
/// repository. `None`, with a SKIPPED message, when the folder is absent.
pub fn nbrdf_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("GPBRDF_NBRDF_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/merl-nbrdf")
        });
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "SKIPPED: NBRDF networks not found at {} (set GPBRDF_NBRDF_DIR)",
            dir.display()
        );
        None
    }
}
