//! The cap over a planar cut: the cut's loops triangulated in their plane by spade's
//! constrained Delaunay triangulation, with interior points at the target density, lifted
//! back to 3D and stitched to the skin on the loops' own vertices.

use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::geometry::vec3::{cross, dot, normalise, P3};
use crate::surface::base_plane::Plane;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CapError {
    #[error("the cut outline crosses itself near ({:.1}, {:.1}, {:.1}) mm: the plane cuts the scan where its surface folds; give another plane with --plane", .0[0], .0[1], .0[2])]
    SelfCrossing(P3),
    #[error("the cut outline has two vertices at one place near ({:.1}, {:.1}, {:.1}) mm", .0[0], .0[1], .0[2])]
    Duplicate(P3),
    #[error("the scan's open edge, seen square to its best-fit plane, crosses itself near ({:.1}, {:.1}, {:.1}): it can be capped neither by a plane past it nor where it is; give a plane that cuts across the scan with --plane nx,ny,nz,d (normal toward the kept side)", .0[0], .0[1], .0[2])]
    RimCrossing(P3),
    #[error("every cap tried over the scan's open edge where it is (membranes bulged up to 0.7 of its radius, cones to points up to 2 radii behind it) crosses the scan, the first near ({:.1}, {:.1}, {:.1}): the edge can be capped neither by a plane past it nor where it is; give a plane that cuts across the scan with --plane nx,ny,nz,d (normal toward the kept side)", .0[0], .0[1], .0[2])]
    MembraneCrosses(P3),
    #[error("spade could not triangulate the cap: {0}")]
    Spade(String),
}

/// Appends to `(v, f)` a cap over `loops` (vertex loops lying in `plane`), with interior
/// points about `h` apart. Cap triangles face away from the kept side (−normal).
/// Returns the number of triangles added.
pub fn cap(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, loops: &[Vec<u32>], plane: &Plane, h: f64) -> Result<usize, CapError> {
    let n = plane.normal;
    let (u, w) = frame(n);
    let to2 = |x: P3| {
        let d = [x[0] - plane.origin[0], x[1] - plane.origin[1], x[2] - plane.origin[2]];
        [dot(d, u), dot(d, w)]
    };
    let index: Vec<u32> = loops.iter().flatten().copied().collect();
    let outline: Vec<[f64; 2]> = index.iter().map(|&i| to2(v[i as usize])).collect();
    let filled = fill_outline(&outline, &loop_segments(loops), h).map_err(|e| match e {
        FillError::Crossing(k) => CapError::SelfCrossing(v[index[k] as usize]),
        FillError::Duplicate(k) => CapError::Duplicate(v[index[k] as usize]),
        FillError::Spade(s) => CapError::Spade(s),
    })?;
    let mut index = index;
    for &[x, y] in &filled.interior {
        index.push(v.len() as u32);
        v.push([0, 1, 2].map(|k| plane.origin[k] + x * u[k] + y * w[k]));
    }
    // Counter-clockwise in (u, w) faces +normal, into the kept side: turned round.
    f.extend(filled.triangles.iter().map(|&[a, b, c]| [index[a], index[c], index[b]]));
    Ok(filled.triangles.len())
}

/// Two unit vectors that make a right-handed frame (u, w, n) with the unit normal `n`.
pub fn frame(n: P3) -> (P3, P3) {
    let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let u = normalise(cross(helper, n));
    (u, cross(n, u))
}

/// The closing segments of `loops`, as positions in the loops' concatenation.
pub fn loop_segments(loops: &[Vec<u32>]) -> Vec<[usize; 2]> {
    let mut segs = Vec::new();
    let mut first = 0;
    for l in loops {
        segs.extend((0..l.len()).map(|k| [first + k, first + (k + 1) % l.len()]));
        first += l.len();
    }
    segs
}

/// A polygon triangulated with interior points: the outline's points come first (as
/// given), then `interior`; triangles are counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Filled {
    pub interior: Vec<[f64; 2]>,
    pub triangles: Vec<[usize; 3]>,
}

/// Why an outline could not be filled; the numbers are positions in the outline.
#[derive(Debug, Clone, PartialEq)]
pub enum FillError {
    Crossing(usize),
    Duplicate(usize),
    Spade(String),
}

/// Triangulates the polygon `outline` (closed by `segments`; several loops: even-odd rule)
/// with spade's constrained Delaunay triangulation, with interior points on a hexagonal
/// lattice about `h` apart, clear of the outline.
pub fn fill_outline(outline: &[[f64; 2]], segments: &[[usize; 2]], h: f64) -> Result<Filled, FillError> {
    let boundary: Vec<[[f64; 2]; 2]> = segments.iter().map(|s| [outline[s[0]], outline[s[1]]]).collect();
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in outline {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let grid = SegmentGrid::new(&boundary, h);
    let row = h * 3f64.sqrt() / 2.0;
    let mut interior = Vec::new();
    let mut j = 0;
    let mut y = lo[1] + 0.5 * row;
    while y < hi[1] {
        let mut x = lo[0] + if j % 2 == 0 { 0.5 * h } else { h };
        while x < hi[0] {
            let p = [x, y];
            if inside(&boundary, p) && grid.clear(p, 0.6 * h) {
                interior.push(p);
            }
            x += h;
        }
        y += row;
        j += 1;
    }
    let pts: Vec<[f64; 2]> = outline.iter().chain(&interior).copied().collect();
    let vertices: Vec<Point2<f64>> = pts.iter().map(|p| Point2::new(p[0], p[1])).collect();
    let count = vertices.len();
    let mut conflict = None;
    let cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(vertices, segments.to_vec(), |e| {
        conflict.get_or_insert(e);
    })
    .map_err(|e| FillError::Spade(format!("{e:?}")))?;
    if let Some(e) = conflict {
        return Err(FillError::Crossing(e[0].min(outline.len() - 1)));
    }
    if cdt.num_vertices() != count {
        // Which one: the first repeated 2D point.
        let mut sorted: Vec<(usize, [f64; 2])> = pts.iter().copied().enumerate().collect();
        sorted.sort_by(|a, b| a.1[0].total_cmp(&b.1[0]).then(a.1[1].total_cmp(&b.1[1])));
        let at = sorted.windows(2).find(|p| p[0].1 == p[1].1).map(|p| p[0].0).unwrap_or(0);
        return Err(FillError::Duplicate(at.min(outline.len() - 1)));
    }
    let mut triangles = Vec::new();
    for face in cdt.inner_faces() {
        let [a, b, c] = face.vertices().map(|x| x.fix().index());
        let centre = [(pts[a][0] + pts[b][0] + pts[c][0]) / 3.0, (pts[a][1] + pts[b][1] + pts[c][1]) / 3.0];
        if inside(&boundary, centre) {
            triangles.push([a, b, c]);
        }
    }
    Ok(Filled { interior, triangles })
}

/// Even-odd rule over all the outline's segments.
fn inside(segments: &[[[f64; 2]; 2]], p: [f64; 2]) -> bool {
    let mut odd = false;
    for [a, b] in segments {
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if x > p[0] {
                odd = !odd;
            }
        }
    }
    odd
}

/// Segments bucketed on a square grid, for "is p at least r from every segment".
struct SegmentGrid<'a> {
    segments: &'a [[[f64; 2]; 2]],
    cell: f64,
    buckets: crate::hash::HashMap<[i64; 2], Vec<usize>>,
}

impl<'a> SegmentGrid<'a> {
    fn new(segments: &'a [[[f64; 2]; 2]], cell: f64) -> Self {
        let mut buckets: crate::hash::HashMap<[i64; 2], Vec<usize>> = crate::hash::HashMap::default();
        for (s, [a, b]) in segments.iter().enumerate() {
            let lo = [a[0].min(b[0]), a[1].min(b[1])].map(|x| (x / cell).floor() as i64);
            let hi = [a[0].max(b[0]), a[1].max(b[1])].map(|x| (x / cell).floor() as i64);
            for i in lo[0]..=hi[0] {
                for j in lo[1]..=hi[1] {
                    buckets.entry([i, j]).or_default().push(s);
                }
            }
        }
        SegmentGrid { segments, cell, buckets }
    }

    fn clear(&self, p: [f64; 2], r: f64) -> bool {
        let reach = (r / self.cell).ceil() as i64;
        let c = p.map(|x| (x / self.cell).floor() as i64);
        for i in -reach..=reach {
            for j in -reach..=reach {
                for &s in self.buckets.get(&[c[0] + i, c[1] + j]).map(|v| v.as_slice()).unwrap_or(&[]) {
                    if segment_distance(p, self.segments[s]) < r {
                        return false;
                    }
                }
            }
        }
        true
    }
}

fn segment_distance(p: [f64; 2], [a, b]: [[f64; 2]; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (x, y) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
    (x * x + y * y).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::orient::signed_volume;
    use crate::geometry::topology::topology;

    #[test]
    fn caps_an_open_cylinder_into_a_closed_one_of_the_right_volume() {
        // A cylinder r = 10, z in [0, 10], with a lid at the top and open at z = 0.
        let (r, m) = (10.0, 64);
        let mut v: Vec<P3> = Vec::new();
        for z in [0.0, 10.0] {
            for i in 0..m {
                let a = i as f64 / m as f64 * std::f64::consts::TAU;
                v.push([r * a.cos(), r * a.sin(), z]);
            }
        }
        v.push([0.0, 0.0, 10.0]);
        let mut f = Vec::new();
        for i in 0..m as u32 {
            let j = (i + 1) % m as u32;
            f.push([i, j, m as u32 + j]);
            f.push([i, m as u32 + j, m as u32 + i]);
            f.push([m as u32 + i, m as u32 + j, 2 * m as u32]);
        }
        let rim: Vec<u32> = (0..m as u32).rev().collect();
        let plane = Plane { origin: [0.0; 3], normal: [0.0, 0.0, 1.0] };
        let added = cap(&mut v, &mut f, &[rim], &plane, 1.5).unwrap();
        assert!(added > 2 * m, "interior points were added: {added}");
        let t = topology(v.len(), &f);
        assert_eq!((t.boundary_edges, t.non_manifold_edges), (0, 0));
        let exact = m as f64 / 2.0 * r * r * (std::f64::consts::TAU / m as f64).sin() * 10.0;
        assert!((signed_volume(&v, &f) - exact).abs() < 1e-6 * exact, "{} vs {exact}", signed_volume(&v, &f));
    }
}
