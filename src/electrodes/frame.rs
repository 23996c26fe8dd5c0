//! The breast's own frame, found from the shape: the base (the scan's open edge, or the
//! flattest side of a closed surface), the apex (nipple) farthest from it, and an axis from
//! a centre inside the breast through the apex. The projection is made about it.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::geometry::topology::edge_use;
use crate::mesh::SurfaceMesh;

use crate::geometry::vec3::P3;

#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Projection centre, inside the breast above the base.
    pub origin: P3,
    /// Unit axis from `origin` through the apex.
    pub axis: P3,
    /// Completes a right-handed frame: `e1 × e2 = axis`.
    pub e1: P3,
    pub e2: P3,
    pub apex: P3,
    /// Distance from origin to apex: the projection's scale.
    pub rho0: f64,
}

fn v3(p: P3) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

fn a3(v: Vector3<f64>) -> P3 {
    [v.x, v.y, v.z]
}

/// Unit normal of the least-squares plane through `pts` and their centroid.
fn plane_fit(pts: &[Vector3<f64>]) -> (Vector3<f64>, Vector3<f64>) {
    let g = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    let mut cov = Matrix3::zeros();
    for p in pts {
        let d = p - g;
        cov += d * d.transpose();
    }
    let eig = SymmetricEigen::new(cov);
    let k = (0..3).min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b])).unwrap_or(0);
    (g, eig.eigenvectors.column(k).into_owned())
}

/// The frame of `mesh`; `None` for an empty mesh.
pub fn breast_frame(mesh: &SurfaceMesh) -> Option<Frame> {
    if mesh.v.is_empty() || mesh.f.is_empty() {
        return None;
    }
    let all: Vec<Vector3<f64>> = mesh.v.iter().map(|&p| v3(p)).collect();
    let mean = all.iter().sum::<Vector3<f64>>() / all.len() as f64;
    let loop_vertices = largest_boundary_loop(mesh);
    let (base, mut n) = if loop_vertices.len() >= 3 {
        let pts: Vec<Vector3<f64>> = loop_vertices.iter().map(|&i| all[i as usize]).collect();
        let (g, n) = plane_fit(&pts);
        (g, if (mean - g).dot(&n) < 0.0 { -n } else { n })
    } else {
        // Closed: the thinnest direction, pointing to the side that reaches farthest (the apex).
        let (g, n) = plane_fit(&all);
        let reach = |d: Vector3<f64>| all.iter().map(|p| (p - g).dot(&d)).fold(f64::MIN, f64::max);
        (g, if reach(n) >= reach(-n) { n } else { -n })
    };
    n.normalize_mut();
    let base = if loop_vertices.len() >= 3 {
        base
    } else {
        // The lowest point along the axis stands for the base plane.
        let low = all.iter().map(|p| (p - base).dot(&n)).fold(f64::MAX, f64::min);
        base + n * low
    };
    let apex = *all.iter().max_by(|a, b| (*a - base).dot(&n).total_cmp(&(*b - base).dot(&n)))?;
    let height = (apex - base).dot(&n);
    let origin = base + n * (0.25 * height);
    let axis = (apex - origin).normalize();
    let helper = if axis.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let e1 = axis.cross(&helper).normalize();
    let e2 = axis.cross(&e1);
    Some(Frame { origin: a3(origin), axis: a3(axis), e1: a3(e1), e2: a3(e2), apex: a3(apex), rho0: (apex - origin).norm() })
}

impl Frame {
    /// The frame seen from below the base, half the breast's height under it: from there
    /// the chest beyond the fold, which the breast hides from `origin`, is in view.
    pub fn below(&self) -> Frame {
        // origin is a quarter of the height over the base, the apex the whole height.
        let height = self.rho0 / 0.75;
        let origin: P3 = std::array::from_fn(|k| self.origin[k] - 0.75 * height * self.axis[k]);
        let rho0 = (0..3).map(|k| (self.apex[k] - origin[k]).powi(2)).sum::<f64>().sqrt();
        Frame { origin, rho0, ..self.clone() }
    }
}

/// Vertices of the boundary component with the most edges (the scan's open base).
fn largest_boundary_loop(mesh: &SurfaceMesh) -> Vec<u32> {
    let uses = edge_use(&mesh.f);
    let mut adj: crate::hash::HashMap<u32, Vec<u32>> = crate::hash::HashMap::default();
    for (&(a, b), &n) in &uses {
        if n == 1 {
            adj.entry(a).or_default().push(b);
            adj.entry(b).or_default().push(a);
        }
    }
    let mut keys: Vec<u32> = adj.keys().copied().collect();
    keys.sort_unstable();
    let mut seen = crate::hash::HashSet::default();
    let mut best: Vec<u32> = Vec::new();
    for start in keys {
        if !seen.insert(start) {
            continue;
        }
        let mut comp = vec![start];
        let mut i = 0;
        while i < comp.len() {
            for &y in &adj[&comp[i]] {
                if seen.insert(y) {
                    comp.push(y);
                }
            }
            i += 1;
        }
        if comp.len() > best.len() {
            best = comp;
        }
    }
    best
}
