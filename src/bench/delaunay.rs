//! `eitmesh bench delaunay`: our kernel against CGAL and TetGen on the same points, one
//! after another in one run (the machine is shared: compare within a run, not across).

use std::time::Instant;

use crate::bench::median;
use crate::bench::points::{points, Distribution};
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

/// Times the repair of our triangulation (`Delaunay::move_points`) after every point moves
/// by up to `share` of the mean spacing, in a random direction, and one in 1,000 goes,
/// against building the triangulation of the moved points anew; alternating, `repeats`
/// times. Both must give the same number of tets.
pub fn run_moves(n: usize, dist: Distribution, repeats: usize, share: f64) -> Result<Vec<Row>, String> {
    use rand::{Rng, SeedableRng};
    let pts = points(n, dist, 1);
    let built = Delaunay::new(&pts).map_err(|e| e.to_string())?;
    let (lo, hi) =
        pts.iter().fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), p| (std::array::from_fn(|k| lo[k].min(p[k])), std::array::from_fn(|k| hi[k].max(p[k]))));
    let spacing = ((0..3).map(|k| (hi[k] - lo[k]).max(1e-9)).product::<f64>() / n as f64).cbrt();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let gone: Vec<bool> = (0..pts.len()).map(|_| rng.random::<f64>() < 1e-3).collect();
    let moved: Vec<[f64; 3]> = pts
        .iter()
        .zip(&gone)
        .filter(|(_, g)| !**g)
        .map(|(p, _)| {
            let d: [f64; 3] = std::array::from_fn(|_| rng.random::<f64>() - 0.5);
            let l = crate::geometry::vec3::norm(d).max(1e-12);
            let r = share * spacing * rng.random::<f64>();
            std::array::from_fn(|k| p[k] + r * d[k] / l)
        })
        .collect();
    let (mut repair, mut rebuild) = (Vec::new(), Vec::new());
    let (mut repaired, mut rebuilt, mut how) = (0, 0, String::new());
    for _ in 0..repeats.max(1) {
        let mut dt = built.clone();
        let start = Instant::now();
        how = format!("{:?}", dt.move_points(&gone, &moved).map_err(|e| e.to_string())?);
        repair.push(start.elapsed().as_secs_f64());
        repaired = dt.num_finite_tets();
        drop(dt);
        let start = Instant::now();
        let fresh = Delaunay::new(&moved).map_err(|e| e.to_string())?;
        rebuild.push(start.elapsed().as_secs_f64());
        rebuilt = fresh.num_finite_tets();
    }
    if repaired != rebuilt {
        return Err(format!("the repair gave {repaired} tets, a rebuild {rebuilt}"));
    }
    log::info!("bench delaunay: moves of up to {share} of the spacing: {how}");
    Ok(vec![
        Row { kernel: "eitmesh-repair", points: moved.len(), tets: repaired, seconds: median(repair), bytes_per_tet: None },
        Row { kernel: "eitmesh-rebuild", points: moved.len(), tets: rebuilt, seconds: median(rebuild), bytes_per_tet: None },
    ])
}
