//! A new node for a flat tet that no flip removes: a tet with two faces on the boundary (on
//! a fixed surface, two of the surface's own triangles meeting at a shallow fold, often at
//! an electrode's outline, whose triangles are kept). Its two inner faces share an edge ab;
//! the n tets round ab are replaced by a new free node s joined to their 2n faces that do
//! not hold ab (each old tet with a, and once with b, turned into s). Every new tet must be
//! positive by the exact `orient`: s is then inside the tets' union, and the new tets fill
//! it. Of a few places between the flat tet and the far vertices of the ring, s goes where
//! the least dihedral angle of the new tets is largest, and only if that beats the old.
//! The boundary faces stay the same; the node is free for the smoothing that follows.

use rayon::prelude::*;

use crate::geometry::predicates::orient;
use crate::volume::incidence::Stars;
use crate::volume::quality::least_dihedral;

use crate::geometry::vec3::P3;

/// Where s may go: this share of the way from the flat tet's centroid to the mean of the
/// ring's other vertices (each as often as a tet of the ring holds it).
const PLACES: [f64; 5] = [0.2, 0.35, 0.5, 0.65, 0.8];

/// Inserts nodes as above for each tet under `floor` (degrees) with two boundary faces and
/// whose two inner faces' edge has a closed ring of tets. Returns the nodes added (at the
/// end of `p`).
pub fn insert_at_flat_tets(p: &mut Vec<P3>, t: &mut Vec<[u32; 4]>, floor: f64) -> usize {
    let angle = |p: &[P3], x: &[u32; 4]| {
        let [a, b, c, d] = x.map(|i| p[i as usize]);
        least_dihedral(a, b, c, d)
    };
    let flat: Vec<usize> = (0..t.len()).into_par_iter().filter(|&j| angle(p, &t[j]) < floor).collect();
    if flat.is_empty() {
        return 0;
    }
    // The tets round each node, for the faces' and edges' tets of the few flat tets.
    let stars = Stars::new(p.len(), t);
    let mut gone = vec![false; t.len()];
    let mut added: Vec<[u32; 4]> = Vec::new();
    let mut nodes = 0;
    for j in flat {
        if gone[j] {
            continue;
        }
        let x = t[j];
        let faces = crate::volume::tets::sorted_faces(&x);
        // Face k is opposite vertex k: the inner faces' shared edge is the two vertices
        // whose opposite faces are the outer ones.
        let outer: Vec<usize> = (0..4).filter(|&k| stars.holding(t, &faces[k]).count() == 1).collect();
        if outer.len() != 2 {
            continue;
        }
        let (a, b) = (x[outer[0]].min(x[outer[1]]), x[outer[0]].max(x[outer[1]]));
        let ring: Vec<usize> = stars.holding(t, &[a, b]).collect();
        if ring.iter().any(|&o| gone[o]) || !closed(t, &ring, a, b, &stars) {
            continue;
        }
        let old_worst = ring.iter().map(|&o| angle(p, &t[o])).fold(f64::INFINITY, f64::min);
        let s = p.len() as u32;
        let made: Vec<[u32; 4]> = ring.iter().flat_map(|&o| [t[o].map(|v| if v == a { s } else { v }), t[o].map(|v| if v == b { s } else { v })]).collect();
        let centre = mean(x.iter().map(|&v| p[v as usize]));
        let far = mean(ring.iter().flat_map(|&o| t[o]).filter(|v| !x.contains(v)).map(|v| p[v as usize]));
        let mut best: Option<(f64, P3)> = None;
        for share in PLACES {
            let q: P3 = std::array::from_fn(|k| centre[k] + share * (far[k] - centre[k]));
            p.push(q);
            let positive = made.iter().all(|y| {
                let [e, f, g, h] = y.map(|i| p[i as usize]);
                orient(e, f, g, h) > 0
            });
            let worst = made.iter().map(|y| angle(p, y)).fold(f64::INFINITY, f64::min);
            p.pop();
            if positive && best.is_none_or(|(w, _)| worst > w) {
                best = Some((worst, q));
            }
        }
        if let Some((worst, q)) = best.filter(|(w, _)| *w > old_worst) {
            p.push(q);
            ring.iter().for_each(|&o| gone[o] = true);
            added.extend(made);
            nodes += 1;
            log::debug!("flat tet {x:?} ({old_worst:.1}°): a node in the ring of {} tets round {a}-{b}, least angle now {worst:.1}°", ring.len());
        }
    }
    crate::volume::tets::retain_unless(t, &gone);
    t.extend(added);
    nodes
}

/// Whether the tets `ring` round edge ab close up: each face through ab is shared by two of them.
fn closed(t: &[[u32; 4]], ring: &[usize], a: u32, b: u32, stars: &Stars) -> bool {
    ring.len() >= 3
        && ring.iter().all(|&o| {
            crate::volume::tets::sorted_faces(&t[o]).iter().filter(|f| f.contains(&a) && f.contains(&b)).all(|f| {
                let users: Vec<usize> = stars.holding(t, f).collect();
                users.len() == 2 && users.iter().all(|u| ring.contains(u))
            })
        })
}

fn mean(points: impl Iterator<Item = P3>) -> P3 {
    let (mut s, mut n) = ([0.0; 3], 0.0f64);
    for x in points {
        (0..3).for_each(|k| s[k] += x[k]);
        n += 1.0;
    }
    s.map(|c| c / n.max(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat tet (a, b, c, d) on the plane z = 0, its two lower faces on the boundary,
    /// under a ring of four tets above its diagonal ab (apexes q1, q2 and the tet between).
    fn folded() -> (Vec<P3>, Vec<[u32; 4]>) {
        let p = vec![
            [0.0, 0.0, 0.0],   // a
            [1.0, 1.0, 0.0],   // b
            [1.0, 0.0, -0.05], // c
            [0.0, 1.0, -0.05], // d
            [0.9, 0.2, 0.8],   // q1, above c's side
            [0.2, 0.9, 0.8],   // q2, above d's side
        ];
        let positively = |x: [u32; 4]| crate::volume::quality::positively(&p, x);
        let t = vec![positively([0, 1, 2, 3]), positively([0, 1, 2, 4]), positively([0, 1, 3, 5]), positively([0, 1, 4, 5])];
        (p, t)
    }

    #[test]
    fn the_flat_tet_goes_and_the_new_tets_fill_its_ring_with_a_larger_least_angle() {
        let (mut p, mut t) = folded();
        let volume = |p: &[P3], t: &[[u32; 4]]| {
            t.iter()
                .map(|x| {
                    let [a, b, c, d] = x.map(|i| p[i as usize]);
                    crate::volume::quality::volume(a, b, c, d)
                })
                .sum::<f64>()
        };
        let before = volume(&p, &t);
        let worst = |p: &[P3], t: &[[u32; 4]]| {
            t.iter()
                .map(|x| {
                    let [a, b, c, d] = x.map(|i| p[i as usize]);
                    least_dihedral(a, b, c, d)
                })
                .fold(180.0, f64::min)
        };
        let old = worst(&p, &t);
        assert!(old < 10.0, "the flat tet is flat: {old}");
        assert_eq!(insert_at_flat_tets(&mut p, &mut t, 18.0), 1);
        assert_eq!(p.len(), 7);
        assert_eq!(t.len(), 8);
        assert!(t.iter().all(|x| {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            orient(a, b, c, d) > 0
        }));
        assert!((volume(&p, &t) - before).abs() < 1e-12, "the same place");
        assert!(worst(&p, &t) > old + 5.0, "{} against {old}", worst(&p, &t));
        // The boundary faces are the same.
        let outer = |t: &[[u32; 4]]| {
            let mut f: Vec<[u32; 3]> = t.iter().flat_map(crate::volume::tets::sorted_faces).collect();
            f.sort_unstable();
            let mut once: Vec<[u32; 3]> = f.chunk_by(|x, y| x == y).filter(|g| g.len() == 1).map(|g| g[0]).collect();
            once.sort_unstable();
            once
        };
        let (p0, t0) = folded();
        assert_eq!(p0.len(), 6);
        assert_eq!(outer(&t), outer(&t0));
    }

    #[test]
    fn a_tet_whose_ring_is_open_is_left() {
        let (mut p, mut t) = folded();
        t.pop();
        let kept = t.clone();
        assert_eq!(insert_at_flat_tets(&mut p, &mut t, 18.0), 0);
        assert_eq!(t, kept);
        assert_eq!(p.len(), 6);
    }
}
