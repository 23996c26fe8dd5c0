//! Electrode contours on a fixed surface: each contour point takes the nearest surface
//! vertex within reach and moves it there (along the surface), so that the contour's nodes
//! are vertices of the boundary itself instead of extra nodes wedged between the surface's
//! own (which leave flat tets and dents). A vertex moves only if none of its triangles
//! turns by more than 60°, and each vertex serves one contour point.

use std::collections::HashMap;

use crate::mesh::SurfaceMesh;
use crate::vec3::{cross, dot, norm, sub, P3};

fn unit_normal(v: &[P3], t: [u32; 3]) -> P3 {
    let [a, b, c] = t.map(|i| v[i as usize]);
    let n = cross(sub(b, a), sub(c, a));
    let l = norm(n);
    if l > 0.0 { n.map(|x| x / l) } else { [0.0; 3] }
}

/// `surface` with vertices moved onto `points` (each within `reach` of its vertex), and
/// for each point the vertex now on it, if any.
pub fn snap_contours(surface: &SurfaceMesh, points: &[P3], reach: f64) -> (SurfaceMesh, Vec<Option<u32>>) {
    let mut v = surface.v.clone();
    let cell = |x: &P3| x.map(|c| (c / reach).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, x) in surface.v.iter().enumerate() {
        grid.entry(cell(x)).or_default().push(i as u32);
    }
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); v.len()];
    for (k, t) in surface.f.iter().enumerate() {
        for &i in t {
            faces_of[i as usize].push(k as u32);
        }
    }
    let mut taken = vec![false; v.len()];
    let mut on = Vec::with_capacity(points.len());
    for p in points {
        let c = cell(p);
        let mut near: Vec<(f64, u32)> = Vec::new();
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &i in grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).into_iter().flatten() {
                        let d = norm(sub(surface.v[i as usize], *p));
                        if d <= reach && !taken[i as usize] {
                            near.push((d, i));
                        }
                    }
                }
            }
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let chosen = near.into_iter().map(|(_, i)| i).find(|&i| {
            let before: Vec<P3> = faces_of[i as usize].iter().map(|&k| unit_normal(&v, surface.f[k as usize])).collect();
            let old = v[i as usize];
            v[i as usize] = *p;
            let ok = faces_of[i as usize].iter().zip(&before).all(|(&k, n0)| dot(unit_normal(&v, surface.f[k as usize]), *n0) >= 0.5);
            if !ok {
                v[i as usize] = old;
            }
            ok
        });
        if let Some(i) = chosen {
            taken[i as usize] = true;
        }
        on.push(chosen);
    }
    let mut out = surface.clone();
    out.v = v;
    (out, on)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_near_vertices_take_them_and_far_ones_are_left() {
        let s = crate::surface::icosphere::icosphere(10.0, 3);
        let target = [s.v[0][0] + 0.1, s.v[0][1], s.v[0][2]];
        let far = [100.0, 0.0, 0.0];
        let (out, on) = snap_contours(&s, &[target, far], 1.0);
        assert_eq!(on, vec![Some(0), None]);
        assert_eq!(out.v[0], target);
        assert_eq!(out.v[1..], s.v[1..]);
    }
}
