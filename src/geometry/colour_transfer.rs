//! Colour of a surface point from a scan: texture through the triangle's corner UVs, or
//! per-vertex colours, blended by barycentric weights; and the same carried over to the
//! vertices of another surface (the fixed one) by their closest points on the scan.

use rayon::prelude::*;

use crate::geometry::projector::Projector;
use crate::geometry::vec3::P3;
use crate::mesh::SurfaceMesh;

/// Per-vertex colours for `points` from the scan's colour at their closest points;
/// `None` if the scan has no colour.
pub fn transfer_colour(scan: &SurfaceMesh, on_scan: &Projector, points: &[P3]) -> Option<Vec<[u8; 3]>> {
    if !scan.has_colour() {
        return None;
    }
    let texture = scan.texture.as_ref().map(|t| &t.image);
    Some(
        points
            .par_iter()
            .map(|&p| {
                let hit = on_scan.project(p);
                colour_at(scan, texture, hit.triangle, scan.f[hit.triangle], hit.bary)
            })
            .collect(),
    )
}

/// Colour at barycentric `w` in triangle `t` (vertices `tri`) of `mesh`; grey without colour.
pub fn colour_at(mesh: &SurfaceMesh, texture: Option<&image::RgbImage>, t: usize, tri: [u32; 3], w: [f64; 3]) -> [u8; 3] {
    if let (Some(uv), Some(img)) = (&mesh.uv, texture) {
        let c = uv[t];
        let u = w[0] * c[0][0] + w[1] * c[1][0] + w[2] * c[2][0];
        let v = w[0] * c[0][1] + w[1] * c[1][1] + w[2] * c[2][1];
        return bilinear(img, u, v);
    }
    if let Some(col) = &mesh.colour {
        let c = tri.map(|i| col[i as usize]);
        return std::array::from_fn(|k| (w[0] * c[0][k] as f64 + w[1] * c[1][k] as f64 + w[2] * c[2][k] as f64).round().clamp(0.0, 255.0) as u8);
    }
    [128, 128, 128]
}

/// Bilinear texture lookup at `(u, v)`, v up, clamped at the edges.
pub fn bilinear(img: &image::RgbImage, u: f64, v: f64) -> [u8; 3] {
    let (w, h) = img.dimensions();
    let x = (u * w as f64 - 0.5).clamp(0.0, w as f64 - 1.0);
    let y = ((1.0 - v) * h as f64 - 0.5).clamp(0.0, h as f64 - 1.0);
    let (x0, y0) = (x.floor() as u32, y.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let p = |xx, yy| img.get_pixel(xx, yy).0.map(f64::from);
    let (a, b, c, d) = (p(x0, y0), p(x1, y0), p(x0, y1), p(x1, y1));
    std::array::from_fn(|k| {
        let top = a[k] * (1.0 - fx) + b[k] * fx;
        let bottom = c[k] * (1.0 - fx) + d[k] * fx;
        (top * (1.0 - fy) + bottom * fy).round() as u8
    })
}
