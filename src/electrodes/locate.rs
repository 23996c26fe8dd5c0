//! From a region of marker pixels to a disc on the surface: its area, centre (the
//! area-weighted centroid of the 3D points the pixels show, moved onto the surface), normal
//! and radius (√(area/π): a disc of chord radius r on a sphere has area exactly πr²).

use crate::electrodes::projection::Projected;
use crate::geometry::closest_point::closest_point;
use crate::geometry::vec3::{cross, norm, sub};
use crate::mesh::SurfaceMesh;

use crate::geometry::vec3::P3;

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

/// Surface area a pixel shows, from its neighbours' 3D points (mean of the four
/// one-sided estimates that exist); with `onto`, the area projected onto the plane of that
/// unit normal (which the scan's surface noise does not inflate).
pub fn pixel_area(img: &Projected, i: usize, onto: Option<P3>) -> f64 {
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
            let c = cross(sub(a, p), sub(b, p));
            sum += match onto {
                Some(n) => (c[0] * n[0] + c[1] * n[1] + c[2] * n[2]).abs(),
                None => norm(c),
            };
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        sum / n as f64
    }
}

/// The disc a region shows; `outward`: the scan's triangles turned outward (as
/// [`crate::geometry::orient::orient_away_from`] turns them), for its normal.
pub fn disc(mesh: &SurfaceMesh, img: &Projected, pixels: &[usize], outward: &[[u32; 3]]) -> Disc {
    let mut area = 0.0;
    let mut c = [0.0; 3];
    let mut cut = false;
    let mut tris: Vec<usize> = Vec::new();
    for &i in pixels {
        let a = pixel_area(img, i, None);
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
        let [a, b, cc] = outward[t].map(|i| mesh.v[i as usize]);
        let tn = cross(sub(b, a), sub(cc, a));
        for k in 0..3 {
            n[k] += tn[k];
        }
    }
    let len = norm(n).max(1e-300);
    Disc { centre, normal: n.map(|x| x / len), radius: (area / std::f64::consts::PI).sqrt(), area, cut }
}

/// The marker's area in its tangent plane (a 5 mm disc on a 50 mm sphere: 0.25 % less
/// than on the surface, while 0.1 mm of scan noise adds 1-2 % to surface area), with
/// sub-pixel edges: each pixel in or near the region counts by the
/// share α of marker colour in it, unmixed against the local skin colour (pixel = α·sector
/// colour + (1 − α)·skin), so that blur, compression and interpolated vertex colours do not
/// bias the radius. `sector_of` gives a pixel's sector (0..4) or None outside the disc.
pub fn unmixed_area(
    img: &Projected,
    region: &[usize],
    linear: &[[f32; 3]],
    skin: &[[f32; 3]],
    sector_of: impl Fn(usize) -> Option<usize>,
    reach: usize,
    normal: P3,
) -> f64 {
    // Mean colour of each sector, from the region's own pixels.
    let mut mean = [[0f64; 4]; 4];
    for &i in region {
        if let Some(k) = sector_of(i) {
            for c in 0..3 {
                mean[k][c] += linear[i][c] as f64;
            }
            mean[k][3] += 1.0;
        }
    }
    let mut near: Vec<usize> = Vec::with_capacity(region.len() * 2);
    let mut seen = crate::hash::set_with_capacity(region.len() * 2);
    let r = reach as i64;
    for &i in region {
        let (x, y) = ((i % img.width) as i64, (i / img.width) as i64);
        for dy in -r..=r {
            for dx in -r..=r {
                let (xx, yy) = (x + dx, y + dy);
                if xx >= 0 && yy >= 0 && (xx as usize) < img.width && (yy as usize) < img.height {
                    let j = yy as usize * img.width + xx as usize;
                    if img.covered(j) && seen.insert(j) {
                        near.push(j);
                    }
                }
            }
        }
    }
    let mut area = 0.0;
    for j in near {
        let Some(k) = sector_of(j) else { continue };
        if mean[k][3] == 0.0 {
            continue;
        }
        let m: [f64; 3] = std::array::from_fn(|c| mean[k][c] / mean[k][3]);
        let s: [f64; 3] = skin[j].map(f64::from);
        let p: [f64; 3] = linear[j].map(f64::from);
        let ms: [f64; 3] = std::array::from_fn(|c| m[c] - s[c]);
        let den = ms[0] * ms[0] + ms[1] * ms[1] + ms[2] * ms[2];
        if den <= 1e-12 {
            continue;
        }
        let alpha = ((0..3).map(|c| (p[c] - s[c]) * ms[c]).sum::<f64>() / den).clamp(0.0, 1.0);
        area += alpha * pixel_area(img, j, Some(normal));
    }
    area
}
