//! A cap over an open edge where it is, for a scan whose edge is too far from flat for a
//! base plane (a face mask: a plane past its deepest point keeps only the nose). Triangles
//! hanging from the edge by one side go first. Then a membrane: the edge seen along its
//! least-squares plane's normal (or tilted from it), its outline filled as the planar cap
//! is (spade, interior points at the target density), the interior points lifted to the
//! harmonic interpolation of the edge's heights and bulged away from the scan as far as it
//! takes to cross none of its triangles. Where no membrane clears the scan (an edge that
//! runs edge-on in every view), a cone to a point behind the edge. Every candidate is
//! checked against the scan exactly.

use crate::geometry::vec3::{dot, normalise, sub, P3};
use crate::surface::base_plane::fit_plane;
use crate::surface::cap::{fill_outline, frame, loop_segments, CapError, FillError};
use crate::surface::self_intersection::crossings_with_new;

/// Over-relaxation of the Gauss-Seidel sweeps (1 is plain Gauss-Seidel; below 2 converges).
const OMEGA: f64 = 1.9;

/// Depths tried for the membrane's bulge away from the bulk, as shares of the edge's mean
/// radius, until the membrane crosses no triangle of the scan. A face mask's edge where the
/// skin curls under it (the scan dipping below the edge's own height as it goes inward)
/// is crossed by a flat membrane; a bulge of a few tenths of the radius leaves the edge
/// steeply enough.
const BULGES: [f64; 7] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7];

/// What [`cap_in_place`] made.
#[derive(Debug, Clone, PartialEq)]
pub struct InPlace {
    /// Triangles added.
    pub triangles: usize,
    /// "membrane" (over the edge, bulged away from the bulk by `depth`) or "cone" (to an
    /// apex `depth` behind the edge's centre).
    pub shape: &'static str,
    pub depth: f64,
    /// The edge capped: the one given, less the ears dropped.
    pub rim: Vec<u32>,
    /// Scan triangles dropped that hung from the edge by one side (two of their sides on it).
    pub ears: usize,
}

/// Drops the triangles of `f` that have two sides on the loop `rim` (a jagged edge's
/// spikes: the fill would copy or fold over them), until none is left; returns the loop
/// that remains and how many went.
fn clip_ears(f: &mut Vec<[u32; 3]>, rim: &[u32]) -> (Vec<u32>, usize) {
    let mut rim = rim.to_vec();
    let mut dropped = 0;
    let key = |t: [u32; 3]| {
        let mut k = t;
        k.sort_unstable();
        k
    };
    let mut at: crate::hash::HashMap<[u32; 3], usize> = f.iter().enumerate().map(|(i, &t)| (key(t), i)).collect();
    let mut gone = vec![false; f.len()];
    let mut k = 0;
    let mut since = 0;
    // Round the loop until a whole turn finds no ear (a triangle loop is left alone).
    while rim.len() > 3 && since < rim.len() {
        let m = rim.len();
        let (a, b, c) = (rim[(k + m - 1) % m], rim[k % m], rim[(k + 1) % m]);
        if let Some(i) = at.remove(&key([a, b, c])) {
            gone[i] = true;
            dropped += 1;
            rim.remove(k % m);
            k = (k + m - 2) % (m - 1);
            since = 0;
        } else {
            k = (k + 1) % m;
            since += 1;
        }
    }
    let mut i = 0;
    f.retain(|_| {
        i += 1;
        !gone[i - 1]
    });
    (rim, dropped)
}

/// Tilts (degrees) of the direction the edge is seen along, away from its best-fit plane's
/// normal, each tried in 8 azimuths: where the edge runs along that normal (a mask's edge
/// going from the brow back over the head), the outline seen square to the plane folds
/// onto itself and the membrane meets the skin edge-on.
const TILTS: [f64; 3] = [0.0, 20.0, 40.0];

/// Appends to `(v, f)` a membrane spanning the vertex loop `rim`, with interior points about
/// `h` apart, on the side away from the bulk of `v` as the planar cap is: seen along a
/// direction near the normal of the rim's best-fit plane, the harmonic interpolation of the
/// rim's heights over its outline, bulged away from the bulk by the least of `BULGES` that
/// crosses no scan triangle (the first direction of `TILTS` that allows one); failing
/// every one, a cone to an apex behind the edge (`APEX_DEPTHS`). Returns what was made.
pub fn cap_in_place(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, rim: &[u32], h: f64) -> Result<InPlace, CapError> {
    let (refusal, rim, ears) = match membrane(v, f, rim, h) {
        Ok(made) => return Ok(made),
        Err(e) => e,
    };
    let rim = &rim[..];
    let (c, mut n) = fit_plane(v, rim);
    if v.iter().map(|&x| dot(n, sub(x, c))).sum::<f64>() < 0.0 {
        n = n.map(|x| -x);
    }
    // A shell that curls round its own edge (a cylindrical face scan: its top and bottom
    // rows run edge-on in every view) is closed by a cone to a point behind it instead.
    for depth in APEX_DEPTHS {
        match cone(v, f, rim, c, n, depth, h) {
            Ok((triangles, depth)) => {
                log::info!("fix: the open edge is capped by a cone to a point {} behind it (no membrane over it clears the scan)", crate::format::g(depth));
                return Ok(InPlace { triangles, shape: "cone", depth, rim: rim.to_vec(), ears });
            }
            Err(e) => log::debug!("fix: cone with its apex {depth} radii behind the edge: {e}"),
        }
    }
    Err(refusal)
}

/// The membrane of [`cap_in_place`] alone (no cone): on failure, why, with the loop left
/// once its ears are dropped and how many went (those triangles stay dropped).
pub fn membrane(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, rim: &[u32], h: f64) -> Result<InPlace, (CapError, Vec<u32>, usize)> {
    let (rim, ears) = clip_ears(f, rim);
    if ears > 0 {
        log::info!("fix: {ears} triangles hanging from the open edge by one side were dropped");
    }
    let rim = &rim[..];
    let (c, mut n) = fit_plane(v, rim);
    // The normal toward the bulk, as a base plane's: the membrane then faces the same way.
    if v.iter().map(|&x| dot(n, sub(x, c))).sum::<f64>() < 0.0 {
        n = n.map(|x| -x);
    }
    let (u, w) = frame(n);
    let mut refusal = None;
    for tilt in TILTS.map(f64::to_radians) {
        for k in 0..if tilt == 0.0 { 1 } else { 8 } {
            let azimuth = k as f64 * std::f64::consts::TAU / 8.0;
            let along = normalise([0, 1, 2].map(|m| n[m] * tilt.cos() + (u[m] * azimuth.cos() + w[m] * azimuth.sin()) * tilt.sin()));
            match membrane_along(v, f, rim, c, along, h) {
                Ok((triangles, bulge)) => {
                    if tilt > 0.0 {
                        log::info!("fix: the open edge is capped seen {:.0}° off its plane's normal", tilt.to_degrees());
                    }
                    return Ok(InPlace { triangles, shape: "membrane", depth: bulge, rim: rim.to_vec(), ears });
                }
                Err(e @ (CapError::RimCrossing(_) | CapError::MembraneCrosses(_))) => {
                    log::debug!("fix: seen {:.0}° off the normal, azimuth {:.0}°: {e}", tilt.to_degrees(), azimuth.to_degrees());
                    refusal.get_or_insert(e);
                }
                Err(e) => return Err((e, rim.to_vec(), ears)),
            }
        }
    }
    Err((refusal.expect("at least one direction was tried"), rim.to_vec(), ears))
}

/// Depths of the cone's apex behind the edge's centre, in radii of the edge, tried in turn.
const APEX_DEPTHS: [f64; 5] = [0.5, 0.75, 1.0, 1.5, 2.0];

/// A cone from the loop `rim` to an apex `depth` radii behind `c` (along −n), in rings
/// about `h` apart; crossing no scan triangle, or `(v, f)` left as they were.
fn cone(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, rim: &[u32], c: P3, n: P3, depth: f64, h: f64) -> Result<(usize, f64), CapError> {
    let m = rim.len();
    let radius = rim
        .iter()
        .map(|&i| {
            let d = sub(v[i as usize], c);
            let along = dot(d, n);
            (dot(d, d) - along * along).max(0.0).sqrt()
        })
        .sum::<f64>()
        / m as f64;
    let depth = depth * radius;
    let apex: P3 = [0, 1, 2].map(|k| c[k] - depth * n[k]);
    let reach = rim.iter().map(|&i| crate::geometry::vec3::norm(sub(v[i as usize], apex))).sum::<f64>() / m as f64;
    let rings = ((reach / h).ceil() as usize).max(1);
    let (scan_v, scan_f) = (v.len(), f.len());
    // Ring k (1..rings) of m vertices at share 1 − k/rings of the way from the apex.
    let at = |k: usize, i: usize| -> u32 {
        if k == 0 {
            rim[i % m]
        } else {
            (scan_v + (k - 1) * m + i % m) as u32
        }
    };
    for k in 1..rings {
        let s = 1.0 - k as f64 / rings as f64;
        for &i in rim {
            let x = v[i as usize];
            v.push([0, 1, 2].map(|j| apex[j] + s * (x[j] - apex[j])));
        }
    }
    let tip = v.len() as u32;
    v.push(apex);
    // The cone runs along each rim edge against the scan's triangle on it.
    let (r0, r1) = (rim[0], rim[1 % m]);
    let scan_forward = f.iter().any(|t| (0..3).any(|k| t[k] == r0 && t[(k + 1) % 3] == r1));
    let mut put = |t: [u32; 3]| f.push(if scan_forward { [t[0], t[2], t[1]] } else { t });
    for k in 0..rings {
        for i in 0..m {
            if k + 1 == rings {
                put([at(k, i), at(k, i + 1), tip]);
            } else {
                put([at(k, i), at(k, i + 1), at(k + 1, i + 1)]);
                put([at(k, i), at(k + 1, i + 1), at(k + 1, i)]);
            }
        }
    }
    match crossings_with_new(v, f, scan_f).first().copied() {
        None => Ok((f.len() - scan_f, depth)),
        Some((a, _)) => {
            let at = crate::geometry::measures::triangle_centroid(v, f[a as usize]);
            v.truncate(scan_v);
            f.truncate(scan_f);
            Err(CapError::MembraneCrosses(at))
        }
    }
}

/// The membrane over `rim` seen along the unit direction `n` (toward the bulk) from `c`,
/// or why there is none; `(v, f)` are left as they were on failure.
fn membrane_along(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, rim: &[u32], c: P3, n: P3, h: f64) -> Result<(usize, f64), CapError> {
    let (u, w) = frame(n);
    let outline: Vec<[f64; 2]> = rim.iter().map(|&i| sub(v[i as usize], c)).map(|d| [dot(d, u), dot(d, w)]).collect();
    let filled = fill_outline(&outline, &loop_segments(&[rim.to_vec()]), h).map_err(|e| match e {
        FillError::Crossing(k) | FillError::Duplicate(k) => CapError::RimCrossing(v[rim[k] as usize]),
        FillError::Spade(s) => CapError::Spade(s),
    })?;
    let mut pts: Vec<[f64; 2]> = outline.iter().chain(&filled.interior).copied().collect();
    let mut triangles = filled.triangles;
    split_chords(&mut pts, &mut triangles, rim.len());
    let flat = solve(&pts, &triangles, rim.iter().map(|&i| dot(n, sub(v[i as usize], c))).collect(), &vec![0.0; pts.len()], h);
    // The bump under a uniform load (zero on the rim), scaled to each depth tried.
    let load = vertex_areas(&pts, &triangles);
    let bump = solve(&pts, &triangles, vec![0.0; rim.len()], &load, h);
    let deepest = bump.iter().fold(0.0f64, |a, &b| a.max(b));
    let area: f64 = load.iter().sum();
    let radius = (area / std::f64::consts::PI).sqrt();
    let (scan_v, scan_f) = (v.len(), f.len());
    let mut index: Vec<u32> = rim.to_vec();
    index.extend((0..pts.len() - rim.len()).map(|k| (scan_v + k) as u32));
    f.extend(triangles.iter().map(|&[a, b, c]| [index[a], index[c], index[b]]));
    let mut first_crossing = None;
    for depth in BULGES.map(|b| b * radius) {
        let s = if deepest > 0.0 { depth / deepest } else { 0.0 };
        v.truncate(scan_v);
        v.extend(pts[rim.len()..].iter().zip(&flat[rim.len()..]).zip(&bump[rim.len()..]).map(|((&[x, y], z), b)| {
            let z = z - s * b;
            [0, 1, 2].map(|k| c[k] + x * u[k] + y * w[k] + z * n[k])
        }));
        match crossings_with_new(v, f, scan_f).first().copied() {
            None => {
                if depth > 0.0 {
                    log::info!(
                        "fix: the membrane over the open edge bulges {} ({:.0} % of its radius) to clear the scan",
                        crate::format::g(depth),
                        100.0 * depth / radius
                    );
                }
                return Ok((triangles.len(), depth));
            }
            Some((a, _)) => {
                first_crossing.get_or_insert(crate::geometry::measures::triangle_centroid(v, f[a as usize]));
            }
        }
    }
    v.truncate(scan_v);
    f.truncate(scan_f);
    Err(CapError::MembraneCrosses(first_crossing.unwrap_or(c)))
}

/// Splits at its midpoint every edge of the fill that joins two rim vertices (the first
/// `rim` points) not next to each other on the rim: every triangle then has a vertex of its
/// own that the bulge can move, and no edge of the fill can double one of the scan's (three
/// rim vertices in a row on one scan triangle), which would make that edge non-manifold.
fn split_chords(pts: &mut Vec<[f64; 2]>, triangles: &mut Vec<[usize; 3]>, rim: usize) {
    let neighbours_on_rim = |a: usize, b: usize| (a + 1) % rim == b || (b + 1) % rim == a;
    let mut chords: Vec<(usize, usize)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .filter(|&(a, b)| b < rim && !neighbours_on_rim(a, b))
        .collect();
    chords.sort_unstable();
    chords.dedup();
    // Each chord's two triangles, found once (a chord's triangles change only by its own split).
    let mut on_edge: crate::hash::HashMap<(usize, usize), Vec<usize>> = crate::hash::HashMap::default();
    for (ti, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let e = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
            if chords.binary_search(&e).is_ok() {
                on_edge.entry(e).or_default().push(ti);
            }
        }
    }
    for (a, b) in chords {
        let mid = pts.len();
        pts.push([0.5 * (pts[a][0] + pts[b][0]), 0.5 * (pts[a][1] + pts[b][1])]);
        for &ti in &on_edge[&(a, b)] {
            // Each of the chord's triangles becomes two, in the same orientation. (A triangle
            // with two chords is split by the first; its half keeping the second is the one
            // found again, as the halves keep their slots and vertex order.)
            let t = triangles[ti];
            let (Some(i), Some(j)) = (t.iter().position(|&x| x == a), t.iter().position(|&x| x == b)) else { continue };
            let mut other = t;
            triangles[ti][j] = mid;
            other[i] = mid;
            triangles.push(other);
        }
    }
}

/// A third of the area of the triangles round each vertex (the load of the bump).
fn vertex_areas(pts: &[[f64; 2]], triangles: &[[usize; 3]]) -> Vec<f64> {
    let mut a = vec![0.0; pts.len()];
    for t in triangles {
        let [p, q, r] = t.map(|i| pts[i]);
        let area = 0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])).abs();
        for &i in t {
            a[i] += area / 3.0;
        }
    }
    a
}

/// Heights of a triangulation's vertices (2D positions `pts`): the first ones given
/// (`boundary`), each other one balancing the cotangent-weighted pull of its neighbours
/// against its `load` (Σ w_ij (z_j − z_i) + load_i = 0; weights ≥ 0 on a Delaunay
/// triangulation; no load: the discrete harmonic interpolation), by over-relaxed
/// Gauss-Seidel sweeps until no height changes by more than 1e-9 `scale`.
fn solve(pts: &[[f64; 2]], triangles: &[[usize; 3]], boundary: Vec<f64>, load: &[f64], scale: f64) -> Vec<f64> {
    let fixed = boundary.len();
    let n = pts.len();
    let mut weights: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for t in triangles {
        for k in 0..3 {
            // The edge (a, b) and the angle at o opposite it.
            let (a, b, o) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let (p, q) = ([pts[a][0] - pts[o][0], pts[a][1] - pts[o][1]], [pts[b][0] - pts[o][0], pts[b][1] - pts[o][1]]);
            let cot = (p[0] * q[0] + p[1] * q[1]) / (p[0] * q[1] - p[1] * q[0]).abs().max(1e-300);
            weights[a].push((b, 0.5 * cot));
            weights[b].push((a, 0.5 * cot));
        }
    }
    let start = boundary.iter().sum::<f64>() / fixed.max(1) as f64;
    let mut z = boundary;
    z.resize(n, start);
    // Converges in about as many sweeps as the membrane is h across; the bound is for safety.
    for _ in 0..100 * n.max(1) {
        let mut change = 0.0f64;
        for i in fixed..n {
            let (sum, total) = weights[i].iter().fold((0.0, 0.0), |(s, w), &(j, c)| (s + c * z[j], w + c));
            if total <= 0.0 {
                continue;
            }
            let next = z[i] + OMEGA * ((sum + load[i]) / total - z[i]);
            change = change.max((next - z[i]).abs());
            z[i] = next;
        }
        if change <= 1e-9 * scale {
            break;
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::orient::signed_volume;
    use crate::geometry::topology::topology;
    use crate::surface::self_intersection::self_intersections;

    #[test]
    fn a_tilted_open_edge_is_spanned_by_the_plane_through_it() {
        // A cylinder r = 10 round z, cut slantwise at z = 0.5 x (a flat but tilted edge):
        // the harmonic membrane over a planar loop is that plane, so the closed volume is
        // the cylinder's between z = 0.5 x and its lid at z = 20: π r² · 20 (the slant
        // takes as much as it gives).
        let (r, m, rows) = (10.0, 96, 8);
        let mut v: Vec<P3> = Vec::new();
        for j in 0..=rows {
            for i in 0..m {
                let a = i as f64 / m as f64 * std::f64::consts::TAU;
                let (x, y) = (r * a.cos(), r * a.sin());
                let z0 = 0.5 * x;
                v.push([x, y, z0 + (20.0 - z0) * j as f64 / rows as f64]);
            }
        }
        let top = v.len() as u32;
        v.push([0.0, 0.0, 20.0]);
        let mut f = Vec::new();
        let id = |i: usize, j: usize| (j * m + i % m) as u32;
        for j in 0..rows {
            for i in 0..m {
                f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        for i in 0..m {
            f.push([id(i, rows), id(i + 1, rows), top]);
        }
        let rim: Vec<u32> = (0..m as u32).collect();
        let before = v.len();
        let made = cap_in_place(&mut v, &mut f, &rim, 1.5).unwrap();
        assert_eq!((made.shape, made.depth), ("membrane", 0.0));
        let added = made.triangles;
        assert!(v.len() - before > 50, "interior points were added: {}", v.len() - before);
        assert!(added > 2 * m);
        for x in &v[before..] {
            assert!((x[2] - 0.5 * x[0]).abs() < 1e-6, "{x:?} is off the plane z = x/2");
        }
        let t = topology(v.len(), &f);
        assert_eq!((t.boundary_edges, t.non_manifold_edges), (0, 0));
        let polygon = m as f64 / 2.0 * r * r * (std::f64::consts::TAU / m as f64).sin();
        let vol = signed_volume(&v, &f).abs();
        assert!((vol - polygon * 20.0).abs() < 1e-6 * vol, "{vol} vs {}", polygon * 20.0);
    }

    #[test]
    fn a_wavy_edge_is_spanned_between_its_highest_and_lowest_points() {
        // The edge of a saddle: z = 3 cos 2θ on a circle. Harmonic: z = 3 (x² − y²) / r²
        // inside, which the discrete membrane follows to within a small share.
        let (r, m) = (10.0, 128);
        let rim_pts: Vec<P3> = (0..m).map(|i| i as f64 / m as f64 * std::f64::consts::TAU).map(|a| [r * a.cos(), r * a.sin(), 3.0 * (2.0 * a).cos()]).collect();
        let mut v = rim_pts.clone();
        // Some bulk above, so that the membrane's side is defined.
        v.push([0.0, 0.0, 30.0]);
        let mut f = Vec::new();
        let rim: Vec<u32> = (0..m as u32).collect();
        cap_in_place(&mut v, &mut f, &rim, 1.0).unwrap();
        let mut worst = 0.0f64;
        for x in &v[m + 1..] {
            let exact = 3.0 * (x[0] * x[0] - x[1] * x[1]) / (r * r);
            worst = worst.max((x[2] - exact).abs());
            assert!(x[2].abs() <= 3.0 + 1e-9, "{x:?} beyond the edge's heights");
        }
        assert!(worst < 0.05, "membrane off the harmonic saddle by {worst}");
    }

    #[test]
    fn a_shell_curled_past_its_sides_is_closed_by_a_cone_that_crosses_nothing() {
        // More than half a cylinder r = 50 round y (θ in ±100°, y in ±40), bulging toward
        // +z: a cylindrical face scan's grid that wraps past the cheeks. Its top and bottom
        // rows curve back along the view and past its sides.
        let (r, cols, rows) = (50.0, 36, 20);
        let mut v: Vec<P3> = Vec::new();
        for j in 0..=rows {
            for i in 0..=cols {
                let a = (-100.0 + 200.0 * i as f64 / cols as f64).to_radians();
                v.push([r * a.sin(), -40.0 + 80.0 * j as f64 / rows as f64, r * a.cos()]);
            }
        }
        let id = |i: usize, j: usize| (j * (cols + 1) + i) as u32;
        let mut f = Vec::new();
        for j in 0..rows {
            for i in 0..cols {
                f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let scan = f.clone();
        let rim = crate::geometry::boundary_loops::boundary_loops(&v, &f).remove(0);
        // The cone from a point behind the edge's centre, along the normal toward the bulk.
        let (c, _) = fit_plane(&v, &rim);
        let added = cone(&mut v, &mut f, &rim, c, [0.0, 0.0, 1.0], 0.5, 4.0).unwrap().0;
        assert_eq!(added, f.len() - scan.len());
        assert_eq!(f[..scan.len()], scan[..], "the scan's triangles are kept as they were");
        let t = topology(v.len(), &f);
        assert_eq!((t.boundary_edges, t.non_manifold_edges, t.components), (0, 0, 1));
        assert!(self_intersections(&v, &f).is_empty());
        // The cone's triangles all pass through its apex's lines: the enclosed volume is the
        // sum of the tets from the apex to the scan's triangles alone.
        let apex = v[v.len() - 1];
        let from_apex: f64 = scan
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| sub(v[i as usize], apex));
                crate::geometry::vec3::dot(a, crate::geometry::vec3::cross(b, c)) / 6.0
            })
            .sum();
        let vol = signed_volume(&v, &f);
        assert!(vol > 0.0 && (vol - from_apex).abs() < 1e-9 * vol, "{vol} vs {from_apex}: the cone turns with the scan");
    }

    #[test]
    fn an_edge_that_crosses_itself_seen_from_its_plane_is_refused_with_a_place() {
        // A figure of eight in the plane z = 0.
        let m = 64;
        let mut v: Vec<P3> =
            (0..m).map(|i| i as f64 / m as f64 * std::f64::consts::TAU).map(|a| [10.0 * a.sin(), 5.0 * (2.0 * a).sin(), 0.1 * a.cos()]).collect();
        v.push([0.0, 0.0, 10.0]);
        let rim: Vec<u32> = (0..m as u32).collect();
        let mut f = Vec::new();
        match cap_in_place(&mut v, &mut f, &rim, 1.0) {
            Err(e @ CapError::RimCrossing(_)) => assert!(e.to_string().contains("--plane"), "{e}"),
            other => panic!("expected RimCrossing, got {other:?}"),
        }
    }
}
