//! Exact geometric predicates (Shewchuk's adaptive arithmetic, via `robust`) and the
//! symbolic perturbation that resolves their ties, so that every decision the Delaunay
//! kernel takes is exact and consistent, cospherical and coplanar input included.
//!
//! Sign convention (as CGAL's): `orient(a, b, c, d) > 0` when `d` lies on the side of the
//! plane `abc` that `(b - a) × (c - a)` points to; a tet is positive when its `orient` is.

use std::cmp::Ordering;

use robust::{Coord, Coord3D};

use crate::geometry::vec3::sub;

/// A point.
pub use crate::geometry::vec3::P3;

fn c3(p: P3) -> Coord3D<f64> {
    Coord3D { x: p[0], y: p[1], z: p[2] }
}

fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// The range of the largest coordinate differences (per axis) in which the static bounds
/// below hold: no product over- or underflows enough to matter.
fn in_range(m: [f64; 3]) -> bool {
    m.iter().all(|&x| x > 1e-30 && x < 1e30)
}

/// Exact sign of the orientation of `(a, b, c, d)`.
pub fn orient(a: P3, b: P3, c: P3, d: P3) -> i8 {
    // Shewchuk's orient3d determinant of the rounded differences (positive for the
    // opposite orientation to ours). His first error bound is (7 + 56ε)ε times the
    // permanent, which is at most 6·mx·my·mz (mx the largest |x| difference, ...): a
    // static bound needs no permanent, and where it cannot decide, his adaptive
    // predicate does.
    let (ad, bd, cd) = (sub(a, d), sub(b, d), sub(c, d));
    let det = ad[2] * (bd[0] * cd[1] - cd[0] * bd[1]) + bd[2] * (cd[0] * ad[1] - ad[0] * cd[1]) + cd[2] * (ad[0] * bd[1] - bd[0] * ad[1]);
    let m: [f64; 3] = std::array::from_fn(|k| ad[k].abs().max(bd[k].abs()).max(cd[k].abs()));
    if in_range(m) {
        let bound = ORIENT_BOUND * (m[0] * m[1] * m[2]);
        if det > bound {
            return -1;
        }
        if det < -bound {
            return 1;
        }
    }
    -sign(robust::orient3d(c3(a), c3(b), c3(c), c3(d)))
}

/// 6·(7 + 56ε)ε = 4.66e-15 (ε = 2⁻⁵³), rounded up.
const ORIENT_BOUND: f64 = 5e-15;
/// 24·(16 + 224ε)ε = 4.26e-14, rounded up.
const IN_SPHERE_BOUND: f64 = 4.5e-14;

/// Exact sign of `e` against the sphere through the positive tet `(a, b, c, d)`:
/// positive inside, negative outside, zero on it.
pub fn in_sphere(a: P3, b: P3, c: P3, d: P3, e: P3) -> i8 {
    // Shewchuk's insphere determinant (for his positive orientation, i.e. our negative
    // one), decided by a static bound as `orient` is: his permanent is at most
    // 24·mx·my·mz·(mx² + my² + mz²).
    let (ae, be, ce, de) = (sub(a, e), sub(b, e), sub(c, e), sub(d, e));
    let ab = ae[0] * be[1] - be[0] * ae[1];
    let bc = be[0] * ce[1] - ce[0] * be[1];
    let cd = ce[0] * de[1] - de[0] * ce[1];
    let da = de[0] * ae[1] - ae[0] * de[1];
    let ac = ae[0] * ce[1] - ce[0] * ae[1];
    let bd = be[0] * de[1] - de[0] * be[1];
    let abc = ae[2] * bc - be[2] * ac + ce[2] * ab;
    let bcd = be[2] * cd - ce[2] * bd + de[2] * bc;
    let cda = ce[2] * da + de[2] * ac + ae[2] * cd;
    let dab = de[2] * ab + ae[2] * bd + be[2] * da;
    let lift = |v: P3| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let det = (lift(de) * abc - lift(ce) * dab) + (lift(be) * cda - lift(ae) * bcd);
    let m: [f64; 3] = std::array::from_fn(|k| ae[k].abs().max(be[k].abs()).max(ce[k].abs()).max(de[k].abs()));
    if in_range(m) {
        let bound = IN_SPHERE_BOUND * (m[0] * m[1] * m[2]) * (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
        if det > bound {
            return -1;
        }
        if det < -bound {
            return 1;
        }
    }
    -sign(robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e)))
}

/// The order of the symbolic perturbation: lexicographic on coordinates.
pub fn lex(a: &P3, b: &P3) -> Ordering {
    a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])).then(a[2].total_cmp(&b[2]))
}

/// [`in_sphere`] with ties broken by symbolic perturbation (the lifted coordinate of the
/// point later in [`lex`] order raised most; Devillers and Teillaud, as CGAL does): never zero
/// for distinct points with `(a, b, c, d)` positive.
pub fn in_sphere_perturbed(a: P3, b: P3, c: P3, d: P3, e: P3) -> i8 {
    let s = in_sphere(a, b, c, d, e);
    if s != 0 {
        return s;
    }
    // Slot 0..=3 are a..d, slot 4 is e; look at them from the last in lex order down.
    let pts = [a, b, c, d, e];
    let mut order = [0usize, 1, 2, 3, 4];
    order.sort_by(|&i, &j| lex(&pts[i], &pts[j]));
    for &k in order[2..].iter().rev() {
        let o = match k {
            4 => return -1,
            3 => orient(a, b, c, e),
            2 => orient(a, b, e, d),
            1 => orient(a, e, c, d),
            _ => orient(e, b, c, d),
        };
        if o != 0 {
            return o;
        }
    }
    // Unreachable for a positive (a, b, c, d) and distinct points.
    -1
}

/// Exact sign of the orientation of the 2D points `(a, b, c)`: positive counter-clockwise.
pub fn orient_2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> i8 {
    sign(robust::orient2d(Coord { x: a[0], y: a[1] }, Coord { x: b[0], y: b[1] }, Coord { x: c[0], y: c[1] }))
}

fn c2(p: P3, drop: usize) -> Coord<f64> {
    let (i, j) = match drop {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    Coord { x: p[i], y: p[j] }
}

/// An axis along which the projection of triangle `(a, b, c)` is not degenerate, or `None`
/// if the three points are collinear.
pub fn projection_axis(a: P3, b: P3, c: P3) -> Option<usize> {
    [2, 1, 0].into_iter().find(|&ax| robust::orient2d(c2(a, ax), c2(b, ax), c2(c, ax)) != 0.0)
}

/// Sign of the orientation of `(a, b, c)` projected along `axis`.
pub fn orient_projected(a: P3, b: P3, c: P3, axis: usize) -> i8 {
    sign(robust::orient2d(c2(a, axis), c2(b, axis), c2(c, axis)))
}

/// For `p` in the plane of the non-collinear triangle `(a, b, c)`: positive if `p` is inside
/// its circumcircle, negative outside; ties broken by the same perturbation as
/// [`in_sphere_perturbed`] (never zero for distinct points).
pub fn in_circle_coplanar_perturbed(a: P3, b: P3, c: P3, p: P3) -> i8 {
    let axis = projection_axis(a, b, c).expect("a non-collinear triangle");
    // The sphere through a, b, c and any point q off their plane meets the plane in their
    // circumcircle; q = a moved along the projection axis is off it and exactly representable.
    let mut q = a;
    q[axis] += if q[axis].abs() < 1.0 { 1.0 } else { q[axis].abs() };
    let s = match orient(a, b, c, q) {
        o if o > 0 => in_sphere(a, b, c, q, p),
        _ => in_sphere(a, c, b, q, p),
    };
    if s != 0 {
        return s;
    }
    let local = orient_projected(a, b, c, axis);
    let pts = [a, b, c, p];
    let mut order = [0usize, 1, 2, 3];
    order.sort_by(|&i, &j| lex(&pts[i], &pts[j]));
    for &k in order[1..].iter().rev() {
        let o = match k {
            3 => return -1,
            2 => orient_projected(a, b, p, axis),
            1 => orient_projected(a, p, c, axis),
            _ => orient_projected(p, b, c, axis),
        };
        if o != 0 {
            return o * local;
        }
    }
    -1
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: P3 = [0.0, 0.0, 0.0];
    const B: P3 = [1.0, 0.0, 0.0];
    const C: P3 = [0.0, 1.0, 0.0];
    const D: P3 = [0.0, 0.0, 1.0];

    #[test]
    fn orientation_convention() {
        assert_eq!(orient(A, B, C, D), 1);
        assert_eq!(orient(A, C, B, D), -1);
        assert_eq!(orient(A, B, C, [0.3, 0.3, 0.0]), 0);
    }

    #[test]
    fn in_sphere_sign_and_ties() {
        assert_eq!(in_sphere(A, B, C, D, [0.2, 0.2, 0.2]), 1);
        assert_eq!(in_sphere(A, B, C, D, [2.0, 2.0, 2.0]), -1);
        // The unit cube's corners are cospherical: exact zero, perturbation decides.
        let e = [1.0, 1.0, 1.0];
        assert_eq!(in_sphere(A, B, C, D, e), 0);
        let s = in_sphere_perturbed(A, B, C, D, e);
        assert_ne!(s, 0);
        // Consistency: the decision does not depend on how the same tet is written.
        assert_eq!(in_sphere_perturbed(B, C, A, D, e), s);
        assert_eq!(in_sphere_perturbed(A, D, B, C, e), s);
    }

    #[test]
    fn in_sphere_is_exact_where_floats_fail() {
        // A point a rounding error away from the sphere: the naive determinant is noise.
        let e = [1.0, 1.0, 1.0 + f64::EPSILON];
        assert_eq!(in_sphere(A, B, C, D, e), -1);
        let e = [1.0, 1.0, 1.0 - f64::EPSILON / 2.0];
        assert_eq!(in_sphere(A, B, C, D, e), 1);
    }

    #[test]
    fn the_static_bounds_agree_with_the_adaptive_predicates_near_ties() {
        let mut rand = crate::testing::uniform(7);
        let ulps = |x: f64, k: i64| f64::from_bits((x.to_bits() as i64 + k) as u64);
        for i in 0..200_000 {
            let scale = [1e-3, 1.0, 150.0][i % 3];
            let [a, b, c, d]: [P3; 4] = std::array::from_fn(|_| [scale * rand(), scale * rand(), scale * rand()]);
            // Near ties: e on the plane abc or on the sphere abcd, give or take a few ulps.
            let w = [rand(), rand()];
            let on_plane: P3 = std::array::from_fn(|k| a[k] + w[0] * (b[k] - a[k]) + w[1] * (c[k] - a[k]));
            let e = on_plane.map(|x| ulps(x, (i % 7) as i64 - 3));
            assert_eq!(orient(a, b, c, e), -sign(robust::orient3d(c3(a), c3(b), c3(c), c3(e))), "{a:?} {b:?} {c:?} {e:?}");
            let (a, b) = if orient(a, b, c, d) > 0 { (a, b) } else { (b, a) };
            let n = crate::geometry::measures::circumcentre_numerator(a, b, c, d);
            let six_v = 6.0 * crate::geometry::measures::volume(a, b, c, d);
            let o: P3 = std::array::from_fn(|k| a[k] + n[k] / (2.0 * six_v));
            let r = ((a[0] - o[0]).powi(2) + (a[1] - o[1]).powi(2) + (a[2] - o[2]).powi(2)).sqrt();
            let (u, v) = (std::f64::consts::TAU * rand(), (2.0 * rand() - 1.0).acos());
            let e: P3 = [o[0] + r * v.sin() * u.cos(), o[1] + r * v.sin() * u.sin(), o[2] + r * v.cos()].map(|x| ulps(x, (i % 5) as i64 - 2));
            assert_eq!(in_sphere(a, b, c, d, e), -sign(robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e))), "{a:?} {b:?} {c:?} {d:?} {e:?}");
            let far = [2.0 * scale * rand(), 2.0 * scale * rand(), 2.0 * scale * rand()];
            assert_eq!(in_sphere(a, b, c, d, far), -sign(robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(far))));
        }
    }

    #[test]
    fn coplanar_circle() {
        assert_eq!(in_circle_coplanar_perturbed(A, B, C, [0.3, 0.3, 0.0]), 1);
        assert_eq!(in_circle_coplanar_perturbed(A, B, C, [3.0, 3.0, 0.0]), -1);
        // On the circle: decided, and the same for any order of the triangle.
        let p = [1.0, 1.0, 0.0];
        let s = in_circle_coplanar_perturbed(A, B, C, p);
        assert_ne!(s, 0);
        assert_eq!(in_circle_coplanar_perturbed(C, A, B, p), s);
        assert_eq!(in_circle_coplanar_perturbed(A, C, B, p), s);
        // A tilted plane needs another projection axis.
        let (a, b, c) = ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        assert_eq!(projection_axis(a, b, c), Some(0));
        assert_eq!(in_circle_coplanar_perturbed(a, b, c, [0.0, 0.2, 0.2]), 1);
    }
}
