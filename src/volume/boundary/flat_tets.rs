//! Flat tets on the boundary between surface nodes: flipped away (3-2) where they lie on two
//! of a fixed surface's own triangles, peeled off otherwise.

use rayon::prelude::*;

use crate::geometry::level_set::LevelSet;
use crate::geometry::vec3::P3;
use crate::volume::quality::min_dihedral as min_dihedral_of;

/// Removes flat tets lying on the boundary between surface nodes (`surface_node`).
/// With two boundary faces, the tet's other two faces take their place when the edge they
/// share is not on the boundary yet. With one boundary face over a surface node that the
/// boundary skips (the tet lies in the surface), the node's three faces take its place.
/// Either way only if the faces that come to the boundary lie within `tolerance(x)` of the
/// surface.
pub fn peel_flat_boundary_tets(
    level_set: &LevelSet,
    p: &[P3],
    t: &mut Vec<[u32; 4]>,
    surface_node: &[bool],
    min_dihedral: f64,
    tolerance: &dyn Fn(P3) -> f64,
) -> usize {
    let mut total = 0;
    use crate::volume::incidence::{groups, keyed, run_of};
    for _ in 0..10 {
        // Each face's tets, in a sorted list; the boundary's edges and nodes. Only faces
        // with a surface node: the faces looked up below have three, the boundary edges
        // two and the boundary nodes one.
        let faces = keyed(t, |x| crate::volume::tets::sorted_faces(x).into_iter().filter(|f| f.iter().any(|&i| surface_node[i as usize])));
        let once = |f: &[u32; 3]| run_of(&faces, f).len() == 1;
        let mut boundary_edges: crate::hash::HashSet<[u32; 2]> = crate::hash::HashSet::default();
        let mut boundary_nodes: crate::hash::HashSet<u32> = crate::hash::HashSet::default();
        for f in groups(&faces).filter(|g| g.len() == 1).map(|g| g[0].0) {
            for (a, b) in [(0, 1), (1, 2), (0, 2)] {
                boundary_edges.insert([f[a].min(f[b]), f[a].max(f[b])]);
            }
            boundary_nodes.extend(f.iter().copied());
        }
        let mut gone = vec![false; t.len()];
        // Edges and nodes whose surroundings changed this round: one change at a time there.
        let mut changed: crate::hash::HashSet<[u32; 2]> = crate::hash::HashSet::default();
        let mut touched: crate::hash::HashSet<u32> = crate::hash::HashSet::default();
        for (j, tet) in t.iter().enumerate() {
            if tet.iter().any(|&i| !surface_node[i as usize]) || tet.iter().any(|i| touched.contains(i)) {
                continue;
            }
            // Faces opposite vertex k; which are on the boundary.
            let faces: Vec<usize> = (0..4)
                .filter(|&k| {
                    let mut f: Vec<u32> = (0..4).filter(|&x| x != k).map(|x| tet[x]).collect();
                    f.sort_unstable();
                    once(&[f[0], f[1], f[2]])
                })
                .collect();
            if faces.is_empty() || faces.len() > 2 || min_dihedral_of(p, *tet) >= min_dihedral {
                continue;
            }
            if faces.len() == 2 {
                // The boundary faces are opposite vertices k1, k2: the new boundary edge is k1-k2.
                let e = [tet[faces[0]].min(tet[faces[1]]), tet[faces[0]].max(tet[faces[1]])];
                if boundary_edges.contains(&e) || changed.contains(&e) {
                    continue;
                }
                let other: Vec<u32> = (0..4).filter(|k| !faces.contains(k)).map(|k| tet[k]).collect();
                let e_old = [other[0].min(other[1]), other[0].max(other[1])];
                if changed.contains(&e_old) {
                    continue;
                }
                changed.insert(e);
                changed.insert(e_old);
            } else {
                // The node opposite the boundary face must not be on the boundary already.
                let node = tet[faces[0]];
                if boundary_nodes.contains(&node) {
                    continue;
                }
            }
            // The faces that become boundary must lie on the surface.
            let on_surface = (0..4).filter(|k| !faces.contains(k)).all(|k| {
                let f: Vec<P3> = (0..4).filter(|&x| x != k).map(|x| p[tet[x] as usize]).collect();
                let c = [0, 1, 2].map(|m| (f[0][m] + f[1][m] + f[2][m]) / 3.0);
                level_set.distance(c).abs() <= tolerance(c)
            });
            if !on_surface {
                continue;
            }
            touched.extend(tet.iter().copied());
            gone[j] = true;
        }
        let n = gone.iter().filter(|g| **g).count();
        if n == 0 {
            break;
        }
        total += n;
        crate::volume::tets::retain_unless(t, &gone);
    }
    total
}

/// A flat tet on the boundary whose two boundary faces are the surface's own triangles
/// (`own`) and whose two inner faces are not: where both inner faces carry tets with one
/// apex q and their shared edge has only these three tets round it, a 3-2 flip puts q on
/// the two own triangles instead, and the flat tet is gone. Returns the flips made.
pub fn flip_flat_boundary_tets(p: &[P3], t: &mut Vec<[u32; 4]>, own: &crate::hash::HashSet<[u32; 3]>, min_dihedral: f64) -> usize {
    use crate::volume::incidence::Stars;
    let faces_of = crate::volume::tets::sorted_faces;
    // Each node's tets, and so each face's (a sorted list of all 1.2M faces took 50 ms at
    // the paper's size for the thousand flat tets looked at; hash maps of lists, 42 MB).
    let stars = Stars::new(p.len(), t);
    let users = |f: &[u32; 3]| -> Vec<usize> { stars.holding(t, f).collect() };
    let min_angle = |x: [u32; 4]| min_dihedral_of(p, x);
    // The tets under the floor, found in parallel (at the paper's size about 1,000 of 300,000).
    let flat: Vec<usize> = (0..t.len()).into_par_iter().filter(|&j| !(min_angle(t[j]) >= min_dihedral)).collect();
    let mut gone = vec![false; t.len()];
    let mut added = Vec::new();
    for j in flat {
        let x = t[j];
        if gone[j] {
            continue;
        }
        let faces = faces_of(&x);
        let outer: Vec<usize> = (0..4).filter(|&k| users(&faces[k]).len() == 1).collect();
        if outer.len() != 2 || !outer.iter().all(|&k| own.contains(&faces[k])) {
            continue;
        }
        let inner: Vec<usize> = (0..4).filter(|k| !outer.contains(k)).collect();
        if inner.iter().any(|&k| own.contains(&faces[k])) {
            continue;
        }
        // The inner faces are opposite vertices inner[0], inner[1]; they share the edge of
        // the other two (the outer faces' vertices opposite are x[outer]).
        let nb: Vec<usize> = inner.iter().filter_map(|&k| users(&faces[k]).into_iter().find(|&o| o != j)).collect();
        if nb.len() != 2 || nb.iter().any(|&o| gone[o]) {
            continue;
        }
        let apex = |o: usize, f: [u32; 3]| t[o].into_iter().find(|v| !f.contains(v));
        let (Some(q1), Some(q2)) = (apex(nb[0], faces[inner[0]]), apex(nb[1], faces[inner[1]])) else { continue };
        let shared = [x[outer[0]].min(x[outer[1]]), x[outer[0]].max(x[outer[1]])];
        if q1 != q2 || stars.holding(t, &shared).count() != 3 {
            continue;
        }
        let made: Vec<[u32; 4]> = outer
            .iter()
            .map(|&k| {
                let f = faces[k];
                crate::volume::quality::positively(p, [f[0], f[1], f[2], q1])
            })
            .collect();
        let flat = {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            crate::volume::quality::volume(a, b, c, d)
        };
        let positive = crate::volume::quality::fills_the_same(p, &[x, t[nb[0]], t[nb[1]]], &made, flat);
        let worst_before = nb.iter().map(|&o| min_angle(t[o])).fold(min_angle(x), f64::min);
        if !positive || made.iter().map(|y| min_angle(*y)).fold(180.0, f64::min) <= worst_before {
            continue;
        }
        gone[j] = true;
        nb.iter().for_each(|&o| gone[o] = true);
        added.extend(made);
    }
    let n = added.len() / 2;
    crate::volume::tets::retain_unless(t, &gone);
    t.extend(added);
    n
}
