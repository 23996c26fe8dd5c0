//! The domain as a level set: signed distance to a closed surface, negative inside, and the
//! closest surface point. Backed by parry's BVH over the triangles with pseudo-normals for
//! the sign (thread-safe, so one instance serves all workers); the tests check it against
//! VTK's `vtkImplicitPolyDataDistance`.

use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};

use crate::surface::orient::signed_volume;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LevelSetError {
    #[error("the surface cannot serve as a level set: {0}")]
    Surface(String),
    #[error("the surface is not closed ({}), so it has no inside to mesh. Fix it first (`eitmesh fix SURFACE --out fixed.vtp` clips the base, caps it and fills the holes), then mesh the fixed surface with --fixed-surface, or use `eitmesh run`", what_is_open(*boundary_edges, *loops, *non_manifold))]
    Open { boundary_edges: usize, loops: usize, non_manifold: usize },
}

/// "184 edges on 1 open boundary loop", and the edges of more than two triangles if any.
fn what_is_open(boundary_edges: usize, loops: usize, non_manifold: usize) -> String {
    let plural = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let mut parts = Vec::new();
    if boundary_edges > 0 {
        parts.push(format!("{} on {}", plural(boundary_edges, "edge", "edges"), plural(loops, "open boundary loop", "open boundary loops")));
    }
    if non_manifold > 0 {
        parts.push(format!("{} shared by more than two triangles", plural(non_manifold, "edge", "edges")));
    }
    parts.join(", ")
}

pub struct LevelSet {
    mesh: TriMesh,
}

impl std::fmt::Debug for LevelSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LevelSet({} triangles)", self.mesh.indices().len())
    }
}

impl LevelSet {
    /// The level set of the closed surface `(v, f)`; inward-facing surfaces are turned round.
    pub fn new(v: &[[f64; 3]], f: &[[u32; 3]]) -> Result<LevelSet, LevelSetError> {
        let edges = crate::surface::topology::topology(v.len(), f);
        if edges.boundary_edges > 0 || edges.non_manifold_edges > 0 {
            return Err(LevelSetError::Open { boundary_edges: edges.boundary_edges, loops: edges.boundary_loops, non_manifold: edges.non_manifold_edges });
        }
        let inward = signed_volume(v, f) < 0.0;
        let verts: Vec<Vector> = v.iter().map(|p| Vector::new(p[0], p[1], p[2])).collect();
        let tris: Vec<[u32; 3]> = f.iter().map(|t| if inward { [t[0], t[2], t[1]] } else { *t }).collect();
        let mesh = TriMesh::with_flags(verts, tris, TriMeshFlags::ORIENTED).map_err(|e| LevelSetError::Surface(format!("{e:?}")))?;
        Ok(LevelSet { mesh })
    }

    /// Signed distance (negative inside) and the closest surface point.
    pub fn query(&self, p: [f64; 3]) -> (f64, [f64; 3]) {
        let q = Vector::new(p[0], p[1], p[2]);
        signed(self.mesh.project_local_point(q, false), q)
    }

    pub fn distance(&self, p: [f64; 3]) -> f64 {
        self.query(p).0
    }

    /// As `query`, for a point known to lie within `bound` of the surface: the search then
    /// passes over the parts of the surface farther away. The same answer as `query`'s
    /// (parry's search visits the same triangles in the same order, less those farther than
    /// the bound); a bound that is too small costs a second, full search.
    pub fn query_within(&self, p: [f64; 3], bound: f64) -> (f64, [f64; 3]) {
        self.nearest(p, bound).unwrap_or_else(|| self.query(p))
    }

    pub fn distance_within(&self, p: [f64; 3], bound: f64) -> f64 {
        self.query_within(p, bound).0
    }

    /// Whether `p` lies within `r` of the surface (`distance(p).abs() <= r`), searching
    /// only the parts of the surface that near.
    pub fn is_within(&self, p: [f64; 3], r: f64) -> bool {
        self.nearest(p, r).is_some_and(|(d, _)| d.abs() <= r)
    }

    /// The signed distance and closest point if the surface comes within `bound` of `p`
    /// (searched a hair farther, for rounding).
    fn nearest(&self, p: [f64; 3], bound: f64) -> Option<(f64, [f64; 3])> {
        let q = Vector::new(p[0], p[1], p[2]);
        self.mesh.project_local_point_with_max_dist(q, false, bound * (1.0 + 1e-9) + 1e-12).map(|proj| signed(proj, q))
    }
}

/// The signed distance from `q` of its projection, and the point projected to.
fn signed(proj: parry3d_f64::query::PointProjection, q: Vector) -> (f64, [f64; 3]) {
    let d = (proj.point - q).length();
    (if proj.is_inside { -d } else { d }, [proj.point.x, proj.point.y, proj.point.z])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_open_or_non_manifold_surface_is_refused() {
        let ball = crate::surface::icosphere::icosphere(1.0, 2);
        let mut open = ball.f.clone();
        open.swap_remove(7);
        assert_eq!(LevelSet::new(&ball.v, &open).unwrap_err(), LevelSetError::Open { boundary_edges: 3, loops: 1, non_manifold: 0 });
        // A fin: a third triangle on one of the ball's edges.
        let mut v = ball.v.clone();
        v.push([3.0, 3.0, 3.0]);
        let [a, b, _] = ball.f[0];
        let mut fin = ball.f.clone();
        fin.push([a, b, v.len() as u32 - 1]);
        let err = LevelSet::new(&v, &fin).unwrap_err();
        assert_eq!(err, LevelSetError::Open { boundary_edges: 2, loops: 1, non_manifold: 1 });
        assert!(err.to_string().contains("2 edges on 1 open boundary loop, 1 edge shared by more than two triangles"), "{err}");
        assert!(LevelSet::new(&ball.v, &ball.f).is_ok());
    }

    #[test]
    fn a_bounded_query_answers_as_the_full_one_whatever_the_bound() {
        let ball = crate::surface::icosphere::icosphere(1.0, 3);
        let ls = LevelSet::new(&ball.v, &ball.f).expect("a closed ball");
        let mut state = 99u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 3.0 - 1.5
        };
        let mut inside = 0;
        for _ in 0..2000 {
            let x = [next(), next(), next()];
            let full = ls.query(x);
            inside += usize::from(full.0 < 0.0);
            // A bound just right, loose, and too small (the full search again).
            for bound in [full.0.abs(), full.0.abs() + 0.5, 0.5 * full.0.abs()] {
                assert_eq!(ls.query_within(x, bound), full, "at {x:?} within {bound}");
                assert_eq!(ls.is_within(x, bound), full.0.abs() <= bound, "at {x:?} within {bound}");
            }
        }
        assert!(inside > 200 && inside < 1800, "{inside} of the points inside");
    }
}
