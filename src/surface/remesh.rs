//! Isotropic remeshing of a closed surface to a target edge length h(x) (Botsch and
//! Kobbelt 2004): split edges longer than 4/3 h, collapse edges shorter than 4/5 h, flip
//! edges toward valence 6, relax tangentially, and put every vertex back on the reference
//! surface. Feature edges (the cap's rim, creases) are kept as lines: split along them,
//! collapsed only along them, never flipped, their vertices projected onto the reference
//! lines; corners, where three lines meet, stay put.
//! A last pass of angle-improving flips and needle collapses lifts the worst triangles.

use crate::hash::HashSet;

use rayon::prelude::*;
use serde::Serialize;

use crate::geometry::measures::min_angle;
use crate::geometry::projector::{LineProjector, Projector};
use crate::geometry::vec3::{cross, dot, norm, normalise, sub, P3};

#[derive(Debug, Clone, Default, Serialize)]
pub struct RemeshReport {
    pub iterations: usize,
    pub splits: usize,
    pub collapses: usize,
    pub flips: usize,
}

/// The reference a remeshed surface stays on: the surface itself and its feature line.
pub struct Reference<'a> {
    pub surface: &'a Projector,
    pub rim: &'a LineProjector,
}

/// Remeshes the closed manifold `(v, f)` to edge lengths `size(x)`. `features` are edges
/// of `f` to keep as a line. `at_vertices`, when given, is `size` at each vertex of `v`
/// (found faster by the caller). Returns the new surface and which of its vertices lie on a
/// feature line.
pub fn remesh(
    v: &[P3],
    f: &[[u32; 3]],
    features: &[[u32; 2]],
    size: &(dyn Fn(P3) -> f64 + Sync),
    at_vertices: Option<Vec<f64>>,
    reference: &Reference,
    iterations: usize,
) -> (Vec<P3>, Vec<[u32; 3]>, Vec<bool>, RemeshReport) {
    let mut m = Work::new(v, f, features, at_vertices.unwrap_or_else(|| v.par_iter().map(|&p| size(p)).collect()));
    let mut report = RemeshReport::default();
    for _ in 0..iterations {
        report.iterations += 1;
        let clock = std::time::Instant::now();
        report.splits += m.split_long(size);
        let split = clock.elapsed().as_secs_f64();
        report.collapses += m.collapse_short();
        let collapse = clock.elapsed().as_secs_f64();
        report.flips += m.flip_valence();
        let flip = clock.elapsed().as_secs_f64();
        m.relax(reference, size);
        let live = m.face_alive.iter().filter(|a| **a).count();
        log::debug!(
            "remesh iteration {}: {live} triangles; split {split:.2} s, collapse {:.2} s, flip {:.2} s, relax {:.2} s",
            report.iterations,
            collapse - split,
            flip - collapse,
            clock.elapsed().as_secs_f64() - flip
        );
    }
    report.flips += m.flip_angles();
    report.collapses += m.collapse_needles();
    report.flips += m.flip_angles();
    m.relax(reference, size);
    report.flips += m.flip_angles();
    let (v, f, feat) = m.compact();
    (v, f, feat, report)
}

struct Work {
    v: Vec<P3>,
    f: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    vf: Vec<Vec<u32>>,
    vertex_alive: Vec<bool>,
    feature_vertex: Vec<bool>,
    feature_edge: HashSet<(u32, u32)>,
    /// h at each vertex, refreshed when it moves; an edge wants the mean of its ends'.
    h: Vec<f64>,
    /// Reused lists of neighbours (a collapse looks at both ends').
    scratch: [Vec<u32>; 2],
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

fn mid(a: P3, b: P3) -> P3 {
    [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]))
}

fn normal(a: P3, b: P3, c: P3) -> P3 {
    cross(sub(b, a), sub(c, a))
}

impl Work {
    fn new(v: &[P3], f: &[[u32; 3]], features: &[[u32; 2]], h: Vec<f64>) -> Work {
        let mut vf = vec![Vec::new(); v.len()];
        for (j, t) in f.iter().enumerate() {
            for &i in t {
                vf[i as usize].push(j as u32);
            }
        }
        let mut feature_vertex = vec![false; v.len()];
        let mut feature_edge = HashSet::default();
        for &[a, b] in features {
            feature_vertex[a as usize] = true;
            feature_vertex[b as usize] = true;
            feature_edge.insert(key(a, b));
        }
        Work {
            v: v.to_vec(),
            f: f.to_vec(),
            face_alive: vec![true; f.len()],
            vf,
            vertex_alive: vec![true; v.len()],
            feature_vertex,
            feature_edge,
            h,
            scratch: Default::default(),
        }
    }

    fn edges(&self) -> Vec<(u32, u32)> {
        let mut e: Vec<(u32, u32)> = self
            .f
            .iter()
            .zip(&self.face_alive)
            .filter(|(_, a)| **a)
            .flat_map(|(t, _)| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .filter(|(a, b)| a < b)
            .collect();
        e.par_sort_unstable();
        e
    }

    /// The two faces using edge a-b, if exactly two do (as on a closed manifold).
    fn edge_faces(&self, a: u32, b: u32) -> Option<[u32; 2]> {
        let mut found = [u32::MAX; 2];
        let mut n = 0;
        for &j in &self.vf[a as usize] {
            if self.f[j as usize].contains(&b) {
                if n == 2 {
                    return None;
                }
                found[n] = j;
                n += 1;
            }
        }
        (n == 2).then_some(found)
    }

    fn neighbours(&self, a: u32) -> Vec<u32> {
        let mut n = Vec::new();
        self.neighbours_into(a, &mut n);
        n
    }

    /// The vertices joined to `a`, sorted, into `n` (cleared first).
    fn neighbours_into(&self, a: u32, n: &mut Vec<u32>) {
        n.clear();
        n.extend(self.vf[a as usize].iter().flat_map(|&j| self.f[j as usize]).filter(|&x| x != a));
        n.sort_unstable();
        n.dedup();
    }

    fn feature_degree(&self, a: u32) -> usize {
        self.neighbours(a).into_iter().filter(|&x| self.feature_edge.contains(&key(a, x))).count()
    }

    fn target(&self, a: u32, b: u32) -> f64 {
        0.5 * (self.h[a as usize] + self.h[b as usize])
    }

    fn len(&self, a: u32, b: u32) -> f64 {
        norm(sub(self.v[a as usize], self.v[b as usize]))
    }

    fn opposite(&self, face: u32, a: u32, b: u32) -> u32 {
        self.f[face as usize].into_iter().find(|&x| x != a && x != b).unwrap_or(a)
    }

    fn split(&mut self, a: u32, b: u32, size: &(dyn Fn(P3) -> f64 + Sync)) -> bool {
        let Some(faces) = self.edge_faces(a, b) else { return false };
        let m = self.v.len() as u32;
        let at = mid(self.v[a as usize], self.v[b as usize]);
        self.v.push(at);
        self.h.push(size(at));
        self.vertex_alive.push(true);
        self.vf.push(Vec::new());
        let on_feature = self.feature_edge.remove(&key(a, b));
        self.feature_vertex.push(on_feature);
        if on_feature {
            self.feature_edge.insert(key(a, m));
            self.feature_edge.insert(key(m, b));
        }
        for face in faces {
            let t = self.f[face as usize];
            // Rotate so that the face reads (x, y, c) with {x, y} = {a, b}.
            let r = (0..3).find(|&k| t[(k + 2) % 3] != a && t[(k + 2) % 3] != b).unwrap_or(0);
            let (x, y, c) = (t[r], t[(r + 1) % 3], t[(r + 2) % 3]);
            self.f[face as usize] = [x, m, c];
            let new = self.f.len() as u32;
            self.f.push([m, y, c]);
            self.face_alive.push(true);
            self.vf[y as usize].retain(|&j| j != face);
            self.vf[y as usize].push(new);
            self.vf[c as usize].push(new);
            self.vf[m as usize].push(face);
            self.vf[m as usize].push(new);
        }
        true
    }

    fn split_long(&mut self, size: &(dyn Fn(P3) -> f64 + Sync)) -> usize {
        let mut total = 0;
        for _ in 0..8 {
            let mut n = 0;
            for (a, b) in self.edges() {
                let l = self.len(a, b);
                if l > 4.0 / 3.0 * self.target(a, b) && self.split(a, b, size) {
                    n += 1;
                }
            }
            total += n;
            if n == 0 {
                break;
            }
        }
        total
    }

    /// Collapses edge a-b if the surface stays manifold, unfolded and without long edges.
    fn try_collapse(&mut self, a: u32, b: u32, max_ratio: f64) -> bool {
        let (fa, fb) = (self.feature_vertex[a as usize], self.feature_vertex[b as usize]);
        let along = self.feature_edge.contains(&key(a, b));
        // A corner (where three or more feature lines meet) never moves.
        // An edge far shorter than wanted (a sliver left by the clip) goes even at a corner.
        let tiny = self.len(a, b) < 1e-3 * self.target(a, b);
        let (ca, cb) = (fa && !tiny && self.feature_degree(a) > 2, fb && !tiny && self.feature_degree(b) > 2);
        let (keep, gone, at) = match (fa, fb) {
            (true, true) if (!along && !tiny) || (ca && cb) => return false,
            (true, true) if ca => (a, b, self.v[a as usize]),
            (true, true) if cb => (b, a, self.v[b as usize]),
            (true, false) => (a, b, self.v[a as usize]),
            (false, true) => (b, a, self.v[b as usize]),
            _ => (b, a, mid(self.v[a as usize], self.v[b as usize])),
        };
        let Some(faces) = self.edge_faces(a, b) else { return false };
        let opp = [self.opposite(faces[0], a, b), self.opposite(faces[1], a, b)];
        if opp[0] == opp[1] || opp.iter().any(|&o| self.vf[o as usize].len() <= 3) {
            return false;
        }
        let (mut na, mut nb) = (std::mem::take(&mut self.scratch[0]), std::mem::take(&mut self.scratch[1]));
        self.neighbours_into(gone, &mut na);
        self.neighbours_into(keep, &mut nb);
        let ok = self.collapse_allowed(a, b, gone, keep, at, faces, &na, &nb, max_ratio);
        if ok {
            self.collapse(a, b, gone, keep, at, faces, &na);
        }
        self.scratch = [na, nb];
        ok
    }

    /// Whether moving `gone` and `keep` (the ends of a-b, with `faces` on it) to `at` keeps
    /// the surface manifold, unfolded and without edges over `max_ratio` of the target.
    #[allow(clippy::too_many_arguments)]
    fn collapse_allowed(&self, a: u32, b: u32, gone: u32, keep: u32, at: P3, faces: [u32; 2], na: &[u32], nb: &[u32], max_ratio: f64) -> bool {
        let common = na.iter().filter(|x| nb.binary_search(x).is_ok()).count();
        if common != 2 {
            return false;
        }
        let limit = max_ratio * self.target(a, b);
        for &x in na.iter().chain(nb) {
            if x != a && x != b && norm(sub(self.v[x as usize], at)) > limit {
                return false;
            }
        }
        // No face may turn over: each keeps within 60° of its old normal, or of the ring's
        // mean normal where it was degenerate (a sliver from the clip has no direction).
        let ring = self.vf[gone as usize].iter().chain(&self.vf[keep as usize]);
        let mean = ring.clone().fold([0.0; 3], |n, &j| {
            let t = self.f[j as usize];
            let m = normal(self.v[t[0] as usize], self.v[t[1] as usize], self.v[t[2] as usize]);
            [n[0] + m[0], n[1] + m[1], n[2] + m[2]]
        });
        let l2 = (limit * limit).max(f64::MIN_POSITIVE);
        for &j in ring {
            if faces.contains(&j) {
                continue;
            }
            let t = self.f[j as usize];
            let mut old = normal(self.v[t[0] as usize], self.v[t[1] as usize], self.v[t[2] as usize]);
            if norm(old) < 1e-6 * l2 {
                old = mean;
            }
            let moved = t.map(|x| if x == gone || x == keep { at } else { self.v[x as usize] });
            let new = normal(moved[0], moved[1], moved[2]);
            if norm(new) < 1e-9 * l2 || dot(old, new) <= 0.5 * norm(old) * norm(new) {
                return false;
            }
        }
        true
    }

    /// Collapses a-b as `collapse_allowed` judged it; `na` are `gone`'s neighbours.
    #[allow(clippy::too_many_arguments)]
    fn collapse(&mut self, a: u32, b: u32, gone: u32, keep: u32, at: P3, faces: [u32; 2], na: &[u32]) {
        for j in faces {
            self.face_alive[j as usize] = false;
            for x in self.f[j as usize] {
                self.vf[x as usize].retain(|&k| k != j);
            }
        }
        let moved = std::mem::take(&mut self.vf[gone as usize]);
        for &j in &moved {
            for x in self.f[j as usize].iter_mut() {
                if *x == gone {
                    *x = keep;
                }
            }
        }
        self.vf[keep as usize].extend(moved);
        self.vertex_alive[gone as usize] = false;
        self.v[keep as usize] = at;
        self.h[keep as usize] = self.h[keep as usize].min(self.h[gone as usize]);
        if self.feature_vertex[gone as usize] {
            self.feature_edge.remove(&key(a, b));
            for &x in na {
                if self.feature_edge.remove(&key(gone, x)) {
                    self.feature_edge.insert(key(keep, x));
                }
            }
            self.feature_vertex[keep as usize] = true;
        }
    }

    fn collapse_short(&mut self) -> usize {
        // Shortest first (ties in vertex order).
        let mut edges: Vec<(f64, u32, u32)> = self.edges().into_iter().map(|(a, b)| (self.len(a, b), a, b)).collect();
        edges.par_sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        let mut n = 0;
        for (_, a, b) in edges {
            if !self.vertex_alive[a as usize] || !self.vertex_alive[b as usize] {
                continue;
            }
            let l = self.len(a, b);
            if l < 0.8 * self.target(a, b) && self.try_collapse(a, b, 4.0 / 3.0) {
                n += 1;
            }
        }
        n
    }

    /// The faces of edge a-b as (c, d) opposite vertices, if it can be flipped.
    fn flippable(&self, a: u32, b: u32) -> Option<(u32, u32, [u32; 2])> {
        if self.feature_edge.contains(&key(a, b)) {
            return None;
        }
        let faces = self.edge_faces(a, b)?;
        let (c, d) = (self.opposite(faces[0], a, b), self.opposite(faces[1], a, b));
        if c == d || self.vf[c as usize].iter().any(|&j| self.f[j as usize].contains(&d)) {
            return None;
        }
        if self.vf[a as usize].len() <= 3 || self.vf[b as usize].len() <= 3 {
            return None;
        }
        Some((c, d, faces))
    }

    /// Flips a-b to c-d if the new faces keep within 30° of the old ones' plane.
    fn flip(&mut self, a: u32, b: u32, c: u32, d: u32, faces: [u32; 2]) -> bool {
        // Orient: faces[0] holds a -> b (or b -> a); new faces follow the quad's order.
        let t0 = self.f[faces[0] as usize];
        let k = (0..3).find(|&k| t0[k] == a).unwrap_or(0);
        let (x, y) = if t0[(k + 1) % 3] == b { (a, b) } else { (b, a) };
        // Face 0 is (x, y, c), face 1 is (y, x, d): new faces (x, d, c) and (d, y, c).
        let (nx, ny) = ([x, d, c], [d, y, c]);
        let p = |i: u32| self.v[i as usize];
        let old = {
            let (n0, n1) = (normal(p(x), p(y), p(c)), normal(p(y), p(x), p(d)));
            normalise([n0[0] + n1[0], n0[1] + n1[1], n0[2] + n1[2]])
        };
        for t in [nx, ny] {
            let n = normal(p(t[0]), p(t[1]), p(t[2]));
            if norm(n) == 0.0 || dot(n, old) < 0.866 * norm(n) {
                return false;
            }
        }
        self.f[faces[0] as usize] = nx;
        self.f[faces[1] as usize] = ny;
        // Face 0 lost y and gained d; face 1 lost x and gained c.
        self.vf[y as usize].retain(|&j| j != faces[0]);
        self.vf[d as usize].push(faces[0]);
        self.vf[x as usize].retain(|&j| j != faces[1]);
        self.vf[c as usize].push(faces[1]);
        true
    }

    fn flip_valence(&mut self) -> usize {
        let mut n = 0;
        for (a, b) in self.edges() {
            let Some((c, d, faces)) = self.flippable(a, b) else { continue };
            let val = |i: u32| self.vf[i as usize].len() as i64;
            let target = |i: u32| if self.feature_vertex[i as usize] { 4 } else { 6 };
            let dev = |i: u32, change: i64| (val(i) + change - target(i)).abs();
            let before = dev(a, 0) + dev(b, 0) + dev(c, 0) + dev(d, 0);
            let after = dev(a, -1) + dev(b, -1) + dev(c, 1) + dev(d, 1);
            if after < before && self.flip(a, b, c, d, faces) {
                n += 1;
            }
        }
        n
    }

    /// Flips that raise the smaller of the two faces' smallest angles.
    fn flip_angles(&mut self) -> usize {
        let mut total = 0;
        for _ in 0..4 {
            let mut n = 0;
            for (a, b) in self.edges() {
                let Some((c, d, faces)) = self.flippable(a, b) else { continue };
                let p = |i: u32| self.v[i as usize];
                let before = min_angle(p(a), p(b), p(c)).min(min_angle(p(a), p(b), p(d)));
                let after = min_angle(p(c), p(d), p(a)).min(min_angle(p(c), p(d), p(b)));
                if after > before + 1.0 && self.flip(a, b, c, d, faces) {
                    n += 1;
                }
            }
            total += n;
            if n == 0 {
                break;
            }
        }
        total
    }

    /// Collapses the shortest edge of each triangle with an angle under 20°.
    fn collapse_needles(&mut self) -> usize {
        let mut n = 0;
        for j in 0..self.f.len() {
            if !self.face_alive[j] {
                continue;
            }
            let t = self.f[j];
            let p = |i: u32| self.v[i as usize];
            if min_angle(p(t[0]), p(t[1]), p(t[2])) >= 20.0 {
                continue;
            }
            let k = (0..3).min_by(|&x, &y| self.len(t[x], t[(x + 1) % 3]).total_cmp(&self.len(t[y], t[(y + 1) % 3]))).unwrap_or(0);
            if self.try_collapse(t[k], t[(k + 1) % 3], 1.5) {
                n += 1;
            }
        }
        n
    }

    /// Each free vertex to the area-weighted centre of its ring, moved in its tangent
    /// plane, then onto the reference; rim vertices along the rim.
    fn relax(&mut self, reference: &Reference, size: &(dyn Fn(P3) -> f64 + Sync)) {
        let new: Vec<Option<P3>> = (0..self.v.len())
            .into_par_iter()
            .map(|i| {
                if !self.vertex_alive[i] || self.vf[i].is_empty() {
                    return None;
                }
                let p = self.v[i];
                if self.feature_vertex[i] {
                    let along: Vec<u32> = self.neighbours(i as u32).into_iter().filter(|&x| self.feature_edge.contains(&key(i as u32, x))).collect();
                    match along.len() {
                        2 => {}
                        1 => return Some(reference.rim.project(p)),
                        _ => return None,
                    }
                    let c = mid(self.v[along[0] as usize], self.v[along[1] as usize]);
                    return Some(reference.rim.project(mid(p, c)));
                }
                let (mut c, mut n, mut w) = ([0.0; 3], [0.0; 3], 0.0);
                for &j in &self.vf[i] {
                    let t = self.f[j as usize].map(|x| self.v[x as usize]);
                    let nn = normal(t[0], t[1], t[2]);
                    let a = 0.5 * norm(nn);
                    for k in 0..3 {
                        c[k] += a * (t[0][k] + t[1][k] + t[2][k]) / 3.0;
                        n[k] += nn[k];
                    }
                    w += a;
                }
                if w <= 0.0 || norm(n) == 0.0 {
                    return None;
                }
                let c = c.map(|x| x / w);
                let n = normalise(n);
                let off = dot(n, sub(p, c));
                let q = [0, 1, 2].map(|k| c[k] + off * n[k]);
                Some(reference.surface.project(q).point)
            })
            .collect();
        for (i, x) in new.into_iter().enumerate() {
            if let Some(x) = x {
                self.v[i] = x;
            }
        }
        let h: Vec<f64> = self.v.par_iter().zip(&self.vertex_alive).map(|(&p, &alive)| if alive { size(p) } else { 0.0 }).collect();
        self.h = h;
    }

    fn compact(self) -> (Vec<P3>, Vec<[u32; 3]>, Vec<bool>) {
        let mut index = vec![u32::MAX; self.v.len()];
        let mut v = Vec::new();
        let mut feat = Vec::new();
        let mut f = Vec::new();
        for (t, alive) in self.f.iter().zip(&self.face_alive) {
            if !alive {
                continue;
            }
            f.push(t.map(|i| {
                if index[i as usize] == u32::MAX {
                    index[i as usize] = v.len() as u32;
                    v.push(self.v[i as usize]);
                    feat.push(self.feature_vertex[i as usize]);
                }
                index[i as usize]
            }));
        }
        (v, f, feat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::icosphere::icosphere;
    use crate::geometry::topology::topology;

    #[test]
    fn a_coarse_sphere_remeshed_to_h_stays_on_the_sphere_with_good_angles() {
        let coarse = icosphere(10.0, 2);
        let fine = icosphere(10.0, 6);
        let proj = Projector::new(&fine.v, &fine.f).unwrap();
        let rim = LineProjector::new(&fine.v, &[]);
        let reference = Reference { surface: &proj, rim: &rim };
        let (v, f, _, _) = remesh(&coarse.v, &coarse.f, &[], &|_| 1.5, None, &reference, 8);
        let t = topology(v.len(), &f);
        assert_eq!((t.boundary_edges, t.non_manifold_edges, t.components), (0, 0, 1));
        let worst = v.iter().map(|p| (norm(*p) - 10.0).abs()).fold(0.0, f64::max);
        assert!(worst < 0.01, "{worst}");
        let angles: Vec<f64> = f.iter().map(|t| min_angle(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize])).collect();
        let good = angles.iter().filter(|a| **a >= 30.0).count() as f64 / angles.len() as f64;
        assert!(good > 0.97, "{good}");
        let mean_edge = crate::surface::clean::mean_edge(&v, &f);
        assert!((mean_edge - 1.5).abs() < 0.25, "{mean_edge}");
    }
}
