//! The complete electrode model on a red-refined model without factoring it: conjugate
//! gradients preconditioned by a two-grid cycle (damped Jacobi, the coarse model's Cholesky
//! factor through linear interpolation, damped Jacobi). The coarse P1 space lies inside the
//! fine one and its assembled matrix is the Galerkin product, so a few iterations reach the
//! round-off, at a fraction of the time and memory of a factor of the fine system (at the
//! paper's size: 2.2M tets, whose factor takes 87 s and 5.8 GB).

use faer::sparse::SparseColMat;
use rayon::prelude::*;

use crate::forward::cem::{system, unknown, Cem, CemError, System};
use crate::mesh::EitModel;

/// Relative residual at which an iteration stops.
const TOLERANCE: f64 = 1e-10;
/// Iterations before giving up.
const MAX_ITERATIONS: usize = 200;

/// y = A x for the symmetric matrix whose lower triangle is `lower`.
fn multiply(lower: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    let (cols, rows, vals) = (lower.col_ptr(), lower.row_idx(), lower.val());
    for j in 0..x.len() {
        let (mut acc, xj) = (0.0, x[j]);
        for k in cols[j]..cols[j + 1] {
            let (i, a) = (rows[k], vals[k]);
            y[i] += a * xj;
            if i != j {
                acc += a * x[i];
            }
        }
        y[j] += acc;
    }
}

/// The fine unknowns from the coarse ones: old nodes kept, new nodes the mean of their
/// edge's ends (the ground at 0), electrodes kept.
struct Prolongation {
    coarse_nodes: usize,
    fine_nodes: usize,
    electrodes: usize,
    ground: usize,
    parents: Vec<[u32; 2]>,
}

impl Prolongation {
    /// The unknown of node `i` (the old nodes and the ground keep their numbers, so an old
    /// node's unknown is the same on both grids).
    fn unknown(&self, i: usize) -> Option<usize> {
        unknown(i, self.ground)
    }

    fn up(&self, coarse: &[f64], fine: &mut [f64]) {
        let value = |i: usize| self.unknown(i).map_or(0.0, |u| coarse[u]);
        for i in 0..self.fine_nodes {
            if let Some(u) = self.unknown(i) {
                fine[u] = if i < self.coarse_nodes {
                    value(i)
                } else {
                    let [a, b] = self.parents[i - self.coarse_nodes];
                    0.5 * (value(a as usize) + value(b as usize))
                };
            }
        }
        for e in 0..self.electrodes {
            fine[self.fine_nodes - 1 + e] = coarse[self.coarse_nodes - 1 + e];
        }
    }

    /// The transpose of `up`.
    fn down(&self, fine: &[f64], coarse: &mut [f64]) {
        coarse.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.fine_nodes {
            let Some(u) = self.unknown(i) else { continue };
            if i < self.coarse_nodes {
                coarse[u] += fine[u];
            } else {
                for p in self.parents[i - self.coarse_nodes] {
                    if let Some(c) = self.unknown(p as usize) {
                        coarse[c] += 0.5 * fine[u];
                    }
                }
            }
        }
        for e in 0..self.electrodes {
            coarse[self.coarse_nodes - 1 + e] += fine[self.fine_nodes - 1 + e];
        }
    }
}

/// The electrode potentials on `fine` (the red refinement of `coarse`, with `parents`) for
/// each pattern of currents, and the iterations the slowest took.
pub fn solve_refined(
    coarse: &EitModel,
    coarse_cem: &Cem,
    fine: &EitModel,
    parents: &[[u32; 2]],
    sigma: f64,
    patterns: &[Vec<f64>],
) -> Result<(Vec<Vec<f64>>, usize), CemError> {
    let System { lower, .. } = system(fine, &[sigma], fine.z_contact)?;
    let l = coarse.electrode_ids.len();
    let p = Prolongation {
        coarse_nodes: coarse.nodes.len(),
        fine_nodes: fine.nodes.len(),
        electrodes: l,
        ground: coarse.ground as usize,
        parents: parents.to_vec(),
    };
    let (nf, nc) = (fine.nodes.len() - 1 + l, coarse.nodes.len() - 1 + l);
    // Damped Jacobi with ω = 1 / (Gershgorin's bound on the spectrum of D⁻¹A): a smoother
    // that always contracts, so the cycle is symmetric positive definite.
    let mut diag = vec![0.0; nf];
    let mut row_sum = vec![0.0; nf];
    let (cols, rows, vals) = (lower.col_ptr(), lower.row_idx(), lower.val());
    for j in 0..nf {
        for k in cols[j]..cols[j + 1] {
            let i = rows[k];
            row_sum[i] += vals[k].abs();
            if i == j {
                diag[i] = vals[k];
            } else {
                row_sum[j] += vals[k].abs();
            }
        }
    }
    let bound = (0..nf).map(|i| row_sum[i] / diag[i]).fold(0.0, f64::max);
    let omega = 1.0 / bound;
    let m = patterns.len();
    // The cycle for every pattern at once: the smoothing pattern by pattern, the coarse
    // solves as one solve of m columns.
    let cycle = |r: &[Vec<f64>], z: &mut [Vec<f64>], work: &mut [Vec<f64>]| {
        let mut coarse = faer::Mat::<f64>::zeros(nc, m);
        let downs: Vec<Vec<f64>> = (r, &mut *z, &mut *work)
            .into_par_iter()
            .map(|(r, z, work)| {
                for i in 0..nf {
                    z[i] = omega * r[i] / diag[i];
                }
                multiply(&lower, z, work);
                for i in 0..nf {
                    work[i] = r[i] - work[i];
                }
                let mut c = vec![0.0; nc];
                p.down(work, &mut c);
                c
            })
            .collect();
        for (j, c) in downs.iter().enumerate() {
            for (i, v) in c.iter().enumerate() {
                coarse[(i, j)] = *v;
            }
        }
        coarse_cem.solve_in_place(coarse.as_mut());
        (r, &mut *z, &mut *work).into_par_iter().enumerate().for_each(|(j, (r, z, work))| {
            let c: Vec<f64> = (0..nc).map(|i| coarse[(i, j)]).collect();
            p.up(&c, work);
            for i in 0..nf {
                z[i] += work[i];
            }
            multiply(&lower, z, work);
            for i in 0..nf {
                z[i] += omega * (r[i] - work[i]) / diag[i];
            }
        });
    };
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut x = vec![vec![0.0; nf]; m];
    let mut r: Vec<Vec<f64>> = patterns
        .iter()
        .map(|c| {
            let mut b = vec![0.0; nf];
            b[nf - l..].copy_from_slice(c);
            b
        })
        .collect();
    let norm_b: Vec<f64> = r.iter().map(|b| dot(b, b).sqrt()).collect();
    let (mut z, mut work, mut q) = (vec![vec![0.0; nf]; m], vec![vec![0.0; nf]; m], vec![vec![0.0; nf]; m]);
    cycle(&r, &mut z, &mut work);
    let mut d = z.clone();
    let mut rz: Vec<f64> = r.iter().zip(&z).map(|(r, z)| dot(r, z)).collect();
    for it in 1..=MAX_ITERATIONS {
        (&d, &mut q).into_par_iter().for_each(|(d, q)| multiply(&lower, d, q));
        for j in 0..m {
            let alpha = rz[j] / dot(&d[j], &q[j]);
            for i in 0..nf {
                x[j][i] += alpha * d[j][i];
                r[j][i] -= alpha * q[j][i];
            }
        }
        if (0..m).all(|j| dot(&r[j], &r[j]).sqrt() <= TOLERANCE * norm_b[j]) {
            return Ok((x.iter().map(|x| x[nf - l..].to_vec()).collect(), it));
        }
        cycle(&r, &mut z, &mut work);
        for j in 0..m {
            let next = dot(&r[j], &z[j]);
            let beta = next / rz[j];
            rz[j] = next;
            for i in 0..nf {
                d[j][i] = z[j][i] + beta * d[j][i];
            }
        }
    }
    Err(CemError::Factor(format!("the refined system did not converge in {MAX_ITERATIONS} iterations")))
}
