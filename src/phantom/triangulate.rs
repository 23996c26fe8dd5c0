//! Irregular triangulations for the phantom: jittered hexagonal points in the chart (or a
//! plane), Delaunay-triangulated with spade.

use rand::Rng;
use spade::{ConstrainedDelaunayTriangulation, DelaunayTriangulation, Point2, Triangulation};

/// Jittered hexagonal points of spacing `h` within `radius` of the origin that pass `keep`.
pub fn hex_points(radius: f64, h: f64, jitter: f64, rng: &mut impl Rng, keep: impl Fn(f64, f64) -> bool) -> Vec<[f64; 2]> {
    let dy = h * 3f64.sqrt() / 2.0;
    let rows = (radius / dy).ceil() as i64 + 1;
    let cols = (radius / h).ceil() as i64 + 1;
    let mut pts = Vec::new();
    for j in -rows..=rows {
        let shift = if j.rem_euclid(2) == 1 { h / 2.0 } else { 0.0 };
        for i in -cols..=cols {
            let x = i as f64 * h + shift + rng.random_range(-jitter..=jitter) * h;
            let y = j as f64 * dy + rng.random_range(-jitter..=jitter) * h;
            if x * x + y * y <= radius * radius && keep(x, y) {
                pts.push([x, y]);
            }
        }
    }
    pts
}

/// Delaunay triangles of `pts` (counter-clockwise), indices into `pts`.
pub fn delaunay(pts: &[[f64; 2]]) -> Vec<[u32; 3]> {
    let verts: Vec<Point2<f64>> = pts.iter().map(|p| Point2::new(p[0], p[1])).collect();
    let t = DelaunayTriangulation::<Point2<f64>>::bulk_load_stable(verts).expect("finite, distinct chart points");
    t.inner_faces().map(|f| f.vertices().map(|v| v.fix().index() as u32)).collect()
}

/// Triangulates the polygon `ring` (counter-clockwise) with interior points at spacing `h`:
/// returns the interior points added and triangles indexing `ring` then those points.
pub fn cap(ring: &[[f64; 2]], h: f64, rng: &mut impl Rng) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let radius = ring.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
    let n = ring.len();
    let interior = hex_points(radius, h, 0.15, rng, |x, y| inside(ring, [x, y]) && distance_to_polygon(ring, [x, y]) > 0.6 * h);
    let mut verts: Vec<Point2<f64>> = ring.iter().chain(&interior).map(|p| Point2::new(p[0], p[1])).collect();
    verts.shrink_to_fit();
    let edges: Vec<[usize; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
    let cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::bulk_load_cdt(verts, edges).expect("a simple cap polygon");
    let all: Vec<[f64; 2]> = ring.iter().chain(&interior).copied().collect();
    let tris = cdt
        .inner_faces()
        .map(|f| f.vertices().map(|v| v.fix().index() as u32))
        .filter(|t| {
            let c = [0, 1].map(|k| t.iter().map(|&i| all[i as usize][k]).sum::<f64>() / 3.0);
            inside(ring, c)
        })
        .collect();
    (interior, tris)
}

fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) {
            inside = !inside;
        }
    }
    inside
}

fn distance_to_polygon(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy).max(1e-300)).clamp(0.0, 1.0);
            (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Keeps the triangles of the largest edge-connected component and drops unreferenced
/// vertices; returns the old index of each kept vertex and the renumbered triangles.
pub fn largest_component(n_vertices: usize, f: &[[u32; 3]]) -> (Vec<u32>, Vec<[u32; 3]>) {
    let mut edge_tris: crate::hash::HashMap<(u32, u32), Vec<usize>> = crate::hash::HashMap::default();
    for (ti, t) in f.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edge_tris.entry((a.min(b), a.max(b))).or_default().push(ti);
        }
    }
    let mut label = vec![usize::MAX; f.len()];
    let mut sizes = Vec::new();
    for start in 0..f.len() {
        if label[start] != usize::MAX {
            continue;
        }
        let id = sizes.len();
        let mut stack = vec![start];
        label[start] = id;
        let mut size = 0;
        while let Some(ti) = stack.pop() {
            size += 1;
            let t = f[ti];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                for &nb in &edge_tris[&(a.min(b), a.max(b))] {
                    if label[nb] == usize::MAX {
                        label[nb] = id;
                        stack.push(nb);
                    }
                }
            }
        }
        sizes.push(size);
    }
    let best = (0..sizes.len()).max_by_key(|&i| (sizes[i], std::cmp::Reverse(i))).unwrap_or(0);
    let mut new_index = vec![u32::MAX; n_vertices];
    let mut old = Vec::new();
    let mut out = Vec::new();
    for (ti, t) in f.iter().enumerate() {
        if label[ti] == best {
            out.push(t.map(|i| {
                if new_index[i as usize] == u32::MAX {
                    new_index[i as usize] = old.len() as u32;
                    old.push(i);
                }
                new_index[i as usize]
            }));
        }
    }
    (old, out)
}
