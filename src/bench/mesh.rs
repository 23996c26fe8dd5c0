//! `eitmesh bench mesh`: the same closed surface meshed by eitmesh and, with the
//! `reference` feature, TetGen (-pq1.414a, -pYq1.414a) and CGAL Mesh_3 (perturb + exude) at
//! matched sizes (each peer's size parameter calibrated to our tet count), one after
//! another, measured by the same quality code. Suites: a ball, the phantom with its
//! electrodes, NNscalp and the bunny fixed, each at a target node count.

use std::time::Instant;

use crate::geometry::level_set::LevelSet;
use crate::mesh::Electrode;
use crate::mesh::SurfaceMesh;
use crate::volume::boundary::faces::{boundary_faces, electrode_tags};
use crate::volume::mesher::{electrode_areas, first_node_count, mesh_volume_retrying, MeshParams};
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
    /// Largest electrode area error (boundary faces whose centroid is within the radius,
    /// against πr²), in %, where electrodes are given.
    pub electrode_area_error: Option<f64>,
}

/// One surface to mesh, with what every mesher is asked for.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub surface: SurfaceMesh,
    pub electrodes: Vec<Electrode>,
    /// Edge length (under the electrodes) and the ratio away from them.
    pub h: f64,
    pub ratio: f64,
    /// Our mesher keeps the surface's vertices (a surface remeshed to h(x)).
    pub fixed_surface: bool,
    /// The radius, if the surface is the ball's centred at the origin (pyEIT can mesh it).
    pub ball: Option<f64>,
}

/// The ball suite's radius, in mm.
pub const BALL_RADIUS: f64 = 50.0;

/// The built-in suites.
pub const SUITES: [&str; 4] = ["ball", "phantom", "scalp", "bunny"];

/// Nodes a mesh of the inside of `ls` gets at size `size(x)` (about 0.63 h³ of volume per
/// node for well-shaped tets, as measured on the ball), summed over a grid of 40³ cells.
fn expected_nodes(ls: &LevelSet, bbox: ([f64; 3], [f64; 3]), size: &(dyn Fn([f64; 3]) -> f64 + Sync)) -> f64 {
    use rayon::prelude::*;
    let n = 40;
    let step: [f64; 3] = std::array::from_fn(|k| (bbox.1[k] - bbox.0[k]) / n as f64);
    let cell = step[0] * step[1] * step[2];
    // Summed in order: a parallel sum's order (and its last bits, and so h) would vary
    // from run to run.
    (0..n * n * n)
        .into_par_iter()
        .map(|i| {
            let x = [i % n, i / n % n, i / (n * n)];
            let p: [f64; 3] = std::array::from_fn(|k| bbox.0[k] + (x[k] as f64 + 0.5) * step[k]);
            if ls.distance(p) < 0.0 {
                cell / (0.63 * size(p).powi(3))
            } else {
                0.0
            }
        })
        .collect::<Vec<f64>>()
        .into_iter()
        .sum()
}

/// h that gives about `nodes` nodes with sizing `h ↦ size_h(x)`: two secant steps on h⁻³.
fn h_for_nodes(ls: &LevelSet, bbox: ([f64; 3], [f64; 3]), nodes: usize, first: f64, size_h: &dyn Fn(f64) -> Box<dyn Fn([f64; 3]) -> f64 + Sync>) -> f64 {
    let mut h = first;
    for _ in 0..2 {
        let n = expected_nodes(ls, bbox, size_h(h).as_ref());
        log::debug!("bench: about {n:.0} nodes at h = {h:.3}");
        h *= (n / nodes as f64).cbrt();
    }
    h
}

/// A case's mesh may be off its node target by this share before h is set again.
const NODE_SLACK: f64 = 0.05;
/// Times h is set again from the spring's first node count.
const RECOUNTS: usize = 2;

/// The case `make` gives at h (and whether it kept that h), with h set again until the
/// spring's first node count on its surface (nearly the mesh's: `first_node_count`) is
/// within `NODE_SLACK` of `nodes`, each time scaled by the cube root of count over target,
/// up to `RECOUNTS` times. The estimate from the volume alone is off by up to a quarter on
/// the phantom (its fixed surface's nodes, its graded sizes). A case that had to shorten h
/// to keep to its scan keeps that h: its count is the scan's to set.
fn counted(nodes: usize, mut h: f64, make: &dyn Fn(f64) -> Result<(Case, bool), String>) -> Result<Case, String> {
    for recount in 0.. {
        let (case, kept) = make(h)?;
        if !kept || recount == RECOUNTS {
            return Ok(case);
        }
        let tagged = crate::pipeline::draw_outlines(&case.surface, &case.electrodes, &params(&case)).map_err(|e| e.to_string())?;
        let (drawn, tags) = match &tagged {
            Some(t) => (&t.surface, Some(&t.face_electrode[..])),
            None => (&case.surface, None),
        };
        let first = first_node_count(drawn, tags, &case.electrodes, &params(&case)).map_err(|e| e.to_string())?;
        let off = first as f64 / nodes as f64;
        if (off - 1.0).abs() <= NODE_SLACK {
            return Ok(case);
        }
        log::info!("bench: {first} first nodes at h = {h:.3} for a target of {nodes}: h scaled by {:.3}", off.cbrt());
        h *= off.cbrt();
    }
    unreachable!("the loop returns")
}

/// What our mesher is asked for on a case.
fn params(case: &Case) -> MeshParams {
    MeshParams { fixed_surface: case.fixed_surface, ..MeshParams::new(case.h, case.ratio) }
}

/// The phantom's truth electrodes as detected ones.
fn truth_electrodes(truth: &crate::phantom::Truth) -> Vec<Electrode> {
    truth
        .electrodes
        .iter()
        .map(|e| Electrode { id: e.id, code: e.code.clone(), centre: e.centre, normal: e.normal, radius: e.radius, confidence: 1.0 })
        .collect()
}

/// Fixes `scan` at h (with sizing from `electrodes`), shortening h by 0.85 up to six
/// times if the fixed surface strays from the scan.
fn fixed(scan: &SurfaceMesh, electrodes: Vec<Electrode>, h: f64, ratio: f64, max_hole: Option<f64>) -> Result<(crate::pipeline::FixedForVolume, f64), String> {
    let params = crate::surface::fix::FixParams { max_hole, ..Default::default() };
    crate::pipeline::fix_for_volume_shortening(scan, electrodes, true, h, (ratio, crate::volume::sizing::GRADIENT), &params, 6)
        .map_err(|e| format!("fixing the surface from h = {h:.3}: {e}"))
}

/// A suite's surface at about `nodes` nodes. `data` is the folder with NNscalp.stl and
/// bun_zipper.ply.
pub fn suite(name: &str, nodes: usize, data: &std::path::Path) -> Result<Case, String> {
    let uniform = |h: f64| -> Box<dyn Fn([f64; 3]) -> f64 + Sync> { Box::new(move |_| h) };
    match name {
        "ball" => {
            let coarse = crate::geometry::icosphere::icosphere(BALL_RADIUS, 4);
            let ls = LevelSet::new(&coarse.v, &coarse.f).map_err(|e| e.to_string())?;
            let h = h_for_nodes(&ls, ([-BALL_RADIUS; 3], [BALL_RADIUS; 3]), nodes, 4.0, &uniform);
            counted(nodes, h, &|h| {
                // Level 5 has edges of about 2.3 mm, level 6 about 1.2 mm: a level finer than h.
                let surface = crate::geometry::icosphere::icosphere(BALL_RADIUS, if h >= 2.5 { 5 } else { 6 });
                Ok((
                    Case {
                        name: format!("ball r = {BALL_RADIUS} mm, h = {h:.2}"),
                        surface,
                        electrodes: Vec::new(),
                        h,
                        ratio: 1.0,
                        fixed_surface: false,
                        ball: Some(BALL_RADIUS),
                    },
                    true,
                ))
            })
        }
        "phantom" => {
            let ph = crate::phantom::generate(&crate::phantom::Params::default()).map_err(|e| e.to_string())?;
            let electrodes = truth_electrodes(&ph.truth);
            let (closed, report) = crate::surface::fix::fix(&ph.scan, &Default::default(), None).map_err(|e| e.to_string())?;
            let ls = LevelSet::new(&closed.v, &closed.f).map_err(|e| e.to_string())?;
            let bbox = closed.bounding_box().ok_or("empty phantom")?;
            let sources: Vec<([f64; 3], f64)> = electrodes.iter().map(|e| (e.centre, e.radius)).collect();
            let sized = |h: f64| -> Box<dyn Fn([f64; 3]) -> f64 + Sync> {
                let s = crate::volume::sizing::Sizing::new(h, 3.0, sources.clone()).tabulated(bbox);
                Box::new(move |x| s.at(x))
            };
            let h = h_for_nodes(&ls, bbox, nodes, 2.0, &sized);
            counted(nodes, h, &|h| {
                // The scan's holes are filled at every h, as the other scans' (at 200k nodes
                // the default allowance, 6 h, was under its 4.8 mm hole).
                let (f, got) = fixed(&ph.scan, electrodes.clone(), h, 3.0, Some(report.max_hole))?;
                let case = Case {
                    name: format!("phantom seed 1, {} electrodes, h = {got:.2} (ratio 3)", f.electrodes.len()),
                    surface: f.surface,
                    electrodes: f.electrodes,
                    h: got,
                    ratio: 3.0,
                    fixed_surface: true,
                    ball: None,
                };
                Ok((case, got == h))
            })
        }
        "scalp" | "bunny" => {
            let (file, scale) = if name == "scalp" { ("NNscalp.stl", 1.0) } else { ("bun_zipper.ply", 1000.0) };
            let mut scan = crate::io::read_surface(&data.join(file), None).map_err(|e| e.to_string())?;
            // The bunny is in metres: scaled to mm like the others.
            scan.v.iter_mut().for_each(|p| *p = p.map(|x| x * scale));
            let (closed, report) = crate::surface::fix::fix(&scan, &Default::default(), None).map_err(|e| e.to_string())?;
            let ls = LevelSet::new(&closed.v, &closed.f).map_err(|e| e.to_string())?;
            let bbox = closed.bounding_box().ok_or("empty surface")?;
            let h = h_for_nodes(&ls, bbox, nodes, 3.0, &uniform);
            counted(nodes, h, &|h| {
                // The holes the default fix filled are filled at every h (by default a finer
                // h allows only smaller holes: the bunny's 12 mm ones fail under h = 2).
                let (f, got) = fixed(&scan, Vec::new(), h, 1.0, Some(report.max_hole))?;
                Ok((
                    Case {
                        name: format!("{file} fixed, h = {got:.2}"),
                        surface: f.surface,
                        electrodes: Vec::new(),
                        h: got,
                        ratio: 1.0,
                        fixed_surface: true,
                        ball: None,
                    },
                    got == h,
                ))
            })
        }
        other => Err(format!("no suite {other:?}: the suites are {}", SUITES.join(", "))),
    }
}

fn row(name: &str, seconds: f64, p: &[[f64; 3]], t: &[[u32; 4]], ls: &LevelSet, electrodes: &[Electrode]) -> Row {
    let (_, _, q) = quality(p, t);
    let faces = boundary_faces(p, t);
    let electrode_area_error = (!electrodes.is_empty()).then(|| {
        let tags = electrode_tags(p, &faces, &electrodes.iter().map(|e| (e.id, e.centre, e.normal, e.radius)).collect::<Vec<_>>());
        electrode_areas(p, &faces, &tags, electrodes).iter().map(|a| a.error_percent.abs()).fold(0.0, f64::max)
    });
    let boundary_distance =
        faces.iter().map(|f| ls.distance([0, 1, 2].map(|k| f.iter().map(|&i| p[i as usize][k]).sum::<f64>() / 3.0)).abs()).fold(0.0, f64::max);
    let used: crate::hash::HashSet<u32> = t.iter().flatten().copied().collect();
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
        electrode_area_error,
    }
}

/// Meshes the case's surface with each mesher; with `pyeit`, pyEIT's DistMesh too (on the
/// ball only), at our node count.
pub fn run(case: &Case, pyeit: bool) -> Result<Vec<Row>, String> {
    if pyeit && case.ball.is_none() {
        return Err(format!("pyEIT meshes only the ball suite (it has no distance to a triangle surface), not {}", case.name));
    }
    let (surface, electrodes) = (&case.surface, &case.electrodes[..]);
    let ls = LevelSet::new(&surface.v, &surface.f).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    let start = Instant::now();
    let params = params(case);
    // As `run` does: a mesh that fails its checks or keeps slivers is tried from the next
    // seeds (timed too).
    // Its outlines drawn first, as `run` does (timed too).
    let tagged = crate::pipeline::draw_outlines(surface, electrodes, &params).map_err(|e| format!("eitmesh: {e}"))?;
    let (drawn, tags) = match &tagged {
        Some(t) => (&t.surface, Some(&t.face_electrode[..])),
        None => (surface, None),
    };
    let vm = mesh_volume_retrying(drawn, tags, electrodes, &params, 3, &|_, _| {}).map_err(|e| format!("eitmesh: {e}"))?;
    rows.push(row("eitmesh", start.elapsed().as_secs_f64(), &vm.mesh.p, &vm.mesh.t, &ls, electrodes));
    if let Some(radius) = case.ball.filter(|_| pyeit) {
        let m = crate::bench::pyeit::mesh_ball(radius, vm.mesh.p.len())?;
        rows.push(row(&format!("pyeit {} distmesh", m.version), m.seconds, &m.p, &m.t, &ls, electrodes));
    }
    #[cfg(feature = "reference")]
    {
        use crate::bridge::{cgal, tetgen};
        // Matched sizes: each peer runs once at a first guess, then again with its size
        // scaled so that its tet count comes close to ours (only the second run is timed).
        let target = vm.mesh.t.len() as f64;
        // First guesses from our mean tet volume (a regular tet of edge a has a³/(6√2)).
        let guess = crate::geometry::orient::signed_volume(&surface.v, &surface.f) / target;
        let edge = (guess * 6.0 * 2f64.sqrt()).cbrt();
        for (name, keep) in [("tetgen -pq1.414a", false), ("tetgen -pYq1.414a", true)] {
            let quality = |v: f64| tetgen::Quality { radius_edge: 1.414, max_volume: Some(v), keep_surface: keep };
            let (_, first) = tetgen::mesh_surface(&surface.v, &surface.f, quality(guess)).map_err(|e| e.to_string())?;
            let max_volume = guess * first.len() as f64 / target;
            let start = Instant::now();
            let (p, t) = tetgen::mesh_surface(&surface.v, &surface.f, quality(max_volume)).map_err(|e| e.to_string())?;
            rows.push(row(name, start.elapsed().as_secs_f64(), &p, &t, &ls, electrodes));
        }
        let (_, first) = cgal::mesh3(&surface.v, &surface.f, cgal::Mesh3Criteria::for_size(edge)).map_err(|e| e.to_string())?;
        let size = edge * (first.len() as f64 / target).cbrt();
        let start = Instant::now();
        let (p, t) = cgal::mesh3(&surface.v, &surface.f, cgal::Mesh3Criteria::for_size(size)).map_err(|e| e.to_string())?;
        // Mesh_3's cells are not all positively oriented in our convention: orient them.
        let t: Vec<[u32; 4]> = t
            .into_iter()
            .map(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                if crate::volume::quality::volume(a, b, c, d) < 0.0 {
                    [x[0], x[2], x[1], x[3]]
                } else {
                    x
                }
            })
            .collect();
        rows.push(row("cgal mesh_3", start.elapsed().as_secs_f64(), &p, &t, &ls, electrodes));
    }
    Ok(rows)
}

/// The rows as a Markdown table, then eitmesh's ratios to each peer.
pub fn table(rows: &[Row]) -> String {
    let mut s = String::from("| mesher | s | nodes | tets | tets/s | RR mean | RR min | dihedral min | dihedral max | tets < 10° | boundary dist | electrode area err % |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        s.push_str(&format!(
            "| {} | {:.2} | {} | {} | {:.0} | {:.3} | {:.3} | {:.1} | {:.1} | {} | {:.3} | {} |\n",
            r.mesher,
            r.seconds,
            r.nodes,
            r.tets,
            r.tets as f64 / r.seconds,
            r.radius_ratio_mean,
            r.radius_ratio_min,
            r.dihedral_min,
            r.dihedral_max,
            r.under_10,
            r.boundary_distance,
            r.electrode_area_error.map_or("-".into(), |e| format!("{e:.1}"))
        ));
    }
    if let Some(ours) = rows.first() {
        for peer in &rows[1..] {
            let per_tet = (ours.seconds / ours.tets as f64) / (peer.seconds / peer.tets as f64);
            // A peer far slower reads better as how many times faster we are.
            let faster = if per_tet < 0.5 { format!(" ({:.0}× faster)", 1.0 / per_tet) } else { String::new() };
            s.push_str(&format!(
                "\neitmesh / {}: time per tet {per_tet:.2}×{faster}, mean radius ratio {:+.3}, min dihedral {:+.1}°",
                peer.mesher,
                ours.radius_ratio_mean - peer.radius_ratio_mean,
                ours.dihedral_min - peer.dihedral_min
            ));
        }
        s.push('\n');
    }
    s
}
