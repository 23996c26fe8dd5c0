//! Incremental 3D Delaunay triangulation (Bowyer-Watson cavities), exact and degenerate-safe.
//!
//! Points go in BRIO/Hilbert order; each is located by a stochastic visibility walk from the
//! last tet made, its conflict cavity (the tets whose circumsphere contains it) is found by a
//! search over neighbours, and the cavity's boundary faces are joined to it. The convex hull
//! is closed by tets on an infinite vertex, so points outside the hull need no special case.
//! Every decision is an exact predicate with symbolic perturbation (`predicates.rs`): grids,
//! cospherical and coplanar sets give a valid triangulation of the convex hull, the same one
//! whatever the insertion order of equal input.
//!
//! Storage is two flat arrays, four vertex indices and four packed neighbour links per tet,
//! with a free list: 32 bytes and no allocation per tet. After a build the tets are
//! renumbered along the Hilbert curve, so that neighbours lie near each other in memory.
//!
//! ```
//! use eitmesh::volume::delaunay::Delaunay;
//! let cube: Vec<[f64; 3]> = (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64]).collect();
//! let dt = Delaunay::new(&cube).unwrap();
//! let volume: f64 = dt.finite_tets().map(|t| dt.volume(t)).sum();
//! assert!((volume - 1.0).abs() < 1e-12);
//! assert!(dt.check().is_ok());
//! ```

use crate::geometry::predicates::{in_circle_coplanar_perturbed, in_sphere, in_sphere_perturbed, orient, projection_axis, P3};
use crate::volume::delaunay::spatial_sort::{brio_order, hilbert_keys, order_by};

mod repair;
pub mod spatial_sort;
pub use repair::Repair;

/// The vertex at infinity: every hull face has one tet on it.
pub const INFINITE: u32 = u32::MAX;
/// Marks a freed tet slot.
const DEAD: u32 = u32::MAX - 1;
/// Triangulations of this many points or more have their tets put in space order.
const SPACE_ORDER_FROM: usize = 4096;

/// Index of a tet in the triangulation.
pub type TetId = u32;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DelaunayError {
    #[error("point {index} has a coordinate that is not finite: {point:?}")]
    NonFinite { index: usize, point: [f64; 3] },
    #[error("no tetrahedron can be formed: the {count} points are {what} (need 4 points not in one plane)")]
    Degenerate { count: usize, what: &'static str },
    #[error("too many points: {0} (at most 2^30)")]
    TooMany(usize),
}

/// What became of a point given to [`Delaunay::insert`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Inserted {
    Vertex,
    /// The point equals vertex `of` and was skipped.
    Duplicate {
        of: u32,
    },
}

/// Where a point lies, from [`Delaunay::locate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// In this finite tet (possibly on its boundary).
    Inside(TetId),
    /// Outside the convex hull, beyond the hull face of this (infinite) tet.
    Outside(TetId),
}

/// What [`Delaunay::move_points`] had to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Moved {
    /// Nothing moved and nothing went.
    Kept,
    /// Repaired in place (vertices removed, faces flipped, vertices put in again).
    Repaired(Repair),
    /// The repair could not be done: it was built again.
    Rebuilt,
}

#[derive(Debug, Clone)]
pub struct Delaunay {
    points: Vec<P3>,
    /// Vertex indices of each tet (`INFINITE` for the vertex at infinity, `DEAD` if freed).
    tets: Vec<[u32; 4]>,
    /// Neighbour across face `i` (opposite vertex `i`), packed as `tet << 2 | its face`.
    adj: Vec<[u32; 4]>,
    free: Vec<TetId>,
    /// Per-tet search marks: `2 g` in conflict, `2 g + 1` tested and not, for search `g`.
    mark: Vec<u32>,
    generation: u32,
    last: TetId,
    finite: usize,
    duplicates: Vec<(u32, u32)>,
    walk_state: u64,
    // Scratch buffers of the insertion, kept to avoid allocating per point.
    cavity: Vec<TetId>,
    boundary: Vec<(TetId, u8)>,
    made: Vec<([u32; 4], u32)>,
    /// Open-addressing table pairing the new tets' faces through p, by their edge.
    links: Vec<(u64, u32)>,
    // Scratch buffers of the repair's replacements (`repair.rs`).
    outer: Vec<([u32; 3], u32)>,
    faces: Vec<([u32; 3], u32, u8)>,
    made_ids: Vec<TetId>,
}

fn face(i: usize) -> [usize; 3] {
    // The face opposite vertex i, as positions in the tet.
    match i {
        0 => [1, 2, 3],
        1 => [0, 2, 3],
        2 => [0, 1, 3],
        _ => [0, 1, 2],
    }
}

impl Delaunay {
    /// Triangulates `points`. Duplicates are skipped (see [`Delaunay::duplicates`]); vertex
    /// `i` of a tet is point `i` of the input.
    pub fn new(points: &[[f64; 3]]) -> Result<Delaunay, DelaunayError> {
        if points.len() >= 1 << 30 {
            return Err(DelaunayError::TooMany(points.len()));
        }
        if let Some(index) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(DelaunayError::NonFinite { index, point: points[index] });
        }
        let keys = hilbert_keys(points);
        let order = brio_order(&keys);
        let mut dt = Delaunay {
            points: points.to_vec(),
            tets: Vec::with_capacity(7 * points.len() + 16),
            adj: Vec::with_capacity(7 * points.len() + 16),
            free: Vec::new(),
            mark: Vec::with_capacity(7 * points.len() + 16),
            generation: 0,
            last: 0,
            finite: 0,
            duplicates: Vec::new(),
            walk_state: 0x9E37_79B9_7F4A_7C15,
            cavity: Vec::new(),
            boundary: Vec::new(),
            made: Vec::new(),
            links: Vec::new(),
            outer: Vec::new(),
            faces: Vec::new(),
            made_ids: Vec::new(),
        };
        let first = dt.first_tet(&order)?;
        for &i in &order {
            if !first.contains(&i) {
                dt.insert_index(i);
            }
        }
        if points.len() >= SPACE_ORDER_FROM {
            dt.put_in_space_order(&keys);
        }
        // The reservation guessed 7 tets a point; hand back what was not used.
        dt.tets.shrink_to_fit();
        dt.adj.shrink_to_fit();
        dt.mark.shrink_to_fit();
        Ok(dt)
    }

    /// Renumbers the tets (the freed slots dropped) in the order of their first vertex along
    /// the Hilbert curve, so that neighbours lie near each other in memory: the insertion
    /// leaves them scattered over the slots, and a scan of the faces (the repair's) waited
    /// on memory for each neighbour.
    fn put_in_space_order(&mut self, keys: &[u64]) {
        use rayon::prelude::*;
        let mut rank = vec![0u32; self.points.len()];
        for (k, &v) in order_by(keys).iter().enumerate() {
            rank[v as usize] = k as u32;
        }
        // A counting sort by that rank, the slots in order within it.
        let key: Vec<u32> = self
            .tets
            .par_iter()
            .with_min_len(4096)
            .map(
                |t| if t[0] == DEAD { u32::MAX } else { t.iter().filter(|&&v| v != INFINITE).map(|&v| rank[v as usize]).min().expect("three finite vertices") },
            )
            .collect();
        let mut start = vec![0u32; self.points.len() + 1];
        key.iter().filter(|&&k| k != u32::MAX).for_each(|&k| start[k as usize + 1] += 1);
        for i in 0..self.points.len() {
            start[i + 1] += start[i];
        }
        let live = start[self.points.len()] as usize;
        let mut old = vec![0u32; live];
        let new_id: Vec<u32> = key
            .iter()
            .enumerate()
            .map(|(id, &k)| {
                if k == u32::MAX {
                    return DEAD;
                }
                let to = start[k as usize];
                start[k as usize] += 1;
                old[to as usize] = id as u32;
                to
            })
            .collect();
        let tets: Vec<[u32; 4]> = old.par_iter().with_min_len(4096).map(|&id| self.tets[id as usize]).collect();
        let adj: Vec<[u32; 4]> = old.par_iter().with_min_len(4096).map(|&id| self.adj[id as usize].map(|a| new_id[(a >> 2) as usize] << 2 | (a & 3))).collect();
        self.last = new_id[self.last as usize];
        self.mark.clear();
        self.mark.resize(live, 0);
        (self.tets, self.adj) = (tets, adj);
        self.free.clear();
    }

    /// The input points (vertex `i` is `points()[i]`).
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// Pairs `(point, vertex)`: input points skipped because they equal an earlier vertex.
    pub fn duplicates(&self) -> &[(u32, u32)] {
        &self.duplicates
    }

    /// Bytes the triangulation holds on the heap (points, tets, links, marks, free list).
    pub fn heap_bytes(&self) -> usize {
        self.points.capacity() * 24 + self.tets.capacity() * 16 + self.adj.capacity() * 16 + self.mark.capacity() * 4 + self.free.capacity() * 4
    }

    pub fn num_finite_tets(&self) -> usize {
        self.finite
    }

    /// The finite tets, positively oriented, as vertex indices.
    pub fn finite_tets(&self) -> impl Iterator<Item = [u32; 4]> + '_ {
        self.tets.iter().copied().filter(|t| t[0] != DEAD && !t.contains(&INFINITE))
    }

    /// Ids of the finite tets, for use with [`Delaunay::tet`] and [`Delaunay::neighbours`].
    pub fn finite_tet_ids(&self) -> Vec<TetId> {
        use rayon::prelude::*;
        (0..self.tets.len() as u32).into_par_iter().filter(|&t| self.is_finite(t)).collect()
    }

    /// The number of tet slots (live, infinite or freed): the ids are below it.
    pub fn slots(&self) -> usize {
        self.tets.len()
    }

    pub fn tet(&self, t: TetId) -> [u32; 4] {
        self.tets[t as usize]
    }

    /// The finite neighbours of tet `t`, `[i]` across the face opposite its vertex `i`.
    pub fn neighbours(&self, t: TetId) -> [Option<TetId>; 4] {
        self.adj[t as usize].map(|a| Some(a >> 2).filter(|&n| self.is_finite(n)))
    }

    /// Signed volume of a tet given by its vertices.
    pub fn volume(&self, t: [u32; 4]) -> f64 {
        let [a, b, c, d] = t.map(|i| self.points[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
        (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0
    }

    fn is_finite(&self, t: TetId) -> bool {
        let v = self.tets[t as usize];
        v[0] != DEAD && !v.contains(&INFINITE)
    }

    /// Adds a point; returns whether it became a vertex or duplicated one.
    pub fn insert(&mut self, p: [f64; 3]) -> Result<Inserted, DelaunayError> {
        if p.iter().any(|c| !c.is_finite()) {
            return Err(DelaunayError::NonFinite { index: self.points.len(), point: p });
        }
        self.points.push(p);
        let before = self.duplicates.len();
        self.insert_index(self.points.len() as u32 - 1);
        Ok(match self.duplicates.get(before) {
            Some(&(_, of)) => {
                self.points.pop();
                self.duplicates.pop();
                Inserted::Duplicate { of }
            }
            None => Inserted::Vertex,
        })
    }

    /// Finds the tet containing `p`, walking from the last tet made.
    pub fn locate(&mut self, p: [f64; 3]) -> Location {
        let t = self.walk(p);
        if self.is_finite(t) {
            Location::Inside(t)
        } else {
            Location::Outside(t)
        }
    }

    /// The vertex of tet `t`'s neighbour across its face `i` that is not on that face.
    fn far_vertex(&self, t: TetId, i: usize) -> u32 {
        let a = self.adj[t as usize][i];
        self.tets[(a >> 2) as usize][(a & 3) as usize]
    }

    /// For an infinite tet: whether its hull face is collinear (moved points can leave it
    /// so) or some neighbour's far vertex lies beyond it (the hull is not convex there).
    fn hull_dented(&self, t: TetId) -> bool {
        let v = self.tets[t as usize];
        let inf = v.iter().position(|&x| x == INFINITE).expect("an infinite tet");
        let [a, b, c] = face(inf).map(|i| self.p(v[i]));
        if projection_axis(a, b, c).is_none() {
            return true;
        }
        (0..4).any(|i| {
            let w = self.far_vertex(t, i);
            w != INFINITE && self.in_conflict(t, self.p(w))
        })
    }

    fn p(&self, v: u32) -> P3 {
        self.points[v as usize]
    }

    /// Creates the first finite tet and its four infinite neighbours from the first points
    /// in `order` that span space; returns the four vertices used.
    fn first_tet(&mut self, order: &[u32]) -> Result<[u32; 4], DelaunayError> {
        let n = order.len();
        let degenerate = |what| DelaunayError::Degenerate { count: n, what };
        let a = *order.first().ok_or(degenerate("too few"))?;
        let pa = self.p(a);
        let b = *order.iter().find(|&&i| self.p(i) != pa).ok_or(degenerate("all the same point"))?;
        let pb = self.p(b);
        let c = *order.iter().find(|&&i| projection_axis(pa, pb, self.p(i)).is_some()).ok_or(degenerate("collinear"))?;
        let pc = self.p(c);
        let d = *order.iter().find(|&&i| orient(pa, pb, pc, self.p(i)) != 0).ok_or(degenerate("coplanar"))?;
        let (c, d) = if orient(pa, pb, pc, self.p(d)) > 0 { (c, d) } else { (d, c) };
        let finite = [a, b, c, d];
        let mut tets = vec![finite];
        for i in 0..4 {
            // Opposite face i, the vertex at infinity; swapping two finite vertices keeps
            // the rule that an infinite tet is positive with a point beyond its face for ∞.
            let mut t = finite;
            t[i] = INFINITE;
            let [j, k, _] = face(i);
            t.swap(j, k);
            tets.push(t);
        }
        for t in tets {
            self.alloc(t);
        }
        // Pair the 20 faces of the 5 tets by their vertex sets.
        let mut faces: Vec<([u32; 3], u32, u8)> = Vec::new();
        for t in 0..5u32 {
            for i in 0..4 {
                let mut key = face(i).map(|k| self.tets[t as usize][k]);
                key.sort_unstable();
                faces.push((key, t, i as u8));
            }
        }
        faces.sort_unstable();
        for pair in faces.chunks_exact(2) {
            assert_eq!(pair[0].0, pair[1].0, "the first five tets close up");
            self.link(pair[0].1, pair[0].2, pair[1].1, pair[1].2);
        }
        self.finite = 1;
        self.last = 0;
        Ok(finite)
    }

    fn alloc(&mut self, t: [u32; 4]) -> TetId {
        if let Some(id) = self.free.pop() {
            self.tets[id as usize] = t;
            id
        } else {
            self.tets.push(t);
            self.adj.push([u32::MAX; 4]);
            self.mark.push(0);
            (self.tets.len() - 1) as TetId
        }
    }

    fn link(&mut self, t: TetId, i: u8, n: TetId, j: u8) {
        self.adj[t as usize][i as usize] = (n << 2) | j as u32;
        self.adj[n as usize][j as usize] = (t << 2) | i as u32;
    }

    fn next_random(&mut self) -> u64 {
        // xorshift64: only picks which face a walk tries first.
        let mut x = self.walk_state;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.walk_state = x;
        x
    }

    /// Stochastic visibility walk: the finite tet containing `p`, or the infinite tet
    /// whose hull face `p` lies beyond.
    fn walk(&mut self, p: P3) -> TetId {
        let mut t = self.last;
        if let Some(inf) = self.tets[t as usize].iter().position(|&v| v == INFINITE) {
            t = self.adj[t as usize][inf] >> 2;
        }
        'walk: loop {
            let v = self.tets[t as usize];
            let start = (self.next_random() % 4) as usize;
            for k in 0..4 {
                let i = (start + k) % 4;
                let mut q = v.map(|x| self.p(x));
                q[i] = p;
                if orient(q[0], q[1], q[2], q[3]) < 0 {
                    t = self.adj[t as usize][i] >> 2;
                    if !self.is_finite(t) {
                        return t;
                    }
                    continue 'walk;
                }
            }
            return t;
        }
    }

    fn in_conflict(&self, t: TetId, p: P3) -> bool {
        let v = self.tets[t as usize];
        match v.iter().position(|&x| x == INFINITE) {
            None => {
                let [a, b, c, d] = v.map(|x| self.p(x));
                in_sphere_perturbed(a, b, c, d, p) > 0
            }
            Some(inf) => {
                let q = v.map(|x| if x == INFINITE { p } else { self.p(x) });
                let o = orient(q[0], q[1], q[2], q[3]);
                if o != 0 {
                    return o > 0;
                }
                let [i, j, k] = face(inf);
                in_circle_coplanar_perturbed(q[i], q[j], q[k], p) > 0
            }
        }
    }

    fn insert_index(&mut self, pi: u32) {
        let p = self.p(pi);
        let start = self.walk(p);
        if self.is_finite(start) {
            if let Some(&v) = self.tets[start as usize].iter().find(|&&v| self.p(v) == p) {
                self.duplicates.push((pi, v));
                return;
            }
        }
        self.generation += 1;
        let (yes, no) = (2 * self.generation, 2 * self.generation + 1);
        let mut cavity = std::mem::take(&mut self.cavity);
        let mut boundary = std::mem::take(&mut self.boundary);
        cavity.clear();
        boundary.clear();
        cavity.push(start);
        self.mark[start as usize] = yes;
        let mut next = 0;
        while next < cavity.len() {
            let t = cavity[next];
            next += 1;
            for i in 0..4u8 {
                let n = self.adj[t as usize][i as usize] >> 2;
                let m = self.mark[n as usize];
                if m == yes {
                    continue;
                }
                if m != no && self.in_conflict(n, p) {
                    self.mark[n as usize] = yes;
                    cavity.push(n);
                } else {
                    self.mark[n as usize] = no;
                    boundary.push((t, i));
                }
            }
        }

        // New tets: each boundary face joined to p, in the slot of a cavity tet or a new one.
        // Their vertices and outer links are read before any cavity slot is reused.
        let mut made = std::mem::take(&mut self.made);
        made.clear();
        made.extend(boundary.iter().map(|&(t, i)| {
            let mut v = self.tets[t as usize];
            v[i as usize] = pi;
            (v, self.adj[t as usize][i as usize])
        }));
        for &t in &cavity {
            if self.is_finite(t) {
                self.finite -= 1;
            }
            self.tets[t as usize] = [DEAD; 4];
            self.free.push(t);
        }
        // Each face through p is shared by two new tets; pair them by the face's other edge.
        let slots = (4 * made.len()).next_power_of_two();
        let mut links = std::mem::take(&mut self.links);
        links.clear();
        links.resize(slots, (u64::MAX, 0));
        for (&(_, i), &(v, outer)) in boundary.iter().zip(&made) {
            let nt = self.alloc(v);
            if !v.contains(&INFINITE) {
                self.finite += 1;
            }
            self.link(nt, i, outer >> 2, (outer & 3) as u8);
            for j in 0..4u8 {
                if j == i {
                    continue;
                }
                let [k0, k1] = match (i.min(j), i.max(j)) {
                    (0, 1) => [2, 3],
                    (0, 2) => [1, 3],
                    (0, 3) => [1, 2],
                    (1, 2) => [0, 3],
                    (1, 3) => [0, 2],
                    _ => [0, 1],
                };
                let (a, b) = (v[k0], v[k1]);
                let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as usize & (slots - 1);
                loop {
                    let (k, packed) = links[h];
                    if k == u64::MAX {
                        links[h] = (key, (nt << 2) | j as u32);
                        break;
                    }
                    if k == key {
                        self.link(nt, j, packed >> 2, (packed & 3) as u8);
                        break;
                    }
                    h = (h + 1) & (slots - 1);
                }
            }
            self.last = nt;
        }
        self.cavity = cavity;
        self.boundary = boundary;
        self.made = made;
        self.links = links;
    }

    /// Checks the whole structure: links symmetric and on shared faces, finite tets
    /// positive, every tet/neighbour pair empty-sphere by the exact `in_sphere` (ties allowed)
    /// and by the perturbed one (no ties), the hull convex. For tests; O(n).
    pub fn check(&self) -> Result<(), String> {
        for t in 0..self.tets.len() {
            let v = self.tets[t];
            if v[0] == DEAD {
                continue;
            }
            for i in 0..4 {
                let a = self.adj[t][i];
                let (n, j) = ((a >> 2) as usize, (a & 3) as usize);
                if self.tets[n][0] == DEAD || self.adj[n][j] != ((t as u32) << 2 | i as u32) {
                    return Err(format!("tet {t} face {i}: link to {n}/{j} is not returned"));
                }
                let mut f1 = face(i).map(|k| v[k]);
                let mut f2 = face(j).map(|k| self.tets[n][k]);
                f1.sort_unstable();
                f2.sort_unstable();
                if f1 != f2 {
                    return Err(format!("tets {t} and {n} are linked but share no face"));
                }
            }
            if v.contains(&INFINITE) {
                if self.hull_dented(t as u32) {
                    return Err(format!("hull not convex at infinite tet {t}"));
                }
                continue;
            }
            let [pa, pb, pc, pd] = v.map(|x| self.p(x));
            if orient(pa, pb, pc, pd) <= 0 {
                return Err(format!("tet {t} {v:?} is not positively oriented"));
            }
            for i in 0..4 {
                let w = self.far_vertex(t as u32, i);
                if w == INFINITE {
                    continue;
                }
                let pw = self.p(w);
                if in_sphere(pa, pb, pc, pd, pw) > 0 {
                    return Err(format!("vertex {w} lies inside the circumsphere of tet {t} {v:?}"));
                }
                if in_sphere_perturbed(pa, pb, pc, pd, pw) > 0 {
                    return Err(format!("vertex {w} is inside the perturbed circumsphere of tet {t}"));
                }
            }
        }
        Ok(())
    }
}
