//! Boundary 2-2 flips that bring the surface's own triangles back. Where the mesh's boundary
//! holds the other diagonal of two surface triangles (a, b, c) and (a, b, d), that is faces
//! (a, c, d) and (b, c, d), and the two tets on them share their apex x (so edge c-d has
//! only these two tets round it), they become (a, b, c, x) and (a, b, d, x): the boundary
//! is the surface's own again, and an electrode outline along a-b is an edge of the mesh.

use crate::hash::{HashMap, HashSet};

use super::quality::{min_dihedral, volume};

type P3 = [f64; 3];

fn sorted3(mut f: [u32; 3]) -> [u32; 3] {
    f.sort_unstable();
    f
}

fn edge(a: u32, b: u32) -> [u32; 2] {
    [a.min(b), a.max(b)]
}

/// Flips as above, in rounds until none applies (at most `rounds`). A flip is made only
/// if both new tets are positive and their smallest dihedral angle is at least
/// `min_dihedral_floor` or no worse than the two tets' before. Returns the flips made.
pub fn restore_own_triangles(p: &[P3], t: &mut Vec<[u32; 4]>, surface: &[[u32; 3]], min_dihedral_floor: f64, rounds: usize) -> usize {
    // The surface's edges with their two opposite corners.
    let mut across: HashMap<[u32; 2], Vec<u32>> = HashMap::default();
    for f in surface {
        for k in 0..3 {
            across.entry(edge(f[k], f[(k + 1) % 3])).or_default().push(f[(k + 2) % 3]);
        }
    }
    let mut pairs: Vec<([u32; 2], [u32; 2])> = across.into_iter().filter(|(_, o)| o.len() == 2).map(|(e, o)| (e, [o[0], o[1]])).collect();
    pairs.sort_unstable();
    let mut total = 0;
    for _ in 0..rounds {
        let mut by_face: HashMap<[u32; 3], Vec<usize>> = HashMap::default();
        let mut edges: HashSet<[u32; 2]> = HashSet::default();
        for (j, x) in t.iter().enumerate() {
            for f in [[x[1], x[2], x[3]], [x[0], x[2], x[3]], [x[0], x[1], x[3]], [x[0], x[1], x[2]]] {
                by_face.entry(sorted3(f)).or_default().push(j);
            }
            for (a, b) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
                edges.insert(edge(x[a], x[b]));
            }
        }
        let boundary_tet = |f: [u32; 3]| by_face.get(&sorted3(f)).filter(|u| u.len() == 1).map(|u| u[0]);
        let mut gone = vec![false; t.len()];
        let mut added: Vec<[u32; 4]> = Vec::new();
        for &([a, b], [c, d]) in &pairs {
            if edges.contains(&[a, b]) {
                continue;
            }
            let (Some(t1), Some(t2)) = (boundary_tet([a, c, d]), boundary_tet([b, c, d])) else { continue };
            if t1 == t2 || gone[t1] || gone[t2] {
                continue;
            }
            let apex = |j: usize, f: [u32; 3]| t[j].into_iter().find(|v| !f.contains(v));
            let (Some(x1), Some(x2)) = (apex(t1, [a, c, d]), apex(t2, [b, c, d])) else { continue };
            if x1 != x2 {
                continue;
            }
            let orient = |mut y: [u32; 4]| {
                let [q0, q1, q2, q3] = y.map(|i| p[i as usize]);
                if volume(q0, q1, q2, q3) < 0.0 {
                    y.swap(0, 1);
                }
                y
            };
            let made = [orient([a, b, c, x1]), orient([a, b, d, x1])];
            let positive = made.iter().all(|y| {
                let [q0, q1, q2, q3] = y.map(|i| p[i as usize]);
                volume(q0, q1, q2, q3) > 0.0
            });
            let before = min_dihedral(p, t[t1]).min(min_dihedral(p, t[t2]));
            let after = made.iter().map(|y| min_dihedral(p, *y)).fold(180.0, f64::min);
            if !positive || (after < min_dihedral_floor && after < before) {
                continue;
            }
            gone[t1] = true;
            gone[t2] = true;
            added.extend(made);
        }
        if added.is_empty() {
            break;
        }
        total += added.len() / 2;
        let mut k = 0;
        t.retain(|_| {
            k += 1;
            !gone[k - 1]
        });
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
        let orient = |mut y: [u32; 4]| {
            let [a, b, c, d] = y.map(|i| p[i as usize]);
            if volume(a, b, c, d) < 0.0 {
                y.swap(0, 1);
            }
            y
        };
        let mut t = vec![orient([0, 2, 3, 4]), orient([1, 2, 3, 4])];
        let surface = [[0, 1, 2], [0, 3, 1]];
        assert_eq!(restore_own_triangles(&p, &mut t, &surface, 0.0, 3), 1);
        let mut got: Vec<[u32; 4]> = t.iter().map(|x| { let mut y = *x; y.sort_unstable(); y }).collect();
        got.sort_unstable();
        assert_eq!(got, vec![[0, 1, 2, 4], [0, 1, 3, 4]]);
        for x in &t {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            assert!(volume(a, b, c, d) > 0.0);
        }
        // The same total volume: the flip stays inside the square pyramid.
        let total: f64 = t.iter().map(|x| { let [a, b, c, d] = x.map(|i| p[i as usize]); volume(a, b, c, d) }).sum();
        assert!((total - 0.7 / 3.0).abs() < 1e-12, "{total}");
    }
}
