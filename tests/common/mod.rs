//! Shared helpers for the integration tests: paths to the shipped data, analytic shapes.
#![allow(dead_code)]

use std::path::PathBuf;

use eitmesh::mesh::SurfaceMesh;

pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data").join(name)
}

/// An icosphere of radius `r` (outward triangles), `levels` subdivisions of the icosahedron.
pub fn icosphere(r: f64, levels: u32) -> SurfaceMesh {
    eitmesh::geometry::icosphere::icosphere(r, levels)
}
