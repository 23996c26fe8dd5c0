//! Benchmarks run by `eitmesh bench`: medians of repeats, peers side by side in one run.

pub mod corpus;
pub mod delaunay;
pub mod electrodes;
pub mod fix;
pub mod mesh;
pub mod points;
pub mod pyeit;
pub mod read;
pub mod report;
