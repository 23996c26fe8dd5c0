//! `eitmesh bench mesh`: the same closed surface meshed by eitmesh and, with the
//! `reference` feature, TetGen (-pq1.414a, -pYq1.414a) and CGAL Mesh_3 (perturb + exude) at
//! matched sizes (each peer's size parameter calibrated to our tet count), one after
//! another, measured by the same quality code.

use std::time::Instant;

use crate::mesh::SurfaceMesh;
use crate::volume::boundary::boundary_faces;
use crate::volume::level_set::LevelSet;
use crate::volume::mesher::{mesh_volume, MeshParams};
use crate::volume::quality::quality;

#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub mesher: String,
    pub seconds: f64,
    pub nodes: usize,
    pub tets: usize,
    pub radius_ratio_mean: f64,
    pub radius_ratio_min: f64,
    pub dihedral_min: f64,
    pub dihedral_max: f64,
    pub under_10: usize,
    pub boundary_distance: f64,
}

fn row(name: &str, seconds: f64, p: &[[f64; 3]], t: &[[u32; 4]], ls: &LevelSet) -> Row {
    let (_, _, q) = quality(p, t);
    let faces = boundary_faces(p, t);
    let boundary_distance = faces
        .iter()
        .map(|f| ls.distance([0, 1, 2].map(|k| f.iter().map(|&i| p[i as usize][k]).sum::<f64>() / 3.0)).abs())
        .fold(0.0, f64::max);
    let used: std::collections::HashSet<u32> = t.iter().flatten().copied().collect();
    Row {
        mesher: name.into(),
        seconds,
        nodes: used.len(),
        tets: t.len(),
        radius_ratio_mean: q.radius_ratio_mean,
        radius_ratio_min: q.radius_ratio_min,
        dihedral_min: q.dihedral_min,
        dihedral_max: q.dihedral_max,
        under_10: q.tets_with_dihedral_under_10,
        boundary_distance,
    }
}

/// Meshes `surface` with each mesher at edge length `h`.
pub fn run(surface: &SurfaceMesh, h: f64) -> Result<Vec<Row>, String> {
    let ls = LevelSet::new(&surface.v, &surface.f).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    let start = Instant::now();
    let vm = mesh_volume(surface, &[], &MeshParams::new(h, 1.0), &|_, _| {}).map_err(|e| e.to_string())?;
    rows.push(row("eitmesh", start.elapsed().as_secs_f64(), &vm.mesh.p, &vm.mesh.t, &ls));
    #[cfg(feature = "reference")]
    {
        use crate::bridge::{cgal, tetgen};
        // Matched sizes: each peer runs once at a first guess, then again with its size
        // scaled so that its tet count comes close to ours (only the second run is timed).
        let target = vm.mesh.t.len() as f64;
        let guess = h.powi(3) / (6.0 * 2f64.sqrt());
        for (name, keep) in [("tetgen -pq1.414a", false), ("tetgen -pYq1.414a", true)] {
            let quality = |v: f64| tetgen::Quality { radius_edge: 1.414, max_volume: Some(v), keep_surface: keep };
            let (_, first) = tetgen::mesh_surface(&surface.v, &surface.f, quality(guess)).map_err(|e| e.to_string())?;
            let max_volume = guess * first.len() as f64 / target;
            let start = Instant::now();
            let (p, t) = tetgen::mesh_surface(&surface.v, &surface.f, quality(max_volume)).map_err(|e| e.to_string())?;
            rows.push(row(name, start.elapsed().as_secs_f64(), &p, &t, &ls));
        }
        let (_, first) = cgal::mesh3(&surface.v, &surface.f, cgal::Mesh3Criteria::for_size(h)).map_err(|e| e.to_string())?;
        let size = h * (first.len() as f64 / target).cbrt();
        let start = Instant::now();
        let (p, t) = cgal::mesh3(&surface.v, &surface.f, cgal::Mesh3Criteria::for_size(size)).map_err(|e| e.to_string())?;
        // Mesh_3's cells are not all positively oriented in our convention: orient them.
        let t: Vec<[u32; 4]> = t
            .into_iter()
            .map(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                if crate::volume::quality::volume(a, b, c, d) < 0.0 { [x[0], x[2], x[1], x[3]] } else { x }
            })
            .collect();
        rows.push(row("cgal mesh_3", start.elapsed().as_secs_f64(), &p, &t, &ls));
    }
    Ok(rows)
}

/// The rows as a Markdown table, then eitmesh's ratios to each peer.
pub fn table(rows: &[Row]) -> String {
    let mut s = String::from("| mesher | s | nodes | tets | tets/s | RR mean | RR min | dihedral min | dihedral max | tets < 10° | boundary dist |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        s.push_str(&format!(
            "| {} | {:.2} | {} | {} | {:.0} | {:.3} | {:.3} | {:.1} | {:.1} | {} | {:.3} |\n",
            r.mesher, r.seconds, r.nodes, r.tets, r.tets as f64 / r.seconds, r.radius_ratio_mean, r.radius_ratio_min, r.dihedral_min, r.dihedral_max, r.under_10, r.boundary_distance
        ));
    }
    if let Some(ours) = rows.first() {
        for peer in &rows[1..] {
            s.push_str(&format!(
                "\neitmesh / {}: time per tet {:.2}×, mean radius ratio {:+.3}, min dihedral {:+.1}°",
                peer.mesher,
                (ours.seconds / ours.tets as f64) / (peer.seconds / peer.tets as f64),
                ours.radius_ratio_mean - peer.radius_ratio_mean,
                ours.dihedral_min - peer.dihedral_min
            ));
        }
        s.push('\n');
    }
    s
}
