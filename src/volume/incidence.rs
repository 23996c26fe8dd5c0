//! Which tets hold each face or edge, as a list sorted by the face's or edge's vertices and
//! then the tet's index (built by a parallel sort; a hash map of lists per face was several
//! times the size and the mesher's largest transient); and the tets round each node.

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

/// The tets round each node, as one list with offsets.
pub struct Stars {
    start: Vec<usize>,
    tets: Vec<u32>,
}

impl Stars {
    pub fn new(n: usize, t: &[[u32; 4]]) -> Stars {
        let mut start = vec![0usize; n + 1];
        for x in t {
            x.iter().for_each(|&v| start[v as usize + 1] += 1);
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut tets = vec![0u32; start[n]];
        for (j, x) in t.iter().enumerate() {
            for &v in x {
                tets[fill[v as usize]] = j as u32;
                fill[v as usize] += 1;
            }
        }
        Stars { start, tets }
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
        let faces = keyed(&t, super::super::manifold::sorted_faces);
        assert_eq!(faces.len(), 12);
        let shared: Vec<u32> = run_of(&faces, &[1, 2, 3]).iter().map(|x| x.1).collect();
        assert_eq!(shared, vec![0, 1, 2]);
        assert_eq!(run_of(&faces, &[0, 1, 2]).len(), 1);
        assert!(run_of(&faces, &[0, 1, 4]).is_empty());
        assert_eq!(groups(&faces).count(), 10);
    }
}
