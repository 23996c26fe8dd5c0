//! Interior flips that raise the worst tet where they act (Joe 1995; Klingner and Shewchuk
//! 2007): 2-3, two tets on an interior face become three round the edge joining their
//! apexes; 3-2, three tets round an interior edge become two on the face of their other
//! vertices. A flip is made when its new tets fill the old ones' place and their smallest
//! radius ratio beats the old ones' by `gain`. The boundary is never touched: the outer
//! faces of the tets flipped are the same before and after.

use rayon::prelude::*;

use crate::volume::incidence::Stars;
use crate::volume::quality::{fills_the_same, positively, radius_ratio};
use crate::volume::tets::{sorted_edges, sorted_faces};

use crate::geometry::vec3::P3;

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct FlipReport {
    pub two_three: usize,
    pub three_two: usize,
}

/// Flips as above in rounds until a round makes none (at most `rounds`): the first over
/// every face and edge of the tets, each later one over the faces and edges of the tets the
/// round before made (elsewhere nothing changed; on the phantom the rounds after the first
/// made 0-2 flips, and looking at every face again was two thirds of the time). Within a
/// round every candidate is judged on the round's tets (in parallel), then taken in the
/// order of its edge's or face's vertices unless an earlier flip took one of its tets.
pub fn improve_by_flips(p: &[P3], t: &mut Vec<[u32; 4]>, gain: f64, rounds: usize) -> FlipReport {
    let mut report = FlipReport::default();
    // The tets the last round made (none before the first: every face and edge).
    let mut made_last: Option<Vec<usize>> = None;
    for _ in 0..rounds {
        let (three_two, two_three) = match &made_last {
            None => everywhere(p, t, gain),
            Some(new) => round_the(p, t, new, gain),
        };
        let mut gone = vec![false; t.len()];
        let mut added: Vec<[u32; 4]> = Vec::new();
        let before = (report.two_three, report.three_two);
        for (users, made) in three_two {
            if users.iter().all(|&j| !gone[j]) {
                users.iter().for_each(|&j| gone[j] = true);
                added.extend(made);
                report.three_two += 1;
            }
        }
        for (users, made) in two_three {
            if users.iter().all(|&j| !gone[j]) {
                users.iter().for_each(|&j| gone[j] = true);
                added.extend(made);
                report.two_three += 1;
            }
        }
        if (report.two_three, report.three_two) == before {
            break;
        }
        crate::volume::tets::retain_unless(t, &gone);
        made_last = Some((t.len()..t.len() + added.len()).collect());
        t.extend(added);
    }
    report
}

/// A 3-2 flip taken: the three tets and the two made.
type ThreeTwo = ([usize; 3], [[u32; 4]; 2]);
/// A 2-3 flip taken: the two tets and the three made.
type TwoThree = ([usize; 2], [[u32; 4]; 3]);

fn rr(p: &[P3], x: &[u32; 4]) -> f64 {
    let [a, b, c, d] = x.map(|i| p[i as usize]);
    radius_ratio(a, b, c, d)
}

/// Whether every one of the tets `made` is better than `floor` (their worst, without
/// finding it when one falls short).
fn all_above(p: &[P3], made: &[[u32; 4]], floor: f64) -> bool {
    made.iter().all(|x| rr(p, x) > floor)
}

/// The 3-2 flip of edge ab, whose tets are `users` (three, in index order), if its ring is
/// closed and the flip raises their worst by `gain`.
fn three_two(p: &[P3], t: &[[u32; 4]], [a, b]: [u32; 2], users: [usize; 3], worst: f64, gain: f64) -> Option<ThreeTwo> {
    let mut ring: Vec<u32> = users.iter().flat_map(|&j| t[j]).filter(|&v| v != a && v != b).collect();
    ring.sort_unstable();
    // Closed: three ring vertices, each in two of the tets (an open ring is the boundary's).
    if ring.len() != 6 || ring[0] != ring[1] || ring[2] != ring[3] || ring[4] != ring[5] || ring[1] == ring[2] || ring[3] == ring[4] {
        return None;
    }
    let (c, d, e) = (ring[0], ring[2], ring[4]);
    let made = [positively(p, [c, d, e, a]), positively(p, [c, d, e, b])];
    let old = users.map(|j| t[j]);
    (all_above(p, &made, worst + gain) && fills_the_same(p, &old, &made, 0.0)).then_some((users, made))
}

/// The 2-3 flip of face abc between tets j1 and j2, if the edge between their apexes is
/// not there already (`has_edge`) and the flip raises their worst by `gain`.
fn two_three(
    p: &[P3],
    t: &[[u32; 4]],
    [a, b, c]: [u32; 3],
    [j1, j2]: [usize; 2],
    worst: f64,
    gain: f64,
    has_edge: impl Fn([u32; 2]) -> bool,
) -> Option<TwoThree> {
    let apex = |j: usize| t[j].into_iter().find(|v| ![a, b, c].contains(v));
    let (d, e) = (apex(j1)?, apex(j2)?);
    let made = [positively(p, [a, b, d, e]), positively(p, [b, c, d, e]), positively(p, [c, a, d, e])];
    // The new tets' quality first: most faces fail it, and it is cheaper than looking for
    // the edge.
    (all_above(p, &made, worst + gain) && !has_edge([d.min(e), d.max(e)]) && fills_the_same(p, &[t[j1], t[j2]], &made, 0.0)).then_some(([j1, j2], made))
}

/// The largest radius ratio of a tet with a dihedral angle of 120° or more, with a margin:
/// numerically 0.7338 (the most found from 120 random starts, each at exactly 120°). The
/// three tets of a 2-3 flip share the edge between the apexes, their angles there summing
/// to 360°, so one of them is such a tet: a face whose two tets are both at or above this
/// (less the gain) cannot flip.
const WIDE_ANGLE_RADIUS_RATIO: f64 = 0.75;

/// The flips worth making over every edge with three tets round it and every interior
/// face, in the order of their vertices. Each node finds, from its star, the edges whose
/// least vertex it is with their tets (in index order): node by node, in parallel, the same
/// order as a sort of all of them gives. The faces are only those of tets that a 2-3 flip
/// could better (`WIDE_ANGLE_RADIUS_RATIO`: on the ball at 50k nodes, 1 % of the tets; on
/// phantom seed 1, 7 %), each found with its other tet, and sorted.
fn everywhere(p: &[P3], t: &[[u32; 4]], gain: f64) -> (Vec<ThreeTwo>, Vec<TwoThree>) {
    let rr_of: Vec<f64> = t.par_iter().map(|x| rr(p, x)).collect();
    let worst = |users: &[usize]| users.iter().map(|&j| rr_of[j]).fold(f64::INFINITY, f64::min);
    let stars = Stars::new(p.len(), t);
    let has_edge = |e: [u32; 2]| stars.holding(t, &e).next().is_some();
    let per_node: Vec<Vec<ThreeTwo>> = (0..p.len())
        .into_par_iter()
        .with_min_len(256)
        .map_init(Vec::new, |edges: &mut Vec<(u32, u32)>, a| {
            let a32 = a as u32;
            edges.clear();
            edges.extend(stars.of(a).iter().flat_map(|&j| t[j as usize].into_iter().filter(move |&b| b > a32).map(move |b| (b, j))));
            edges.sort_unstable();
            edges
                .chunk_by(|x, y| x.0 == y.0)
                .filter(|g| g.len() == 3)
                .filter_map(|g| {
                    let users = [0, 1, 2].map(|k| g[k].1 as usize);
                    three_two(p, t, [a32, g[0].0], users, worst(&users), gain)
                })
                .collect()
        })
        .collect();
    let stars = &stars;
    let mut faces: Vec<([u32; 3], [usize; 2])> = (0..t.len())
        .into_par_iter()
        .filter(|&j| rr_of[j] + gain < WIDE_ANGLE_RADIUS_RATIO)
        .flat_map_iter(|j| {
            sorted_faces(&t[j]).into_iter().filter_map(move |f| {
                let mut on = stars.holding(t, &f);
                let users = [on.next()?, on.next()?];
                on.next().is_none().then_some((f, users))
            })
        })
        .collect();
    faces.par_sort_unstable();
    faces.dedup();
    let flips_23 = faces.par_iter().filter_map(|&(f, users)| two_three(p, t, f, users, worst(&users), gain, has_edge)).collect();
    (per_node.into_iter().flatten().collect(), flips_23)
}

/// The flips worth making over the edges and faces of the tets `new`, in the order of
/// their vertices; their other tets are found round their first vertex.
fn round_the(p: &[P3], t: &[[u32; 4]], new: &[usize], gain: f64) -> (Vec<ThreeTwo>, Vec<TwoThree>) {
    let stars = Stars::new(p.len(), t);
    let holding = |vs: &[u32]| -> Vec<usize> { stars.holding(t, vs).collect() };
    let worst = |users: &[usize]| users.iter().map(|&j| rr(p, &t[j])).fold(f64::INFINITY, f64::min);
    let mut edges: Vec<[u32; 2]> = new.iter().flat_map(|&j| sorted_edges(&t[j])).collect();
    edges.sort_unstable();
    edges.dedup();
    let mut faces: Vec<[u32; 3]> = new.iter().flat_map(|&j| sorted_faces(&t[j])).collect();
    faces.sort_unstable();
    faces.dedup();
    let has_edge = |e: [u32; 2]| stars.holding(t, &e).next().is_some();
    let flips_32 = edges
        .par_iter()
        .filter_map(|&e| {
            let users: [usize; 3] = holding(&e).try_into().ok()?;
            three_two(p, t, e, users, worst(&users), gain)
        })
        .collect();
    let flips_23 = faces
        .par_iter()
        .filter_map(|&f| {
            let users: [usize; 2] = holding(&f).try_into().ok()?;
            two_three(p, t, f, users, worst(&users), gain, has_edge)
        })
        .collect();
    (flips_32, flips_23)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::quality::volume;

    #[test]
    fn the_candidates_from_the_stars_are_those_of_sorted_lists_of_all_faces_and_edges() {
        use crate::volume::incidence::{groups, keyed};
        // The Delaunay tets of random points: many poor tets, so many flips worth making.
        let mut next = crate::testing::uniform(99);
        let p: Vec<P3> = (0..600).map(|_| [next(), next(), next()]).collect();
        let t: Vec<[u32; 4]> = crate::volume::delaunay::Delaunay::new(&p).expect("delaunay").finite_tets().collect();
        let gain = 1e-3;
        // As before the stars: sorted lists of every face and edge with their tets.
        let rr_of: Vec<f64> = t.iter().map(|x| rr(&p, x)).collect();
        let worst = |users: &[usize]| users.iter().map(|&j| rr_of[j]).fold(f64::INFINITY, f64::min);
        let (faces, edges) = (keyed(&t, sorted_faces), keyed(&t, sorted_edges));
        let has_edge = |e: [u32; 2]| edges.binary_search_by(|(k, _)| k.cmp(&e)).is_ok();
        let want_32: Vec<ThreeTwo> = groups(&edges)
            .filter(|g| g.len() == 3)
            .filter_map(|g| {
                let u = [0, 1, 2].map(|k| g[k].1 as usize);
                three_two(&p, &t, g[0].0, u, worst(&u), gain)
            })
            .collect();
        let want_23: Vec<TwoThree> = groups(&faces)
            .filter(|g| g.len() == 2)
            .filter_map(|g| {
                let u = [g[0].1 as usize, g[1].1 as usize];
                two_three(&p, &t, g[0].0, u, worst(&u), gain, has_edge)
            })
            .collect();
        let (got_32, got_23) = everywhere(&p, &t, gain);
        assert!(!want_32.is_empty() && !want_23.is_empty(), "{} and {} flips worth making", want_32.len(), want_23.len());
        assert_eq!(got_32, want_32);
        assert_eq!(got_23, want_23);
    }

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

    /// A unit equilateral triangle (0, 1, 2) with apexes 3 and 4 at ±z over its centre.
    fn bipyramid(z: f64) -> [P3; 5] {
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.866, 0.0], [0.5, 0.289, z], [0.5, 0.289, -z]]
    }

    #[test]
    fn a_flat_pair_becomes_three_better_tets_and_back_is_refused() {
        // Flat: the two tets on the triangle are slivers (radius ratio 0.09), the three
        // round the short axis 3-4 are better (0.36).
        let p = bipyramid(0.1);
        let mut t = vec![positively(&p, [0, 1, 2, 3]), positively(&p, [0, 1, 2, 4])];
        let (v0, w0) = (total_volume(&p, &t), worst(&p, &t));
        let r = improve_by_flips(&p, &mut t, 0.0, 4);
        assert_eq!((r.two_three, r.three_two, t.len()), (1, 0, 3));
        assert!(worst(&p, &t) > w0 + 0.2, "{w0} -> {}", worst(&p, &t));
        assert!((total_volume(&p, &t) - v0).abs() < 1e-12);
        // The 3-2 back would lower the worst again: nothing more.
        assert_eq!(improve_by_flips(&p, &mut t, 0.0, 4), FlipReport::default());
    }

    #[test]
    fn three_needles_round_a_long_axis_become_two() {
        // Tall: the three round the axis 3-4 are needles (0.11), the two on the triangle
        // are good (0.83).
        let p = bipyramid(1.5);
        let mut t = vec![positively(&p, [0, 1, 3, 4]), positively(&p, [1, 2, 3, 4]), positively(&p, [2, 0, 3, 4])];
        let (v0, w0) = (total_volume(&p, &t), worst(&p, &t));
        let r = improve_by_flips(&p, &mut t, 0.0, 4);
        assert_eq!((r.two_three, r.three_two, t.len()), (0, 1, 2));
        assert!(worst(&p, &t) > w0 + 0.5);
        assert!((total_volume(&p, &t) - v0).abs() < 1e-12);
    }

    #[test]
    fn a_flip_that_would_turn_a_tet_over_is_refused() {
        // The two apexes sit beside the flat triangle, not over it: the line between them
        // misses the triangle, so the three tets round it would overlap.
        let mut p = bipyramid(0.1);
        p[3] = [1.6, 0.9, 0.1];
        p[4] = [1.6, 0.9, -0.1];
        let mut t = vec![positively(&p, [0, 1, 2, 3]), positively(&p, [0, 1, 2, 4])];
        assert!(!fills_the_same(&p, &t.clone(), &[positively(&p, [0, 1, 3, 4]), positively(&p, [1, 2, 3, 4]), positively(&p, [2, 0, 3, 4])], 0.0));
        assert_eq!(improve_by_flips(&p, &mut t, 0.0, 4), FlipReport::default());
    }

    #[test]
    fn a_face_on_the_boundary_is_not_flipped() {
        // One tet alone: its faces are all boundary faces, nothing to flip.
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.01]];
        let mut t = vec![positively(&p, [0, 1, 2, 3])];
        assert_eq!(improve_by_flips(&p, &mut t, 0.0, 4), FlipReport::default());
        assert_eq!(t.len(), 1);
    }

    #[test]
    fn no_tet_with_a_dihedral_angle_of_120_degrees_or_more_reaches_the_wide_angles_bound() {
        // Every such tet, scaled and turned: its wide edge from the origin up the z axis, one
        // other corner in the xz plane, the last at the angle θ round the axis. From random
        // starts, climbing to the largest radius ratio by steps halved when none helps.
        let mut next = crate::testing::uniform(7);
        let rr_of = |x: [f64; 5]| {
            let theta = (120.0 + 60.0 * x[4].clamp(0.0, 1.0)).to_radians();
            let (rc, rd) = (x[0].abs(), x[1].abs());
            radius_ratio([0.0; 3], [0.0, 0.0, 1.0], [rc, 0.0, x[2]], [rd * theta.cos(), rd * theta.sin(), x[3]])
        };
        let mut most: f64 = 0.0;
        for _ in 0..200 {
            let mut x = [2.0 * next(), 2.0 * next(), 2.0 * next() - 0.5, 2.0 * next() - 0.5, next()];
            let mut step = 0.25;
            while step > 1e-7 {
                let mut better = None;
                for k in 0..10 {
                    let mut y = x;
                    y[k / 2] += if k % 2 == 0 { step } else { -step };
                    if rr_of(y) > better.map_or(rr_of(x), |(_, r)| r) {
                        better = Some((y, rr_of(y)));
                    }
                }
                match better {
                    Some((y, _)) => x = y,
                    None => step *= 0.5,
                }
            }
            most = most.max(rr_of(x));
        }
        // The climb finds the bound's neighbourhood (0.7338, at exactly 120°), under the margin.
        assert!(most > 0.73 && most < WIDE_ANGLE_RADIUS_RATIO, "{most}");
    }
}
