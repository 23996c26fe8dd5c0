//! TetGen 1.5 as a reference mesher (feature `reference`; TetGen is AGPL-3, never in the
//! default build). TetGen keeps global state and is not thread-safe: calls are serialised.

use std::sync::Mutex;

#[cxx::bridge(namespace = "eitmesh::tetgen")]
mod ffi {
    struct TetArrays {
        points: Vec<f64>,
        tets: Vec<u32>,
    }

    unsafe extern "C++" {
        include!("eitmesh/cpp/tetgen_bridge.h");
        fn delaunay(points: &[f64]) -> Result<TetArrays>;
        fn mesh_surface(points: &[f64], tris: &[u32], switches: &str) -> Result<TetArrays>;
        fn self_intersections(points: &[f64], tris: &[u32]) -> Result<Vec<u32>>;
    }
}

static LOCK: Mutex<()> = Mutex::new(());

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct TetgenError(pub String);

impl From<cxx::Exception> for TetgenError {
    fn from(e: cxx::Exception) -> Self {
        TetgenError(e.what().to_string())
    }
}

/// Quality settings for [`mesh_surface`], written out as TetGen's switches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// Radius-edge ratio bound (`-q`), e.g. 1.414.
    pub radius_edge: f64,
    /// Maximum tet volume (`-a`), if any.
    pub max_volume: Option<f64>,
    /// Keep the input surface triangles unsplit (`-Y`).
    pub keep_surface: bool,
}

impl Quality {
    fn switches(&self) -> String {
        let mut s = format!("pq{}", self.radius_edge);
        if let Some(a) = self.max_volume {
            s.push_str(&format!("a{a}"));
        }
        if self.keep_surface {
            s.push('Y');
        }
        s.push('Q');
        s
    }
}

fn split(a: ffi::TetArrays) -> (Vec<[f64; 3]>, Vec<[u32; 4]>) {
    (a.points.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(), a.tets.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
}

/// Delaunay tetrahedralisation of a point set (TetGen's default, no switches but quiet).
pub fn delaunay(points: &[[f64; 3]]) -> Result<Vec<[u32; 4]>, TetgenError> {
    let _guard = LOCK.lock().unwrap_or_else(|p| p.into_inner());
    Ok(split(ffi::delaunay(points.as_flattened())?).1)
}

/// Quality tetrahedral mesh of the closed surface `(v, f)`. The surface is first checked for
/// self-intersections (TetGen crashes on them), which are an error naming the faces.
pub fn mesh_surface(v: &[[f64; 3]], f: &[[u32; 3]], quality: Quality) -> Result<(Vec<[f64; 3]>, Vec<[u32; 4]>), TetgenError> {
    let _guard = LOCK.lock().unwrap_or_else(|p| p.into_inner());
    let bad = ffi::self_intersections(v.as_flattened(), f.as_flattened())?;
    if !bad.is_empty() {
        return Err(TetgenError(format!("the surface intersects itself ({} faces involved, e.g. vertices {:?})", bad.len() / 3, &bad[..3])));
    }
    Ok(split(ffi::mesh_surface(v.as_flattened(), f.as_flattened(), &quality.switches())?))
}
