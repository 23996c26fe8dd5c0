//! CGAL 5.5 as a reference (feature `reference`; Mesh_3 is GPL-3, never in the default
//! build): `Delaunay_triangulation_3` of a point set, and Mesh_3 of a closed surface.

#[cxx::bridge(namespace = "eitmesh::cgal")]
mod ffi {
    struct CgalTets {
        points: Vec<f64>,
        tets: Vec<u32>,
    }

    /// Mesh_3 criteria (lengths in the surface's units, angle in degrees).
    #[derive(Debug, Clone, Copy, PartialEq)]
    struct Mesh3Criteria {
        facet_angle: f64,
        facet_size: f64,
        facet_distance: f64,
        cell_radius_edge_ratio: f64,
        cell_size: f64,
    }

    unsafe extern "C++" {
        include!("eitmesh/cpp/cgal_bridge.h");
        fn delaunay(points: &[f64]) -> Result<CgalTets>;
        fn mesh3(points: &[f64], tris: &[u32], criteria: &Mesh3Criteria) -> Result<CgalTets>;
    }
}

pub use ffi::Mesh3Criteria;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("CGAL: {0}")]
pub struct CgalError(pub String);

impl From<cxx::Exception> for CgalError {
    fn from(e: cxx::Exception) -> Self {
        CgalError(e.what().to_string())
    }
}

impl Mesh3Criteria {
    /// Criteria for a target edge length `h`: CGAL's sizes are circumradii, so a facet of
    /// edge h has size h/√3 and a regular tet of edge h has size h·√(3/8).
    pub fn for_size(h: f64) -> Self {
        Mesh3Criteria {
            facet_angle: 25.0,
            facet_size: h / 3f64.sqrt(),
            facet_distance: h / 20.0,
            cell_radius_edge_ratio: 3.0,
            cell_size: h * (3.0f64 / 8.0).sqrt(),
        }
    }
}

/// The finite tets of the Delaunay triangulation of `points` (indices into `points`).
pub fn delaunay(points: &[[f64; 3]]) -> Result<Vec<[u32; 4]>, CgalError> {
    let r = ffi::delaunay(points.as_flattened())?;
    Ok(r.tets.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
}

/// Mesh_3 (with perturb and exude) of the closed surface `(v, f)`: points and tets.
pub fn mesh3(v: &[[f64; 3]], f: &[[u32; 3]], criteria: Mesh3Criteria) -> Result<(Vec<[f64; 3]>, Vec<[u32; 4]>), CgalError> {
    let r = ffi::mesh3(v.as_flattened(), f.as_flattened(), &criteria)?;
    Ok((r.points.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(), r.tets.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect()))
}
