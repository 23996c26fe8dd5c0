//! Volume stage: the exact 3D Delaunay kernel (spring mesher, sizing and quality to come).

pub mod delaunay;
pub mod predicates;
pub mod spatial_sort;
