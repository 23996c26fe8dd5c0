//! Checks a tet mesh before anything is written: positive tets (exact), a closed manifold
//! boundary on the surface, every electrode present, the surface's volume.

use crate::hash::HashMap;

use crate::geometry::level_set::LevelSet;
use crate::geometry::predicates::orient;
use crate::mesh::TetMesh;
use crate::volume::quality::volume;

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Validation {
    pub negative_tets: usize,
    pub boundary_edges_not_shared_twice: usize,
    pub boundary_distance_max: f64,
    /// The largest distance over the local target length h(x) there.
    pub boundary_distance_over_h: f64,
    pub volume: f64,
    pub surface_volume: f64,
    pub volume_error_percent: f64,
    pub electrodes_missing: Vec<u32>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidationError {
    #[error("the mesh failed its checks, nothing was written: {0}")]
    Failed(String),
}

/// Measures `mesh` against the level set of its surface; `expected` electrode IDs must each
/// have boundary faces; the target length `h(x)` sets the boundary tolerance (0.1 h(x), so
/// a coarse face far from the electrodes is held to its own size, not the finest).
pub fn validate(
    mesh: &TetMesh,
    level_set: &LevelSet,
    surface_volume: f64,
    expected: &[u32],
    h: &(dyn Fn([f64; 3]) -> f64 + Sync),
) -> (Validation, Result<(), ValidationError>) {
    use rayon::prelude::*;
    let negative_tets = mesh
        .t
        .par_iter()
        .filter(|t| {
            let [a, b, c, d] = t.map(|i| mesh.p[i as usize]);
            orient(a, b, c, d) <= 0
        })
        .count();
    let mut edge_use: HashMap<(u32, u32), u32> = HashMap::default();
    for f in &mesh.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *edge_use.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let bad_edges = edge_use.values().filter(|&&n| n != 2).count();
    // The level set at each face's centroid and first corner, in parallel (in order).
    let measured: Vec<(f64, f64, [f64; 3], [u32; 3])> = mesh
        .faces
        .par_iter()
        .flat_map_iter(|f| {
            let c = [0, 1, 2].map(|k| f.iter().map(|&i| mesh.p[i as usize][k]).sum::<f64>() / 3.0);
            [(c, *f), (mesh.p[f[0] as usize], *f)]
        })
        .map(|(x, f)| {
            let d = level_set.distance(x).abs();
            (d, d / h(x), x, f)
        })
        .collect();
    let boundary_distance_max = measured.iter().map(|m| m.0).fold(0.0, f64::max);
    let (boundary_distance_over_h, worst_distance, worst_at, worst_face) =
        measured.iter().fold((0.0, 0.0, [0.0; 3], [0u32; 3]), |a, b| if b.1 > a.0 { (b.1, b.0, b.2, b.3) } else { a });
    log::debug!(
        "farthest boundary face {:?}: vertex distances {:?}, corners {:?}",
        worst_face,
        worst_face.map(|i| level_set.distance(mesh.p[i as usize])),
        worst_face.map(|i| mesh.p[i as usize])
    );
    let vol: f64 = mesh
        .t
        .iter()
        .map(|t| {
            let [a, b, c, d] = t.map(|i| mesh.p[i as usize]);
            volume(a, b, c, d)
        })
        .sum();
    let missing: Vec<u32> = expected.iter().copied().filter(|id| !mesh.face_tag.contains(&(*id as i32))).collect();
    let v = Validation {
        negative_tets,
        boundary_edges_not_shared_twice: bad_edges,
        boundary_distance_max,
        boundary_distance_over_h,
        volume: vol,
        surface_volume,
        volume_error_percent: 100.0 * (vol - surface_volume) / surface_volume,
        electrodes_missing: missing.clone(),
    };
    let mut why = Vec::new();
    if negative_tets > 0 {
        why.push(format!("{negative_tets} tets are not positively oriented"));
    }
    if bad_edges > 0 {
        why.push(format!("the boundary is not a closed manifold ({bad_edges} edges not shared by exactly two faces)"));
    }
    if boundary_distance_over_h > 0.1 {
        why.push(format!(
            "the boundary lies {worst_distance:.3} from the surface at [{:.1}, {:.1}, {:.1}] (limit 0.1 h = {:.3} there)",
            worst_at[0],
            worst_at[1],
            worst_at[2],
            0.1 * h(worst_at)
        ));
    }
    if v.volume_error_percent.abs() > 0.5 {
        why.push(format!("the volume differs from the surface's by {:.2} % (limit 0.5 %)", v.volume_error_percent));
    }
    if !missing.is_empty() {
        why.push(format!("electrodes without faces: {missing:?}"));
    }
    let result = if why.is_empty() { Ok(()) } else { Err(ValidationError::Failed(why.join("; "))) };
    (v, result)
}
