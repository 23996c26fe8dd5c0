//! The triangles round the electrode outlines, mended after the outlines are drawn into a
//! fixed surface: drawing moves the nearest vertices onto the contour and splits the sides
//! the contour crosses, which leaves thin triangles along it (on the phantom, 29 % of the
//! triangles touching an outline had a radius ratio under 0.8, against 7 % elsewhere), and
//! each is the foot of a poor tet. Within a few rings of an outline, edges are flipped where
//! that raises the pair's least angle (never an outline edge, a crease's or one between
//! triangles that bend apart), and vertices move to the area-weighted centroid of their
//! triangles, in the tangent plane and back onto the surface, where that raises their
//! triangles' least angle and turns none over. The outlines' and creases' vertices stay.

use crate::geometry::measures::min_angle;
use crate::geometry::vec3::{cross, dot, norm, sub, P3};
use crate::hash::HashSet;
use crate::mesh::SurfaceMesh;

/// What the mending did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Mended {
    pub flips: usize,
    pub moves: usize,
}

/// Rings round the outlines that may change, and rounds of flips and moves.
const RINGS: usize = 2;
const ROUNDS: usize = 4;
/// Two triangles are flipped only if their normals are within this angle (degrees): the
/// flip then keeps the surface's shape.
const FLAT: f64 = 10.0;

fn unit_normal(a: P3, b: P3, c: P3) -> Option<P3> {
    let n = cross(sub(b, a), sub(c, a));
    let l = norm(n);
    (l > 0.0).then(|| n.map(|x| x / l))
}

fn key(a: u32, b: u32) -> [u32; 2] {
    [a.min(b), a.max(b)]
}

/// Mends `s` round its outlines (the edges between triangles of different `face_electrode`)
/// as above; `project` puts a point onto the surface. `creases` are edges to keep.
pub fn mend_round_outlines(s: &mut SurfaceMesh, face_electrode: &[u32], creases: &[(u32, u32)], project: &dyn Fn(P3) -> P3) -> Mended {
    let n = s.v.len();
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (j, t) in s.f.iter().enumerate() {
        t.iter().for_each(|&i| faces_of[i as usize].push(j as u32));
    }
    // The edges to keep: the outlines' and the creases'; their vertices stay.
    let outline = crate::geometry::topology::outline_edges(&s.f, face_electrode);
    let mut kept: HashSet<[u32; 2]> = creases.iter().map(|&(a, b)| key(a, b)).collect();
    let mut stays = vec![false; n];
    let mut zone = vec![false; n];
    for e in outline.keys() {
        kept.insert(*e);
        e.iter().for_each(|&i| zone[i as usize] = true);
    }
    for e in &kept {
        e.iter().for_each(|&i| stays[i as usize] = true);
    }
    for _ in 0..RINGS {
        let next: Vec<usize> = (0..n).filter(|&i| zone[i]).collect();
        for i in next {
            for &j in &faces_of[i] {
                s.f[j as usize].iter().for_each(|&k| zone[k as usize] = true);
            }
        }
    }
    let mut mended = Mended::default();
    for _ in 0..ROUNDS {
        let flips = flip_round(s, face_electrode, &mut faces_of, &kept, &zone);
        let moves = move_round(s, &faces_of, &stays, &zone, project);
        mended.flips += flips;
        mended.moves += moves;
        if flips + moves == 0 {
            break;
        }
    }
    mended
}

/// One pass of flips over the edges in the zone.
fn flip_round(s: &mut SurfaceMesh, tags: &[u32], faces_of: &mut [Vec<u32>], kept: &HashSet<[u32; 2]>, zone: &[bool]) -> usize {
    let mut flips = 0;
    for j in 0..s.f.len() {
        for k in 0..3 {
            let t = s.f[j];
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            if !zone[a as usize] || !zone[b as usize] || kept.contains(&key(a, b)) {
                continue;
            }
            let Some(&g) = faces_of[a as usize].iter().find(|&&g| g as usize != j && s.f[g as usize].contains(&b)) else { continue };
            let g = g as usize;
            if tags[g] != tags[j] {
                continue;
            }
            let Some(&d) = s.f[g].iter().find(|&&x| x != a && x != b) else { continue };
            // d must not already be joined to c (the flip would double an edge).
            if c == d || faces_of[c as usize].iter().any(|&h| s.f[h as usize].contains(&d)) {
                continue;
            }
            let p = |i: u32| s.v[i as usize];
            let (Some(n1), Some(n2)) = (unit_normal(p(a), p(b), p(c)), unit_normal(p(b), p(a), p(d))) else { continue };
            if dot(n1, n2) < FLAT.to_radians().cos() {
                continue;
            }
            // Triangle (a, b, c) and (b, a, d) become (c, d, b) and (d, c, a).
            let (Some(m1), Some(m2)) = (unit_normal(p(c), p(d), p(b)), unit_normal(p(d), p(c), p(a))) else { continue };
            let up = [0, 1, 2].map(|x| n1[x] + n2[x]);
            if dot(m1, up) <= 0.0 || dot(m2, up) <= 0.0 {
                continue;
            }
            let before = min_angle(p(a), p(b), p(c)).min(min_angle(p(b), p(a), p(d)));
            let after = min_angle(p(c), p(d), p(b)).min(min_angle(p(d), p(c), p(a)));
            if after <= before + 1.0 {
                continue;
            }
            s.f[j] = [c, d, b];
            s.f[g] = [d, c, a];
            faces_of[a as usize].retain(|&h| h as usize != j);
            faces_of[b as usize].retain(|&h| h as usize != g);
            faces_of[c as usize].push(g as u32);
            faces_of[d as usize].push(j as u32);
            flips += 1;
        }
    }
    flips
}

/// One pass of vertex moves over the zone, in vertex order.
fn move_round(s: &mut SurfaceMesh, faces_of: &[Vec<u32>], stays: &[bool], zone: &[bool], project: &dyn Fn(P3) -> P3) -> usize {
    let mut moves = 0;
    for i in 0..s.v.len() {
        if !zone[i] || stays[i] || faces_of[i].is_empty() {
            continue;
        }
        let (mut c, mut nsum, mut w) = ([0.0; 3], [0.0; 3], 0.0);
        for &j in &faces_of[i] {
            let [a, b, d] = s.f[j as usize].map(|x| s.v[x as usize]);
            let m = cross(sub(b, a), sub(d, a));
            let area = 0.5 * norm(m);
            (0..3).for_each(|k| {
                c[k] += area * (a[k] + b[k] + d[k]) / 3.0;
                nsum[k] += m[k];
            });
            w += area;
        }
        let l = norm(nsum);
        if w <= 0.0 || l == 0.0 {
            continue;
        }
        let nn = nsum.map(|x| x / l);
        let x = s.v[i];
        let c = c.map(|v| v / w);
        let off = dot(nn, sub(x, c));
        let q = project([0, 1, 2].map(|k| c[k] + off * nn[k]));
        let star = |at: P3| -> Option<f64> {
            let mut worst = 180.0f64;
            for &j in &faces_of[i] {
                let t = s.f[j as usize];
                let [a, b, d] = t.map(|k| if k as usize == i { at } else { s.v[k as usize] });
                let old = t.map(|k| s.v[k as usize]);
                let (Some(m), Some(o)) = (unit_normal(a, b, d), unit_normal(old[0], old[1], old[2])) else { return None };
                if dot(m, o) < 0.5 {
                    return None;
                }
                worst = worst.min(min_angle(a, b, d));
            }
            Some(worst)
        };
        let (Some(now), Some(then)) = (star(x), star(q)) else { continue };
        if then > now + 0.1 {
            s.v[i] = q;
            moves += 1;
        }
    }
    moves
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat square grid of unit cells, each cut by the same diagonal, with one vertex
    /// pulled aside: its triangles are poor until it moves back.
    fn grid(n: usize) -> SurfaceMesh {
        let mut v = Vec::new();
        for y in 0..=n {
            for x in 0..=n {
                v.push([x as f64, y as f64, 0.0]);
            }
        }
        let id = |x: usize, y: usize| (y * (n + 1) + x) as u32;
        let mut f = Vec::new();
        for y in 0..n {
            for x in 0..n {
                f.push([id(x, y), id(x + 1, y), id(x + 1, y + 1)]);
                f.push([id(x, y), id(x + 1, y + 1), id(x, y + 1)]);
            }
        }
        SurfaceMesh::new(v, f)
    }

    fn worst(s: &SurfaceMesh) -> f64 {
        s.f.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| s.v[i as usize]);
                min_angle(a, b, c)
            })
            .fold(180.0, f64::min)
    }

    #[test]
    fn a_vertex_pulled_aside_next_to_an_outline_goes_back_and_the_outline_stays() {
        let mut s = grid(6);
        // The "electrode": the cells with x < 3 (an outline along x = 3).
        let tags: Vec<u32> =
            s.f.iter()
                .map(|t| {
                    let c = (s.v[t[0] as usize][0] + s.v[t[1] as usize][0] + s.v[t[2] as usize][0]) / 3.0;
                    u32::from(c < 3.0)
                })
                .collect();
        let pulled = 3 * 7 + 4; // (4, 3): one column off the outline
        s.v[pulled] = [4.6, 3.3, 0.0];
        let outline_before: Vec<P3> = (0..=6).map(|y| s.v[y * 7 + 3]).collect();
        let area = |s: &SurfaceMesh, tags: &[u32]| {
            s.f.iter()
                .zip(tags)
                .filter(|(_, &e)| e == 1)
                .map(|(t, _)| {
                    let [a, b, c] = t.map(|i| s.v[i as usize]);
                    0.5 * norm(cross(sub(b, a), sub(c, a)))
                })
                .sum::<f64>()
        };
        let before = worst(&s);
        let done = mend_round_outlines(&mut s, &tags, &[], &|p: P3| [p[0], p[1], 0.0]);
        assert!(done.moves > 0, "{done:?}");
        assert!(worst(&s) > before + 5.0, "{before} -> {}", worst(&s));
        assert!(norm(sub(s.v[pulled], [4.0, 3.0, 0.0])) < 0.3, "{:?}", s.v[pulled]);
        // The outline's vertices and the electrode's area are as they were.
        assert_eq!((0..=6).map(|y| s.v[y * 7 + 3]).collect::<Vec<_>>(), outline_before);
        assert!((area(&s, &tags) - 18.0).abs() < 1e-9, "{}", area(&s, &tags));
    }
}
