//! Consistent, outward triangle orientation (VTK's hole filler, for one, does not orient
//! its patches).

/// Flips triangles so that every manifold edge is used once in each direction, spreading
/// from the first triangle of each edge-connected piece. Returns the number flipped.
/// Edges shared by more than two triangles are not crossed.
pub fn orient_consistently(f: &mut [[u32; 3]]) -> usize {
    // The triangle across each side, where exactly two triangles share the edge.
    let mut across = vec![[u32::MAX; 3]; f.len()];
    for run in crate::geometry::topology::sorted_sides(f).chunk_by(|x, y| x.0 == y.0) {
        if let [(_, s0), (_, s1)] = run {
            across[(s0 / 3) as usize][(s0 % 3) as usize] = s1 / 3;
            across[(s1 / 3) as usize][(s1 % 3) as usize] = s0 / 3;
        }
    }
    let mut done = vec![false; f.len()];
    let mut flipped = 0;
    for seed in 0..f.len() {
        if done[seed] {
            continue;
        }
        done[seed] = true;
        let mut stack = vec![seed];
        while let Some(t) = stack.pop() {
            let tri = f[t];
            for k in 0..3 {
                let n = across[t][k];
                if n == u32::MAX || done[n as usize] {
                    continue;
                }
                let n = n as usize;
                // A consistent neighbour runs the shared edge b -> a.
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let nb = f[n];
                let same_direction = (0..3).any(|j| nb[j] == a && nb[(j + 1) % 3] == b);
                if same_direction {
                    // (0, 2, 1): sides 0 and 2 trade places, side 1 stays.
                    f[n] = [nb[0], nb[2], nb[1]];
                    across[n].swap(0, 2);
                    flipped += 1;
                }
                done[n] = true;
                stack.push(n);
            }
        }
    }
    flipped
}

/// Signed volume of a closed surface (positive when its triangles face outward).
pub fn signed_volume(v: &[[f64; 3]], f: &[[u32; 3]]) -> f64 {
    f.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0
        })
        .sum()
}

/// Orients consistently, then turns the whole surface outward if its volume is negative.
pub fn orient_outward(v: &[[f64; 3]], f: &mut [[u32; 3]]) {
    orient_consistently(f);
    if signed_volume(v, f) < 0.0 {
        for t in f.iter_mut() {
            t.swap(1, 2);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flips_the_odd_face_of_a_tetrahedron() {
        let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let good = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let vol = signed_volume(&v, &good);
        assert!((vol - 1.0 / 6.0).abs() < 1e-12);
        let mut bad = good;
        bad[2] = [1, 3, 2];
        assert_eq!(orient_consistently(&mut bad), 1);
        assert_eq!(bad, good);
        let mut inside_out = good.map(|t| [t[0], t[2], t[1]]);
        orient_outward(&v, &mut inside_out);
        assert!(signed_volume(&v, &inside_out) > 0.0);
    }
}
