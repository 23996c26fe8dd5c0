//! Surface stage: checks now; clip, cap, fill holes and remesh to come.

pub mod closest_point;
pub mod features;
pub mod icosphere;
pub mod orient;
pub mod topology;
