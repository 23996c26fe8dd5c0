//! Writes a file all at once or not at all: to a temporary file beside it, then a rename.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::io::error::IoError;

/// Calls `fill` with a buffered writer on a temporary file next to `path`, then renames it
/// to `path`. On any error the temporary file is removed and `path` is left untouched.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<(), IoError> {
    let tmp = temp_path(path);
    let result = (|| {
        let file = File::create(&tmp)?;
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        IoError::Write { path: path.to_path_buf(), source }
    })
}

/// Fails now if `path` could not be written later (its folder missing or read-only, or a
/// folder in its place): checked before long work, by making and removing its temporary file.
pub fn check_writable(path: &Path) -> Result<(), IoError> {
    if path.is_dir() {
        return Err(IoError::Write { path: path.into(), source: std::io::Error::other("a folder has this name") });
    }
    let tmp = temp_path(path);
    File::create(&tmp).map_err(|source| IoError::Write { path: path.into(), source })?;
    let _ = std::fs::remove_file(&tmp);
    Ok(())
}

/// Every temporary name handed out, for [`remove_temporaries`].
static TEMPORARIES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// The temporary file beside `path` that a write goes to first.
pub(crate) fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let mut names = TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner());
    if !names.contains(&tmp) {
        names.push(tmp.clone());
    }
    tmp
}

/// Removes the temporary files of writes still under way (those done were renamed): for a
/// process stopped by a signal.
pub fn remove_temporaries() {
    for tmp in TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        let _ = std::fs::remove_file(tmp);
    }
}
