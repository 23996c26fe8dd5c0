//! Notches of a jagged open edge that reach above the base plane. A plane held below every
//! marker (one close to the edge) can pass under the edge's higher notches: the clip then
//! leaves loops that run partly on the plane and partly up along the scan's own edge. Each
//! such excursion is closed by a skirt: the edge's vertices dropped straight onto the plane,
//! each joined to its drop by two triangles; the cap then spans the loop with the drops in
//! the excursion's place.

use serde::Serialize;

use crate::geometry::boundary_loops::loop_extent;
use crate::geometry::vec3::P3;
use crate::surface::base_plane::Plane;

/// One notch closed.
#[derive(Debug, Clone, Serialize)]
pub struct Notch {
    pub centre: P3,
    /// How far the edge rises above the plane, and how many of its vertices.
    pub height: f64,
    pub vertices: usize,
}

/// Edge vertices less than this share of h above the plane are moved onto it instead: a
/// skirt that low would only be slivers.
const SNAP: f64 = 0.05;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("an open edge of {vertices} vertices near ({:.1}, {:.1}, {:.1}) is not on the plane", .centre[0], .centre[1], .centre[2])]
pub struct OffPlane {
    pub centre: P3,
    pub vertices: usize,
}

/// Closes every excursion of `loops` (open-edge loops of the clipped scan `(v, f)`, none
/// below `plane`) above the plane by a skirt down to it (all round a loop with no vertex
/// within `tol` of the plane); returns the loops on the plane that remain for the cap, and
/// the notches closed.
pub fn close_notches(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, loops: &[Vec<u32>], plane: &Plane, h: f64, tol: f64) -> Result<Closed, OffPlane> {
    let mut on_plane = Vec::new();
    let mut notches = Vec::new();
    let drop = |x: P3, d: f64| [0, 1, 2].map(|m| x[m] - d * plane.normal[m]);
    let mut creases = Vec::new();
    for l in loops {
        let l = &unpinched(v, f, l);
        for &i in l {
            let d = plane.height(v[i as usize]);
            if d.abs() > tol && d.abs() < SNAP * h {
                v[i as usize] = drop(v[i as usize], d);
            }
        }
        let on = |v: &[P3], i: u32| plane.height(v[i as usize]).abs() <= tol;
        let Some(start) = l.iter().position(|&i| on(v, i)) else {
            // A loop wholly above the plane: the skirt goes all round it.
            if l.iter().any(|&i| plane.height(v[i as usize]) < 0.0) {
                return Err(OffPlane { centre: loop_extent(v, l).0, vertices: l.len() });
            }
            let drops = drop_all(v, l, plane);
            let m = l.len();
            for s in 0..m {
                f.push([l[s], l[(s + 1) % m], drops[(s + 1) % m]]);
                f.push([l[s], drops[(s + 1) % m], drops[s]]);
                creases.push([l[s], l[(s + 1) % m]]);
            }
            let top = l.iter().map(|&i| plane.height(v[i as usize])).fold(0.0, f64::max);
            notches.push(Notch { centre: loop_extent(v, l).0, height: top, vertices: m });
            on_plane.push(drops);
            continue;
        };
        let l: Vec<u32> = l[start..].iter().chain(&l[..start]).copied().collect();
        let n = l.len();
        let mut out = Vec::new();
        let mut k = 0;
        while k < n {
            if on(v, l[k]) {
                out.push(l[k]);
                k += 1;
                continue;
            }
            // An excursion l[k..j] between the plane's vertices a = l[k - 1] and b = l[j % n],
            // each of its vertices r joined to its drop q: triangles (a r₀ q₀), (rᵢ rᵢ₊₁ qᵢ₊₁),
            // (rᵢ qᵢ₊₁ qᵢ), (rₘ b qₘ). (The surface is oriented as a whole afterwards.)
            let mut j = k;
            while !on(v, l[j % n]) {
                j += 1;
            }
            let run = &l[k..j];
            let (a, b) = (l[k - 1], l[j % n]);
            let top = run.iter().map(|&i| plane.height(v[i as usize])).fold(0.0, f64::max);
            let drops = drop_all(v, run, plane);
            f.push([a, run[0], drops[0]]);
            for s in 0..run.len() - 1 {
                f.push([run[s], run[s + 1], drops[s + 1]]);
                f.push([run[s], drops[s + 1], drops[s]]);
            }
            f.push([run[run.len() - 1], b, drops[run.len() - 1]]);
            creases.push([a, run[0]]);
            creases.extend(run.windows(2).map(|w| [w[0], w[1]]));
            creases.push([run[run.len() - 1], b]);
            let centre = loop_extent(v, run).0;
            log::debug!("fix: notch of {} edge vertices near ({:.1}, {:.1}, {:.1}), {:.2} high", run.len(), centre[0], centre[1], centre[2], top);
            notches.push(Notch { centre, height: top, vertices: run.len() });
            out.extend(drops);
            k = j;
        }
        on_plane.push(out);
    }
    Ok(Closed { on_plane, notches, creases })
}

/// What [`close_notches`] made: the loops on the plane left for the cap, the notches, and
/// the scan's edge above the plane as edges (the crease between skin and skirt).
pub struct Closed {
    pub on_plane: Vec<Vec<u32>>,
    pub notches: Vec<Notch>,
    pub creases: Vec<[u32; 2]>,
}

/// The loop `l` with every lasso cut off: where it passes a point twice (a bite out of
/// the scan's edge that touches it at one vertex, or at two vertices at one place), the shorter way round between the two
/// passes is closed as a hole (`fill_holes::patch`) and the loop goes on past it.
fn unpinched(v: &mut Vec<P3>, f: &mut Vec<[u32; 3]>, l: &[u32]) -> Vec<u32> {
    let mut l = l.to_vec();
    loop {
        // By place, not index: the two passes may be two vertices at one point.
        let mut last = crate::hash::HashMap::<[u64; 3], usize>::default();
        let mut lasso = None;
        for (k, &i) in l.iter().enumerate() {
            let key = v[i as usize].map(f64::to_bits);
            if let Some(&t) = last.get(&key) {
                lasso = Some((t, k));
                break;
            }
            last.insert(key, k);
        }
        let Some((t, k)) = lasso else { return l };
        if l[k] != l[t] {
            // Two vertices at one point become one, so that the patch meets the scan's edges.
            let (from, to) = (l[k], l[t]);
            f.iter_mut().flatten().filter(|i| **i == from).for_each(|i| *i = to);
            l[k] = to;
        }
        // The lasso l[t..k] (from the vertex round to it again) and the rest of the loop.
        let (inner, outer) = (k - t, l.len() - (k - t));
        if inner <= outer {
            if inner >= 3 {
                crate::surface::fill_holes::patch(v, f, &l[t..k]);
            }
            l.drain(t..k);
        } else {
            let rest: Vec<u32> = l[k..].iter().chain(&l[..t]).copied().collect();
            if rest.len() >= 3 {
                crate::surface::fill_holes::patch(v, f, &rest);
            }
            l = l[t..k].to_vec();
        }
    }
}

/// New vertices: those of `run` dropped straight onto `plane`.
fn drop_all(v: &mut Vec<P3>, run: &[u32], plane: &Plane) -> Vec<u32> {
    run.iter()
        .map(|&r| {
            let (x, d) = (v[r as usize], plane.height(v[r as usize]));
            v.push([0, 1, 2].map(|m| x[m] - d * plane.normal[m]));
            (v.len() - 1) as u32
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::topology::topology;

    /// A strip of skin standing on the plane z = 0 (the kept side up), x in 0..20,
    /// y = 0, z from its lower edge up to 10, with the lower edge rising to `notch` over
    /// x in 6..14; its lower edge is the open loop's bottom.
    fn wall(notch: f64) -> (Vec<P3>, Vec<[u32; 3]>, Vec<u32>) {
        let (nx, nz) = (21usize, 11usize);
        let bottom = |x: f64| if (6.0..=14.0).contains(&x) { notch * (1.0 - ((x - 10.0) / 4.0).abs()).min(0.5) * 2.0 } else { 0.0 };
        let mut v = Vec::new();
        for j in 0..nz {
            for i in 0..nx {
                let x = i as f64;
                let z0 = bottom(x);
                // Bent a little, as skin is (a flat patch would lie in the wall's own plane).
                v.push([x, 0.02 * (x - 10.0).powi(2), z0 + (10.0 - z0) * j as f64 / (nz - 1) as f64]);
            }
        }
        let at = |i: usize, j: usize| (j * nx + i) as u32;
        let mut f = Vec::new();
        for j in 0..nz - 1 {
            for i in 0..nx - 1 {
                f.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                f.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        (v, f, (0..nx).map(|i| at(i, 0)).collect())
    }

    #[test]
    fn a_notch_above_the_plane_is_skirted_down_to_it() {
        let (mut v, mut f, bottom) = wall(3.0);
        let plane = Plane { origin: [0.0; 3], normal: [0.0, 0.0, 1.0] };
        // The bottom edge as an open path closed by the wall's sides and top, as a loop.
        let before = f.len();
        let Closed { on_plane: on, notches, .. } = close_notches(&mut v, &mut f, &[bottom.clone()], &plane, 1.0, 1e-6).unwrap();
        assert_eq!(notches.len(), 1);
        let n = &notches[0];
        assert!((n.height - 3.0).abs() < 1e-9 && n.vertices == 7, "{n:?}");
        assert_eq!(f.len() - before, 2 * n.vertices);
        // Every vertex of the loop left for the cap lies on the plane, and it runs from the
        // first bottom vertex to the last.
        let l = &on[0];
        assert!(l.iter().all(|&i| v[i as usize][2].abs() < 1e-9));
        assert_eq!((l[0], *l.last().unwrap()), (bottom[0], *bottom.last().unwrap()));
        // The skirt joins the excursion to its drop: along the bottom, every edge of the
        // wall's old lower edge above the plane is now in two triangles, and the edges of the
        // loop left for the cap in one (the cap's side is still open).
        let t = topology(v.len(), &f);
        assert_eq!(t.non_manifold_edges, 0);
        let mut uses = crate::hash::HashMap::<[u32; 2], usize>::default();
        for tri in &f {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                *uses.entry([a.min(b), a.max(b)]).or_default() += 1;
            }
        }
        for w in bottom.windows(2) {
            let e = [w[0].min(w[1]), w[0].max(w[1])];
            let raised = v[w[0] as usize][2] > 1e-9 || v[w[1] as usize][2] > 1e-9;
            assert_eq!(uses[&e], if raised { 2 } else { 1 }, "edge {e:?}");
        }
        for w in l.windows(2) {
            assert_eq!(uses[&[w[0].min(w[1]), w[0].max(w[1])]], 1);
        }
    }

    #[test]
    fn a_shallow_excursion_is_moved_onto_the_plane() {
        let (mut v, mut f, bottom) = wall(0.04);
        let plane = Plane { origin: [0.0; 3], normal: [0.0, 0.0, 1.0] };
        let before = f.len();
        let Closed { on_plane: on, notches, .. } = close_notches(&mut v, &mut f, &[bottom.clone()], &plane, 1.0, 1e-6).unwrap();
        assert!(notches.is_empty() && f.len() == before);
        assert_eq!(on[0], bottom);
        assert!(bottom.iter().all(|&i| v[i as usize][2] == 0.0));
    }

    #[test]
    fn a_loop_below_the_plane_is_refused_and_one_above_it_skirted_all_round() {
        let (mut v, mut f, bottom) = wall(0.0);
        let plane = Plane { origin: [0.0, 0.0, 1.0], normal: [0.0, 0.0, 1.0] };
        assert!(matches!(close_notches(&mut v, &mut f, &[bottom.clone()], &plane, 1.0, 1e-6), Err(OffPlane { .. })));
        let plane = Plane { origin: [0.0, 0.0, -2.0], normal: [0.0, 0.0, 1.0] };
        let before = f.len();
        let Closed { on_plane: on, notches, .. } = close_notches(&mut v, &mut f, &[bottom.clone()], &plane, 1.0, 1e-6).unwrap();
        assert_eq!(notches.len(), 1);
        assert_eq!(f.len() - before, 2 * bottom.len());
        assert_eq!(on[0].len(), bottom.len());
        assert!(on[0].iter().all(|&i| (v[i as usize][2] + 2.0).abs() < 1e-12));
    }
}
