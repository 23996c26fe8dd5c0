//! Readers and writers, one file per format, all to and from [`crate::mesh`] types.

pub mod atomic;
pub mod electrodes_json;
pub mod error;
pub mod field;
pub mod mat;
pub mod msh;
pub mod npz;
pub mod obj;
pub mod off;
pub mod ply;
pub mod stl;
pub mod texture;
pub mod vtp;
pub mod vtu;

use std::path::Path;

pub use error::{At, IoError};
pub use field::{Field, FieldValues};

use crate::mesh::SurfaceMesh;

/// Reads a surface by its extension (.obj, .ply, .stl, .off, .vtp). `texture` gives the
/// texture image of an OBJ or PLY file that does not name one itself.
pub fn read_surface(path: &Path, texture: Option<&Path>) -> Result<SurfaceMesh, IoError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let mesh = match ext.as_deref() {
        Some("obj") => obj::read_obj(path, texture)?,
        Some("ply") => ply::read_ply(path, texture)?,
        Some("stl") => stl::read_stl(path)?,
        Some("off") => off::read_off(path)?,
        Some("vtp") => vtp::read_vtp(path)?,
        _ => return Err(IoError::UnknownFormat { path: path.into(), expected: ".obj, .ply, .stl, .off, .vtp" }),
    };
    warn_if_metres(path, &mesh);
    Ok(mesh)
}

/// Writes a surface by its extension (.vtp, .ply, .obj); per-vertex colour goes with it.
pub fn write_surface(path: &Path, mesh: &SurfaceMesh) -> Result<(), IoError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("vtp") => vtp::write_vtp(path, mesh, &[], &[]),
        Some("ply") => ply::write_ply(path, mesh, None),
        Some("obj") => obj::write_obj(path, mesh, None),
        _ => Err(IoError::UnknownFormat { path: path.into(), expected: ".vtp, .ply, .obj" }),
    }
}

/// Scans are in mm; a body part under half a metre across but under 1 unit suggests metres,
/// one under 40 units (a breast is 80-400 mm) centimetres.
fn warn_if_metres(path: &Path, mesh: &SurfaceMesh) {
    if let Some((lo, hi)) = mesh.bounding_box() {
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let (unit, factor) = match extent {
            e if e > 0.0 && e < 1.0 => ("metres", 1000),
            e if (1.0..40.0).contains(&e) => ("cm", 10),
            _ => return,
        };
        log::warn!(
            "{}: the surface is only {extent:.3} units across; eitmesh expects mm. If it is in {unit}, scale it by {factor} (lengths are kept in the file's units)",
            path.display()
        );
    }
}
