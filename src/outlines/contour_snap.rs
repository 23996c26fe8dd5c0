//! Electrode contours drawn on a fixed surface with its own vertices and edges: each
//! contour point takes the nearest surface vertex within reach and moves it there (along
//! the surface), so that the contour's nodes are vertices of the boundary itself instead of
//! extra nodes wedged between the surface's own (which leave flat tets and dents); where
//! two consecutive contour vertices are not joined by an edge, the edge between them is
//! flipped, or the sides the line between them crosses are split where it crosses them
//! (the new vertices lie on the surface's own triangles); the faces inside a closed
//! contour are then the electrode's (flood fill from its centre). A vertex moves, and an
//! edge flips, only if no triangle turns by more than 60°; each vertex serves one contour
//! point.

use crate::hash::HashMap;

use crate::geometry::rings::Outline;
use crate::geometry::vec3::{cross, dot, norm, sub, P3};
use crate::mesh::{SurfaceMesh, TaggedSurface};

fn unit_normal(v: &[P3], t: [u32; 3]) -> P3 {
    let [a, b, c] = t.map(|i| v[i as usize]);
    let n = cross(sub(b, a), sub(c, a));
    let l = norm(n);
    if l > 0.0 {
        n.map(|x| x / l)
    } else {
        [0.0; 3]
    }
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

struct Work {
    v: Vec<P3>,
    f: Vec<[u32; 3]>,
    faces_of: Vec<Vec<u32>>,
    edge_faces: HashMap<(u32, u32), Vec<u32>>,
    /// A walk splits no side nearer than this to either end of the line it draws.
    close: f64,
}

/// The share of the reach (`draw_contours`) within which a walk flips the side it crosses
/// rather than split it next to an end of its line. At h = 2.19 on phantom seed 1 (truth
/// electrodes) a split 0.07 h from an outline vertex, across a thin triangle, left an edge
/// four tets of 5.6-9.6° stood on; phantom seeds 1-5 at their own h draw none under 0.15 h.
const CLOSE_SHARE: f64 = 0.2;

impl Work {
    fn new(surface: &SurfaceMesh, close: f64) -> Work {
        let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); surface.v.len()];
        let mut edge_faces: HashMap<(u32, u32), Vec<u32>> = HashMap::default();
        for (k, t) in surface.f.iter().enumerate() {
            for j in 0..3 {
                faces_of[t[j] as usize].push(k as u32);
                edge_faces.entry(key(t[j], t[(j + 1) % 3])).or_default().push(k as u32);
            }
        }
        Work { v: surface.v.clone(), f: surface.f.clone(), faces_of, edge_faces, close }
    }

    /// Moves vertex i to p if none of its triangles turns by more than 60°.
    fn try_move(&mut self, i: u32, p: P3) -> bool {
        let before: Vec<P3> = self.faces_of[i as usize].iter().map(|&k| unit_normal(&self.v, self.f[k as usize])).collect();
        let old = self.v[i as usize];
        self.v[i as usize] = p;
        let ok = self.faces_of[i as usize].iter().zip(&before).all(|(&k, n0)| dot(unit_normal(&self.v, self.f[k as usize]), *n0) >= 0.5);
        if !ok {
            self.v[i as usize] = old;
        }
        ok
    }

    fn add_face(&mut self, t: [u32; 3]) -> u32 {
        let k = self.f.len() as u32;
        self.f.push(t);
        for j in 0..3 {
            self.faces_of[t[j] as usize].push(k);
            self.edge_faces.entry(key(t[j], t[(j + 1) % 3])).or_default().push(k);
        }
        k
    }

    fn set_face(&mut self, k: u32, t: [u32; 3]) {
        let old = self.f[k as usize];
        for j in 0..3 {
            self.faces_of[old[j] as usize].retain(|&f| f != k);
            let e = key(old[j], old[(j + 1) % 3]);
            if let Some(fs) = self.edge_faces.get_mut(&e) {
                fs.retain(|&f| f != k);
                if fs.is_empty() {
                    self.edge_faces.remove(&e);
                }
            }
        }
        self.f[k as usize] = t;
        for j in 0..3 {
            self.faces_of[t[j] as usize].push(k);
            self.edge_faces.entry(key(t[j], t[(j + 1) % 3])).or_default().push(k);
        }
    }

    /// Inserts p (on the surface) as a new vertex in the nearest of the triangles `near` it
    /// lies in (seen along the triangle's normal, give or take 5 % of it): a split into
    /// three, or of the edge it lies next to (and of the triangle across) when it is close to
    /// one. Returns the new vertex, or None if p lies in none of them. (The one holding p
    /// most centrally was taken before: at `--gradient 0.5` on phantom seed 1 a coarse
    /// triangle 2.4 from p, electrode 30 then 5.1 % too large.)
    fn insert(&mut self, p: P3, near: &[u32]) -> Option<u32> {
        let mut best: Option<(f64, u32, [f64; 3])> = None;
        for &k in near {
            let [a, b, c] = self.f[k as usize].map(|i| self.v[i as usize]);
            let n = cross(sub(b, a), sub(c, a));
            let nn = dot(n, n);
            if nn <= 0.0 {
                continue;
            }
            let bary = [dot(cross(sub(c, b), sub(p, b)), n) / nn, dot(cross(sub(a, c), sub(p, c)), n) / nn, dot(cross(sub(b, a), sub(p, a)), n) / nn];
            let off = dot(n, sub(p, a)).abs() / nn.sqrt();
            if bary.iter().all(|&x| x >= -0.05) && best.is_none_or(|(d, _, _)| off < d) {
                best = Some((off, k, bary));
            }
        }
        let (_, k, bary) = best?;
        let t = self.f[k as usize];
        // Onto the triangle's plane (the surface may have moved since p was taken on it).
        let [a, b, c] = t.map(|i| self.v[i as usize]);
        let n = cross(sub(b, a), sub(c, a));
        let off = dot(n, sub(p, a)) / dot(n, n);
        let p = [0, 1, 2].map(|m| p[m] - off * n[m]);
        let i = self.v.len() as u32;
        self.v.push(p);
        self.faces_of.push(Vec::new());
        let j = (0..3).min_by(|&x, &y| bary[x].total_cmp(&bary[y])).expect("three corners");
        if bary[j] >= 0.15 {
            self.set_face(k, [t[0], t[1], i]);
            self.add_face([t[1], t[2], i]);
            self.add_face([t[2], t[0], i]);
            return Some(i);
        }
        // Near the edge opposite corner j: split it and the triangle across.
        self.split_edge(k, j, i);
        Some(i)
    }

    /// Splits the side of triangle k opposite its corner j, and the triangle across, at the
    /// new vertex i (on that side).
    fn split_edge(&mut self, k: u32, j: usize, i: u32) {
        let t = self.f[k as usize];
        let (x, y) = (t[(j + 1) % 3], t[(j + 2) % 3]);
        let other = self.edge_faces.get(&key(x, y)).and_then(|fs| fs.iter().copied().find(|&o| o != k));
        self.set_face(k, [t[j], x, i]);
        self.add_face([t[j], i, y]);
        if let Some(o) = other {
            let u = self.f[o as usize];
            let m = u.iter().position(|&z| z != x && z != y).expect("a third corner");
            let z = u[m];
            // u runs y → x at its edge: (z, y, x) in order.
            self.set_face(o, [z, y, i]);
            self.add_face([z, i, x]);
        }
    }

    /// Draws a → b as a path of surface edges by walking the straight line across the
    /// triangles: each side it crosses is split where it crosses (the new vertex lies on the
    /// surface's own triangles, so nothing moves), or passed through at a free vertex when
    /// the crossing is within a fifth of the side from it. Returns the vertices between.
    fn walk(&mut self, a: u32, b: u32, locked: &crate::hash::HashSet<(u32, u32)>, taken: &[bool]) -> Option<Vec<u32>> {
        let mut path = Vec::new();
        let mut cur = a;
        for _ in 0..32 {
            if self.edge_faces.contains_key(&key(cur, b)) {
                return Some(path);
            }
            let (p, q) = (self.v[cur as usize], self.v[b as usize]);
            // The triangle round cur whose corner holds the direction to b (in its plane;
            // on a curved surface the direction may graze a side: the best one is taken).
            let mut step: Option<(f64, (u32, usize, u32, u32, f64))> = None;
            for &k in &self.faces_of[cur as usize] {
                let t = self.f[k as usize];
                let j = t.iter().position(|&x| x == cur).expect("cur is a corner");
                let (x, y) = (t[(j + 1) % 3], t[(j + 2) % 3]);
                let n = unit_normal(&self.v, t);
                let d = sub(q, p);
                let d = sub(d, n.map(|c| c * dot(d, n)));
                let (ex, ey) = (sub(self.v[x as usize], p), sub(self.v[y as usize], p));
                let inside = (dot(cross(ex, d), n) / (norm(ex) * norm(d))).min(dot(cross(d, ey), n) / (norm(d) * norm(ey)));
                // Where p + s d meets x + u (y - x), in the triangle's plane.
                let e = sub(self.v[y as usize], self.v[x as usize]);
                let den = dot(cross(d, e), n);
                if !(inside > -0.1) || den.abs() < 1e-300 || step.is_some_and(|(best, _)| best >= inside) {
                    continue;
                }
                let u = (dot(cross(ex, d), n) / den).clamp(0.0, 1.0);
                step = Some((inside, (k, j, x, y, u)));
            }
            let Some((_, (k, j, x, y, u))) = step else {
                log::debug!("walk {a}->{b}: no triangle at {cur} faces b ({} triangles round it)", self.faces_of[cur as usize].len());
                return None;
            };
            if locked.contains(&key(x, y)) {
                log::debug!("walk {a}->{b}: crosses a drawn outline");
                return None;
            }
            // A vertex passed through must be free (not another outline's) and nearer b.
            let gap = norm(sub(q, p));
            let free = |i: u32| ((i as usize) >= taken.len() || !taken[i as usize]) && i != a && !path.contains(&i) && norm(sub(q, self.v[i as usize])) < gap;
            let next = if u < 0.2 && free(x) {
                x
            } else if u > 0.8 && free(y) {
                y
            } else if (0.2..=0.8).contains(&u) {
                let at = [0, 1, 2].map(|m| self.v[x as usize][m] + u * (self.v[y as usize][m] - self.v[x as usize][m]));
                // A split this near cur or b would leave a very short edge: the side is
                // flipped instead, if it can be, and the walk goes on from cur.
                if norm(sub(at, p)).min(norm(sub(at, q))) < self.close && self.flip(k, j, locked) {
                    continue;
                }
                let i = self.v.len() as u32;
                self.v.push(at);
                self.faces_of.push(Vec::new());
                self.split_edge(k, j, i);
                i
            } else {
                log::debug!("walk {a}->{b}: passes next to a vertex it may not use");
                return None;
            };
            path.push(next);
            cur = next;
        }
        log::debug!("walk {a}->{b}: no end after {} steps", path.len());
        None
    }

    /// Joins a and b by flipping the one edge between them, if there is one and the flip
    /// keeps both triangles' normals within 60° and no locked edge is flipped.
    fn join(&mut self, a: u32, b: u32, locked: &crate::hash::HashSet<(u32, u32)>) -> bool {
        if self.edge_faces.contains_key(&key(a, b)) {
            return true;
        }
        for &k in &self.faces_of[a as usize].clone() {
            let t = self.f[k as usize];
            let j = t.iter().position(|&x| x == a).expect("a is a corner");
            let (x, y) = (t[(j + 1) % 3], t[(j + 2) % 3]);
            if locked.contains(&key(x, y)) {
                continue;
            }
            let Some(other) = self.edge_faces.get(&key(x, y)).and_then(|fs| fs.iter().copied().find(|&o| o != k)) else { continue };
            if !self.f[other as usize].contains(&b) {
                continue;
            }
            return self.flip(k, j, locked);
        }
        false
    }

    /// Flips the side of triangle k opposite its corner j (a): (a, x, y) and (y, x, b), b
    /// the corner across, become (a, x, b) and (a, b, y), if the side is not locked and both
    /// new triangles' normals stay within 60° of the old ones'.
    fn flip(&mut self, k: u32, j: usize, locked: &crate::hash::HashSet<(u32, u32)>) -> bool {
        let t = self.f[k as usize];
        let (a, x, y) = (t[j], t[(j + 1) % 3], t[(j + 2) % 3]);
        if locked.contains(&key(x, y)) {
            return false;
        }
        let Some(other) = self.edge_faces.get(&key(x, y)).and_then(|fs| fs.iter().copied().find(|&o| o != k)) else { return false };
        let u = self.f[other as usize];
        let Some(&b) = u.iter().find(|&&z| z != x && z != y) else { return false };
        // (An edge a-b already there would be doubled.)
        if self.edge_faces.contains_key(&key(a, b)) {
            return false;
        }
        let (t1, t2) = ([a, x, b], [a, b, y]);
        let (n1, n2) = (unit_normal(&self.v, t), unit_normal(&self.v, u));
        let (m1, m2) = (unit_normal(&self.v, t1), unit_normal(&self.v, t2));
        if [m1, m2].iter().any(|m| dot(*m, n1) < 0.5 || dot(*m, n2) < 0.5) {
            return false;
        }
        self.f[k as usize] = t1;
        self.f[other as usize] = t2;
        self.edge_faces.remove(&key(x, y));
        self.edge_faces.insert(key(a, b), vec![k, other]);
        for (e, from, to) in [(key(x, b), other, k), (key(a, y), k, other)] {
            if let Some(fs) = self.edge_faces.get_mut(&e) {
                fs.iter_mut().filter(|f| **f == from).for_each(|f| *f = to);
            }
        }
        self.faces_of[x as usize].retain(|&f| f != other);
        self.faces_of[y as usize].retain(|&f| f != k);
        self.faces_of[a as usize].push(other);
        self.faces_of[b as usize].push(k);
        true
    }
}

/// The vertices of `grid` (cell `reach`) in the cells round p.
fn vertices_near(grid: &HashMap<[i64; 3], Vec<u32>>, reach: f64, p: P3) -> Vec<u32> {
    let c = p.map(|x| (x / reach).floor() as i64);
    let mut out = Vec::new();
    for dx in -1..=1 {
        for dy in -1..=1 {
            for dz in -1..=1 {
                out.extend(grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]).into_iter().flatten());
            }
        }
    }
    out
}

/// The triangles round the vertices of `grid` near p.
fn faces_near(w: &Work, grid: &HashMap<[i64; 3], Vec<u32>>, reach: f64, p: P3) -> Vec<u32> {
    let mut around: Vec<u32> = vertices_near(grid, reach, p).iter().flat_map(|&i| w.faces_of[i as usize].iter().copied()).collect();
    around.sort_unstable();
    around.dedup();
    around
}

/// Joins contour vertices a and b by an edge: one flip, or a walk along the line between
/// them; returns the vertices put in between, in order.
fn draw_side(w: &mut Work, a: u32, b: u32, locked: &crate::hash::HashSet<(u32, u32)>, taken: &[bool]) -> Option<Vec<u32>> {
    if w.join(a, b, locked) {
        return Some(Vec::new());
    }
    w.walk(a, b, locked, taken)
}

/// Draws `outlines` on `surface` (contour points within `reach` of a vertex). Where some
/// cannot be drawn edge for edge, all are drawn again with those half a side on (each
/// outline's `shifted`), and the drawing with more outlines drawn is kept (phantom seed 1's
/// electrode 24 and seed 10's 22: a side passed next to a vertex it may not use, on seed 1
/// one its own outline had taken, and the electrode was tagged by distance).
pub fn draw_contours(surface: &SurfaceMesh, outlines: &[Outline], reach: f64) -> TaggedSurface {
    let first = draw_with(surface, outlines, reach, &vec![false; outlines.len()]);
    let again: Vec<bool> = outlines.iter().zip(&first.exact).map(|(o, &e)| !e && !o.shifted.is_empty()).collect();
    if !again.contains(&true) {
        return first;
    }
    let second = draw_with(surface, outlines, reach, &again);
    let drawn = |d: &TaggedSurface| d.exact.iter().filter(|e| **e).count();
    log::debug!("outlines drawn half a side on where they were not: {} of {} drawn, {} before", drawn(&second), outlines.len(), drawn(&first));
    if drawn(&second) > drawn(&first) {
        second
    } else {
        first
    }
}

/// `draw_contours` with the `shifted` points of the outlines marked.
fn draw_with(surface: &SurfaceMesh, outlines: &[Outline], reach: f64, shifted: &[bool]) -> TaggedSurface {
    let mut w = Work::new(surface, CLOSE_SHARE * reach);
    let cell = |x: &P3| x.map(|c| (c / reach).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::default();
    for (i, x) in surface.v.iter().enumerate() {
        grid.entry(cell(x)).or_default().push(i as u32);
    }
    // The vertices of sharp creases (the cap's rim) are neither moved onto an outline nor
    // passed through: phantom seed 10's electrode 22, 1.8 mm from the rim at its own size,
    // took a rim vertex, leaving a tet of 5.4° on every seed and the electrode 8.9 % too
    // large, both when the vertex moved and when the outline ran through it.
    let mut taken = vec![false; surface.v.len()];
    for (a, b) in crate::geometry::features::sharp_edges(&surface.v, &surface.f, 60.0) {
        taken[a as usize] = true;
        taken[b as usize] = true;
    }
    let mut locked = crate::hash::HashSet::default();
    let mut loops: Vec<Option<Vec<u32>>> = Vec::new();
    for (o, &shift) in outlines.iter().zip(shifted) {
        let points = if shift { &o.shifted } else { &o.points };
        let mut on = Vec::with_capacity(points.len());
        for p in points {
            let mut near: Vec<(f64, u32)> = vertices_near(&grid, reach, *p)
                .into_iter()
                .map(|i| (norm(sub(w.v[i as usize], *p)), i))
                .filter(|&(d, i)| d <= reach && !taken[i as usize])
                .collect();
            let around = faces_near(&w, &grid, reach, *p);
            near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let chosen = near.into_iter().map(|(_, i)| i).find(|&i| w.try_move(i, *p)).or_else(|| {
                let i = w.insert(*p, &around)?;
                // (Midpoints of sides drawn before may have come in too.)
                taken.resize(w.v.len(), true);
                Some(i)
            });
            if let Some(i) = chosen {
                taken[i as usize] = true;
            }
            on.push(chosen);
        }
        let snapped = on.iter().filter(|x| x.is_some()).count();
        if snapped < on.len() {
            log::debug!("electrode {}: {snapped} of {} contour points on vertices", o.id, on.len());
        }
        let ring: Option<Vec<u32>> = on.into_iter().collect();
        // Consecutive contour vertices joined by an edge; where one flip cannot do it, the
        // sides the line between them crosses are split where it crosses them.
        let ring = ring.and_then(|r| {
            let n = r.len();
            let mut out = Vec::with_capacity(n + 4);
            for k in 0..n {
                out.push(r[k]);
                let Some(between) = draw_side(&mut w, r[k], r[(k + 1) % n], &locked, &taken) else {
                    log::debug!("electrode {}: side {k} of {n} cannot be drawn", o.id);
                    return None;
                };
                taken.resize(w.v.len(), true);
                between.iter().for_each(|&i| taken[i as usize] = true);
                out.extend(between);
            }
            Some(out)
        });
        taken.resize(w.v.len(), true);
        if let Some(r) = &ring {
            locked.extend((0..r.len()).map(|k| key(r[k], r[(k + 1) % r.len()])));
        }
        loops.push(ring);
    }
    // Faces inside each closed contour: flood fill from the face nearest the centre, not
    // crossing the contour; a fill that runs past twice the disc's area has leaked.
    let area = |t: [u32; 3]| 0.5 * norm(cross(sub(w.v[t[1] as usize], w.v[t[0] as usize]), sub(w.v[t[2] as usize], w.v[t[0] as usize])));
    let centroid = |t: [u32; 3]| [0, 1, 2].map(|k| t.iter().map(|&i| w.v[i as usize][k]).sum::<f64>() / 3.0);
    let mut face_electrode = vec![0u32; w.f.len()];
    let mut exact = Vec::with_capacity(outlines.len());
    for (o, ring) in outlines.iter().zip(&loops) {
        let filled = ring.as_ref().and_then(|r| {
            let walls: crate::hash::HashSet<(u32, u32)> = (0..r.len()).map(|k| key(r[k], r[(k + 1) % r.len()])).collect();
            let start = (0..w.f.len()).min_by(|&a, &b| norm(sub(centroid(w.f[a]), o.centre)).total_cmp(&norm(sub(centroid(w.f[b]), o.centre))))?;
            let limit = 2.0 * std::f64::consts::PI * o.radius * o.radius;
            let mut seen = vec![start];
            let mut inside = crate::hash::HashSet::from_iter([start]);
            let mut total = area(w.f[start]);
            while let Some(k) = seen.pop() {
                let t = w.f[k];
                for j in 0..3 {
                    let e = key(t[j], t[(j + 1) % 3]);
                    if walls.contains(&e) {
                        continue;
                    }
                    for &n in w.edge_faces.get(&e).into_iter().flatten() {
                        if inside.insert(n as usize) {
                            total += area(w.f[n as usize]);
                            if total > limit {
                                log::debug!("electrode {}: the fill from its centre leaks past its outline", o.id);
                                return None;
                            }
                            seen.push(n as usize);
                        }
                    }
                }
            }
            Some(inside)
        });
        exact.push(filled.is_some());
        match filled {
            Some(inside) => inside.into_iter().for_each(|k| face_electrode[k] = o.id),
            None => {
                for (k, t) in w.f.iter().enumerate() {
                    if face_electrode[k] == 0 && norm(sub(centroid(*t), o.centre)) <= o.radius {
                        face_electrode[k] = o.id;
                    }
                }
            }
        }
    }
    let mut out = surface.clone();
    out.v = w.v;
    out.f = w.f;
    TaggedSurface { surface: out, face_electrode, exact }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat grid of unit squares, each cut into two triangles.
    fn grid(n: usize) -> SurfaceMesh {
        let v: Vec<P3> = (0..=n).flat_map(|j| (0..=n).map(move |i| [i as f64, j as f64, 0.0])).collect();
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let f =
            (0..n).flat_map(|j| (0..n).flat_map(move |i| [[id(i, j), id(i + 1, j), id(i + 1, j + 1)], [id(i, j), id(i + 1, j + 1), id(i, j + 1)]])).collect();
        SurfaceMesh::new(v, f)
    }

    #[test]
    fn a_point_goes_into_the_triangle_it_lies_on_not_one_over_it_that_holds_it_more_centrally() {
        // A triangle 2 over the grid whose middle is over the point, which lies 0.1 from a
        // side of its own triangle.
        let mut s = grid(12);
        let n = s.v.len() as u32;
        s.v.extend([[4.9, 4.5, 2.0], [6.9, 4.5, 2.0], [5.9, 6.5, 2.0]]);
        s.f.push([n, n + 1, n + 2]);
        let mut w = Work::new(&s, 0.15);
        let near: Vec<u32> = (0..w.f.len() as u32).collect();
        let i = w.insert([5.9, 5.5, 0.0], &near).expect("a triangle holds it");
        assert_eq!(w.v[i as usize], [5.9, 5.5, 0.0]);
        assert_eq!(w.faces_of[n as usize].len(), 1, "the triangle over it is as it was");
    }

    #[test]
    fn a_walk_past_a_thin_triangle_flips_its_far_side_instead_of_splitting_it_next_to_the_start() {
        let mut s = grid(12);
        // Vertex (5, 5) moved to 0.05 from the side (6, 5)-(6, 6) of its triangle there.
        let (c, b) = (5 * 13 + 5, 5 * 13 + 9);
        s.v[c] = [5.95, 5.5, 0.0];
        s.v[b] = [9.0, 5.5, 0.0];
        let mut w = Work::new(&s, 0.15);
        let path = w.walk(c as u32, b as u32, &Default::default(), &[]).expect("a path");
        let line: Vec<u32> = std::iter::once(c as u32).chain(path).chain([b as u32]).collect();
        for pair in line.windows(2) {
            let (p, q) = (w.v[pair[0] as usize], w.v[pair[1] as usize]);
            assert!(w.edge_faces.contains_key(&key(pair[0], pair[1])), "{pair:?} joined");
            assert!(norm(sub(p, q)) >= 0.15, "edge {pair:?} of length {} (path {line:?})", norm(sub(p, q)));
        }
        // The surface is still a grid's: every triangle facing up, the area the same.
        let area: f64 =
            w.f.iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| w.v[i as usize]);
                    let n = cross(sub(b, a), sub(c, a));
                    assert!(n[2] > 0.0, "{t:?} turned over");
                    0.5 * n[2]
                })
                .sum();
        let before: f64 =
            s.f.iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| s.v[i as usize]);
                    0.5 * cross(sub(b, a), sub(c, a))[2]
                })
                .sum();
        assert!((area - before).abs() < 1e-9, "{area} against {before}");
    }

    #[test]
    fn a_drawn_circle_bounds_the_faces_it_tags() {
        let s = grid(20);
        let (c, r) = ([10.0, 10.0, 0.0], 4.0);
        let n = 24;
        let points: Vec<P3> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                [c[0] + r * a.cos(), c[1] + r * a.sin(), 0.0]
            })
            .collect();
        let d = draw_contours(&s, &[Outline { id: 7, centre: c, radius: r, points: points.clone(), shifted: Vec::new() }], 0.75);
        assert_eq!(d.exact, vec![true]);
        // The tagged faces are exactly the polygon: their area is the polygon's.
        let polygon = 0.5 * n as f64 * r * r * (std::f64::consts::TAU / n as f64).sin();
        let tagged: f64 = d
            .surface
            .f
            .iter()
            .zip(&d.face_electrode)
            .filter(|(_, &e)| e == 7)
            .map(|(t, _)| {
                let [a, b, cc] = t.map(|i| d.surface.v[i as usize]);
                0.5 * norm(cross(sub(b, a), sub(cc, a)))
            })
            .sum();
        assert!((tagged - polygon).abs() < 1e-9 * polygon, "{tagged} vs {polygon}");
        // Every contour point is a vertex.
        for p in &points {
            assert!(d.surface.v.iter().any(|v| norm(sub(*v, *p)) < 1e-12));
        }
    }
}
