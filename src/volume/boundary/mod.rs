//! The mesh's boundary: its faces and their electrode tags, its repair to a manifold near
//! the surface, and the flips that bring back the surface's own triangles.

pub mod boundary_flip;
pub mod faces;
pub mod flat_tets;
pub mod manifold;
