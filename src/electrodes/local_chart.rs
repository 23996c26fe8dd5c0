//! A marker candidate's own picture: the surface round it drawn orthographically onto its
//! tangent plane. The breast-wide projection squeezes the skin near the open edge and on
//! the underside (a marker there may be a few pixels deep); in its tangent plane every
//! marker is a round disc at full resolution, wherever it sits on the breast.

use crate::electrodes::projection::{Projected, NO_TRIANGLE};
use crate::geometry::colour_transfer::colour_at;
use crate::geometry::vec3::{cross, dot, normalise, sub, P3};
use crate::mesh::SurfaceMesh;

/// The scan's triangles binned by centroid on a grid, to find those near a point.
pub struct TriangleGrid {
    cell: f64,
    /// Longest triangle edge: how far a triangle reaches beyond its centroid's cell.
    reach: f64,
    cells: crate::hash::HashMap<[i64; 3], Vec<u32>>,
}

impl TriangleGrid {
    pub fn new(mesh: &SurfaceMesh, cell: f64) -> TriangleGrid {
        let mut cells: crate::hash::HashMap<[i64; 3], Vec<u32>> = crate::hash::HashMap::default();
        let mut reach: f64 = 0.0;
        for (t, tri) in mesh.f.iter().enumerate() {
            let p = tri.map(|i| mesh.v[i as usize]);
            let c: P3 = std::array::from_fn(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
            for k in 0..3 {
                let d = sub(p[k], c);
                reach = reach.max(dot(d, d).sqrt());
            }
            cells.entry(c.map(|x| (x / cell).floor() as i64)).or_default().push(t as u32);
        }
        TriangleGrid { cell, reach, cells }
    }

    /// Triangles whose centroid lies within the cube of half-side `half` (plus the longest
    /// triangle's reach) round `c`.
    pub fn near(&self, c: P3, half: f64) -> Vec<u32> {
        let lo = c.map(|x| ((x - half - self.reach) / self.cell).floor() as i64);
        let hi = c.map(|x| ((x + half + self.reach) / self.cell).floor() as i64);
        let mut out = Vec::new();
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    if let Some(ts) = self.cells.get(&[i, j, k]) {
                        out.extend_from_slice(ts);
                    }
                }
            }
        }
        out
    }
}

/// The surface within the square of half-side `half` round `centre` in the plane normal to
/// `normal`, at `pixel` mm per pixel, seen from outside (`e1` right, `e2` up with
/// `e1 × e2 = normal`). Of surfaces over one pixel the one nearest the plane is drawn, and
/// none farther than `half` from it (the other side of a fold).
pub fn local_chart(mesh: &SurfaceMesh, grid: &TriangleGrid, centre: P3, normal: P3, half: f64, pixel: f64) -> Projected {
    let n = normalise(normal);
    let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let e1 = normalise(cross(helper, n));
    let e2 = cross(n, e1);
    let size = (2.0 * half / pixel).ceil() as usize + 1;
    let mut out = Projected {
        width: size,
        height: size,
        pixel,
        colour: vec![[0; 3]; size * size],
        triangle: vec![NO_TRIANGLE; size * size],
        point: vec![[0.0; 3]; size * size],
    };
    let mut depth = vec![f64::INFINITY; size * size];
    let texture = mesh.texture.as_ref().map(|t| &t.image);
    let mid = (size as f64) / 2.0;
    for t in grid.near(centre, half) {
        let tri = mesh.f[t as usize];
        let xyz = tri.map(|i| mesh.v[i as usize]);
        let local = xyz.map(|p| {
            let d = sub(p, centre);
            (mid + dot(d, e1) / pixel, mid - dot(d, e2) / pixel, dot(d, n))
        });
        if local.iter().all(|q| q.2.abs() > half) {
            continue;
        }
        let area = (local[1].0 - local[0].0) * (local[2].1 - local[0].1) - (local[2].0 - local[0].0) * (local[1].1 - local[0].1);
        if area.abs() < 1e-12 {
            continue;
        }
        let x0 = local.iter().map(|q| q.0).fold(f64::MAX, f64::min).floor().max(0.0) as usize;
        let y0 = local.iter().map(|q| q.1).fold(f64::MAX, f64::min).floor().max(0.0) as usize;
        let x1 = local.iter().map(|q| q.0).fold(f64::MIN, f64::max).ceil().min((size - 1) as f64);
        let y1 = local.iter().map(|q| q.1).fold(f64::MIN, f64::max).ceil().min((size - 1) as f64);
        if x1 < 0.0 || y1 < 0.0 {
            continue;
        }
        for y in y0..=y1 as usize {
            for x in x0..=x1 as usize {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w1 = ((px - local[0].0) * (local[2].1 - local[0].1) - (local[2].0 - local[0].0) * (py - local[0].1)) / area;
                let w2 = ((local[1].0 - local[0].0) * (py - local[0].1) - (px - local[0].0) * (local[1].1 - local[0].1)) / area;
                let w0 = 1.0 - w1 - w2;
                let eps = -1e-9;
                if w0 < eps || w1 < eps || w2 < eps {
                    continue;
                }
                let h = (w0 * local[0].2 + w1 * local[1].2 + w2 * local[2].2).abs();
                let i = y * size + x;
                if h > half || h >= depth[i] {
                    continue;
                }
                depth[i] = h;
                out.triangle[i] = t;
                out.point[i] = std::array::from_fn(|k| (w0 * xyz[0][k] + w1 * xyz[1][k] + w2 * xyz[2][k]) as f32);
                out.colour[i] = colour_at(mesh, texture, t as usize, tri, [w0, w1, w2]);
            }
        }
    }
    out
}
