//! Azimuthal equidistant projection of the coloured surface about the breast's axis: a
//! surface point at angle θ from the axis and azimuth φ lands at radius ρ0·θ in direction φ.
//! Near the nipple (θ ≈ 0) nothing is torn; towards the base (θ ≈ 90°) a marker is at most
//! stretched π/2 around the circle, never cut, and every pixel keeps the 3D point it shows,
//! so measurements are made on the surface, not in the picture. Seen from outside: `e1` to
//! the right, `e2` up, so counter-clockwise in the image is counter-clockwise on the skin.

use crate::electrodes::frame::Frame;
use crate::geometry::colour_transfer::colour_at;
use crate::mesh::SurfaceMesh;

pub const NO_TRIANGLE: u32 = u32::MAX;

/// The projected image: per pixel its sRGB colour, the triangle it shows and the 3D point.
#[derive(Debug, Clone)]
pub struct Projected {
    pub width: usize,
    pub height: usize,
    /// Millimetres (scan units) per pixel at distance ρ0 from the centre.
    pub pixel: f64,
    pub colour: Vec<[u8; 3]>,
    pub triangle: Vec<u32>,
    pub point: Vec<[f32; 3]>,
}

impl Projected {
    pub fn covered(&self, i: usize) -> bool {
        self.triangle[i] != NO_TRIANGLE
    }
}

/// Surface points farther than this from the axis (radians) are not drawn.
const MAX_THETA: f64 = 2.4;

fn map(frame: &Frame, p: [f64; 3]) -> (f64, f64, f64) {
    let d = [p[0] - frame.origin[0], p[1] - frame.origin[1], p[2] - frame.origin[2]];
    let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-12);
    let dot = |a: [f64; 3]| d[0] * a[0] + d[1] * a[1] + d[2] * a[2];
    let theta = (dot(frame.axis) / r).clamp(-1.0, 1.0).acos();
    let (x, y) = (dot(frame.e1), dot(frame.e2));
    let s = (x * x + y * y).sqrt();
    let (c, sn) = if s > 0.0 { (x / s, y / s) } else { (1.0, 0.0) };
    (frame.rho0 * theta * c, frame.rho0 * theta * sn, theta)
}

/// Pixels from the image's centre to its edge: the farthest angle mapped, two to spare (in
/// f64, so that a scan in the wrong units cannot overflow it before it is checked).
fn half_side(mapped: &[(f64, f64, f64)], frame: &Frame, pixel: f64) -> f64 {
    let theta_max = mapped.iter().map(|m| m.2).fold(0.0, f64::max).min(MAX_THETA);
    (frame.rho0 * theta_max / pixel).ceil() + 2.0
}

/// The side (pixels) of `mesh`'s image at `pixel` mm per pixel, without making it.
pub fn image_side(mesh: &SurfaceMesh, frame: &Frame, pixel: f64) -> f64 {
    let mapped: Vec<(f64, f64, f64)> = mesh.v.iter().map(|&p| map(frame, p)).collect();
    2.0 * half_side(&mapped, frame, pixel) + 1.0
}

/// Projects `mesh` (with per-vertex colour or a texture) at `pixel` mm per pixel; with
/// `only`, just the triangles it marks.
pub fn project(mesh: &SurfaceMesh, frame: &Frame, pixel: f64, only: Option<&[bool]>) -> Projected {
    let mapped: Vec<(f64, f64, f64)> = mesh.v.iter().map(|&p| map(frame, p)).collect();
    let radius = half_side(&mapped, frame, pixel) as usize;
    let (width, height) = (2 * radius + 1, 2 * radius + 1);
    let n = width * height;
    let mut out = Projected { width, height, pixel, colour: vec![[0; 3]; n], triangle: vec![NO_TRIANGLE; n], point: vec![[0.0; 3]; n] };
    let mut depth = vec![f32::INFINITY; n];
    let to_px = |m: &(f64, f64, f64)| (radius as f64 + m.0 / pixel, radius as f64 - m.1 / pixel);
    let texture = mesh.texture.as_ref().map(|t| &t.image);
    for (t, tri) in mesh.f.iter().enumerate() {
        if only.is_some_and(|o| !o[t]) {
            continue;
        }
        let m = tri.map(|i| mapped[i as usize]);
        if m.iter().any(|x| x.2 > MAX_THETA) {
            continue;
        }
        let p = m.map(|x| to_px(&x));
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        if area.abs() < 1e-12 {
            continue;
        }
        let x0 = p.iter().map(|q| q.0).fold(f64::MAX, f64::min).floor().max(0.0) as usize;
        let x1 = (p.iter().map(|q| q.0).fold(f64::MIN, f64::max).ceil() as usize).min(width - 1);
        let y0 = p.iter().map(|q| q.1).fold(f64::MAX, f64::min).floor().max(0.0) as usize;
        let y1 = (p.iter().map(|q| q.1).fold(f64::MIN, f64::max).ceil() as usize).min(height - 1);
        let xyz = tri.map(|i| mesh.v[i as usize]);
        let dist = xyz.map(|q| ((q[0] - frame.origin[0]).powi(2) + (q[1] - frame.origin[1]).powi(2) + (q[2] - frame.origin[2]).powi(2)).sqrt());
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w1 = ((px - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (py - p[0].1)) / area;
                let w2 = ((p[1].0 - p[0].0) * (py - p[0].1) - (px - p[0].0) * (p[1].1 - p[0].1)) / area;
                let w0 = 1.0 - w1 - w2;
                let eps = -1e-9;
                if w0 < eps || w1 < eps || w2 < eps {
                    continue;
                }
                let w = [w0, w1, w2];
                let i = y * width + x;
                // The surface nearest the centre wins (a fold behind it is hidden).
                let d = (w0 * dist[0] + w1 * dist[1] + w2 * dist[2]) as f32;
                if d >= depth[i] {
                    continue;
                }
                depth[i] = d;
                out.triangle[i] = t as u32;
                out.point[i] = std::array::from_fn(|k| (w0 * xyz[0][k] + w1 * xyz[1][k] + w2 * xyz[2][k]) as f32);
                out.colour[i] = colour_at(mesh, texture, t, *tri, w);
            }
        }
    }
    out
}
