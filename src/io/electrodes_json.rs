//! `electrodes.json`: the electrode set, written atomically, read back for meshing.

use std::path::Path;

use crate::io::atomic::write_atomic;
use crate::io::error::{At, IoError};
use crate::mesh::ElectrodeSet;

/// Writes `electrodes.json`.
pub fn write_electrodes(path: &Path, set: &ElectrodeSet) -> Result<(), IoError> {
    let json = serde_json::to_string_pretty(set).expect("electrodes serialise");
    write_atomic(path, |w| std::io::Write::write_all(w, json.as_bytes()))
}

/// Reads `electrodes.json`.
pub fn read_electrodes(path: &Path) -> Result<ElectrodeSet, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Open { path: path.into(), source })?;
    serde_json::from_str(&text).map_err(|e| IoError::malformed(path, At::Line(e.line()), format!("not an electrodes.json: {e}")))
}
