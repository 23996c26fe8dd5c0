//! Measures of a single triangle or tet, shared by the stages.

use crate::geometry::vec3::{cross, dot, norm, sub, P3};

/// Signed volume of tet `(a, b, c, d)`.
pub fn volume(a: P3, b: P3, c: P3, d: P3) -> f64 {
    dot(sub(b, a), cross(sub(c, a), sub(d, a))) / 6.0
}

/// 12·V·(o − a) for tet (a, b, c, d) of volume V and circumcentre o: |u|²(v×w) + |v|²(w×u) +
/// |w|²(u×v) with u, v, w the edges from a. No division, so it is finite for a flat tet.
pub fn circumcentre_numerator(a: P3, b: P3, c: P3, d: P3) -> P3 {
    let (u, v, w) = (sub(b, a), sub(c, a), sub(d, a));
    let (vw, wu, uv) = (cross(v, w), cross(w, u), cross(u, v));
    let (su, sv, sw) = (dot(u, u), dot(v, v), dot(w, w));
    [0, 1, 2].map(|k| su * vw[k] + sv * wu[k] + sw * uv[k])
}

/// The smallest angle of triangle (a, b, c), in degrees.
pub fn min_angle(a: P3, b: P3, c: P3) -> f64 {
    let ang = |p: P3, q: P3, r: P3| {
        let (u, w) = (sub(q, p), sub(r, p));
        let c = dot(u, w) / (norm(u) * norm(w));
        c.clamp(-1.0, 1.0).acos().to_degrees()
    };
    ang(a, b, c).min(ang(b, c, a)).min(ang(c, a, b))
}

/// Area of triangle `t` of `v`.
pub fn triangle_area(v: &[P3], t: [u32; 3]) -> f64 {
    let [a, b, c] = t.map(|i| v[i as usize]);
    0.5 * norm(cross(sub(b, a), sub(c, a)))
}

/// Centroid of triangle `t` of `v`.
pub fn triangle_centroid(v: &[P3], t: [u32; 3]) -> P3 {
    let [a, b, c] = t.map(|i| v[i as usize]);
    [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0)
}
