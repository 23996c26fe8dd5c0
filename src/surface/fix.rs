//! The surface stage in order: clean → base plane → clip (VTK) → cap (spade) → small holes
//! (VTK, then spade) → remesh to h(x) → checks → colour carried over. An open edge too far
//! from flat for an automatic plane (one past it would cut the scan into pieces) is capped
//! where it is instead (`rim_cap`). What it did and
//! measured goes into a [`FixReport`] (`fix.json`).

use std::time::Instant;

use serde::Serialize;

use crate::bridge::vtk::{self, VtkError};
use crate::format::g;
use crate::geometry::boundary_loops::{boundary_loops, loop_extent, loop_length};
use crate::geometry::colour_transfer::transfer_colour;
use crate::geometry::deviation::{deviation, summarize, DeviationSummary};
use crate::geometry::measures::{min_angle, triangle_area, triangle_centroid};
use crate::geometry::orient::{orient_outward, signed_volume};
use crate::geometry::projector::{LineProjector, Projector};
use crate::geometry::topology::topology;
use crate::geometry::vec3::{norm, sub, P3};
use crate::mesh::SurfaceMesh;
use crate::surface::base_plane::{base_plane, Plane};
use crate::surface::cap::{cap, CapError};
use crate::surface::clean::{clean, CleanReport};
use crate::surface::fill_holes::{fill_holes, Hole};
use crate::surface::local_sizes::LocalSizes;
use crate::surface::remesh::{remesh, Reference, RemeshReport};
use crate::surface::self_intersection::self_intersections;

/// Peak bytes per output triangle of a fix (0.79 KB measured: the phantom at h = 0.3,
/// 642k triangles, 506 MB).
const FIX_BYTES_PER_TRIANGLE: f64 = 1000.0;

/// Where the base plane comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlaneChoice {
    /// Fitted to the largest boundary loop if that loop is larger than a small hole.
    Auto,
    /// No clipping: every loop is a hole to fill.
    None,
    Given(Plane),
}

#[derive(Debug, Clone, PartialEq)]
pub struct FixParams {
    /// Target edge length; `None`: from the scan's area (about 10,000 triangles).
    pub h: Option<f64>,
    pub plane: PlaneChoice,
    /// Largest hole (across, mm) filled without asking; `None`: 6 h.
    pub max_hole: Option<f64>,
    pub iterations: usize,
    /// How much higher than it would choose an automatic plane goes.
    pub lift: f64,
    /// Markers (centre, radius) an automatic plane must pass below, by half an h: one
    /// close to a jagged edge may sit lower than the edge's higher notches, which are then
    /// closed down to the plane (`notches`).
    pub whole: Vec<(P3, f64)>,
}

impl Default for FixParams {
    fn default() -> Self {
        FixParams { h: None, plane: PlaneChoice::Auto, max_hole: None, iterations: 6, lift: 0.0, whole: Vec::new() }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum FixError {
    #[error("the scan has no triangles left after cleaning")]
    Empty,
    #[error("a hole of perimeter {} ({} across) centred at ({}, {}, {}) is larger than --max-hole {} and is not the base: allow it with --max-hole {}, or cut it away with --plane", g(*perimeter), g(*across), g(centre[0]), g(centre[1]), g(centre[2]), g(*max), g(1.05 * across))]
    HoleTooLarge { centre: P3, perimeter: f64, across: f64, max: f64 },
    #[error("the surface strays {} from the scan at ({}, {}, {}), more than 0.1 h + 4σ = {} (scan noise σ = {}): try a smaller --h", g(*distance), g(at[0]), g(at[1]), g(at[2]), g(*allowed), g(*noise))]
    Strays { distance: f64, at: P3, allowed: f64, noise: f64 },
    #[error("the base plane {0:?} leaves nothing of the scan on its kept side: give --plane nx,ny,nz,d with the normal toward the breast")]
    NothingKept([f64; 4]),
    #[error("the base plane {} cuts the scan into pieces: the largest keeps {:.0} % of the scan's area and {:.0} % would be lost. The open edge is too far from flat for a plane past its deepest point: give a plane that cuts across the scan with --plane nx,ny,nz,d (normal toward the kept side)", plane.map(g).join(","), 100.0 * kept, 100.0 * lost)]
    PlaneSplits { plane: [f64; 4], kept: f64, lost: f64 },
    #[error("the fixed surface misses {:.1} % of the kept scan's vertices by more than 0.1 h + 4σ = {}, the farthest by {} at ({}, {}, {}): try a smaller --h", 100.0 * share, g(*allowed), g(*distance), g(at[0]), g(at[1]), g(at[2]))]
    Misses { share: f64, distance: f64, at: P3, allowed: f64 },
    #[error("the fixed surface fails its check: {pairs} pairs of triangles intersect, the first at ({}, {}, {}){}", g(at[0]), g(at[1]), g(at[2]), if *at_rim { " next to the cap's rim, where the skin folds over the base plane: give a higher plane with --plane nx,ny,nz,d" } else { ": try a smaller --h" })]
    Crossing { pairs: usize, at: P3, at_rim: bool },
    #[error("the fixed surface fails its check: after capping and hole filling: {open} open edges, {non_manifold} non-manifold edges; nothing was written")]
    CapOpen { open: usize, non_manifold: usize },
    #[error(transparent)]
    Vtk(#[from] VtkError),
    #[error(transparent)]
    Cap(#[from] CapError),
    #[error("the scan is in separate pieces of similar size: besides the largest, one of {:.0} % of its area ({triangles} triangles centred at ({}, {}, {})); eitmesh meshes one body: crop the scan to the one you want", 100.0 * share, g(centre[0]), g(centre[1]), g(centre[2]))]
    Pieces { share: f64, triangles: usize, centre: P3 },
    #[error("invalid parameter: {0}")]
    Params(String),
    #[error("the fixed surface fails its check: {0}; nothing was written")]
    Check(String),
}

/// Triangle angle statistics: counts of triangles by smallest angle, in 10° bins.
#[derive(Debug, Clone, Serialize)]
pub struct AngleReport {
    pub min_angle: f64,
    pub share_at_least_30: f64,
    pub under_15: usize,
    /// `histogram[k]`: triangles whose smallest angle is in [10k, 10k + 10) degrees.
    pub histogram: [usize; 6],
}

pub fn angle_report(v: &[P3], f: &[[u32; 3]]) -> AngleReport {
    let mut r = AngleReport { min_angle: 180.0, share_at_least_30: 0.0, under_15: 0, histogram: [0; 6] };
    let mut good = 0;
    for t in f {
        let a = min_angle(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
        let a = if a.is_nan() { 0.0 } else { a };
        r.min_angle = r.min_angle.min(a);
        r.histogram[((a / 10.0) as usize).min(5)] += 1;
        good += (a >= 30.0) as usize;
        r.under_15 += (a < 15.0) as usize;
    }
    r.share_at_least_30 = if f.is_empty() { 0.0 } else { good as f64 / f.len() as f64 };
    r
}

/// What fixing did: `fix.json`.
#[derive(Debug, Clone, Serialize)]
pub struct FixReport {
    pub h: f64,
    pub max_hole: f64,
    pub input: Counts,
    pub clean: CleanReport,
    /// The plane used, as [nx, ny, nz, d] keeping n·x ≥ d.
    pub plane: Option<[f64; 4]>,
    /// How far an automatic plane was raised past the rim to where the skin is steep.
    pub plane_raised: f64,
    /// How far it was then lowered to pass below every marker (left out when not), and the
    /// notches of the open edge above it that were closed down to it.
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub plane_lowered: f64,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notches: Vec<crate::surface::notches::Notch>,
    /// The open edge was too far from flat for a base plane (which would have cut the scan
    /// into pieces) and was capped where it is (`plane` is then null): "membrane" (spanned
    /// by the edge) or "cone" (to a point behind it).
    pub capped_in_place: Option<&'static str>,
    /// How far that membrane bulges away from the scan, or how far behind the edge the
    /// cone's apex is.
    pub cap_depth: f64,
    /// Boundary loops after cleaning: perimeter, centre, vertices.
    pub loops: Vec<LoopInfo>,
    pub cap_triangles: usize,
    pub holes: Vec<Hole>,
    pub remesh: RemeshReport,
    pub output: Counts,
    pub angles_before: AngleReport,
    pub angles: AngleReport,
    /// Distance from the fixed surface to the scan over the part kept (max and mean, mm),
    /// and from the kept scan to the fixed surface.
    pub distance_to_scan_max: f64,
    pub distance_to_scan_mean: f64,
    pub scan_to_fixed_max: f64,
    /// Share of the kept scan's vertices farther from the fixed surface than allowed.
    pub scan_far_share: f64,
    /// The scan's noise (σ, mm) and the distance allowed: 0.1 h + 4σ.
    pub scan_noise: f64,
    pub distance_allowed: f64,
    /// Places where the remeshed surface strayed from the scan and its edges were halved
    /// (over all rounds; left out of fix.json when none).
    #[serde(skip_serializing_if = "is_zero")]
    pub refined_places: usize,
    /// The fixed surface's distance to the scan (the check above, measured at its vertices
    /// and triangle centres).
    pub deviation: DeviationSummary,
    /// Per vertex of the fixed surface and per triangle centre, NaN where it does not stand
    /// for the scan (fixed.vtp's `deviation` arrays).
    #[serde(skip)]
    pub deviation_at_vertices: Vec<f64>,
    #[serde(skip)]
    pub deviation_at_triangles: Vec<f64>,
    /// The scan's closest points, kept for the mesh boundary's deviation.
    #[serde(skip)]
    pub scan: Option<std::sync::Arc<Projector>>,
    pub volume_closed: f64,
    pub volume: f64,
    pub volume_change_percent: f64,
    pub seconds: Vec<(String, f64)>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

#[derive(Debug, Clone, Serialize)]
pub struct Counts {
    pub vertices: usize,
    pub triangles: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct LoopInfo {
    pub perimeter: f64,
    pub centre: P3,
    pub vertices: usize,
    pub role: String,
}

/// The least angle (degrees) at which the kept skin should rise from an automatic base plane.
pub const STEEP_ANGLE: f64 = 60.0;

/// Rounds of local refinement where the remeshed surface strays from the scan (each halves
/// the edges there): the unseen breast scans' nipples needed two to four (`eitmesh run` on
/// `breast_cap_fails.ply` and `breast_strays.ply`; with three, the latter's electrodes as
/// read in their own charts left two places 4 % over at h = 2, and h was shortened twice).
const REFINE_ROUNDS: usize = 5;

/// A dropped piece with this share of the kept piece's area is a second body, not a speck:
/// the `--vary` family's specks have at most 0.02 % of its triangles (`bench corpus`,
/// fix.json's `dropped_components`), two scans in one file about 100 %.
const SECOND_BODY: f64 = 0.2;

/// The error for an h that would need more memory than the process may use (`limit`, in
/// words).
pub fn too_fine(h: f64, what: &str, bytes: f64, limit: &str) -> FixError {
    FixError::Params(format!(
        "--h {} would make {what} (about {} GiB), more than {limit}: give a larger --h (lengths are in the file's units)",
        g(h),
        crate::memory::gib_text(crate::memory::gib(bytes))
    ))
}

/// A closed, manifold, outward surface made from `scan`, remeshed to `size` (or to the
/// uniform h when `size` is `None`), with the scan's colour carried to its vertices.
/// Without a given h, the default is shortened (up to three times, by a quarter each)
/// until the surface keeps within its allowance of the scan.
pub fn fix(scan: &SurfaceMesh, params: &FixParams, size: Option<&(dyn Fn(P3) -> f64 + Sync)>) -> Result<(SurfaceMesh, FixReport), FixError> {
    if params.h.is_some() {
        return fix_lifting(scan, params, size);
    }
    let area: f64 = scan.f.iter().map(|t| triangle_area(&scan.v, *t)).sum();
    let mut h = (area / (0.433 * 10_000.0)).sqrt();
    let max_hole = params.max_hole.unwrap_or(6.0 * h);
    let mut tries = 0;
    loop {
        let attempt = FixParams { h: Some(h), max_hole: Some(max_hole), ..params.clone() };
        match fix_lifting(scan, &attempt, size) {
            Err(FixError::Strays { distance, allowed, .. } | FixError::Misses { distance, allowed, .. }) if tries < 3 => {
                log::info!("fix: at h = {} the surface strays {} from the scan (allowed {}): trying h = {}", g(h), g(distance), g(allowed), g(0.75 * h));
                h *= 0.75;
                tries += 1;
            }
            other => return other,
        }
    }
}

/// `fix_once`, and where the remeshed skin crosses itself next to the rim of an automatic
/// plane (the skin folding over the plane) or the cap leaves the surface open, again with
/// the plane half an h higher, up to three times.
fn fix_lifting(scan: &SurfaceMesh, params: &FixParams, size: Option<&(dyn Fn(P3) -> f64 + Sync)>) -> Result<(SurfaceMesh, FixReport), FixError> {
    let mut attempt = params.clone();
    loop {
        let mut lowered = false;
        match fix_once(scan, &attempt, size, &mut lowered) {
            // A plane held below the markers that fails further on is chosen again as if
            // there were none (those it cuts are then rejected, as they always were).
            Err(e) if lowered => {
                log::info!("fix: with the base plane lowered below every marker: {e}; the plane is chosen again without them");
                attempt.whole.clear();
            }
            Err(FixError::Crossing { at, at_rim: true, .. })
                if matches!(params.plane, PlaneChoice::Auto) && attempt.lift < params.lift + 1.4 * attempt.h.unwrap_or(0.0) =>
            {
                let h = attempt.h.unwrap_or(0.0);
                log::info!("fix: the skin crosses itself next to the rim at ({:.1}, {:.1}, {:.1}): base plane raised {} more", at[0], at[1], at[2], g(0.5 * h));
                attempt.lift += 0.5 * h;
            }
            // A cut that leaves the capped surface open or non-manifold (the plane through a
            // tongue of the jagged base, its outline touching itself): the same, higher.
            Err(FixError::CapOpen { open, non_manifold })
                if matches!(params.plane, PlaneChoice::Auto) && attempt.lift < params.lift + 1.4 * attempt.h.unwrap_or(0.0) =>
            {
                let h = attempt.h.unwrap_or(0.0);
                log::info!("fix: the capped surface has {open} open and {non_manifold} non-manifold edges: base plane raised {} more", g(0.5 * h));
                attempt.lift += 0.5 * h;
            }
            other => return other,
        }
    }
}

fn fix_once(
    scan: &SurfaceMesh,
    params: &FixParams,
    size: Option<&(dyn Fn(P3) -> f64 + Sync)>,
    lowered: &mut bool,
) -> Result<(SurfaceMesh, FixReport), FixError> {
    let mut seconds = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &str, clock: &mut Instant| {
        let s = clock.elapsed().as_secs_f64();
        log::info!("fix: {name} ({s:.2} s)");
        seconds.push((name.to_string(), s));
        *clock = Instant::now();
    };
    let input = Counts { vertices: scan.v.len(), triangles: scan.f.len() };
    let (cleaned, clean_report) = clean(scan);
    if cleaned.f.is_empty() {
        return Err(FixError::Empty);
    }
    // Specks and fragments are dropped; a second body (another breast scanned apart, two
    // scans in one file) is not one to drop silently.
    if let Some((triangles, centre)) = clean_report.largest_dropped.filter(|_| clean_report.dropped_area_share >= SECOND_BODY) {
        return Err(FixError::Pieces { share: clean_report.dropped_area_share, triangles, centre });
    }
    let area: f64 = cleaned.f.iter().map(|t| triangle_area(&cleaned.v, *t)).sum();
    let h = match params.h {
        Some(h) if h > 0.0 && h.is_finite() => h,
        Some(h) => return Err(FixError::Params(format!("--h {h} must be a positive length"))),
        None => (area / (0.433 * 10_000.0)).sqrt(),
    };
    let extent = cleaned.bounding_box().map_or(0.0, |(lo, hi)| (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max));
    if h > 0.2 * extent {
        return Err(FixError::Params(format!("--h {} is more than a fifth of the scan's size ({} across; lengths are in the file's units)", g(h), g(extent))));
    }
    // A mistyped --h would run for long and then be killed: refused if the remeshed scan
    // would not fit in memory (the scan's area in triangles of edge h).
    let triangles = area / (0.433 * h * h);
    if let Some(limit) = crate::memory::over_memory(triangles * FIX_BYTES_PER_TRIANGLE) {
        return Err(too_fine(h, &format!("about {triangles:.1e} triangles"), triangles * FIX_BYTES_PER_TRIANGLE, &limit));
    }
    let max_hole = params.max_hole.unwrap_or(6.0 * h);
    let scan_noise = crate::surface::noise::noise_level(&cleaned.v, &cleaned.f);
    // The scan's closest-point index serves only the checks and the colour, at the end: it
    // is built on a thread of its own meanwhile (about 1 s for a 1M-triangle scan; most of
    // what comes between holds one core).
    let scan_index = {
        let (v, f) = (cleaned.v.clone(), cleaned.f.clone());
        std::thread::spawn(move || Projector::new(&v, &f))
    };
    lap("clean", &mut clock);

    let loops = boundary_loops(&cleaned.v, &cleaned.f);
    let across = |l: &[u32]| 2.0 * loop_extent(&cleaned.v, l).1;
    let auto_base = matches!(params.plane, PlaneChoice::Auto) && loops.first().is_some_and(|l| across(l) > max_hole);
    let plane = match params.plane {
        PlaneChoice::Given(p) => Some(p),
        PlaneChoice::None => None,
        PlaneChoice::Auto => auto_base.then(|| base_plane(&cleaned.v, &loops[0], 0.25 * h)),
    };
    let loop_info: Vec<LoopInfo> = loops
        .iter()
        .enumerate()
        .map(|(k, l)| LoopInfo {
            perimeter: loop_length(&cleaned.v, l),
            centre: loop_extent(&cleaned.v, l).0,
            vertices: l.len(),
            role: if k == 0 && auto_base { "base".into() } else { "hole".into() },
        })
        .collect();
    // Every loop but the base must be a small hole, unless the plane cuts it away.
    let base: &[u32] = if auto_base { &loops[0] } else { &[] };
    for (k, l) in loops.iter().enumerate() {
        let cut_away = plane.is_some_and(|p| l.iter().all(|&i| p.height(cleaned.v[i as usize]) < 0.0));
        if (k > 0 || !auto_base) && !cut_away && across(l) > max_hole {
            let (centre, r) = loop_extent(&cleaned.v, l);
            return Err(FixError::HoleTooLarge { centre, perimeter: loop_length(&cleaned.v, l), across: 2.0 * r, max: max_hole });
        }
    }

    // Small holes first (a hole the plane cuts through then needs no special case).
    let (mut v, mut f) = (cleaned.v.clone(), cleaned.f.clone());
    let mut holes = fill_holes(&mut v, &mut f, base)?;
    lap("holes", &mut clock);
    // A plane of our own choosing rises to where the skin meets it steeply: a thin wedge of
    // flat chest skin over the cap would leave flat tets in the volume mesh. It rises by
    // at most 4 h or 6 % of the scan (whichever is more: the wedge is the skin's, not h's).
    let (plane, plane_raised) = match plane {
        Some(p) if auto_base => {
            let (p, rise, angle) = crate::surface::base_plane::steep_plane(&v, &f, p, 0.25 * h, (4.0 * h).max(0.06 * extent), STEEP_ANGLE);
            if rise > 0.0 && angle >= STEEP_ANGLE {
                log::info!("fix: base plane raised {} to where the skin meets it at {STEEP_ANGLE}° or more", g(rise));
            } else if rise > 0.0 {
                log::info!("fix: base plane raised {} (as far as it goes) to where the skin meets it at {angle:.1}° (wanted: {STEEP_ANGLE}°)", g(rise));
            }
            (Some(p.raised(params.lift)), rise + params.lift)
        }
        other => (other, 0.0),
    };

    // Clip at the plane, keep the largest piece on its kept side, cap the cut.
    let mut cap_triangles = 0;
    let mut capped_in_place = None;
    let mut cap_depth = 0.0;
    let mut rim_loops = Vec::new();
    let (mut plane, mut plane_raised) = (plane, plane_raised);
    let mut plane_lowered = 0.0;
    let mut notches = Vec::new();
    let mut skirt_creases: Vec<[u32; 2]> = Vec::new();
    if let Some(mut p) = plane {
        // A plane that passes a fold of the skin at just its height leaves an outline
        // that touches itself; ours then rises a fifth of h at a time (up to 2 h), judged
        // on the plane's cut of the surface before clipping once.
        let mut lift = 0.0;
        while auto_base && lift < 2.0 * h {
            let Some(at) = crate::surface::pinch::pinch(&crate::surface::pinch::plane_outline(&v, &f, p.origin, p.normal), 0.25 * h, h) else { break };
            log::info!("fix: the cut outline nearly touches itself at ({:.1}, {:.1}, {:.1}): base plane raised {}", at[0], at[1], at[2], g(0.2 * h));
            p = p.raised(0.2 * h);
            lift += 0.2 * h;
        }
        log::debug!("fix: pinch test done ({:.2} s)", clock.elapsed().as_secs_f64());
        if auto_base {
            let below = lowering(&base_rim_heights(&cleaned.v, base, &p), &p, &params.whole, h, extent);
            if below > 0.0 {
                log::info!("fix: base plane lowered {} to pass below every marker", g(below));
                p = p.raised(-below);
                plane_lowered = below;
                *lowered = true;
            }
        }
        match clip_at(&v, &f, &p, h, area) {
            // A rim too far from flat for any plane past it (a face mask: the plane keeps
            // the nose): capped where it is instead of refused, the whole scan kept.
            Err(FixError::PlaneSplits { kept, .. }) if auto_base => {
                log::info!("fix: a base plane past the open edge would keep only {:.0} % of the scan: the edge is capped where it is", 100.0 * kept);
                lap("clip", &mut clock);
                let made = crate::surface::rim_cap::cap_in_place(&mut v, &mut f, base, h)?;
                cap_triangles = made.triangles;
                cap_depth = made.depth;
                capped_in_place = Some(made.shape);
                rim_loops = vec![made.rim];
                plane = None;
                plane_raised = 0.0;
                lap("cap", &mut clock);
            }
            clipped => {
                let (piece, on, off) = clipped?;
                plane = Some(p);
                plane_raised += lift;
                v = piece.v;
                f = piece.f;
                lap("clip", &mut clock);
                let mut on = on;
                if !off.is_empty() {
                    let closed = crate::surface::notches::close_notches(&mut v, &mut f, &off, &p, h, CLIP_TOL * h)
                        .map_err(|e| FixError::Check(format!("after clipping, {e}")))?;
                    log::info!("fix: {} notches of the open edge above the plane closed down to it", closed.notches.len());
                    on.extend(closed.on_plane);
                    notches = closed.notches;
                    skirt_creases = closed.creases;
                }
                if !on.is_empty() {
                    cap_triangles = cap(&mut v, &mut f, &on, &p, h)?;
                }
                rim_loops = on;
                lap("cap", &mut clock);
            }
        }
    } else if !base.is_empty() {
        holes.extend(fill_holes(&mut v, &mut f, &[])?);
    }
    orient_outward(&v, &mut f);
    let closed = topology(v.len(), &f);
    if closed.boundary_edges > 0 || closed.non_manifold_edges > 0 {
        return Err(FixError::CapOpen { open: closed.boundary_edges, non_manifold: closed.non_manifold_edges });
    }
    let volume_closed = signed_volume(&v, &f);
    let angles_before = angle_report(&v, &f);

    // Remesh on the closed surface, the rim kept as a line.
    let mut rim: Vec<[u32; 2]> = rim_loops
        .iter()
        .flat_map(|l| {
            (0..l.len()).map(move |k| {
                let (a, b) = (l[k], l[(k + 1) % l.len()]);
                [a.min(b), a.max(b)]
            })
        })
        .collect();
    rim.extend(skirt_creases.iter().map(|&[a, b]| [a.min(b), a.max(b)]));
    if rim.is_empty() {
        // A closed scan's own creases (the cap's rim is the crease of a capped one).
        rim.extend(creases(&v, &f, 3.0 * h));
    }
    rim.sort_unstable();
    rim.dedup();
    let clock2 = Instant::now();
    // Curved places (the nipple) get shorter edges, so that chords stay within 0.05 h of
    // the surface; the curvature is read at scale 1.5 h, above the scan's noise. (Found
    // while the closest-point index is built, which holds one core.)
    let (on_surface, curvature) = rayon::join(|| Projector::new(&v, &f), || crate::geometry::features::curvature_sizes_apart(&v, &f, &rim, 1.5 * h, 0.05 * h));
    let on_surface = on_surface.ok_or(FixError::Empty)?;
    log::debug!("fix: closest-point index of {} triangles and curvature sizes ({:.2} s)", f.len(), clock2.elapsed().as_secs_f64());
    let on_rim = LineProjector::new(&v, &rim);
    let reference = Reference { surface: &on_surface, rim: &on_rim };
    let by_curvature = |x: P3| {
        let t = f[on_surface.project(x).triangle];
        t.iter().map(|&i| curvature[i as usize]).fold(f64::INFINITY, f64::min).max(h / 8.0)
    };
    let combined = |x: P3| size.map_or(h, |s| s(x)).min(by_curvature(x));
    // At a vertex the closest triangle is one of its own: where no vertex round it asks for
    // less than the size, the size holds without asking the closest-point index (most
    // vertices: 294k of the 1M-triangle phantom's projections otherwise).
    let mut ring_curvature = curvature.clone();
    for t in &f {
        let least = t.iter().map(|&i| curvature[i as usize]).fold(f64::INFINITY, f64::min);
        t.iter().for_each(|&i| ring_curvature[i as usize] = ring_curvature[i as usize].min(least));
    }
    let at_vertices: Vec<f64> = {
        use rayon::prelude::*;
        v.par_iter()
            .zip(&ring_curvature)
            .map(|(&x, &ring)| {
                let s = size.map_or(h, |s| s(x));
                if ring >= s {
                    s
                } else {
                    combined(x)
                }
            })
            .collect()
    };
    // Where the remeshed surface strays from the scan (a nipple sharper than the curvature
    // read at 1.5 h shows), the edges there are shortened and the surface remeshed again.
    let on_scan = scan_index.join().expect("building the scan's index does not panic").ok_or(FixError::Empty)?;
    let allowed = 0.1 * h + 4.0 * scan_noise;
    let mut refined = LocalSizes::new(h);
    let (rv, rf, remesh_report, volume, distance_to_scan_max, distance_to_scan_mean, (deviation, at_vertices, at_triangles)) = loop {
        let local = |x: P3| combined(x).min(refined.at(x));
        let at: Vec<f64> = if refined.is_empty() { at_vertices.clone() } else { v.iter().zip(&at_vertices).map(|(&x, &s)| s.min(refined.at(x))).collect() };
        let size: &(dyn Fn(P3) -> f64 + Sync) = &local;
        let (rv, mut rf, feat, remesh_report) = remesh(&v, &f, &rim, size, Some(at), &reference, params.iterations);
        orient_outward(&rv, &mut rf);
        lap("remesh", &mut clock);

        // Checks.
        let t = topology(rv.len(), &rf);
        if t.boundary_edges > 0 || t.non_manifold_edges > 0 || t.components != 1 {
            return Err(FixError::Check(format!("{} open edges, {} non-manifold edges, {} pieces", t.boundary_edges, t.non_manifold_edges, t.components)));
        }
        let volume = signed_volume(&rv, &rf);
        if volume <= 0.0 {
            return Err(FixError::Check(format!("the surface faces inward (volume {volume:.1})")));
        }
        let crossings = self_intersections(&rv, &rf);
        for &(a, b) in crossings.iter().take(3) {
            for j in [a, b] {
                let t = rf[j as usize];
                log::debug!("crossing triangle {j}: {:?}", t.map(|i| (i, feat[i as usize], rv[i as usize])));
            }
        }
        if let Some(&(a, _)) = crossings.first() {
            let at_rim = crossings.iter().any(|&(a, b)| [a, b].iter().any(|&j| rf[j as usize].iter().any(|&i| feat[i as usize])));
            return Err(FixError::Crossing { pairs: crossings.len(), at: triangle_centroid(&rv, rf[a as usize]), at_rim });
        }
        // Distance to the scan over the part kept: vertices and triangle centres of the fixed
        // surface whose closest point on the closed surface lies on the scan itself (not on
        // the cap or a patch).
        let centroids: Vec<P3> = rf.iter().map(|t| triangle_centroid(&rv, *t)).collect();
        let over_scan = |p: P3| on_scan.project(on_surface.project(p).point).distance <= 1e-6 * h;
        let at_vertices = deviation(&rv, &over_scan, &on_scan);
        let at_triangles = deviation(&centroids, &over_scan, &on_scan);
        let probes: Vec<P3> = rv.iter().chain(&centroids).copied().collect();
        let measured: Vec<f64> = at_vertices.iter().chain(&at_triangles).copied().collect();
        let summary = summarize(&measured, &probes, allowed);
        let (distance_to_scan_max, worst, distance_to_scan_mean) = (summary.max, summary.at, summary.mean);
        // The allowance: 0.1 h, plus the scan's own noise (a smooth surface cannot follow it).
        if distance_to_scan_max > allowed {
            let strays: Vec<P3> = measured.iter().zip(&probes).filter(|x| *x.0 > allowed).map(|x| *x.1).collect();
            if refined.rounds < REFINE_ROUNDS {
                let added = refined.add(&strays, &combined);
                log::info!(
                    "fix: the surface strays up to {} from the scan at {} places (at most {} allowed): edges there shortened ({added} places), remeshing again",
                    g(distance_to_scan_max),
                    strays.len(),
                    g(allowed)
                );
                continue;
            }
            return Err(FixError::Strays { distance: distance_to_scan_max, at: worst, allowed, noise: scan_noise });
        }
        break (rv, rf, remesh_report, volume, distance_to_scan_max, distance_to_scan_mean, (summary, at_vertices, at_triangles));
    };
    use rayon::prelude::*;
    let on_fixed = Projector::new(&rv, &rf).ok_or(FixError::Empty)?;
    // The scan's vertices in use (cleaning may leave dropped pieces' vertices unused) on
    // the kept side of the plane.
    let mut used = vec![false; cleaned.v.len()];
    cleaned.f.iter().flatten().for_each(|&i| used[i as usize] = true);
    // A skirted edge is the scan's own ragged edge, kept: its teeth finer than h are not
    // held to the check (a plane above the edge cuts them away with it).
    let skirted = (!skirt_creases.is_empty()).then(|| LineProjector::new(&v, &skirt_creases));
    let off_skirt = |x: &P3| skirted.as_ref().is_none_or(|line| crate::geometry::vec3::norm(crate::geometry::vec3::sub(line.project(*x), *x)) > h);
    let kept: Vec<P3> = cleaned.v.iter().zip(&used).filter(|&(x, &u)| u && plane.is_none_or(|p| p.height(*x) > 0.0) && off_skirt(x)).map(|(x, _)| *x).collect();
    let scan_to_fixed: Vec<(f64, P3)> = kept.par_iter().map(|&p| (on_fixed.project(p).distance, p)).collect();
    let scan_to_fixed_max = scan_to_fixed.iter().map(|x| x.0).fold(0.0, f64::max);
    // The other way: the kept scan near the fixed surface (a surface collapsed to a few
    // triangles, or missing a piece, is near the scan but misses most of it). Single
    // spikes of a raw scan are smoothed away, so up to 0.5 % of its vertices may be farther.
    let far: Vec<&(f64, P3)> = scan_to_fixed.iter().filter(|x| x.0 > allowed).collect();
    let scan_far_share = far.len() as f64 / scan_to_fixed.len().max(1) as f64;
    if scan_far_share > 0.005 {
        let &&(distance, at) = far.iter().max_by(|a, b| a.0.total_cmp(&b.0)).expect("far is not empty");
        return Err(FixError::Misses { share: scan_far_share, distance, at, allowed });
    }
    lap("checks", &mut clock);

    let mut out = SurfaceMesh::new(rv, rf);
    out.colour = transfer_colour(&cleaned, &on_scan, &out.v);
    lap("colour", &mut clock);
    let angles = angle_report(&out.v, &out.f);
    let report = FixReport {
        h,
        max_hole,
        input,
        clean: clean_report,
        plane: plane.map(|p| p.coefficients()),
        plane_raised,
        plane_lowered,
        notches,
        capped_in_place,
        cap_depth,
        loops: loop_info,
        cap_triangles,
        holes,
        remesh: remesh_report,
        output: Counts { vertices: out.v.len(), triangles: out.f.len() },
        angles_before,
        angles,
        distance_to_scan_max,
        distance_to_scan_mean,
        scan_to_fixed_max,
        scan_far_share,
        scan_noise,
        distance_allowed: allowed,
        refined_places: refined.places,
        deviation,
        deviation_at_vertices: at_vertices,
        deviation_at_triangles: at_triangles,
        scan: Some(std::sync::Arc::new(on_scan)),
        volume_closed,
        volume,
        volume_change_percent: 100.0 * (volume - volume_closed) / volume_closed,
        seconds,
    };
    Ok((out, report))
}

/// Vertices within this share of h of the plane are on it.
const CLIP_TOL: f64 = 2e-3;

/// How far to lower the plane `p` so that it passes `MARKER_CLEARANCE` h below every
/// marker of `whole` (centre, radius), as `fix_for_volume` judges a marker cut: its
/// centre less than a radius above the plane. A plane lowered at all goes at least an h
/// below the open edge's lowest point, and the edge is skirted down to it all round
/// (`notches`); but a plane that would go more than
/// `MAX_SKIRT` of the scan's size below the edge's lowest point (`rim`: the edge's heights
/// over `p`) is not lowered for the markers that need it.
fn lowering(rim: &[f64], p: &Plane, whole: &[(P3, f64)], h: f64, extent: f64) -> f64 {
    let lowest = rim.iter().copied().fold(0.0, f64::min);
    let floor = -lowest + MAX_SKIRT * extent;
    let needs: Vec<f64> = whole.iter().map(|&(c, r)| r + MARKER_CLEARANCE * h - p.height(c)).filter(|&x| x > 0.0).collect();
    log::debug!(
        "fix: {} markers below the plane, by {:?}; the open edge's lowest point {:.2} below it",
        needs.len(),
        needs.iter().map(|x| (x * 10.0).round() / 10.0).collect::<Vec<_>>(),
        -lowest
    );
    let need = needs.iter().copied().filter(|&x| x <= floor).fold(0.0, f64::max);
    if need > 0.0 {
        // Below the whole edge, by a full h: a skirt lower than h would leave a strip of skin
        // and skirt too narrow for a tet between its two creases (a family member with 25 mm
        // markers, h = 5, and a skirt up to 2.3 mm high kept tets of 8°).
        need.max(-lowest + h)
    } else {
        0.0
    }
}

/// Heights over `p` of the open edge's vertices.
fn base_rim_heights(v: &[P3], base: &[u32], p: &Plane) -> Vec<f64> {
    base.iter().map(|&i| p.height(v[i as usize])).collect()
}

/// How far below the open edge's lowest point an automatic plane may go for the markers
/// (a share of the scan's size).
const MAX_SKIRT: f64 = 0.1;

/// The clearance (in h) an automatic plane keeps below every marker.
const MARKER_CLEARANCE: f64 = 0.5;

/// Clips `(v, f)` at plane `p`, keeps the piece on its kept side without the triangles lying
/// in the plane, and splits its open edges into loops on the plane and loops off it.
#[allow(clippy::type_complexity)]
fn clip_at(v: &[P3], f: &[[u32; 3]], p: &Plane, h: f64, area: f64) -> Result<(SurfaceMesh, Vec<Vec<u32>>, Vec<Vec<u32>>), FixError> {
    let clock = std::time::Instant::now();
    let (cv, cf) = vtk::clip_plane(v, f, p.origin, p.normal)?;
    log::debug!("fix: VTK's clip ({:.2} s)", clock.elapsed().as_secs_f64());
    // Triangles lying in the plane belong to the cap's side: they go, and the cap covers
    // their place (else the cap would be stitched across them). They go before the
    // cleaning, which then mends what their going leaves (a vertex pinched between two
    // fans) and finds the pieces.
    let tol = CLIP_TOL * h;
    let cf: Vec<[u32; 3]> = cf.into_iter().filter(|t| !t.iter().all(|&i| p.height(cv[i as usize]).abs() <= tol)).collect();
    // The clip leaves points a hair apart where it passes next to a vertex: merged.
    let clipped_area: f64 = cf.iter().map(|t| triangle_area(&cv, *t)).sum();
    let (piece, _) = crate::surface::clean::clean_within(&SurfaceMesh::new(cv, cf), 1e-3 * h);
    // A plane past the deepest point of a rim that is far from flat (a face mask) cuts
    // the scan into pieces, and keeping the largest would silently lose the rest.
    let piece_area: f64 = piece.f.iter().map(|t| triangle_area(&piece.v, *t)).sum();
    if piece_area < 0.99 * clipped_area {
        return Err(FixError::PlaneSplits { plane: p.coefficients(), kept: piece_area / area, lost: (clipped_area - piece_area) / area });
    }
    if piece.f.is_empty() {
        return Err(FixError::NothingKept(p.coefficients()));
    }
    let (on, off): (Vec<Vec<u32>>, Vec<Vec<u32>>) =
        boundary_loops(&piece.v, &piece.f).into_iter().partition(|l| l.iter().all(|&i| p.height(piece.v[i as usize]).abs() <= tol));
    Ok((piece, on, off))
}

/// Sharp creases (faces meeting at more than 60°) that run at least `min_length`: a scan's
/// cut edge, not its noise.
fn creases(v: &[P3], f: &[[u32; 3]], min_length: f64) -> Vec<[u32; 2]> {
    let edges = crate::geometry::features::sharp_edges(v, f, 60.0);
    let mut lines = crate::geometry::topology::UnionFind::new(v.len());
    for &(a, b) in &edges {
        lines.union(a as usize, b as usize);
    }
    let mut length: crate::hash::HashMap<usize, f64> = crate::hash::HashMap::default();
    for &(a, b) in &edges {
        *length.entry(lines.find(a as usize)).or_insert(0.0) += norm(sub(v[a as usize], v[b as usize]));
    }
    edges.into_iter().filter(|&(a, _)| length[&lines.find(a as usize)] >= min_length).map(|(a, b)| [a, b]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box whose bottom lies at height `z0`, each face a fan of 4 triangles round
    /// its centre.
    fn box_on_the_plane(z0: f64) -> (Vec<P3>, Vec<[u32; 3]>) {
        let quads: [[P3; 4]; 6] = [
            [[-1.0, -1.0, 0.0], [-1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [1.0, -1.0, 0.0]],
            [[-1.0, -1.0, 2.0], [1.0, -1.0, 2.0], [1.0, 1.0, 2.0], [-1.0, 1.0, 2.0]],
            [[-1.0, -1.0, 0.0], [-1.0, -1.0, 2.0], [-1.0, 1.0, 2.0], [-1.0, 1.0, 0.0]],
            [[1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 1.0, 2.0], [1.0, -1.0, 2.0]],
            [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, -1.0, 2.0], [-1.0, -1.0, 2.0]],
            [[-1.0, 1.0, 0.0], [-1.0, 1.0, 2.0], [1.0, 1.0, 2.0], [1.0, 1.0, 0.0]],
        ];
        let mut v: Vec<P3> = Vec::new();
        let index = |p: P3, v: &mut Vec<P3>| match v.iter().position(|q| *q == p) {
            Some(i) => i as u32,
            None => {
                v.push(p);
                (v.len() - 1) as u32
            }
        };
        let mut f = Vec::new();
        for q in quads.map(|q| q.map(|p| if p[2] == 0.0 { [p[0], p[1], z0] } else { p })) {
            let centre = [0, 1, 2].map(|k| q.iter().map(|p| p[k]).sum::<f64>() / 4.0);
            let c = index(centre, &mut v);
            for k in 0..4 {
                let (a, b) = (index(q[k], &mut v), index(q[(k + 1) % 4], &mut v));
                f.push([c, a, b]);
            }
        }
        (v, f)
    }

    #[test]
    fn the_clip_drops_the_triangles_lying_in_the_plane_and_leaves_their_outline_open_on_it() {
        // The bottom a thousandth of h above the plane: VTK keeps it, and it lies in the
        // plane within the clip's tolerance (VTK itself drops a face exactly in the plane).
        let (v, f) = box_on_the_plane(1e-3);
        assert_eq!((v.len(), f.len()), (14, 24));
        let area: f64 = f.iter().map(|t| triangle_area(&v, *t)).sum();
        let plane = Plane { origin: [0.0; 3], normal: [0.0, 0.0, 1.0] };
        let (piece, on, off) = clip_at(&v, &f, &plane, 1.0, area).expect("the box clips");
        // The bottom's 4 triangles go, and its centre with them; the sides and top stay.
        assert_eq!(piece.f.len(), 20);
        assert_eq!(piece.v.len(), 13);
        assert!(piece.f.iter().all(|t| t.iter().any(|&i| piece.v[i as usize][2] > 0.01)));
        // One open loop, the bottom's square, on the plane; none off it.
        assert_eq!(on.len(), 1, "{on:?}");
        assert_eq!(on[0].len(), 4);
        assert!(off.is_empty(), "{off:?}");
    }

    #[test]
    fn the_plane_is_lowered_below_every_marker_and_a_full_h_below_the_edge() {
        let p = Plane { origin: [0.0; 3], normal: [0.0, 0.0, 1.0] };
        // The open edge 1-3 below the plane; h = 2, a scan 100 across (so at most 10 below
        // the edge's lowest point).
        let rim = [-1.0, -2.0, -3.0];
        let (h, extent) = (2.0, 100.0);
        // Markers of radius 5 standing clear of the plane (centre 7 up): not lowered.
        assert_eq!(lowering(&rim, &p, &[([0.0, 0.0, 7.0], 5.0)], h, extent), 0.0);
        // One reaching 1 below it (centre 4 up): at least h below the edge's lowest point.
        assert_eq!(lowering(&rim, &p, &[([0.0, 0.0, 7.0], 5.0), ([9.0, 0.0, 4.0], 5.0)], h, extent), 3.0 + h);
        // One far below (its foot 7 below the edge, with the clearance 8): the plane goes there.
        assert_eq!(lowering(&rim, &p, &[([0.0, 0.0, -5.0], 5.0)], h, extent), 11.0);
        // One beyond reach (more than 10 below the edge's lowest point) is left to be cut,
        // and the plane is lowered only for the others.
        assert_eq!(lowering(&rim, &p, &[([0.0, 0.0, -20.0], 5.0)], h, extent), 0.0);
        assert_eq!(lowering(&rim, &p, &[([0.0, 0.0, -20.0], 5.0), ([9.0, 0.0, 4.0], 5.0)], h, extent), 5.0);
    }
}
