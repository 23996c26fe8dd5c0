//! Volume stage: the inside of a closed (tagged) surface meshed with tets. `mesher` is the
//! driver; the passes it calls live in sub-stages: the exact Delaunay kernel, the spring,
//! the boundary's repair and the improvement passes.

pub mod boundary;
pub mod delaunay;
pub mod domain;
pub mod error;
pub mod improve;
pub mod incidence;
pub mod mesher;
pub mod params;
pub mod quality;
pub mod report;
pub mod sizing;
pub mod spring;
pub mod tets;
pub mod validate;
