//! Volume stage: the exact 3D Delaunay kernel (spring mesher, sizing and quality to come).

pub mod boundary;
pub mod delaunay;
pub mod level_set;
pub mod manifold;
pub mod mesher;
pub mod predicates;
pub mod quality;
pub mod sizing;
pub mod slivers;
pub mod spatial_sort;
pub mod spring;
pub mod validate;
