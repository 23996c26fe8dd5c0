//! Target edge length h(x): h under the electrodes and along sharp creases, growing with a
//! limited gradient to ratio·h away from them (the paper's 1:3); uniform h when there is
//! nothing to refine. Tabulated on a grid once, so a lookup is a trilinear interpolation.

use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

use rayon::prelude::*;

use crate::geometry::vec3::P3;

/// The default growth of h per unit distance from a refined place. On phantom seeds 1-3
/// (with the spring's step 0.2 and the volume's 0.8 of the surface's edges next to it):
/// mean radius ratio 0.897, 0.898, 0.896 at 0.3; 0.902, 0.901, 0.902 at 0.25 (15-16 % more
/// tets). Earlier, at 0.2: 30 % more nodes than at 0.3.
pub const GRADIENT: f64 = 0.25;

#[derive(Debug, Clone, PartialEq)]
pub struct Sizing {
    pub h: f64,
    pub ratio: f64,
    /// Growth of h per unit distance from a refined place.
    pub gradient: f64,
    /// Places that want a finer size: centre, radius within which the size holds, and the
    /// size there (electrodes and creases want h; curved places what their curvature asks).
    pub sources: Vec<(P3, f64, f64)>,
    grid: Option<Grid>,
}

#[derive(Debug, Clone, PartialEq)]
struct Grid {
    lo: P3,
    step: f64,
    n: [usize; 3],
    /// Bricks along each axis.
    bricks: [usize; 3],
    /// In single precision: 7 digits are more than a target length needs, and at fine h the
    /// table is large (6.5M cells at h = 0.97 on the phantom: 26 MB instead of 52).
    /// Stored brick by brick (see `BRICK`), each brick's cells in x-fastest order.
    values: Vec<f32>,
}

/// Cells along a brick's edge. A lookup reads 8 cells; in rows of the whole table they lay
/// in four cache lines on two pages, and were a twentieth of the mesher's time waiting on
/// memory. In bricks of 8³ cells (2 KB), lookups near each other (the nodes come along a
/// Hilbert curve) read the same lines and pages.
const BRICK: usize = 8;

impl Grid {
    /// Axis m's part of a cell's place in `values`, for the cell's index c along that axis
    /// (the place is the sum of the three axes' parts).
    fn parts(&self, m: usize, c: usize) -> usize {
        let (brick, within) = (c / BRICK, c % BRICK);
        match m {
            0 => brick * BRICK.pow(3) + within,
            1 => (brick * self.bricks[0] * BRICK.pow(2) + within) * BRICK,
            _ => (brick * self.bricks[0] * self.bricks[1] * BRICK + within) * BRICK.pow(2),
        }
    }

    #[cfg(test)]
    fn cell(&self, c: [usize; 3]) -> f32 {
        self.values[self.parts(0, c[0]) + self.parts(1, c[1]) + self.parts(2, c[2])]
    }

    /// The grid of `n` cells whose values come in rows (x fastest, then y, then z).
    fn from_rows(lo: P3, step: f64, n: [usize; 3], rows: &[f32]) -> Grid {
        let bricks = n.map(|x| x.div_ceil(BRICK));
        let mut values = vec![0.0f32; bricks.iter().product::<usize>() * BRICK.pow(3)];
        values.par_chunks_mut(BRICK.pow(3)).enumerate().for_each(|(b, cells)| {
            let corner = [b % bricks[0], (b / bricks[0]) % bricks[1], b / (bricks[0] * bricks[1])].map(|x| x * BRICK);
            for (w, v) in cells.iter_mut().enumerate() {
                let c = [corner[0] + w % BRICK, corner[1] + (w / BRICK) % BRICK, corner[2] + w / BRICK.pow(2)];
                if c.iter().zip(&n).all(|(x, n)| x < n) {
                    *v = rows[(c[2] * n[1] + c[1]) * n[0] + c[0]];
                }
            }
        });
        Grid { lo, step, n, bricks, values }
    }
}

/// The table's cells along each axis for h over `bbox` (spacing h/2, two cells of margin).
fn table_cells(h: f64, bbox: (P3, P3)) -> [usize; 3] {
    std::array::from_fn(|k| ((bbox.1[k] - bbox.0[k]) / (0.5 * h)).ceil() as usize + 5)
}

impl Sizing {
    /// Sizing refined to h round `sources` (centre, radius), growing by `GRADIENT`.
    pub fn new(h: f64, ratio: f64, sources: Vec<(P3, f64)>) -> Sizing {
        Sizing { h, ratio: ratio.max(1.0), gradient: GRADIENT, sources: sources.into_iter().map(|(c, r)| (c, r, h)).collect(), grid: None }
    }

    /// The same sizing growing by `gradient` per unit length instead.
    pub fn with_gradient(mut self, gradient: f64) -> Sizing {
        self.gradient = gradient;
        self
    }

    /// Adds places that want size `size` (at least h/4: a tight curve such as the nipple's
    /// tip may need less than h to stay within 0.1 h of the surface) within `radius` of `centre`.
    pub fn with_sources(mut self, more: impl IntoIterator<Item = (P3, f64, f64)>) -> Sizing {
        let floor = self.h / 4.0;
        self.sources.extend(more.into_iter().map(|(c, r, s)| (c, r, s.max(floor))));
        self
    }

    /// The bytes that `tabulated` takes for this h over `bbox` (at most: none without sources).
    pub fn table_bytes(h: f64, bbox: (P3, P3)) -> f64 {
        4.0 * table_cells(h, bbox).iter().map(|&n| n as f64).product::<f64>()
    }

    /// Tabulates h over `bbox` on a grid of spacing h/2 (exact lookups remain available via
    /// `direct`): each source sets the cells it covers, then forward and backward chamfer
    /// sweeps spread the limited growth, so the cost is the grid's size whatever the number
    /// of sources (the fixed surface gives one per vertex).
    pub fn tabulated(mut self, bbox: (P3, P3)) -> Sizing {
        if self.sources.is_empty() || self.ratio == 1.0 && self.sources.iter().all(|s| s.2 >= self.h) {
            return self;
        }
        let step = 0.5 * self.h;
        let lo = bbox.0.map(|x| x - 2.0 * step);
        let n = table_cells(self.h, bbox);
        let idx = |i: usize, j: usize, k: usize| (k * n[1] + j) * n[0] + i;
        // The cells as bits of non-negative f32s, whose order is the numbers' order: the
        // sources are stamped in parallel (a minimum, whatever the order) and the sweeps'
        // rows of one wavefront written at once, with the same results as in turn.
        let coarse = ((self.ratio * self.h) as f32).to_bits();
        let values: Vec<AtomicU32> = (0..n[0] * n[1] * n[2]).into_par_iter().map(|_| AtomicU32::new(coarse)).collect();
        let at = |c: [usize; 3]| [0, 1, 2].map(|k| lo[k] + c[k] as f64 * step);
        self.sources.par_iter().for_each(|&(c, r, size)| {
            let reach = ((r / step).ceil() as i64) + 1;
            let g = [0, 1, 2].map(|k| ((c[k] - lo[k]) / step).round() as i64);
            for dk in -reach..=reach {
                for dj in -reach..=reach {
                    for di in -reach..=reach {
                        let q = [g[0] + di, g[1] + dj, g[2] + dk];
                        if (0..3).any(|k| q[k] < 0 || q[k] >= n[k] as i64) {
                            continue;
                        }
                        let q = q.map(|x| x as usize);
                        let x = at(q);
                        let d = ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt();
                        let v = size + self.gradient * (d - r).max(0.0);
                        values[idx(q[0], q[1], q[2])].fetch_min((v as f32).to_bits(), Relaxed);
                    }
                }
            }
        });
        let get = |c: usize| f32::from_bits(values[c].load(Relaxed)) as f64;
        // Chamfer sweeps over the 13 neighbours before (and after) each cell.
        let mut before = Vec::new();
        for dk in -1i64..=1 {
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    if (dk, dj, di) < (0, 0, 0) {
                        before.push(([di, dj, dk], self.gradient * step * ((di * di + dj * dj + dk * dk) as f64).sqrt()));
                    }
                }
            }
        }
        // Away from the grid's faces every neighbour exists: a fixed offset in the table.
        let offsets: Vec<(i64, f64)> = before.iter().map(|&(d, cost)| ((d[2] * n[1] as i64 + d[1]) * n[0] as i64 + d[0], cost)).collect();
        let inner = |m: usize, x: usize| x >= 1 && x + 1 < n[m];
        // The last neighbour is the cell before in the same row; the others lie on earlier rows.
        let (&(row_offset, row_cost), earlier_offsets) = offsets.split_last().expect("13 neighbours");
        assert_eq!(row_offset, -1, "the chamfer's neighbours end with the row's");
        // Forward in table order, then backward. A row (j, k) reads, besides its own
        // cells before, rows (j ∓ 1, k) and (j − 1..j + 1, k ∓ 1): all on earlier
        // wavefronts j + 2k (counted from the sweep's start), so each wavefront's rows go
        // in parallel.
        for pass in 0..2 {
            let sign = if pass == 0 { 1 } else { -1 };
            for front in 0..n[1] + 2 * n[2] - 2 {
                let rows = (front.saturating_sub(n[1] - 1)).div_ceil(2)..=(front / 2).min(n[2] - 1);
                rows.into_par_iter().for_each(|k| {
                    let j = front - 2 * k;
                    let (j, k) = if pass == 0 { (j, k) } else { (n[1] - 1 - j, n[2] - 1 - k) };
                    // The cell before in this row, as just written.
                    let mut last = f64::INFINITY;
                    for i in 0..n[0] {
                        let i = if pass == 0 { i } else { n[0] - 1 - i };
                        let c = idx(i, j, k);
                        let mut v = get(c);
                        if inner(0, i) && inner(1, j) && inner(2, k) {
                            // The twelve neighbours on earlier rows, the least found by
                            // pairs (a minimum is exact, so the order leaves the value as
                            // it is, and the pairs need not wait on each other), then the
                            // cell before in this row.
                            let earlier: [f64; 12] = std::array::from_fn(|m| get((c as i64 + sign * earlier_offsets[m].0) as usize) + earlier_offsets[m].1);
                            let pairs: [f64; 6] = std::array::from_fn(|m| least(earlier[m], earlier[m + 6]));
                            let fours: [f64; 3] = std::array::from_fn(|m| least(pairs[m], pairs[m + 3]));
                            v = least(least(v, least(least(fours[0], fours[1]), fours[2])), last + row_cost);
                        } else {
                            let (i, j, k) = (i as i64, j as i64, k as i64);
                            for &(d, cost) in &before {
                                let q = [i + sign * d[0], j + sign * d[1], k + sign * d[2]];
                                if (0..3).all(|m| q[m] >= 0 && q[m] < n[m] as i64) {
                                    v = v.min(get(idx(q[0] as usize, q[1] as usize, q[2] as usize)) + cost);
                                }
                            }
                        }
                        values[c].store((v as f32).to_bits(), Relaxed);
                        last = v as f32 as f64;
                    }
                });
            }
        }
        // In place (the same size and alignment): no second table at the peak.
        let values: Vec<f32> = values.into_iter().map(|x| f32::from_bits(x.into_inner())).collect();
        self.grid = Some(Grid::from_rows(lo, step, n, &values));
        self
    }

    /// h(x) from the sources themselves.
    pub fn direct(&self, x: P3) -> f64 {
        if self.sources.is_empty() {
            return self.h;
        }
        self.sources
            .iter()
            .map(|(c, r, size)| size + self.gradient * (((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt() - r).max(0.0))
            .fold(self.ratio * self.h, f64::min)
    }

    pub fn at(&self, x: P3) -> f64 {
        let Some(g) = &self.grid else { return self.direct(x) };
        let f: [f64; 3] = std::array::from_fn(|k| ((x[k] - g.lo[k]) / g.step).clamp(0.0, (g.n[k] - 2) as f64));
        let i: [usize; 3] = f.map(|v| v as usize);
        let i = [i[0].min(g.n[0] - 2), i[1].min(g.n[1] - 2), i[2].min(g.n[2] - 2)];
        let t: [f64; 3] = std::array::from_fn(|k| f[k] - i[k] as f64);
        let part: [[usize; 2]; 3] = std::array::from_fn(|m| [g.parts(m, i[m]), g.parts(m, i[m] + 1)]);
        let at = |a: usize, b: usize, c: usize| g.values[part[0][a] + part[1][b] + part[2][c]] as f64;
        let mut v = 0.0;
        for (a, wa) in [(0, 1.0 - t[0]), (1, t[0])] {
            for (b, wb) in [(0, 1.0 - t[1]), (1, t[1])] {
                for (c, wc) in [(0, 1.0 - t[2]), (1, t[2])] {
                    v += wa * wb * wc * at(a, b, c);
                }
            }
        }
        v
    }

    /// The smallest and largest target lengths.
    pub fn range(&self) -> (f64, f64) {
        if self.sources.is_empty() {
            (self.h, self.h)
        } else {
            (self.h, self.ratio * self.h)
        }
    }
}

/// The lesser of two sizes (never NaN: a plain comparison, without `f64::min`'s care for NaN).
fn least(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's chamfer sweeps done in turn, cell after cell, from the cells as the
    /// sources stamp them (`stamped`).
    fn swept_in_turn(stamped: &[f32], n: [usize; 3], cost: f64) -> Vec<f32> {
        let mut v = stamped.to_vec();
        let idx = |i: i64, j: i64, k: i64| (k as usize * n[1] + j as usize) * n[0] + i as usize;
        let cells: Vec<[i64; 3]> = (0..n[2] as i64).flat_map(|k| (0..n[1] as i64).flat_map(move |j| (0..n[0] as i64).map(move |i| [i, j, k]))).collect();
        for pass in 0..2 {
            let order: Vec<&[i64; 3]> = if pass == 0 { cells.iter().collect() } else { cells.iter().rev().collect() };
            let sign = if pass == 0 { 1 } else { -1 };
            for &[i, j, k] in order {
                let mut x = v[idx(i, j, k)] as f64;
                for d in (-1i64..=1).flat_map(|dk| (-1i64..=1).flat_map(move |dj| (-1i64..=1).map(move |di| [di, dj, dk]))) {
                    if (d[2], d[1], d[0]) >= (0, 0, 0) {
                        continue;
                    }
                    let q = [i + sign * d[0], j + sign * d[1], k + sign * d[2]];
                    if (0..3).all(|m| q[m] >= 0 && q[m] < n[m] as i64) {
                        x = x.min(v[idx(q[0], q[1], q[2])] as f64 + cost * ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt());
                    }
                }
                v[idx(i, j, k)] = x as f32;
            }
        }
        v
    }

    #[test]
    fn the_wavefront_sweeps_give_the_table_that_sweeping_cell_after_cell_gives() {
        // Sources of several sizes and radii, two of them by the box's faces.
        let sources = vec![
            ([1.0, 2.0, 3.0], 0.5, 1.0),
            ([-7.0, 4.0, -2.0], 2.0, 1.5),
            ([9.5, 9.5, 5.5], 0.0, 0.8),
            ([9.0, -9.5, -9.5], 0.5, 0.9),
            ([-9.8, 0.0, 0.0], 1.0, 1.2),
        ];
        let sizing = Sizing::new(1.0, 3.0, Vec::new()).with_gradient(0.3).with_sources(sources.clone());
        let table = sizing.clone().tabulated(([-10.0; 3], [10.0, 10.0, 6.0]));
        let g = table.grid.as_ref().expect("tabulated");
        // The table in rows, as `swept_in_turn` takes it.
        let rows: Vec<f32> = (0..g.n[2]).flat_map(|k| (0..g.n[1]).flat_map(move |j| (0..g.n[0]).map(move |i| g.cell([i, j, k])))).collect();
        // The cells as the sources alone set them.
        let mut stamped = vec![3.0f32; rows.len()];
        for (c, v) in stamped.iter_mut().enumerate() {
            let (i, j, k) = (c % g.n[0], (c / g.n[0]) % g.n[1], c / (g.n[0] * g.n[1]));
            let x = [i, j, k].iter().zip(g.lo).map(|(&m, lo)| lo + m as f64 * g.step).collect::<Vec<_>>();
            for &(s, r, size) in &sources {
                let reach = ((r / g.step).ceil() as i64) + 1;
                let at = [0, 1, 2].map(|m| ((s[m] - g.lo[m]) / g.step).round() as i64);
                if [i, j, k].iter().zip(at).all(|(&m, a)| (m as i64 - a).abs() <= reach) {
                    let d = ((x[0] - s[0]).powi(2) + (x[1] - s[1]).powi(2) + (x[2] - s[2]).powi(2)).sqrt();
                    *v = v.min((size + 0.3 * (d - r).max(0.0)) as f32);
                }
            }
        }
        let want = swept_in_turn(&stamped, g.n, 0.3 * g.step);
        assert!(rows.iter().zip(&stamped).any(|(a, b)| a < b), "the sweeps spread the sources");
        let differ = rows.iter().zip(&want).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
        assert_eq!(differ, 0, "{differ} of {} cells differ", want.len());
    }

    #[test]
    fn grows_from_the_sources_and_the_table_agrees() {
        let s = Sizing::new(2.0, 3.0, vec![([0.0; 3], 5.0)]).with_gradient(0.3);
        assert_eq!(s.direct([3.0, 0.0, 0.0]), 2.0);
        assert!((s.direct([15.0, 0.0, 0.0]) - 5.0).abs() < 1e-12);
        assert_eq!(s.direct([100.0, 0.0, 0.0]), 6.0);
        // A gentler growth reaches the coarse size farther out.
        let gentle = s.clone().with_gradient(0.1);
        assert!((gentle.direct([15.0, 0.0, 0.0]) - 3.0).abs() < 1e-12);
        assert!((gentle.direct([45.0, 0.0, 0.0]) - 6.0).abs() < 1e-12);
        let t = s.clone().tabulated(([-50.0; 3], [50.0; 3]));
        for x in [[1.0, 2.0, 3.0], [12.3, -4.0, 7.7], [40.0, 40.0, -40.0]] {
            assert!((t.at(x) - s.direct(x)).abs() < 0.3 * 2.0, "{x:?}: {} vs {}", t.at(x), s.direct(x));
        }
    }
}
