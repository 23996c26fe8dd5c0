//! The error every reader and writer returns: which file, where in it, what was expected.

use std::fmt;
use std::path::PathBuf;

/// A position in a file, for error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum At {
    /// At this line (1-based).
    Line(usize),
    /// At this byte offset.
    Byte(u64),
    /// In the file as a whole.
    Whole,
}

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            At::Line(n) => write!(f, "line {n}"),
            At::Byte(n) => write!(f, "byte {n}"),
            At::Whole => Ok(()),
        }
    }
}

/// What went wrong reading or writing a file.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file could not be opened.
    #[error("{}: cannot read: {source}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file does not hold what its format promises, at `at`.
    #[error("{}{}{at}: {message}", path.display(), if matches!(at, At::Whole) { "" } else { ": " })]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Where in it.
        at: At,
        /// What was found and what was expected.
        message: String,
    },
    /// The extension names no format this reader knows.
    #[error("{}: unknown file type (expected one of: {expected})", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The formats known.
        expected: &'static str,
    },
    /// The file could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

impl IoError {
    /// A malformed-file error.
    pub fn malformed(path: impl Into<PathBuf>, at: At, message: impl Into<String>) -> Self {
        IoError::Malformed { path: path.into(), at, message: message.into() }
    }
}
