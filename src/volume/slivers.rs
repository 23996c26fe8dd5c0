//! Sliver removal by vertex perturbation: for each tet with a dihedral angle under the
//! limit, try small random moves of its free vertices (along the surface for boundary
//! vertices), judge each by the smallest dihedral of the vertex's new Delaunay star
//! (triangulating its neighbourhood), keep the best, and retriangulate; repeat.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::delaunay::Delaunay;
use super::level_set::LevelSet;
use super::quality::dihedral_angles;
use super::sizing::Sizing;

type P3 = [f64; 3];

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SliverReport {
    pub before: usize,
    pub after: usize,
    pub rounds: usize,
    pub moves: usize,
}

fn min_dihedral(p: &[P3], t: [u32; 4]) -> f64 {
    let [a, b, c, d] = t.map(|i| p[i as usize]);
    dihedral_angles(a, b, c, d).iter().cloned().fold(f64::MAX, f64::min)
}

/// Removes slivers from the tets `t` of nodes `p` (the first `fixed` nodes never move;
/// `on_surface[i]` nodes stay on the surface). `retriangulate` rebuilds the tets from `p`.
#[allow(clippy::too_many_arguments)]
pub fn remove_slivers(
    level_set: &LevelSet,
    sizing: &Sizing,
    p: &mut [P3],
    t: &mut Vec<[u32; 4]>,
    fixed: usize,
    on_surface: &[bool],
    limit: f64,
    rounds: usize,
    seed: u64,
    retriangulate: &dyn Fn(&[P3]) -> Vec<[u32; 4]>,
) -> SliverReport {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let count = |p: &[P3], t: &[[u32; 4]]| t.iter().filter(|&&x| min_dihedral(p, x) < limit).count();
    let before = count(p, t);
    let mut moves = 0;
    let mut done_rounds = 0;
    for _ in 0..rounds {
        let slivers: Vec<[u32; 4]> = t.iter().copied().filter(|&x| min_dihedral(p, x) < limit).collect();
        if slivers.is_empty() {
            break;
        }
        done_rounds += 1;
        // Neighbours of each node, from the current tets.
        let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); p.len()];
        for x in t.iter() {
            for &a in x {
                for &b in x {
                    if a != b {
                        nbrs[a as usize].push(b);
                    }
                }
            }
        }
        for n in nbrs.iter_mut() {
            n.sort_unstable();
            n.dedup();
        }
        for s in slivers {
            if min_dihedral(p, s) >= limit {
                continue; // mended by an earlier move
            }
            let mut best: Option<(f64, usize, P3)> = None;
            for &v in &s {
                let v = v as usize;
                if v < fixed {
                    continue;
                }
                // The 2-ring decides the vertex's Delaunay star.
                let mut ring: Vec<u32> = nbrs[v].clone();
                for &n in &nbrs[v] {
                    ring.extend_from_slice(&nbrs[n as usize]);
                }
                ring.sort_unstable();
                ring.dedup();
                ring.retain(|&x| x as usize != v);
                let current = star_quality(level_set, p, v, p[v], &ring);
                if best.is_none_or(|b| current > b.0) {
                    best = Some((current, v, p[v]));
                }
                let h = sizing.at(p[v]);
                for _ in 0..12 {
                    let step: P3 = std::array::from_fn(|_| rng.random_range(-0.2..0.2) * h);
                    let mut q = [p[v][0] + step[0], p[v][1] + step[1], p[v][2] + step[2]];
                    if on_surface[v] {
                        q = level_set.query(q).1;
                    } else if level_set.distance(q) > -0.05 * h {
                        continue;
                    }
                    let score = star_quality(level_set, p, v, q, &ring);
                    if best.is_none_or(|b| score > b.0) {
                        best = Some((score, v, q));
                    }
                }
            }
            if let Some((_, v, q)) = best {
                if q != p[v] {
                    p[v] = q;
                    moves += 1;
                }
            }
        }
        let rebuilt = retriangulate(p);
        *t = rebuilt;
    }
    SliverReport { before, after: count(p, t), rounds: done_rounds, moves }
}

/// Smallest dihedral of the tets round node `v` placed at `q`, in the Delaunay
/// triangulation of `q` and its `ring`, counting only tets inside the domain.
fn star_quality(level_set: &LevelSet, p: &[P3], v: usize, q: P3, ring: &[u32]) -> f64 {
    let mut pts: Vec<P3> = Vec::with_capacity(ring.len() + 1);
    pts.push(q);
    pts.extend(ring.iter().map(|&i| p[i as usize]));
    let Ok(dt) = Delaunay::new(&pts) else { return 0.0 };
    let _ = v;
    let mut worst = 180.0f64;
    for t in dt.finite_tets().filter(|t| t.contains(&0)) {
        let c = [0, 1, 2].map(|k| t.iter().map(|&i| pts[i as usize][k]).sum::<f64>() / 4.0);
        if level_set.distance(c) > 0.0 {
            continue;
        }
        worst = worst.min(min_dihedral(&pts, t));
    }
    worst
}
