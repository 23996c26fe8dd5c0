//! The volume stage's driver: `mesh_volume` reads as the list of its passes (domain →
//! spring → ODT → slivers → boundary → surface restored → flips → smoothing → tags →
//! checks → report), each one call to a function below or in a sub-stage.

use std::time::Instant;

use rayon::prelude::*;

use crate::geometry::level_set::LevelSet;
use crate::geometry::orient::signed_volume;
use crate::mesh::Electrode;
use crate::mesh::{SurfaceMesh, TetMesh};
use crate::volume::boundary::faces::{boundary_faces, electrode_tags};
use crate::volume::boundary::flat_tets::{flip_flat_boundary_tets, peel_flat_boundary_tets};
pub use crate::volume::domain::{check_params, first_node_count};
use crate::volume::domain::{domain, Domain};
pub use crate::volume::error::MeshError;
use crate::volume::error::{UNSETTLED_RADIUS_RATIO, UNSETTLED_SHARE};
use crate::volume::improve::odt::OdtReport;
use crate::volume::improve::slivers::{remove_slivers, SliverReport};
use crate::volume::improve::star_smoothing::SmoothingReport;
pub use crate::volume::params::MeshParams;
use crate::volume::quality::{min_dihedral as min_dihedral_of, quality};
use crate::volume::report::mesh_report;
pub use crate::volume::report::{area_warning, electrode_areas, ElectrodeArea, MeshReport, AREA_ERROR_GOAL};
use crate::volume::sizing::Sizing;
use crate::volume::spring::{spring_mesh, SpringParams, SpringResult, TetSides};
use crate::volume::validate::validate;

use crate::geometry::vec3::P3;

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

/// `a` is the better mesh: meets the goals where `b` does not, else the larger least dihedral.
fn better(a: &VolumeMesh, b: &VolumeMesh, min_dihedral: f64) -> bool {
    let meets = |vm: &VolumeMesh| vm.report.quality.dihedral_min >= min_dihedral && vm.report.quality.radius_ratio_min >= CAP_UNDER;
    match (meets(a), meets(b)) {
        (true, false) => true,
        (false, true) => false,
        _ => a.report.quality.dihedral_min > b.report.quality.dihedral_min,
    }
}

/// `mesh_volume`, and a mesh that fails its checks, or keeps tets under the floor angle or
/// under the cap lifts' radius-ratio floor, tried again from the next random seeds, up to `retries` times (the same sequence each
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
    // Short of the goals: a tet under the least dihedral, or one the cap lifts left under
    // their floor (phantom seed 1 after detection read each marker in its own chart: 0.36).
    let short = |vm: &VolumeMesh| least(vm) < params.min_dihedral || vm.report.quality.radius_ratio_min < CAP_UNDER;
    loop {
        let seeded = MeshParams { spring: SpringParams { seed: params.spring.seed + attempt, ..params.spring.clone() }, ..params.clone() };
        match mesh_volume(surface, face_electrode, electrodes, &seeded, progress) {
            Err(MeshError::Invalid(e)) if attempt < retries => {
                log::warn!("mesh with seed {} failed its checks ({e}); trying seed {}", seeded.spring.seed, seeded.spring.seed + 1);
            }
            Ok(vm) if short(&vm) && attempt < retries => {
                let under = vm.min_dihedral.iter().filter(|d| **d < params.min_dihedral).count();
                log::info!(
                    "mesh with seed {} keeps {under} tets under {}° (least {:.1}°), least radius ratio {:.3}; trying seed {}",
                    seeded.spring.seed,
                    params.min_dihedral,
                    least(&vm),
                    vm.report.quality.radius_ratio_min,
                    seeded.spring.seed + 1
                );
                if best.as_ref().is_none_or(|b| better(&vm, b, params.min_dihedral)) {
                    best = Some(vm);
                }
            }
            Ok(vm) => return Ok(best.filter(|b| better(b, &vm, params.min_dihedral)).unwrap_or(vm)),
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
