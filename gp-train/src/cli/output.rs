//! What every command's output goes through: report text on standard output, JSON reports, and
//! the optional JSON/PNG outputs of the reports.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Writes a command's report text; a failure is a write error on standard output.
pub fn report(out: &mut dyn Write, text: std::fmt::Arguments<'_>) -> Result<()> {
    out.write_fmt(text)
        .map_err(|e| Error::write(PathBuf::from("<stdout>"), e))
}

/// Writes a report as pretty JSON, atomically, and says so.
pub fn write_json(path: &Path, value: &impl serde::Serialize, out: &mut dyn Write) -> Result<()> {
    let text =
        serde_json::to_string_pretty(value).map_err(|e| Error::Internal(format!("report: {e}")))?;
    crate::io::atomic::write_bytes_atomically(path, text.as_bytes())?;
    report(out, format_args!("wrote {}\n", path.display()))
}

/// Where a report goes besides its table (`bench`, `evaluate`).
#[derive(Clone, Debug, Default)]
pub struct ReportOutputs {
    /// JSON report.
    pub json: Option<PathBuf>,
    /// PNG chart.
    pub png: Option<PathBuf>,
}
