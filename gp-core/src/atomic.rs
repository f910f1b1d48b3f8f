//! Atomic file writes (feature `std`): a temporary file created with `create_new` in the
//! target's folder, flushed and synced, then renamed over the target, so that a reader never sees
//! a half-written file and a failed write leaves the old one. gp-train and libgpbrdf both write
//! through [`write_atomically`].
//!
//! A process killed while writing (SIGKILL, power loss) leaves its temporary behind; the next
//! write of the same target removes the temporaries of processes that no longer run (on Linux,
//! where `/proc` tells; elsewhere they stay).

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
    remove_stale_temporaries(path);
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

/// The process id in a temporary's name `.NAME.PID.K.tmp` of target `name`, if it is one.
fn temporary_owner(file: &str, name: &str) -> Option<u32> {
    let middle = file
        .strip_prefix('.')?
        .strip_prefix(name)?
        .strip_prefix('.')?
        .strip_suffix(".tmp")?;
    let (pid, k) = middle.split_once('.')?;
    if k.is_empty() || !k.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// Removes the temporaries of `path` left by processes that no longer run.
fn remove_stale_temporaries(path: &Path) {
    if !cfg!(target_os = "linux") {
        return;
    }
    let (Some(name), Some(dir)) = (path.file_name(), path.parent()) else {
        return;
    };
    let name = name.to_string_lossy();
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(pid) = temporary_owner(&file.to_string_lossy(), &name) else {
            continue;
        };
        if pid != me && !Path::new(&std::format!("/proc/{pid}")).exists() {
            let _ = fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_parse() {
        assert_eq!(temporary_owner(".m.gpb.123.0.tmp", "m.gpb"), Some(123));
        assert_eq!(temporary_owner(".m.gpb.123.17.tmp", "m.gpb"), Some(123));
        assert_eq!(temporary_owner(".m.gpb.123.tmp", "m.gpb"), None);
        assert_eq!(temporary_owner(".other.123.0.tmp", "m.gpb"), None);
        assert_eq!(temporary_owner("m.gpb", "m.gpb"), None);
        assert_eq!(temporary_owner(".m.gpb.x.0.tmp", "m.gpb"), None);
    }
}
