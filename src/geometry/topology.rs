//! Edge-based topology of a triangle surface: boundary loops, non-manifold edges, components.

use crate::hash::HashMap;

/// What the edges of a triangle surface say about it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topology {
    /// Connected pieces of the boundary (edges used by one triangle).
    pub boundary_loops: usize,
    /// Edges of one triangle only.
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Pieces connected through shared vertices of triangles (unreferenced vertices ignored).
    pub components: usize,
}

/// Every triangle side as (undirected edge key, slot), sorted: the key is
/// `min << 32 | max` of its two vertices, the slot `3 t + k` for side k (from corner k to
/// corner k + 1) of triangle t. The triangles sharing an edge are one run of equal keys,
/// in triangle order.
pub fn sorted_sides(f: &[[u32; 3]]) -> Vec<(u64, u32)> {
    // A counting sort by the smaller vertex, then each vertex's few sides by key and slot.
    let n = f.iter().flatten().map(|&i| i as usize + 1).max().unwrap_or(0);
    let mut start = vec![0u32; n + 1];
    for t in f {
        for k in 0..3 {
            start[t[k].min(t[(k + 1) % 3]) as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut sides = vec![(0u64, 0u32); 3 * f.len()];
    let mut fill = start.clone();
    for (t, tri) in f.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let at = &mut fill[a.min(b) as usize];
            sides[*at as usize] = (edge_key(a, b), (3 * t + k) as u32);
            *at += 1;
        }
    }
    for i in 0..n {
        sides[start[i] as usize..start[i + 1] as usize].sort_unstable();
    }
    sides
}

/// An undirected edge as one number (smaller vertex in the high half).
pub fn edge_key(a: u32, b: u32) -> u64 {
    ((a.min(b) as u64) << 32) | a.max(b) as u64
}

/// Each undirected edge and the number of triangles using it.
pub fn edge_use(f: &[[u32; 3]]) -> HashMap<(u32, u32), u32> {
    let mut uses = crate::hash::map_with_capacity(f.len() * 3 / 2 + 1);
    for t in f {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    uses
}

/// Open and non-manifold edges, boundary loops and components of the triangles `f` over `n_vertices` vertices.
pub fn topology(n_vertices: usize, f: &[[u32; 3]]) -> Topology {
    let uses = edge_use(f);
    let mut boundary = UnionFind::new(n_vertices);
    let mut boundary_edges = 0;
    let mut non_manifold_edges = 0;
    let mut on_boundary = vec![false; n_vertices];
    for (&(a, b), &n) in &uses {
        if n == 1 {
            boundary_edges += 1;
            boundary.union(a as usize, b as usize);
            on_boundary[a as usize] = true;
            on_boundary[b as usize] = true;
        } else if n > 2 {
            non_manifold_edges += 1;
        }
    }
    let boundary_loops = (0..n_vertices).filter(|&i| on_boundary[i] && boundary.find(i) == i).count();

    let mut pieces = UnionFind::new(n_vertices);
    let mut used = vec![false; n_vertices];
    for t in f {
        pieces.union(t[0] as usize, t[1] as usize);
        pieces.union(t[0] as usize, t[2] as usize);
        for &i in t {
            used[i as usize] = true;
        }
    }
    let components = (0..n_vertices).filter(|&i| used[i] && pieces.find(i) == i).count();
    Topology { boundary_loops, boundary_edges, non_manifold_edges, components }
}

/// Disjoint sets over 0..n (path halving; the smaller index is each set's root).
pub struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    /// `n` sets of one element each.
    pub fn new(n: usize) -> Self {
        UnionFind { parent: (0..n).collect() }
    }
    /// The representative of the set holding `i`.
    pub fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }
    /// Joins the sets holding `a` and `b`.
    pub fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.parent[ra.max(rb)] = ra.min(rb);
        }
    }
}

/// The edges of `f` between triangles of different electrodes (`face_electrode`, 0 for
/// skin), each (smaller vertex first) with the electrode it bounds.
pub fn outline_edges(f: &[[u32; 3]], face_electrode: &[u32]) -> crate::hash::HashMap<[u32; 2], u32> {
    let mut side: crate::hash::HashMap<[u32; 2], Vec<u32>> = crate::hash::HashMap::default();
    for (t, &e) in f.iter().zip(face_electrode) {
        for k in 0..3 {
            side.entry([t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])]).or_default().push(e);
        }
    }
    side.into_iter().filter(|(_, tags)| tags.len() == 2 && tags[0] != tags[1]).map(|(edge, tags)| (edge, tags[0].max(tags[1]))).collect()
}
