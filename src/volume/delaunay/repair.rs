//! Repairing a Delaunay triangulation after some vertices went and the others moved,
//! instead of building it again. Between two of the spring's or ODT's triangulations every
//! node moves a little, and only 0.1-0.4 % of the faces stop being Delaunay.
//!
//! 1. Each vertex that goes is removed (Devillers and Teillaud 2003, as CGAL does): the
//!    Delaunay triangulation of the vertices round it, under the same perturbation, holds
//!    the tets that fill its star; they are found from the star's faces and put in.
//! 2. The others move. Those of a tet turned over, or of a hull face no longer convex, are
//!    held back where they were until every tet is positive (at worst all: the old mesh).
//! 3. Faces that are not locally Delaunay are flipped (2-3 and 3-2: Lawson's flips, which
//!    only lower the lifted triangulation, so they end), until none is left.
//! 4. The vertices held back are removed and put in again where they moved to.
//!
//! Whatever cannot be done so (a flip that is stuck, a degenerate star) falls back on
//! building it again. Either way the result is the triangulation a rebuild gives (under the
//! perturbation the Delaunay triangulation is unique); only the order of its tets differs.

use rayon::prelude::*;

use super::{face, Delaunay, DelaunayError, Moved, TetId, DEAD, INFINITE};
use crate::geometry::predicates::{in_sphere_perturbed, orient, P3};

/// Flips allowed per face found not Delaunay before the repair gives up and rebuilds.
const FLIPS_PER_FACE: usize = 64;
/// The repair gives up for a rebuild when more than one vertex in this many is held back,
/// or one face in this many is not Delaunay once they are (a rebuild is quicker then).
/// (One in 50 made the ball suite's second spring triangulation at 50k nodes a rebuild, for
/// 979 held back of 47,900: 0.14 s, against 0.05 s for the repair at one in 20.)
const HELD_SHARE: usize = 20;
const BAD_FACE_SHARE: usize = 20;

/// What a repair did, for the log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Repair {
    pub removed: usize,
    pub flips: usize,
    /// Vertices held back (step 2), then removed and put in again.
    pub reinserted: usize,
    /// New points put in.
    pub inserted: usize,
}

/// Whether `b` is an even permutation of `a` (four distinct entries).
fn even_permutation(a: [u32; 4], b: [u32; 4]) -> Option<bool> {
    let mut perm = [0usize; 4];
    for i in 0..4 {
        perm[i] = b.iter().position(|&x| x == a[i])?;
    }
    let inversions = (0..4).flat_map(|i| (i + 1..4).map(move |j| (i, j))).filter(|&(i, j)| perm[i] > perm[j]).count();
    Some(inversions % 2 == 0)
}

fn face_key(t: [u32; 4], i: usize) -> [u32; 3] {
    let mut k = face(i).map(|s| t[s]);
    k.sort_unstable();
    k
}

impl Delaunay {
    /// Removes the vertices marked `gone` (one flag per current vertex) and moves the others
    /// to `points` (the survivors' new positions, in order; vertex `i` becomes the `i`-th
    /// survivor; any points after the survivors' are new ones, put in), repairing the
    /// triangulation where it can and building it again where it cannot. Either way the
    /// result is the Delaunay triangulation of `points`.
    pub fn move_points(&mut self, gone: &[bool], points: &[P3]) -> Result<Moved, DelaunayError> {
        assert_eq!(gone.len(), self.points.len(), "move_points: one flag per vertex");
        assert!(points.len() >= gone.iter().filter(|g| !**g).count(), "move_points: one position per survivor");
        if let Some(index) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(DelaunayError::NonFinite { index, point: points[index] });
        }
        if !gone.contains(&true) && points == self.points.as_slice() {
            return Ok(Moved::Kept);
        }
        match self.repair(gone, points) {
            Some(r) => Ok(Moved::Repaired(r)),
            None => {
                *self = Delaunay::new(points)?;
                Ok(Moved::Rebuilt)
            }
        }
    }

    fn repair(&mut self, gone: &[bool], points: &[P3]) -> Option<Repair> {
        if !self.duplicates.is_empty() {
            return None;
        }
        let mut report = Repair::default();
        for v in (0..gone.len() as u32).filter(|&v| gone[v as usize]) {
            self.remove_vertex(v, DEAD)?;
            report.removed += 1;
        }
        // Renumber to the survivors; the held-back positions are the old ones.
        let mut index = vec![u32::MAX; gone.len()];
        let mut old = Vec::with_capacity(points.len());
        for (v, &g) in gone.iter().enumerate() {
            if !g {
                index[v] = old.len() as u32;
                old.push(self.points[v]);
            }
        }
        // (The identity when none went.)
        if report.removed > 0 {
            self.tets.par_iter_mut().filter(|t| t[0] != DEAD).for_each(|t| *t = t.map(|v| if v == INFINITE { v } else { index[v as usize] }));
        }
        self.points = points.to_vec();
        // Hold back, of each turned tet or non-convex hull face, the vertex that moved most,
        // until none is left; past a share of the vertices a rebuild is quicker.
        let mut held = vec![false; points.len()];
        let mut holding = 0;
        // A tet none of whose points moved is as it was: positive, and its faces Delaunay
        // with the old neighbours (the sliver rounds move a few nodes in a thousand).
        let mut moved: Vec<bool> = (0..old.len()).into_par_iter().map(|v| points[v] != old[v]).collect();
        let mut wrong = self.wrong_tets(&moved);
        while !wrong.is_empty() {
            let before = holding;
            let mut near = Vec::new();
            for &t in &wrong {
                let far = self.tets[t as usize]
                    .into_iter()
                    .filter(|&v| v != INFINITE && !held[v as usize])
                    .map(|v| (crate::geometry::vec3::sq(crate::geometry::vec3::sub(points[v as usize], old[v as usize])), v))
                    .max_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                // None left to hold: a hull face as it was, beyond which a neighbour's far
                // vertex moved (held in its own turn, or the rebuild below).
                if let Some((_, v)) = far {
                    held[v as usize] = true;
                    self.points[v as usize] = old[v as usize];
                    holding += 1;
                    near.extend(self.star(t, v));
                }
            }
            if holding == before || holding * HELD_SHARE > points.len() {
                return None;
            }
            // Only the tets of a vertex just held back, their neighbours (whose hull faces
            // those vertices may lie beyond) and the tets still as they were can be wrong.
            let around: Vec<TetId> = near.iter().flat_map(|&t| self.adj[t as usize].map(|a| a >> 2)).collect();
            near.extend(around);
            near.extend(wrong);
            near.sort_unstable();
            near.dedup();
            wrong = near.into_iter().filter(|&t| self.is_wrong(t)).collect();
        }
        // The held back are where they were.
        held.iter().zip(&mut moved).for_each(|(&h, m)| *m &= !h);
        report.flips = self.flip_to_delaunay(&moved)?;
        let holding: Vec<u32> = (0..held.len() as u32).filter(|&v| held[v as usize]).collect();
        let hints = self.tets_holding(&holding);
        for (&v, &hint) in holding.iter().zip(&hints) {
            let v = v as usize;
            self.remove_vertex(v as u32, hint)?;
            self.points[v] = points[v];
            let before = self.duplicates.len();
            self.insert_index(v as u32);
            if self.duplicates.len() != before {
                return None;
            }
            report.reinserted += 1;
        }
        // The new points, after the survivors.
        for v in old.len()..points.len() {
            let before = self.duplicates.len();
            self.insert_index(v as u32);
            if self.duplicates.len() != before {
                return None;
            }
            report.inserted += 1;
        }
        Some(report)
    }

    /// Finite tets not positive, and infinite tets whose hull face a neighbour's far
    /// vertex lies beyond (the hull is not convex there). Only finite tets with a vertex
    /// `moved` (and every infinite one) can be.
    fn wrong_tets(&self, moved: &[bool]) -> Vec<TetId> {
        (0..self.tets.len() as u32)
            .into_par_iter()
            .filter(|&t| {
                let v = self.tets[t as usize];
                v[0] != DEAD && (v.contains(&INFINITE) || v.iter().any(|&x| moved[x as usize]))
            })
            .filter(|&t| self.is_wrong(t))
            .collect()
    }

    fn is_wrong(&self, t: TetId) -> bool {
        let v = self.tets[t as usize];
        if v[0] == DEAD {
            return false;
        }
        if v.contains(&INFINITE) {
            return self.hull_dented(t);
        }
        let [a, b, c, d] = v.map(|x| self.p(x));
        orient(a, b, c, d) <= 0
    }

    /// The tets of vertex `v`, found from `start`, one of them, across their faces through v.
    fn star(&mut self, start: TetId, v: u32) -> Vec<TetId> {
        self.generation += 1;
        let seen = 2 * self.generation;
        let mut star = vec![start];
        self.mark[start as usize] = seen;
        let mut next = 0;
        while next < star.len() {
            let t = star[next];
            next += 1;
            for i in 0..4 {
                if self.tets[t as usize][i] == v {
                    continue;
                }
                let n = self.adj[t as usize][i] >> 2;
                if self.mark[n as usize] != seen {
                    self.mark[n as usize] = seen;
                    star.push(n);
                }
            }
        }
        star
    }

    /// Whether the face of finite tet `t` opposite its vertex `i` has the far vertex of a
    /// finite neighbour inside `t`'s circumsphere.
    fn not_delaunay(&self, t: TetId, i: usize) -> bool {
        let v = self.tets[t as usize];
        if v[0] == DEAD || v.contains(&INFINITE) {
            return false;
        }
        if self.tets[(self.adj[t as usize][i] >> 2) as usize].contains(&INFINITE) {
            return false;
        }
        let [pa, pb, pc, pd] = v.map(|x| self.p(x));
        in_sphere_perturbed(pa, pb, pc, pd, self.p(self.far_vertex(t, i))) > 0
    }

    /// Lawson's flips until every face is locally Delaunay (every tet positive to begin
    /// with, and locally Delaunay where none of a face's five points `moved`). Returns the
    /// number of flips, or `None` if some face cannot be flipped.
    fn flip_to_delaunay(&mut self, moved: &[bool]) -> Option<usize> {
        let this = &*self;
        let stirred = |v: u32| v != INFINITE && moved[v as usize];
        let mut queue: Vec<(TetId, u8)> = (0..this.tets.len() as u32)
            .into_par_iter()
            .filter(|&t| this.tets[t as usize][0] != DEAD)
            .flat_map_iter(|t| {
                let near = this.tets[t as usize].iter().any(|&v| stirred(v));
                (0..4u8)
                    .filter(move |&i| {
                        this.adj[t as usize][i as usize] >> 2 > t && (near || stirred(this.far_vertex(t, i as usize))) && this.not_delaunay(t, i as usize)
                    })
                    .map(move |i| (t, i))
            })
            .collect();
        if queue.len() * BAD_FACE_SHARE > 2 * this.finite {
            return None;
        }
        let budget = FLIPS_PER_FACE * queue.len() + 1000;
        let mut flips = 0;
        let mut stuck: Vec<(TetId, u8)> = Vec::new();
        loop {
            let mut flipped_any = false;
            while let Some((t, i)) = queue.pop() {
                if !self.not_delaunay(t, i as usize) {
                    continue;
                }
                match self.flip(t, i as usize) {
                    Some(()) => {
                        flips += 1;
                        flipped_any = true;
                        if flips > budget {
                            return None;
                        }
                        // Only the new tets' outer faces: those between two of them are
                        // locally Delaunay (the flip took the lower side of the five
                        // points' lifted hull).
                        for &nt in &self.made_ids {
                            let made = &self.made_ids;
                            queue.extend((0..4u8).filter(|&k| !made.contains(&(self.adj[nt as usize][k as usize] >> 2))).map(|k| (nt, k)));
                        }
                    }
                    None => stuck.push((t, i)),
                }
            }
            if stuck.is_empty() {
                return Some(flips);
            }
            if !flipped_any {
                return None;
            }
            queue.append(&mut stuck);
        }
    }

    /// Flips the face of finite tet `t` opposite its vertex `i` (2-3), or the edge of it
    /// whose third tet closes the pair (3-2). Returns the new tets, or `None` if neither
    /// flip gives positive tets.
    fn flip(&mut self, t: TetId, i: usize) -> Option<()> {
        let v = self.tets[t as usize];
        let a = self.adj[t as usize][i];
        let (n, j) = (a >> 2, (a & 3) as usize);
        let e = self.tets[n as usize][j];
        // 2-3: tet t with each face vertex in turn replaced by e (positive when the segment
        // from t's far vertex to e crosses the shared face).
        let mut bad = None;
        let mut made = [v; 3];
        for (k, s) in face(i).into_iter().enumerate() {
            made[k][s] = e;
            let [pa, pb, pc, pd] = made[k].map(|x| self.p(x));
            if orient(pa, pb, pc, pd) <= 0 && bad.replace(s).is_some() {
                return None;
            }
        }
        let Some(s) = bad else {
            return self.replace(&[t, n], &made);
        };
        // 3-2: the edge opposite slot s in the shared face has three tets round it when t's
        // neighbour across the face opposite s also holds e.
        let m = self.adj[t as usize][s] >> 2;
        let mv = self.tets[m as usize];
        if mv.contains(&INFINITE) || !mv.contains(&e) || self.adj[n as usize][self.tets[n as usize].iter().position(|&x| x == v[s])?] >> 2 != m {
            return None;
        }
        let [x, y] = {
            let mut it = face(i).into_iter().filter(|&k| k != s);
            [it.next()?, it.next()?]
        };
        let mut made = [v; 2];
        for (q, k) in made.iter_mut().zip([x, y]) {
            q[k] = e;
            let [pa, pb, pc, pd] = q.map(|x| self.p(x));
            if orient(pa, pb, pc, pd) <= 0 {
                return None;
            }
        }
        self.replace(&[t, n, m], &made)
    }

    /// A tet holding each of the vertices `vs` (sorted), found by one scan of the tets (a
    /// walk to each vertex from wherever the last change was crossed much of the mesh).
    fn tets_holding(&self, vs: &[u32]) -> Vec<TetId> {
        if vs.is_empty() {
            return Vec::new();
        }
        // Which vertices are looked for, by a flag each (a search of vs for every corner of
        // every tet took 4-9 ms a repair at the paper's size).
        let mut wanted = vec![false; self.points.len()];
        vs.iter().for_each(|&v| wanted[v as usize] = true);
        let found: Vec<(u32, TetId)> = (0..self.tets.len() as u32)
            .into_par_iter()
            .flat_map_iter(|t| self.tets[t as usize].into_iter().filter(|&x| x != DEAD && x != INFINITE && wanted[x as usize]).map(move |x| (x, t)))
            .collect();
        let mut hint = vec![DEAD; vs.len()];
        for (x, t) in found {
            let k = vs.binary_search(&x).expect("found among vs");
            hint[k] = hint[k].min(t);
        }
        hint
    }

    /// Removes vertex `v` (the triangulation Delaunay round it), starting from tet `hint`
    /// if that still holds it, else from a walk to it; `None` if its star cannot be filled
    /// (nothing is changed then).
    fn remove_vertex(&mut self, v: u32, hint: TetId) -> Option<()> {
        let start = match self.tets.get(hint as usize) {
            Some(t) if t.contains(&v) => hint,
            _ => self.walk(self.p(v)),
        };
        if !self.tets[start as usize].contains(&v) {
            return None;
        }
        let star = self.star(start, v);
        let mut link: Vec<u32> = star.iter().flat_map(|&t| self.tets[t as usize]).filter(|&x| x != v && x != INFINITE).collect();
        link.sort_unstable();
        link.dedup();
        let local: Vec<P3> = link.iter().map(|&x| self.p(x)).collect();
        let small = Delaunay::new(&local).ok()?;
        if !small.duplicates.is_empty() {
            return None;
        }
        let global = |t: [u32; 4]| t.map(|x| if x == INFINITE { x } else { link[x as usize] });
        // The small triangulation's faces by their (global) vertices.
        let mut faces: Vec<([u32; 3], TetId, u8)> = Vec::new();
        for s in 0..small.tets.len() as u32 {
            let g = small.tets[s as usize];
            if g[0] == DEAD {
                continue;
            }
            let g = global(g);
            faces.extend((0..4).map(|i| (face_key(g, i), s, i as u8)));
        }
        faces.sort_unstable();
        // The star's faces opposite v; each has a small tet on v's side (the same
        // orientation as the star's tet with v replaced by that tet's far vertex).
        let mut hole: Vec<[u32; 3]> = Vec::new();
        let mut region: Vec<TetId> = Vec::new();
        for &t in &star {
            let tv = self.tets[t as usize];
            let k = tv.iter().position(|&x| x == v)?;
            let key = face_key(tv, k);
            hole.push(key);
            let at = faces.partition_point(|f| f.0 < key);
            let inner = faces[at..].iter().take_while(|f| f.0 == key).find(|f| {
                let g = global(small.tets[f.1 as usize]);
                let mut q = tv;
                q[k] = g[f.2 as usize];
                even_permutation(q, g) == Some(true)
            })?;
            region.push(inner.1);
        }
        hole.sort_unstable();
        region.sort_unstable();
        region.dedup();
        // Everything reachable from them without crossing the hole's faces fills it.
        let mut next = 0;
        while next < region.len() {
            let s = region[next];
            next += 1;
            let g = global(small.tets[s as usize]);
            for i in 0..4 {
                if hole.binary_search(&face_key(g, i)).is_ok() {
                    continue;
                }
                let n = small.adj[s as usize][i] >> 2;
                if !region.contains(&n) {
                    region.push(n);
                    if region.len() > 4 * star.len() + 64 {
                        return None;
                    }
                }
            }
        }
        let fill: Vec<[u32; 4]> = region.iter().map(|&s| global(small.tets[s as usize])).collect();
        self.replace(&star, &fill)
    }

    /// Replaces tets `old` by `new` (vertex lists, each positive), linking the new tets to
    /// each other and across the old region's boundary; their ids are left in `self.made_ids`.
    /// Returns `None` (and changes nothing) if the new tets do not fill the region face for face.
    fn replace(&mut self, old: &[TetId], new: &[[u32; 4]]) -> Option<()> {
        self.generation += 1;
        let inside = 2 * self.generation;
        for &t in old {
            self.mark[t as usize] = inside;
        }
        let mut outer = std::mem::take(&mut self.outer);
        let mut faces = std::mem::take(&mut self.faces);
        outer.clear();
        faces.clear();
        for &t in old {
            for i in 0..4 {
                let a = self.adj[t as usize][i];
                if self.mark[(a >> 2) as usize] != inside {
                    outer.push((face_key(self.tets[t as usize], i), a));
                }
            }
        }
        outer.sort_unstable();
        faces.extend(new.iter().enumerate().flat_map(|(k, &t)| (0..4).map(move |i| (face_key(t, i), k as u32, i as u8))));
        faces.sort_unstable();
        // Each face of the new tets is either shared by two of them or one of the boundary's:
        // checked before anything changes.
        let mut fits = true;
        let mut used = 0;
        let mut k = 0;
        while k < faces.len() && fits {
            let same = faces[k..].iter().take_while(|f| f.0 == faces[k].0).count();
            match same {
                2 => {}
                1 if outer.binary_search_by(|o| o.0.cmp(&faces[k].0)).is_ok() => used += 1,
                _ => fits = false,
            }
            k += same;
        }
        if fits && used == outer.len() {
            for &t in old {
                if !self.tets[t as usize].contains(&INFINITE) {
                    self.finite -= 1;
                }
                self.tets[t as usize] = [DEAD; 4];
                self.free.push(t);
            }
            let mut ids = std::mem::take(&mut self.made_ids);
            ids.clear();
            ids.extend(new.iter().map(|&t| self.alloc(t)));
            self.finite += new.iter().filter(|t| !t.contains(&INFINITE)).count();
            let mut k = 0;
            while k < faces.len() {
                let (key, a, i) = faces[k];
                if k + 1 < faces.len() && faces[k + 1].0 == key {
                    let (_, b, j) = faces[k + 1];
                    self.link(ids[a as usize], i, ids[b as usize], j);
                    k += 2;
                } else {
                    let o = outer[outer.binary_search_by(|o| o.0.cmp(&key)).expect("checked above")].1;
                    self.link(ids[a as usize], i, o >> 2, (o & 3) as u8);
                    k += 1;
                }
            }
            self.last = ids[0];
            self.made_ids = ids;
        }
        self.outer = outer;
        self.faces = faces;
        (fits && used == self.outer.len()).then_some(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parity_of_permutations() {
        assert_eq!(even_permutation([1, 2, 3, 4], [1, 2, 3, 4]), Some(true));
        assert_eq!(even_permutation([1, 2, 3, 4], [2, 1, 3, 4]), Some(false));
        assert_eq!(even_permutation([1, 2, 3, 4], [2, 3, 1, 4]), Some(true));
        assert_eq!(even_permutation([1, 2, 3, 4], [4, 3, 2, 1]), Some(true));
        assert_eq!(even_permutation([1, 2, 3, 4], [1, 2, 3, 5]), None);
    }
}
