//! Shared geometry, the floor every stage stands on: 3-vectors, exact predicates, a tet's
//! measures, triangle-mesh topology and orientation, closest points and the signed distance
//! to a closed surface, sharp features, colour lookup. It imports no stage.

pub mod boundary_loops;
pub mod closest_point;
pub mod colour_transfer;
pub mod deviation;
pub mod features;
pub mod icosphere;
pub mod level_set;
pub mod measures;
pub mod orient;
pub mod predicates;
pub mod projector;
pub mod rings;
pub mod topology;
pub mod vec3;
