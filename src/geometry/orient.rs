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

/// Orients consistently, then turns each edge-connected piece to face away from `point`
/// (its cone volume from `point` positive), as judged on its part above `point` along `up`
/// (all of it if none is): outward for a scan that wraps round a point inside the body,
/// wherever its skin faces. The part above decides because a wide chest rim below the
/// point faces toward it while facing out (a pyramid with a wide brim outweighs its sides).
pub fn orient_away_from(v: &[[f64; 3]], f: &mut [[u32; 3]], point: [f64; 3], up: [f64; 3]) {
    orient_consistently(f);
    // Pieces joined across manifold edges, as orient_consistently spreads (union-find).
    let mut parent: Vec<u32> = (0..f.len() as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    for run in crate::geometry::topology::sorted_sides(f).chunk_by(|x, y| x.0 == y.0) {
        if let [(_, s0), (_, s1)] = run {
            let (a, b) = (root(&mut parent, s0 / 3), root(&mut parent, s1 / 3));
            parent[a as usize] = b;
        }
    }
    // Per piece: the cone volume of its part above the point, and of all of it.
    let mut cone = vec![[0.0; 2]; f.len()];
    let roots: Vec<u32> = (0..f.len() as u32).map(|t| root(&mut parent, t)).collect();
    for (t, tri) in f.iter().enumerate() {
        let [a, b, c] = tri.map(|i| {
            let p = v[i as usize];
            [p[0] - point[0], p[1] - point[1], p[2] - point[2]]
        });
        let det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
        let above = (0..3).map(|k| (a[k] + b[k] + c[k]) * up[k]).sum::<f64>() > 0.0;
        let piece = &mut cone[roots[t] as usize];
        piece[1] += det;
        if above {
            piece[0] += det;
        }
    }
    let cone: Vec<f64> = cone.iter().map(|c| if c[0] != 0.0 { c[0] } else { c[1] }).collect();
    for (t, tri) in f.iter_mut().enumerate() {
        if cone[roots[t] as usize] < 0.0 {
            tri.swap(1, 2);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dome_with_a_flipped_triangle_and_a_rim_faces_away_from_a_point_inside() {
        // A square pyramid's four sides (a dome over the origin) and a flat brim round its
        // base, whose outward side faces up (along +z), as a chest rim does beyond the fold.
        let v = [
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [-3.0, -3.0, 0.0],
            [3.0, -3.0, 0.0],
            [3.0, 3.0, 0.0],
            [-3.0, 3.0, 0.0],
        ];
        let mut f = vec![[0, 1, 4], [2, 1, 4], [2, 3, 4], [3, 0, 4], [0, 5, 6], [0, 6, 1], [1, 6, 7], [1, 7, 2], [2, 7, 8], [2, 8, 3], [3, 8, 5], [3, 5, 0]];
        orient_away_from(&v, &mut f, [0.0, 0.0, 0.2], [0.0, 0.0, 1.0]);
        let normal = |t: [u32; 3]| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            crate::geometry::vec3::cross(crate::geometry::vec3::sub(b, a), crate::geometry::vec3::sub(c, a))
        };
        for t in &f[..4] {
            let n = normal(*t);
            let mid = [0, 1, 2].map(|k| t.iter().map(|&i| v[i as usize][k]).sum::<f64>() / 3.0);
            assert!(crate::geometry::vec3::dot(n, [mid[0], mid[1], mid[2] - 0.2]) > 0.0, "side {t:?} faces in");
        }
        for t in &f[4..] {
            assert!(normal(*t)[2] > 0.0, "brim {t:?} faces down");
        }
    }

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
