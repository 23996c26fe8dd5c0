//! The boundary of a manifold triangle surface as ordered loops of vertices, each running
//! the way its triangles' edges run.

use crate::hash::HashMap;

use crate::geometry::vec3::{norm, sub, P3};

/// Ordered boundary loops of `f`; at a vertex where two loops touch, each leaves by its own
/// edge. Longest loop (by length) first.
pub fn boundary_loops(v: &[P3], f: &[[u32; 3]]) -> Vec<Vec<u32>> {
    // A directed edge is open when no triangle runs it the other way.
    let mut next: HashMap<u32, Vec<u32>> = HashMap::default();
    let mut starts: Vec<(u32, u32)> = Vec::new();
    for run in crate::geometry::topology::sorted_sides(f).chunk_by(|x, y| x.0 == y.0) {
        let directed = |&(_, s): &(u64, u32)| {
            let t = f[(s / 3) as usize];
            let k = (s % 3) as usize;
            (t[k], t[(k + 1) % 3])
        };
        // Most edges: two triangles running them opposite ways.
        if let [x, y] = run {
            if directed(x) == (directed(y).1, directed(y).0) {
                continue;
            }
        }
        let (forward, backward) = run.iter().map(directed).partition::<Vec<_>, _>(|(a, b)| a < b);
        for (one, other) in [(&forward, &backward), (&backward, &forward)] {
            if let (Some(&(a, b)), true) = (one.first(), other.is_empty()) {
                next.entry(a).or_default().push(b);
                starts.push((a, b));
            }
        }
    }
    starts.sort_unstable();
    for list in next.values_mut() {
        list.sort_unstable();
    }
    let mut loops = Vec::new();
    for (a0, _) in starts {
        while next.get(&a0).is_some_and(|l| !l.is_empty()) {
            let mut l = vec![a0];
            let mut a = a0;
            loop {
                let Some(b) = next.get_mut(&a).and_then(|list| list.pop()) else { break };
                if b == a0 {
                    break;
                }
                l.push(b);
                a = b;
            }
            loops.push(l);
        }
    }
    loops.sort_by(|x, y| loop_length(v, y).total_cmp(&loop_length(v, x)).then(x.cmp(y)));
    loops
}

/// Perimeter of the closed loop `l` of vertices of `v`.
pub fn loop_length(v: &[P3], l: &[u32]) -> f64 {
    (0..l.len()).map(|k| norm(sub(v[l[k] as usize], v[l[(k + 1) % l.len()] as usize]))).sum()
}

/// Centre (mean of the vertices) and radius (largest distance from it) of a loop.
pub fn loop_extent(v: &[P3], l: &[u32]) -> (P3, f64) {
    let n = l.len().max(1) as f64;
    let c = [0, 1, 2].map(|k| l.iter().map(|&i| v[i as usize][k]).sum::<f64>() / n);
    let r = l.iter().map(|&i| norm(sub(v[i as usize], c))).fold(0.0, f64::max);
    (c, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_of_two_triangles_has_one_loop_of_four() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let f = vec![[0, 1, 2], [0, 2, 3]];
        let loops = boundary_loops(&v, &f);
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 4);
        assert!((loop_length(&v, &loops[0]) - 4.0).abs() < 1e-12);
        // Runs the way the triangles do: 0 -> 1 -> 2 -> 3.
        let i = loops[0].iter().position(|&x| x == 0).unwrap();
        assert_eq!(loops[0][(i + 1) % 4], 1);
    }
}
