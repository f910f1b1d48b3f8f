//! The error type of the `gp-train` library: every message names the file (and, for malformed
//! contents, the byte offset) it is about, and says whether it was being read or written.

use std::path::PathBuf;

/// Everything that can go wrong while reading, generating or writing data.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading a file (an input, a model, an image) or a folder failed.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// Writing an output failed (the file, its temporary, or standard output).
    #[error("{}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// A file's contents are malformed.
    #[error("{}: {message} (at byte offset {offset})", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// Byte offset of the problem.
        offset: u64,
        /// What is wrong.
        message: String,
    },
    /// An argument is out of range or malformed.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// `gp-core` rejected a shape, table or direction.
    #[error("{context}: {source}")]
    Core {
        /// What was being done.
        context: String,
        /// The core error.
        #[source]
        source: gp_core::Error,
    },
    /// The inputs, each valid on its own, cannot be used together (no bin measured in all).
    #[error("inputs: {0}")]
    Inputs(String),
    /// A computation broke down (the kernel matrix stayed singular through the jitter ladder).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A failure that no input or argument explains (a serialiser refusing a value that gp-train
    /// itself built): a bug to report.
    #[error("internal error: {0}")]
    Internal(String),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Reading `path` failed.
    pub fn read(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Read {
            path: path.into(),
            source,
        }
    }

    /// Writing `path` failed.
    pub fn write(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Write {
            path: path.into(),
            source,
        }
    }

    /// A format error in `path` at `offset`.
    pub fn format(path: impl Into<PathBuf>, offset: u64, message: impl Into<String>) -> Self {
        Error::Format {
            path: path.into(),
            offset,
            message: message.into(),
        }
    }

    /// `gp-core` rejected something while `context` (usually a file) was being used.
    pub fn core(context: impl std::fmt::Display, source: gp_core::Error) -> Self {
        Error::Core {
            context: context.to_string(),
            source,
        }
    }

    /// Carries this error through an [`std::io::Write`] or [`std::io::Read`] implementation
    /// (e.g. an input that fails while an output is being written); [`Error::from_io`] gets it
    /// back unchanged.
    pub fn into_io(self) -> std::io::Error {
        std::io::Error::other(self)
    }

    /// The error `into_io` carried, or `otherwise(e)` for a plain I/O error.
    pub fn from_io(e: std::io::Error, otherwise: impl FnOnce(std::io::Error) -> Error) -> Error {
        if !e.get_ref().is_some_and(|inner| inner.is::<Error>()) {
            return otherwise(e);
        }
        match e.into_inner().map(|inner| inner.downcast::<Error>()) {
            Some(Ok(carried)) => *carried,
            // Checked just above to carry an Error; kept as an error rather than a panic.
            _ => Error::Internal("an I/O error lost the error it carried".into()),
        }
    }
}
