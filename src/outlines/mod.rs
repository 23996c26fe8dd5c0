//! Electrode outlines drawn into the fixed surface (surface in, tagged surface out), and
//! the thin triangles along them mended.

pub mod contour_snap;
pub mod outline_smoothing;
pub mod rings;

use crate::geometry::level_set::LevelSet;
use crate::geometry::vec3::P3;
use crate::mesh::{Electrode, SurfaceMesh, TaggedSurface};

/// Draws each electrode's outline into `surface` (whose signed distance is `level_set`) with
/// the surface's own vertices and edges at spacing about `h`, then mends the thin triangles
/// the drawing leaves along the outlines (each the foot of a poor tet).
pub fn draw_outlines(surface: &SurfaceMesh, level_set: &LevelSet, electrodes: &[Electrode], h: f64) -> TaggedSurface {
    let mut d = contour_snap::draw_contours(surface, &rings::outline_rings(level_set, electrodes, h), 0.7 * h);
    log::info!(
        "volume: {} of {} electrode outlines drawn with the surface's vertices and edges (the others tagged by distance from the centre)",
        d.exact.iter().filter(|x| **x).count(),
        d.exact.len()
    );
    let creases = crate::geometry::features::sharp_edges(&d.surface.v, &d.surface.f, 60.0);
    let mended = outline_smoothing::mend_round_outlines(&mut d.surface, &d.face_electrode, &creases, &|q: P3| level_set.query(q).1);
    log::info!("volume: triangles round the outlines mended: {} flips, {} vertex moves", mended.flips, mended.moves);
    d
}
