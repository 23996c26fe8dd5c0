//! The boundary of a tet mesh: faces used by one tet, oriented outward, and the electrode
//! each lies under.

use rayon::prelude::*;

use crate::geometry::topology::edge_key;

use crate::volume::incidence::Stars;
use crate::volume::quality::volume;

use crate::geometry::vec3::P3;

/// The face of a tet opposite each corner, wound outward for a positive tet ((b−a)×(c−a)
/// of face (a, b, c) points away from the fourth corner).
const OUTWARD: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// Faces used by exactly one tet, wound so that their normal points out of that tet, sorted.
pub fn boundary_faces(p: &[P3], t: &[[u32; 4]]) -> Vec<[u32; 3]> {
    boundary_faces_and_tets(p, t).into_iter().map(|(f, _)| f).collect()
}

/// As `boundary_faces`, each with the tet that uses it.
pub fn boundary_faces_and_tets(p: &[P3], t: &[[u32; 4]]) -> Vec<([u32; 3], u32)> {
    let stars = Stars::new(p.len(), t);
    let mut out: Vec<([u32; 3], u32)> = (0..p.len())
        .into_par_iter()
        .with_min_len(1024)
        .fold(
            || (Vec::new(), Vec::new()),
            |(mut out, mut scratch), v| {
                let v32 = v as u32;
                let star = stars.of(v);
                faces_once(t, star, v32, true, &mut scratch);
                // The one tet of each such face (most nodes have none).
                for &j in star.iter().filter(|_| !scratch.is_empty()) {
                    let x = t[j as usize];
                    for (k, face) in OUTWARD.iter().enumerate() {
                        if x[k] != v32 && other_two(x, face, v32).is_some_and(|key| scratch.binary_search(&key).is_ok()) {
                            let f = face.map(|c| x[c]);
                            let [a, b, c, d] = x.map(|i| p[i as usize]);
                            out.push((if volume(a, b, c, d) > 0.0 { f } else { [f[0], f[2], f[1]] }, j));
                        }
                    }
                }
                (out, scratch)
            },
        )
        .map(|(out, _)| out)
        .reduce(Vec::new, |mut a, b| {
            a.extend(b);
            a
        });
    out.sort_unstable();
    out
}

/// Whether each of the `n` nodes is on a face used by exactly one tet (`stars` of `t`).
pub fn on_boundary(n: usize, t: &[[u32; 4]], stars: &Stars) -> Vec<bool> {
    (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map_init(Vec::new, |scratch, v| {
            faces_once(t, stars.of(v), v as u32, false, scratch);
            !scratch.is_empty()
        })
        .collect()
}

/// The nodes of face `face` (corners of tet `x`) other than `v`, less first and packed in
/// one number; none unless v is one of them.
fn other_two(x: [u32; 4], face: &[usize; 3], v: u32) -> Option<u64> {
    let mut others = face.iter().map(|&c| x[c]).filter(|&i| i != v);
    let (a, b) = (others.next()?, others.next()?);
    others.next().is_none().then(|| edge_key(a, b))
}

/// The faces holding node `v` that only one tet of its star uses, each as its other two
/// nodes (`other_two`), sorted, into `out`; with `least`, only those whose least node is v
/// (so that each face is found at one node).
fn faces_once(t: &[[u32; 4]], star: &[u32], v: u32, least: bool, out: &mut Vec<u64>) {
    out.clear();
    for &j in star {
        let x = t[j as usize];
        // The tet's corners other than v, two by two: its three faces holding v.
        let Some(at) = x.iter().position(|&c| c == v) else { continue };
        let o = [x[(at + 1) % 4], x[(at + 2) % 4], x[(at + 3) % 4]];
        for (a, b) in [(o[1], o[2]), (o[0], o[2]), (o[0], o[1])] {
            if !least || v < a.min(b) {
                out.push(edge_key(a, b));
            }
        }
    }
    out.sort_unstable();
    let mut keep = 0;
    let mut i = 0;
    while i < out.len() {
        let run = out[i..].iter().take_while(|&&e| e == out[i]).count();
        if run == 1 {
            out[keep] = out[i];
            keep += 1;
        }
        i += run;
    }
    out.truncate(keep);
}

/// For each boundary face, the ID of the electrode whose disc holds its centroid (chord
/// distance within the radius, facing the same way), else 0 (skin).
pub fn electrode_tags(p: &[P3], faces: &[[u32; 3]], electrodes: &[(u32, P3, P3, f64)]) -> Vec<i32> {
    faces
        .iter()
        .map(|f| {
            let c = [0, 1, 2].map(|k| f.iter().map(|&i| p[i as usize][k]).sum::<f64>() / 3.0);
            let [a, b, cc] = f.map(|i| p[i as usize]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]];
            let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            electrodes
                .iter()
                .find(|(_, centre, normal, r)| {
                    let d2: f64 = (0..3).map(|k| (c[k] - centre[k]).powi(2)).sum();
                    d2 <= r * r && (0..3).map(|k| n[k] * normal[k]).sum::<f64>() > 0.0
                })
                .map_or(0, |e| e.0 as i32)
        })
        .collect()
}

/// Area of a triangle.
pub fn area(p: &[P3], f: [u32; 3]) -> f64 {
    let [a, b, c] = f.map(|i| p[i as usize]);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_of_a_tet_point_out() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let faces = boundary_faces(&p, &[[0, 1, 2, 3]]);
        assert_eq!(faces.len(), 4);
        let centre = [0.25; 3];
        for f in faces {
            let [a, b, c] = f.map(|i| p[i as usize]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let out: f64 = (0..3).map(|k| n[k] * (a[k] - centre[k])).sum();
            assert!(out > 0.0, "face {f:?} points in");
        }
    }

    #[test]
    fn the_faces_found_round_each_node_are_those_a_count_of_every_face_finds_once() {
        // Random points' Delaunay tets, some dropped (holes and faces of three tets are
        // made by hand below), some turned negative.
        let mut rand = crate::testing::uniform(99);
        let p: Vec<P3> = (0..400).map(|_| [rand(), rand(), rand()]).collect();
        let all: Vec<[u32; 4]> = crate::volume::delaunay::Delaunay::new(&p).expect("delaunay").finite_tets().collect();
        let mut t: Vec<[u32; 4]> =
            all.iter().enumerate().filter(|(j, _)| j % 7 != 3).map(|(j, x)| if j % 5 == 0 { [x[1], x[0], x[2], x[3]] } else { *x }).collect();
        // A face used by three tets (its third tet repeated) is not on the boundary.
        t.push(t[10]);
        let mut count: std::collections::HashMap<[u32; 3], (usize, [u32; 3])> = Default::default();
        for x in &t {
            let positive = {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                volume(a, b, c, d) > 0.0
            };
            for face in OUTWARD {
                let f = face.map(|c| x[c]);
                let f = if positive { f } else { [f[0], f[2], f[1]] };
                let mut key = f;
                key.sort_unstable();
                count.entry(key).or_insert((0, f)).0 += 1;
            }
        }
        let mut once: Vec<[u32; 3]> = count.values().filter(|(n, _)| *n == 1).map(|(_, f)| *f).collect();
        once.sort_unstable();
        assert!(once.len() > 300, "{} faces once", once.len());
        assert_eq!(boundary_faces(&p, &t), once);
        let mut on = vec![false; p.len()];
        once.iter().flatten().for_each(|&k| on[k as usize] = true);
        assert_eq!(on_boundary(p.len(), &t, &Stars::new(p.len(), &t)), on);
        assert!(on.iter().any(|&b| !b), "some nodes are inside");
    }
}
