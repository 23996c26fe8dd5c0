//! Edge removal (Shewchuk 2002; Klingner and Shewchuk 2007): the n tets round an interior
//! edge ab, whose other vertices form a closed ring, are replaced by the 2(n − 2) tets that
//! join a and b to a triangulation of the ring, the triangulation chosen by dynamic
//! programming over the ring polygon (Klincsek 1980) to make the worst tet best. The 3-2
//! flip is the case n = 3 (`quality_flips.rs`); this takes rings of 4 to 7, which no single
//! flip can undo.
//!
//! A removal is made only where the worst of the new tets beats the worst of the old by
//! `gain`, and each new tet is positive by the exact `orient`, with a and b on either side
//! of its ring triangle as the old tets had them: the new tets then fill the old ones'
//! place. The ring's faces are kept, so the boundary and the nodes are never touched.

use rayon::prelude::*;

use crate::geometry::predicates::orient;
use crate::volume::incidence::Stars;
use crate::volume::quality::radius_ratio;

use crate::geometry::vec3::P3;

/// Rings longer than this are left (the table grows as n³, and such edges are rare).
const MAX_RING: usize = 7;

/// Only edges with a tet under this radius ratio are tried. (At 0.6 the phantom's mean
/// radius ratio fell by 0.001: n tets become 2(n − 2), a better worst but a worse mean.)
const TRY_UNDER: f64 = 0.35;

/// Removes edges as above in rounds, non-overlapping within a round, until a round removes
/// none (at most `rounds`). Returns how many were removed. Within a round every candidate
/// is judged on the round's tets (in parallel), then taken in the order of its edge's
/// vertices unless an earlier removal took one of its tets.
pub fn remove_edges(p: &[P3], t: &mut Vec<[u32; 4]>, gain: f64, rounds: usize) -> usize {
    let rr = |x: &[u32; 4]| {
        let [a, b, c, d] = x.map(|i| p[i as usize]);
        radius_ratio(a, b, c, d)
    };
    let mut removed = 0;
    for _ in 0..rounds {
        let stars = Stars::new(p.len(), t);
        let mut edges: Vec<[u32; 2]> = t.par_iter().filter(|x| rr(x) < TRY_UNDER).flat_map_iter(crate::volume::tets::sorted_edges).collect();
        edges.par_sort_unstable();
        edges.dedup();
        let tets: &[[u32; 4]] = t;
        let worth: Vec<(Vec<usize>, Vec<[u32; 4]>)> = edges
            .par_iter()
            .filter_map(|&[a, b]| {
                let users: Vec<usize> = stars.holding(tets, &[a, b]).collect();
                if users.len() < 4 || users.len() > MAX_RING {
                    return None;
                }
                let ring = ring_of(tets, &users, a, b)?;
                let old_worst = users.iter().map(|&j| rr(&tets[j])).fold(f64::INFINITY, f64::min);
                let (worst, made) = best_triangulation(p, a, b, &ring)?;
                (worst > old_worst + gain).then_some((users, made))
            })
            .collect();
        let mut gone = vec![false; t.len()];
        let mut added: Vec<[u32; 4]> = Vec::new();
        for (users, made) in worth {
            if users.iter().any(|&j| gone[j]) {
                continue;
            }
            users.iter().for_each(|&j| gone[j] = true);
            added.extend(made);
            removed += 1;
        }
        if added.is_empty() {
            break;
        }
        crate::volume::tets::retain_unless(t, &gone);
        t.extend(added);
    }
    removed
}

/// The other vertices of the tets round edge ab in their cyclic order (either way round);
/// `None` if they do not close into one ring (an edge on the boundary).
fn ring_of(t: &[[u32; 4]], users: &[usize], a: u32, b: u32) -> Option<Vec<u32>> {
    let pairs: Vec<[u32; 2]> = users
        .iter()
        .map(|&j| {
            let mut o = t[j].iter().copied().filter(|&v| v != a && v != b);
            [o.next().expect("a tet has four vertices"), o.next().expect("a tet has four vertices")]
        })
        .collect();
    let mut ring = vec![pairs[0][0], pairs[0][1]];
    let mut used = vec![false; pairs.len()];
    used[0] = true;
    while ring.len() < pairs.len() {
        let last = *ring.last().expect("ring starts with two");
        let k = (0..pairs.len()).find(|&k| !used[k] && pairs[k].contains(&last))?;
        used[k] = true;
        ring.push(if pairs[k][0] == last { pairs[k][1] } else { pairs[k][0] });
    }
    // Closed: the last pair joins the ring's ends.
    let last = (0..pairs.len()).find(|&k| !used[k])?;
    let (first, end) = (ring[0], *ring.last().expect("ring is not empty"));
    if !(pairs[last].contains(&first) && pairs[last].contains(&end)) || {
        let mut s = ring.clone();
        s.sort_unstable();
        s.windows(2).any(|w| w[0] == w[1])
    } {
        return None;
    }
    Some(ring)
}

/// The triangulation of the ring that makes the worst of its tets with a and b best: that
/// worst radius ratio and the tets, or `None` if no triangulation gives all tets positive.
fn best_triangulation(p: &[P3], a: u32, b: u32, ring: &[u32]) -> Option<(f64, Vec<[u32; 4]>)> {
    let n = ring.len();
    let (pa, pb) = (p[a as usize], p[b as usize]);
    let r: Vec<P3> = ring.iter().map(|&v| p[v as usize]).collect();
    // The way the ring turns round ab: orient(a, b, r_i, r_i+1) has this sign for every i.
    // A triangle (r_i, r_j, r_k), i < j < k, then faces as the ring does when
    // orient(r_i, r_j, r_k, a) = −turn and orient(r_i, r_j, r_k, b) = turn (whichever sign
    // convention orient has); one that faces the other way would turn its tets over.
    let turn = orient(pa, pb, r[0], r[1]);
    if turn == 0 {
        return None;
    }
    // Each triangle's quality: the worse of its two tets, or None if either is not positive
    // with a and b on the sides the old tets have them.
    let quality = |i: usize, j: usize, k: usize| -> Option<f64> {
        let (sa, sb) = (orient(r[i], r[j], r[k], pa), orient(r[i], r[j], r[k], pb));
        if sa != -turn || sb != turn {
            return None;
        }
        // Positive orders: (r_i, r_j, r_k, a) has sign sa = −turn.
        let ta = if sa > 0 { radius_ratio(r[i], r[j], r[k], pa) } else { radius_ratio(r[j], r[i], r[k], pa) };
        let tb = if sb > 0 { radius_ratio(r[i], r[j], r[k], pb) } else { radius_ratio(r[j], r[i], r[k], pb) };
        Some(ta.min(tb))
    };
    // best[i][j]: the best worst quality triangulating the sub-polygon i..=j; split[i][j]
    // its apex k.
    let mut best = vec![vec![f64::INFINITY; n]; n];
    let mut split = vec![vec![usize::MAX; n]; n];
    for len in 2..n {
        for i in 0..n - len {
            let j = i + len;
            best[i][j] = f64::NEG_INFINITY;
            for k in i + 1..j {
                let Some(q) = quality(i, k, j) else { continue };
                let v = q.min(best[i][k]).min(best[k][j]);
                if v > best[i][j] {
                    best[i][j] = v;
                    split[i][j] = k;
                }
            }
        }
    }
    if best[0][n - 1] == f64::NEG_INFINITY {
        return None;
    }
    let mut made = Vec::with_capacity(2 * (n - 2));
    let mut todo = vec![(0, n - 1)];
    while let Some((i, j)) = todo.pop() {
        if j < i + 2 {
            continue;
        }
        let k = split[i][j];
        let (x, y, z) = (ring[i], ring[k], ring[j]);
        // Positive: orient(r_i, r_k, r_j, a) = −turn, orient(.., b) = turn.
        made.push(if turn < 0 { [x, y, z, a] } else { [y, x, z, a] });
        made.push(if turn > 0 { [x, y, z, b] } else { [y, x, z, b] });
        todo.push((i, k));
        todo.push((k, j));
    }
    Some((best[0][n - 1], made))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::quality::{positively, volume};

    fn worst(p: &[P3], t: &[[u32; 4]]) -> f64 {
        t.iter()
            .map(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                radius_ratio(a, b, c, d)
            })
            .fold(1.0, f64::min)
    }

    fn total_volume(p: &[P3], t: &[[u32; 4]]) -> f64 {
        t.iter()
            .map(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                volume(a, b, c, d)
            })
            .sum()
    }

    /// An edge from (0, 0, −z) to (0, 0, z) with a ring of n points round it, of radius 1:
    /// a long edge in a flat ring makes needles round it.
    fn spindle(n: usize, z: f64) -> (Vec<P3>, Vec<[u32; 4]>) {
        let ring: Vec<[f64; 2]> = (0..n).map(|k| std::f64::consts::TAU * k as f64 / n as f64).map(|a| [a.cos(), a.sin()]).collect();
        spindle_round(&ring, z)
    }

    fn spindle_round(ring: &[[f64; 2]], z: f64) -> (Vec<P3>, Vec<[u32; 4]>) {
        let n = ring.len();
        let mut p = vec![[0.0, 0.0, -z], [0.0, 0.0, z]];
        p.extend(ring.iter().map(|r| [r[0], r[1], 0.0]));
        let t = (0..n).map(|k| positively(&p, [0, 1, 2 + k as u32, 2 + ((k + 1) % n) as u32])).collect();
        (p, t)
    }

    #[test]
    fn a_long_edge_in_a_ring_of_five_goes_and_the_volume_stays() {
        let (p, mut t) = spindle(5, 2.0);
        let (w0, v0) = (worst(&p, &t), total_volume(&p, &t));
        assert_eq!(remove_edges(&p, &mut t, 1e-3, 3), 1);
        assert_eq!(t.len(), 6);
        assert!(t.iter().all(|x| {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            orient(a, b, c, d) > 0
        }));
        assert!(worst(&p, &t) > w0 + 0.1, "{w0} -> {}", worst(&p, &t));
        assert!((total_volume(&p, &t) - v0).abs() < 1e-12 * v0);
        // No tet keeps the removed edge.
        assert!(t.iter().all(|x| !(x.contains(&0) && x.contains(&1))));
    }

    #[test]
    fn a_short_edge_that_is_best_stays() {
        // A short axis in a wide ring: its tets are better than any without it.
        let (p, mut t) = spindle(6, 0.8);
        let before = t.clone();
        assert_eq!(remove_edges(&p, &mut t, 1e-3, 3), 0);
        assert_eq!(t, before);
    }

    #[test]
    fn an_open_ring_is_the_boundary_and_is_left() {
        // Drop one tet of the ring: the edge is on the boundary.
        let (p, mut t) = spindle(5, 2.0);
        t.pop();
        let before = t.clone();
        assert_eq!(remove_edges(&p, &mut t, 1e-3, 3), 0);
        assert_eq!(t, before);
    }

    #[test]
    fn a_reflex_ring_vertex_is_never_an_ear_that_turns_a_tet_over() {
        // Ring vertex 1 lies inside the chord from 0 to 2: the triangle (0, 1, 2) faces the
        // wrong way, so the only triangulation of this ring of four uses the chord 1-3.
        // The wrong one would score better (its tets, turned over, are fatter).
        let (p, mut t) = spindle_round(&[[1.0, 0.0], [0.1, 0.1], [0.0, 1.0], [-1.0, -1.0]], 2.0);
        assert!(t.iter().all(|x| {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            orient(a, b, c, d) > 0
        }));
        let (w0, v0) = (worst(&p, &t), total_volume(&p, &t));
        assert_eq!(remove_edges(&p, &mut t, 1e-3, 3), 1);
        assert!(t.iter().all(|x| {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            orient(a, b, c, d) > 0
        }));
        assert!((total_volume(&p, &t) - v0).abs() < 1e-12 * v0);
        assert!(worst(&p, &t) > w0);
        // The chord 0-2 (nodes 2 and 4) is in no tet; 1-3 (nodes 3 and 5) is.
        assert!(!t.iter().any(|x| x.contains(&2) && x.contains(&4)));
        assert!(t.iter().any(|x| x.contains(&3) && x.contains(&5)));
    }
}
