//! Insertion order for incremental Delaunay: BRIO rounds (Amenta, Choi, Rote), each round
//! sorted along a 3D Hilbert curve, so that consecutive points are close and walks short.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

const BITS: u32 = 21;

/// Position of the grid cell `x` (each coordinate below 2^BITS) along the Hilbert curve
/// (Skilling's transpose algorithm).
pub fn hilbert_key(mut x: [u32; 3]) -> u64 {
    let m = 1u32 << (BITS - 1);
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    for i in 1..3 {
        x[i] ^= x[i - 1];
    }
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for c in x.iter_mut() {
        *c ^= t;
    }
    let mut key = 0u64;
    for b in (0..BITS).rev() {
        for c in x {
            key = (key << 1) | ((c >> b) & 1) as u64;
        }
    }
    key
}

/// Indices of `points` along the Hilbert curve (ties in index order): consecutive
/// points are close, for the cache.
pub fn hilbert_order(points: &[[f64; 3]]) -> Vec<u32> {
    order_by(&hilbert_keys(points))
}

/// The indices of `keys` in the order of their keys (ties in index order).
pub fn order_by(keys: &[u64]) -> Vec<u32> {
    let mut keyed: Vec<(u64, u32)> = keys.par_iter().enumerate().map(|(i, &k)| (k, i as u32)).collect();
    keyed.par_sort_unstable();
    keyed.into_par_iter().map(|(_, i)| i).collect()
}

/// The Hilbert key of each point, on a grid of 2^BITS cells over the points' bounding box.
pub fn hilbert_keys(points: &[[f64; 3]]) -> Vec<u64> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let scale: [f64; 3] = std::array::from_fn(|k| {
        let extent = hi[k] - lo[k];
        if extent > 0.0 {
            ((1u32 << BITS) - 1) as f64 / extent
        } else {
            0.0
        }
    });
    points.par_iter().with_min_len(1024).map(|p| hilbert_key(std::array::from_fn(|k| ((p[k] - lo[k]) * scale[k]) as u32))).collect()
}

/// Indices of the points whose Hilbert keys (`hilbert_keys`) are `keys`, in BRIO order: a
/// fixed-seed shuffle, then recursively the first eighth ordered the same way and the rest
/// along the Hilbert curve. Deterministic.
pub fn brio_order(keys: &[u64]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..keys.len() as u32).collect();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(0x5EED));
    let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(order.len());
    let mut end = order.len();
    while end > 0 {
        let start = if end > 64 { end / 8 } else { 0 };
        keyed.clear();
        keyed.extend(order[start..end].iter().map(|&i| (keys[i as usize], i)));
        keyed.sort_unstable();
        for (slot, (_, i)) in order[start..end].iter_mut().zip(&keyed) {
            *slot = *i;
        }
        end = start;
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_curve_visits_neighbours_in_turn() {
        // On a 4×4×4 corner of the grid, consecutive keys are adjacent cells.
        let shift = BITS - 2;
        let mut cells: Vec<(u64, [u32; 3])> = Vec::new();
        for x in 0..4u32 {
            for y in 0..4u32 {
                for z in 0..4u32 {
                    cells.push((hilbert_key([x << shift, y << shift, z << shift]), [x, y, z]));
                }
            }
        }
        cells.sort();
        for w in cells.windows(2) {
            let d: u32 = (0..3).map(|k| w[0].1[k].abs_diff(w[1].1[k])).sum();
            assert_eq!(d, 1, "{:?} -> {:?}", w[0].1, w[1].1);
        }
    }

    #[test]
    fn hilbert_order_is_a_permutation_with_neighbours_in_turn() {
        // A 4×4×4 grid of points: each is next to the one before it.
        let pts: Vec<[f64; 3]> = (0..64).map(|i| [(i % 4) as f64, ((i / 4) % 4) as f64, (i / 16) as f64]).collect();
        let order = hilbert_order(&pts);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..64).collect::<Vec<u32>>());
        for w in order.windows(2) {
            let (a, b) = (pts[w[0] as usize], pts[w[1] as usize]);
            let d: f64 = (0..3).map(|k| (a[k] - b[k]).abs()).sum();
            assert_eq!(d, 1.0, "{a:?} -> {b:?}");
        }
    }

    #[test]
    fn brio_is_a_deterministic_permutation() {
        let pts: Vec<[f64; 3]> = (0..1000).map(|i| [(i % 10) as f64, ((i / 10) % 10) as f64, (i / 100) as f64]).collect();
        let a = brio_order(&hilbert_keys(&pts));
        assert_eq!(a, brio_order(&hilbert_keys(&pts)));
        let mut sorted = a.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..1000).collect::<Vec<u32>>());
    }
}
