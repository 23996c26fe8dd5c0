//! The domain as a level set: signed distance to a closed surface, negative inside, and the
//! closest surface point. Backed by parry's BVH over the triangles with pseudo-normals for
//! the sign (thread-safe, so one instance serves all workers); the tests check it against
//! VTK's `vtkImplicitPolyDataDistance`.

use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Vector;
use parry3d_f64::query::{PointQuery, PointQueryWithLocation};
use parry3d_f64::shape::{TriMesh, TriMeshFlags, TrianglePointLocation};

use crate::geometry::orient::signed_volume;

/// Why a signed distance cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LevelSetError {
    /// parry refused the triangles (the message says why).
    #[error("the surface cannot serve as a level set: {0}")]
    Surface(String),
    /// The surface is not closed: it has open edges (in `loops` loops) or non-manifold ones.
    #[error("the surface is not closed ({}), so it has no inside to mesh. Fix it first (`eitmesh fix SURFACE --out fixed.vtp` clips the base, caps it and fills the holes), then mesh the fixed surface with --fixed-surface, or use `eitmesh run`", what_is_open(*boundary_edges, *loops, *non_manifold))]
    Open {
        /// Edges of one triangle only.
        boundary_edges: usize,
        /// The open loops they make.
        loops: usize,
        /// Edges of more than two triangles.
        non_manifold: usize,
    },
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

/// Signed distance to a closed triangle surface: negative inside.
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
        let edges = crate::geometry::topology::topology(v.len(), f);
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

    /// Signed distance from `p` to the surface (negative inside).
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

    /// Signed distance from `p`, exact only within `bound` of the surface; farther, a value beyond `bound` with the right sign.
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

/// The triangles within `reach` of `centre`: a search round there, kept for the points that
/// come after it nearby. Empty until a first search.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Nearby {
    centre: [f64; 3],
    reach: f64,
    triangles: Vec<u32>,
}

/// At most this many triangles are kept round a point (the reach shrinks until they fit).
const NEARBY_TRIANGLES: usize = 12;

impl LevelSet {
    /// As `query_within`, answered from the triangles `nearby` lists where they must hold
    /// the nearest: a triangle left out lies farther than its reach from its centre, so
    /// more than reach − |p − centre| from `p`. Elsewhere a full search, which also gives
    /// the list round `p` (within `reach` of it, less if more than `NEARBY_TRIANGLES` come
    /// that near) to keep in place of `nearby`. The same answer as `query` but for the
    /// choice between triangles equally near.
    pub fn query_nearby(&self, p: [f64; 3], bound: f64, reach: f64, nearby: &Nearby) -> ((f64, [f64; 3]), Option<Nearby>) {
        let q = Vector::new(p[0], p[1], p[2]);
        let off = crate::geometry::vec3::sq(crate::geometry::vec3::sub(p, nearby.centre)).sqrt();
        if off < nearby.reach {
            let best = nearby
                .triangles
                .iter()
                .map(|&t| {
                    let (proj, location) = self.mesh.triangle(t).project_local_point_and_get_location(q, false);
                    ((proj.point - q).length(), t, proj, location)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            // (Less a hair for rounding.)
            if let Some((d, t, proj, location)) = best.filter(|b| off + b.0 <= nearby.reach * (1.0 - 1e-9)) {
                if let Some(inside) = self.inside_at(q, proj.point, t, location) {
                    return ((if inside { -d } else { d }, [proj.point.x, proj.point.y, proj.point.z]), None);
                }
            }
        }
        let answer = self.query_within(p, bound);
        // (None lies within reach of a point farther than that from the surface.)
        let around = if answer.0.abs() <= reach { self.nearby(p, reach) } else { Nearby::default() };
        (answer, Some(around))
    }

    /// The triangles within `reach` of `p` (or a smaller reach, if more than
    /// `NEARBY_TRIANGLES` come that near).
    fn nearby(&self, p: [f64; 3], mut reach: f64) -> Nearby {
        let q = Vector::new(p[0], p[1], p[2]);
        let r = Vector::splat(reach);
        let mut near: Vec<(f64, u32)> = self
            .mesh
            .bvh()
            .intersect_aabb(&Aabb::new(q - r, q + r))
            .map(|t| (self.mesh.triangle(t).project_local_point(q, false).point.distance(q), t))
            .filter(|&(d, _)| d <= reach)
            .collect();
        while near.len() > NEARBY_TRIANGLES {
            reach *= 0.5;
            near.retain(|&(d, _)| d <= reach);
        }
        let mut triangles: Vec<u32> = near.into_iter().map(|(_, t)| t).collect();
        triangles.sort_unstable();
        Nearby { centre: p, reach, triangles }
    }

    /// Whether `q`, projected to `at` on triangle `t` where `location` says, lies inside:
    /// behind the outward pseudo-normal there, as parry's search decides (none if parry
    /// keeps no pseudo-normals: the full search decides then).
    fn inside_at(&self, q: Vector, at: Vector, t: u32, location: TrianglePointLocation) -> Option<bool> {
        let normals = self.mesh.pseudo_normals_if_oriented()?;
        let normal = match location {
            TrianglePointLocation::OnFace(..) | TrianglePointLocation::OnSolid => self.mesh.triangle(t).scaled_normal(),
            TrianglePointLocation::OnEdge(i, _) => *normals.edges_pseudo_normal.get(t as usize)?.get(i as usize)?,
            TrianglePointLocation::OnVertex(i) => *normals.vertices_pseudo_normal.get(*self.mesh.indices().get(t as usize)?.get(i as usize)? as usize)?,
        };
        Some((q - at).dot(normal) <= 0.0)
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
        let ball = crate::geometry::icosphere::icosphere(1.0, 2);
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
        let ball = crate::geometry::icosphere::icosphere(1.0, 3);
        let ls = LevelSet::new(&ball.v, &ball.f).expect("a closed ball");
        let mut draw = crate::testing::uniform(99);
        let mut next = || draw() * 3.0 - 1.5;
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

    #[test]
    fn a_query_from_the_triangles_nearby_answers_as_the_full_one() {
        // Points walking about a bumpy closed surface, just inside and outside it, each
        // answered from the triangles round where it was last searched for in full.
        let mut ball = crate::geometry::icosphere::icosphere(1.0, 3);
        for x in &mut ball.v {
            let s = 1.0 + 0.1 * (5.0 * x[0]).sin() * (4.0 * x[1]).cos();
            *x = x.map(|c| c * s);
        }
        let ls = LevelSet::new(&ball.v, &ball.f).expect("a closed surface");
        let mut draw = crate::testing::uniform(7);
        let mut next = || draw() - 0.5;
        let (mut listed, mut searched) = (0, 0);
        for _ in 0..40 {
            let mut x = ls.query([next(), next(), next()].map(|c| 3.0 * c)).1;
            let mut nearby = Nearby::default();
            for _ in 0..100 {
                x = [x[0] + 0.04 * next(), x[1] + 0.04 * next(), x[2] + 0.04 * next()];
                let full = ls.query(x);
                let (answer, around) = ls.query_nearby(x, full.0.abs() + 0.1, 0.1, &nearby);
                // The same but for triangles equally near (a hair apart).
                assert!(
                    (answer.0 - full.0).abs() < 1e-12 && crate::geometry::vec3::sq(crate::geometry::vec3::sub(answer.1, full.1)) < 1e-24,
                    "at {x:?}: {answer:?} against {full:?}"
                );
                match around {
                    Some(around) => {
                        searched += 1;
                        assert!(around.reach <= 0.1 && around.triangles.len() <= NEARBY_TRIANGLES, "{around:?}");
                        nearby = around;
                    }
                    None => listed += 1,
                }
                // Back near the surface, as the spring puts its nodes.
                if answer.0 > 0.0 {
                    x = answer.1;
                }
            }
        }
        assert!(listed > 1000 && searched > 400, "{listed} answered from the list, {searched} searched for in full");
    }
}
