//! Why the volume stage gives no mesh.

use crate::geometry::level_set::LevelSetError;
use crate::volume::spring::SpringError;
use crate::volume::validate::ValidationError;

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
    #[error("h = {h} gives at least {nodes:.1e} nodes (about {} GiB at {BYTES_PER_TET} bytes a tet, with the sizes' table), more than {limit}: give a larger --h (lengths are in the surface's units); nothing was written", crate::memory::gib_text(*gib))]
    TooLarge { h: f64, nodes: f64, gib: f64, limit: String },
    #[error("electrode {id}'s centre lies {distance:.3} from the surface, more than its radius ({radius}): the electrodes are not on this surface (another scan's, or in other units?); nothing was written")]
    ElectrodeOff { id: u32, distance: f64, radius: f64 },
    #[error("the spring mesher did not settle: after {iterations} iterations {:.0} % of its {tets} tets are flat (radius ratio under {UNSETTLED_RADIUS_RATIO}); nothing was written. Check that the surface is closed and smooth at this h (try a larger --h), and report the input if it is", 100.0 * share)]
    Unsettled { share: f64, tets: usize, iterations: usize },
}

/// Radius ratio under which a tet of the spring's output counts as flat.
pub(crate) const UNSETTLED_RADIUS_RATIO: f64 = 0.1;

/// Share of flat tets past which the spring counts as come apart. A settled one leaves
/// 0.15-0.18 % (phantom seeds 1-3), 0.13 % (the phantom at the paper's size), 0.08 %
/// (NNscalp fixed, with `--fixed-surface`).
pub(crate) const UNSETTLED_SHARE: f64 = 0.1;

/// Peak bytes per tet of the whole run, with a margin over the measured (`/usr/bin/time -v
/// eitmesh run` at the paper's size: docs/benchmarks.md).
pub(crate) const BYTES_PER_TET: f64 = 800.0;
