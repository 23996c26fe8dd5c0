//! The passes that improve a tet mesh once the spring has settled: ODT smoothing, sliver
//! perturbation, flat-tet insertion, quality flips, edge removal, node collapse and star
//! smoothing (with the sliver and cap lifts).

pub mod edge_removal;
pub mod flat_tet_insertion;
pub mod odt;
pub mod quality_flips;
pub mod slivers;
pub mod star_smoothing;
pub mod vertex_collapse;
