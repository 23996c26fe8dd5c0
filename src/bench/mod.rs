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

/// The median of `x` (the upper of the two middle values; NaN for none).
pub(crate) fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x.get(x.len() / 2).copied().unwrap_or(f64::NAN)
}
