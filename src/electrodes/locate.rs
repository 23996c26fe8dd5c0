//! From a region of marker pixels to a disc on the surface: its area, centre (the
//! area-weighted centroid of the 3D points the pixels show, moved onto the surface), normal
//! and radius (√(area/π): a disc of chord radius r on a sphere has area exactly πr²).

use super::projection::Projected;
use crate::mesh::SurfaceMesh;
use crate::surface::closest_point::closest_point;

type P3 = [f64; 3];

#[derive(Debug, Clone, PartialEq)]
pub struct Disc {
    pub centre: P3,
    pub normal: P3,
    pub radius: f64,
    pub area: f64,
    /// Some pixel of the region borders on a pixel no surface covers (a hole, the scan's edge).
    pub cut: bool,
}

fn f64p(p: [f32; 3]) -> P3 {
    p.map(f64::from)
}

fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: P3, b: P3) -> P3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: P3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Surface area a pixel shows, from its neighbours' 3D points (mean of the four
/// one-sided estimates that exist).
pub fn pixel_area(img: &Projected, i: usize) -> f64 {
    let (x, y) = (i % img.width, i / img.width);
    let p = f64p(img.point[i]);
    let at = |xx: i64, yy: i64| {
        if xx < 0 || yy < 0 || xx as usize >= img.width || yy as usize >= img.height {
            return None;
        }
        let j = yy as usize * img.width + xx as usize;
        img.covered(j).then(|| f64p(img.point[j]))
    };
    let (x, y) = (x as i64, y as i64);
    let mut sum = 0.0;
    let mut n = 0;
    for (dx, dy) in [(1, 1), (-1, 1), (1, -1), (-1, -1)] {
        if let (Some(a), Some(b)) = (at(x + dx, y), at(x, y + dy)) {
            sum += norm(cross(sub(a, p), sub(b, p)));
            n += 1;
        }
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

pub fn disc(mesh: &SurfaceMesh, img: &Projected, pixels: &[usize], origin: P3) -> Disc {
    let mut area = 0.0;
    let mut c = [0.0; 3];
    let mut cut = false;
    let mut tris: Vec<usize> = Vec::new();
    for &i in pixels {
        let a = pixel_area(img, i);
        let p = f64p(img.point[i]);
        for k in 0..3 {
            c[k] += a * p[k];
        }
        area += a;
        tris.push(img.triangle[i] as usize);
        let (x, y) = (i % img.width, i / img.width);
        let edge = x == 0 || y == 0 || x + 1 == img.width || y + 1 == img.height;
        if edge || [i - 1, i + 1, i - img.width, i + img.width].iter().any(|&j| !img.covered(j)) {
            cut = true;
        }
    }
    let centroid = if area > 0.0 { c.map(|x| x / area) } else { f64p(img.point[pixels[0]]) };
    tris.sort_unstable();
    tris.dedup();
    let centre = closest_point(centroid, &mesh.v, &mesh.f, tris.iter().copied()).map_or(centroid, |(q, _)| q);
    let mut n = [0.0; 3];
    for &t in &tris {
        let [a, b, cc] = mesh.f[t].map(|i| mesh.v[i as usize]);
        let tn = cross(sub(b, a), sub(cc, a));
        // Orientation of the scan's triangles is not trusted: each counts facing outward.
        let out = sub(a, origin);
        let s = if tn[0] * out[0] + tn[1] * out[1] + tn[2] * out[2] < 0.0 { -1.0 } else { 1.0 };
        for k in 0..3 {
            n[k] += s * tn[k];
        }
    }
    let len = norm(n).max(1e-300);
    Disc { centre, normal: n.map(|x| x / len), radius: (area / std::f64::consts::PI).sqrt(), area, cut }
}
