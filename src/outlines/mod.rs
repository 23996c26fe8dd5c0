//! Electrode outlines drawn into the fixed surface (surface in, tagged surface out), and
//! the thin triangles along them mended. The volume stage takes the tagged surface.

pub mod contour_snap;
pub mod outline_smoothing;

use crate::geometry::level_set::{LevelSet, LevelSetError};
use crate::geometry::rings::outline_rings;
use crate::geometry::vec3::P3;
use crate::mesh::{Electrode, SurfaceMesh, TaggedSurface};

/// Why the outlines could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutlineError {
    /// The spacing is not a positive length.
    #[error("the outlines' spacing h = {0} must be a positive length")]
    Spacing(f64),
    /// The surface has no inside.
    #[error(transparent)]
    Surface(#[from] LevelSetError),
    /// An electrode's centre is farther from the surface than its radius.
    #[error("electrode {id}'s centre lies {distance:.3} from the surface, more than its radius ({radius}): the electrodes are not on this surface (another scan's, or in other units?); nothing was written")]
    ElectrodeOff {
        /// Its ID.
        id: u32,
        /// Its centre's distance from the surface.
        distance: f64,
        /// Its radius.
        radius: f64,
    },
}

/// Draws each electrode's outline into the closed `surface` with the surface's own vertices
/// and edges at spacing about `h` (the rings of `geometry::rings`), then mends the thin
/// triangles the drawing leaves along the outlines (each the foot of a poor tet).
pub fn draw_outlines(surface: &SurfaceMesh, electrodes: &[Electrode], h: f64) -> Result<TaggedSurface, OutlineError> {
    if !(h > 0.0 && h.is_finite()) {
        return Err(OutlineError::Spacing(h));
    }
    let level_set = LevelSet::new(&surface.v, &surface.f)?;
    if let Some((e, distance)) = electrodes.iter().map(|e| (e, level_set.distance(e.centre).abs())).find(|(e, d)| *d > e.radius) {
        return Err(OutlineError::ElectrodeOff { id: e.id, distance, radius: e.radius });
    }
    let mut d = contour_snap::draw_contours(surface, &outline_rings(&level_set, electrodes, h), 0.7 * h);
    log::info!(
        "outlines: {} of {} electrode outlines drawn with the surface's vertices and edges (the others tagged by distance from the centre)",
        d.exact.iter().filter(|x| **x).count(),
        d.exact.len()
    );
    let creases = crate::geometry::features::sharp_edges(&d.surface.v, &d.surface.f, 60.0);
    let mended = outline_smoothing::mend_round_outlines(&mut d.surface, &d.face_electrode, &creases, &|q: P3| level_set.query(q).1);
    log::info!("outlines: triangles round the outlines mended: {} flips, {} vertex moves", mended.flips, mended.moves);
    Ok(d)
}
