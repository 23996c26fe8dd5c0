//! The plain types that flow between stages: a triangle surface and a tetrahedral mesh.

use std::path::PathBuf;

/// A colour texture image (RGB, 8 bits per channel) and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub image: image::RgbImage,
    /// The file it was read from, if any (an OBJ writer refers to it).
    pub source: Option<PathBuf>,
}

/// A triangle surface: vertices `v`, triangles `f` (indices into `v`, counter-clockwise
/// seen from outside), and optional colour: per-vertex RGB, or per-corner UVs into a texture.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceMesh {
    pub v: Vec<[f64; 3]>,
    pub f: Vec<[u32; 3]>,
    /// One RGB colour per vertex.
    pub colour: Option<Vec<[u8; 3]>>,
    /// Texture coordinates per triangle corner (`uv[t][k]` for corner `k` of `f[t]`),
    /// origin at the image's bottom-left as in OBJ and PLY.
    pub uv: Option<Vec<[[f64; 2]; 3]>>,
    pub texture: Option<Texture>,
}

impl SurfaceMesh {
    /// A surface with geometry only.
    pub fn new(v: Vec<[f64; 3]>, f: Vec<[u32; 3]>) -> Self {
        Self { v, f, ..Default::default() }
    }

    /// True if colour can be looked up: per-vertex colours, or UVs with a texture.
    pub fn has_colour(&self) -> bool {
        self.colour.is_some() || (self.uv.is_some() && self.texture.is_some())
    }

    /// Axis-aligned bounding box `(min, max)`; `None` for an empty mesh.
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        bounding_box(&self.v)
    }
}

/// A tetrahedral mesh: points `p`, tets `t` (positively oriented), a tag per tet, and the
/// boundary faces `faces` (outward) with a tag each (0 = skin, otherwise an electrode ID).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TetMesh {
    pub p: Vec<[f64; 3]>,
    pub t: Vec<[u32; 4]>,
    pub tet_tag: Vec<i32>,
    pub faces: Vec<[u32; 3]>,
    pub face_tag: Vec<i32>,
}

/// Axis-aligned bounding box of a point set; `None` if it is empty.
pub fn bounding_box(points: &[[f64; 3]]) -> Option<([f64; 3], [f64; 3])> {
    let first = *points.first()?;
    let mut lo = first;
    let mut hi = first;
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    Some((lo, hi))
}
