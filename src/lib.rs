//! eitmesh: patient-specific tetrahedral meshes for breast EIT from optical 3D scans.
//!
//! Data flows one way through plain types: scan ([`mesh::SurfaceMesh`]) → surface →
//! electrodes → volume ([`mesh::TetMesh`]) → outputs.

pub mod bench;
pub mod bridge;
pub mod electrodes;
pub mod format;
pub mod geometry;
pub mod hash;
pub mod info;
pub mod io;
pub mod memory;
pub mod mesh;
pub mod outlines;
pub mod phantom;
pub mod pipeline;
pub mod progress;
pub mod surface;
pub mod volume;
