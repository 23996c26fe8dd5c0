//! `eitmesh info`: what a surface file holds.

use serde::Serialize;

use crate::geometry::topology::topology;
use crate::mesh::SurfaceMesh;

/// The summary `eitmesh info --json` prints; the keys are part of the interface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Info {
    pub vertices: usize,
    pub triangles: usize,
    pub boundary_loops: usize,
    pub non_manifold_edges: usize,
    pub components: usize,
    pub has_colour: bool,
    pub has_texture: bool,
    pub bounding_box: [[f64; 3]; 2],
}

pub fn info(mesh: &SurfaceMesh) -> Info {
    let topo = topology(mesh.v.len(), &mesh.f);
    let (lo, hi) = mesh.bounding_box().unwrap_or_default();
    Info {
        vertices: mesh.v.len(),
        triangles: mesh.f.len(),
        boundary_loops: topo.boundary_loops,
        non_manifold_edges: topo.non_manifold_edges,
        components: topo.components,
        has_colour: mesh.has_colour(),
        has_texture: mesh.texture.is_some(),
        bounding_box: [lo, hi],
    }
}
