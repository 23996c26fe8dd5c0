//! Splitting marker pixels into one region per marker: a marker-controlled watershed on the
//! distance transform, so that two markers that touch become two regions.

use std::collections::BinaryHeap;

/// Squared Euclidean distance from each pixel of `mask` to the nearest pixel outside it
/// (Felzenszwalb and Huttenlocher's separable transform; 0 outside the mask).
pub fn distance_transform(mask: &[bool], width: usize, height: usize) -> Vec<f32> {
    const INF: f32 = 1e20;
    let mut d: Vec<f32> = mask.iter().map(|&m| if m { INF } else { 0.0 }).collect();
    let mut column = vec![0f32; height];
    let mut out = vec![0f32; height.max(width)];
    for x in 0..width {
        for y in 0..height {
            column[y] = d[y * width + x];
        }
        envelope(&column[..height], &mut out[..height]);
        for y in 0..height {
            d[y * width + x] = out[y];
        }
    }
    let mut row = vec![0f32; width];
    for y in 0..height {
        row.copy_from_slice(&d[y * width..(y + 1) * width]);
        envelope(&row, &mut out[..width]);
        d[y * width..(y + 1) * width].copy_from_slice(&out[..width]);
    }
    d
}

/// 1D squared distance transform of sampled function `f` (lower envelope of parabolas).
fn envelope(f: &[f32], out: &mut [f32]) {
    let n = f.len();
    let mut v = vec![0usize; n];
    let mut z = vec![0f32; n + 1];
    let mut k = 0;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    let meet = |q: usize, p: usize| ((f[q] + (q * q) as f32) - (f[p] + (p * p) as f32)) / (2.0 * (q as f32 - p as f32));
    for q in 1..n {
        let mut s = meet(q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = meet(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f32::INFINITY;
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let p = v[k];
        *o = (q as f32 - p as f32).powi(2) + f[p];
    }
}

/// Morphological closing of `mask` by a disc of `radius` pixels: fills the thin lines of
/// mixed colour between a marker's sectors so that a marker stays one piece.
pub fn close(mask: &[bool], width: usize, height: usize, radius: f32) -> Vec<bool> {
    let r2 = radius * radius;
    let outside: Vec<bool> = mask.iter().map(|&m| !m).collect();
    let to_mask = distance_transform(&outside, width, height);
    let dilated: Vec<bool> = to_mask.iter().map(|&d| d <= r2).collect();
    let depth = distance_transform(&dilated, width, height);
    depth.iter().map(|&d| d > r2).collect()
}

/// Gives `value` to the unlabelled pixels connected to `start` through pixels that pass `keep`.
fn fill(label: &mut [u32], start: usize, value: u32, keep: &dyn Fn(usize) -> bool, neighbours: &dyn Fn(usize) -> [usize; 4]) {
    label[start] = value;
    let mut stack = vec![start];
    while let Some(i) = stack.pop() {
        for j in neighbours(i) {
            if j != usize::MAX && label[j] == 0 && keep(j) {
                label[j] = value;
                stack.push(j);
            }
        }
    }
}

/// Region label per pixel (0 = not in `mask`) and the number of regions. Pixels deeper than
/// `core` pixels inside the mask seed the regions; the rest is flooded from the seeds in
/// order of decreasing depth; mask pixels no seed reaches form regions of their own.
pub fn regions(mask: &[bool], width: usize, height: usize, core: f32) -> (Vec<u32>, u32) {
    let dist = distance_transform(mask, width, height);
    let core2 = core * core;
    let mut label = vec![0u32; mask.len()];
    let mut count = 0;
    let neighbours = |i: usize| {
        let (x, y) = (i % width, i / width);
        let mut n = [usize::MAX; 4];
        if x > 0 {
            n[0] = i - 1;
        }
        if x + 1 < width {
            n[1] = i + 1;
        }
        if y > 0 {
            n[2] = i - width;
        }
        if y + 1 < height {
            n[3] = i + width;
        }
        n
    };
    // Seeds: connected pieces of the cores.
    let core = |i: usize| mask[i] && dist[i] >= core2;
    for start in 0..mask.len() {
        if label[start] == 0 && core(start) {
            count += 1;
            fill(&mut label, start, count, &core, &neighbours);
        }
    }
    // Flood, deepest first.
    let key = |i: usize| ((dist[i].sqrt() * 64.0) as u32, std::cmp::Reverse(i));
    let mut heap: BinaryHeap<((u32, std::cmp::Reverse<usize>), usize)> = BinaryHeap::new();
    for i in 0..mask.len() {
        if label[i] != 0 {
            heap.push((key(i), i));
        }
    }
    while let Some((_, i)) = heap.pop() {
        for j in neighbours(i) {
            if j != usize::MAX && label[j] == 0 && mask[j] {
                label[j] = label[i];
                heap.push((key(j), j));
            }
        }
    }
    // Small blobs without a core.
    let in_mask = |i: usize| mask[i];
    for start in 0..mask.len() {
        if label[start] == 0 && mask[start] {
            count += 1;
            fill(&mut label, start, count, &in_mask, &neighbours);
        }
    }
    (label, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(w: usize, h: usize, discs: &[(f32, f32, f32)]) -> Vec<bool> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                discs.iter().any(|&(cx, cy, r)| (x - cx).powi(2) + (y - cy).powi(2) <= r * r)
            })
            .collect()
    }

    #[test]
    fn distance_transform_of_a_disc() {
        let m = disc(41, 41, &[(20.0, 20.0, 15.0)]);
        let d = distance_transform(&m, 41, 41);
        // The centre is about 15-16 pixels from the outside.
        let c = d[20 * 41 + 20].sqrt();
        assert!((15.0..=16.5).contains(&c), "{c}");
        assert_eq!(d[0], 0.0);
    }

    #[test]
    fn touching_discs_become_two_regions() {
        let (w, h) = (100, 50);
        let m = disc(w, h, &[(25.0, 25.0, 15.0), (54.0, 25.0, 15.0)]);
        let (labels, n) = regions(&m, w, h, 8.0);
        assert_eq!(n, 2);
        // Each disc's centre has its own label, and the split is near the waist.
        let (a, b) = (labels[25 * w + 25], labels[25 * w + 54]);
        assert!(a != 0 && b != 0 && a != b);
        assert_eq!(labels[25 * w + 35], a);
        assert_eq!(labels[25 * w + 44], b);
        // Apart, they are two regions too; a speck is a region of its own.
        let m = disc(w, h, &[(20.0, 25.0, 12.0), (75.0, 25.0, 12.0), (50.0, 5.0, 1.0)]);
        assert_eq!(regions(&m, w, h, 6.0).1, 3);
    }
}
