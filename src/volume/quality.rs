//! Tet quality, the same measure for every mesher: radius ratio 3·r_in/R_circ (1 for the
//! regular tet, 0 for a flat one) and the six dihedral angles.

use crate::geometry::vec3::{cross, dot, norm, sub};
use serde::Serialize;

pub use crate::geometry::measures::{circumcentre_numerator, volume};

use crate::geometry::vec3::P3;

/// Tet `t` of nodes `p` with its first two corners swapped if its volume is negative.
pub fn positively(p: &[P3], mut t: [u32; 4]) -> [u32; 4] {
    let [a, b, c, d] = t.map(|i| p[i as usize]);
    if volume(a, b, c, d) < 0.0 {
        t.swap(0, 1);
    }
    t
}

/// Whether the tets `new` fill the place of the positive tets `old`, give or take `slack`
/// (a boundary flip moves the boundary across a flat tet of that volume): each is
/// non-degenerate and their volumes, taken unsigned, add up to no more than the old ones'
/// and the slack (a new tet turned over against its neighbours adds its volume twice).
/// `new` may be in either orientation.
pub fn fills_the_same(p: &[P3], old: &[[u32; 4]], new: &[[u32; 4]], slack: f64) -> bool {
    let vol = |x: &[u32; 4]| {
        let [a, b, c, d] = x.map(|i| p[i as usize]);
        volume(a, b, c, d)
    };
    let before: f64 = old.iter().map(vol).sum();
    let after: Vec<f64> = new.iter().map(|x| vol(x).abs()).collect();
    after.iter().all(|&v| v > 0.0) && after.iter().sum::<f64>() <= before * (1.0 + 1e-9) + slack.abs()
}

/// 3·r_in/R_circ; 0 for a degenerate or inverted tet.
pub fn radius_ratio(a: P3, b: P3, c: P3, d: P3) -> f64 {
    // With u, v, w the edges from a: 6V = u·(v×w); the faces' doubled areas are |v×w|,
    // |w×u|, |u×v| and |v×w + w×u + u×v| (the face bcd); 12·V·R = |n| with n the
    // circumcentre numerator. Then 3·r_in/R = 3·(3V/S)·(12V/|n|) = 6·(6V)² / (2S·|n|):
    // one set of cross products for all of it (the smoothing's inner loop).
    let (u, v, w) = (sub(b, a), sub(c, a), sub(d, a));
    let (vw, wu, uv) = (cross(v, w), cross(w, u), cross(u, v));
    let six_v = dot(u, vw);
    if six_v <= 0.0 {
        return 0.0;
    }
    let (su, sv, sw) = (dot(u, u), dot(v, v), dot(w, w));
    let n: P3 = std::array::from_fn(|k| su * vw[k] + sv * wu[k] + sw * uv[k]);
    let bcd: P3 = std::array::from_fn(|k| vw[k] + wu[k] + uv[k]);
    let two_s = norm(vw) + norm(wu) + norm(uv) + norm(bcd);
    (6.0 * six_v * six_v / (two_s * norm(n))).min(1.0)
}

/// Four numbers, one per tet, for `radius_ratios`.
pub type Lanes = [f64; 4];

/// Lane helpers for `radius_ratios` and `radius_ratio_gradients`: lane by lane the
/// operations of `crate::geometry::vec3`'s, in their order.
mod lane {
    use super::Lanes;

    pub fn lanes(f: impl Fn(usize) -> f64) -> Lanes {
        [f(0), f(1), f(2), f(3)]
    }

    pub fn diff(x: &[Lanes; 3], y: &[Lanes; 3]) -> [Lanes; 3] {
        [0, 1, 2].map(|k| lanes(|l| x[k][l] - y[k][l]))
    }

    pub fn cross(x: &[Lanes; 3], y: &[Lanes; 3]) -> [Lanes; 3] {
        [lanes(|l| x[1][l] * y[2][l] - x[2][l] * y[1][l]), lanes(|l| x[2][l] * y[0][l] - x[0][l] * y[2][l]), lanes(|l| x[0][l] * y[1][l] - x[1][l] * y[0][l])]
    }

    pub fn dot(x: &[Lanes; 3], y: &[Lanes; 3]) -> Lanes {
        lanes(|l| x[0][l] * y[0][l] + x[1][l] * y[1][l] + x[2][l] * y[2][l])
    }

    pub fn norm(x: &[Lanes; 3]) -> Lanes {
        let d = dot(x, x);
        lanes(|l| d[l].sqrt())
    }
}

/// `radius_ratio` of four tets at once: corner `a[k][l]` is coordinate k of corner a of
/// tet l. Lane by lane the same operations in the same order, so the same values, laid out
/// for the compiler to do four (or two) at a time.
pub fn radius_ratios(a: [Lanes; 3], b: [Lanes; 3], c: [Lanes; 3], d: [Lanes; 3]) -> Lanes {
    use lane::{cross, diff, dot, lanes, norm};
    let (u, v, w) = (diff(&b, &a), diff(&c, &a), diff(&d, &a));
    let (vw, wu, uv) = (cross(&v, &w), cross(&w, &u), cross(&u, &v));
    let six_v = dot(&u, &vw);
    let (su, sv, sw) = (dot(&u, &u), dot(&v, &v), dot(&w, &w));
    let n: [Lanes; 3] = [0, 1, 2].map(|k| lanes(|l| su[l] * vw[k][l] + sv[l] * wu[k][l] + sw[l] * uv[k][l]));
    let bcd: [Lanes; 3] = [0, 1, 2].map(|k| lanes(|l| vw[k][l] + wu[k][l] + uv[k][l]));
    let (nvw, nwu, nuv, nbcd, nn) = (norm(&vw), norm(&wu), norm(&uv), norm(&bcd), norm(&n));
    lanes(|l| {
        let rr = 6.0 * six_v[l] * six_v[l] / ((nvw[l] + nwu[l] + nuv[l] + nbcd[l]) * nn[l]);
        // As `radius_ratio`: 0 if not positive, and `min(1.0)` (1 for NaN).
        if six_v[l] <= 0.0 {
            0.0
        } else if rr < 1.0 {
            rr
        } else {
            1.0
        }
    })
}

/// `radius_ratio_gradient` of four tets at once (as `radius_ratios`): the same values, lane
/// by lane.
pub fn radius_ratio_gradients(a: [Lanes; 3], b: [Lanes; 3], c: [Lanes; 3], d: [Lanes; 3]) -> (Lanes, [Lanes; 3]) {
    use lane::{cross, diff, dot, lanes, norm};
    let (u, v, w) = (diff(&b, &a), diff(&c, &a), diff(&d, &a));
    let (vw, wu, uv) = (cross(&v, &w), cross(&w, &u), cross(&u, &v));
    let f = dot(&u, &vw);
    let (su, sv, sw) = (dot(&u, &u), dot(&v, &v), dot(&w, &w));
    let n: [Lanes; 3] = [0, 1, 2].map(|k| lanes(|l| su[l] * vw[k][l] + sv[l] * wu[k][l] + sw[l] * uv[k][l]));
    let m: [Lanes; 3] = [0, 1, 2].map(|k| lanes(|l| vw[k][l] + wu[k][l] + uv[k][l]));
    let (avw, awu, auv, am) = (norm(&vw), norm(&wu), norm(&uv), norm(&m));
    let two_s = lanes(|l| avw[l] + awu[l] + auv[l] + am[l]);
    let nn = dot(&n, &n);
    let rr = lanes(|l| 6.0 * f[l] * f[l] / (two_s[l] * nn[l].sqrt()));
    let area_grad = |p_q: [Lanes; 3], face: &[Lanes; 3], len: &Lanes| -> [Lanes; 3] {
        let g = cross(&p_q, face);
        [0, 1, 2].map(|k| lanes(|l| g[k][l] / len[l]))
    };
    let (g1, g2, g3) = (area_grad(diff(&v, &w), &vw, &avw), area_grad(diff(&w, &u), &wu, &awu), area_grad(diff(&u, &v), &uv, &auv));
    let nm = dot(&n, &m);
    let eta = lanes(|l| nm[l] / (2.0 * f[l]) - f[l]);
    let grad: [Lanes; 3] = [0, 1, 2].map(|k| {
        lanes(|l| {
            let df = -m[k][l];
            let ds = g1[k][l] + g2[k][l] + g3[k][l];
            let dr = 2.0 * eta[l] * n[k][l] / nn[l];
            if f[l] <= 0.0 {
                0.0
            } else {
                rr[l] * (df / f[l] - ds / two_s[l] - dr)
            }
        })
    });
    // As `radius_ratio_gradient`: 0 if not positive, and `min(1.0)` (1 for NaN).
    (
        lanes(|l| {
            if f[l] <= 0.0 {
                0.0
            } else if rr[l] < 1.0 {
                rr[l]
            } else {
                1.0
            }
        }),
        grad,
    )
}

/// The radius ratio of tet (a, b, c, d) and its gradient with respect to corner `a`
/// ((0, 0) for a degenerate or inverted tet). With f = 6V, 2S the faces' doubled areas and
/// n the circumcentre numerator, ln(RR) = ln 6 + 2 ln f − ln 2S − ln |n|, and
/// - ∇f = −m, m the doubled area vector of the face bcd;
/// - ∇|m_apq| = (p − q) × m̂_apq for each face apq through a;
/// - ∇R/R = 2η·n/|n|², η = n·m/(2f) − f (the circumcentre's height over bcd, times |m|,
///   from R² = |o − x|² for each corner x).
///
/// So ∇ln(RR) = 2∇f/f − ∇(2S)/(2S) − (∇f/f + ∇R/R), as |n| = 2fR.
pub fn radius_ratio_gradient(a: P3, b: P3, c: P3, d: P3) -> (f64, P3) {
    let (u, v, w) = (sub(b, a), sub(c, a), sub(d, a));
    let (vw, wu, uv) = (cross(v, w), cross(w, u), cross(u, v));
    let f = dot(u, vw);
    if f <= 0.0 {
        return (0.0, [0.0; 3]);
    }
    let (su, sv, sw) = (dot(u, u), dot(v, v), dot(w, w));
    let n: P3 = std::array::from_fn(|k| su * vw[k] + sv * wu[k] + sw * uv[k]);
    let m: P3 = std::array::from_fn(|k| vw[k] + wu[k] + uv[k]);
    let (avw, awu, auv, am) = (norm(vw), norm(wu), norm(uv), norm(m));
    let two_s = avw + awu + auv + am;
    let nn = dot(n, n);
    let rr = 6.0 * f * f / (two_s * nn.sqrt());
    // The doubled areas of the faces through a: acd (vw), adb (wu), abc (uv).
    let area_grad = |p_q: P3, face: P3, len: f64| -> P3 {
        let g = cross(p_q, face);
        g.map(|x| x / len)
    };
    let (g1, g2, g3) = (area_grad(sub(v, w), vw, avw), area_grad(sub(w, u), wu, awu), area_grad(sub(u, v), uv, auv));
    let eta = dot(n, m) / (2.0 * f) - f;
    let grad: P3 = std::array::from_fn(|k| {
        let df = -m[k];
        let ds = g1[k] + g2[k] + g3[k];
        let dr = 2.0 * eta * n[k] / nn;
        rr * (df / f - ds / two_s - dr)
    });
    (rr.min(1.0), grad)
}

/// The smallest dihedral angle (degrees) of tet `t` of nodes `p`.
pub fn min_dihedral(p: &[P3], t: [u32; 4]) -> f64 {
    let [a, b, c, d] = t.map(|i| p[i as usize]);
    least_dihedral(a, b, c, d)
}

/// The corners of the face opposite each corner of a tet, in order.
const OPPOSITE: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// The smallest of the six dihedral angles (degrees) of tet `(a, b, c, d)`, with one arc
/// cosine instead of six: the angle at an edge is 180° less the angle between the outward
/// normals of its two faces, so the least is at the pair whose normals' cosine is least.
pub fn least_dihedral(a: P3, b: P3, c: P3, d: P3) -> f64 {
    dihedral_of_cosine(least_normals_cosine(a, b, c, d))
}

/// The least dihedral angle (degrees) of a tet from `least_normals_cosine`: non-decreasing in
/// it, so the least angle of many tets is this of their least cosine.
pub fn dihedral_of_cosine(least: f64) -> f64 {
    180.0 - least.clamp(-1.0, 1.0).acos().to_degrees()
}

/// The least cosine between two outward face normals of tet `(a, b, c, d)`: at the edge of
/// its least dihedral angle (see `least_dihedral`).
pub fn least_normals_cosine(a: P3, b: P3, c: P3, d: P3) -> f64 {
    normals_cosines([a, b, c, d]).into_iter().fold(f64::INFINITY, f64::min)
}

/// The least and the largest dihedral angle (degrees) of tet `(a, b, c, d)`, with two arc
/// cosines instead of six: the largest angle is at the pair of normals whose cosine is
/// largest (see `least_dihedral`). The same as the least and largest of `dihedral_angles`.
pub fn dihedral_range(a: P3, b: P3, c: P3, d: P3) -> (f64, f64) {
    let (lo, hi) = normals_cosines([a, b, c, d]).into_iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| (lo.min(c), hi.max(c)));
    (dihedral_of_cosine(lo), dihedral_of_cosine(hi))
}

/// The cosines between the outward normals of tet `p`'s six pairs of faces.
fn normals_cosines(p: [P3; 4]) -> [f64; 6] {
    let n = outward_normals(p);
    [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(i, j)| dot(n[i], n[j]))
}

/// The unit outward normals of tet `p`'s faces; face i is opposite corner i.
fn outward_normals(p: [P3; 4]) -> [P3; 4] {
    std::array::from_fn(|i| {
        let f = OPPOSITE[i];
        let nn = cross(sub(p[f[1]], p[f[0]]), sub(p[f[2]], p[f[0]]));
        let s = if dot(nn, sub(p[i], p[f[0]])) > 0.0 { -1.0 } else { 1.0 };
        let l = norm(nn).max(1e-300);
        nn.map(|x| s * x / l)
    })
}

/// The six dihedral angles (degrees) of tet `(a, b, c, d)`, at edges ab, ac, ad, bc, bd, cd.
pub fn dihedral_angles(a: P3, b: P3, c: P3, d: P3) -> [f64; 6] {
    let n = outward_normals([a, b, c, d]);
    // The dihedral at edge (i, j) is between the two faces that contain it: those opposite
    // the other two corners, (k, l).
    [(2, 3), (1, 3), (1, 2), (0, 3), (0, 2), (0, 1)].map(|(k, l)| dihedral_of_cosine(dot(n[k], n[l])))
}

/// Summary statistics of a tet mesh's quality.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QualityReport {
    pub tets: usize,
    pub radius_ratio_mean: f64,
    pub radius_ratio_min: f64,
    /// Counts in 20 bins of width 0.05 over [0, 1].
    pub radius_ratio_histogram: Vec<usize>,
    pub dihedral_min: f64,
    pub dihedral_max: f64,
    pub tets_with_dihedral_under_10: usize,
    pub tets_with_dihedral_under_18: usize,
}

/// Per-tet radius ratio and minimum dihedral, and their summary.
pub fn quality(p: &[P3], t: &[[u32; 4]]) -> (Vec<f64>, Vec<f64>, QualityReport) {
    use rayon::prelude::*;
    let per: Vec<(f64, f64, f64)> = t
        .par_iter()
        .map(|tet| {
            let [a, b, c, d] = tet.map(|i| p[i as usize]);
            let (lo, hi) = dihedral_range(a, b, c, d);
            (radius_ratio(a, b, c, d), lo, hi)
        })
        .collect();
    let rr: Vec<f64> = per.iter().map(|x| x.0).collect();
    let dmin: Vec<f64> = per.iter().map(|x| x.1).collect();
    let mut hist = vec![0usize; 20];
    for &r in &rr {
        hist[((r * 20.0) as usize).min(19)] += 1;
    }
    let n = t.len().max(1) as f64;
    let report = QualityReport {
        tets: t.len(),
        radius_ratio_mean: rr.iter().sum::<f64>() / n,
        radius_ratio_min: rr.iter().cloned().fold(f64::MAX, f64::min),
        radius_ratio_histogram: hist,
        dihedral_min: dmin.iter().cloned().fold(f64::MAX, f64::min),
        dihedral_max: per.iter().map(|x| x.2).fold(f64::MIN, f64::max),
        tets_with_dihedral_under_10: dmin.iter().filter(|&&d| d < 10.0).count(),
        tets_with_dihedral_under_18: dmin.iter().filter(|&&d| d < 18.0).count(),
    };
    (rr, dmin, report)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in [0, 1) from a linear congruential generator.
    use crate::testing::uniform;

    #[test]
    fn four_at_a_time_the_radius_ratios_and_gradients_are_each_tets_own_to_the_bit() {
        // Random tets of either orientation, flat ones (a corner in the opposite face's
        // plane), one with two corners the same, and the regular tet.
        let mut unit = uniform(777);
        let mut tets: Vec<[P3; 4]> = (0..4000).map(|_| std::array::from_fn(|_| [unit() - 0.5, unit() - 0.5, unit() - 0.5])).collect();
        for k in 0..400 {
            let [a, b, c, _] = tets[k];
            tets[k][3] = [0, 1, 2].map(|m| 0.3 * a[m] + 0.3 * b[m] + 0.4 * c[m]);
        }
        tets[400][1] = tets[400][0];
        tets[401] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.75f64.sqrt(), 0.0], [0.5, 0.75f64.sqrt() / 3.0, (2.0f64 / 3.0).sqrt()]];
        for four in tets.chunks(4) {
            let lanes = |m: usize| -> [Lanes; 3] { std::array::from_fn(|k| std::array::from_fn(|l| four[l][m][k])) };
            let got = radius_ratios(lanes(0), lanes(1), lanes(2), lanes(3));
            let (got_rr, got_grad) = radius_ratio_gradients(lanes(0), lanes(1), lanes(2), lanes(3));
            for (l, x) in four.iter().enumerate() {
                let want = radius_ratio(x[0], x[1], x[2], x[3]);
                assert_eq!(got[l].to_bits(), want.to_bits(), "tet {x:?}: {} against {want}", got[l]);
                let (rr, grad) = radius_ratio_gradient(x[0], x[1], x[2], x[3]);
                assert_eq!(got_rr[l].to_bits(), rr.to_bits(), "tet {x:?}: gradient's value {} against {rr}", got_rr[l]);
                assert_eq!([0, 1, 2].map(|k| got_grad[k][l].to_bits()), grad.map(f64::to_bits), "tet {x:?}: gradient");
            }
        }
        assert!((radius_ratio(tets[401][0], tets[401][1], tets[401][2], tets[401][3]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_radius_ratio_gradient_agrees_with_central_differences() {
        let mut unit = uniform(12345);
        let mut r = || unit() - 0.5;
        let mut checked = 0;
        for _ in 0..2000 {
            let [a, b, c, d]: [P3; 4] = std::array::from_fn(|_| [r(), r(), r()]);
            let (rr, g) = radius_ratio_gradient(a, b, c, d);
            if rr < 0.05 {
                continue;
            }
            assert!((rr - radius_ratio(a, b, c, d)).abs() < 1e-12, "value {rr} vs {}", radius_ratio(a, b, c, d));
            let e = 1e-6;
            for k in 0..3 {
                let (mut up, mut down) = (a, a);
                up[k] += e;
                down[k] -= e;
                let fd = (radius_ratio(up, b, c, d) - radius_ratio(down, b, c, d)) / (2.0 * e);
                let scale = g.iter().map(|x| x.abs()).fold(1.0, f64::max);
                assert!((fd - g[k]).abs() < 1e-5 * scale, "component {k}: analytic {} vs differences {fd} (rr {rr})", g[k]);
            }
            checked += 1;
        }
        assert!(checked > 500, "only {checked} tets checked");
        // An inverted tet has none.
        assert_eq!(radius_ratio_gradient([0.0; 3], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]), (0.0, [0.0; 3]));
    }

    #[test]
    fn the_least_and_largest_dihedral_are_those_of_the_six() {
        let mut rand = uniform(3);
        for _ in 0..1000 {
            let [a, b, c, d]: [P3; 4] = std::array::from_fn(|_| [rand(), rand(), rand()]);
            let six = dihedral_angles(a, b, c, d);
            let (least, largest) = (six.into_iter().fold(f64::MAX, f64::min), six.into_iter().fold(f64::MIN, f64::max));
            assert!((least_dihedral(a, b, c, d) - least).abs() < 1e-9, "{six:?}");
            assert_eq!(dihedral_range(a, b, c, d), (least, largest), "{six:?}");
        }
    }

    #[test]
    fn regular_tet_is_one_and_70_degrees() {
        let s = 1.0 / 2f64.sqrt();
        let (a, b, c, d) = ([1.0, 0.0, -s], [-1.0, 0.0, -s], [0.0, 1.0, s], [0.0, -1.0, s]);
        let (a, b) = if volume(a, b, c, d) > 0.0 { (a, b) } else { (b, a) };
        assert!((radius_ratio(a, b, c, d) - 1.0).abs() < 1e-12);
        for angle in dihedral_angles(a, b, c, d) {
            assert!((angle - (1.0f64 / 3.0).acos().to_degrees()).abs() < 1e-9);
        }
    }

    #[test]
    fn corner_tet_and_sliver() {
        let (a, b, c, d) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        let dih = dihedral_angles(a, b, c, d);
        // Right angles at the three edges through the corner, 60° dihedral... at edge bc: acos(1/√3).
        assert!((dih[0] - 90.0).abs() < 1e-9 && (dih[1] - 90.0).abs() < 1e-9 && (dih[2] - 90.0).abs() < 1e-9);
        assert!((dih[5] - (1.0f64 / 3f64.sqrt()).acos().to_degrees()).abs() < 1e-9);
        // A sliver: four nearly coplanar points spread in a square.
        let (a, b, c, d) = ([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 0.01], [0.0, 1.0, 0.01]);
        let (c, d) = if volume(a, b, c, d) > 0.0 { (c, d) } else { (d, c) };
        assert!(radius_ratio(a, b, c, d) < 0.05);
        assert!(dihedral_angles(a, b, c, d).iter().cloned().fold(f64::MAX, f64::min) < 3.0);
    }
}
