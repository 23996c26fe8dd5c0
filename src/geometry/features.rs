//! Sharp feature lines of a surface (such as the rim where a cap meets the skin): edges
//! whose two faces meet at more than a given angle, and points along them at a spacing.

use crate::hash::HashMap;

use crate::geometry::vec3::P3;

fn normal(v: &[P3], t: [u32; 3]) -> P3 {
    let [a, b, c] = t.map(|i| v[i as usize]);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
    n.map(|x| x / l)
}

/// Edges `(a, b)` where the faces' normals differ by more than `angle` degrees.
pub fn sharp_edges(v: &[P3], f: &[[u32; 3]], angle: f64) -> Vec<(u32, u32)> {
    let mut faces: HashMap<(u32, u32), Vec<usize>> = HashMap::default();
    for (i, t) in f.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            faces.entry((a.min(b), a.max(b))).or_default().push(i);
        }
    }
    let cos = angle.to_radians().cos();
    let mut out: Vec<(u32, u32)> = faces
        .into_iter()
        .filter(|(_, fs)| {
            fs.len() == 2 && {
                let (n1, n2) = (normal(v, f[fs[0]]), normal(v, f[fs[1]]));
                n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2] < cos
            }
        })
        .map(|(e, _)| e)
        .collect();
    out.sort_unstable();
    out
}

/// Points along the `edges` at about `spacing(x)` apart: every edge end that is a corner
/// or lies a spacing from the last point kept, walking each feature polyline. Polylines
/// shorter than three spacings are scan noise, not features, and give no points.
pub fn feature_points(v: &[P3], edges: &[(u32, u32)], spacing: &dyn Fn(P3) -> f64) -> Vec<P3> {
    let mut adj: HashMap<u32, Vec<u32>> = HashMap::default();
    for &(a, b) in edges {
        adj.entry(a).or_default().push(b);
        adj.entry(b).or_default().push(a);
    }
    let mut starts: Vec<u32> = adj.keys().copied().collect();
    // Corners and ends first, so that every polyline starts at one if it has one.
    starts.sort_unstable_by_key(|k| (adj[k].len() == 2, *k));
    let mut used: crate::hash::HashSet<(u32, u32)> = crate::hash::HashSet::default();
    let mut out = Vec::new();
    let dist = |a: P3, b: P3| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    for s in starts {
        for &first in &adj[&s] {
            if used.contains(&(s.min(first), s.max(first))) {
                continue;
            }
            let mut last = v[s as usize];
            let mut line = vec![last];
            let mut length = 0.0;
            let (mut prev, mut cur) = (s, first);
            let mut run = 0.0;
            loop {
                used.insert((prev.min(cur), prev.max(cur)));
                run += dist(v[prev as usize], v[cur as usize]);
                length += dist(v[prev as usize], v[cur as usize]);
                let corner = adj[&cur].len() != 2;
                if corner || run >= spacing(v[cur as usize]) {
                    if dist(v[cur as usize], last) > 0.3 * spacing(last) {
                        line.push(v[cur as usize]);
                        last = v[cur as usize];
                    }
                    run = 0.0;
                }
                if corner {
                    break;
                }
                let next = adj[&cur].iter().copied().find(|&n| n != prev && !used.contains(&(cur.min(n), cur.max(n))));
                match next {
                    Some(n) => {
                        prev = cur;
                        cur = n;
                    }
                    None => break,
                }
            }
            if length >= 3.0 * spacing(v[s as usize]) {
                out.extend(line);
            }
        }
    }
    // Closed loops revisit their start: drop points closer than a third of the spacing.
    let mut kept: Vec<P3> = Vec::with_capacity(out.len());
    for p in out {
        if kept.iter().all(|&q| dist(p, q) > 0.3 * spacing(p)) {
            kept.push(p);
        }
    }
    kept
}

/// The edge length each vertex's neighbourhood asks for: a chord of length L on curvature κ
/// strays L²κ/8 from the surface, so L = √(8·tolerance/κ), with κ ≈ 2δ/s² from the largest
/// distance δ of the vertices within `scale` from their least-squares plane (measured at
/// that scale, so scan noise of less than the tolerance does not count). It is measured at
/// one vertex per cell of a grid of a third of `scale` (the first in the cell), which
/// every vertex in the cell shares: a fine scan has many vertices per cell.
pub fn curvature_sizes(v: &[P3], f: &[[u32; 3]], scale: f64, tolerance: f64) -> Vec<f64> {
    use rayon::prelude::*;
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); v.len()];
    for t in f {
        for k in 0..3 {
            adj[t[k] as usize].push(t[(k + 1) % 3]);
            adj[t[(k + 1) % 3] as usize].push(t[k]);
        }
    }
    let cell = |p: P3| p.map(|x| (x * 3.0 / scale).floor() as i64);
    let mut first: crate::hash::HashMap<[i64; 3], u32> = crate::hash::map_with_capacity(v.len() / 4);
    let rep: Vec<u32> = (0..v.len()).map(|i| if adj[i].is_empty() { i as u32 } else { *first.entry(cell(v[i])).or_insert(i as u32) }).collect();
    let reps: Vec<u32> = (0..v.len() as u32).filter(|&i| rep[i as usize] == i).collect();
    let at_reps: Vec<f64> = reps
        .par_iter()
        .map_init(
            || vec![u32::MAX; v.len()],
            |mark, &i| {
                let i = i as usize;
                if adj[i].is_empty() {
                    return f64::INFINITY;
                }
                let c = v[i];
                let d2 = |p: P3| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
                // (mark[n] == i: n is in this neighbourhood already.)
                let mut near = vec![i as u32];
                mark[i] = i as u32;
                let mut k = 0;
                while k < near.len() && near.len() < 400 {
                    for &n in &adj[near[k] as usize] {
                        if mark[n as usize] != i as u32 && d2(v[n as usize]) <= scale * scale {
                            mark[n as usize] = i as u32;
                            near.push(n);
                        }
                    }
                    k += 1;
                }
                if near.len() < 6 {
                    return f64::INFINITY;
                }
                let g = [0, 1, 2].map(|j| near.iter().map(|&n| v[n as usize][j]).sum::<f64>() / near.len() as f64);
                let mut cov = nalgebra::Matrix3::<f64>::zeros();
                for &n in &near {
                    let d = nalgebra::Vector3::new(v[n as usize][0] - g[0], v[n as usize][1] - g[1], v[n as usize][2] - g[2]);
                    cov += d * d.transpose();
                }
                let eig = nalgebra::SymmetricEigen::new(cov);
                let m = (0..3).min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b])).unwrap_or(0);
                let nrm = eig.eigenvectors.column(m);
                let delta = near
                    .iter()
                    .map(|&n| ((v[n as usize][0] - g[0]) * nrm[0] + (v[n as usize][1] - g[1]) * nrm[1] + (v[n as usize][2] - g[2]) * nrm[2]).abs())
                    .fold(0.0, f64::max);
                if delta <= tolerance {
                    return f64::INFINITY;
                }
                let kappa = 2.0 * delta / (scale * scale);
                (8.0 * tolerance / kappa).sqrt()
            },
        )
        .collect();
    let mut value = vec![f64::INFINITY; v.len()];
    for (&i, &x) in reps.iter().zip(&at_reps) {
        value[i as usize] = x;
    }
    rep.iter().map(|&r| value[r as usize]).collect()
}

/// `curvature_sizes` on each side of the feature `lines` (edges as vertex pairs: the cap's
/// rim, sharp creases) apart, a vertex on a line taking the least of its sides'. A
/// neighbourhood reaching across a crease is far from any plane and read as strong
/// curvature, though the crease is kept as a line and the triangles on each side lie on
/// their own side's surface: on the phantom the rim's skin and cap asked for edges of
/// 0.65-0.7 h, and the cap graded from them to its coarse middle in a few mm.
pub fn curvature_sizes_apart(v: &[P3], f: &[[u32; 3]], lines: &[[u32; 2]], scale: f64, tolerance: f64) -> Vec<f64> {
    let line: crate::hash::HashSet<u64> = lines.iter().map(|&[a, b]| (a.min(b) as u64) << 32 | a.max(b) as u64).collect();
    // Faces joined across the edges that are not on a line.
    let mut sets = crate::geometry::topology::UnionFind::new(f.len());
    for run in crate::geometry::topology::sorted_sides(f).chunk_by(|x, y| x.0 == y.0) {
        if !line.contains(&run[0].0) {
            for x in &run[1..] {
                sets.union((run[0].1 / 3) as usize, (x.1 / 3) as usize);
            }
        }
    }
    let mut sides: std::collections::BTreeMap<usize, Vec<[u32; 3]>> = std::collections::BTreeMap::new();
    for (i, t) in f.iter().enumerate() {
        sides.entry(sets.find(i)).or_default().push(*t);
    }
    if sides.len() == 1 {
        return curvature_sizes(v, f, scale, tolerance);
    }
    let mut least = vec![f64::INFINITY; v.len()];
    for side in sides.values() {
        for (l, s) in least.iter_mut().zip(curvature_sizes(v, side, scale, tolerance)) {
            *l = l.min(s);
        }
    }
    least
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cube of side 40 in 10 × 10 squares a face, two triangles each, outward.
    fn cube() -> (Vec<P3>, Vec<[u32; 3]>) {
        let n = 10;
        let mut index: HashMap<[i64; 3], u32> = HashMap::default();
        let (mut v, mut f) = (Vec::new(), Vec::new());
        let mut at = |g: [i64; 3], v: &mut Vec<P3>| {
            *index.entry(g).or_insert_with(|| {
                v.push(g.map(|c| 4.0 * c as f64));
                (v.len() - 1) as u32
            })
        };
        for axis in 0..3 {
            for side in [0, n] {
                let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
                for i in 0..n {
                    for j in 0..n {
                        let corner = |a: i64, b: i64| {
                            let mut g = [0; 3];
                            (g[axis], g[u], g[w]) = (side, a, b);
                            g
                        };
                        let q = [corner(i, j), corner(i + 1, j), corner(i + 1, j + 1), corner(i, j + 1)].map(|g| at(g, &mut v));
                        // (u, w, axis) is right-handed: counter-clockwise seen from +axis.
                        let (t1, t2) = ([q[0], q[1], q[2]], [q[0], q[2], q[3]]);
                        if side == n {
                            f.extend([t1, t2]);
                        } else {
                            f.extend([[t1[0], t1[2], t1[1]], [t2[0], t2[2], t2[1]]]);
                        }
                    }
                }
            }
        }
        (v, f)
    }

    #[test]
    fn a_cube_asks_for_short_edges_at_its_creases_only_when_read_across_them() {
        let (v, f) = cube();
        assert_eq!(v.len(), 6 * 10 * 10 + 2);
        let lines: Vec<[u32; 2]> = sharp_edges(&v, &f, 60.0).into_iter().map(|(a, b)| [a, b]).collect();
        assert_eq!(lines.len(), 12 * 10);
        // Read across the creases, the vertices next to them look curved.
        let across = curvature_sizes(&v, &f, 6.0, 0.2);
        let short = across.iter().filter(|s| s.is_finite()).count();
        assert!(short > 100, "{short} vertices ask for shorter edges");
        // Each face apart is flat: no vertex asks for anything.
        let apart = curvature_sizes_apart(&v, &f, &lines, 6.0, 0.2);
        assert!(apart.iter().all(|s| s.is_infinite()), "{:?}", apart.iter().filter(|s| s.is_finite()).take(5).collect::<Vec<_>>());
        // Without lines, the same as read across.
        assert_eq!(curvature_sizes_apart(&v, &f, &[], 6.0, 0.2), across);
    }
}
