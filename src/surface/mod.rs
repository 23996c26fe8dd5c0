//! Surface stage: clean, base plane, clip, cap, fill holes, remesh, checks.

pub mod base_plane;
pub mod boundary_loops;
pub mod cap;
pub mod clean;
pub mod closest_point;
pub mod colour_transfer;
pub mod features;
pub mod fill_holes;
pub mod fix;
pub mod icosphere;
pub mod noise;
pub mod orient;
pub mod pinch;
pub mod projector;
pub mod remesh;
pub mod rim_cap;
pub mod self_intersection;
pub mod topology;
