//! The picture a user checks before meshing: the projected scan, each identified marker
//! outlined in green and labelled with its ID, each rejected one outlined in red with `?`.

use crate::electrodes::detect::Detection;

/// 3×5 bitmaps of the digits 0-9 and '?', one row per 3 bits.
const GLYPHS: [[u8; 5]; 11] = [
    [0b111, 0b101, 0b101, 0b101, 0b111],
    [0b010, 0b110, 0b010, 0b010, 0b111],
    [0b111, 0b001, 0b111, 0b100, 0b111],
    [0b111, 0b001, 0b111, 0b001, 0b111],
    [0b101, 0b101, 0b111, 0b001, 0b001],
    [0b111, 0b100, 0b111, 0b001, 0b111],
    [0b111, 0b100, 0b111, 0b101, 0b111],
    [0b111, 0b001, 0b010, 0b010, 0b010],
    [0b111, 0b101, 0b111, 0b101, 0b111],
    [0b111, 0b101, 0b111, 0b001, 0b111],
    [0b111, 0b001, 0b011, 0b000, 0b010],
];

fn draw_text(img: &mut image::RgbImage, text: &str, cx: i64, cy: i64, scale: i64, colour: [u8; 3]) {
    let glyphs: Vec<usize> = text.chars().map(|c| c.to_digit(10).map_or(10, |d| d as usize)).collect();
    let w = glyphs.len() as i64 * 4 * scale - scale;
    let (x0, y0) = (cx - w / 2, cy - 5 * scale / 2);
    for (n, &g) in glyphs.iter().enumerate() {
        for row in 0..5 {
            for col in 0..3 {
                if GLYPHS[g][row] >> (2 - col) & 1 == 0 {
                    continue;
                }
                for dy in -1..=scale {
                    for dx in -1..=scale {
                        // A dark halo one pixel wide keeps the label readable on any colour.
                        let inside = (0..scale).contains(&dy) && (0..scale).contains(&dx);
                        let x = x0 + (n as i64 * 4 + col as i64) * scale + dx;
                        let y = y0 + row as i64 * scale + dy;
                        if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
                            let p = img.get_pixel_mut(x as u32, y as u32);
                            if inside {
                                p.0 = colour;
                            } else if p.0 != colour {
                                p.0 = [0, 0, 0];
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Renders the overlay of `det` as an RGB image (the projected scan's size).
pub fn overlay(det: &Detection) -> image::RgbImage {
    let img = &det.image;
    let (w, h) = (img.width, img.height);
    let mut out = image::RgbImage::new(w as u32, h as u32);
    for (i, c) in img.colour.iter().enumerate() {
        out.put_pixel((i % w) as u32, (i / w) as u32, image::Rgb(if img.covered(i) { *c } else { [40, 40, 40] }));
    }
    let mut sums: Vec<(f64, f64, f64)> = vec![(0.0, 0.0, 0.0); det.region_id.len()];
    for (i, &l) in det.labels.iter().enumerate() {
        let Some(status) = det.region_id.get(l as usize).copied().flatten() else { continue };
        let (x, y) = (i % w, i / w);
        let s = &mut sums[l as usize];
        *s = (s.0 + x as f64, s.1 + y as f64, s.2 + 1.0);
        let border = x == 0 || y == 0 || x + 1 == w || y + 1 == h || [i - 1, i + 1, i - w, i + w].iter().any(|&j| det.labels[j] != l);
        if border {
            let colour = if status > 0 { [0, 255, 0] } else { [255, 0, 0] };
            for (dx, dy) in [(0i64, 0i64), (1, 0), (0, 1), (-1, 0), (0, -1)] {
                let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                if xx >= 0 && yy >= 0 && (xx as usize) < w && (yy as usize) < h {
                    out.put_pixel(xx as u32, yy as u32, image::Rgb(colour));
                }
            }
        }
    }
    let scale = (w as i64 / 400).max(2);
    for (l, status) in det.region_id.iter().enumerate() {
        let (Some(status), s) = (status, sums[l]) else { continue };
        if s.2 == 0.0 {
            continue;
        }
        let (text, colour) = if *status > 0 { (status.to_string(), [255, 255, 255]) } else { ("?".to_string(), [255, 80, 80]) };
        draw_text(&mut out, &text, (s.0 / s.2) as i64, (s.1 / s.2) as i64, scale, colour);
    }
    out
}
