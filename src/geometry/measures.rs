//! Measures of a single tet, shared by the predicates' tests and the quality code.

use crate::geometry::vec3::{cross, dot, sub, P3};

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
