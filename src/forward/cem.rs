//! The complete electrode model (Somersalo, Cheney and Isaacson 1992) with P1 elements:
//! the node potentials u and the electrode potentials U solve
//!
//!   ∫ σ ∇u·∇v + Σ_l (1/z) ∫_{e_l} (u − U_l)(v − V_l) dS = Σ_l I_l V_l   for all (v, V),
//!
//! a symmetric positive definite system once one node is grounded (u = 0 there). It is
//! factored once (sparse Cholesky) and solved for every current pattern. Lengths in metres,
//! σ in S/m, z in Ω·m², currents in A, potentials in V.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};

use crate::geometry::measures::{triangle_area, volume};
use crate::mesh::EitModel;

/// Why a solve cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum CemError {
    #[error("the forward model has no electrode")]
    NoElectrodes,
    #[error("electrode {0} has no boundary face")]
    EmptyElectrode(usize),
    #[error("tet {0} is flat or inverted: no finite element solve on it")]
    BadTet(usize),
    #[error("σ = {0} S/m and z = {1} Ω·m² must be positive and finite")]
    Parameters(f64, f64),
    #[error("the system matrix is not positive definite ({0}): the mesh is not one connected body with its electrodes")]
    Factor(String),
    #[error("a current pattern has {got} values for {want} electrodes")]
    PatternLength { got: usize, want: usize },
}

/// A factored system, ready for any number of current patterns.
pub struct Cem {
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
    nodes: usize,
    electrodes: usize,
    ground: usize,
    /// Each electrode's area, m².
    pub areas: Vec<f64>,
}

/// The potentials of one current pattern.
#[derive(Debug, Clone, PartialEq)]
pub struct Potentials {
    /// At every node, V (0 at the ground node).
    pub nodes: Vec<f64>,
    /// Of every electrode, V.
    pub electrodes: Vec<f64>,
}

/// The unknown of node `i` when node `ground` is held at 0 (the nodes but the ground, in
/// order; the electrodes follow them); `None` for the ground itself.
pub fn unknown(i: usize, ground: usize) -> Option<usize> {
    match i.cmp(&ground) {
        std::cmp::Ordering::Less => Some(i),
        std::cmp::Ordering::Equal => None,
        std::cmp::Ordering::Greater => Some(i - 1),
    }
}

/// The P1 gradients of the four hat functions of a tet (rows), and its volume.
fn gradients(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> Option<([[f64; 3]; 4], f64)> {
    let j = nalgebra::Matrix3::from_columns(&[b, c, d].map(|x| nalgebra::Vector3::new(x[0] - a[0], x[1] - a[1], x[2] - a[2])));
    let inv = j.try_inverse()?;
    let g = [0, 1, 2].map(|r| [inv[(r, 0)], inv[(r, 1)], inv[(r, 2)]]);
    let g0 = [0, 1, 2].map(|k| -(g[0][k] + g[1][k] + g[2][k]));
    Some(([g0, g[0], g[1], g[2]], volume(a, b, c, d)))
}

/// The system's lower triangle (the ground node's row and column left out: unknowns are the
/// other nodes in order, then the electrodes), and each electrode's area.
pub struct System {
    pub lower: SparseColMat<usize, f64>,
    pub areas: Vec<f64>,
}

/// Assembles the system for conductivity `sigma` (one value, or one per tet) and contact
/// impedance `z` on every electrode.
pub fn system(mesh: &EitModel, sigma: &[f64], z: f64) -> Result<System, CemError> {
    let faces_of = mesh.electrode_faces();
    let (n, l) = (mesh.nodes.len(), faces_of.len());
    if l == 0 {
        return Err(CemError::NoElectrodes);
    }
    if sigma.len() != 1 && sigma.len() != mesh.tets.len() {
        return Err(CemError::Parameters(f64::NAN, z));
    }
    if let Some(k) = faces_of.iter().position(Vec::is_empty) {
        return Err(CemError::EmptyElectrode(k + 1));
    }
    let s_of = |t: usize| if sigma.len() == 1 { sigma[0] } else { sigma[t] };
    if !(z > 0.0 && z.is_finite()) || sigma.iter().any(|s| !(*s > 0.0 && s.is_finite())) {
        return Err(CemError::Parameters(sigma.first().copied().unwrap_or(f64::NAN), z));
    }
    let row = |i: u32| unknown(i as usize, mesh.ground as usize);
    let mut entries: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(16 * mesh.tets.len());
    let mut push = |a: Option<usize>, b: Option<usize>, v: f64| {
        if let (Some(a), Some(b)) = (a, b) {
            if a >= b {
                entries.push(Triplet::new(a, b, v));
            }
        }
    };
    for (t, tet) in mesh.tets.iter().enumerate() {
        let [a, b, c, d] = tet.map(|i| mesh.nodes[i as usize]);
        let (grad, vol) = gradients(a, b, c, d).ok_or(CemError::BadTet(t))?;
        if !(vol > 0.0) {
            return Err(CemError::BadTet(t));
        }
        let s = s_of(t) * vol;
        for i in 0..4 {
            for j in 0..4 {
                let k = s * (grad[i][0] * grad[j][0] + grad[i][1] * grad[j][1] + grad[i][2] * grad[j][2]);
                push(row(tet[i]), row(tet[j]), k);
            }
        }
    }
    let mut areas = vec![0.0; l];
    for (e, faces) in faces_of.iter().enumerate() {
        let ue = Some(n - 1 + e);
        for &f in faces {
            let area = triangle_area(&mesh.nodes, f);
            areas[e] += area;
            // ∫ φ_i φ_j = area/12 (1 + δ_ij); ∫ φ_i = area/3.
            for i in 0..3 {
                for j in 0..3 {
                    push(row(f[i]), row(f[j]), area / 12.0 * if i == j { 2.0 } else { 1.0 } / z);
                }
                push(ue, row(f[i]), -area / 3.0 / z);
            }
        }
        push(ue, ue, areas[e] / z);
    }
    let size = n - 1 + l;
    let lower = SparseColMat::<usize, f64>::try_new_from_triplets(size, size, &entries).map_err(|e| CemError::Factor(format!("{e:?}")))?;
    Ok(System { lower, areas })
}

impl Cem {
    /// Assembles and factors the system for conductivity `sigma` (one value, or one per tet)
    /// and contact impedance `z` on every electrode.
    pub fn new(mesh: &EitModel, sigma: &[f64], z: f64) -> Result<Cem, CemError> {
        let System { lower, areas } = system(mesh, sigma, z)?;
        let llt = lower.sp_cholesky(faer::Side::Lower).map_err(|e| CemError::Factor(format!("{e:?}")))?;
        Ok(Cem { llt, nodes: mesh.nodes.len(), electrodes: areas.len(), ground: mesh.ground as usize, areas })
    }

    /// Solves the system for right-hand sides in the unknowns' numbering, in place.
    pub fn solve_in_place(&self, x: faer::MatMut<'_, f64>) {
        self.llt.solve_in_place(x);
    }

    /// The potentials for each pattern of electrode currents (A, summing to zero).
    pub fn solve(&self, patterns: &[Vec<f64>]) -> Result<Vec<Potentials>, CemError> {
        let (n, l) = (self.nodes, self.electrodes);
        if let Some(p) = patterns.iter().find(|p| p.len() != l) {
            return Err(CemError::PatternLength { got: p.len(), want: l });
        }
        let mut rhs = faer::Mat::<f64>::zeros(n - 1 + l, patterns.len());
        for (j, p) in patterns.iter().enumerate() {
            for (e, &i) in p.iter().enumerate() {
                rhs[(n - 1 + e, j)] = i;
            }
        }
        self.llt.solve_in_place(rhs.as_mut());
        Ok((0..patterns.len())
            .map(|j| {
                let mut nodes = Vec::with_capacity(n);
                for i in 0..n {
                    nodes.push(unknown(i, self.ground).map_or(0.0, |u| rhs[(u, j)]));
                }
                Potentials { nodes, electrodes: (0..l).map(|e| rhs[(n - 1 + e, j)]).collect() }
            })
            .collect())
    }
}
