//! Optimisation-based smoothing (Freitag and Ollivier-Gooch 1997; Klingner and Shewchuk
//! 2007): each free node climbs the gradient of its star's summed radius ratio; a node on
//! the surface climbs it in its tangent plane and is put back on the surface.
//! A move is kept only if every tet round the node stays positive (exact orientation), no
//! tet round it falls under a floor angle and the star's least angle does not fall below the
//! lesser of what it was and the floor: the mean rises without new slivers or worse ones. Nodes that share no edge move together
//! (one colour at a time, in parallel); the tets stay the same, so the boundary does too.

use rayon::prelude::*;

use crate::geometry::predicates::orient;
use crate::volume::incidence::Stars;
use crate::volume::quality::{dihedral_of_cosine, least_dihedral, least_normals_cosine, radius_ratio, radius_ratio_gradients, radius_ratios, Lanes};

use crate::geometry::vec3::P3;

#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SmoothingReport {
    pub passes: usize,
    pub moves: usize,
    /// Mean radius ratio before and after.
    pub mean_before: f64,
    pub mean_after: f64,
}

/// How a node may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mobility {
    Fixed,
    Inside,
    /// On the surface, and back onto it after each move.
    OnSurface,
}

/// How nodes on the surface move: `project` puts a point back on it (a point known to lie
/// within the given distance of it, which may speed the search), and a move is kept only if
/// the centroid of each boundary face round the node stays `near` the surface, or no
/// farther from it than it was by `stray` (a distance over the local h).
pub struct SurfaceRule<'a> {
    pub project: &'a (dyn Fn(P3, f64) -> P3 + Sync),
    pub stray: &'a (dyn Fn(P3) -> f64 + Sync),
    pub near: &'a (dyn Fn(P3) -> bool + Sync),
}

/// Tet `x` of nodes `p` with node `v` at `q`.
fn corners(p: &[P3], x: [u32; 4], v: usize, q: P3) -> [P3; 4] {
    x.map(|k| if k as usize == v { q } else { p[k as usize] })
}

/// Up to four tets `four` as lanes, [corner][coordinate][tet], each tet's corners from
/// `tet`; lanes past the end repeat the first tet.
fn lanes_of(four: &[u32], tet: impl Fn(u32) -> [P3; 4]) -> [[Lanes; 3]; 4] {
    let mut x = [[[0.0; 4]; 3]; 4];
    for l in 0..4 {
        let c = tet(four[if l < four.len() { l } else { 0 }]);
        for m in 0..4 {
            for k in 0..3 {
                x[m][k][l] = c[m][k];
            }
        }
    }
    x
}

/// The star's summed radius ratio with node `v` at `q` (four tets at a time; added in
/// the star's order).
fn star_sum(p: &[P3], t: &[[u32; 4]], star: &[u32], v: usize, q: P3) -> f64 {
    let mut sum = 0.0;
    for four in star.chunks(4) {
        let x = lanes_of(four, |j| corners(p, t[j as usize], v, q));
        for r in &radius_ratios(x[0], x[1], x[2], x[3])[..four.len()] {
            sum += r;
        }
    }
    sum
}

/// The star's summed radius ratio and its gradient with respect to node `v` (four tets at a
/// time; added in the star's order).
fn star_sum_gradient(p: &[P3], t: &[[u32; 4]], star: &[u32], v: usize) -> (f64, P3) {
    let (mut sum, mut g) = (0.0, [0.0; 3]);
    for four in star.chunks(4) {
        // Each tet turned (by an even permutation, keeping its orientation) to put v first.
        let x = lanes_of(four, |j| {
            let tet = t[j as usize];
            let k = tet.iter().position(|&i| i as usize == v).expect("a star's tets hold its node");
            [[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]][k].map(|i| p[tet[i] as usize])
        });
        let (rr, dg) = radius_ratio_gradients(x[0], x[1], x[2], x[3]);
        for l in 0..four.len() {
            sum += rr[l];
            (0..3).for_each(|m| g[m] += dg[m][l]);
        }
    }
    (sum, g)
}

/// The star's smallest dihedral angle with node `v` at `q` and how many of its tets have
/// one under `floor`, or none if a tet is not positive (exactly).
fn star_angles(p: &[P3], t: &[[u32; 4]], star: &[u32], v: usize, q: P3, floor: f64) -> Option<(f64, usize)> {
    // In cosines, with one arc cosine for the star (the angle is non-decreasing in the
    // cosine); a tet's own angle only where its cosine is too near the floor's to tell.
    let at_floor = (180.0 - floor).to_radians().cos();
    let (mut worst, mut under) = (f64::INFINITY, 0);
    for &j in star {
        let [a, b, c, d] = corners(p, t[j as usize], v, q);
        if orient(a, b, c, d) <= 0 {
            return None;
        }
        let m = least_normals_cosine(a, b, c, d);
        worst = worst.min(m);
        let below = if (m - at_floor).abs() > 1e-9 { m < at_floor } else { dihedral_of_cosine(m) < floor };
        under += usize::from(below);
    }
    Some((if star.is_empty() { 180.0 } else { dihedral_of_cosine(worst) }, under))
}

/// The boundary faces round each node on the surface, for its normal.
fn surface_faces(p: &[P3], t: &[[u32; 4]], mobility: &[Mobility]) -> Vec<Vec<[u32; 3]>> {
    let mut faces: Vec<Vec<[u32; 3]>> = vec![Vec::new(); p.len()];
    if mobility.contains(&Mobility::OnSurface) {
        for f in crate::volume::boundary::faces::boundary_faces(p, t) {
            for &k in &f {
                if mobility[k as usize] == Mobility::OnSurface {
                    faces[k as usize].push(f);
                }
            }
        }
    }
    faces
}

/// The mean length of the edges from node `v` in its star (each counted once per tet).
fn mean_edge(p: &[P3], t: &[[u32; 4]], star: &[u32], v: usize) -> f64 {
    let (mut s, mut n) = (0.0, 0);
    for &j in star {
        for &k in &t[j as usize] {
            if k as usize != v {
                s += crate::geometry::vec3::norm(crate::geometry::vec3::sub(p[k as usize], p[v]));
                n += 1;
            }
        }
    }
    s / n.max(1) as f64
}

/// The outward normal at node `v` of the boundary faces round it (area-weighted).
fn normal(p: &[P3], faces: &[[u32; 3]]) -> Option<P3> {
    let mut n = [0.0; 3];
    for f in faces {
        let [a, b, c] = f.map(|i| p[i as usize]);
        let m = crate::geometry::vec3::cross(crate::geometry::vec3::sub(b, a), crate::geometry::vec3::sub(c, a));
        (0..3).for_each(|k| n[k] += m[k]);
    }
    let l = crate::geometry::vec3::norm(n);
    (l > 0.0).then(|| n.map(|x| x / l))
}

/// The steps a node tries: 0.2, 0.1, ... 0.00625 of its star's mean edge.
const STEPS: usize = 6;

/// A better place for node `v`: up the gradient of its star's sum, the longest of
/// the steps from the `first` on (0.2·len, 0.1·len, ...) that raises the sum, keeps every tet positive,
/// adds no tet under `floor` and lowers the star's least angle only while it stays above
/// `floor` (`len` is the star's mean edge from v).
/// On the surface (`faces`: the boundary faces round v), the gradient is taken in the
/// faces' tangent plane and each trial point is put back and checked by `rule`.
fn better_place(
    p: &[P3],
    t: &[[u32; 4]],
    star: &[u32],
    v: usize,
    floor: f64,
    faces: Option<&[[u32; 3]]>,
    rule: &SurfaceRule,
    first: usize,
) -> Option<(P3, usize)> {
    let x = p[v];
    let len = mean_edge(p, t, star, v);
    if len <= 0.0 {
        return None;
    }
    let (now, mut g) = star_sum_gradient(p, t, star, v);
    if let Some(faces) = faces {
        let n = normal(p, faces)?;
        let along = crate::geometry::vec3::dot(g, n);
        g = std::array::from_fn(|k| g[k] - along * n[k]);
    }
    let gn = crate::geometry::vec3::norm(g);
    if gn * len < 1e-6 * star.len() as f64 {
        return None;
    }
    // The star's angles where v is, found when a trial first leaves a tet under the floor
    // (a trial with none under it keeps to the rule whatever they are).
    let mut now_angles: Option<Option<(f64, usize)>> = None;
    let mut step = 0.2 * len * 0.5f64.powi(first as i32);
    for k in first..STEPS {
        let mut q: P3 = std::array::from_fn(|k| x[k] + step * g[k] / gn);
        if faces.is_some() {
            // v is on the surface, and q a step from it.
            q = (rule.project)(q, step);
        }
        let sum = star_sum(p, t, star, v, q);
        if sum <= now + 1e-9 && faces.is_none() && k > first {
            // A step after the first that does not raise the sum: the sum along the
            // gradient as a parabola through it, gn·s − c·s²/2, gains only for s < 2gn/c;
            // with the smallest step to come past twice that, none is tried (the node is
            // at its best within a step; on the ball, half the nodes of the first pass).
            let c = 2.0 * (gn * step - (sum - now)) / (step * step);
            let smallest = 0.2 * len * 0.5f64.powi(STEPS as i32 - 1);
            if c > 0.0 && smallest > 4.0 * gn / c {
                return None;
            }
        }
        if sum > now + 1e-9 {
            let kept = match star_angles(p, t, star, v, q, floor) {
                None => false,
                Some((m, 0)) if m >= floor => true,
                Some((m, n)) => {
                    let (worst, under) = (*now_angles.get_or_insert_with(|| star_angles(p, t, star, v, x, floor)))?;
                    m >= worst.min(floor) && n <= under
                }
            };
            if kept && faces.is_none_or(|f| stays_near(p, f, v, q, rule)) {
                return Some((q, k));
            }
        }
        step *= 0.5;
    }
    None
}

/// Whether the boundary faces `faces` round node `v`, with v at `q`, keep within the rule's
/// limit of the surface (or no farther than with v where it is).
fn stays_near(p: &[P3], faces: &[[u32; 3]], v: usize, q: P3, rule: &SurfaceRule) -> bool {
    let centroid = |f: &[u32; 3], at: P3| -> P3 {
        let c = f.map(|i| if i as usize == v { at } else { p[i as usize] });
        [0, 1, 2].map(|k| (c[0][k] + c[1][k] + c[2][k]) / 3.0)
    };
    faces.iter().all(|f| {
        let c = centroid(f, q);
        (rule.near)(c) || (rule.stray)(c) <= (rule.stray)(centroid(f, p[v]))
    })
}

/// Nodes coloured so that no two of a colour share an edge (greedy, in node order); each
/// node's neighbours are read from its star.
fn colours(n: usize, t: &[[u32; 4]], stars: &Stars, movable: &[bool]) -> Vec<Vec<usize>> {
    let mut colour = vec![usize::MAX; n];
    let mut classes: Vec<Vec<usize>> = Vec::new();
    let mut taken = Vec::new();
    for v in (0..n).filter(|&v| movable[v]) {
        taken.clear();
        taken.extend(stars.of(v).iter().flat_map(|&j| t[j as usize]).filter(|&w| w as usize != v).map(|w| colour[w as usize]).filter(|&c| c != usize::MAX));
        let c = (0..).find(|c| !taken.contains(c)).unwrap_or(0);
        colour[v] = c;
        if c == classes.len() {
            classes.push(Vec::new());
        }
        classes[c].push(v);
    }
    classes
}

/// Smooths the nodes of `(p, t)` that `mobility` lets move, as above, for at most
/// `passes` passes: fewer once a pass raises the mean radius ratio by less than `gain`, or
/// the next is expected to.
/// `rule` says how nodes on the surface move.
pub fn smooth_stars(p: &mut [P3], t: &[[u32; 4]], mobility: &[Mobility], rule: &SurfaceRule, floor: f64, passes: usize, gain: f64) -> SmoothingReport {
    // Summed by fixed chunks, in order: the same mean whatever the threads (a parallel sum's
    // order follows the work stealing, and the report's means changed in the last digits).
    let mean = |p: &[P3]| {
        let parts: Vec<f64> = t
            .par_chunks(1 << 12)
            .map(|c| {
                c.iter()
                    .map(|x| {
                        let [a, b, c, d] = x.map(|i| p[i as usize]);
                        radius_ratio(a, b, c, d)
                    })
                    .sum::<f64>()
            })
            .collect();
        parts.iter().sum::<f64>() / t.len().max(1) as f64
    };
    let mut report = SmoothingReport { mean_before: mean(p), ..Default::default() };
    report.mean_after = report.mean_before;
    let stars = Stars::new(p.len(), t);
    let faces = surface_faces(p, t, mobility);
    let movable: Vec<bool> = mobility.iter().map(|&m| m != Mobility::Fixed).collect();
    let classes = colours(p.len(), t, &stars, &movable);
    // A node that stayed put, with no node of its star moved since, would stay put again:
    // only the others are tried (the same moves, fewer trials).
    let mut dirty = vec![true; p.len()];
    // The step each node tries first: twice its last move's (late passes' moves are 1-3 %
    // of the mean edge; trying from 20 % each time was most of their trials).
    let mut first = vec![0usize; p.len()];
    let mut last_raised: Option<f64> = None;
    for _ in 0..passes {
        report.passes += 1;
        for class in &classes {
            let places: Vec<(usize, P3, usize)> = class
                .par_iter()
                .filter(|&&v| dirty[v])
                .filter_map(|&v| {
                    let on = (mobility[v] == Mobility::OnSurface).then(|| faces[v].as_slice());
                    better_place(p, t, stars.of(v), v, floor, on, rule, first[v]).map(|(q, k)| (v, q, k))
                })
                .collect();
            report.moves += places.len();
            class.iter().for_each(|&v| dirty[v] = false);
            for (v, q, k) in places {
                p[v] = q;
                first[v] = k.saturating_sub(1);
                for &j in stars.of(v) {
                    t[j as usize].iter().for_each(|&k| dirty[k as usize] = true);
                }
            }
        }
        let now = mean(p);
        let raised = now - report.mean_after;
        report.mean_after = now;
        // The raises fall by a steady factor (on phantom seed 1 at 50k nodes 0.0075, 0.0019,
        // 0.00067, 0.00026; on the ball 0.0017, 0.00049): the next pass is expected to
        // raise the mean by raised²/last, and is not made if that is under the gain (it
        // would have been the last, for about as much as the gain).
        let expected = last_raised.map_or(f64::INFINITY, |last| raised * raised / last);
        if raised < gain || expected < gain {
            break;
        }
        last_raised = Some(raised);
    }
    report
}

/// The slivers' own nodes, last: each free node of a tet under `floor` moves to lower the
/// number of its star's tets under `floor` and then raise its star's least dihedral angle
/// (the max-min of Freitag and Ollivier-Gooch, by a compass
/// search: 26 directions inside, 8 in the tangent plane on the surface, from 0.2 of the
/// star's mean edge down to a 64th of that). A move is kept only if every tet stays positive
/// (exact), the star's least angle does not fall and, on the surface, `rule` allows it.
/// Returns the moves made.
pub fn lift_slivers(p: &mut [P3], t: &[[u32; 4]], mobility: &[Mobility], rule: &SurfaceRule, floor: f64, rounds: usize) -> usize {
    let poor = |[a, b, c, d]: [P3; 4]| least_dihedral(a, b, c, d) < floor;
    lift(p, t, mobility, rounds, &poor, &|p, star, v, faces| max_min_place(p, t, star, v, floor, faces, rule))
}

/// The caps and needles the rest leaves (tets under radius ratio `under` whose angles are
/// not under `floor`), last: each free node of such a tet moves to raise its star's least
/// radius ratio, by the compass search of `lift_slivers`. A move is kept only if every tet
/// stays positive (exact), no more of the star's tets fall under `floor`, its least angle
/// stays at or above the lesser of what it was and `floor` and, on the surface, `rule`
/// allows it. Returns the moves made.
pub fn lift_caps(p: &mut [P3], t: &[[u32; 4]], mobility: &[Mobility], rule: &SurfaceRule, floor: f64, under: f64, rounds: usize) -> usize {
    let poor = |[a, b, c, d]: [P3; 4]| radius_ratio(a, b, c, d) < under;
    lift(p, t, mobility, rounds, &poor, &|p, star, v, faces| max_min_radius_ratio_place(p, t, star, v, floor, faces, rule))
}

/// A place for node `v` (its star, its boundary faces if on the surface), or none.
type Place<'a> = dyn Fn(&[P3], &[u32], usize, Option<&[[u32; 3]]>) -> Option<P3> + 'a;

/// Moves each free node of a `poor` tet to its `place`, one node after the other, in rounds
/// until a round moves none. Returns the moves made.
fn lift(p: &mut [P3], t: &[[u32; 4]], mobility: &[Mobility], rounds: usize, poor: &(dyn Fn([P3; 4]) -> bool + Sync), place: &Place) -> usize {
    let poor_nodes = |p: &[P3]| {
        let mut nodes: Vec<usize> = t
            .par_iter()
            .filter(|x| poor(x.map(|i| p[i as usize])))
            .flat_map_iter(|x| x.map(|i| i as usize))
            .filter(|&v| mobility[v] != Mobility::Fixed)
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes
    };
    let mut nodes = poor_nodes(p);
    // A mesh with none (the ball's, often) is spared the stars and the surface's faces.
    if nodes.is_empty() {
        return 0;
    }
    let stars = Stars::new(p.len(), t);
    let faces = surface_faces(p, t, mobility);
    let mut moves = 0;
    for round in 0..rounds {
        if round > 0 {
            nodes = poor_nodes(p);
        }
        let before = moves;
        for &v in &nodes {
            let on = (mobility[v] == Mobility::OnSurface).then(|| faces[v].as_slice());
            if let Some(q) = place(p, stars.of(v), v, on) {
                p[v] = q;
                moves += 1;
            }
        }
        if moves == before {
            break;
        }
    }
    moves
}

/// Where node `v` gives its star the largest least dihedral angle, by the compass search of
/// `lift_slivers`; `None` if nowhere near is better.
fn max_min_place(p: &[P3], t: &[[u32; 4]], star: &[u32], v: usize, floor: f64, faces: Option<&[[u32; 3]]>, rule: &SurfaceRule) -> Option<P3> {
    // Fewer tets under the floor first, then a larger least angle; never a smaller least
    // angle than the star's to start with (fewer slivers but a worse one is no gain).
    let score = |q: P3| star_angles(p, t, star, v, q, floor).map(|(m, under)| (-(under as f64), m));
    let start = score(p[v])?;
    let better = |a: (f64, f64), b: (f64, f64)| a.1 >= start.1 && (a.0 > b.0 || a.0 == b.0 && a.1 > b.1 + 1e-6);
    compass_search(p, t, star, v, faces, rule, start, &score, &better)
}

/// Where node `v` gives its star the largest least radius ratio, by the compass search of
/// `lift_slivers`, among places that keep the star's count under `floor` and its least angle
/// at or above the lesser of what it was and `floor`; `None` if nowhere near is better.
fn max_min_radius_ratio_place(p: &[P3], t: &[[u32; 4]], star: &[u32], v: usize, floor: f64, faces: Option<&[[u32; 3]]>, rule: &SurfaceRule) -> Option<P3> {
    let (least, under) = star_angles(p, t, star, v, p[v], floor)?;
    let keep = least.min(floor);
    let least_ratio = |q: P3| {
        star.iter()
            .map(|&j| {
                let [a, b, c, d] = corners(p, t[j as usize], v, q);
                radius_ratio(a, b, c, d)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let score = |q: P3| match star_angles(p, t, star, v, q, floor) {
        Some((m, u)) if u <= under && m >= keep => Some(least_ratio(q)),
        _ => None,
    };
    let start = least_ratio(p[v]);
    compass_search(p, t, star, v, faces, rule, start, &score, &|a: f64, b: f64| a > b + 1e-6)
}

/// The compass search of `lift_slivers` for node `v` from `start`, its place's score: steps
/// to the best of its neighbours while that is `better` than where it is (a place `score`
/// gives none is not allowed; on the surface, a place must be put back on it and `rule`
/// must allow it), halving the step when none is. Where it ends if that is better than the
/// start, else `None`.
#[allow(clippy::too_many_arguments)]
fn compass_search<S: Copy>(
    p: &[P3],
    t: &[[u32; 4]],
    star: &[u32],
    v: usize,
    faces: Option<&[[u32; 3]]>,
    rule: &SurfaceRule,
    start: S,
    score: &dyn Fn(P3) -> Option<S>,
    better: &dyn Fn(S, S) -> bool,
) -> Option<P3> {
    let x = p[v];
    let len = mean_edge(p, t, star, v);
    let directions: Vec<P3> = match faces {
        None => (0..27)
            .filter(|&k| k != 13)
            .map(|k| [(k % 3) as f64 - 1.0, ((k / 3) % 3) as f64 - 1.0, (k / 9) as f64 - 1.0])
            .map(|d| {
                let l = crate::geometry::vec3::norm(d);
                d.map(|c| c / l)
            })
            .collect(),
        Some(f) => {
            let nrm = normal(p, f)?;
            let seed = if nrm[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
            let u = crate::geometry::vec3::cross(nrm, seed);
            let u = u.map(|c| c / crate::geometry::vec3::norm(u));
            let w = crate::geometry::vec3::cross(nrm, u);
            (0..8)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 8.0;
                    [0, 1, 2].map(|i| a.cos() * u[i] + a.sin() * w[i])
                })
                .collect()
        }
    };
    let (mut at, mut best) = (x, start);
    let mut step = 0.2 * len;
    for _ in 0..7 {
        loop {
            let mut found = None;
            for d in &directions {
                let mut q: P3 = std::array::from_fn(|k| at[k] + step * d[k]);
                if faces.is_some() {
                    q = (rule.project)(q, step);
                }
                if let Some(m) = score(q) {
                    if better(m, best) && faces.is_none_or(|f| stays_near(p, f, v, q, rule)) && found.is_none_or(|(_, b)| better(m, b)) {
                        found = Some((q, m));
                    }
                }
            }
            match found {
                Some((q, m)) => {
                    at = q;
                    best = m;
                }
                None => break,
            }
        }
        step *= 0.5;
    }
    better(best, start).then_some(at)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::quality::min_dihedral;

    const ANYWHERE: SurfaceRule = SurfaceRule { project: &|q, _| q, stray: &|_| 0.0, near: &|_| true };

    /// The Delaunay tets of a jittered 6×6×6 grid, and which nodes are inside (not on the
    /// hull's faces).
    fn jittered_grid(amount: f64) -> (Vec<P3>, Vec<[u32; 4]>, Vec<bool>) {
        jittered_grid_of(6, amount)
    }

    /// As `jittered_grid`, n×n×n.
    fn jittered_grid_of(n: usize, amount: f64) -> (Vec<P3>, Vec<[u32; 4]>, Vec<bool>) {
        let mut draw = crate::testing::uniform(12345);
        let mut rand = || draw() - 0.5;
        let mut p = Vec::new();
        let mut inner = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let edge = [i, j, k].iter().any(|&c| c == 0 || c == n - 1);
                    let jitter = if edge { [0.0; 3] } else { [rand(), rand(), rand()].map(|x| amount * x) };
                    p.push([i as f64 + jitter[0], j as f64 + jitter[1], k as f64 + jitter[2]]);
                    inner.push(!edge);
                }
            }
        }
        let d = crate::volume::delaunay::Delaunay::new(&p).expect("delaunay");
        let t: Vec<[u32; 4]> = d.finite_tets().map(|x| crate::volume::quality::positively(&p, x)).collect();
        (p, t, inner)
    }

    #[test]
    fn a_stars_angles_in_cosines_are_its_tets_own_even_at_the_floor() {
        // The least angle and the count under the floor, against each tet's least_dihedral,
        // for floors of 18° and of exactly one of the star's own angles (not under it).
        let (p, t, inner) = jittered_grid(0.6);
        let stars = Stars::new(p.len(), &t);
        let mut checked = 0;
        for v in (0..p.len()).filter(|&v| inner[v]) {
            let star = stars.of(v);
            let own: Vec<f64> = star
                .iter()
                .map(|&j| {
                    let [a, b, c, d] = t[j as usize].map(|i| p[i as usize]);
                    least_dihedral(a, b, c, d)
                })
                .collect();
            for floor in [18.0, own[0], own[own.len() / 2]] {
                let want = (own.iter().cloned().fold(180.0, f64::min), own.iter().filter(|&&m| m < floor).count());
                assert_eq!(star_angles(&p, &t, star, v, p[v], floor), Some(want), "node {v}, floor {floor}");
                checked += 1;
            }
        }
        assert!(checked > 100);
    }

    #[test]
    fn smoothing_raises_the_mean_keeps_every_tet_positive_and_makes_no_new_or_worse_sliver() {
        let (mut p, t, inner) = jittered_grid(0.6);
        let angles = |p: &[P3]| -> Vec<f64> { t.iter().map(|&x| min_dihedral(p, x)).collect() };
        let before = angles(&p);
        let mobility: Vec<Mobility> = inner.iter().map(|&i| if i { Mobility::Inside } else { Mobility::Fixed }).collect();
        let report = smooth_stars(&mut p, &t, &mobility, &ANYWHERE, 18.0, 8, 1e-5);
        let after = angles(&p);
        assert!(report.moves > 0 && report.mean_after > report.mean_before + 0.02, "{report:?}");
        for &x in &t {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            assert!(orient(a, b, c, d) > 0, "tet {x:?} turned over");
        }
        let under = |a: &[f64]| a.iter().filter(|&&m| m < 18.0).count();
        let least = |a: &[f64]| a.iter().cloned().fold(180.0, f64::min);
        assert!(under(&before) > 0, "the test wants slivers to start with");
        assert!(under(&after) <= under(&before), "{} → {} tets under 18°", under(&before), under(&after));
        assert!(least(&after) >= least(&before), "{} → {}", least(&before), least(&after));
    }

    #[test]
    fn lifting_the_slivers_nodes_raises_the_least_angle_and_turns_no_tet_over() {
        // After the smoothing (which never lowers a star's least angle), the compass search on
        // the slivers' own nodes raises the least angle of the whole mesh.
        let (mut p, t, inner) = jittered_grid(0.6);
        let mobility: Vec<Mobility> = inner.iter().map(|&i| if i { Mobility::Inside } else { Mobility::Fixed }).collect();
        smooth_stars(&mut p, &t, &mobility, &ANYWHERE, 18.0, 8, 1e-5);
        let least = |p: &[P3]| t.iter().map(|&x| min_dihedral(p, x)).fold(180.0, f64::min);
        let under = |p: &[P3]| t.iter().filter(|&&x| min_dihedral(p, x) < 18.0).count();
        let (l0, u0) = (least(&p), under(&p));
        assert!(u0 > 0, "the test wants slivers left after the smoothing");
        let fixed: Vec<P3> = (0..p.len()).filter(|&i| !inner[i]).map(|i| p[i]).collect();
        let moves = lift_slivers(&mut p, &t, &mobility, &ANYWHERE, 18.0, 3);
        assert!(moves > 0);
        assert!(least(&p) > l0 + 1.0, "least angle {l0} -> {}", least(&p));
        assert!(under(&p) <= u0, "{u0} -> {} tets under 18°", under(&p));
        assert!(t.iter().all(|x| {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            orient(a, b, c, d) > 0
        }));
        assert_eq!(fixed, (0..p.len()).filter(|&i| !inner[i]).map(|i| p[i]).collect::<Vec<P3>>());
    }

    #[test]
    fn lifting_the_caps_nodes_raises_the_least_radius_ratio_and_makes_no_new_or_worse_sliver() {
        // After the smoothing, the compass search on the nodes of tets under radius ratio 0.3
        // raises the least radius ratio of the tets it can move, without new slivers.
        let (mut p, t, inner) = jittered_grid(0.6);
        let mobility: Vec<Mobility> = inner.iter().map(|&i| if i { Mobility::Inside } else { Mobility::Fixed }).collect();
        smooth_stars(&mut p, &t, &mobility, &ANYWHERE, 18.0, 8, 1e-5);
        let movable: Vec<[u32; 4]> = t.iter().copied().filter(|x| x.iter().any(|&i| inner[i as usize])).collect();
        let least_ratio = |p: &[P3]| {
            movable
                .iter()
                .map(|x| {
                    let [a, b, c, d] = x.map(|i| p[i as usize]);
                    radius_ratio(a, b, c, d)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let least = |p: &[P3]| t.iter().map(|&x| min_dihedral(p, x)).fold(180.0, f64::min);
        let under = |p: &[P3]| t.iter().filter(|&&x| min_dihedral(p, x) < 18.0).count();
        let (r0, l0, u0) = (least_ratio(&p), least(&p), under(&p));
        assert!(r0 < 0.3, "the test wants caps left after the smoothing (least {r0})");
        let fixed: Vec<P3> = (0..p.len()).filter(|&i| !inner[i]).map(|i| p[i]).collect();
        let moves = lift_caps(&mut p, &t, &mobility, &ANYWHERE, 18.0, 0.3, 3);
        assert!(moves > 0);
        assert!(least_ratio(&p) > r0 + 0.02, "least radius ratio {r0} -> {}", least_ratio(&p));
        assert!(under(&p) <= u0, "{u0} -> {} tets under 18°", under(&p));
        assert!(least(&p) >= l0.min(18.0), "least angle {l0} -> {}", least(&p));
        assert!(t.iter().all(|x| {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            orient(a, b, c, d) > 0
        }));
        assert_eq!(fixed, (0..p.len()).filter(|&i| !inner[i]).map(|i| p[i]).collect::<Vec<P3>>());
    }

    #[test]
    fn the_report_is_the_same_to_the_bit_whatever_the_threads() {
        // Enough tets for several of the means' chunks.
        let (p0, t, inner) = jittered_grid_of(14, 0.6);
        assert!(t.len() > 3 * 4096, "{} tets", t.len());
        let mobility: Vec<Mobility> = inner.iter().map(|&i| if i { Mobility::Inside } else { Mobility::Fixed }).collect();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
            let mut p = p0.clone();
            let report = pool.install(|| smooth_stars(&mut p, &t, &mobility, &ANYWHERE, 18.0, 3, 1e-5));
            (p, report.mean_before.to_bits(), report.mean_after.to_bits(), report.moves)
        };
        let one = run(1);
        assert!(one.3 > 0);
        for threads in [2, 3] {
            assert!(run(threads) == one, "{threads} threads");
        }
    }

    #[test]
    fn nodes_not_movable_stay_where_they_are() {
        let (mut p, t, _) = jittered_grid(0.6);
        let original = p.clone();
        let none = vec![Mobility::Fixed; p.len()];
        let report = smooth_stars(&mut p, &t, &none, &ANYWHERE, 18.0, 8, 1e-5);
        assert_eq!(report.moves, 0);
        assert_eq!(p, original);
        // Half movable: the others keep their places.
        let half: Vec<Mobility> = (0..p.len()).map(|i| if i % 2 == 0 { Mobility::Inside } else { Mobility::Fixed }).collect();
        smooth_stars(&mut p, &t, &half, &ANYWHERE, 18.0, 8, 1e-5);
        assert!((0..p.len()).filter(|i| i % 2 == 1).all(|i| p[i] == original[i]));
        assert!((0..p.len()).any(|i| p[i] != original[i]));
    }

    #[test]
    fn surface_nodes_slide_on_the_surface_and_come_to_better_places() {
        // The bottom face's inner nodes are on the surface z = 0, jittered in it.
        let (mut p, _, inner) = jittered_grid(0.6);
        let mut draw = crate::testing::uniform(99);
        let mut rand = || draw() - 0.5;
        let bottom: Vec<bool> = p.iter().map(|x| x[2] == 0.0 && (1.0..=4.0).contains(&x[0]) && (1.0..=4.0).contains(&x[1])).collect();
        for (x, &b) in p.iter_mut().zip(&bottom) {
            if b {
                x[0] += 0.5 * rand();
                x[1] += 0.5 * rand();
            }
        }
        let t: Vec<[u32; 4]> =
            crate::volume::delaunay::Delaunay::new(&p).expect("delaunay").finite_tets().map(|x| crate::volume::quality::positively(&p, x)).collect();
        let mobility: Vec<Mobility> = (0..p.len())
            .map(|i| {
                if inner[i] {
                    Mobility::Inside
                } else if bottom[i] {
                    Mobility::OnSurface
                } else {
                    Mobility::Fixed
                }
            })
            .collect();
        let start = p.clone();
        let report = smooth_stars(
            &mut p,
            &t,
            &mobility,
            &SurfaceRule { project: &|q, _| [q[0], q[1], 0.0], stray: &|x| x[2].abs(), near: &|x| x[2] == 0.0 },
            18.0,
            8,
            1e-5,
        );
        assert!(report.mean_after > report.mean_before, "{report:?}");
        assert!((0..p.len()).filter(|&i| bottom[i]).all(|i| p[i][2] == 0.0), "a surface node left the surface");
        assert!((0..p.len()).filter(|&i| bottom[i]).any(|i| p[i] != start[i]), "no surface node moved");
        assert!(t.iter().all(|x| {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            orient(a, b, c, d) > 0
        }));
    }

    #[test]
    fn no_surface_face_strays_farther_unless_within_the_limit() {
        // The same sliding, with "distance from the surface" x itself (limit 0): no move may
        // take the centroid of a face on the moved node farther in x.
        let (mut p, _, inner) = jittered_grid(0.6);
        let bottom: Vec<bool> = p.iter().map(|x| x[2] == 0.0 && (1.0..=4.0).contains(&x[0]) && (1.0..=4.0).contains(&x[1])).collect();
        let t: Vec<[u32; 4]> =
            crate::volume::delaunay::Delaunay::new(&p).expect("delaunay").finite_tets().map(|x| crate::volume::quality::positively(&p, x)).collect();
        let mobility: Vec<Mobility> = (0..p.len())
            .map(|i| {
                if inner[i] {
                    Mobility::Inside
                } else if bottom[i] {
                    Mobility::OnSurface
                } else {
                    Mobility::Fixed
                }
            })
            .collect();
        let faces: Vec<[u32; 3]> =
            crate::volume::boundary::faces::boundary_faces(&p, &t).into_iter().filter(|f| f.iter().any(|&i| bottom[i as usize])).collect();
        let centre_x = |p: &[P3], f: &[u32; 3]| f.iter().map(|&i| p[i as usize][0]).sum::<f64>() / 3.0;
        let before: Vec<f64> = faces.iter().map(|f| centre_x(&p, f)).collect();
        let rule = SurfaceRule { project: &|q, _| [q[0], q[1], 0.0], stray: &|x| x[0], near: &|x| x[0] <= 0.0 };
        let start = p.clone();
        smooth_stars(&mut p, &t, &mobility, &rule, 18.0, 8, 1e-5);
        assert!((0..p.len()).filter(|&i| bottom[i]).any(|i| p[i] != start[i]), "no surface node moved");
        for (f, &x) in faces.iter().zip(&before) {
            assert!(centre_x(&p, f) <= x + 1e-12, "face {f:?} went from x = {x} to {}", centre_x(&p, f));
        }
    }
}
