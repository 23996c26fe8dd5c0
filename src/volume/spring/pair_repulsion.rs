//! Repulsion between nearby nodes without a triangulation, for the spring's first
//! iterations: each node is pushed by every node nearer than a rest length L0 =
//! `rest` · (h_i + h_j)/2, F = L0 − L along the pair (the spring's force law). The nodes
//! are sorted into columns of cells (a counting sort), and each node looks through the
//! cells within `rest` · h_i of it: a node finer than its neighbour misses it when their
//! distance lies between that and their mean L0 (the neighbour still feels it).

use rayon::prelude::*;

use crate::geometry::vec3::{sq, sub};

use crate::geometry::vec3::P3;

/// The columns' side, as a share of the rest length at the median h, and how many cells
/// each column's side is split into along z. A node reads the runs of nodes of the columns
/// within its reach (3 × 3 at the median h), each from the cell of its z − reach to that of
/// its z + reach: few, long runs. At the paper's size the pairs' 45 iterations took 0.47 s
/// this way (0.46-0.49 for columns 1.5-3 rest lengths wide, split 4-12 times; 0.60-0.67 for
/// columns one rest length wide), against 0.86 s with cubic cells of 0.7 rest lengths, 5³
/// of them read per node.
const COLUMN_SHARE: f64 = 2.0;
const Z_SPLIT: f64 = 8.0;

/// The net force on each node from `from` on (the earlier ones get none: they are fixed),
/// from every node not marked `out` (gone from the domain, to be dropped). Each node sums
/// its pairs in the grid's order: the same whatever the threads.
pub fn pair_forces(p: &[P3], node_h: &[f64], out: &[bool], rest: f64, from: usize) -> Vec<P3> {
    let Some((lo, hi)) = crate::mesh::bounding_box(p) else { return Vec::new() };
    let n = p.len();
    let mut hs = node_h.to_vec();
    let mid = n / 2;
    let wide = COLUMN_SHARE * rest * *hs.select_nth_unstable_by(mid, f64::total_cmp).1;
    let cell = [wide, wide, wide / Z_SPLIT];
    let dims: [usize; 3] = std::array::from_fn(|k| ((hi[k] - lo[k]) / cell[k]).floor() as usize + 1);
    let coordinate = |v: f64, k: usize| (((v - lo[k]) / cell[k]).max(0.0) as usize).min(dims[k] - 1);
    let cell_of = |x: &P3| -> [usize; 3] { std::array::from_fn(|k| coordinate(x[k], k)) };
    // z runs fastest: a column of cells is one run of the sorted nodes.
    let index = |c: [usize; 3]| (c[0] * dims[1] + c[1]) * dims[2] + c[2];
    let cells: Vec<u32> = p.par_iter().map(|x| index(cell_of(x)) as u32).collect();
    // The nodes out of the domain stay out of the grid.
    let mut start = vec![0u32; dims.iter().product::<usize>() + 1];
    let inside = || cells.iter().enumerate().filter(|&(i, _)| !out[i]);
    for (_, &c) in inside() {
        start[c as usize + 1] += 1;
    }
    for i in 0..start.len() - 1 {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut sorted = vec![([0.0; 3], 0.0); *start.last().expect("one cell at least") as usize];
    for (i, &c) in inside() {
        sorted[fill[c as usize] as usize] = (p[i], node_h[i]);
        fill[c as usize] += 1;
    }
    (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            if i < from {
                return [0.0; 3];
            }
            let (x, h) = (p[i], node_h[i]);
            let reach = rest * h;
            let within = reach * reach;
            // The cells that x ± reach covers (the map to cells is monotone, so no node
            // within reach lies outside them).
            let span = |k: usize| (coordinate(x[k] - reach, k), coordinate(x[k] + reach, k));
            let ((a0, a1), (b0, b1), (z0, z1)) = (span(0), span(1), span(2));
            // How far x lies across from a column's slab along x or y (0 within it, less a
            // hair for rounding): a column wholly out of reach is passed over.
            let gap = |k: usize, c: usize| ((lo[k] + c as f64 * cell[k] - x[k]).max(x[k] - lo[k] - (c + 1) as f64 * cell[k]) * (1.0 - 1e-9)).max(0.0).powi(2);
            let mut f = [0.0; 3];
            for a in a0..=a1 {
                let ga = gap(0, a);
                for b in b0..=b1 {
                    if ga + gap(1, b) > within {
                        continue;
                    }
                    let run = start[index([a, b, z0])] as usize..start[index([a, b, z1]) + 1] as usize;
                    for &(y, hy) in &sorted[run] {
                        let d = sub(x, y);
                        let l2 = sq(d);
                        let l0 = 0.5 * (h + hy) * rest;
                        if l2 < l0 * l0 && l2 <= within {
                            crate::volume::spring::force::push(&mut f, d, l2.sqrt(), l0);
                        }
                    }
                }
            }
            f
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Graded random points: h grows from 0.05 to 0.15 across the unit cube.
    fn graded(n: usize) -> (Vec<P3>, Vec<f64>) {
        let mut next = crate::testing::uniform(12345);
        let p: Vec<P3> = (0..n).map(|_| [next(), next(), next()]).collect();
        let h = p.iter().map(|x| 0.05 + 0.1 * x[0]).collect();
        (p, h)
    }

    #[test]
    fn the_grid_finds_every_pair_a_search_of_all_pairs_finds() {
        let (p, h) = graded(3000);
        let rest = 1.25;
        // Every seventh node is out of the domain: it pushes no node.
        let out: Vec<bool> = (0..p.len()).map(|i| i % 7 == 3).collect();
        let got = pair_forces(&p, &h, &out, rest, 10);
        for i in 0..p.len() {
            let mut want = [0.0; 3];
            if i >= 10 {
                for j in (0..p.len()).filter(|&j| !out[j]) {
                    let d = sub(p[i], p[j]);
                    let l = sq(d).sqrt();
                    let l0 = 0.5 * (h[i] + h[j]) * rest;
                    // The pairs a node looks for: within its own rest · h.
                    if l < l0 && l > 0.0 && l <= rest * h[i] {
                        (0..3).for_each(|k| want[k] += (l0 - l) / l * d[k]);
                    }
                }
            }
            for k in 0..3 {
                assert!((got[i][k] - want[k]).abs() <= 1e-12 * (1.0 + want[k].abs()), "node {i}: {:?} against {want:?}", got[i]);
            }
        }
        assert!(got.iter().skip(10).filter(|f| sq(**f) > 0.0).count() > 2500, "most nodes have a neighbour that close");
    }

    #[test]
    fn two_nodes_nearer_than_the_rest_length_push_each_other_apart_equally() {
        let p = vec![[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [5.0, 5.0, 5.0]];
        let f = pair_forces(&p, &[0.1, 0.1, 0.1], &[false; 3], 1.25, 0);
        assert!((f[0][0] + 0.025).abs() < 1e-12 && (f[1][0] - 0.025).abs() < 1e-12, "{f:?}");
        assert_eq!(f[2], [0.0; 3]);
    }
}
