//! cxx declarations for the VTK bridge (`cpp/vtk_bridge.cc`) and a safe Rust face on them.
//!
//! Arrays in, arrays out: vertices as `[f64; 3]`, triangles as `[u32; 3]`. No VTK object
//! escapes; C++ exceptions come back as [`VtkError`].

use std::fmt;

#[cxx::bridge(namespace = "eitmesh::vtk")]
mod ffi {
    /// A triangle surface as flat arrays.
    struct PolyArrays {
        points: Vec<f64>,
        tris: Vec<u32>,
    }

    /// One data array read by VTK; `association` 0 = point data, 1 = cell data, 2 = the data
    /// set's numeric FieldData, 3 = its string FieldData (the bytes of the first string).
    struct VtkArray {
        name: String,
        association: u8,
        components: i32,
        values: Vec<f64>,
    }

    /// What one of VTK's readers made of a file: points, cells (offsets into
    /// connectivity, VTK cell type codes), numeric arrays; image dimensions for images.
    struct VtkData {
        points: Vec<f64>,
        offsets: Vec<i64>,
        connectivity: Vec<i64>,
        cell_types: Vec<u8>,
        arrays: Vec<VtkArray>,
        image_dimensions: Vec<i32>,
    }

    unsafe extern "C++" {
        include!("eitmesh/cpp/vtk_bridge.h");

        type Distance;

        fn fill_holes(points: &[f64], tris: &[u32], max_hole_size: f64) -> Result<PolyArrays>;
        fn clip_plane(points: &[f64], tris: &[u32], origin: &[f64], normal: &[f64]) -> Result<PolyArrays>;
        fn read_file(path: &str) -> Result<VtkData>;
        fn new_distance(points: &[f64], tris: &[u32]) -> Result<UniquePtr<Distance>>;
        fn evaluate_distance(d: Pin<&mut Distance>, xyz: &[f64], out: &mut [f64]) -> Result<()>;
    }
}

pub use ffi::{VtkArray, VtkData};

/// An error reported by VTK (or by the bridge's argument checks).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("VTK: {0}")]
pub struct VtkError(pub String);

impl From<cxx::Exception> for VtkError {
    fn from(e: cxx::Exception) -> Self {
        VtkError(e.what().to_string())
    }
}

fn flat_points(v: &[[f64; 3]]) -> &[f64] {
    v.as_flattened()
}

fn flat_tris(f: &[[u32; 3]]) -> &[u32] {
    f.as_flattened()
}

fn unflatten(p: ffi::PolyArrays) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let v = p.points.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let f = p.tris.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    (v, f)
}

/// Fills every hole whose bounding sphere is at most `max_hole_size` across
/// (`vtkFillHolesFilter`), returning the surface with the patches added.
pub fn fill_holes(v: &[[f64; 3]], f: &[[u32; 3]], max_hole_size: f64) -> Result<(Vec<[f64; 3]>, Vec<[u32; 3]>), VtkError> {
    Ok(unflatten(ffi::fill_holes(flat_points(v), flat_tris(f), max_hole_size)?))
}

/// Keeps the part of the surface on the side of the plane that `normal` points to
/// (`vtkClipPolyData` with a `vtkPlane`); cut triangles are split along the plane.
pub fn clip_plane(v: &[[f64; 3]], f: &[[u32; 3]], origin: [f64; 3], normal: [f64; 3]) -> Result<(Vec<[f64; 3]>, Vec<[u32; 3]>), VtkError> {
    Ok(unflatten(ffi::clip_plane(flat_points(v), flat_tris(f), &origin, &normal)?))
}

/// Reads a file with VTK's own reader for its extension (.vtp, .vtu, .obj, .ply, .stl,
/// .png, .jpg, .bmp): what ParaView would see.
pub fn read_file(path: &std::path::Path) -> Result<VtkData, VtkError> {
    let s = path.to_str().ok_or_else(|| VtkError(format!("path is not UTF-8: {}", path.display())))?;
    Ok(ffi::read_file(s)?)
}

/// Signed distance to a closed triangle surface (negative inside), by
/// `vtkImplicitPolyDataDistance`. Not thread-safe in VTK: make one per thread.
pub struct ImplicitDistance {
    inner: cxx::UniquePtr<ffi::Distance>,
}

// Safety: the VTK object is owned by this value alone and used through `&mut self`,
// so moving it to another thread is sound; it is deliberately not `Sync`.
unsafe impl Send for ImplicitDistance {}

impl fmt::Debug for ImplicitDistance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ImplicitDistance")
    }
}

impl ImplicitDistance {
    /// Builds the distance function of the surface `(v, f)`.
    pub fn new(v: &[[f64; 3]], f: &[[u32; 3]]) -> Result<Self, VtkError> {
        Ok(Self { inner: ffi::new_distance(flat_points(v), flat_tris(f))? })
    }

    /// Signed distances of `points`, written to `out` (same length).
    pub fn evaluate(&mut self, points: &[[f64; 3]], out: &mut [f64]) -> Result<(), VtkError> {
        ffi::evaluate_distance(self.inner.pin_mut(), points.as_flattened(), out)?;
        Ok(())
    }
}
