//! Where a cut outline nearly touches itself: a plane that passes a fold or saddle of the
//! skin at just its height leaves a rim whose two sides meet at a point, and no remeshing
//! can make good triangles in a gap of nothing.

use crate::geometry::vec3::P3;

/// The cut of the surface `(v, f)` by the plane through `origin` with unit `normal`: one
/// point per edge whose ends lie on opposite sides, chained into outlines (closed where the
/// surface is, open where it has a boundary).
pub fn plane_outline(v: &[P3], f: &[[u32; 3]], origin: P3, normal: P3) -> Vec<Vec<P3>> {
    use crate::hash::HashMap;
    let height: Vec<f64> = v.iter().map(|x| crate::geometry::vec3::dot(normal, crate::geometry::vec3::sub(*x, origin))).collect();
    // A vertex exactly in the plane counts as above it, so every crossing is one edge.
    let above = |i: u32| height[i as usize] >= 0.0;
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    // Each crossed edge with the (at most two) others it is joined to through a triangle.
    let mut links: HashMap<(u32, u32), Vec<(u32, u32)>> = HashMap::default();
    for t in f {
        let crossed: Vec<(u32, u32)> = (0..3).map(|k| (t[k], t[(k + 1) % 3])).filter(|&(a, b)| above(a) != above(b)).map(|(a, b)| key(a, b)).collect();
        if let [a, b] = crossed[..] {
            links.entry(a).or_default().push(b);
            links.entry(b).or_default().push(a);
        }
    }
    let point = |(a, b): (u32, u32)| {
        let (ha, hb) = (height[a as usize], height[b as usize]);
        let s = ha / (ha - hb);
        let (pa, pb) = (v[a as usize], v[b as usize]);
        [0, 1, 2].map(|k| pa[k] + s * (pb[k] - pa[k]))
    };
    let mut edges: Vec<(u32, u32)> = links.keys().copied().collect();
    edges.sort_unstable();
    // Open chains start at an end (an edge with one link); then the closed ones.
    edges.sort_by_key(|e| links[e].len() != 1);
    let mut seen: crate::hash::HashSet<(u32, u32)> = crate::hash::HashSet::default();
    let mut out = Vec::new();
    for start in edges {
        if !seen.insert(start) {
            continue;
        }
        let mut chain = vec![point(start)];
        let mut at = start;
        while let Some(&next) = links[&at].iter().find(|e| !seen.contains(e)) {
            seen.insert(next);
            chain.push(point(next));
            at = next;
        }
        out.push(chain);
    }
    out
}

/// The first place where two points of `loops` (outlines, each closed) lie within `gap`
/// of each other while the way between them along the outline is longer than `along` (or
/// they lie on different loops); none if the outline keeps its clearance.
pub fn pinch(loops: &[Vec<P3>], gap: f64, along: f64) -> Option<P3> {
    // Each point with its loop, arc position and the loop's length.
    let mut at: Vec<(usize, f64, f64, P3)> = Vec::new();
    for (k, l) in loops.iter().enumerate() {
        let mut s = 0.0;
        let start = at.len();
        for i in 0..l.len() {
            let x = l[i];
            at.push((k, s, 0.0, x));
            s += crate::geometry::vec3::norm(crate::geometry::vec3::sub(l[(i + 1) % l.len()], x));
        }
        at[start..].iter_mut().for_each(|e| e.2 = s);
    }
    let cell = |x: &P3| x.map(|c| (c / gap).floor() as i64);
    let mut grid: crate::hash::HashMap<[i64; 3], Vec<usize>> = crate::hash::HashMap::default();
    for (i, e) in at.iter().enumerate() {
        grid.entry(cell(&e.3)).or_default().push(i);
    }
    for (i, &(k, s, length, x)) in at.iter().enumerate() {
        let c = cell(&x);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &j in grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).into_iter().flatten() {
                        let (kj, sj, _, y) = at[j];
                        if j <= i || crate::geometry::vec3::norm(crate::geometry::vec3::sub(x, y)) >= gap {
                            continue;
                        }
                        let apart = if kj != k { f64::INFINITY } else { (s - sj).abs().min(length - (s - sj).abs()) };
                        if apart > along {
                            return Some([0, 1, 2].map(|m| 0.5 * (x[m] + y[m])));
                        }
                    }
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize, f: impl Fn(f64) -> P3) -> Vec<P3> {
        (0..n).map(|i| f(std::f64::consts::TAU * i as f64 / n as f64)).collect()
    }

    #[test]
    fn a_circle_has_none_and_a_figure_eight_has_its_waist() {
        let circle = ring(400, |a| [10.0 * a.cos(), 10.0 * a.sin(), 0.0]);
        assert_eq!(pinch(&[circle], 0.5, 2.0), None);
        // A lemniscate-like outline whose two lobes come within 0.2 of each other at x = 0.
        let eight = ring(400, |a| [10.0 * a.cos(), 5.0 * a.sin() * (0.0004 + a.cos().powi(2)).sqrt(), 0.0]);
        let at = pinch(&[eight], 0.5, 2.0).expect("the waist is found");
        assert!(at[0].abs() < 0.5 && at[1].abs() < 0.5, "{at:?}");
        // Two loops near each other.
        let two = [ring(100, |a| [a.cos(), a.sin(), 0.0]), ring(100, |a| [2.3 + a.cos(), a.sin(), 0.0])];
        assert!(pinch(&two, 0.4, 2.0).is_some());
        assert!(pinch(&two, 0.2, 2.0).is_none());
    }

    #[test]
    fn the_outline_of_a_sphere_cut_at_its_equator_is_one_circle() {
        let s = crate::geometry::icosphere::icosphere(10.0, 4);
        let loops = plane_outline(&s.v, &s.f, [0.0, 0.0, 0.3], [0.0, 0.0, 1.0]);
        assert_eq!(loops.len(), 1);
        let r = (100.0f64 - 0.09).sqrt();
        // Chords of the sphere's flat triangles lie a little inside it.
        assert!(loops[0].iter().all(|x| (x[2] - 0.3).abs() < 1e-9 && ((x[0] * x[0] + x[1] * x[1]).sqrt() - r).abs() < 0.05 * r));
        assert!(loops[0].len() > 50);
    }
}
