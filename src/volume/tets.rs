//! Small operations on lists of tets and nodes that every pass shares: a tet's sorted
//! faces and edges (the keys of the incidence lists), and dropping marked entries.

/// The six edges of a tet, each smaller vertex first.
pub fn sorted_edges(tet: &[u32; 4]) -> [[u32; 2]; 6] {
    [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(a, b)| [tet[a].min(tet[b]), tet[a].max(tet[b])])
}

/// The four faces of a tet, each with its vertices sorted (a key shared by both sides).
pub fn sorted_faces(tet: &[u32; 4]) -> [[u32; 3]; 4] {
    let mut f = [[tet[1], tet[2], tet[3]], [tet[0], tet[2], tet[3]], [tet[0], tet[1], tet[3]], [tet[0], tet[1], tet[2]]];
    for x in f.iter_mut() {
        x.sort_unstable();
    }
    f
}

/// Drops the entries marked `gone`, keeping the order.
pub fn retain_unless<T>(v: &mut Vec<T>, gone: &[bool]) {
    let mut k = 0;
    v.retain(|_| {
        k += 1;
        !gone[k - 1]
    });
}
