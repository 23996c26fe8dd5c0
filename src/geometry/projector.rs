//! Closest points on a triangle surface (open or closed), with the triangle hit and its
//! barycentric coordinates: what the remesher projects onto, what colour is sampled from
//! and what the distance to the scan is measured against. parry's BVH, thread-safe.

use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{Polyline, TriMesh};

use crate::geometry::vec3::{sq, sub, P3};

/// Closest points on a triangle surface (a BVH over its triangles).
pub struct Projector {
    mesh: TriMesh,
}

/// Where a point lands on the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// The closest point.
    pub point: P3,
    /// Its distance from the query.
    pub distance: f64,
    /// The triangle it lies on.
    pub triangle: usize,
    /// Barycentric coordinates of `point` in `triangle` (corner order of `f`).
    pub bary: [f64; 3],
}

impl std::fmt::Debug for Projector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Projector({} triangles)", self.mesh.indices().len())
    }
}

impl Projector {
    /// `None` for a surface without triangles.
    pub fn new(v: &[P3], f: &[[u32; 3]]) -> Option<Projector> {
        let verts: Vec<Vector> = v.iter().map(|p| Vector::new(p[0], p[1], p[2])).collect();
        TriMesh::new(verts, f.to_vec()).ok().map(|mesh| Projector { mesh })
    }

    /// The closest point of the surface to `p`.
    pub fn project(&self, p: P3) -> Hit {
        let q = Vector::new(p[0], p[1], p[2]);
        let (proj, (tri, loc)) = self.mesh.project_local_point_and_get_location(q, false);
        let point = [proj.point.x, proj.point.y, proj.point.z];
        let b = loc.barycentric_coordinates().unwrap_or([1.0, 0.0, 0.0]);
        Hit { point, distance: sq(sub(point, p)).sqrt(), triangle: tri as usize, bary: b }
    }
}

/// Closest points on a set of segments (a feature line such as the cap's rim).
pub struct LineProjector {
    line: Option<Polyline>,
}

impl LineProjector {
    /// Closest points on the segments `segments` of `v`.
    pub fn new(v: &[P3], segments: &[[u32; 2]]) -> LineProjector {
        if segments.is_empty() {
            return LineProjector { line: None };
        }
        let verts: Vec<Vector> = v.iter().map(|p| Vector::new(p[0], p[1], p[2])).collect();
        LineProjector { line: Some(Polyline::new(verts, Some(segments.to_vec()))) }
    }

    /// The closest point of the segments to `p`.
    pub fn project(&self, p: P3) -> P3 {
        use parry3d_f64::query::PointQuery;
        match &self.line {
            Some(line) => {
                let q = line.project_local_point(Vector::new(p[0], p[1], p[2]), false).point;
                [q.x, q.y, q.z]
            }
            None => p,
        }
    }
}
