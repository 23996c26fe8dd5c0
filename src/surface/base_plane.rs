//! The base plane of an open scan: fitted to its largest boundary loop (the scan's open
//! edge) and moved inward just past that loop's deepest point, so that the jagged rim is
//! cut away entirely.

use nalgebra::{Matrix3, SymmetricEigen};
use serde::Serialize;

use crate::geometry::vec3::{dot, P3};

/// Points x with `dot(normal, x - origin) >= 0` are kept.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Plane {
    pub origin: P3,
    /// Unit normal, pointing into the part that is kept.
    pub normal: P3,
}

impl Plane {
    /// From `nx, ny, nz, d` with the plane n·x = d, keeping n·x ≥ d.
    pub fn from_coefficients(c: [f64; 4]) -> Option<Plane> {
        let len = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        if !(len > 0.0 && len.is_finite() && c[3].is_finite()) {
            return None;
        }
        let n = [c[0] / len, c[1] / len, c[2] / len];
        let d = c[3] / len;
        Some(Plane { origin: n.map(|x| x * d), normal: n })
    }

    /// The plane moved by `by` along its normal.
    pub fn raised(self, by: f64) -> Plane {
        Plane { origin: [0, 1, 2].map(|k| self.origin[k] + by * self.normal[k]), normal: self.normal }
    }

    pub fn height(&self, x: P3) -> f64 {
        dot(self.normal, [x[0] - self.origin[0], x[1] - self.origin[1], x[2] - self.origin[2]])
    }

    /// `[nx, ny, nz, d]`.
    pub fn coefficients(&self) -> [f64; 4] {
        [self.normal[0], self.normal[1], self.normal[2], dot(self.normal, self.origin)]
    }
}

/// Least-squares plane through the vertices `ids` of `v`: their centroid and the unit
/// normal (direction of least spread; its sign is arbitrary).
pub fn fit_plane(v: &[P3], ids: &[u32]) -> (P3, P3) {
    let n = ids.len().max(1) as f64;
    let c = [0, 1, 2].map(|k| ids.iter().map(|&i| v[i as usize][k]).sum::<f64>() / n);
    let mut m = Matrix3::<f64>::zeros();
    for &i in ids {
        let d = [0, 1, 2].map(|k| v[i as usize][k] - c[k]);
        for a in 0..3 {
            for b in 0..3 {
                m[(a, b)] += d[a] * d[b];
            }
        }
    }
    let eig = SymmetricEigen::new(m);
    let k = (0..3usize).min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b])).unwrap_or(0);
    (c, [eig.eigenvectors[(0, k)], eig.eigenvectors[(1, k)], eig.eigenvectors[(2, k)]])
}

/// The least-squares plane of `rim` (the open edge), with its normal toward the bulk of
/// `v`, moved along the normal until every rim point is below it by `margin`.
pub fn base_plane(v: &[P3], rim: &[u32], margin: f64) -> Plane {
    let (c, mut normal) = fit_plane(v, rim);
    let bulk: f64 = v.iter().map(|x| dot(normal, [x[0] - c[0], x[1] - c[1], x[2] - c[2]])).sum();
    if bulk < 0.0 {
        normal = normal.map(|x| -x);
    }
    let plane = Plane { origin: c, normal };
    let deepest = rim.iter().map(|&i| plane.height(v[i as usize])).fold(f64::MIN, f64::max);
    let lift = deepest + margin;
    Plane { origin: [0, 1, 2].map(|k| c[k] + lift * normal[k]), normal }
}

/// Where the surface meets the plane at a shallow angle (a scan's rim of flat chest skin),
/// the kept part ends in a thin wedge between skin and cap, and no tet there can have all
/// its dihedral angles large. This raises `plane` (in steps of `step`, at most `max_rise`)
/// to the first height where, along the cut, the skin rises from the cap at `min_angle`
/// degrees or more (for 95 % of the cut's length, weighted by triangle area: a scan is
/// noisy). Returns the plane, how far it rose and the skin's angle there (degrees, the
/// 95 % one; 90 if the plane cuts nothing). If no height up to `max_rise` is steep
/// enough, the plane goes to the steepest one it passed if that is within `NEARLY` of
/// `min_angle` (phantom seed 8 reached 59.9° at its last height, seed 5 at h = 2.1 59.3°;
/// staying, they kept rims of 25-42° whose tets averaged 0.81-0.86, and seed 5's slivers),
/// and stays otherwise (fran_cut's face: 53° at most, and a plane there keeps 8 % of it).
pub fn steep_plane(v: &[P3], f: &[[u32; 3]], plane: Plane, step: f64, max_rise: f64, min_angle: f64) -> (Plane, f64, f64) {
    use crate::geometry::vec3::{cross, norm, sub};
    // The surface's own orientation may be either way: outward is the sign that makes the
    // whole open surface face away from the kept side's base (a dome over its opening).
    let normals: Vec<(P3, f64, [f64; 3])> = f
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            let n = cross(sub(b, a), sub(c, a));
            let area = 0.5 * norm(n);
            let heights = [a, b, c].map(|x| plane.height(x));
            (if area > 0.0 { n.map(|x| x / (2.0 * area)) } else { [0.0; 3] }, area, heights)
        })
        .collect();
    let sign = if normals.iter().map(|(n, a, h)| a * dot(*n, plane.normal) * f64::from(h.iter().all(|&x| x > 0.0))).sum::<f64>() < 0.0 { -1.0 } else { 1.0 };
    let limit = min_angle.to_radians().cos();
    let mut rise = 0.0;
    // The cut's angle where the plane is, and the steepest height so far: (cos, rise).
    let (mut start, mut steepest): (Option<f64>, Option<(f64, f64)>) = (None, None);
    while rise <= max_rise {
        // Triangles the plane at this height passes through: (cos of the skin's angle to
        // the cap, area).
        let mut cut: Vec<(f64, f64)> = normals
            .iter()
            .filter(|(_, _, h)| h.iter().any(|&x| x < rise) && h.iter().any(|&x| x >= rise))
            .map(|(n, a, _)| (sign * dot(*n, plane.normal), *a))
            .collect();
        cut.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: f64 = cut.iter().map(|c| c.1).sum();
        let mut acc = 0.0;
        let p95 = cut.iter().find(|c| {
            acc += c.1;
            acc >= 0.95 * total
        });
        if let Some(&(cos, _)) = p95 {
            if cos <= limit {
                return (plane.raised(rise), rise, degrees(cos));
            }
            if rise == 0.0 {
                start = Some(cos);
            }
            if steepest.is_none_or(|(least, _)| cos < least) {
                steepest = Some((cos, rise));
            }
        }
        rise += step;
    }
    match (start, steepest) {
        (Some(here), Some((cos, best))) if degrees(cos) >= (min_angle - NEARLY).max(degrees(here) + 1.0) => (plane.raised(best), best, degrees(cos)),
        (Some(here), _) => (plane, 0.0, degrees(here)),
        (None, _) => (plane, 0.0, 90.0),
    }
}

/// How far short of the wanted angle (degrees) a height may fall and still be taken.
const NEARLY: f64 = 3.0;

fn degrees(cos: f64) -> f64 {
    cos.clamp(-1.0, 1.0).acos().to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wavy_rim_gives_a_plane_above_its_highest_point() {
        // A rim round z ≈ 0 with ±1 waves; the bulk is above (z up to 10).
        let mut v: Vec<P3> = (0..64)
            .map(|i| {
                let a = i as f64 / 64.0 * std::f64::consts::TAU;
                [10.0 * a.cos(), 10.0 * a.sin(), (3.0 * a).sin()]
            })
            .collect();
        v.push([0.0, 0.0, 10.0]);
        let rim: Vec<u32> = (0..64).collect();
        let p = base_plane(&v, &rim, 0.5);
        assert!(p.normal[2] > 0.999);
        let highest = v[..64].iter().map(|x| x[2]).fold(f64::MIN, f64::max);
        assert!((p.origin[2] - (highest + 0.5)).abs() < 1e-6);
        let q = Plane::from_coefficients([0.0, 0.0, 2.0, 4.0]).unwrap();
        assert!((q.height([1.0, 1.0, 3.0]) - 1.0).abs() < 1e-12);
    }

    /// The surface swept by turning `profile` ((r, z) pairs) about the z axis in `n` steps:
    /// rings of vertices, two triangles between neighbouring rings per step.
    fn revolved(profile: &[(f64, f64)], n: usize) -> (Vec<P3>, Vec<[u32; 3]>) {
        let mut v: Vec<P3> = Vec::new();
        for &(r, z) in profile {
            for j in 0..n {
                let a = std::f64::consts::TAU * j as f64 / n as f64;
                v.push([r * a.cos(), r * a.sin(), z]);
            }
        }
        let mut f = Vec::new();
        for i in 0..profile.len() - 1 {
            for j in 0..n {
                let (a, b, c, d) = (i * n + j, i * n + (j + 1) % n, (i + 1) * n + j, (i + 1) * n + (j + 1) % n);
                f.push([a as u32, b as u32, d as u32]);
                f.push([a as u32, d as u32, c as u32]);
            }
        }
        (v, f)
    }

    /// A hat: a brim rising gently from r = 20 (z = 0) to r = 10 (z = 1), a vertical wall
    /// up to z = 10 and a flat top, as a surface of revolution.
    fn hat() -> (Vec<P3>, Vec<[u32; 3]>) {
        let mut profile: Vec<(f64, f64)> = (0..=10).map(|k| (20.0 - k as f64, 0.1 * k as f64)).collect();
        profile.extend((1..=18).map(|k| (10.0, 1.0 + 0.5 * k as f64)));
        profile.extend((1..10).map(|k| (10.0 - k as f64, 10.0)));
        revolved(&profile, 48)
    }

    #[test]
    fn a_plane_through_a_gentle_brim_rises_to_the_steep_wall() {
        let (v, f) = hat();
        let plane = Plane { origin: [0.0, 0.0, 0.3], normal: [0.0, 0.0, 1.0] };
        let (raised, rise, _) = steep_plane(&v, &f, plane, 0.1, 5.0, 60.0);
        // The brim (6° steep) ends at z = 1, where the wall (90°) begins.
        assert!(rise > 0.6 && rise <= 0.8 + 1e-9, "raised by {rise}");
        assert!((raised.origin[2] - (0.3 + rise)).abs() < 1e-12);
        // Already on the wall: no rise. Too far to reach the wall: left where it was.
        assert_eq!(steep_plane(&v, &f, Plane { origin: [0.0, 0.0, 3.0], ..plane }, 0.1, 5.0, 60.0).1, 0.0);
        assert_eq!(steep_plane(&v, &f, plane, 0.1, 0.3, 60.0).1, 0.0);
    }

    /// A bell: z = 0.1 (20 − r)² for r from 20 down to 10, a brim that steepens from 0° at
    /// z = 0 to 63° at z = 10 (the skin's angle at height z is atan(0.2 √(10 z))).
    fn bell() -> (Vec<P3>, Vec<[u32; 3]>) {
        let profile: Vec<(f64, f64)> = (0..=80)
            .map(|i| {
                let r = 20.0 - 10.0 * i as f64 / 80.0;
                (r, 0.1 * (20.0 - r) * (20.0 - r))
            })
            .collect();
        revolved(&profile, 64)
    }

    #[test]
    fn a_plane_that_nearly_reaches_steep_skin_goes_as_far_as_it_can() {
        let (v, f) = bell();
        let plane = Plane { origin: [0.0, 0.0, 0.5], normal: [0.0, 0.0, 1.0] };
        // 60° is at z = 7.5: reached within a rise of 8.
        let (_, rise, angle) = steep_plane(&v, &f, plane, 0.1, 8.0, 60.0);
        assert!((rise - 7.0).abs() < 0.35 && angle >= 60.0, "raised by {rise} to {angle}°");
        // Within a rise of 6.2 (z = 6.7: 58.5°) it goes as far as it can; within 3 (z = 3.5:
        // 50°) it stays.
        let (raised, rise, angle) = steep_plane(&v, &f, plane, 0.1, 6.2, 60.0);
        assert!(rise > 6.05 && rise <= 6.2 + 1e-9, "raised by {rise}");
        assert!((angle - 58.5).abs() < 1.0, "{angle}°");
        assert!((raised.origin[2] - (0.5 + rise)).abs() < 1e-12);
        let (_, rise, angle) = steep_plane(&v, &f, plane, 0.1, 3.0, 60.0);
        assert!(rise == 0.0 && (angle - 24.0).abs() < 2.0, "raised by {rise}, {angle}°");
    }
}
