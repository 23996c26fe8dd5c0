//! Closest point on a triangle (Ericson, Real-Time Collision Detection, 5.1.5).

use crate::geometry::vec3::{dot, sub};

use crate::geometry::vec3::P3;

fn add_scaled(a: P3, u: P3, s: f64, v: P3, t: f64) -> P3 {
    [a[0] + s * u[0] + t * v[0], a[1] + s * u[1] + t * v[1], a[2] + s * u[2] + t * v[2]]
}

/// The point of triangle `(a, b, c)` nearest to `p`.
pub fn closest_point_on_triangle(p: P3, a: P3, b: P3, c: P3) -> P3 {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return add_scaled(a, ab, d1 / (d1 - d3), ac, 0.0);
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return add_scaled(a, ab, 0.0, ac, d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return add_scaled(b, sub(c, b), w, [0.0; 3], 0.0);
    }
    let denom = 1.0 / (va + vb + vc);
    add_scaled(a, ab, vb * denom, ac, vc * denom)
}

/// The nearest point to `p` on the triangles `candidates` of `(v, f)`, with its triangle.
pub fn closest_point(p: P3, v: &[P3], f: &[[u32; 3]], candidates: impl IntoIterator<Item = usize>) -> Option<(P3, usize)> {
    let mut best: Option<(f64, P3, usize)> = None;
    for t in candidates {
        let [a, b, c] = f[t].map(|i| v[i as usize]);
        let q = closest_point_on_triangle(p, a, b, c);
        let d = dot(sub(p, q), sub(p, q));
        if best.is_none_or(|b| d < b.0) {
            best = Some((d, q, t));
        }
    }
    best.map(|b| (b.1, b.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_of_the_triangle() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let q = closest_point_on_triangle([0.2, 0.2, 5.0], a, b, c);
        assert!((q[0] - 0.2).abs() < 1e-12 && (q[1] - 0.2).abs() < 1e-12 && q[2] == 0.0);
        assert_eq!(closest_point_on_triangle([-1.0, -1.0, 0.0], a, b, c), a);
        assert_eq!(closest_point_on_triangle([0.5, -2.0, 1.0], a, b, c), [0.5, 0.0, 0.0]);
        let q = closest_point_on_triangle([1.0, 1.0, 0.0], a, b, c);
        assert!((q[0] - 0.5).abs() < 1e-12 && (q[1] - 0.5).abs() < 1e-12);
    }
}
