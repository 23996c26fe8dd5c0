//! The volume stage's driver: `mesh_volume` reads as the list of its passes (domain →
//! spring → ODT → slivers → boundary → surface restored → flips → smoothing → tags →
//! checks → report), each one call to a function below or in a sub-stage.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::geometry::level_set::{LevelSet, LevelSetError};
use crate::geometry::orient::signed_volume;
use crate::mesh::Electrode;
use crate::mesh::{bounding_box, SurfaceMesh, TetMesh};
use crate::volume::boundary::faces::{area, boundary_faces, electrode_tags};
use crate::volume::improve::odt::OdtReport;
use crate::volume::improve::slivers::{remove_slivers, SliverReport};
use crate::volume::improve::star_smoothing::SmoothingReport;
use crate::volume::quality::{min_dihedral as min_dihedral_of, quality, QualityReport};
use crate::volume::sizing::Sizing;
use crate::volume::spring::{spring_mesh, SpringError, SpringParams, SpringResult, TetSides};
use crate::volume::validate::{validate, Validation, ValidationError};

use crate::geometry::vec3::P3;

#[derive(Debug, Clone, PartialEq)]
pub struct MeshParams {
    /// Edge length under the electrodes.
    pub h: f64,
    /// Edge length away from them, as a multiple of h.
    pub ratio: f64,
    /// Growth of h per unit length away from the electrodes (`sizing::GRADIENT` by default).
    pub gradient: f64,
    pub spring: SpringParams,
    /// No tet keeps a dihedral angle under this (degrees).
    pub min_dihedral: f64,
    /// The surface's own vertices are the boundary nodes, fixed (for a surface already
    /// remeshed to h(x), as `run` makes it); otherwise boundary nodes are seeded from them
    /// and slide on the surface.
    pub fixed_surface: bool,
    /// ODT smoothing iterations after the spring loop (0: none).
    pub odt_iterations: usize,
}

impl MeshParams {
    pub fn new(h: f64, ratio: f64) -> MeshParams {
        MeshParams {
            h,
            ratio,
            gradient: crate::volume::sizing::GRADIENT,
            spring: SpringParams::default(),
            min_dihedral: 18.0,
            fixed_surface: false,
            odt_iterations: 10,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct ElectrodeArea {
    pub id: u32,
    pub faces: usize,
    pub area: f64,
    pub disc_area: f64,
    pub error_percent: f64,
}

/// Each electrode's area in the mesh: its tagged boundary faces against πr².
pub fn electrode_areas(p: &[P3], faces: &[[u32; 3]], tags: &[i32], electrodes: &[Electrode]) -> Vec<ElectrodeArea> {
    electrodes
        .iter()
        .map(|e| {
            let (n, a) = faces.iter().zip(tags).filter(|(_, &tag)| tag == e.id as i32).fold((0, 0.0), |(n, a), (f, _)| (n + 1, a + area(p, *f)));
            let disc = std::f64::consts::PI * e.radius * e.radius;
            ElectrodeArea { id: e.id, faces: n, area: a, disc_area: disc, error_percent: 100.0 * (a - disc) / disc }
        })
        .collect()
}

/// The goal for each electrode's area in the mesh, off πr² by at most this many %.
pub const AREA_ERROR_GOAL: f64 = 1.0;

/// A warning naming the electrodes whose area is off πr² by more than `limit` %, the worst
/// first (an EIT solver's contact there is off by as much); None if there are none.
pub fn area_warning(areas: &[ElectrodeArea], limit: f64) -> Option<String> {
    let mut off: Vec<&ElectrodeArea> = areas.iter().filter(|a| a.error_percent.abs() > limit).collect();
    off.sort_by(|a, b| b.error_percent.abs().total_cmp(&a.error_percent.abs()).then(a.id.cmp(&b.id)));
    let names: Vec<String> = off.iter().map(|a| format!("{} ({:+.2} %)", a.id, a.error_percent)).collect();
    let (noun, verb) = if off.len() == 1 { ("electrode", "has") } else { ("electrodes", "have") };
    (!off.is_empty()).then(|| {
        format!(
            "{noun} {} {verb} an area in the mesh more than {limit} % off πr²: see report.json's electrodes (a smaller --h follows the outlines closer)",
            names.join(", ")
        )
    })
}

/// What `report.json` says about a volume mesh.
#[derive(Debug, Clone, Serialize)]
pub struct MeshReport {
    pub nodes: usize,
    pub tets: usize,
    pub boundary_faces: usize,
    /// The sizes asked for: h under the electrodes, ratio·h away from them, the growth of h
    /// per unit length, and whether the surface's own vertices were the boundary.
    pub h: f64,
    pub ratio: f64,
    pub gradient: f64,
    pub fixed_surface: bool,
    pub first: QualityReport,
    pub quality: QualityReport,
    pub odt: Option<OdtReport>,
    pub smoothing: SmoothingReport,
    pub slivers: SliverReport,
    /// The random seed of the spring's first nodes (the next ones are tried when a mesh
    /// fails its checks or keeps tets under the floor angle).
    pub seed: u64,
    pub iterations: usize,
    pub retriangulations: usize,
    pub distance_queries: usize,
    pub electrodes: Vec<ElectrodeArea>,
    /// Mean boundary edge length under the electrodes and elsewhere (where the electrodes'
    /// sizing alone reaches ratio·h), and their ratio; none where there are no such edges.
    pub edge_under_electrodes: Option<f64>,
    pub edge_elsewhere: Option<f64>,
    pub size_ratio: Option<f64>,
    pub validation: Validation,
    pub seconds: Vec<(String, f64)>,
}

#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error(transparent)]
    LevelSet(#[from] LevelSetError),
    #[error(transparent)]
    Spring(#[from] SpringError),
    #[error(transparent)]
    Invalid(#[from] ValidationError),
    #[error("invalid mesh parameters: {0}")]
    Params(String),
    #[error("h = {h} gives at least {nodes:.1e} nodes (about {gib:.0} GiB at {BYTES_PER_TET} bytes a tet, with the sizes' table), more than this machine's {total_gib:.0} GiB: give a larger --h (lengths are in the surface's units); nothing was written")]
    TooLarge { h: f64, nodes: f64, gib: f64, total_gib: f64 },
    #[error("electrode {id}'s centre lies {distance:.3} from the surface, more than its radius ({radius}): the electrodes are not on this surface (another scan's, or in other units?); nothing was written")]
    ElectrodeOff { id: u32, distance: f64, radius: f64 },
    #[error("the spring mesher did not settle: after {iterations} iterations {:.0} % of its {tets} tets are flat (radius ratio under {UNSETTLED_RADIUS_RATIO}); nothing was written. Check that the surface is closed and smooth at this h (try a larger --h), and report the input if it is", 100.0 * share)]
    Unsettled { share: f64, tets: usize, iterations: usize },
}

/// Radius ratio under which a tet of the spring's output counts as flat.
const UNSETTLED_RADIUS_RATIO: f64 = 0.1;
/// Share of flat tets past which the spring counts as come apart. A settled one leaves
/// 0.15-0.18 % (phantom seeds 1-3), 0.13 % (the phantom at the paper's size), 0.08 %
/// (NNscalp fixed, with `--fixed-surface`).
const UNSETTLED_SHARE: f64 = 0.1;

/// A checked volume mesh, with per-tet quality for the output files.
#[derive(Debug, Clone)]
pub struct VolumeMesh {
    pub mesh: TetMesh,
    pub radius_ratio: Vec<f64>,
    pub min_dihedral: Vec<f64>,
    /// The first triangulation's radius ratios (for the before/after histogram).
    pub first_radius_ratio: Vec<f64>,
    pub report: MeshReport,
}

/// Removes flat tets lying on the boundary between surface nodes (`surface_node`).
/// With two boundary faces, the tet's other two faces take their place when the edge they
/// share is not on the boundary yet. With one boundary face over a surface node that the
/// boundary skips (the tet lies in the surface), the node's three faces take its place.
/// Either way only if the faces that come to the boundary lie within `tolerance(x)` of the
/// surface.
fn peel_flat_boundary_tets(
    level_set: &LevelSet,
    p: &[P3],
    t: &mut Vec<[u32; 4]>,
    surface_node: &[bool],
    min_dihedral: f64,
    tolerance: &dyn Fn(P3) -> f64,
) -> usize {
    let mut total = 0;
    use crate::volume::incidence::{groups, keyed, run_of};
    for _ in 0..10 {
        // Each face's tets, in a sorted list; the boundary's edges and nodes. Only faces
        // with a surface node: the faces looked up below have three, the boundary edges
        // two and the boundary nodes one.
        let faces = keyed(t, |x| crate::volume::tets::sorted_faces(x).into_iter().filter(|f| f.iter().any(|&i| surface_node[i as usize])));
        let once = |f: &[u32; 3]| run_of(&faces, f).len() == 1;
        let mut boundary_edges: crate::hash::HashSet<[u32; 2]> = crate::hash::HashSet::default();
        let mut boundary_nodes: crate::hash::HashSet<u32> = crate::hash::HashSet::default();
        for f in groups(&faces).filter(|g| g.len() == 1).map(|g| g[0].0) {
            for (a, b) in [(0, 1), (1, 2), (0, 2)] {
                boundary_edges.insert([f[a].min(f[b]), f[a].max(f[b])]);
            }
            boundary_nodes.extend(f.iter().copied());
        }
        let mut gone = vec![false; t.len()];
        // Edges and nodes whose surroundings changed this round: one change at a time there.
        let mut changed: crate::hash::HashSet<[u32; 2]> = crate::hash::HashSet::default();
        let mut touched: crate::hash::HashSet<u32> = crate::hash::HashSet::default();
        for (j, tet) in t.iter().enumerate() {
            if tet.iter().any(|&i| !surface_node[i as usize]) || tet.iter().any(|i| touched.contains(i)) {
                continue;
            }
            // Faces opposite vertex k; which are on the boundary.
            let faces: Vec<usize> = (0..4)
                .filter(|&k| {
                    let mut f: Vec<u32> = (0..4).filter(|&x| x != k).map(|x| tet[x]).collect();
                    f.sort_unstable();
                    once(&[f[0], f[1], f[2]])
                })
                .collect();
            if faces.is_empty() || faces.len() > 2 || min_dihedral_of(p, *tet) >= min_dihedral {
                continue;
            }
            if faces.len() == 2 {
                // The boundary faces are opposite vertices k1, k2: the new boundary edge is k1-k2.
                let e = [tet[faces[0]].min(tet[faces[1]]), tet[faces[0]].max(tet[faces[1]])];
                if boundary_edges.contains(&e) || changed.contains(&e) {
                    continue;
                }
                let other: Vec<u32> = (0..4).filter(|k| !faces.contains(k)).map(|k| tet[k]).collect();
                let e_old = [other[0].min(other[1]), other[0].max(other[1])];
                if changed.contains(&e_old) {
                    continue;
                }
                changed.insert(e);
                changed.insert(e_old);
            } else {
                // The node opposite the boundary face must not be on the boundary already.
                let node = tet[faces[0]];
                if boundary_nodes.contains(&node) {
                    continue;
                }
            }
            // The faces that become boundary must lie on the surface.
            let on_surface = (0..4).filter(|k| !faces.contains(k)).all(|k| {
                let f: Vec<P3> = (0..4).filter(|&x| x != k).map(|x| p[tet[x] as usize]).collect();
                let c = [0, 1, 2].map(|m| (f[0][m] + f[1][m] + f[2][m]) / 3.0);
                level_set.distance(c).abs() <= tolerance(c)
            });
            if !on_surface {
                continue;
            }
            touched.extend(tet.iter().copied());
            gone[j] = true;
        }
        let n = gone.iter().filter(|g| **g).count();
        if n == 0 {
            break;
        }
        total += n;
        crate::volume::tets::retain_unless(t, &gone);
    }
    total
}

/// A flat tet on the boundary whose two boundary faces are the surface's own triangles
/// (`own`) and whose two inner faces are not: where both inner faces carry tets with one
/// apex q and their shared edge has only these three tets round it, a 3-2 flip puts q on
/// the two own triangles instead, and the flat tet is gone. Returns the flips made.
fn flip_flat_boundary_tets(p: &[P3], t: &mut Vec<[u32; 4]>, own: &crate::hash::HashSet<[u32; 3]>, min_dihedral: f64) -> usize {
    use crate::volume::incidence::Stars;
    let faces_of = crate::volume::tets::sorted_faces;
    // Each node's tets, and so each face's (a sorted list of all 1.2M faces took 50 ms at
    // the paper's size for the thousand flat tets looked at; hash maps of lists, 42 MB).
    let stars = Stars::new(p.len(), t);
    let users = |f: &[u32; 3]| -> Vec<usize> { stars.holding(t, f).collect() };
    let min_angle = |x: [u32; 4]| min_dihedral_of(p, x);
    // The tets under the floor, found in parallel (at the paper's size about 1,000 of 300,000).
    let flat: Vec<usize> = (0..t.len()).into_par_iter().filter(|&j| !(min_angle(t[j]) >= min_dihedral)).collect();
    let mut gone = vec![false; t.len()];
    let mut added = Vec::new();
    for j in flat {
        let x = t[j];
        if gone[j] {
            continue;
        }
        let faces = faces_of(&x);
        let outer: Vec<usize> = (0..4).filter(|&k| users(&faces[k]).len() == 1).collect();
        if outer.len() != 2 || !outer.iter().all(|&k| own.contains(&faces[k])) {
            continue;
        }
        let inner: Vec<usize> = (0..4).filter(|k| !outer.contains(k)).collect();
        if inner.iter().any(|&k| own.contains(&faces[k])) {
            continue;
        }
        // The inner faces are opposite vertices inner[0], inner[1]; they share the edge of
        // the other two (the outer faces' vertices opposite are x[outer]).
        let nb: Vec<usize> = inner.iter().filter_map(|&k| users(&faces[k]).into_iter().find(|&o| o != j)).collect();
        if nb.len() != 2 || nb.iter().any(|&o| gone[o]) {
            continue;
        }
        let apex = |o: usize, f: [u32; 3]| t[o].into_iter().find(|v| !f.contains(v));
        let (Some(q1), Some(q2)) = (apex(nb[0], faces[inner[0]]), apex(nb[1], faces[inner[1]])) else { continue };
        let shared = [x[outer[0]].min(x[outer[1]]), x[outer[0]].max(x[outer[1]])];
        if q1 != q2 || stars.holding(t, &shared).count() != 3 {
            continue;
        }
        let made: Vec<[u32; 4]> = outer
            .iter()
            .map(|&k| {
                let f = faces[k];
                crate::volume::quality::positively(p, [f[0], f[1], f[2], q1])
            })
            .collect();
        let flat = {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            crate::volume::quality::volume(a, b, c, d)
        };
        let positive = crate::volume::quality::fills_the_same(p, &[x, t[nb[0]], t[nb[1]]], &made, flat);
        let worst_before = nb.iter().map(|&o| min_angle(t[o])).fold(min_angle(x), f64::min);
        if !positive || made.iter().map(|y| min_angle(*y)).fold(180.0, f64::min) <= worst_before {
            continue;
        }
        gone[j] = true;
        nb.iter().for_each(|&o| gone[o] = true);
        added.extend(made);
    }
    let n = added.len() / 2;
    crate::volume::tets::retain_unless(t, &gone);
    t.extend(added);
    n
}

/// Each node's depth inside (at least 0) from where `asked` last found it: the same if the
/// node has not moved, a lower bound if it is still deeper than h(x) by the 1-Lipschitz
/// bound, else asked again (of a surface within its last depth and its move since, where
/// the bound is from an answer rather than 0 for outside). A depth of h(x) already proves
/// the node's tets inside (their centroids are nearer it than that) without a query: at the
/// paper's size ODT then asks 120k times instead of 205k (2 h(x)), with the same tets; at
/// 0.8 h(x) the boundary stage's queries start to grow.
fn known_depths(level_set: &LevelSet, sizing: &Sizing, asked: &[(P3, f64)], p: &[P3]) -> Vec<f64> {
    p.par_iter()
        .enumerate()
        .map(|(i, &x)| {
            let moved = asked.get(i).map(|&(then, _)| crate::geometry::vec3::norm(crate::geometry::vec3::sub(x, then)));
            match (asked.get(i), moved) {
                (Some(&(then, d)), _) if then == x => d,
                (Some(&(_, d)), Some(m)) if d - m > sizing.at(x) => d - m,
                (Some(&(_, d)), Some(m)) if d > 0.0 => (-level_set.distance_within(x, d + m)).max(0.0),
                _ => (-level_set.distance(x)).max(0.0),
            }
        })
        .collect()
}

/// Rounds of sliver perturbation, each followed by a triangulation; the later rounds move
/// few nodes and the smoothing's lifts see to them (`eitmesh run` on phantom seeds 1-10).
const SLIVER_ROUNDS: usize = 2;

/// The least dihedral angle a boundary flip may leave to bring back an electrode's outline
/// edge (other flips keep to `MeshParams::min_dihedral`).
const OUTLINE_MIN_DIHEDRAL: f64 = 8.0;

/// Tets under this radius ratio at the end have their nodes moved to raise their star's
/// least (caps and needles): a higher bound lowers the mean (`run` on phantom seeds 1-13).
const CAP_UNDER: f64 = 0.4;

/// The process's peak resident memory as the kernel reports it (Linux), for the log.
fn peak_memory() -> Option<String> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line["VmHWM:".len()..].trim().to_string())
}

/// How each node may move in the star smoothing. A fixed surface's nodes slide on it but
/// for those that keep a line (`keep_line`: the electrode outlines and the creases); a
/// surface not fixed keeps its fixed nodes (contours, creases) and slides the rest of its
/// boundary nodes (`on_surface`); the other nodes are inside.
fn smoothing_mobility(
    p: &[P3],
    t: &[[u32; 4]],
    fixed: usize,
    fixed_surface: bool,
    keep_line: &[u32],
    on_surface: &[bool],
) -> Vec<crate::volume::improve::star_smoothing::Mobility> {
    use crate::volume::improve::star_smoothing::Mobility;
    let mut keeps = vec![false; p.len()];
    keep_line.iter().for_each(|&i| keeps[i as usize] = true);
    let mut mobility: Vec<Mobility> =
        (0..p.len()).map(|i| if i < fixed && (keeps[i] || !fixed_surface) { Mobility::Fixed } else { Mobility::Inside }).collect();
    for f in boundary_faces(p, t) {
        for &k in &f {
            let k = k as usize;
            if mobility[k] == Mobility::Inside {
                mobility[k] = if (k < fixed && fixed_surface) || on_surface[k] { Mobility::OnSurface } else { Mobility::Fixed };
            }
        }
    }
    mobility
}

/// The size the volume wants next to a fixed surface's vertex, as a share of the mean length
/// of the vertex's edges. At 1 the spring left the first nodes inside too far from the
/// surface (the tets on the surface's triangles 8 % longer to their apex than round their
/// base, radius ratio 0.83 on phantom seed 1); of 0.6-1.05, 0.7-0.8 gave the best mean.
const OWN_SIZE: f64 = 0.8;

/// Each surface vertex with the mean length of its edges, where that is under the
/// largest size (the rest of the surface asks for nothing).
fn surface_edge_sizes(surface: &SurfaceMesh) -> Vec<(P3, f64, f64)> {
    let mut sum = vec![(0.0, 0usize); surface.v.len()];
    for t in &surface.f {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let l = crate::geometry::vec3::norm(crate::geometry::vec3::sub(surface.v[a], surface.v[b]));
            for i in [a, b] {
                sum[i].0 += l;
                sum[i].1 += 1;
            }
        }
    }
    surface.v.iter().zip(sum).filter(|(_, (_, n))| *n > 0).map(|(x, (s, n))| (*x, 0.0, s / n as f64)).collect()
}

/// Points bucketed on a grid, for "is x farther than r from all of them".
struct PointGrid {
    r: f64,
    cells: crate::hash::HashMap<[i64; 3], Vec<P3>>,
}

impl PointGrid {
    fn new(points: &[P3], r: f64) -> PointGrid {
        let mut cells: crate::hash::HashMap<[i64; 3], Vec<P3>> = crate::hash::HashMap::default();
        for p in points {
            cells.entry(p.map(|x| (x / r).floor() as i64)).or_default().push(*p);
        }
        PointGrid { r, cells }
    }

    fn clear(&self, x: P3) -> bool {
        let c = x.map(|v| (v / self.r).floor() as i64);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.cells.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                        if list.iter().any(|q| (0..3).map(|k| (q[k] - x[k]).powi(2)).sum::<f64>() < self.r * self.r) {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }
}

/// `mesh_volume`, and a mesh that fails its checks, or keeps tets under the floor angle,
/// tried again from the next random seeds, up to `retries` times (the same sequence each
/// time, so the same input still gives the same mesh). Of meshes that all keep such tets,
/// the one with the largest least angle is given. (The sliver stages leave a few on about
/// one input in 40: phantom seed 5 at h = 2.1 kept three, the least 13.9°, by the base's rim.)
pub fn mesh_volume_retrying(
    surface: &SurfaceMesh,
    face_electrode: Option<&[u32]>,
    electrodes: &[Electrode],
    params: &MeshParams,
    retries: u64,
    progress: &(dyn Fn(&str, usize) + Sync),
) -> Result<VolumeMesh, MeshError> {
    let mut attempt = 0;
    let mut best: Option<VolumeMesh> = None;
    let least = |vm: &VolumeMesh| vm.report.quality.dihedral_min;
    loop {
        let seeded = MeshParams { spring: SpringParams { seed: params.spring.seed + attempt, ..params.spring.clone() }, ..params.clone() };
        match mesh_volume(surface, face_electrode, electrodes, &seeded, progress) {
            Err(MeshError::Invalid(e)) if attempt < retries => {
                log::warn!("mesh with seed {} failed its checks ({e}); trying seed {}", seeded.spring.seed, seeded.spring.seed + 1);
            }
            Ok(vm) if least(&vm) < params.min_dihedral && attempt < retries => {
                let under = vm.min_dihedral.iter().filter(|d| **d < params.min_dihedral).count();
                log::info!(
                    "mesh with seed {} keeps {under} tets under {}° (least {:.1}°); trying seed {}",
                    seeded.spring.seed,
                    params.min_dihedral,
                    least(&vm),
                    seeded.spring.seed + 1
                );
                if best.as_ref().is_none_or(|b| least(&vm) > least(b)) {
                    best = Some(vm);
                }
            }
            Ok(vm) => return Ok(best.filter(|b| least(b) > least(&vm)).unwrap_or(vm)),
            Err(e) => return best.ok_or(e),
        }
        attempt += 1;
    }
}

/// Meshes the inside of the closed `surface`, finer under `electrodes`. `face_electrode`
/// gives the electrode under each of the surface's triangles where their outlines are drawn
/// into it (`outlines::draw_outlines`, for a fixed surface): the mesh's boundary faces take
/// those tags. Without it a boundary face is an electrode's if its centroid lies within the
/// electrode's radius of the centre.
pub fn mesh_volume(
    surface: &SurfaceMesh,
    face_electrode: Option<&[u32]>,
    electrodes: &[Electrode],
    params: &MeshParams,
    progress: &(dyn Fn(&str, usize) + Sync),
) -> Result<VolumeMesh, MeshError> {
    let mut laps = Laps::start();
    let Domain { level_set, bbox, creases, sizing, fixed } = domain(surface, face_electrode, electrodes, params)?;
    let surface_volume = signed_volume(&surface.v, &surface.f).abs();
    laps.lap("level set");
    let mut spring = settled_spring(surface, &level_set, bbox, &sizing, &fixed, params, progress)?;
    laps.lap("spring");
    let sides = std::mem::take(&mut spring.sides);
    let (mut p, mut t, mut on_surface, mut tracker) = without_resting_nodes(&spring, sides, &level_set, &sizing, params)?;
    let odt = odt_pass(&level_set, &sizing, &mut p, &mut t, &on_surface, spring.fixed, &mut tracker, params)?;
    if odt.is_some() {
        laps.lap("odt");
    }
    let slivers = sliver_pass(&level_set, &sizing, &mut p, &mut t, &on_surface, spring.fixed, &mut tracker, params);
    laps.lap("slivers");
    repair_boundary(&level_set, &sizing, tracker, &mut p, &mut t, spring.fixed, params)?;
    let outline = outline_edges(surface, face_electrode, params);
    restore_surface(&level_set, &sizing, surface, &outline, &mut p, &mut t, &mut on_surface, params);
    improve(&p, &mut t, spring.fixed, params);
    laps.lap("boundary and flips");
    let smoothing = smooth(&level_set, &sizing, &creases, &outline, &mut p, &mut t, &on_surface, spring.fixed, params);
    laps.lap("smoothing");
    log_slivers_left(&p, &t, spring.fixed, params);
    let mesh = compact_and_tag(&p, &t, surface, face_electrode, electrodes)?;
    let (rr, dmin, q) = quality(&mesh.p, &mesh.t);
    let (first_rr, _, q0) = quality(&spring.first.0, &spring.first.1);
    let expected: Vec<u32> = electrodes.iter().map(|e| e.id).collect();
    let (validation, valid) = validate(&mesh, &level_set, surface_volume, &expected, &|x| sizing.at(x));
    laps.lap("checks");
    valid?;
    let report = mesh_report(&mesh, electrodes, params, &spring, q0, q, odt, smoothing, slivers, validation, laps.seconds);
    Ok(VolumeMesh { mesh, radius_ratio: rr, min_dihedral: dmin, first_radius_ratio: first_rr, report })
}

/// Each stage's seconds, logged as it ends; what the stage freed goes back to the system
/// (a stage's garbage sits in the arenas of the threads that made it, where the next stage
/// may not reuse it).
struct Laps {
    seconds: Vec<(String, f64)>,
    clock: Instant,
}

impl Laps {
    fn start() -> Laps {
        Laps { seconds: Vec::new(), clock: Instant::now() }
    }

    fn lap(&mut self, name: &str) {
        log::info!("volume: {name} done ({:.2} s)", self.clock.elapsed().as_secs_f64());
        if let Some(peak) = log::log_enabled!(log::Level::Debug).then(peak_memory).flatten() {
            log::debug!("volume: peak memory so far {peak}");
        }
        self.seconds.push((name.to_string(), self.clock.elapsed().as_secs_f64()));
        crate::memory::give_back_freed();
        self.clock = Instant::now();
    }
}

/// The spring on the domain; one that came apart is refused.
fn settled_spring(
    surface: &SurfaceMesh,
    level_set: &LevelSet,
    bbox: (P3, P3),
    sizing: &Sizing,
    fixed: &[P3],
    params: &MeshParams,
    progress: &(dyn Fn(&str, usize) + Sync),
) -> Result<SpringResult, MeshError> {
    // A surface not fixed seeds the boundary nodes from its vertices.
    let seeds: &[P3] = if params.fixed_surface { &[] } else { &surface.v };
    let spring = spring_mesh(level_set, bbox, sizing, fixed, seeds, &spring_params(params), &|i| progress("spring", i))?;
    // A spring that came apart leaves mostly flat tets, and the later stages' work grows
    // with their number (a collapsed ball kept the sliver removal busy for over 17 minutes):
    // refused here, with what was measured.
    let flat = {
        spring
            .t
            .par_iter()
            .filter(|x| {
                let [a, b, c, d] = x.map(|i| spring.p[i as usize]);
                crate::volume::quality::radius_ratio(a, b, c, d) < UNSETTLED_RADIUS_RATIO
            })
            .count()
    };
    let flat_share = flat as f64 / spring.t.len().max(1) as f64;
    log::debug!("volume: {flat} of the spring's {} tets ({:.2} %) have a radius ratio under {UNSETTLED_RADIUS_RATIO}", spring.t.len(), 100.0 * flat_share);
    if flat_share > UNSETTLED_SHARE {
        return Err(MeshError::Unsettled { share: flat_share, tets: spring.t.len(), iterations: spring.iterations });
    }
    Ok(spring)
}

/// The spring's parameters for `params`. A fixed surface is the level set's own surface: a
/// tet of its nodes whose centroid is outside (a flat one over a concave fold) is outside,
/// with no noise to allow for (on the phantom this alone takes the tets under 18° from about
/// 1,000 to about 300).
fn spring_params(params: &MeshParams) -> SpringParams {
    let keep_outside = if params.fixed_surface { 0.0 } else { params.spring.keep_outside };
    SpringParams { boundary_fixed: params.fixed_surface, keep_outside, ..params.spring.clone() }
}

/// The last triangulation and each node's depth where it was last asked, so that ODT and
/// the sliver rounds repair the triangulation instead of building it anew, and ask the
/// level set only where a node moved near the surface.
struct Tracker {
    sides: TetSides,
    asked: Vec<(P3, f64)>,
    keep: f64,
}

impl Tracker {
    /// The domain's tets of the moved nodes `pp`, and which nodes are on their boundary.
    fn retriangulate(
        &mut self,
        level_set: &LevelSet,
        sizing: &Sizing,
        pp: &[P3],
    ) -> Result<(Vec<[u32; 4]>, Option<Vec<bool>>), crate::volume::spring::SpringError> {
        let depth = known_depths(level_set, sizing, &self.asked, pp);
        self.asked = pp.iter().copied().zip(depth.iter().copied()).collect();
        let t = self.sides.inside_tets(level_set, pp, &depth, self.keep)?;
        Ok((t, self.sides.boundary_nodes(pp.len())))
    }
}

/// The spring's nodes, tets and surface marks, less (on a fixed surface) the free nodes
/// that came to rest against the boundary; and the tracker of its triangulation.
#[allow(clippy::type_complexity)]
fn without_resting_nodes(
    spring: &SpringResult,
    mut sides: TetSides,
    level_set: &LevelSet,
    sizing: &Sizing,
    params: &MeshParams,
) -> Result<(Vec<P3>, Vec<[u32; 4]>, Vec<bool>, Tracker), MeshError> {
    let spring_params = spring_params(params);
    let mut p = spring.p.clone();
    let mut t = spring.t.clone();
    let mut on_surface = spring.on_surface.clone();
    // The domain's tets of moved nodes, for ODT and the sliver rounds: the spring's last
    // triangulation repaired, and the tets' sides remembered.
    // Each node's depth where it was last asked (or a lower bound of it): a node that has
    // not moved keeps it, and one still deeper than h(x) by the 1-Lipschitz bound needs no
    // exact value. The spring's bounds to begin with (on the ball at 100k nodes, asking
    // every node again took half of ODT's 1.5 s); a fixed surface's free nodes are asked
    // below where the bound is not enough.
    let asked: Vec<(P3, f64)>;
    if params.fixed_surface {
        // Free nodes that came to rest against the fixed boundary (within a third of h of
        // it: in the plane of a flat cap, no spring pushes them inward) make slivers with
        // it; they go.
        // Each free node's depth inside (at least), which also spares the cut most of its queries.
        // (Asked only where the spring's lower bound does not already say it is deeper.)
        let near = |x: P3| 0.35 * sizing.at(x);
        let mut depth: Vec<f64> = p
            .par_iter()
            .zip(&spring.depth)
            .enumerate()
            .map(|(i, (&x, &bound))| {
                if i < spring.fixed {
                    0.0
                } else if bound > near(x) {
                    bound
                } else {
                    (-level_set.distance(x)).max(0.0)
                }
            })
            .collect();
        let keep: Vec<bool> = p.par_iter().zip(&depth).enumerate().map(|(i, (&x, &d))| i < spring.fixed || d > near(x)).collect();
        let dropped = keep.iter().filter(|k| !**k).count();
        if dropped > 0 {
            let gone: Vec<bool> = keep.iter().map(|k| !k).collect();
            sides.renumber(&gone);
            crate::volume::tets::retain_unless(&mut p, &gone);
            crate::volume::tets::retain_unless(&mut on_surface, &gone);
            crate::volume::tets::retain_unless(&mut depth, &gone);
            t = sides.inside_tets(level_set, &p, &depth, -spring_params.keep_outside * params.h)?;
            log::info!("volume: {dropped} free nodes resting against the boundary removed");
        }
        // The depths are ODT's first (the fixed nodes lie on the surface).
        asked = p.iter().copied().zip(depth).collect();
    } else {
        asked = p.iter().copied().zip(spring.depth.iter().copied()).collect();
    }
    Ok((p, t, on_surface, Tracker { sides, asked, keep: -spring_params.keep_outside * params.h }))
}

/// ODT smoothing, which takes the spring's equilibrium on (on the phantom it raises the mean
/// radius ratio from 0.836 to 0.861, most of it in the interior and where h grows).
#[allow(clippy::too_many_arguments)]
fn odt_pass(
    level_set: &LevelSet,
    sizing: &Sizing,
    p: &mut Vec<P3>,
    t: &mut Vec<[u32; 4]>,
    on_surface: &[bool],
    fixed: usize,
    tracker: &mut Tracker,
    params: &MeshParams,
) -> Result<Option<OdtReport>, MeshError> {
    if params.odt_iterations == 0 {
        return Ok(None);
    }
    // The tets are the last `inside_tets`' (the spring's cut, or the one after the drop),
    // and the depths known so far ODT's to begin with.
    let on_boundary_now = tracker.sides.boundary_nodes(p.len());
    let depth_now: Vec<f64> = tracker.asked.iter().map(|a| a.1).collect();
    let frozen: Vec<bool> = (0..p.len()).map(|i| i < fixed || on_surface[i]).collect();
    let mut retriangulate = |pp: &[P3]| tracker.retriangulate(level_set, sizing, pp);
    let r = crate::volume::improve::odt::odt_smooth(level_set, sizing, p, t, &frozen, params.odt_iterations, on_boundary_now, depth_now, &mut retriangulate)?;
    Ok(Some(r))
}

/// Rounds of sliver perturbation, each judged on the nodes' new Delaunay stars.
#[allow(clippy::too_many_arguments)]
fn sliver_pass(
    level_set: &LevelSet,
    sizing: &Sizing,
    p: &mut Vec<P3>,
    t: &mut Vec<[u32; 4]>,
    on_surface: &[bool],
    fixed: usize,
    tracker: &mut Tracker,
    params: &MeshParams,
) -> SliverReport {
    let frozen: Vec<bool> = (0..p.len()).map(|i| i < fixed).collect();
    remove_slivers(level_set, sizing, p, t, &frozen, on_surface, params.min_dihedral, SLIVER_ROUNDS, params.spring.seed, &mut |pp| {
        tracker.retriangulate(level_set, sizing, pp).map(|r| r.0).unwrap_or_default()
    })
}

/// The kept tets' boundary made a manifold close to the surface: repaired, the flat
/// bridges over thin parts carved away, its nodes snapped onto the surface. The tracker's
/// triangulation is not needed past here.
fn repair_boundary(
    level_set: &LevelSet,
    sizing: &Sizing,
    mut tracker: Tracker,
    p: &mut Vec<P3>,
    t: &mut Vec<[u32; 4]>,
    fixed: usize,
    params: &MeshParams,
) -> Result<(), MeshError> {
    let (all, neighbours) = tracker.sides.delaunay_tets(p)?;
    // The nodes' depths as the last triangulation found them (`manifold_inside` wants only
    // lower bounds).
    let depth = known_depths(level_set, sizing, &tracker.asked, p);
    // The triangulation is not needed past here: its memory goes.
    drop(tracker);
    let (repaired, changed) =
        crate::volume::boundary::manifold::manifold_inside(&level_set, &p, &all, &neighbours, &depth, spring_params(params).keep_outside * params.h, 20);
    if changed > 0 {
        log::info!("boundary repair: {changed} tets changed side");
        *t = repaired;
    }
    // Flat tets bridging over the surface (at a thin part such as the nipple) go, then the
    // boundary is made manifold again. With a fixed surface, only tets of its own vertices:
    // one with a free node put it in the boundary (phantom at 190k nodes: 0.31 under the
    // surface, where no snap could take it; the checks failed, and the mesh was made again
    // from the next seed).
    for _ in 0..4 {
        if crate::volume::boundary::manifold::carve_bridges(&level_set, &p, t, 0.08 * params.h, &|i| params.fixed_surface && i as usize >= fixed) == 0 {
            break;
        }
        let sorted = |x: &[u32; 4]| {
            let mut y = *x;
            y.sort_unstable();
            y
        };
        let mut kept: Vec<[u32; 4]> = t.iter().map(sorted).collect();
        rayon::slice::ParallelSliceMut::par_sort_unstable(&mut kept[..]);
        let (repaired, _) =
            crate::volume::boundary::manifold::manifold_inside(&level_set, &p, &all, &neighbours, &depth, spring_params(params).keep_outside * params.h, 20);
        // Keep the carving: a repaired tet comes back only if it was kept before.
        *t = repaired.into_iter().filter(|x| kept.binary_search(&sorted(x)).is_ok()).collect();
    }
    let snapped = crate::volume::boundary::manifold::snap_boundary(&level_set, p, &t, fixed, 0.02 * params.h);
    if snapped > 0 {
        log::info!("boundary: {snapped} nodes moved onto the surface");
    }
    Ok(())
}

/// The electrode outlines' edges in the surface (smaller vertex first, with the electrode
/// each bounds), on a fixed surface with its outlines drawn.
fn outline_edges(surface: &SurfaceMesh, face_electrode: Option<&[u32]>, params: &MeshParams) -> crate::hash::HashMap<[u32; 2], u32> {
    // An electrode's outline edge is worth a tet down to 8° (phantom seed 10 needed 9.4°,
    // and the later stages lifted it past 18°): without it a triangle's area (about 0.5 %
    // of an electrode's) crosses the outline.
    match (face_electrode, params.fixed_surface) {
        (Some(tags), true) => crate::geometry::topology::outline_edges(&surface.f, tags),
        _ => Default::default(),
    }
}

/// On a fixed surface, the mesh's boundary brought back to the surface's own triangles:
/// flat tets on them flipped away or peeled off, other diagonals flipped back.
#[allow(clippy::too_many_arguments)]
fn restore_surface(
    level_set: &LevelSet,
    sizing: &Sizing,
    surface: &SurfaceMesh,
    outline: &crate::hash::HashMap<[u32; 2], u32>,
    p: &mut Vec<P3>,
    t: &mut Vec<[u32; 4]>,
    on_surface: &mut Vec<bool>,
    params: &MeshParams,
) {
    // Nodes the sliver removal added are inside.
    on_surface.resize(p.len(), false);
    // A fixed surface's own triangles (its vertices are the first nodes, in order). Flat
    // tets lying on them are flipped away first; peeling the rest would trade the surface's
    // triangles for the other diagonal's (on the phantom, half the faces that were not the
    // surface's near the electrodes, and most of their area error).
    let own_triangles: Option<crate::hash::HashSet<[u32; 3]>> = params.fixed_surface.then(|| {
        surface
            .f
            .iter()
            .map(|f| {
                let mut s = *f;
                s.sort_unstable();
                s
            })
            .collect()
    });
    if let Some(own) = &own_triangles {
        let flipped = flip_flat_boundary_tets(&p, t, own, params.min_dihedral);
        if flipped > 0 {
            log::info!("boundary: {flipped} flat tets on the surface's own triangles flipped away (3-2)");
        }
    }
    let peeled = peel_flat_boundary_tets(&level_set, &p, t, &on_surface, params.min_dihedral, &|x| 0.05 * sizing.at(x));
    if peeled > 0 {
        log::info!("boundary: {peeled} flat tets between surface nodes peeled off");
    }
    // An edge still with other than two boundary faces round it: the shallowest tet there goes.
    let trimmed = crate::volume::boundary::manifold::trim_bad_edges(&level_set, &p, t, 10);
    if trimmed > 0 {
        log::info!("boundary: {trimmed} tets at non-manifold edges removed");
    }
    // Where the boundary holds the other diagonal of two of the surface's triangles, a flip
    // brings them back.
    if params.fixed_surface {
        let floor = |e: [u32; 2]| if outline.contains_key(&e) { OUTLINE_MIN_DIHEDRAL } else { params.min_dihedral };
        let flipped = crate::volume::boundary::boundary_flip::restore_own_triangles(&p, t, &surface.f, &floor, 4);
        if flipped > 0 {
            log::info!("boundary: {flipped} pairs of the surface's own triangles restored (2-2 and 3-4 flips)");
        }
        // Flat tets on two of the surface's own triangles that no 3-2 flip removed (the
        // restored outline edges make some): a node in the ring round their inner edge.
        let inserted = crate::volume::improve::flat_tet_insertion::insert_at_flat_tets(p, t, params.min_dihedral);
        if inserted > 0 {
            on_surface.resize(p.len(), false);
            log::info!("boundary: {inserted} flat tets on the surface replaced by a node in the ring round their inner edge");
        }
    }
}

/// Flips, edge removal and node collapse where they raise the worst tet.
fn improve(p: &[P3], t: &mut Vec<[u32; 4]>, fixed: usize, params: &MeshParams) {
    let flips = crate::volume::improve::quality_flips::improve_by_flips(&p, t, 1e-3, 5);
    let removed = crate::volume::improve::edge_removal::remove_edges(&p, t, 1e-3, 3);
    // A node wedged against the boundary (a cap over a boundary triangle: radius ratio 0.09
    // on phantom seed 8) goes into a neighbour; the smoothing then mends round it.
    let collapsed = crate::volume::improve::vertex_collapse::collapse_vertices(&p, t, fixed, params.min_dihedral, 1e-3, 3);
    log::info!(
        "volume: {} 2-3 and {} 3-2 flips, {removed} edge removals and {collapsed} node collapses raised the worst tet where they acted",
        flips.two_three,
        flips.three_two
    );
}

/// With the tets final, the nodes move to raise their stars' radius ratios; then the flips
/// again, and the slivers' and the caps' own nodes.
#[allow(clippy::too_many_arguments)]
fn smooth(
    level_set: &LevelSet,
    sizing: &Sizing,
    creases: &[(u32, u32)],
    outline: &crate::hash::HashMap<[u32; 2], u32>,
    p: &mut Vec<P3>,
    t: &mut Vec<[u32; 4]>,
    on_surface: &[bool],
    fixed: usize,
    params: &MeshParams,
) -> SmoothingReport {
    // The tets are final; the nodes move once more, each to raise its star's radius ratios
    // (on the phantom, mean 0.869 to 0.881 for the interior nodes, 0.888 with the surface's
    // sliding on it), and the flips are looked for again.
    let mut keep_line: Vec<u32> = outline.keys().flatten().copied().collect();
    if params.fixed_surface {
        keep_line.extend(creases.iter().flat_map(|&(a, b)| [a, b]));
    }
    let mobility = smoothing_mobility(&p, &t, fixed, params.fixed_surface, &keep_line, &on_surface);
    // A surface node's faces keep within 0.05 h(x) of the surface (the checks allow 0.1):
    // sliding over a rounded ridge would cut it off.
    let rule = crate::volume::improve::star_smoothing::SurfaceRule {
        project: &|q: P3, within: f64| level_set.query_within(q, within).1,
        stray: &|x: P3| level_set.distance(x).abs() / sizing.at(x),
        near: &|x: P3| level_set.is_within(x, 0.05 * sizing.at(x)),
    };
    let smoothing = crate::volume::improve::star_smoothing::smooth_stars(p, &t, &mobility, &rule, params.min_dihedral, 8, 2e-4);
    let more = crate::volume::improve::quality_flips::improve_by_flips(&p, t, 1e-3, 5);
    let more_removed = crate::volume::improve::edge_removal::remove_edges(&p, t, 1e-3, 3);
    // And the caps the smoothing leaves (phantom seed 1: one of radius ratio 0.11).
    let more_collapsed = crate::volume::improve::vertex_collapse::collapse_vertices(&p, t, fixed, params.min_dihedral, 1e-3, 3);
    log::info!(
        "volume: {} smoothing passes moved nodes {} times, mean radius ratio {:.4} → {:.4}; then {} 2-3 and {} 3-2 flips, {more_removed} edge removals and {more_collapsed} node collapses",
        smoothing.passes, smoothing.moves, smoothing.mean_before, smoothing.mean_after, more.two_three, more.three_two
    );
    // Last, the slivers' own nodes (on the phantom, the one or two slivers the rest leaves).
    let mut lifted = crate::volume::improve::star_smoothing::lift_slivers(p, &t, &mobility, &rule, params.min_dihedral, 3);
    // Moved nodes may make a flip worth it where it was not; then the lift again.
    let under = |p: &[P3], t: &[[u32; 4]]| t.par_iter().filter(|x| min_dihedral_of(p, **x) < params.min_dihedral).count();
    for _ in 0..2 {
        if under(&p, &t) == 0 {
            break;
        }
        let flipped = crate::volume::improve::quality_flips::improve_by_flips(&p, t, 1e-3, 5);
        let removed = crate::volume::improve::edge_removal::remove_edges(&p, t, 1e-3, 3);
        if flipped.two_three + flipped.three_two + removed == 0 {
            break;
        }
        lifted += crate::volume::improve::star_smoothing::lift_slivers(p, &t, &mobility, &rule, params.min_dihedral, 3);
    }
    log::info!("volume: {lifted} moves of the slivers' nodes (fewer tets under the floor round them, then a larger least angle)");
    // Then the caps and needles the rest leaves (the sliver lift's max-min of angles may
    // make one: phantom seed 6, of radius ratio 0.22); this makes no tet under the floor.
    let capped = crate::volume::improve::star_smoothing::lift_caps(p, &t, &mobility, &rule, params.min_dihedral, CAP_UNDER, 3);
    log::info!("volume: {capped} moves of the nodes of tets under radius ratio {CAP_UNDER} (to raise their star's least)");
    smoothing
}

/// Where the slivers left are (debug log): how many of their nodes are fixed, how many
/// faces on the boundary, and the mean radius ratio by the same classes.
fn log_slivers_left(p: &[P3], t: &[[u32; 4]], fixed: usize, params: &MeshParams) {
    if log::log_enabled!(log::Level::Debug) {
        // Where the slivers left are: how many of their nodes are fixed, how many faces on
        // the boundary (on a fixed surface, nearly all are tets of four surface nodes).
        let faces: crate::hash::HashSet<[u32; 3]> = boundary_faces(&p, &t)
            .into_iter()
            .map(|mut f| {
                f.sort_unstable();
                f
            })
            .collect();
        // And the mean radius ratio by the same classes, over all tets.
        let (mut hist, mut by_fixed) = (std::collections::BTreeMap::new(), std::collections::BTreeMap::new());
        for tet in t {
            let [a, b, c, d] = tet.map(|i| p[i as usize]);
            let nfix = tet.iter().filter(|&&i| (i as usize) < fixed).count();
            let nb = [[tet[1], tet[2], tet[3]], [tet[0], tet[2], tet[3]], [tet[0], tet[1], tet[3]], [tet[0], tet[1], tet[2]]]
                .iter()
                .filter(|f| {
                    let mut k = **f;
                    k.sort_unstable();
                    faces.contains(&k)
                })
                .count();
            let e = by_fixed.entry((nfix, nb)).or_insert((0usize, 0.0f64));
            e.0 += 1;
            e.1 += crate::volume::quality::radius_ratio(a, b, c, d);
            if min_dihedral_of(&p, *tet) < params.min_dihedral {
                *hist.entry((nfix, nb)).or_insert(0) += 1;
            }
        }
        log::debug!("slivers by (fixed nodes, boundary faces): {hist:?}");
        log::debug!(
            "radius ratio mean by (fixed nodes, boundary faces): {:?}",
            by_fixed.iter().map(|(k, (n, s))| (*k, *n, (s / *n as f64 * 1000.0).round() / 1000.0)).collect::<Vec<_>>()
        );
    }
}

/// The tets on the nodes they use (in order), with their boundary faces tagged by electrode.
fn compact_and_tag(p: &[P3], t: &[[u32; 4]], surface: &SurfaceMesh, face_electrode: Option<&[u32]>, electrodes: &[Electrode]) -> Result<TetMesh, MeshError> {
    // Keep the nodes the tets use, in order.
    let mut index = vec![u32::MAX; p.len()];
    let mut pts = Vec::new();
    for tet in t {
        for &i in tet {
            if index[i as usize] == u32::MAX {
                index[i as usize] = pts.len() as u32;
                pts.push(p[i as usize]);
            }
        }
    }
    let tets: Vec<[u32; 4]> = t.iter().map(|tet| tet.map(|i| index[i as usize])).collect();
    let faces = boundary_faces(&pts, &tets);
    let discs: Vec<(u32, P3, P3, f64)> = electrodes.iter().map(|e| (e.id, e.centre, e.normal, e.radius)).collect();
    // On a drawn surface each boundary face takes the electrode of the surface triangle
    // under its centroid (the same triangle, where the boundary is the surface's own; a
    // vertex rule instead, tried, loses 1-5 % of the area where the triangulation did not
    // keep the surface's triangles along the outline).
    let face_tag = match face_electrode {
        Some(tags) => {
            let on = crate::geometry::projector::Projector::new(&surface.v, &surface.f).ok_or_else(|| MeshError::Params("empty surface".into()))?;
            faces.iter().map(|f| tags[on.project([0, 1, 2].map(|k| f.iter().map(|&i| pts[i as usize][k]).sum::<f64>() / 3.0)).triangle] as i32).collect()
        }
        None => electrode_tags(&pts, &faces, &discs),
    };
    if let (Some(tags), true) = (face_electrode, log::log_enabled!(log::Level::Debug)) {
        // Outline edges that are not edges of the mesh's boundary, per electrode.
        let mut have: crate::hash::HashSet<(u32, u32)> = crate::hash::HashSet::default();
        for f in &faces {
            for k in 0..3 {
                have.insert((f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3])));
            }
        }
        let mut missing: std::collections::BTreeMap<u32, (usize, usize)> = std::collections::BTreeMap::new();
        for (&[a, b], &e) in &crate::geometry::topology::outline_edges(&surface.f, tags) {
            let m = missing.entry(e).or_insert((0, 0));
            m.1 += 1;
            let (ia, ib) = (index[a as usize], index[b as usize]);
            if !have.contains(&(ia.min(ib), ia.max(ib))) {
                m.0 += 1;
            }
        }
        log::debug!("outline edges missing from the boundary (electrode: missing of all): {:?}", missing.iter().filter(|(_, m)| m.0 > 0).collect::<Vec<_>>());
    }
    Ok(TetMesh { tet_tag: vec![1; tets.len()], p: pts, t: tets, faces, face_tag })
}

/// The report of a checked mesh.
#[allow(clippy::too_many_arguments)]
fn mesh_report(
    mesh: &TetMesh,
    electrodes: &[Electrode],
    params: &MeshParams,
    spring: &SpringResult,
    first: QualityReport,
    quality: QualityReport,
    odt: Option<OdtReport>,
    smoothing: SmoothingReport,
    slivers: SliverReport,
    validation: Validation,
    seconds: Vec<(String, f64)>,
) -> MeshReport {
    let electrodes_report = electrode_areas(&mesh.p, &mesh.faces, &mesh.face_tag, electrodes);
    // "Elsewhere" is where the electrodes alone would have h grown to ratio·h: the sizing
    // itself also holds the surface's own and curvature sizes, which on a fixed surface
    // keep it under ratio·h on the whole skin (the phantom's size ratio read 0).
    let from_electrodes = Sizing::new(params.h, params.ratio, electrodes.iter().map(|e| (e.centre, e.radius)).collect()).with_gradient(params.gradient);
    let (mut under, mut elsewhere) = ((0.0, 0usize), (0.0, 0usize));
    for (f, &tag) in mesh.faces.iter().zip(&mesh.face_tag) {
        for k in 0..3 {
            let (a, b) = (mesh.p[f[k] as usize], mesh.p[f[(k + 1) % 3] as usize]);
            let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            let mid = [0, 1, 2].map(|j| 0.5 * (a[j] + b[j]));
            if tag != 0 {
                under = (under.0 + l, under.1 + 1);
            } else if from_electrodes.direct(mid) >= 0.99 * params.ratio * params.h {
                elsewhere = (elsewhere.0 + l, elsewhere.1 + 1);
            }
        }
    }
    let mean = |s: (f64, usize)| (s.1 > 0).then(|| s.0 / s.1 as f64);
    MeshReport {
        nodes: mesh.p.len(),
        tets: mesh.t.len(),
        boundary_faces: mesh.faces.len(),
        h: params.h,
        ratio: params.ratio,
        gradient: params.gradient,
        fixed_surface: params.fixed_surface,
        first,
        quality,
        odt,
        smoothing,
        slivers,
        seed: params.spring.seed,
        iterations: spring.iterations,
        retriangulations: spring.retriangulations,
        distance_queries: spring.distance_queries,
        electrodes: electrodes_report,
        edge_under_electrodes: mean(under),
        edge_elsewhere: mean(elsewhere),
        size_ratio: mean(elsewhere).zip(mean(under)).map(|(e, u)| e / u),
        validation,
        seconds,
    }
}

/// Peak bytes per tet of the whole run, with a margin over the measured (`/usr/bin/time -v
/// eitmesh run` at the paper's size: docs/benchmarks.md).
const BYTES_PER_TET: f64 = 800.0;
/// Tets per node in the meshes (5.2 at the paper's size).
const TETS_PER_NODE: f64 = 5.0;

/// Refuses an h that would need more memory than the machine has (a mistyped --h would
/// otherwise run for hours and then be killed): the fewest nodes it can give are the
/// volume's at ratio·h everywhere (√2/s³ a unit volume at spacing s, as the face-centred
/// lattice), or the surface's own vertices if they are kept; the sizes' table comes on top.
fn too_large(surface: &SurfaceMesh, params: &MeshParams, bbox: (P3, P3)) -> Result<(), MeshError> {
    let spacing = params.ratio * params.h;
    let inside = std::f64::consts::SQRT_2 * signed_volume(&surface.v, &surface.f).abs() / (spacing * spacing * spacing);
    let nodes = if params.fixed_surface { inside.max(surface.v.len() as f64) } else { inside };
    let bytes = nodes * TETS_PER_NODE * BYTES_PER_TET + Sizing::table_bytes(params.h, bbox);
    match crate::memory::over_memory(bytes) {
        Some(total_gib) => Err(MeshError::TooLarge { h: params.h, nodes, gib: crate::memory::gib(bytes), total_gib }),
        None => Ok(()),
    }
}

/// What the spring starts from: the surface's level set, its bounding box and sharp
/// creases, the sizing h(x), and the nodes that never move.
struct Domain {
    level_set: LevelSet,
    bbox: (P3, P3),
    creases: Vec<(u32, u32)>,
    sizing: Sizing,
    fixed: Vec<P3>,
}

/// Refuses parameters out of range, and an h that would need more memory than the machine
/// has; cheap, so a caller can ask before the outlines are drawn.
pub fn check_params(surface: &SurfaceMesh, params: &MeshParams) -> Result<(), MeshError> {
    if !(params.h > 0.0 && params.h.is_finite()) || params.ratio < 1.0 || !(params.gradient > 0.0 && params.gradient.is_finite()) {
        return Err(MeshError::Params(format!(
            "h = {} must be positive, ratio = {} at least 1 and gradient = {} positive",
            params.h, params.ratio, params.gradient
        )));
    }
    too_large(surface, params, bounding_box(&surface.v).ok_or_else(|| MeshError::Params("empty surface".into()))?)
}

/// The volume stage's first step (its "level set" lap): `Domain` for `surface`, whose
/// triangles lie under the electrodes `face_electrode` where their outlines are drawn.
fn domain(surface: &SurfaceMesh, face_electrode: Option<&[u32]>, electrodes: &[Electrode], params: &MeshParams) -> Result<Domain, MeshError> {
    check_params(surface, params)?;
    let level_set = LevelSet::new(&surface.v, &surface.f)?;
    if let Some((e, distance)) = electrodes.iter().map(|e| (e, level_set.distance(e.centre).abs())).find(|(e, d)| *d > e.radius) {
        return Err(MeshError::ElectrodeOff { id: e.id, distance, radius: e.radius });
    }
    if let (Some(tags), true) = (face_electrode, log::log_enabled!(log::Level::Debug)) {
        let tags: Vec<i32> = tags.iter().map(|&x| x as i32).collect();
        let areas = electrode_areas(&surface.v, &surface.f, &tags, electrodes);
        log::debug!(
            "electrode areas on the drawn surface, error %: {:?}",
            areas.iter().map(|a| (a.id, (a.error_percent * 100.0).round() / 100.0)).collect::<Vec<_>>()
        );
    }
    let bbox = bounding_box(&surface.v).ok_or_else(|| MeshError::Params("empty surface".into()))?;
    // Sharp creases (the base's rim) are kept by nodes fixed along them, at the fine size.
    let creases = crate::geometry::features::sharp_edges(&surface.v, &surface.f, 60.0);
    let along = crate::geometry::features::feature_points(&surface.v, &creases, &|_| params.h);
    let mut sources: Vec<(P3, f64)> = electrodes.iter().map(|e| (e.centre, e.radius)).collect();
    // A surface remeshed to h(x) already has its rim at the size the sizing gives it there;
    // refining the volume round the rim alone would leave slivers against it.
    if !params.fixed_surface {
        sources.extend(along.iter().map(|&x| (x, 0.0)));
    }
    // Curved places (the nipple, the rim) want edges short enough to follow the surface
    // within the 0.1 h that the checks allow (with a margin).
    let lines: Vec<[u32; 2]> = creases.iter().map(|&(a, b)| [a, b]).collect();
    let want = crate::geometry::features::curvature_sizes_apart(&surface.v, &surface.f, &lines, 1.5 * params.h, 0.05 * params.h);
    let curved = surface.v.iter().zip(&want).filter(|(_, w)| **w < params.ratio * params.h).map(|(x, w)| (*x, 0.0, *w));
    // A fixed surface brings its own sizes: each vertex wants OWN_SIZE of the mean length of
    // its edges.
    let own: Vec<(P3, f64, f64)> =
        if params.fixed_surface { surface_edge_sizes(surface).into_iter().map(|(x, d, l)| (x, d, OWN_SIZE * l)).collect() } else { Vec::new() };
    let sizing = Sizing::new(params.h, params.ratio, sources).with_gradient(params.gradient).with_sources(curved).with_sources(own).tabulated(bbox);
    let mut fixed: Vec<P3> = if params.fixed_surface {
        Vec::new()
    } else {
        crate::geometry::rings::outline_rings(&level_set, electrodes, params.h).into_iter().flat_map(|o| o.points).collect()
    };
    let grid = PointGrid::new(&fixed, 0.5 * params.h);
    let extra = if params.fixed_surface { surface.v.clone() } else { along };
    fixed.extend(extra.into_iter().filter(|x| grid.clear(*x)));
    Ok(Domain { level_set, bbox, creases, sizing, fixed })
}

/// How many nodes the spring starts from for `surface` at `params` (the finished mesh keeps
/// nearly all of them: the spring and the later stages drop a few hundred at the paper's
/// size), without meshing: for choosing h for a node count.
pub fn first_node_count(surface: &SurfaceMesh, face_electrode: Option<&[u32]>, electrodes: &[Electrode], params: &MeshParams) -> Result<usize, MeshError> {
    let d = domain(surface, face_electrode, electrodes, params)?;
    let seeds: &[P3] = if params.fixed_surface { &[] } else { &surface.v };
    Ok(crate::volume::spring::initial_nodes(&d.level_set, d.bbox, &d.sizing, &d.fixed, seeds, params.spring.seed).len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_area_warning_names_the_electrodes_off_by_more_than_the_limit_worst_first() {
        let area = |id: u32, error_percent: f64| ElectrodeArea { id, faces: 10, area: 0.0, disc_area: 0.0, error_percent };
        assert_eq!(area_warning(&[area(1, 0.4), area(2, -1.0), area(3, 0.99)], AREA_ERROR_GOAL), None);
        let one = area_warning(&[area(1, 0.4), area(2, -1.3)], AREA_ERROR_GOAL).expect("electrode 2 is off");
        assert!(one.starts_with("electrode 2 (-1.30 %) has an area"), "{one}");
        let two = area_warning(&[area(7, 1.2), area(1, 0.4), area(30, 5.1)], AREA_ERROR_GOAL).expect("two are off");
        assert!(two.starts_with("electrodes 30 (+5.10 %), 7 (+1.20 %) have an area in the mesh more than 1 % off"), "{two}");
    }

    #[test]
    fn known_depths_are_lower_bounds_exact_where_they_matter() {
        // A ball of radius 1 at h = 0.1: nodes asked where they were, then three in four moved
        // by up to 0.15 along each axis.
        let ball = crate::geometry::icosphere::icosphere(1.0, 4);
        let level_set = LevelSet::new(&ball.v, &ball.f).expect("a closed ball");
        let sizing = Sizing::new(0.1, 1.0, Vec::new());
        let mut draw = crate::testing::uniform(7);
        let mut next = || draw() - 0.5;
        let then: Vec<P3> = (0..3000).map(|_| [next(), next(), next()].map(|c| 1.6 * c)).collect();
        let asked: Vec<(P3, f64)> = then.iter().map(|&x| (x, (-level_set.distance(x)).max(0.0))).collect();
        let now: Vec<P3> = then.iter().enumerate().map(|(i, x)| if i % 4 == 0 { *x } else { [0, 1, 2].map(|k| x[k] + 0.3 * next()) }).collect();
        let got = known_depths(&level_set, &sizing, &asked, &now);
        let (mut bounded, mut exact) = (0, 0);
        for (i, (&x, &d)) in now.iter().zip(&got).enumerate() {
            let truth = (-level_set.distance(x)).max(0.0);
            assert!(d <= truth + 1e-12, "node {i}: depth {d} over the truth {truth}");
            if x == then[i] {
                assert_eq!(d, asked[i].1, "node {i} has not moved");
            } else if d < truth {
                // Only a node still deeper than h by the bound keeps a bound.
                assert!(d > sizing.at(x), "node {i}: bound {d} within h of the surface (truth {truth})");
                bounded += 1;
            } else {
                exact += 1;
            }
        }
        assert!(bounded > 100 && exact > 100, "{bounded} bounded, {exact} exact");
    }
}
