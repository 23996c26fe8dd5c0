//! Making the boundary of the kept tets a closed 2-manifold: where the centroid rule leaves
//! an edge with other than two boundary faces round it, the tet round that edge whose
//! centroid is nearest the surface (the least certain call) changes side; repeated.

use crate::hash::{HashMap, HashSet};

use crate::volume::incidence::{keyed, run_of};
use crate::volume::tets::{sorted_edges, sorted_faces};

use crate::geometry::level_set::LevelSet;

use crate::geometry::vec3::P3;

/// The edges of the boundary of the tets marked `inside` with other than two boundary
/// faces round them, sorted. With `neighbours` (each tet's across the faces opposite its
/// corners, `u32::MAX` for none; every face shared by two tets or on the hull, as in a
/// Delaunay triangulation) a boundary face is one whose neighbour is not inside, instead of
/// one that the inside tets' stars find used once.
fn bad_boundary_edges(p: &[P3], t: &[[u32; 4]], inside: &[bool], neighbours: Option<&[[u32; 4]]>) -> Vec<(u32, u32)> {
    use rayon::prelude::*;
    let mut edges: Vec<(u32, u32)> = match neighbours {
        Some(across) => (0..t.len())
            .into_par_iter()
            .filter(|&i| inside[i])
            .flat_map_iter(|i| {
                let faces = sorted_faces(&t[i]);
                (0..4).filter(move |&k| across[i][k] == u32::MAX || !inside[across[i][k] as usize]).flat_map(move |k| {
                    let f = faces[k];
                    [(f[0], f[1]), (f[0], f[2]), (f[1], f[2])]
                })
            })
            .collect(),
        None => {
            let kept: Vec<[u32; 4]> = t.iter().zip(inside).filter(|(_, &k)| k).map(|(x, _)| *x).collect();
            crate::volume::boundary::faces::boundary_faces(p, &kept)
                .into_iter()
                .flat_map(|mut f| {
                    f.sort_unstable();
                    [(f[0], f[1]), (f[0], f[2]), (f[1], f[2])]
                })
                .collect()
        }
    };
    edges.par_sort_unstable();
    edges.chunk_by(|a, b| a == b).filter(|g| g.len() != 2).map(|g| g[0]).collect()
}

/// The tets of `t`, the Delaunay triangulation of `p` (with its `neighbours`, as
/// `TetSides::delaunay_tets` gives them), on the inside (centroid at most `keep_outside`
/// outside), with the boundary repaired; returns them and the number of tets that changed
/// side. `depth` is a lower bound of each node's depth inside (0 or less if not known).
pub fn manifold_inside(
    level_set: &LevelSet,
    p: &[P3],
    t: &[[u32; 4]],
    neighbours: &[[u32; 4]],
    depth: &[f64],
    keep_outside: f64,
    rounds: usize,
) -> (Vec<[u32; 4]>, usize) {
    use rayon::prelude::*;
    // A tet whose centroid is nearer a corner than that corner's depth, less the margins
    // `keeps` judges by, is inside without asking the level set at its centroid (the
    // distance is 1-Lipschitz: most tets, for a query per node instead of one per tet; such
    // a tet is one `keeps` keeps, so a weaker bound only asks more). Its exact distance is
    // found if the repair needs it.
    let (mut inside, d): (Vec<bool>, Vec<Option<f64>>) = t
        .par_iter()
        .map(|tet| {
            let x = tet.map(|i| p[i as usize]);
            let centre = [0, 1, 2].map(|k| (x[0][k] + x[1][k] + x[2][k] + x[3][k]) / 4.0);
            let bound = tet
                .iter()
                .zip(x)
                .map(|(&i, c)| crate::geometry::vec3::norm(crate::geometry::vec3::sub(centre, c)) - depth[i as usize])
                .fold(f64::MAX, f64::min);
            let longest = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
                .iter()
                .map(|&(a, b)| crate::geometry::vec3::norm(crate::geometry::vec3::sub(x[a], x[b])))
                .fold(0.0, f64::max);
            if bound < keep_outside.min(-0.1 * longest) {
                return (true, None);
            }
            let (keep, dist) = crate::volume::spring::keeps(level_set, p, *tet, keep_outside);
            (keep, Some(dist))
        })
        .unzip();
    let exact = |i: usize| d[i].unwrap_or_else(|| crate::volume::spring::keeps(level_set, p, t[i], keep_outside).1);
    // The tets round each edge, listed only once an edge needs them (most calls find none).
    let mut around: Option<Vec<([u32; 2], u32)>> = None;
    let mut toggled: HashSet<usize> = HashSet::default();
    for _ in 0..rounds {
        // Sorted: which tet changes side depends on the edges handled before.
        let bad = bad_boundary_edges(p, t, &inside, Some(neighbours));
        if bad.is_empty() {
            break;
        }
        let around = around.get_or_insert_with(|| keyed(t, sorted_edges));
        for (a, b) in bad {
            let ring = run_of(around, &[a, b]).iter().map(|x| x.1 as usize);
            if let Some(i) = ring.filter(|i| !toggled.contains(i)).min_by(|&a, &b| (exact(a) - keep_outside).abs().total_cmp(&(exact(b) - keep_outside).abs()))
            {
                inside[i] = !inside[i];
                toggled.insert(i);
            }
        }
    }
    let kept = t.iter().zip(&inside).filter(|(_, &k)| k).map(|(x, _)| *x).collect();
    (kept, toggled.len())
}

/// Moves boundary nodes that are off the surface (more than `tolerance`) onto it, when no
/// tet round them turns over; returns how many moved. The first `fixed` nodes stay.
pub fn snap_boundary(level_set: &LevelSet, p: &mut [P3], t: &[[u32; 4]], fixed: usize, tolerance: f64) -> usize {
    let faces = crate::volume::boundary::faces::boundary_faces(p, t);
    let mut on: Vec<u32> = faces.iter().flatten().copied().filter(|&i| i as usize >= fixed).collect();
    on.sort_unstable();
    on.dedup();
    if on.is_empty() {
        return 0;
    }
    // Each node's query is its own (a node moves only to its own answer), so all are asked
    // at once; the tets round a node only where one is to move.
    let answers: Vec<(f64, P3)> = {
        use rayon::prelude::*;
        on.par_iter().map(|&v| level_set.query(p[v as usize])).collect()
    };
    let far: Vec<(u32, P3)> = on.iter().zip(answers).filter(|(_, (d, _))| d.abs() > tolerance).map(|(&v, (_, q))| (v, q)).collect();
    if far.is_empty() {
        return 0;
    }
    let stars = crate::volume::incidence::Stars::new(p.len(), t);
    let mut moved = 0;
    for (v, q) in far {
        let ok = stars.of(v as usize).iter().all(|&k| {
            let x = t[k as usize].map(|i| if i == v { q } else { p[i as usize] });
            crate::volume::quality::volume(x[0], x[1], x[2], x[3]) > 0.0
        });
        if ok {
            p[v as usize] = q;
            moved += 1;
        }
    }
    moved
}

/// Removes tets that bridge over the surface: those owning a boundary face whose centre lies
/// more than `tolerance` from the surface while their own centroid is no deeper than that.
/// A tet with a node that must stay inside (`inner`: with a fixed surface, a free node)
/// stays: carving it would put that node in the boundary, off the surface.
/// Returns how many went.
pub fn carve_bridges(level_set: &LevelSet, p: &[P3], t: &mut Vec<[u32; 4]>, tolerance: f64, inner: &(dyn Fn(u32) -> bool + Sync)) -> usize {
    let centre = |idx: &[u32]| [0, 1, 2].map(|k| idx.iter().map(|&i| p[i as usize][k]).sum::<f64>() / idx.len() as f64);
    // The boundary faces (each's centre from its nodes in sorted order) and whether they lie
    // within the tolerance (a search bounded by it), in parallel.
    let once: Vec<([u32; 3], u32)> = crate::volume::boundary::faces::boundary_faces_and_tets(p, t)
        .into_iter()
        .map(|(mut f, j)| {
            f.sort_unstable();
            (f, j)
        })
        .collect();
    let mut gone: Vec<usize> = {
        use rayon::prelude::*;
        once.par_iter()
            .filter(|(f, _)| !level_set.is_within(centre(&f[..]), tolerance))
            .map(|&(_, j)| j as usize)
            .filter(|&k| !t[k].iter().any(|&i| inner(i)) && level_set.distance(centre(&t[k])) > -tolerance)
            .collect()
    };
    gone.sort_unstable();
    gone.dedup();
    for &k in gone.iter().rev() {
        t.swap_remove(k);
    }
    gone.len()
}

/// Where the boundary of `t` still has an edge with other than two faces round it, the
/// kept tet at that edge that owns a boundary face and lies shallowest goes; repeated up to
/// `rounds` times. Returns how many went.
pub fn trim_bad_edges(level_set: &LevelSet, p: &[P3], t: &mut Vec<[u32; 4]>, rounds: usize) -> usize {
    let mut gone_total = 0;
    for _ in 0..rounds {
        let all = vec![true; t.len()];
        let bad: HashSet<(u32, u32)> = bad_boundary_edges(p, t, &all, None).into_iter().collect();
        if bad.is_empty() {
            break;
        }
        let mut faces: HashMap<[u32; 3], u32> = HashMap::default();
        for tet in t.iter() {
            for f in sorted_faces(tet) {
                *faces.entry(f).or_insert(0) += 1;
            }
        }
        let centroid = |tet: &[u32; 4]| [0, 1, 2].map(|k| tet.iter().map(|&i| p[i as usize][k]).sum::<f64>() / 4.0);
        let mut pick: HashMap<(u32, u32), (f64, usize)> = HashMap::default();
        for (k, tet) in t.iter().enumerate() {
            if !sorted_faces(tet).iter().any(|f| faces[f] == 1) {
                continue;
            }
            for a in 0..4 {
                for b in a + 1..4 {
                    let e = (tet[a].min(tet[b]), tet[a].max(tet[b]));
                    if bad.contains(&e) {
                        let d = level_set.distance(centroid(tet));
                        let entry = pick.entry(e).or_insert((f64::NEG_INFINITY, usize::MAX));
                        if d > entry.0 {
                            *entry = (d, k);
                        }
                    }
                }
            }
        }
        let mut gone: Vec<usize> = pick.into_values().map(|(_, k)| k).filter(|&k| k != usize::MAX).collect();
        gone.sort_unstable();
        gone.dedup();
        if gone.is_empty() {
            break;
        }
        for &k in gone.iter().rev() {
            t.swap_remove(k);
        }
        gone_total += gone.len();
    }
    gone_total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tet_bridging_a_notch_is_carved_unless_a_node_must_stay_inside() {
        // An L-shaped prism (the notch x, y > 1 cut from a 2×2×1 box) and one tet over the
        // notch: three corners on its walls, the fourth inside by the corner (node 3).
        let l = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]];
        let mut v: Vec<P3> = l.iter().map(|&[x, y]| [x, y, 0.0]).collect();
        v.extend(l.iter().map(|&[x, y]| [x, y, 1.0]));
        // The L as four triangles (fans from its reflex corner 3), bottom and top.
        let fan = [[3, 0, 1], [3, 1, 2], [3, 4, 5], [3, 5, 0]];
        let mut f: Vec<[u32; 3]> = fan.iter().map(|&[a, b, c]| [a, c, b]).collect();
        f.extend(fan.iter().map(|&[a, b, c]| [a + 6, b + 6, c + 6]));
        for i in 0..6u32 {
            let j = (i + 1) % 6;
            f.push([i, j, j + 6]);
            f.push([i, j + 6, i + 6]);
        }
        if crate::geometry::orient::signed_volume(&v, &f) < 0.0 {
            f.iter_mut().for_each(|x| x.swap(1, 2));
        }
        let level_set = LevelSet::new(&v, &f).expect("a closed L");
        let p: Vec<P3> = vec![[1.6, 1.0, 0.5], [1.0, 1.6, 0.5], [1.6, 1.0, 0.9], [0.9, 0.9, 0.6]];
        assert!(level_set.distance([1.4, 1.2, 0.63]) > 0.15, "the face's centre is in the notch");
        let bridge = crate::volume::quality::positively(&p, [0, 1, 2, 3]);
        let mut t = vec![bridge];
        assert_eq!(carve_bridges(&level_set, &p, &mut t, 0.05, &|i| i == 3), 0);
        assert_eq!(t, vec![bridge]);
        assert_eq!(carve_bridges(&level_set, &p, &mut t, 0.05, &|_| false), 1);
        assert!(t.is_empty());
    }

    #[test]
    fn the_bad_edges_from_the_neighbours_are_those_a_sort_of_the_faces_finds() {
        let mut next = crate::testing::uniform(3);
        let p: Vec<P3> = (0..2000).map(|_| [next(), next(), next()]).collect();
        let mut sides = crate::volume::spring::TetSides::default();
        let (t, neighbours) = sides.delaunay_tets(&p).expect("a triangulation");
        // A ragged inside (a ball with random tets flipped near its edge) has bad edges.
        let inside: Vec<bool> = t
            .iter()
            .map(|x| {
                let c = [0, 1, 2].map(|k| x.iter().map(|&i| p[i as usize][k]).sum::<f64>() / 4.0);
                let r = ((c[0] - 0.5).powi(2) + (c[1] - 0.5).powi(2) + (c[2] - 0.5).powi(2)).sqrt();
                r < 0.3 + 0.05 * next()
            })
            .collect();
        // The edges of the faces a sort of all the inside tets' faces finds once.
        let kept: Vec<[u32; 4]> = t.iter().zip(&inside).filter(|(_, &k)| k).map(|(x, _)| *x).collect();
        let faces = keyed(&kept, sorted_faces);
        let mut edges: Vec<(u32, u32)> = crate::volume::incidence::groups(&faces)
            .filter(|g| g.len() == 1)
            .flat_map(|g| {
                let f = g[0].0;
                [(f[0], f[1]), (f[0], f[2]), (f[1], f[2])]
            })
            .collect();
        edges.sort_unstable();
        let want: Vec<(u32, u32)> = edges.chunk_by(|a, b| a == b).filter(|g| g.len() != 2).map(|g| g[0]).collect();
        assert!(!want.is_empty(), "a ragged boundary has bad edges");
        assert_eq!(bad_boundary_edges(&p, &t, &inside, Some(&neighbours)), want, "from the neighbours");
        assert_eq!(bad_boundary_edges(&p, &t, &inside, None), want, "from the stars");
        let all = vec![true; t.len()];
        assert!(bad_boundary_edges(&p, &t, &all, Some(&neighbours)).is_empty(), "the hull is a closed manifold");
    }
}
