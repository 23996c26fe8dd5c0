//! The volume stage's first step: what the spring starts from (the surface's signed
//! distance, its creases, the sizing h(x), the nodes that never move), and the checks of the
//! parameters that come before any work.

use crate::geometry::level_set::LevelSet;
use crate::geometry::orient::signed_volume;
use crate::geometry::vec3::P3;
use crate::mesh::{bounding_box, Electrode, SurfaceMesh};
use crate::volume::error::{MeshError, BYTES_PER_TET};
use crate::volume::params::MeshParams;
use crate::volume::report::electrode_areas;
use crate::volume::sizing::Sizing;

/// Tets per node in the meshes (5.2 at the paper's size).
const TETS_PER_NODE: f64 = 5.0;

/// Refuses an h that would need more memory than the machine has (a mistyped --h would
/// otherwise run for hours and then be killed): the fewest nodes it can give are the
/// volume's at ratio·h everywhere (√2/s³ a unit volume at spacing s, as the face-centred
/// lattice), or the surface's own vertices if they are kept; the sizes' table comes on top.
fn too_large(surface: &SurfaceMesh, params: &MeshParams, bbox: (P3, P3)) -> Result<(), MeshError> {
    let kept = if params.fixed_surface { surface.v.len() as f64 } else { 0.0 };
    fits(signed_volume(&surface.v, &surface.f).abs(), kept, params, bbox)
}

/// Refuses an h whose mesh of a volume `volume` in the box `bbox` (with at least `kept`
/// nodes) would need more memory than the process may use.
pub fn fits(volume: f64, kept: f64, params: &MeshParams, bbox: (P3, P3)) -> Result<(), MeshError> {
    let spacing = params.ratio * params.h;
    let nodes = (std::f64::consts::SQRT_2 * volume / (spacing * spacing * spacing)).max(kept);
    let bytes = nodes * TETS_PER_NODE * BYTES_PER_TET + Sizing::table_bytes(params.h, bbox);
    match crate::memory::over_memory(bytes) {
        Some(limit) => Err(MeshError::TooLarge { h: params.h, nodes, gib: crate::memory::gib(bytes), limit }),
        None => Ok(()),
    }
}

/// What the spring starts from: the surface's level set, its bounding box and sharp
/// creases, the sizing h(x), and the nodes that never move.
pub(crate) struct Domain {
    pub(crate) level_set: LevelSet,
    pub(crate) bbox: (P3, P3),
    pub(crate) creases: Vec<(u32, u32)>,
    pub(crate) sizing: Sizing,
    pub(crate) fixed: Vec<P3>,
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
pub(crate) fn domain(surface: &SurfaceMesh, face_electrode: Option<&[u32]>, electrodes: &[Electrode], params: &MeshParams) -> Result<Domain, MeshError> {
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
