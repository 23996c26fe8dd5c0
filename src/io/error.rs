//! The error every reader and writer returns: which file, where in it, what was expected.

use std::fmt;
use std::path::PathBuf;

/// A position in a file, for error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum At {
    Line(usize),
    Byte(u64),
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

#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("{}: cannot read: {source}", path.display())]
    Open { path: PathBuf, source: std::io::Error },
    #[error("{}{}{at}: {message}", path.display(), if matches!(at, At::Whole) { "" } else { ": " })]
    Malformed { path: PathBuf, at: At, message: String },
    #[error("{}: unknown file type (expected one of: {expected})", path.display())]
    UnknownFormat { path: PathBuf, expected: &'static str },
    #[error("{}: cannot write: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
}

impl IoError {
    pub fn malformed(path: impl Into<PathBuf>, at: At, message: impl Into<String>) -> Self {
        IoError::Malformed { path: path.into(), at, message: message.into() }
    }
}
