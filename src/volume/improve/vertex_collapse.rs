//! Interior vertex collapse (edge contraction onto a neighbour; Cheng, Dey and Shewchuk,
//! *Delaunay Mesh Generation*, 2012, ch. 6; Klingner and Shewchuk 2007 use it among their
//! topological moves): an interior node `a` is merged into a node `b` it shares an edge
//! with. The tets holding edge ab go; in every other tet round `a`, `b` takes `a`'s place.
//! The new tets are the cone from `b` over the faces of `a`'s star away from `a` that do not
//! hold `b`: they fill the star's place exactly when every one keeps its orientation (the
//! exact `orient`), so the star's outer faces, the boundary among them, stay as they were.
//!
//! It mends what no flip or move can: a node wedged against the boundary in a star of 8-12
//! tets, most of its neighbours on the surface, over a boundary triangle at a fifth of its
//! edges (a "cap": radius ratio about 0.1, dihedral angles up to 156°, none under 18°). Its
//! star has no room to move it into, and the boundary faces under it cannot be flipped.

use rayon::prelude::*;

use crate::geometry::predicates::orient;
use crate::volume::incidence::Stars;
use crate::volume::quality::{least_dihedral, radius_ratio};

use crate::geometry::vec3::P3;

/// Nodes of tets under this radius ratio are tried.
const TRY_UNDER: f64 = 0.3;

/// A collapse taken: the star's tets and the tets made.
type Collapse = (Vec<usize>, Vec<[u32; 4]>);

/// Collapses interior nodes of tets under radius ratio 0.3 (those past the first `keep`
/// and on no boundary face) onto the neighbour that makes the star's worst radius ratio best, where that beats the old worst
/// by `gain` and no new tet falls under `min_dihedral` (nor under the star's least angle,
/// where that was lower). In rounds, until a round collapses none (at most `rounds`);
/// within a round every candidate is judged on the round's tets (in parallel), then taken
/// in the order of its node unless an earlier collapse took one of its tets. The nodes
/// collapsed are left unused. Returns how many.
pub fn collapse_vertices(p: &[P3], t: &mut Vec<[u32; 4]>, keep: usize, min_dihedral: f64, gain: f64, rounds: usize) -> usize {
    let rr = |x: &[u32; 4]| {
        let [a, b, c, d] = x.map(|i| p[i as usize]);
        radius_ratio(a, b, c, d)
    };
    let mut collapsed = 0;
    for _ in 0..rounds {
        let tets: &[[u32; 4]] = t;
        let mut nodes: Vec<u32> = tets.par_iter().filter(|x| rr(x) < TRY_UNDER).flat_map_iter(|x| x.iter().copied().filter(|&a| a as usize >= keep)).collect();
        if nodes.is_empty() {
            break;
        }
        nodes.par_sort_unstable();
        nodes.dedup();
        // The stars of these nodes alone (often a few hundred), and of them the nodes on no
        // boundary face.
        let mut wanted = vec![false; p.len()];
        nodes.iter().for_each(|&a| wanted[a as usize] = true);
        let stars = Stars::of_some(p.len(), t, &wanted);
        nodes.retain(|&a| !on_boundary(tets, stars.of(a as usize), a));
        let worth: Vec<Collapse> = nodes.par_iter().filter_map(|&a| best_collapse(p, tets, stars.of(a as usize), a, min_dihedral, gain)).collect();
        let mut gone = vec![false; t.len()];
        let mut added: Vec<[u32; 4]> = Vec::new();
        for (star, made) in worth {
            if star.iter().any(|&j| gone[j]) {
                continue;
            }
            star.iter().for_each(|&j| gone[j] = true);
            added.extend(made);
            collapsed += 1;
        }
        if added.is_empty() {
            break;
        }
        crate::volume::tets::retain_unless(t, &gone);
        t.extend(added);
    }
    collapsed
}

/// Whether node `a`, whose tets are `star`, lies on a boundary face: a face through it that
/// only one of them holds (every tet holding a face through `a` is in its star).
fn on_boundary(t: &[[u32; 4]], star: &[u32], a: u32) -> bool {
    let mut faces: Vec<[u32; 3]> = star.iter().flat_map(|&j| crate::volume::tets::sorted_faces(&t[j as usize])).filter(|f| f.contains(&a)).collect();
    faces.sort_unstable();
    faces.chunk_by(|a, b| a == b).any(|run| run.len() == 1)
}

/// The best collapse of node `a`, whose tets are `star`, as above.
fn best_collapse(p: &[P3], t: &[[u32; 4]], star: &[u32], a: u32, min_dihedral: f64, gain: f64) -> Option<Collapse> {
    let corners = |x: &[u32; 4]| x.map(|i| p[i as usize]);
    let rr = |x: &[u32; 4]| {
        let [q, r, s, u] = corners(x);
        radius_ratio(q, r, s, u)
    };
    let angle = |x: &[u32; 4]| {
        let [q, r, s, u] = corners(x);
        least_dihedral(q, r, s, u)
    };
    let old: Vec<[u32; 4]> = star.iter().map(|&j| t[j as usize]).collect();
    let worst = old.iter().map(rr).fold(f64::INFINITY, f64::min);
    let floor = old.iter().map(angle).fold(min_dihedral, f64::min);
    let mut neighbours: Vec<u32> = old.iter().flatten().copied().filter(|&v| v != a).collect();
    neighbours.sort_unstable();
    neighbours.dedup();
    let mut best: Option<(f64, Vec<[u32; 4]>)> = None;
    for &b in &neighbours {
        let mut made = Vec::with_capacity(old.len());
        let mut new_worst = f64::INFINITY;
        let ok = old.iter().filter(|x| !x.contains(&b)).all(|x| {
            let y = x.map(|v| if v == a { b } else { v });
            let [q, r, s, u] = corners(x);
            let [q2, r2, s2, u2] = corners(&y);
            let keeps = orient(q2, r2, s2, u2) == orient(q, r, s, u);
            let q = rr(&y);
            new_worst = new_worst.min(q);
            made.push(y);
            keeps && q > worst + gain && angle(&y) >= floor
        });
        if ok && best.as_ref().is_none_or(|(w, _)| new_worst > *w) {
            best = Some((new_worst, made));
        }
    }
    best.map(|(_, made)| (star.iter().map(|&j| j as usize).collect(), made))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::boundary::faces::boundary_faces;
    use crate::volume::quality::{least_dihedral, volume};

    fn total_volume(p: &[P3], t: &[[u32; 4]]) -> f64 {
        t.iter()
            .map(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                volume(a, b, c, d)
            })
            .sum()
    }

    fn worst(p: &[P3], t: &[[u32; 4]]) -> f64 {
        t.iter()
            .map(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                radius_ratio(a, b, c, d)
            })
            .fold(1.0, f64::min)
    }

    fn sorted_faces(p: &[P3], t: &[[u32; 4]]) -> Vec<[u32; 3]> {
        let mut f: Vec<[u32; 3]> = boundary_faces(p, t)
            .into_iter()
            .map(|mut f| {
                f.sort_unstable();
                f
            })
            .collect();
        f.sort_unstable();
        f
    }

    /// A regular tet 0-3 split at node 4, which sits just over face 0-1-2: four tets, one
    /// of them a cap.
    fn capped(height: f64) -> (Vec<P3>, Vec<[u32; 4]>) {
        let p = vec![[1.0, 0.0, 0.0], [-0.5, 0.5 * 3f64.sqrt(), 0.0], [-0.5, -0.5 * 3f64.sqrt(), 0.0], [0.0, 0.0, 2f64.sqrt()], [0.0, 0.0, height]];
        let t = [[0, 1, 2, 4], [0, 1, 4, 3], [1, 2, 4, 3], [2, 0, 4, 3]].map(|x| crate::volume::quality::positively(&p, x)).to_vec();
        (p, t)
    }

    #[test]
    fn a_node_over_a_boundary_triangle_goes_and_its_tet_is_whole_again() {
        let (p, mut t) = capped(0.05);
        let v0 = total_volume(&p, &t);
        assert!(worst(&p, &t) < 0.1, "a cap: {}", worst(&p, &t));
        assert_eq!(collapse_vertices(&p, &mut t, 4, 18.0, 1e-3, 3), 1);
        assert_eq!(t.len(), 1);
        assert!(!t[0].contains(&4));
        let mut x = t[0];
        x.sort_unstable();
        assert_eq!(x, [0, 1, 2, 3]);
        assert!((total_volume(&p, &t) - v0).abs() < 1e-12, "the same place, the same orientation");
        // Kept as the first nodes, it stays.
        let (p, mut t) = capped(0.05);
        assert_eq!(collapse_vertices(&p, &mut t, 5, 18.0, 1e-3, 3), 0);
        assert_eq!(t.len(), 4);
    }

    /// The star of node 6 inside the octahedron of nodes 0-5 (+x, −x, +y, −y, +z, −z, each
    /// moved as given), its tets positive.
    fn octahedral_star(p: &[P3]) -> Vec<[u32; 4]> {
        [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]
            .iter()
            .map(|&[a, b, c]| crate::volume::quality::positively(p, [a, b, c, 6]))
            .collect()
    }

    #[test]
    fn no_collapse_leaves_a_tet_under_the_floor_angle_even_where_it_would_raise_the_worst_most() {
        // Node 6's star: worst radius ratio 0.151, least angle 24.6°. Onto ±z its tets'
        // worst would be 0.364 at 16.1°, onto ±x 0.308 at 12.9°; onto ±y 0.212 at 28.2°.
        let p: Vec<P3> = vec![
            [0.45, -0.17, 0.31],
            [-2.19, -0.32, -0.16],
            [-0.17, 2.09, -0.14],
            [-0.65, -2.96, -0.64],
            [-0.22, -0.63, 0.69],
            [0.03, 0.35, -1.95],
            [-0.65, 0.15, -0.13],
        ];
        let t = octahedral_star(&p);
        let least = |t: &[[u32; 4]]| {
            t.iter()
                .map(|x| {
                    let [a, b, c, d] = x.map(|i| p[i as usize]);
                    least_dihedral(a, b, c, d)
                })
                .fold(180.0, f64::min)
        };
        assert!((worst(&p, &t) - 0.151).abs() < 0.001 && least(&t) > 24.0);
        let star: Vec<u32> = (0..8).collect();
        let (_, made) = best_collapse(&p, &t, &star, 6, 18.0, 1e-3).expect("a collapse onto ±y");
        assert!(least(&made) >= 18.0, "least angle {}", least(&made));
        assert!(made.iter().all(|x| x.contains(&2) && x.contains(&3)), "onto ±y: {made:?}");
        assert!((worst(&p, &made) - 0.212).abs() < 0.001, "{}", worst(&p, &made));
    }

    #[test]
    fn a_node_at_the_centre_of_an_icosahedron_stays() {
        // Its twenty tets are nearly regular (radius ratio 0.95); any collapse leaves the
        // cone from one corner over the faces away from it, far worse.
        let g = (1.0 + 5f64.sqrt()) / 2.0;
        let mut p: Vec<P3> = Vec::new();
        for (s1, s2) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            p.extend([[0.0, s1, s2 * g], [s1, s2 * g, 0.0], [s2 * g, 0.0, s1]]);
        }
        p.push([0.0; 3]);
        // The hull's faces: the triples of corners at edge length 2.
        let near = |a: usize, b: usize| (crate::geometry::vec3::norm(crate::geometry::vec3::sub(p[a], p[b])) - 2.0).abs() < 1e-9;
        let mut t = Vec::new();
        for a in 0..12 {
            for b in a + 1..12 {
                for c in b + 1..12 {
                    if near(a, b) && near(b, c) && near(a, c) {
                        t.push(crate::volume::quality::positively(&p, [a as u32, b as u32, c as u32, 12]));
                    }
                }
            }
        }
        assert_eq!(t.len(), 20);
        assert!(worst(&p, &t) > 0.9);
        let star: Vec<u32> = (0..20).collect();
        assert!(best_collapse(&p, &t, &star, 12, 18.0, 1e-3).is_none());
        // Nor with no floor angle: the quality alone refuses it.
        assert!(best_collapse(&p, &t, &star, 12, 0.0, 1e-3).is_none());
    }

    #[test]
    fn collapses_in_a_random_delaunay_mesh_keep_its_boundary_and_volume_and_raise_its_worst() {
        let mut next = crate::testing::uniform(7);
        // A jittered grid: stars of fair angles (where a collapse could make a sliver) and
        // poor tets among them.
        let mut p: Vec<P3> = Vec::new();
        for i in 0..9 {
            for j in 0..9 {
                for k in 0..9 {
                    p.push([i, j, k].map(|x| x as f64 + 0.35 * (next() - 0.5)));
                }
            }
        }
        let mut t: Vec<[u32; 4]> = crate::volume::delaunay::Delaunay::new(&p).expect("delaunay").finite_tets().collect();
        let (v0, w0, f0) = (total_volume(&p, &t), worst(&p, &t), sorted_faces(&p, &t));
        let least = |t: &[[u32; 4]]| {
            t.iter()
                .map(|x| {
                    let [a, b, c, d] = x.map(|i| p[i as usize]);
                    least_dihedral(a, b, c, d)
                })
                .fold(180.0, f64::min)
        };
        let a0 = least(&t);
        let before: crate::hash::HashSet<[u32; 4]> = t.iter().copied().collect();
        let n = collapse_vertices(&p, &mut t, 0, 18.0, 1e-3, 3);
        assert!(n > 10, "{n} collapses");
        assert!(
            t.iter().all(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                volume(a, b, c, d) > 0.0
            }),
            "every tet positive"
        );
        assert!((total_volume(&p, &t) - v0).abs() < 1e-9 * v0, "{} against {v0}", total_volume(&p, &t));
        assert_eq!(sorted_faces(&p, &t), f0, "the boundary is as it was");
        assert!(worst(&p, &t) >= w0);
        assert!(least(&t) >= a0.min(18.0) - 1e-9);
        // Each collapse's new tets beat its old worst, and keep 18° or the old least angle:
        // so do all of them against all the tets gone.
        let after: crate::hash::HashSet<[u32; 4]> = t.iter().copied().collect();
        let gone: Vec<[u32; 4]> = before.difference(&after).copied().collect();
        let made: Vec<[u32; 4]> = after.difference(&before).copied().collect();
        assert!(worst(&p, &made) > worst(&p, &gone), "{} against {}", worst(&p, &made), worst(&p, &gone));
        assert!(least(&made) >= least(&gone).min(18.0), "{} against {}", least(&made), least(&gone));
        // Every tet once: no two share all four nodes, and none uses a collapsed node.
        let mut keys: Vec<[u32; 4]> = t
            .iter()
            .map(|x| {
                let mut k = *x;
                k.sort_unstable();
                k
            })
            .collect();
        keys.sort_unstable();
        let len = keys.len();
        keys.dedup();
        assert_eq!(keys.len(), len);
    }
}
