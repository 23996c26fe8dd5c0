//! Small holes: VTK's `vtkFillHolesFilter` (the Hoppe-style filter the paper used) first;
//! a loop it leaves open (it fails on loops that are far from planar) is triangulated in
//! its best-fit plane by spade, or fanned from its centre when that projection folds.
//! The remesher then refines the patches to the target density.

use crate::hash::HashSet;

use serde::Serialize;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::bridge::vtk;
use crate::geometry::boundary_loops::{boundary_loops, loop_extent, loop_length};
use crate::geometry::orient::orient_consistently;
use crate::geometry::vec3::{cross, dot, normalise, P3};

/// One hole and how it was closed.
#[derive(Debug, Clone, Serialize)]
pub struct Hole {
    pub centre: P3,
    pub perimeter: f64,
    pub vertices: usize,
    /// "vtk", "plane" (spade in the loop's plane) or "fan".
    pub filled_by: String,
}

/// Fills every boundary loop of `(v, f)` but those through a vertex of `keep_open` (the
/// base); patch triangles are appended to `f`. Returns the holes.
pub fn fill_holes(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, keep_open: &[u32]) -> Result<Vec<Hole>, vtk::VtkError> {
    let skip: HashSet<u32> = keep_open.iter().copied().collect();
    let holes_of = |v: &[P3], f: &[[u32; 3]]| -> Vec<Vec<u32>> { boundary_loops(v, f).into_iter().filter(|l| !l.iter().any(|i| skip.contains(i))).collect() };
    let (base_loops, loops): (Vec<Vec<u32>>, Vec<Vec<u32>>) = boundary_loops(v, f).into_iter().partition(|l| l.iter().any(|i| skip.contains(i)));
    if loops.is_empty() {
        return Ok(Vec::new());
    }
    let mut holes: Vec<Hole> =
        loops.iter().map(|l| Hole { centre: loop_extent(v, l).0, perimeter: loop_length(v, l), vertices: l.len(), filled_by: String::new() }).collect();
    let largest = loops.iter().map(|l| loop_extent(v, l).1).fold(0.0, f64::max);
    let base = base_loops.iter().map(|l| loop_extent(v, l).1).fold(f64::MAX, f64::min);
    // VTK sees only the triangles round the holes. The outer edge of that ring is a loop
    // too, which it may fill: a patch counts only if all its corners are on a hole.
    let on_hole: HashSet<u32> = loops.iter().flatten().copied().collect();
    let ring: Vec<[u32; 3]> = f.iter().filter(|t| t.iter().any(|i| on_hole.contains(i))).copied().collect();
    let before: HashSet<[u32; 3]> = ring.iter().map(|t| sorted(*t)).collect();
    let before_len = ring.len();
    // VTK's filter takes a size, not a list: it is used only when that size spares the base.
    let (vv, ff) = if 1.01 * largest < base { vtk::fill_holes(v, &ring, 1.01 * largest)? } else { (Vec::new(), Vec::new()) };
    if vv.len() == v.len() {
        let added: Vec<[u32; 3]> = ff.into_iter().filter(|t| !before.contains(&sorted(*t)) && t.iter().all(|i| on_hole.contains(i))).collect();
        // VTK does not orient its patches; an edge counts as closed only when used both ways.
        // The patches turn to agree with the ring round them (oriented, and first: each
        // piece's first triangle keeps its way).
        let mut local = ring;
        local.extend(added);
        orient_consistently(&mut local);
        f.extend_from_slice(&local[before_len..]);
    }
    // What VTK left: the loops as they are now (a partly closed loop counts as open).
    let left = holes_of(v, f);
    let open: HashSet<u32> = left.iter().flatten().copied().collect();
    for (hole, l) in holes.iter_mut().zip(&loops) {
        if !l.iter().any(|i| open.contains(i)) {
            hole.filled_by = "vtk".into();
        }
    }
    if left.is_empty() {
        return Ok(holes);
    }
    for l in left {
        let how = patch(v, f, &l);
        for (hole, old) in holes.iter_mut().zip(&loops) {
            if hole.filled_by.is_empty() && old.iter().any(|i| l.contains(i)) {
                hole.filled_by = how.into();
            }
        }
    }
    orient_consistently(f);
    Ok(holes)
}

/// Closes the loop `l` by triangles appended to `f`: in its best-fit plane if it projects
/// to a simple polygon ("plane"), else fanned from its centre ("fan").
pub fn patch(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, l: &[u32]) -> &'static str {
    match plane_patch(v, l) {
        Some(tris) => {
            f.extend(tris);
            "plane"
        }
        None => {
            let (c, _) = loop_extent(v, l);
            let centre = v.len() as u32;
            v.push(c);
            f.extend((0..l.len()).map(|k| [l[(k + 1) % l.len()], l[k], centre]));
            "fan"
        }
    }
}

fn sorted(mut t: [u32; 3]) -> [u32; 3] {
    t.sort_unstable();
    t
}

/// The loop triangulated in its least-squares plane, if it projects to a simple polygon.
/// Triangles run opposite to the loop (the loop runs as its neighbours' edges do).
fn plane_patch(v: &[P3], l: &[u32]) -> Option<Vec<[u32; 3]>> {
    let (c, n) = crate::surface::base_plane::fit_plane(v, l);
    let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let u = normalise(cross(helper, n));
    let w = cross(n, u);
    let pts: Vec<Point2<f64>> = l
        .iter()
        .map(|&i| {
            let d = [0, 1, 2].map(|k| v[i as usize][k] - c[k]);
            Point2::new(dot(d, u), dot(d, w))
        })
        .collect();
    let segs: Vec<[usize; 2]> = (0..l.len()).map(|k| [k, (k + 1) % l.len()]).collect();
    let mut conflict = false;
    let cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(pts.clone(), segs, |_| conflict = true).ok()?;
    if conflict || cdt.num_vertices() != l.len() {
        return None;
    }
    // Signed area tells which way the loop runs in (u, w).
    let area2: f64 = (0..l.len())
        .map(|k| {
            let (a, b) = (pts[k], pts[(k + 1) % l.len()]);
            a.x * b.y - b.x * a.y
        })
        .sum();
    let inside = |p: [f64; 2]| {
        let mut odd = false;
        for k in 0..l.len() {
            let (a, b) = (pts[k], pts[(k + 1) % l.len()]);
            if (a.y > p[1]) != (b.y > p[1]) && a.x + (p[1] - a.y) / (b.y - a.y) * (b.x - a.x) > p[0] {
                odd = !odd;
            }
        }
        odd
    };
    let mut out = Vec::new();
    for face in cdt.inner_faces() {
        let [a, b, c] = face.vertices().map(|x| x.fix().index());
        let centre = [(pts[a].x + pts[b].x + pts[c].x) / 3.0, (pts[a].y + pts[b].y + pts[c].y) / 3.0];
        if inside(centre) {
            // spade's faces are counter-clockwise in (u, w); the patch must run against the loop.
            out.push(if area2 > 0.0 { [l[a], l[c], l[b]] } else { [l[a], l[b], l[c]] });
        }
    }
    if out.len() + 2 == l.len() {
        Some(out)
    } else {
        None
    }
}
