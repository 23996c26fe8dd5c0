//! `eitmesh bench delaunay`: our kernel against CGAL and TetGen on the same points, one
//! after another in one run (the machine is shared: compare within a run, not across).

use std::time::Instant;

use super::points::{points, Distribution};
use crate::volume::delaunay::Delaunay;

/// One kernel's result on one point set.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub kernel: &'static str,
    pub points: usize,
    pub tets: usize,
    /// Median over the repeats.
    pub seconds: f64,
    /// Heap bytes of the triangulation per finite tet (eitmesh only).
    pub bytes_per_tet: Option<f64>,
}

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Times each kernel `repeats` times on `n` points of `dist`, alternating kernels so that
/// load on the machine hits them alike.
pub fn run(n: usize, dist: Distribution, repeats: usize) -> Result<Vec<Row>, String> {
    let pts = points(n, dist, 1);
    let mut ours = Vec::new();
    let mut tets = 0;
    let mut bytes = 0.0;
    #[cfg(feature = "reference")]
    let (mut cgal_t, mut tetgen_t, mut cgal_n, mut tetgen_n) = (Vec::new(), Vec::new(), 0, 0);
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        let dt = Delaunay::new(&pts).map_err(|e| e.to_string())?;
        ours.push(start.elapsed().as_secs_f64());
        tets = dt.num_finite_tets();
        bytes = dt.heap_bytes() as f64 / tets as f64;
        drop(dt);
        #[cfg(feature = "reference")]
        {
            let start = Instant::now();
            cgal_n = crate::bridge::cgal::delaunay(&pts).map_err(|e| e.to_string())?.len();
            cgal_t.push(start.elapsed().as_secs_f64());
            let start = Instant::now();
            tetgen_n = crate::bridge::tetgen::delaunay(&pts).map_err(|e| e.to_string())?.len();
            tetgen_t.push(start.elapsed().as_secs_f64());
        }
    }
    let npts = pts.len();
    #[cfg_attr(not(feature = "reference"), allow(unused_mut))]
    let mut rows = vec![Row { kernel: "eitmesh", points: npts, tets, seconds: median(ours), bytes_per_tet: Some(bytes) }];
    #[cfg(feature = "reference")]
    {
        rows.push(Row { kernel: "cgal", points: npts, tets: cgal_n, seconds: median(cgal_t), bytes_per_tet: None });
        rows.push(Row { kernel: "tetgen", points: npts, tets: tetgen_n, seconds: median(tetgen_t), bytes_per_tet: None });
    }
    Ok(rows)
}
