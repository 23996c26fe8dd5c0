//! What the volume stage is asked for.

use crate::volume::spring::SpringParams;

#[derive(Debug, Clone, PartialEq)]
pub struct MeshParams {
    /// Edge length under the electrodes.
    pub h: f64,
    /// Edge length away from them, as a multiple of h.
    pub ratio: f64,
    /// Growth of h per unit length away from the electrodes (`sizing::GRADIENT` by default).
    pub gradient: f64,
    pub spring: SpringParams,
    /// No tet keeps a dihedral angle under this (degrees).
    pub min_dihedral: f64,
    /// The surface's own vertices are the boundary nodes, fixed (for a surface already
    /// remeshed to h(x), as `run` makes it); otherwise boundary nodes are seeded from them
    /// and slide on the surface.
    pub fixed_surface: bool,
    /// ODT smoothing iterations after the spring loop (0: none).
    pub odt_iterations: usize,
}

impl MeshParams {
    pub fn new(h: f64, ratio: f64) -> MeshParams {
        MeshParams {
            h,
            ratio,
            gradient: crate::volume::sizing::GRADIENT,
            spring: SpringParams::default(),
            min_dihedral: 18.0,
            fixed_surface: false,
            odt_iterations: 10,
        }
    }
}
