//! `quality.png`: radius-ratio histograms of the first and the final triangulation side by
//! side (the paper's Figure 8 d-e), 20 bins over [0, 1], bar heights as shares of tets.

use std::path::Path;

use crate::io::error::IoError;
use crate::io::texture::{write_image, ImageFormat};

fn histogram(values: &[f64]) -> [f64; 20] {
    let mut h = [0.0; 20];
    for &v in values {
        h[((v * 20.0) as usize).min(19)] += 1.0;
    }
    let n = values.len().max(1) as f64;
    h.map(|c| c / n)
}

/// Writes the radius-ratio histograms of the first and the final mesh.
pub fn write_quality_png(path: &Path, first: &[f64], last: &[f64]) -> Result<(), IoError> {
    let (w, h) = (820u32, 320u32);
    let mut img = image::RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    let panels = [(histogram(first), [150, 150, 150], 10u32), (histogram(last), [40, 110, 200], 420u32)];
    let top = panels.iter().flat_map(|p| p.0).fold(0.0, f64::max).max(1e-9);
    for (hist, colour, x0) in panels {
        // Axis.
        for x in x0..x0 + 390 {
            img.put_pixel(x, h - 20, image::Rgb([0, 0, 0]));
        }
        for (b, share) in hist.iter().enumerate() {
            let bar = ((share / top) * (h as f64 - 40.0)) as u32;
            for x in x0 + 2 + b as u32 * 19..x0 + b as u32 * 19 + 18 {
                for y in (h - 20 - bar)..(h - 20) {
                    img.put_pixel(x, y, image::Rgb(colour));
                }
            }
        }
        // Ticks at 0, 0.5 and 1.
        for tick in [0u32, 190, 380] {
            for y in h - 20..h - 12 {
                img.put_pixel(x0 + tick.min(389), y, image::Rgb([0, 0, 0]));
            }
        }
    }
    write_image(path, &img, ImageFormat::Png)
}
