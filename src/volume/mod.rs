//! Volume stage: the exact 3D Delaunay kernel, the spring mesher and what it needs (level
//! set, sizing, electrode contours, sliver removal, boundary repair, checks, quality).

pub mod boundary;
pub mod boundary_flip;
pub mod contour_snap;
pub mod delaunay;
pub mod edge_removal;
pub mod flat_tet_insertion;
pub mod manifold;
pub mod mesher;
pub mod odt;
pub mod pair_repulsion;
pub mod outline_smoothing;
pub mod quality;
pub mod incidence;
pub mod quality_flips;
pub mod sizing;
pub mod slivers;
pub mod spatial_sort;
pub mod spring;
pub mod star_smoothing;
pub mod validate;
pub mod vertex_collapse;
