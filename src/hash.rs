//! Hash maps and sets with a fixed, fast hasher (foldhash): the same iteration order in
//! every process (so the same input gives the same output), and several times faster than
//! std's SipHash on the integer keys used here (vertex pairs, grid cells).

pub type HashMap<K, V> = std::collections::HashMap<K, V, foldhash::fast::FixedState>;
pub type HashSet<K> = std::collections::HashSet<K, foldhash::fast::FixedState>;

pub fn map_with_capacity<K, V>(n: usize) -> HashMap<K, V> {
    HashMap::with_capacity_and_hasher(n, Default::default())
}

pub fn set_with_capacity<K>(n: usize) -> HashSet<K> {
    HashSet::with_capacity_and_hasher(n, Default::default())
}
