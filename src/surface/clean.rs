//! Cleaning a raw scan: merge duplicate vertices, drop degenerate and repeated triangles,
//! cut non-manifold edges and split non-manifold vertices, orient consistently, keep the
//! largest piece. Colour (per-vertex, or per-corner UVs) follows the triangles it belongs to.

use crate::hash::HashMap;

use serde::Serialize;

use crate::geometry::measures::{triangle_area, triangle_centroid};
use crate::geometry::orient::orient_consistently;
use crate::geometry::topology::UnionFind;
use crate::geometry::vec3::{norm, sub, P3};
use crate::mesh::SurfaceMesh;

/// What cleaning did, with the places where it changed the surface.
#[derive(Debug, Clone, Default, Serialize)]
pub struct CleanReport {
    pub merged_vertices: usize,
    pub degenerate_triangles: usize,
    pub duplicate_triangles: usize,
    /// Edges used by more than two triangles: where, and how many triangles were dropped.
    pub non_manifold_edges: Vec<P3>,
    pub non_manifold_triangles_dropped: usize,
    /// Vertices where separate fans of triangles met, each split into one vertex per fan.
    pub split_vertices: usize,
    pub flipped_triangles: usize,
    /// Smaller pieces dropped: triangle count and centre of each.
    pub dropped_components: Vec<(usize, P3)>,
    /// The largest dropped piece's area over the kept piece's (0 when none was dropped).
    #[serde(skip_serializing_if = "is_zero")]
    pub dropped_area_share: f64,
    /// That piece's triangle count and centre.
    #[serde(skip)]
    pub largest_dropped: Option<(usize, P3)>,
    pub unused_vertices: usize,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Cleans `scan`; the result has manifold edges and vertices and one piece. Vertices closer
/// than 10⁻⁴ of the mean edge are merged.
pub fn clean(scan: &SurfaceMesh) -> (SurfaceMesh, CleanReport) {
    clean_within(scan, 1e-4 * mean_edge(&scan.v, &scan.f))
}

/// [`clean`] merging vertices closer than `tolerance`.
pub fn clean_within(scan: &SurfaceMesh, tolerance: f64) -> (SurfaceMesh, CleanReport) {
    let mut report = CleanReport::default();
    let mean_edge = mean_edge(&scan.v, &scan.f);
    let rep = merge_vertices(&scan.v, tolerance);
    report.merged_vertices = rep.iter().enumerate().filter(|(i, r)| **r as usize != *i).count();

    // Triangles on merged vertices; degenerate and repeated ones go (of a repeated one,
    // the first stays: sorted on the corners, then the index).
    let mut keys: Vec<([u32; 3], usize)> = Vec::with_capacity(scan.f.len());
    for (i, t) in scan.f.iter().enumerate() {
        let t = t.map(|k| rep[k as usize]);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || triangle_area(&scan.v, t) <= 1e-12 * mean_edge * mean_edge {
            report.degenerate_triangles += 1;
            continue;
        }
        let mut key = t;
        key.sort_unstable();
        keys.push((key, i));
    }
    {
        use rayon::prelude::*;
        keys.par_sort_unstable();
    }
    let mut first = vec![false; scan.f.len()];
    for run in keys.chunk_by(|a, b| a.0 == b.0) {
        first[run[0].1] = true;
        report.duplicate_triangles += run.len() - 1;
    }
    let faces: Vec<([u32; 3], usize)> = (0..scan.f.len()).filter(|&i| first[i]).map(|i| (scan.f[i].map(|k| rep[k as usize]), i)).collect();

    // Non-manifold edges: the two largest triangles stay.
    let tris: Vec<[u32; 3]> = faces.iter().map(|x| x.0).collect();
    let mut drop = vec![false; faces.len()];
    for run in crate::geometry::topology::sorted_sides(&tris).chunk_by(|x, y| x.0 == y.0).filter(|run| run.len() > 2) {
        let (a, b) = ((run[0].0 >> 32) as usize, (run[0].0 & 0xffff_ffff) as usize);
        report.non_manifold_edges.push(mid(scan.v[a], scan.v[b]));
        let mut by_area: Vec<usize> = run.iter().map(|x| (x.1 / 3) as usize).collect();
        by_area.sort_by(|x, y| triangle_area(&scan.v, faces[*y].0).total_cmp(&triangle_area(&scan.v, faces[*x].0)));
        for &j in &by_area[2..] {
            if !drop[j] {
                drop[j] = true;
                report.non_manifold_triangles_dropped += 1;
            }
        }
    }
    let mut faces: Vec<([u32; 3], usize)> = faces.into_iter().zip(drop).filter(|(_, d)| !d).map(|(x, _)| x).collect();

    let mut f: Vec<[u32; 3]> = faces.iter().map(|x| x.0).collect();
    report.flipped_triangles = orient_consistently(&mut f);
    for (x, t) in faces.iter_mut().zip(&f) {
        x.0 = *t;
    }

    // Non-manifold vertices: one copy per fan of triangles around them.
    let mut v = scan.v.clone();
    let mut origin: Vec<u32> = (0..v.len() as u32).collect();
    report.split_vertices = split_fans(&mut v, &mut origin, &mut f);

    // The largest piece by area.
    let pieces = components(&f);
    let mut piece_area: HashMap<u32, (f64, usize, P3)> = HashMap::default();
    for (t, &c) in f.iter().zip(&pieces) {
        let e = piece_area.entry(c).or_insert((0.0, 0, [0.0; 3]));
        let a = triangle_area(&v, *t);
        e.0 += a;
        e.1 += 1;
        let m = triangle_centroid(&v, *t);
        for k in 0..3 {
            e.2[k] += m[k];
        }
    }
    let keep = piece_area.iter().max_by(|a, b| a.1 .0.total_cmp(&b.1 .0).then(b.0.cmp(a.0))).map(|(c, _)| *c);
    let mut dropped: Vec<(usize, P3)> = piece_area.iter().filter(|(c, _)| Some(**c) != keep).map(|(_, (_, n, s))| (*n, s.map(|x| x / *n as f64))).collect();
    dropped.sort_by(|a, b| b.0.cmp(&a.0).then(a.1[0].total_cmp(&b.1[0])));
    report.dropped_components = dropped;
    let kept_area = keep.map_or(0.0, |k| piece_area[&k].0);
    let largest = piece_area.iter().filter(|(c, _)| Some(**c) != keep).max_by(|a, b| a.1 .0.total_cmp(&b.1 .0).then(b.0.cmp(a.0))).map(|(_, p)| p);
    if let Some(&(area, n, sum)) = largest.filter(|_| kept_area > 0.0) {
        report.dropped_area_share = area / kept_area;
        report.largest_dropped = Some((n, sum.map(|x| x / n as f64)));
    }

    // Compact: kept triangles, the vertices they use, colour carried along.
    let mut index = vec![u32::MAX; v.len()];
    let mut out = SurfaceMesh::default();
    let mut colour = scan.colour.as_ref().map(|_| Vec::new());
    let mut uv = scan.uv.as_ref().map(|_| Vec::new());
    for ((t, &c), (_, source)) in f.iter().zip(&pieces).zip(&faces) {
        if Some(c) != keep {
            continue;
        }
        let nt = t.map(|i| {
            if index[i as usize] == u32::MAX {
                index[i as usize] = out.v.len() as u32;
                out.v.push(v[i as usize]);
                if let (Some(col), Some(src)) = (colour.as_mut(), scan.colour.as_ref()) {
                    col.push(src[origin[i as usize] as usize]);
                }
            }
            index[i as usize]
        });
        if let (Some(uv), Some(src)) = (uv.as_mut(), scan.uv.as_ref()) {
            // The corners of the source triangle, in the order `nt` now has them.
            let s = scan.f[*source];
            let corner = |i: u32| (0..3).find(|&k| rep[s[k] as usize] == origin[i as usize]).unwrap_or(0);
            uv.push(t.map(|i| src[*source][corner(i)]));
        }
        out.f.push(nt);
    }
    report.unused_vertices = scan.v.len() + report.split_vertices - report.merged_vertices - out.v.len();
    out.colour = colour;
    out.uv = uv;
    out.texture = scan.texture.clone();
    (out, report)
}

pub fn mean_edge(v: &[P3], f: &[[u32; 3]]) -> f64 {
    if f.is_empty() {
        return 1.0;
    }
    let s: f64 = f.iter().map(|t| (0..3).map(|k| norm(sub(v[t[k] as usize], v[t[(k + 1) % 3] as usize]))).sum::<f64>()).sum();
    let m = s / (3 * f.len()) as f64;
    if m > 0.0 {
        m
    } else {
        1.0
    }
}

fn mid(a: P3, b: P3) -> P3 {
    [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]))
}

/// For each vertex, the first earlier vertex within `tol` of it that kept its own place
/// (itself if none): a hash grid of cell 2·tol, each cell's vertices a linked list, and
/// only the 2×2×2 cells nearest the point searched (a point within tol lies in them).
pub fn merge_vertices(v: &[P3], tol: f64) -> Vec<u32> {
    let size = 2.0 * tol;
    let mut head: HashMap<[i64; 3], u32> = crate::hash::map_with_capacity(v.len());
    let mut next = vec![u32::MAX; v.len()];
    let mut rep = Vec::with_capacity(v.len());
    for (i, p) in v.iter().enumerate() {
        let f = p.map(|x| x / size);
        let c = f.map(|x| x.floor() as i64);
        // Per axis the cell itself and the neighbour on the nearer side.
        let side: [i64; 3] = std::array::from_fn(|k| if f[k] - c[k] as f64 >= 0.5 { 1 } else { -1 });
        let mut found = None;
        'search: for dx in [0, side[0]] {
            for dy in [0, side[1]] {
                for dz in [0, side[2]] {
                    let mut j = head.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).copied().unwrap_or(u32::MAX);
                    while j != u32::MAX {
                        if norm(sub(v[j as usize], *p)) <= tol {
                            found = Some(j);
                            break 'search;
                        }
                        j = next[j as usize];
                    }
                }
            }
        }
        match found {
            Some(j) => rep.push(j),
            None => {
                let old = head.insert(c, i as u32);
                next[i] = old.unwrap_or(u32::MAX);
                rep.push(i as u32);
            }
        }
    }
    rep
}

/// Splits every vertex whose triangles form more than one edge-connected fan; the copies
/// go to the end of `v`, `origin` says which vertex each copy came from. Returns the number
/// of copies made. The fans are found on the triangles as given (in parallel): splitting a
/// vertex never parts two triangles that share an edge, so no split changes another's fans.
fn split_fans(v: &mut Vec<P3>, origin: &mut Vec<u32>, f: &mut [[u32; 3]]) -> usize {
    use rayon::prelude::*;
    // Each vertex's triangles, a counting sort by vertex.
    let mut start = vec![0u32; v.len() + 1];
    for t in f.iter() {
        for &i in t {
            start[i as usize + 1] += 1;
        }
    }
    for i in 0..v.len() {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around_all = vec![0u32; start[v.len()] as usize];
    for (j, t) in f.iter().enumerate() {
        for &i in t {
            around_all[fill[i as usize] as usize] = j as u32;
            fill[i as usize] += 1;
        }
    }
    let faces: &[[u32; 3]] = f;
    // The fan of each triangle round each vertex with more than one fan.
    let split: Vec<(usize, Vec<usize>, usize)> = (0..v.len())
        .into_par_iter()
        .filter_map(|i| {
            let around = &around_all[start[i] as usize..start[i + 1] as usize];
            if around.len() < 2 {
                return None;
            }
            // Fans: triangles round i joined when they share an edge through i.
            let mut fan = vec![usize::MAX; around.len()];
            let mut n = 0;
            let mut stack = Vec::new();
            for s in 0..around.len() {
                if fan[s] != usize::MAX {
                    continue;
                }
                fan[s] = n;
                stack.push(s);
                while let Some(x) = stack.pop() {
                    let tx = faces[around[x] as usize];
                    for y in 0..around.len() {
                        if fan[y] == usize::MAX {
                            let ty = faces[around[y] as usize];
                            if tx.iter().any(|&a| a != i as u32 && ty.contains(&a)) {
                                fan[y] = n;
                                stack.push(y);
                            }
                        }
                    }
                }
                n += 1;
            }
            (n > 1).then_some((i, fan, n))
        })
        .collect();
    let mut copies = 0;
    for (i, fan, n) in split {
        let around = &around_all[start[i] as usize..start[i + 1] as usize];
        for k in 1..n {
            let copy = v.len() as u32;
            v.push(v[i]);
            origin.push(origin[i]);
            copies += 1;
            for (x, &j) in around.iter().enumerate() {
                if fan[x] == k {
                    for c in f[j as usize].iter_mut() {
                        if *c == i as u32 {
                            *c = copy;
                        }
                    }
                }
            }
        }
    }
    copies
}

/// Edge-connected piece of each triangle (the smallest triangle index in the piece).
pub fn components(f: &[[u32; 3]]) -> Vec<u32> {
    let mut sets = UnionFind::new(f.len());
    for run in crate::geometry::topology::sorted_sides(f).chunk_by(|x, y| x.0 == y.0) {
        for x in &run[1..] {
            sets.union((run[0].1 / 3) as usize, (x.1 / 3) as usize);
        }
    }
    (0..f.len()).map(|j| sets.find(j) as u32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::topology::topology;

    #[test]
    fn merged_vertices_are_within_the_tolerance_and_the_kept_ones_apart() {
        let mut rand = crate::testing::uniform(11);
        let tol = 0.01;
        let mut v: Vec<P3> = (0..2000).map(|_| [rand(), rand(), rand()]).collect();
        // Near copies of some, within and just past the tolerance, on cell borders too.
        for i in 0..400 {
            let d = if i % 2 == 0 { 0.9 * tol } else { 1.1 * tol };
            let mut q = v[i * 3];
            q[i % 3] += d;
            v.push(q);
        }
        v.push([0.5 * 2.0 * tol, 0.3, 0.3]);
        v.push([0.5 * 2.0 * tol + 0.5 * tol, 0.3, 0.3]);
        let rep = merge_vertices(&v, tol);
        for i in 0..v.len() {
            let r = rep[i] as usize;
            if r != i {
                assert!(r < i && rep[r] as usize == r && norm(sub(v[r], v[i])) <= tol, "{i} → {r}");
            } else {
                assert!((0..i).all(|j| rep[j] as usize != j || norm(sub(v[j], v[i])) > tol), "{i} kept beside an earlier kept vertex");
            }
        }
        assert!(rep.iter().enumerate().filter(|(i, r)| **r as usize != *i).count() >= 200);
    }

    #[test]
    fn merges_drops_and_keeps_the_big_piece() {
        // Two triangles of a square written with separate vertices, a repeated triangle,
        // a degenerate one, and a small far triangle.
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0, 5.0, 5.0],
            [5.1, 5.0, 5.0],
            [5.0, 5.1, 5.0],
        ];
        let f = vec![[0, 1, 2], [3, 4, 5], [0, 1, 2], [0, 1, 1], [6, 7, 8]];
        let (m, r) = clean(&SurfaceMesh::new(v, f));
        assert_eq!(r.merged_vertices, 2);
        assert_eq!(r.duplicate_triangles, 1);
        assert_eq!(r.degenerate_triangles, 1);
        assert_eq!(r.dropped_components.len(), 1);
        assert_eq!((m.v.len(), m.f.len()), (4, 2));
        let t = topology(m.v.len(), &m.f);
        assert_eq!((t.boundary_loops, t.non_manifold_edges, t.components), (1, 0, 1));
    }

    #[test]
    fn cuts_a_non_manifold_edge_and_splits_a_bowtie_vertex() {
        // Three triangles on edge 0-1; two triangles touching at vertex 5 only.
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -1.0, 0.0],
            [0.5, 0.0, 0.5],
            [3.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [4.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
        ];
        let f = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [5, 6, 7], [5, 9, 8], [0, 3, 8]];
        let (m, r) = clean(&SurfaceMesh::new(v, f));
        assert_eq!(r.non_manifold_edges.len(), 1);
        assert_eq!(r.non_manifold_triangles_dropped, 1);
        let t = topology(m.v.len(), &m.f);
        assert_eq!(t.non_manifold_edges, 0);
        // Vertex 5 joins two lone triangles, vertex 8 one of them to the main piece.
        assert_eq!(r.split_vertices, 2);
        assert_eq!(r.dropped_components.len(), 2);
        assert_eq!(m.f.len(), 3);
    }
}
