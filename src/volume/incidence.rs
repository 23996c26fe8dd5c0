//! Which tets hold each face or edge, as a list sorted by the face's or edge's vertices and
//! then the tet's index (built by a parallel sort; a hash map of lists per face was several
//! times the size and the mesher's largest transient); and the tets round each node.

use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

use rayon::prelude::*;

/// A face's or an edge's sorted vertices, packed into the top of a number whose order is
/// theirs (with room for a tet's index below).
pub trait Packed: Sized {
    fn pack(&self) -> u128;
    fn unpack(x: u128) -> Self;
}

impl<const N: usize> Packed for [u32; N] {
    fn pack(&self) -> u128 {
        debug_assert!(N <= 3);
        self.iter().enumerate().fold(0, |x, (i, &v)| x | (v as u128) << (96 - 32 * i))
    }
    fn unpack(x: u128) -> Self {
        std::array::from_fn(|i| (x >> (96 - 32 * i)) as u32)
    }
}

/// Each tet's keys (its faces or edges) with the tet's index, sorted by key and then index
/// (a parallel sort of packed numbers: twice as quick as of the pairs).
pub fn keyed<K: Packed + Send, I: IntoIterator<Item = K>>(t: &[[u32; 4]], keys: impl Fn(&[u32; 4]) -> I + Sync) -> Vec<(K, u32)> {
    let mut v: Vec<u128> = t.par_iter().enumerate().flat_map_iter(|(j, x)| keys(x).into_iter().map(move |k| k.pack() | j as u128)).collect();
    v.par_sort_unstable();
    v.into_par_iter().map(|x| (K::unpack(x), x as u32)).collect()
}

/// The entries of `key` in a sorted `keyed` list (its tets, in index order).
pub fn run_of<'a, K: Ord>(v: &'a [(K, u32)], key: &K) -> &'a [(K, u32)] {
    let start = v.partition_point(|x| x.0 < *key);
    let end = start + v[start..].partition_point(|x| x.0 == *key);
    &v[start..end]
}

/// The runs of equal keys in a sorted `keyed` list.
pub fn groups<K: PartialEq>(v: &[(K, u32)]) -> impl Iterator<Item = &[(K, u32)]> {
    v.chunk_by(|a, b| a.0 == b.0)
}

/// `items` in one part per thread, each with the index of its first item.
pub fn parts<T>(items: &[T]) -> Vec<(usize, &[T])> {
    let mut first = 0;
    items
        .chunks(items.len().div_ceil(rayon::current_num_threads()).max(1))
        .map(|part| {
            first += part.len();
            (first - part.len(), part)
        })
        .collect()
}

/// Where the nodes of items split in `parts` go in lists by node (of `n` nodes): each
/// node's entries part after part, so in item order, as when listed in turn. Returns the
/// lists' starts (n + 1) and each part's first place for each node.
pub fn places<const K: usize>(n: usize, parts: &[(usize, &[[u32; K]])]) -> (Vec<usize>, Vec<Vec<usize>>) {
    let mut counts: Vec<Vec<usize>> = parts
        .par_iter()
        .map(|(_, part)| {
            let mut count = vec![0usize; n];
            part.iter().flatten().for_each(|&v| count[v as usize] += 1);
            count
        })
        .collect();
    let mut start = vec![0usize; n + 1];
    for v in 0..n {
        let mut next = start[v];
        for part in counts.iter_mut() {
            (part[v], next) = (next, next + part[v]);
        }
        start[v + 1] = next;
    }
    (start, counts)
}

/// The tets round each node, as one list with offsets.
pub struct Stars {
    start: Vec<usize>,
    tets: Vec<u32>,
}

impl Stars {
    /// Built in parts of `t` (`parts`, `places`), counted and filled at once; each star is
    /// in index order, as in turn. (Built in turn it was 5-8 ms of one core, some thirty
    /// times a mesh at the paper's size.)
    pub fn new(n: usize, t: &[[u32; 4]]) -> Stars {
        let parts = parts(t);
        let (start, mut at) = places(n, &parts);
        let tets: Vec<AtomicU32> = (0..start[n]).into_par_iter().map(|_| AtomicU32::new(0)).collect();
        parts.par_iter().zip(&mut at).for_each(|(&(first, part), at)| {
            for (j, x) in part.iter().enumerate() {
                for &v in x {
                    tets[at[v as usize]].store((first + j) as u32, Relaxed);
                    at[v as usize] += 1;
                }
            }
        });
        // In place (the same size and alignment).
        Stars { start, tets: tets.into_iter().map(AtomicU32::into_inner).collect() }
    }

    /// The stars of the `n` nodes flagged in `wanted` alone (the others' are empty), as
    /// `new` gives them: for a few nodes, one scan of the tets instead of every star.
    pub fn of_some(n: usize, t: &[[u32; 4]], wanted: &[bool]) -> Stars {
        let mut pairs: Vec<u64> =
            t.par_iter().enumerate().flat_map_iter(|(j, x)| x.iter().filter(|&&v| wanted[v as usize]).map(move |&v| (v as u64) << 32 | j as u64)).collect();
        pairs.par_sort_unstable();
        let mut start = vec![0usize; n + 1];
        pairs.iter().for_each(|&x| start[(x >> 32) as usize + 1] += 1);
        for v in 0..n {
            start[v + 1] += start[v];
        }
        Stars { start, tets: pairs.into_iter().map(|x| x as u32).collect() }
    }

    pub fn of(&self, v: usize) -> &[u32] {
        &self.tets[self.start[v]..self.start[v + 1]]
    }

    /// The tets of `t` (those these stars were made of) holding every one of the nodes
    /// `vs` (at least one), in index order: an edge's or a face's tets.
    pub fn holding<'a>(&'a self, t: &'a [[u32; 4]], vs: &'a [u32]) -> impl Iterator<Item = usize> + 'a {
        self.of(vs[0] as usize).iter().map(|&j| j as usize).filter(move |&j| vs[1..].iter().all(|v| t[j].contains(v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_face_lists_its_tets_in_index_order() {
        let t = [[0u32, 1, 2, 3], [1, 2, 3, 4], [5, 1, 2, 3]];
        let faces = keyed(&t, crate::volume::tets::sorted_faces);
        assert_eq!(faces.len(), 12);
        let shared: Vec<u32> = run_of(&faces, &[1, 2, 3]).iter().map(|x| x.1).collect();
        assert_eq!(shared, vec![0, 1, 2]);
        assert_eq!(run_of(&faces, &[0, 1, 2]).len(), 1);
        assert!(run_of(&faces, &[0, 1, 4]).is_empty());
        assert_eq!(groups(&faces).count(), 10);
    }

    #[test]
    fn each_star_lists_its_tets_in_index_order_whatever_the_threads() {
        let mut next = crate::testing::below(5);
        // Nodes 0..50 in random tets (a node may be in none), and 7 nodes past them in none.
        let t: Vec<[u32; 4]> = (0..1000).map(|_| [next(50), next(50), next(50), next(50)]).collect();
        let n = 57;
        let want: Vec<Vec<u32>> = (0..n).map(|v| (0..t.len() as u32).filter(|&j| t[j as usize].contains(&(v as u32))).collect()).collect();
        for threads in [1, 2, 3, 8] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
            let stars = pool.install(|| Stars::new(n, &t));
            for v in 0..n {
                // A tet with the node twice lists it twice.
                let mut got = stars.of(v).to_vec();
                got.dedup();
                assert_eq!(got, want[v], "node {v} on {threads} threads");
            }
        }
        assert!(Stars::new(3, &[]).of(2).is_empty());
        // Some nodes' stars alone: theirs as above, the others' empty.
        let wanted: Vec<bool> = (0..n).map(|v| v % 3 == 1).collect();
        let some = Stars::of_some(n, &t, &wanted);
        for v in 0..n {
            let mut got = some.of(v).to_vec();
            got.dedup();
            assert_eq!(got, if wanted[v] { want[v].clone() } else { Vec::new() }, "node {v}");
        }
    }
}
