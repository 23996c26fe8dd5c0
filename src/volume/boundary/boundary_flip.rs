//! Boundary flips that bring the surface's own triangles back. Where the mesh's boundary
//! holds the other diagonal of two surface triangles (a, b, c) and (a, b, d), that is faces
//! (a, c, d) and (b, c, d), and the two tets on them share their apex x (so edge c-d has
//! only these two tets round it), they become (a, b, c, x) and (a, b, d, x) (2-2); where a
//! third tet lies between them round c-d, the three become four without edge c-d (3-4).
//! The boundary is the surface's own again, and an electrode outline along a-b is an edge
//! of the mesh.

use rayon::prelude::*;

use crate::geometry::topology::edge_key;
use crate::hash::HashMap;

use crate::volume::incidence::{keyed, run_of};
use crate::volume::quality::{fills_the_same, min_dihedral, positively, volume};
use crate::volume::tets::{sorted_edges, sorted_faces};

use crate::geometry::vec3::P3;

fn sorted3(mut f: [u32; 3]) -> [u32; 3] {
    f.sort_unstable();
    f
}

fn edge(a: u32, b: u32) -> [u32; 2] {
    [a.min(b), a.max(b)]
}

/// Flips as above, in rounds until none applies (at most `rounds`). A flip restoring the
/// surface edge a-b is made only if the new tets fill the old ones' place and their smallest
/// dihedral angle is at least `floor([a, b])` (a < b) or no worse than the old tets'.
/// Returns the flips made.
pub fn restore_own_triangles(p: &[P3], t: &mut Vec<[u32; 4]>, surface: &[[u32; 3]], floor: &dyn Fn([u32; 2]) -> f64, rounds: usize) -> usize {
    // The surface's edges with their two opposite corners.
    let mut across: HashMap<[u32; 2], Vec<u32>> = HashMap::default();
    for f in surface {
        for k in 0..3 {
            across.entry(edge(f[k], f[(k + 1) % 3])).or_default().push(f[(k + 2) % 3]);
        }
    }
    let mut pairs: Vec<([u32; 2], [u32; 2])> = across.into_iter().filter(|(_, o)| o.len() == 2).map(|(e, o)| (e, [o[0], o[1]])).collect();
    pairs.sort_unstable();
    // Every face looked up below holds two of the surface's vertices (the first nodes), and
    // every edge one: the lists hold only those (about a fifth at the paper's size).
    let n_surface = surface.iter().flatten().max().map_or(0, |&m| m as usize + 1);
    let on = |i: &u32| (*i as usize) < n_surface;
    let mut total = 0;
    for _ in 0..rounds {
        // Each face's tets and the edges, in sorted lists.
        let faces = keyed(t, |x| sorted_faces(x).into_iter().filter(|f| f.iter().filter(|i| on(i)).count() >= 2));
        // (Packed in one number each: a sort of numbers is the quicker.)
        let mut edges: Vec<u64> =
            t.par_iter().flat_map_iter(|x| sorted_edges(x).into_iter().filter(|e| e.iter().any(on)).map(|e| edge_key(e[0], e[1]))).collect();
        edges.par_sort_unstable();
        edges.dedup();
        let has_edge = |e: &[u32; 2]| edges.binary_search(&edge_key(e[0], e[1])).is_ok();
        let users = |f: [u32; 3]| -> Vec<usize> { run_of(&faces, &sorted3(f)).iter().map(|x| x.1 as usize).collect() };
        let boundary_tet = |f: [u32; 3]| Some(users(f)).filter(|u| u.len() == 1).map(|u| u[0]);
        let mut gone = vec![false; t.len()];
        let mut added: Vec<[u32; 4]> = Vec::new();
        let mut flips = 0;
        for &([a, b], [c, d]) in &pairs {
            if has_edge(&[a, b]) {
                continue;
            }
            let (Some(t1), Some(t2)) = (boundary_tet([a, c, d]), boundary_tet([b, c, d])) else { continue };
            if t1 == t2 || gone[t1] || gone[t2] {
                continue;
            }
            let apex = |j: usize, f: [u32; 3]| t[j].into_iter().find(|v| !f.contains(v));
            let (Some(x1), Some(x2)) = (apex(t1, [a, c, d]), apex(t2, [b, c, d])) else { continue };
            // The boundary moves across the flat tet of the four surface nodes.
            let flat = {
                let [q0, q1, q2, q3] = [a, b, c, d].map(|i| p[i as usize]);
                volume(q0, q1, q2, q3)
            };
            let worst = |tets: &[[u32; 4]]| tets.iter().map(|y| min_dihedral(p, *y)).fold(180.0, f64::min);
            let (old, made): (Vec<usize>, Vec<[u32; 4]>) = if x1 == x2 {
                let made = vec![positively(p, [a, b, c, x1]), positively(p, [a, b, d, x1])];
                if !fills_the_same(p, &[t[t1], t[t2]], &made, flat) {
                    continue;
                }
                (vec![t1, t2], made)
            } else {
                // Three tets round c-d: t1, m on (c, d, x1, x2), t2. Without c-d the place
                // is two pyramids over the quad a-x1-x2-b, apexes c and d, each cut by the
                // same diagonal of the quad (the better of the two).
                let Some(&m) = users([c, d, x1]).iter().find(|&&o| o != t1) else { continue };
                if gone[m] || !t[m].contains(&x2) || !Some(users([c, d, x2])).is_some_and(|u| u.contains(&m) && u.contains(&t2)) {
                    continue;
                }
                let cut = |[u, v]: [u32; 2], [w, z]: [u32; 2]| {
                    [c, d].into_iter().flat_map(|apex| [positively(p, [apex, u, v, w]), positively(p, [apex, u, w, z])]).collect::<Vec<_>>()
                };
                // Diagonal a-x2: triangles (a, x1, x2), (a, x2, b); diagonal x1-b: (a, x1, b), (x1, x2, b).
                let choices = [(edge(a, x2), cut([a, x1], [x2, b])), (edge(x1, b), cut([x1, x2], [b, a]))];
                let old = [t[t1], t[m], t[t2]];
                let Some((_, made)) = choices
                    .into_iter()
                    .filter(|(diagonal, made)| !has_edge(diagonal) && fills_the_same(p, &old, made, flat))
                    .max_by(|x, y| worst(&x.1).total_cmp(&worst(&y.1)))
                else {
                    continue;
                };
                (vec![t1, m, t2], made)
            };
            let before = old.iter().map(|&j| min_dihedral(p, t[j])).fold(180.0, f64::min);
            let after = worst(&made);
            if after < floor([a, b]) && after < before {
                continue;
            }
            old.iter().for_each(|&j| gone[j] = true);
            flips += 1;
            added.extend(made);
        }
        if added.is_empty() {
            break;
        }
        total += flips;
        crate::volume::tets::retain_unless(t, &gone);
        t.extend(added);
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tets_on_the_wrong_diagonal_are_flipped_onto_the_surface_triangles() {
        // A square a b c d... in z = 0 as surface triangles (0, 1, 2) and (0, 3, 1) with
        // diagonal 0-1; the mesh has the other diagonal 2-3 under apex 4.
        let p = [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.5, 0.5, -0.7]];
        let mut t = vec![positively(&p, [0, 2, 3, 4]), positively(&p, [1, 2, 3, 4])];
        let surface = [[0, 1, 2], [0, 3, 1]];
        assert_eq!(restore_own_triangles(&p, &mut t, &surface, &|_| 0.0, 3), 1);
        let mut got: Vec<[u32; 4]> = t
            .iter()
            .map(|x| {
                let mut y = *x;
                y.sort_unstable();
                y
            })
            .collect();
        got.sort_unstable();
        assert_eq!(got, vec![[0, 1, 2, 4], [0, 1, 3, 4]]);
        for x in &t {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            assert!(volume(a, b, c, d) > 0.0);
        }
        // The same total volume: the flip stays inside the square pyramid.
        let total: f64 = t
            .iter()
            .map(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                volume(a, b, c, d)
            })
            .sum();
        assert!((total - 0.7 / 3.0).abs() < 1e-12, "{total}");
    }

    #[test]
    fn three_tets_round_the_wrong_diagonal_become_four_on_the_surface_triangles() {
        // The same square; below it apexes 4 (on 0's side) and 5 (on 1's side), and the
        // tets (0, 2, 3, 4), (2, 3, 4, 5), (1, 2, 3, 5) round the wrong diagonal 2-3.
        let p = [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.3, -0.6], [0.7, 0.7, -0.6]];
        let mut t = vec![positively(&p, [0, 2, 3, 4]), positively(&p, [2, 3, 4, 5]), positively(&p, [1, 2, 3, 5])];
        let vol = |t: &[[u32; 4]]| {
            t.iter()
                .map(|x| {
                    let [a, b, c, d] = x.map(|i| p[i as usize]);
                    volume(a, b, c, d)
                })
                .sum::<f64>()
        };
        let before = vol(&t);
        assert_eq!(restore_own_triangles(&p, &mut t, &[[0, 1, 2], [0, 3, 1]], &|_| 0.0, 3), 1);
        assert_eq!(t.len(), 4);
        assert!((vol(&t) - before).abs() < 1e-12 * before);
        for x in &t {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            assert!(volume(a, b, c, d) > 0.0);
            assert!(!(x.contains(&2) && x.contains(&3)), "edge 2-3 is still there: {x:?}");
        }
        // The top faces are the surface's triangles now.
        let faces = crate::volume::boundary::faces::boundary_faces(&p, &t);
        let top: Vec<[u32; 3]> = faces.iter().map(|f| sorted3(*f)).filter(|f| f.iter().all(|&i| i < 4)).collect();
        assert_eq!(top.len(), 2);
        assert!(top.contains(&[0, 1, 2]) && top.contains(&[0, 1, 3]), "{top:?}");
    }
}
