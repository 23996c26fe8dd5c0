//! The phantom's texture: skin with areola and mottling, the printed markers, then what a
//! scanner does to them (shading from a light, brightness and white balance, noise).

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::electrodes::codebook::Code;
use crate::geometry::vec3::{dot, sub};
use crate::phantom::layout::Placed;
use crate::phantom::shape::Shape;

/// How this scan looks: drawn once per seed.
#[derive(Debug, Clone)]
pub struct Look {
    pub skin: [f64; 3],
    pub areola: [f64; 3],
    pub light: [f64; 3],
    pub brightness: f64,
    pub white_balance: [f64; 3],
    pub noise: f64,
    /// Specular highlight strength (share of white where the skin faces the light).
    pub specular: f64,
    /// Mottling: (wave vector in mm⁻¹, phase, relative amplitude).
    pub mottle: Vec<([f64; 3], f64, f64)>,
}

impl Look {
    pub fn random(rng: &mut impl Rng) -> Look {
        let tone = rng.random_range(0.85..1.1);
        let skin = [225.0 * tone, 178.0 * tone, 155.0 * tone];
        let elevation: f64 = rng.random_range(0.5..1.3);
        let azimuth: f64 = rng.random_range(0.0..TAU);
        let light = [elevation.cos() * azimuth.cos(), elevation.cos() * azimuth.sin(), elevation.sin()];
        let mottle = (0..6)
            .map(|_| {
                let k: f64 = rng.random_range(0.02..0.15);
                let a: f64 = rng.random_range(0.0..TAU);
                let b: f64 = rng.random_range(-1.0..1.0f64);
                let dir = [b.acos().sin() * a.cos(), b.acos().sin() * a.sin(), b];
                (dir.map(|c| c * k), rng.random_range(0.0..TAU), rng.random_range(0.01..0.03))
            })
            .collect();
        Look {
            skin,
            areola: [skin[0] * 0.78, skin[1] * 0.64, skin[2] * 0.62],
            light,
            brightness: rng.random_range(0.9..1.1),
            white_balance: [0, 1, 2].map(|_| rng.random_range(0.95..1.05)),
            noise: 2.5,
            specular: 0.0,
            mottle,
        }
    }
}

/// Renders the `size`×`size` texture of the chart square [-half, half]² (row 0 at the top,
/// v = 1). `codes[i]` are the sector colours of `markers[i]`, counter-clockwise from `e1`.
pub fn render(shape: &Shape, half: f64, size: u32, markers: &[Placed], codes: &[Code], radius: f64, look: &Look, seed: u64) -> image::RgbImage {
    let texel = 2.0 * half / size as f64;
    // Coarse chart grid of the markers that may cover each cell.
    let cell = 4.0 * radius;
    let cells = (2.0 * half / cell).ceil() as usize + 1;
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); cells * cells];
    let cell_of = |x: f64| (((x + half) / cell).floor().max(0.0) as usize).min(cells - 1);
    for (mi, m) in markers.iter().enumerate() {
        // Chart distances exceed surface distances by at most the chart's stretch (< 2).
        let reach = 2.0 * radius + texel;
        for gy in cell_of(m.chart[1] - reach)..=cell_of(m.chart[1] + reach) {
            for gx in cell_of(m.chart[0] - reach)..=cell_of(m.chart[0] + reach) {
                grid[gy * cells + gx].push(mi);
            }
        }
    }
    let mut img = image::RgbImage::new(size, size);
    let row_len = 3 * size as usize;
    img.as_mut().par_chunks_mut(row_len).enumerate().for_each(|(j, row)| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (j as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let cy = half - (j as f64 + 0.5) * texel;
        for i in 0..size as usize {
            let cx = -half + (i as f64 + 0.5) * texel;
            let noise: [f64; 3] = [0, 1, 2].map(|_| gaussian(&mut rng) * look.noise);
            if cx * cx + cy * cy > half * half {
                row[3 * i..3 * i + 3].copy_from_slice(&[0, 0, 0]);
                continue;
            }
            let p = shape.point(cx, cy);
            let n = shape.normal(cx, cy);
            let mut albedo = skin_albedo(shape, look, p, cx.hypot(cy));
            for &mi in &grid[cell_of(cy) * cells + cell_of(cx)] {
                let m = &markers[mi];
                let d = sub(p, m.centre);
                if dot(d, d) <= radius * radius && dot(n, m.normal) > 0.5 {
                    let a = dot(d, m.e2).atan2(dot(d, m.e1)).rem_euclid(TAU);
                    let sector = ((a / (TAU / 4.0)) as usize).min(3);
                    albedo = codes[mi][sector].rgb().map(f64::from);
                }
            }
            let facing = dot(n, look.light).max(0.0);
            let shade = 0.45 + 0.55 * facing;
            // The scanner's flash sits by its camera: the highlight is where the skin faces it.
            let highlight = if look.specular > 0.0 { 255.0 * look.specular * facing.powi(40) } else { 0.0 };
            for c in 0..3 {
                let mut value = albedo[c] * shade * look.brightness * look.white_balance[c] + noise[c];
                if highlight > 0.0 {
                    value += highlight;
                }
                row[3 * i + c] = value.round().clamp(0.0, 255.0) as u8;
            }
        }
    });
    img
}

fn skin_albedo(shape: &Shape, look: &Look, p: [f64; 3], sigma: f64) -> [f64; 3] {
    let mottle: f64 = look.mottle.iter().map(|(k, phase, amp)| amp * (dot(*k, p) + phase).sin()).sum();
    let edge = 1.5;
    let areola = ((shape.areola_radius - sigma) / edge).clamp(-1.0, 1.0) * 0.5 + 0.5;
    let nipple = ((shape.nipple_radius - sigma) / edge).clamp(-1.0, 1.0) * 0.5 + 0.5;
    [0, 1, 2].map(|c| {
        let base = look.skin[c] * (1.0 - areola) + look.areola[c] * areola;
        base * (1.0 - 0.1 * nipple) * (1.0 + mottle)
    })
}

fn gaussian(rng: &mut impl Rng) -> f64 {
    rng.sample(rand_distr::StandardNormal)
}
