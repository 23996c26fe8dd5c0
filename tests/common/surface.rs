//! Surface checks written here apart from the crate's (edges counted, pieces joined,
//! volume by the divergence theorem, crossings from Shewchuk's orientation test in the
//! `robust` crate): what the fix and mesh tests hold a surface to.
#![allow(dead_code)]

use std::collections::HashMap;

/// Edges not in exactly two triangles.
pub fn edges_not_in_two(f: &[[u32; 3]]) -> usize {
    let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
    for t in f {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    uses.values().filter(|&&n| n != 2).count()
}

/// Pieces joined by shared vertices (union-find over the triangles' corners).
pub fn pieces(f: &[[u32; 3]]) -> usize {
    let mut parent: HashMap<u32, u32> = HashMap::new();
    fn root(parent: &mut HashMap<u32, u32>, x: u32) -> u32 {
        let mut r = x;
        while let Some(&p) = parent.get(&r).filter(|&&p| p != r) {
            r = p;
        }
        parent.insert(x, r);
        r
    }
    for t in f {
        for &i in t {
            parent.entry(i).or_insert(i);
        }
        let a = root(&mut parent, t[0]);
        for &i in &t[1..] {
            let b = root(&mut parent, i);
            parent.insert(b, a);
        }
    }
    let keys: Vec<u32> = parent.keys().copied().collect();
    let mut roots: Vec<u32> = keys.into_iter().map(|x| root(&mut parent, x)).collect();
    roots.sort();
    roots.dedup();
    roots.len()
}

/// The enclosed volume, Σ a·(b×c)/6 over the triangles: positive for outward faces.
pub fn enclosed_volume(v: &[[f64; 3]], f: &[[u32; 3]]) -> f64 {
    f.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            (a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0
        })
        .sum()
}

fn orient(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> f64 {
    let p = |x: [f64; 3]| robust::Coord3D { x: x[0], y: x[1], z: x[2] };
    robust::orient3d(p(a), p(b), p(c), p(d))
}

/// Whether segment pq passes through the inside of triangle abc (strict signs: touching
/// does not count).
fn segment_crosses(p: [f64; 3], q: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> bool {
    let (sp, sq) = (orient(a, b, c, p), orient(a, b, c, q));
    if sp * sq >= 0.0 {
        return false;
    }
    let s = [orient(p, q, a, b), orient(p, q, b, c), orient(p, q, c, a)];
    s.iter().all(|&x| x > 0.0) || s.iter().all(|&x| x < 0.0)
}

/// Pairs of triangles sharing no vertex where an edge of one passes through the other,
/// found through a grid of cells as large as the longest edge.
pub fn crossing_pairs(v: &[[f64; 3]], f: &[[u32; 3]]) -> usize {
    let longest = f.iter().flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3]))).map(|(a, b)| dist(v[a as usize], v[b as usize])).fold(0.0, f64::max);
    let cell = |x: f64| (x / longest).floor() as i64;
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let boxes: Vec<([i64; 3], [i64; 3])> = f
        .iter()
        .map(|t| {
            let lo = [0, 1, 2].map(|k| cell(t.iter().map(|&i| v[i as usize][k]).fold(f64::INFINITY, f64::min)));
            let hi = [0, 1, 2].map(|k| cell(t.iter().map(|&i| v[i as usize][k]).fold(f64::NEG_INFINITY, f64::max)));
            (lo, hi)
        })
        .collect();
    for (j, (lo, hi)) in boxes.iter().enumerate() {
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    grid.entry([x, y, z]).or_default().push(j);
                }
            }
        }
    }
    let mut pairs = std::collections::HashSet::new();
    for members in grid.values() {
        for (n, &i) in members.iter().enumerate() {
            for &j in &members[n + 1..] {
                let (s, t) = (f[i], f[j]);
                if s.iter().any(|x| t.contains(x)) || pairs.contains(&(i.min(j), i.max(j))) {
                    continue;
                }
                let crosses = |s: [u32; 3], t: [u32; 3]| {
                    let [a, b, c] = t.map(|k| v[k as usize]);
                    (0..3).any(|k| segment_crosses(v[s[k] as usize], v[s[(k + 1) % 3] as usize], a, b, c))
                };
                if crosses(s, t) || crosses(t, s) {
                    pairs.insert((i.min(j), i.max(j)));
                }
            }
        }
    }
    pairs.len()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The distance from `p` to the triangle `abc` (closest point by the Voronoi regions of
/// its corners, edges and face: Ericson, Real-Time Collision Detection, 5.1.5).
pub fn point_triangle_distance(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let sub = |x: [f64; 3], y: [f64; 3]| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let at = |u: f64, v: f64| [a[0] + u * (b[0] - a[0]) + v * (c[0] - a[0]), a[1] + u * (b[1] - a[1]) + v * (c[1] - a[1]), a[2] + u * (b[2] - a[2]) + v * (c[2] - a[2])];
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    let q = if d1 <= 0.0 && d2 <= 0.0 {
        a
    } else {
        let bp = sub(p, b);
        let (d3, d4) = (dot(ab, bp), dot(ac, bp));
        let cp = sub(p, c);
        let (d5, d6) = (dot(ab, cp), dot(ac, cp));
        let vc = d1 * d4 - d3 * d2;
        let vb = d5 * d2 - d1 * d6;
        let va = d3 * d6 - d5 * d4;
        if d3 >= 0.0 && d4 <= d3 {
            b
        } else if d6 >= 0.0 && d5 <= d6 {
            c
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            at(d1 / (d1 - d3), 0.0)
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            at(0.0, d2 / (d2 - d6))
        } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            at(1.0 - w, w)
        } else {
            let denom = 1.0 / (va + vb + vc);
            at(vb * denom, vc * denom)
        }
    };
    let d = sub(p, q);
    dot(d, d).sqrt()
}
