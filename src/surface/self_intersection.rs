//! Exact self-intersection test of a triangle surface: candidate pairs from a uniform grid
//! over the triangles' boxes, each pair decided by exact orientation predicates. Triangles
//! sharing an edge intersect only if they fold onto each other; sharing a vertex, only if
//! one's far edge meets the other.

use crate::hash::HashMap;

use rayon::prelude::*;

use crate::geometry::predicates::{orient, orient_2d as o2};
use crate::geometry::vec3::{sub, P3};

/// The two coordinates to keep when looking at triangle (a, b, c) flat: drop the axis its
/// normal is largest along (exact 2D orientation stays meaningful there).
fn drop_axis(a: P3, b: P3, c: P3) -> usize {
    let n = crate::geometry::vec3::cross(sub(b, a), sub(c, a));
    (0..3).max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs())).unwrap_or(2)
}

fn flat(p: P3, axis: usize) -> [f64; 2] {
    match axis {
        0 => [p[1], p[2]],
        1 => [p[0], p[2]],
        _ => [p[0], p[1]],
    }
}

fn segments_meet_2d(p: [f64; 2], q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    let (d1, d2, d3, d4) = (o2(p, q, a), o2(p, q, b), o2(a, b, p), o2(a, b, q));
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    let on = |x: [f64; 2], y: [f64; 2], z: [f64; 2]| z[0] >= x[0].min(y[0]) && z[0] <= x[0].max(y[0]) && z[1] >= x[1].min(y[1]) && z[1] <= x[1].max(y[1]);
    (d1 == 0 && on(p, q, a)) || (d2 == 0 && on(p, q, b)) || (d3 == 0 && on(a, b, p)) || (d4 == 0 && on(a, b, q))
}

fn point_in_triangle_2d(p: [f64; 2], a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    let (x, y, z) = (o2(a, b, p), o2(b, c, p), o2(c, a, p));
    (x >= 0 && y >= 0 && z >= 0) || (x <= 0 && y <= 0 && z <= 0)
}

/// Does segment p-q meet triangle (a, b, c) (boundaries included)?
pub fn segment_meets_triangle(p: P3, q: P3, a: P3, b: P3, c: P3) -> bool {
    let (sp, sq) = (orient(a, b, c, p), orient(a, b, c, q));
    if sp * sq > 0 {
        return false;
    }
    if sp == 0 && sq == 0 {
        let axis = drop_axis(a, b, c);
        let [p2, q2, a2, b2, c2] = [p, q, a, b, c].map(|x| flat(x, axis));
        return point_in_triangle_2d(p2, a2, b2, c2)
            || point_in_triangle_2d(q2, a2, b2, c2)
            || segments_meet_2d(p2, q2, a2, b2)
            || segments_meet_2d(p2, q2, b2, c2)
            || segments_meet_2d(p2, q2, c2, a2);
    }
    let (x, y, z) = (orient(p, q, a, b), orient(p, q, b, c), orient(p, q, c, a));
    (x >= 0 && y >= 0 && z >= 0) || (x <= 0 && y <= 0 && z <= 0)
}

/// Do triangles s and t of `v` intersect other than along what they share?
pub fn triangles_intersect(v: &[P3], s: [u32; 3], t: [u32; 3]) -> bool {
    let shared: Vec<u32> = s.iter().copied().filter(|x| t.contains(x)).collect();
    let p = |i: u32| v[i as usize];
    match shared.len() {
        0 => {
            (0..3).any(|k| segment_meets_triangle(p(s[k]), p(s[(k + 1) % 3]), p(t[0]), p(t[1]), p(t[2])))
                || (0..3).any(|k| segment_meets_triangle(p(t[k]), p(t[(k + 1) % 3]), p(s[0]), p(s[1]), p(s[2])))
        }
        1 => {
            let far = |x: [u32; 3]| {
                let r: Vec<u32> = x.iter().copied().filter(|&i| i != shared[0]).collect();
                (r[0], r[1])
            };
            let (a, b) = far(s);
            let (c, d) = far(t);
            segment_meets_triangle(p(a), p(b), p(t[0]), p(t[1]), p(t[2])) || segment_meets_triangle(p(c), p(d), p(s[0]), p(s[1]), p(s[2]))
        }
        2 => {
            let (e0, e1) = (shared[0], shared[1]);
            let a = s.into_iter().find(|x| *x != e0 && *x != e1).unwrap_or(e0);
            let b = t.into_iter().find(|x| *x != e0 && *x != e1).unwrap_or(e0);
            if orient(p(e0), p(e1), p(a), p(b)) != 0 {
                return false;
            }
            let axis = drop_axis(p(e0), p(e1), p(a));
            let [e0, e1, a, b] = [e0, e1, a, b].map(|i| flat(p(i), axis));
            o2(e0, e1, a) == o2(e0, e1, b)
        }
        _ => true,
    }
}

/// Each triangle's bounding box.
fn triangle_boxes(v: &[P3], f: &[[u32; 3]]) -> Vec<(P3, P3)> {
    f.par_iter()
        .map(|t| {
            let p = t.map(|i| v[i as usize]);
            ([0, 1, 2].map(|k| p[0][k].min(p[1][k]).min(p[2][k])), [0, 1, 2].map(|k| p[0][k].max(p[1][k]).max(p[2][k])))
        })
        .collect()
}

/// The grid's cell: twice the boxes' mean largest side.
fn cell_size(boxes: &[(P3, P3)]) -> f64 {
    let cell = 2.0 * boxes.iter().map(|(lo, hi)| (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max)).sum::<f64>() / boxes.len().max(1) as f64;
    if cell > 0.0 {
        cell
    } else {
        1.0
    }
}

/// The boxes bucketed by the grid cells they cover; box `j` is listed as `first + j`.
fn box_grid(boxes: &[(P3, P3)], first: usize, cell: f64) -> HashMap<[i64; 3], Vec<u32>> {
    let idx = |x: f64| (x / cell).floor() as i64;
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::default();
    for (j, (lo, hi)) in boxes.iter().enumerate() {
        for x in idx(lo[0])..=idx(hi[0]) {
            for y in idx(lo[1])..=idx(hi[1]) {
                for z in idx(lo[2])..=idx(hi[2]) {
                    grid.entry([x, y, z]).or_default().push((first + j) as u32);
                }
            }
        }
    }
    grid
}

fn overlap(a: &(P3, P3), b: &(P3, P3)) -> bool {
    (0..3).all(|k| a.0[k] <= b.1[k] && b.0[k] <= a.1[k])
}

/// Pairs of intersecting triangles (indices into `f`, smaller first), sorted.
pub fn self_intersections(v: &[P3], f: &[[u32; 3]]) -> Vec<(u32, u32)> {
    if f.is_empty() {
        return Vec::new();
    }
    let boxes = triangle_boxes(v, f);
    let cell = cell_size(&boxes);
    let idx = |x: f64| (x / cell).floor() as i64;
    let grid = box_grid(&boxes, 0, cell);
    let mut cells: Vec<(&[i64; 3], &Vec<u32>)> = grid.iter().collect();
    cells.sort_unstable_by_key(|(k, _)| **k);
    let mut hits: Vec<(u32, u32)> = cells
        .par_iter()
        .flat_map_iter(|(key, list)| {
            let mut out = Vec::new();
            for x in 0..list.len() {
                for y in x + 1..list.len() {
                    let (i, j) = (list[x].min(list[y]), list[x].max(list[y]));
                    let (bi, bj) = (&boxes[i as usize], &boxes[j as usize]);
                    if !overlap(bi, bj) {
                        continue;
                    }
                    // Count a pair once: in the cell holding the low corner of the boxes' overlap.
                    let corner = [0, 1, 2].map(|k| idx(bi.0[k].max(bj.0[k])));
                    if corner != **key {
                        continue;
                    }
                    if triangles_intersect(v, f[i as usize], f[j as usize]) {
                        out.push((i, j));
                    }
                }
            }
            out
        })
        .collect();
    hits.sort_unstable();
    hits
}

/// Pairs of intersecting triangles (indices into `f`, smaller first, sorted) of which at
/// least one is among the new ones, `f[from..]`: the check of a patch added to a surface
/// known to be clean, in time that grows with the patch (a grid over the new triangles
/// only) plus one box lookup per old triangle.
pub fn crossings_with_new(v: &[P3], f: &[[u32; 3]], from: usize) -> Vec<(u32, u32)> {
    if from >= f.len() {
        return Vec::new();
    }
    let boxes = triangle_boxes(v, f);
    let new = &boxes[from..];
    let cell = cell_size(new);
    let idx = |x: f64| (x / cell).floor() as i64;
    let grid = box_grid(new, from, cell);
    let (lo_all, hi_all) =
        new.iter().fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), b| ([0, 1, 2].map(|k| lo[k].min(b.0[k])), [0, 1, 2].map(|k| hi[k].max(b.1[k]))));
    let mut hits: Vec<(u32, u32)> = (0..f.len() as u32)
        .into_par_iter()
        .flat_map_iter(|i| {
            let bi = &boxes[i as usize];
            let mut out = Vec::new();
            if !overlap(bi, &(lo_all, hi_all)) {
                return out;
            }
            // Only the cells within the new triangles' box (an old triangle may be large).
            let lo = [0, 1, 2].map(|k| idx(bi.0[k].max(lo_all[k])));
            let hi = [0, 1, 2].map(|k| idx(bi.1[k].min(hi_all[k])));
            for x in lo[0]..=hi[0] {
                for y in lo[1]..=hi[1] {
                    for z in lo[2]..=hi[2] {
                        for &j in grid.get(&[x, y, z]).map(|l| l.as_slice()).unwrap_or(&[]) {
                            // A pair of new triangles is looked at from its smaller one.
                            if j <= i || !overlap(bi, &boxes[j as usize]) {
                                continue;
                            }
                            if triangles_intersect(v, f[i as usize], f[j as usize]) {
                                out.push((i, j));
                            }
                        }
                    }
                }
            }
            out
        })
        .collect();
    hits.sort_unstable();
    hits.dedup();
    hits
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::icosphere::icosphere;

    #[test]
    fn a_sphere_is_clean_and_a_pushed_in_vertex_is_found() {
        let s = icosphere(10.0, 3);
        assert!(self_intersections(&s.v, &s.f).is_empty());
        let mut v = s.v.clone();
        // Push one vertex through to the far side.
        v[0] = v[0].map(|x| -1.2 * x);
        assert!(!self_intersections(&v, &s.f).is_empty());
    }

    #[test]
    fn the_crossings_of_new_triangles_are_those_of_the_whole_test_that_involve_them() {
        // A sphere with a vertex pushed through, its triangles split into old and new at
        // several places: the pairs with a new triangle are the whole test's.
        let s = icosphere(10.0, 3);
        let mut v = s.v.clone();
        v[0] = v[0].map(|x| -1.2 * x);
        let all = self_intersections(&v, &s.f);
        assert!(!all.is_empty());
        for from in [0, 1, s.f.len() / 3, s.f.len() - 7, s.f.len()] {
            let expect: Vec<(u32, u32)> = all.iter().copied().filter(|&(a, b)| a as usize >= from || b as usize >= from).collect();
            assert_eq!(crossings_with_new(&v, &s.f, from), expect, "from {from}");
        }
    }

    #[test]
    fn touching_and_folded_pairs() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.2, 0.2, 0.0], [0.3, 0.3, -1.0], [0.3, 0.3, 1.0], [0.5, -1.0, 0.0]];
        // Crossing through the interior.
        assert!(triangles_intersect(&v, [0, 1, 2], [3, 4, 5]));
        // Sharing edge 0-1, folded back onto the same side, coplanar: intersect.
        assert!(triangles_intersect(&v, [0, 1, 2], [1, 0, 3]));
        // Sharing edge 0-1, on the other side: fine.
        assert!(!triangles_intersect(&v, [0, 1, 2], [1, 0, 6]));
    }
}
