//! Point sets for the Delaunay benchmark and tests: uniform, clustered, on a surface, grid.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Distribution {
    /// Uniform in the unit cube.
    Uniform,
    /// 100 Gaussian clusters (σ = 0.01) in the unit cube.
    Clustered,
    /// On the unit sphere: nearly cospherical, the hard case for in-sphere tests.
    Surface,
    /// The points of a cubic grid: exactly cospherical and coplanar.
    Grid,
}

/// `n` points of `dist`, the same for the same seed.
pub fn points(n: usize, dist: Distribution, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    match dist {
        Distribution::Uniform => (0..n).map(|_| [rng.random(), rng.random(), rng.random()]).collect(),
        Distribution::Clustered => {
            let centres: Vec<[f64; 3]> = (0..100).map(|_| [rng.random(), rng.random(), rng.random()]).collect();
            (0..n)
                .map(|i| {
                    let c = centres[i % centres.len()];
                    [0, 1, 2].map(|k| c[k] + 0.01 * rng.sample::<f64, _>(StandardNormal))
                })
                .collect()
        }
        Distribution::Surface => (0..n)
            .map(|_| {
                let g: [f64; 3] = [0, 1, 2].map(|_| rng.sample(StandardNormal));
                let r = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                g.map(|c| c / r)
            })
            .collect(),
        Distribution::Grid => {
            let side = (n as f64).cbrt().round().max(2.0) as usize;
            (0..side * side * side).map(|i| [(i % side) as f64, ((i / side) % side) as f64, (i / (side * side)) as f64]).collect()
        }
    }
}
