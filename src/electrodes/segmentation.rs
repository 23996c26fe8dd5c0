//! Colour segmentation of the projected image into the 8 palette colours and skin.
//!
//! A scanner's colours are the printed ones times the light (shading, brightness) and the
//! white balance, per channel. Dividing each pixel by the local skin colour (estimated from
//! skin pixels around it) removes both; multiplying by the skin's albedo, fitted from the
//! marker pixels themselves, gives an estimate of the printed colour, which is classified
//! by the nearest palette colour (or skin) in CIELAB.

use rayon::prelude::*;

use crate::electrodes::lab::{delta_e2, linear_table, linear_to_lab, to_linear};
use crate::electrodes::palette::PALETTE;
use crate::electrodes::projection::Projected;

pub const SKIN: u8 = 8;
pub const NONE: u8 = 255;

/// A class per pixel: 0..8 a palette colour (palette order), [`SKIN`], or [`NONE`].
#[derive(Debug, Clone)]
pub struct Segmented {
    pub class: Vec<u8>,
    /// Fitted skin albedo (linear RGB).
    pub skin_albedo: [f32; 3],
    /// Each pixel's colour in linear RGB, and the local skin colour under the same light.
    pub linear: Vec<[f32; 3]>,
    pub local_skin: Vec<[f32; 3]>,
}

/// Segments `img`; `block` is the size (pixels) over which the light is taken as constant,
/// about a marker's diameter.
pub fn segment(img: &Projected, block: usize) -> Segmented {
    let lin = linear_table();
    let n = img.width * img.height;
    let linear: Vec<[f32; 3]> = img.colour.iter().map(|c| c.map(|x| lin[x as usize])).collect();
    let chroma = |c: [f32; 3]| {
        let s = c[0] + c[1] + c[2] + 1e-6;
        [c[0] / s, c[1] / s, c[2] / s]
    };
    // Skin is most of the picture: its median chromaticity.
    let mut samples: Vec<[f32; 3]> = (0..n).step_by(7).filter(|&i| img.covered(i)).map(|i| chroma(linear[i])).collect();
    let median = |k: usize, s: &mut Vec<[f32; 3]>| {
        let mid = s.len() / 2;
        s.select_nth_unstable_by(mid, |a, b| a[k].total_cmp(&b[k]));
        s[mid][k]
    };
    let skin_chroma = if samples.is_empty() { [0.4, 0.3, 0.3] } else { [median(0, &mut samples), median(1, &mut samples), median(2, &mut samples)] };
    let is_skin_like = |c: [f32; 3]| {
        let q = chroma(c);
        c[0] + c[1] + c[2] > 0.03 && (0..3).all(|k| (q[k] - skin_chroma[k]).abs() < 0.07)
    };
    let local = local_skin(img, &linear, block, &is_skin_like);

    // Fit the skin albedo so that marker pixels land on palette colours; start from a typical one.
    let palette_lin: Vec<[f32; 3]> = PALETTE.iter().map(|p| p.rgb().map(to_linear)).collect();
    let palette_lab: Vec<[f32; 3]> = palette_lin.iter().map(|&c| linear_to_lab(c)).collect();
    let mut albedo = [225u8, 178, 155].map(to_linear);
    let mut class = vec![NONE; n];
    for round in 0..4 {
        let skin_lab = linear_to_lab(albedo);
        class.par_iter_mut().enumerate().for_each(|(i, c)| {
            if !img.covered(i) {
                *c = NONE;
                return;
            }
            let est: [f32; 3] = std::array::from_fn(|k| linear[i][k] / local[i][k].max(1e-4) * albedo[k]);
            let lab = linear_to_lab(est);
            let mut best = (delta_e2(lab, skin_lab), SKIN);
            for (j, p) in palette_lab.iter().enumerate() {
                let d = delta_e2(lab, *p);
                if d < best.0 {
                    best = (d, j as u8);
                }
            }
            *c = best.1;
        });
        if round == 3 {
            break;
        }
        // Least squares per channel: printed ≈ albedo · (measured / local skin).
        let mut num = [0f64; 3];
        let mut den = [0f64; 3];
        for i in (0..n).filter(|&i| class[i] < SKIN) {
            let p = palette_lin[class[i] as usize];
            for k in 0..3 {
                let r = linear[i][k] / local[i][k].max(1e-4);
                num[k] += (p[k] * r) as f64;
                den[k] += (r * r) as f64;
            }
        }
        if den.iter().all(|&d| d > 0.0) {
            albedo = std::array::from_fn(|k| ((num[k] / den[k]) as f32).clamp(0.05, 1.0));
        }
    }
    Segmented { class, skin_albedo: albedo, linear, local_skin: local }
}

/// The skin colour under the local light at each pixel: the mean of skin-like pixels per
/// block, blocks without skin filled from their neighbours, bilinear between block centres.
fn local_skin(img: &Projected, linear: &[[f32; 3]], block: usize, is_skin: &impl Fn([f32; 3]) -> bool) -> Vec<[f32; 3]> {
    let block = block.max(4);
    let (bw, bh) = (img.width.div_ceil(block), img.height.div_ceil(block));
    let mut sum = vec![[0f64; 4]; bw * bh];
    for y in 0..img.height {
        for x in 0..img.width {
            let i = y * img.width + x;
            if img.covered(i) && is_skin(linear[i]) {
                let b = &mut sum[(y / block) * bw + x / block];
                for k in 0..3 {
                    b[k] += linear[i][k] as f64;
                }
                b[3] += 1.0;
            }
        }
    }
    let min_count = (block * block / 10) as f64;
    let mut cells: Vec<Option<[f32; 3]>> = sum.iter().map(|s| (s[3] >= min_count).then(|| [0, 1, 2].map(|k| (s[k] / s[3]) as f32))).collect();
    // Grow the known cells into the unknown ones, one ring at a time.
    for _ in 0..bw.max(bh) {
        if cells.iter().all(Option::is_some) {
            break;
        }
        let prev = cells.clone();
        for by in 0..bh {
            for bx in 0..bw {
                if prev[by * bw + bx].is_some() {
                    continue;
                }
                let mut acc = [0f32; 3];
                let mut m = 0;
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (nx, ny) = (bx as i64 + dx, by as i64 + dy);
                        if nx >= 0 && ny >= 0 && (nx as usize) < bw && (ny as usize) < bh {
                            if let Some(c) = prev[ny as usize * bw + nx as usize] {
                                for k in 0..3 {
                                    acc[k] += c[k];
                                }
                                m += 1;
                            }
                        }
                    }
                }
                if m > 0 {
                    cells[by * bw + bx] = Some(acc.map(|a| a / m as f32));
                }
            }
        }
    }
    let cells: Vec<[f32; 3]> = cells.into_iter().map(|c| c.unwrap_or([0.5, 0.4, 0.35])).collect();
    let mut out = vec![[0f32; 3]; img.width * img.height];
    out.par_chunks_mut(img.width).enumerate().for_each(|(y, row)| {
        let fy = ((y as f32 + 0.5) / block as f32 - 0.5).clamp(0.0, (bh - 1) as f32);
        let (y0, ty) = (fy.floor() as usize, fy.fract());
        let y1 = (y0 + 1).min(bh - 1);
        for (x, o) in row.iter_mut().enumerate() {
            let fx = ((x as f32 + 0.5) / block as f32 - 0.5).clamp(0.0, (bw - 1) as f32);
            let (x0, tx) = (fx.floor() as usize, fx.fract());
            let x1 = (x0 + 1).min(bw - 1);
            *o = std::array::from_fn(|k| {
                let a = cells[y0 * bw + x0][k] * (1.0 - tx) + cells[y0 * bw + x1][k] * tx;
                let b = cells[y1 * bw + x0][k] * (1.0 - tx) + cells[y1 * bw + x1][k] * tx;
                a * (1.0 - ty) + b * ty
            });
        }
    });
    out
}
