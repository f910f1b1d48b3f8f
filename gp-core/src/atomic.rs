//! Atomic file writes (feature `std`): a temporary file created with `create_new` in the
//! target's folder, flushed and synced, then renamed over the target, so that a reader never sees
//! a half-written file and a failed write leaves the old one. gp-train and libgpbrdf both write
//! through [`write_atomically`].

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary beside `path`: `.NAME.PID.K.tmp`, unique within the process.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let unique = COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(std::format!(".{name}.{}.{unique}.tmp", std::process::id()))
}

/// Writes `path` atomically with the bytes `write` produces (through a 1 MiB buffer; the writer
/// can seek). On any error the temporary is removed and the target is untouched.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let tmp = temporary_path(path);
    let result = (|| {
        let file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}
