//! The scan's noise level: how far vertices sit off the smooth surface through their
//! neighbours. For i.i.d. normal noise σ, a vertex's offset from the mean of its k
//! neighbours, along the normal, has spread σ·√(1 + 1/k); the median absolute offset
//! (robust to creases and the rim) gives σ.

use crate::geometry::vec3::{cross, dot, normalise, sub, P3};

/// Estimated standard deviation of the scan's normal noise (0 for a smooth surface).
pub fn noise_level(v: &[P3], f: &[[u32; 3]]) -> f64 {
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); v.len()];
    let mut normal = vec![[0.0; 3]; v.len()];
    for t in f {
        let [a, b, c] = t.map(|i| v[i as usize]);
        let n = cross(sub(b, a), sub(c, a));
        for k in 0..3 {
            ring[t[k] as usize].push(t[(k + 1) % 3]);
            for j in 0..3 {
                normal[t[k] as usize][j] += n[j];
            }
        }
    }
    let mut offsets: Vec<f64> = (0..v.len())
        .filter(|&i| ring[i].len() >= 3 && dot(normal[i], normal[i]) > 0.0)
        .map(|i| {
            let k = ring[i].len() as f64;
            let m = [0, 1, 2].map(|j| ring[i].iter().map(|&n| v[n as usize][j]).sum::<f64>() / k);
            (dot(sub(v[i], m), normalise(normal[i])) / (1.0 + 1.0 / k).sqrt()).abs()
        })
        .collect();
    if offsets.is_empty() {
        return 0.0;
    }
    let mid = offsets.len() / 2;
    let (_, median, _) = offsets.select_nth_unstable_by(mid, f64::total_cmp);
    1.4826 * *median
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn finds_the_noise_put_on_a_fine_plane() {
        let n = 60;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let noise = Normal::new(0.0, 0.1).unwrap();
        let v: Vec<P3> = (0..n * n).map(|i| [(i % n) as f64, (i / n) as f64, noise.sample(&mut rng)]).collect();
        let mut f = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let i = (y * n + x) as u32;
                f.push([i, i + 1, i + n as u32 + 1]);
                f.push([i, i + n as u32 + 1, i + n as u32]);
            }
        }
        let s = noise_level(&v, &f);
        assert!((s - 0.1).abs() < 0.02, "{s}");
        let flat: Vec<P3> = v.iter().map(|p| [p[0], p[1], 0.0]).collect();
        assert!(noise_level(&flat, &f) < 1e-12);
    }
}
