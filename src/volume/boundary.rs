//! The boundary of a tet mesh: faces used by one tet, oriented outward, and the electrode
//! each lies under.

use crate::hash::HashMap;

use super::quality::volume;

type P3 = [f64; 3];

/// Faces used by exactly one tet, wound so that their normal points out of that tet.
pub fn boundary_faces(p: &[P3], t: &[[u32; 4]]) -> Vec<[u32; 3]> {
    let mut count: HashMap<[u32; 3], (u32, [u32; 3])> = crate::hash::map_with_capacity(t.len() * 2);
    for tet in t {
        // Faces opposite each vertex, wound outward for a positive tet ((b-a)×(c-a) of face
        // (a, b, c) points away from the fourth vertex).
        let faces = [[tet[1], tet[2], tet[3]], [tet[0], tet[3], tet[2]], [tet[0], tet[1], tet[3]], [tet[0], tet[2], tet[1]]];
        let positive = {
            let [a, b, c, d] = tet.map(|i| p[i as usize]);
            volume(a, b, c, d) > 0.0
        };
        for f in faces {
            let f = if positive { f } else { [f[0], f[2], f[1]] };
            let mut key = f;
            key.sort_unstable();
            count.entry(key).and_modify(|e| e.0 += 1).or_insert((1, f));
        }
    }
    let mut out: Vec<[u32; 3]> = count.into_values().filter(|(n, _)| *n == 1).map(|(_, f)| f).collect();
    out.sort_unstable();
    out
}

/// For each boundary face, the ID of the electrode whose disc holds its centroid (chord
/// distance within the radius, facing the same way), else 0 (skin).
pub fn electrode_tags(p: &[P3], faces: &[[u32; 3]], electrodes: &[(u32, P3, P3, f64)]) -> Vec<i32> {
    faces
        .iter()
        .map(|f| {
            let c = [0, 1, 2].map(|k| f.iter().map(|&i| p[i as usize][k]).sum::<f64>() / 3.0);
            let [a, b, cc] = f.map(|i| p[i as usize]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]];
            let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            electrodes
                .iter()
                .find(|(_, centre, normal, r)| {
                    let d2: f64 = (0..3).map(|k| (c[k] - centre[k]).powi(2)).sum();
                    d2 <= r * r && (0..3).map(|k| n[k] * normal[k]).sum::<f64>() > 0.0
                })
                .map_or(0, |e| e.0 as i32)
        })
        .collect()
}

/// Area of a triangle.
pub fn area(p: &[P3], f: [u32; 3]) -> f64 {
    let [a, b, c] = f.map(|i| p[i as usize]);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_of_a_tet_point_out() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let faces = boundary_faces(&p, &[[0, 1, 2, 3]]);
        assert_eq!(faces.len(), 4);
        let centre = [0.25; 3];
        for f in faces {
            let [a, b, c] = f.map(|i| p[i as usize]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let out: f64 = (0..3).map(|k| n[k] * (a[k] - centre[k])).sum();
            assert!(out > 0.0, "face {f:?} points in");
        }
    }
}
