//! Surface stage: clean, base plane, clip, cap, fill holes, remesh, checks.

pub mod base_plane;
pub mod cap;
pub mod clean;
pub mod fill_holes;
pub mod fix;
pub mod local_sizes;
pub mod noise;
pub mod notches;
pub mod pinch;
pub mod remesh;
pub mod rim_cap;
pub mod self_intersection;
