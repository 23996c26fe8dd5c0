//! The forward problem on a finished mesh: electrode potentials for current patterns by the
//! complete electrode model, and the check that the mesh is fine enough for them.

pub mod cem;
pub mod check;
pub mod patterns;
pub mod red_refinement;
pub mod two_grid;

pub use cem::{Cem, CemError, Potentials};
pub use patterns::{currents, Pattern};

use crate::mesh::EitModel;

/// What a forward solve is asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardParams {
    pub pattern: Pattern,
    /// Current of each pattern, A.
    pub current: f64,
    /// Conductivity, S/m.
    pub sigma: f64,
    /// Contact impedance, Ω·m²; `None`: the model's.
    pub z_contact: Option<f64>,
}

impl Default for ForwardParams {
    fn default() -> Self {
        ForwardParams { pattern: Pattern::Adjacent, current: 1e-3, sigma: 0.3, z_contact: None }
    }
}

/// The solve of every pattern.
#[derive(Debug, Clone)]
pub struct Forward {
    /// Per pattern, the electrode currents (A).
    pub currents: Vec<Vec<f64>>,
    /// Per pattern, the electrode potentials (V), mean zero.
    pub electrodes: Vec<Vec<f64>>,
    /// The node potentials of the first pattern (V), shifted by the same amount.
    pub first_nodes: Vec<f64>,
    /// Each electrode's area, m².
    pub areas: Vec<f64>,
}

/// Solves every pattern of `params` on `model`.
pub fn forward(model: &EitModel, params: &ForwardParams) -> Result<Forward, CemError> {
    let cem = Cem::new(model, &[params.sigma], params.z_contact.unwrap_or(model.z_contact))?;
    let currents = currents(params.pattern, model.electrode_ids.len(), params.current);
    let solved = cem.solve(&currents)?;
    let mut electrodes = Vec::with_capacity(solved.len());
    let mut first_nodes = Vec::new();
    for (j, s) in solved.into_iter().enumerate() {
        let mean = s.electrodes.iter().sum::<f64>() / s.electrodes.len() as f64;
        electrodes.push(s.electrodes.iter().map(|u| u - mean).collect());
        if j == 0 {
            first_nodes = s.nodes.iter().map(|u| u - mean).collect();
        }
    }
    Ok(Forward { currents, electrodes, first_nodes, areas: cem.areas })
}
