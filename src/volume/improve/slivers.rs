//! Sliver removal by vertex perturbation: for each tet with a dihedral angle under the
//! limit, try small random moves of its free vertices (along the surface for boundary
//! vertices), judge each by the smallest dihedral over the tets round the vertex (none may
//! turn over), keep the best, and retriangulate (Delaunay) after each round; repeat. A
//! sliver with no free interior vertex (four surface nodes across a thin part) gets a new
//! node at its circumcentre instead, which the Delaunay triangulation then splits it round.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::geometry::level_set::LevelSet;
use crate::volume::incidence::Stars;
use crate::volume::quality::{least_dihedral, min_dihedral};
use crate::volume::sizing::Sizing;

use crate::geometry::vec3::P3;

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SliverReport {
    pub before: usize,
    pub after: usize,
    pub rounds: usize,
    pub moves: usize,
    pub inserted: usize,
}

/// Removes slivers from the tets `t` of nodes `p` (`frozen[i]` nodes never move;
/// `on_surface[i]` nodes stay on the surface). `retriangulate` rebuilds the tets from `p`.
#[allow(clippy::too_many_arguments)]
pub fn remove_slivers(
    level_set: &LevelSet,
    sizing: &Sizing,
    p: &mut Vec<P3>,
    t: &mut Vec<[u32; 4]>,
    frozen: &[bool],
    on_surface: &[bool],
    limit: f64,
    rounds: usize,
    seed: u64,
    retriangulate: &mut dyn FnMut(&[P3]) -> Vec<[u32; 4]>,
) -> SliverReport {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let count = |p: &[P3], t: &[[u32; 4]]| t.par_iter().filter(|&&x| min_dihedral(p, x) < limit).count();
    let before = count(p, t);
    let mut moves = 0;
    let mut inserted = 0;
    let mut done_rounds = 0;
    let (mut frozen, mut on_surface) = (frozen.to_vec(), on_surface.to_vec());
    for _ in 0..rounds {
        let slivers: Vec<[u32; 4]> = t.par_iter().copied().filter(|&x| min_dihedral(p, x) < limit).collect();
        if slivers.is_empty() {
            break;
        }
        done_rounds += 1;
        // The tets round each node.
        let stars = Stars::new(p.len(), t);
        let mut new_nodes = Vec::new();
        for s in slivers {
            if min_dihedral(p, s) >= limit {
                continue; // mended by an earlier move
            }
            if s.iter().all(|&v| frozen[v as usize] || on_surface[v as usize]) {
                new_nodes.extend(insertion_point(level_set, sizing, p, s));
                continue;
            }
            // Each free vertex where it is, then at 12 random steps (drawn in order), scored
            // in parallel; the best in that order, an interior one only if it keeps clear
            // of the surface (asked only of a trial that would be the best so far).
            let mut trials: Vec<(usize, Option<P3>, f64)> = Vec::new();
            for &v in &s {
                let v = v as usize;
                if frozen[v] {
                    continue;
                }
                let h = sizing.at(p[v]);
                trials.push((v, None, h));
                for _ in 0..12 {
                    trials.push((v, Some(std::array::from_fn(|_| rng.random_range(-0.2..0.2) * h)), h));
                }
            }
            let scored: Vec<(f64, P3)> = trials
                .par_iter()
                .map(|&(v, step, _)| {
                    let q = match step {
                        None => p[v],
                        // A surface node's trial goes back on the surface, a step from it.
                        Some(d) if on_surface[v] => level_set.query_within([p[v][0] + d[0], p[v][1] + d[1], p[v][2] + d[2]], crate::geometry::vec3::norm(d)).1,
                        Some(d) => [p[v][0] + d[0], p[v][1] + d[1], p[v][2] + d[2]],
                    };
                    (star_quality(p, t, stars.of(v), v, q), q)
                })
                .collect();
            let mut best: Option<(f64, usize, P3)> = None;
            for (&(v, step, h), (score, q)) in trials.iter().zip(scored) {
                let clear = || step.is_none() || on_surface[v] || level_set.distance(q) <= -0.05 * h;
                if best.is_none_or(|b| score > b.0) && clear() {
                    best = Some((score, v, q));
                }
            }
            if let Some((_, v, q)) = best {
                if q != p[v] {
                    p[v] = q;
                    moves += 1;
                }
            }
        }
        inserted += new_nodes.len();
        for x in new_nodes {
            p.push(x);
            frozen.push(false);
            on_surface.push(false);
        }
        let rebuilt = retriangulate(p);
        *t = rebuilt;
    }
    SliverReport { before, after: count(p, t), rounds: done_rounds, moves, inserted }
}

/// Where a new node splits sliver `s`: its circumcentre, or failing that its centroid,
/// if that lies inside by a fifth of h.
fn insertion_point(level_set: &LevelSet, sizing: &Sizing, p: &[P3], s: [u32; 4]) -> Option<P3> {
    let [a, b, c, d] = s.map(|i| p[i as usize]);
    let h = sizing.at(a);
    let inside = |x: &P3| level_set.distance(*x) < -0.2 * h;
    circumcentre(a, b, c, d).filter(inside).or_else(|| Some([0, 1, 2].map(|k| 0.25 * (a[k] + b[k] + c[k] + d[k]))).filter(inside))
}

/// The point equidistant from a, b, c, d (none for a flat tet).
fn circumcentre(a: P3, b: P3, c: P3, d: P3) -> Option<P3> {
    let v = crate::volume::quality::volume(a, b, c, d);
    let n = crate::volume::quality::circumcentre_numerator(a, b, c, d);
    let longest = [b, c, d].iter().map(|x| crate::geometry::vec3::norm(crate::geometry::vec3::sub(*x, a))).fold(0.0, f64::max);
    ((12.0 * v).abs() >= 1e-12 * longest.powi(3)).then(|| std::array::from_fn(|k| a[k] + n[k] / (12.0 * v)))
}

/// Smallest dihedral of the tets `star` round node `v` with `v` moved to `q`; -1 if one
/// of them turns over.
fn star_quality(p: &[P3], t: &[[u32; 4]], star: &[u32], v: usize, q: P3) -> f64 {
    let mut worst = 180.0f64;
    for &i in star {
        let pts = t[i as usize].map(|k| if k as usize == v { q } else { p[k as usize] });
        if crate::volume::quality::volume(pts[0], pts[1], pts[2], pts[3]) <= 0.0 {
            return -1.0;
        }
        worst = worst.min(least_dihedral(pts[0], pts[1], pts[2], pts[3]));
    }
    worst
}
