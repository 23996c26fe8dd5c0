//! Red refinement (Bey 1995): every tet split into eight at its edges' midpoints (four at
//! its corners, the inner octahedron cut along its shortest diagonal), every boundary
//! triangle into four, electrodes kept. The domain is the same polyhedron, so a solve on the
//! refined model shows how far the voltages on this one are from converged.

use std::collections::HashMap;

use crate::geometry::measures::volume;
use crate::mesh::EitModel;

/// The model with every tet split into eight, and the two ends of the edge each new node
/// halves (node `model.nodes.len() + k` halves `parents[k]`); the old nodes keep their numbers.
pub fn red_refinement(model: &EitModel) -> (EitModel, Vec<[u32; 2]>) {
    let mut nodes = model.nodes.clone();
    let mut parents = Vec::new();
    let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(7 * model.tets.len());
    let mut midpoint = |a: u32, b: u32, nodes: &mut Vec<[f64; 3]>| -> u32 {
        let key = (a.min(b), a.max(b));
        *mid.entry(key).or_insert_with(|| {
            let (p, q) = (nodes[a as usize], nodes[b as usize]);
            nodes.push([0, 1, 2].map(|k| 0.5 * (p[k] + q[k])));
            parents.push([key.0, key.1]);
            nodes.len() as u32 - 1
        })
    };
    let mut tets = Vec::with_capacity(8 * model.tets.len());
    for &[a, b, c, d] in &model.tets {
        let [ab, ac, ad, bc, bd, cd] = [(a, b), (a, c), (a, d), (b, c), (b, d), (c, d)].map(|(x, y)| midpoint(x, y, &mut nodes));
        let mut children = vec![[a, ab, ac, ad], [b, ab, bc, bd], [c, ac, bc, cd], [d, ad, bd, cd]];
        let dist = |x: u32, y: u32| (0..3).map(|k| (nodes[x as usize][k] - nodes[y as usize][k]).powi(2)).sum::<f64>();
        // The octahedron's three diagonals, each with the ring of four around it.
        let cuts = [((ab, cd), [ac, ad, bd, bc]), ((ac, bd), [ab, ad, cd, bc]), ((ad, bc), [ab, ac, cd, bd])];
        let ((p, q), ring) = cuts.into_iter().min_by(|x, y| dist(x.0 .0, x.0 .1).total_cmp(&dist(y.0 .0, y.0 .1))).expect("three diagonals");
        for i in 0..4 {
            children.push([p, q, ring[i], ring[(i + 1) % 4]]);
        }
        for t in children {
            let [w, x, y, z] = t.map(|i| nodes[i as usize]);
            tets.push(if volume(w, x, y, z) > 0.0 { t } else { [t[1], t[0], t[2], t[3]] });
        }
    }
    let mut boundary = Vec::with_capacity(4 * model.boundary.len());
    let mut boundary_electrode = Vec::with_capacity(4 * model.boundary.len());
    for (&[a, b, c], &e) in model.boundary.iter().zip(&model.boundary_electrode) {
        let [ab, bc, ca] = [(a, b), (b, c), (c, a)].map(|(x, y)| midpoint(x, y, &mut nodes));
        boundary.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        boundary_electrode.extend([e; 4]);
    }
    (EitModel { nodes, tets, boundary, boundary_electrode, ..model.clone() }, parents)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eight_positive_tets_fill_each_tet_and_four_triangles_each_face() {
        let model = EitModel {
            nodes: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.3, 0.2, 1.5]],
            tets: vec![[0, 1, 2, 3]],
            boundary: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            boundary_electrode: vec![0, 1, 0, 0],
            electrode_ids: vec![7],
            electrode_centres: vec![[0.4, 0.1, 0.5]],
            ground: 2,
            z_contact: 0.01,
        };
        let (fine, parents) = red_refinement(&model);
        assert_eq!(parents.len(), 6);
        assert!(parents
            .iter()
            .enumerate()
            .all(|(k, [a, b])| (0..3).all(|c| (fine.nodes[4 + k][c] - 0.5 * (fine.nodes[*a as usize][c] + fine.nodes[*b as usize][c])).abs() < 1e-15)));
        let v = |m: &EitModel, t: [u32; 4]| volume(m.nodes[t[0] as usize], m.nodes[t[1] as usize], m.nodes[t[2] as usize], m.nodes[t[3] as usize]);
        assert_eq!((fine.nodes.len(), fine.tets.len(), fine.boundary.len()), (10, 8, 16));
        assert!(fine.tets.iter().all(|&t| v(&fine, t) > 0.0));
        let total: f64 = fine.tets.iter().map(|&t| v(&fine, t)).sum();
        assert!((total - v(&model, model.tets[0])).abs() < 1e-12);
        // The corner tets are an eighth each.
        assert!((v(&fine, fine.tets[0]) - v(&model, model.tets[0]) / 8.0).abs() < 1e-12);
        assert_eq!(fine.boundary_electrode.iter().filter(|&&e| e == 1).count(), 4);
        let area = |m: &EitModel, k: u32| {
            m.boundary
                .iter()
                .zip(&m.boundary_electrode)
                .filter(|(_, &e)| e == k)
                .map(|(f, _)| crate::geometry::measures::triangle_area(&m.nodes, *f))
                .sum::<f64>()
        };
        assert!((area(&fine, 1) - area(&model, 1)).abs() < 1e-12);
    }
}
