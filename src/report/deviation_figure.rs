//! `deviation.png`: the fixed surface coloured by its distance to the scan (mm), seen from
//! the front (down the base plane's normal) and from the side, with a colour bar; grey where
//! the surface is not the scan (the cap, filled holes).

use plotters::prelude::*;

use crate::geometry::vec3::{cross, dot, norm, sub, P3};
use crate::report::figure::{drawing_error, text, Canvas};

/// Viridis by five stops, as report.html draws it.
const VIRIDIS: [[f64; 3]; 5] = [[0.267, 0.005, 0.329], [0.231, 0.322, 0.545], [0.128, 0.567, 0.551], [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]];

/// The colour map at `t` in [0, 1].
pub fn viridis(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let k = (t.floor() as usize).min(VIRIDIS.len() - 2);
    let f = t - k as f64;
    [0, 1, 2].map(|i| (255.0 * (VIRIDIS[k][i] + f * (VIRIDIS[k + 1][i] - VIRIDIS[k][i]))).round() as u8)
}

const UNMEASURED: [u8; 3] = [150, 150, 150];
const BACKGROUND: [u8; 3] = [255, 255, 255];

/// A z-buffered picture of `(v, f)` looking along `-toward` (orthographic), `side` pixels
/// square, each triangle coloured by its value (grey if unmeasured) and shaded by its
/// facing. (A fixed surface's vertices lie on the scan; its triangles' centres show how far
/// it strays.)
fn render(v: &[P3], f: &[[u32; 3]], values: &[f64], largest: f64, toward: P3, side: u32) -> image::RgbImage {
    let up0 = if toward[2].abs() < 0.9 { [0.0, 0.0, 1.0] } else { [0.0, 1.0, 0.0] };
    let right = cross(up0, toward);
    let right = right.map(|x| x / norm(right));
    let up = cross(toward, right);
    let uv: Vec<(f64, f64, f64)> = v.iter().map(|&p| (dot(p, right), dot(p, up), dot(p, toward))).collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &(x, y, _) in &uv {
        lo = [lo[0].min(x), lo[1].min(y)];
        hi = [hi[0].max(x), hi[1].max(y)];
    }
    let scale = 0.94 * side as f64 / (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-12);
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let to_px = |(x, y, z): (f64, f64, f64)| (0.5 * side as f64 + (x - centre[0]) * scale, 0.5 * side as f64 - (y - centre[1]) * scale, z);
    let mut img = image::RgbImage::from_pixel(side, side, image::Rgb(BACKGROUND));
    let mut depth = vec![f64::NEG_INFINITY; (side * side) as usize];
    for (t, &value) in f.iter().zip(values) {
        let [a, b, c] = t.map(|i| to_px(uv[i as usize]));
        let normal = cross(sub(v[t[1] as usize], v[t[0] as usize]), sub(v[t[2] as usize], v[t[0] as usize]));
        let facing = (dot(normal, toward) / norm(normal).max(1e-300)).abs();
        let light = 0.45 + 0.55 * facing;
        let colour = if value.is_nan() { UNMEASURED } else { viridis(value / largest) };
        let area = (b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1);
        if area.abs() < 1e-12 {
            continue;
        }
        let (x0, x1) = (a.0.min(b.0).min(c.0).floor().max(0.0) as u32, (a.0.max(b.0).max(c.0).ceil() as u32).min(side - 1));
        let (y0, y1) = (a.1.min(b.1).min(c.1).floor().max(0.0) as u32, (a.1.max(b.1).max(c.1).ceil() as u32).min(side - 1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w1 = ((px - a.0) * (c.1 - a.1) - (c.0 - a.0) * (py - a.1)) / area;
                let w2 = ((b.0 - a.0) * (py - a.1) - (px - a.0) * (b.1 - a.1)) / area;
                let w0 = 1.0 - w1 - w2;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * a.2 + w1 * b.2 + w2 * c.2;
                let k = (y * side + x) as usize;
                if z <= depth[k] {
                    continue;
                }
                depth[k] = z;
                img.put_pixel(x, y, image::Rgb(colour.map(|c| (c as f64 * light) as u8)));
            }
        }
    }
    img
}

/// The figure of `values` (per triangle of `(v, f)`, NaN where not measured) seen down
/// `front` (the base plane's normal, toward the apex) and from the side.
pub fn deviation_figure(v: &[P3], f: &[[u32; 3]], values: &[f64], front: P3, allowed: f64) -> Result<image::RgbImage, std::io::Error> {
    let largest = values.iter().copied().filter(|x| !x.is_nan()).fold(0.0, f64::max).max(1e-12);
    let side = 560;
    let front = front.map(|x| x / norm(front).max(1e-300));
    let across = if front[2].abs() < 0.9 { [0.0, 0.0, 1.0] } else { [0.0, 1.0, 0.0] };
    let side_view = cross(front, across);
    let side_view = side_view.map(|x| x / norm(side_view));
    let views = [render(v, f, values, largest, front, side), render(v, f, values, largest, side_view, side)];
    let mut frame = image::RgbImage::from_pixel(2 * side + 170, side + 90, image::Rgb(BACKGROUND));
    image::imageops::replace(&mut frame, &views[0], 0, 70);
    image::imageops::replace(&mut frame, &views[1], side as i64, 70);
    // The colour bar, top = the largest distance.
    let (bx, by, bh) = (2 * side + 30, 90u32, side - 40);
    for y in 0..bh {
        let c = viridis(1.0 - y as f64 / (bh - 1) as f64);
        for x in bx..bx + 24 {
            frame.put_pixel(x, by + y, image::Rgb(c));
        }
    }
    let mut canvas = Canvas::from_image(frame);
    {
        let root = canvas.area();
        let black = text(17.0, BLACK);
        root.draw_text("Distance from the fixed surface to the scan (mm)", &text(24.0, BLACK), (12, 8)).map_err(drawing_error)?;
        root.draw_text(
            &format!("largest {largest:.3} mm, allowed {allowed:.3} mm (0.1 h + 4σ); grey: not scanned (the cap, filled holes)"),
            &text(16.0, BLACK),
            (12, 40),
        )
        .map_err(drawing_error)?;
        root.draw_text("front: down the base plane's normal", &black, (12, side as i32 + 66)).map_err(drawing_error)?;
        root.draw_text("side: across it", &black, (side as i32 + 12, side as i32 + 66)).map_err(drawing_error)?;
        root.draw_text("mm", &black, (bx as i32, by as i32 - 24)).map_err(drawing_error)?;
        for k in 0..=4 {
            let y = by as i32 + ((bh - 1) as f64 * k as f64 / 4.0) as i32;
            let value = largest * (1.0 - k as f64 / 4.0);
            root.draw(&PathElement::new([(bx as i32 + 24, y), (bx as i32 + 30, y)], BLACK)).map_err(drawing_error)?;
            root.draw_text(&format!("{value:.3}"), &text(15.0, BLACK), (bx as i32 + 34, y - 8)).map_err(drawing_error)?;
        }
        root.present().map_err(drawing_error)?;
    }
    Ok(canvas.into_image())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sphere_is_drawn_round_in_the_colours_of_its_values() {
        let s = crate::geometry::icosphere::icosphere(10.0, 3);
        // The upper half measured (its height as the value), the lower not.
        let values: Vec<f64> = s.f.iter().map(|t| t.iter().map(|&i| s.v[i as usize][2]).sum::<f64>() / 3.0).map(|z| if z > 0.0 { z } else { f64::NAN }).collect();
        let img = render(&s.v, &s.f, &values, 10.0, [1.0, 0.0, 0.0], 200);
        // A disc: the centre drawn, the corners not; the top brighter (yellow) than the
        // bottom (grey: unmeasured).
        assert_ne!(img.get_pixel(100, 100).0, BACKGROUND);
        assert_eq!(img.get_pixel(2, 2).0, BACKGROUND);
        // Near the top (value 8.5 of 10) the map's green-yellow; just above the middle (1.1)
        // its purple; below, grey.
        let (top, low, bottom) = (img.get_pixel(100, 20).0, img.get_pixel(100, 88).0, img.get_pixel(100, 180).0);
        assert!(top[1] as i32 > top[2] as i32 + 50, "{top:?}");
        assert!(low[2] as i32 > low[1] as i32 + 20, "{low:?}");
        assert!(bottom[0] == bottom[1] && bottom[1] == bottom[2], "{bottom:?}");
        let covered = img.pixels().filter(|p| p.0 != BACKGROUND).count() as f64;
        let disc = std::f64::consts::PI * 94.0 * 94.0;
        assert!((covered / disc - 1.0).abs() < 0.03, "{covered} pixels of a disc of {disc}");
    }
}
