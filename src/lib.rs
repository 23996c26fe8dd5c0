//! eitmesh: patient-specific tetrahedral meshes for breast EIT from optical 3D scans.
//!
//! Data flows one way through plain types ([`mesh`]): a scan ([`SurfaceMesh`]) is fixed
//! into a closed surface ([`fix_surface`]), its electrode markers are found ([`detect`]) and
//! gathered in an [`ElectrodeSet`], their outlines are drawn into the surface
//! ([`TaggedSurface`]), and the volume is meshed ([`mesh_volume`]) into a [`TetMesh`] that
//! [`io`] writes for ParaView, Gmsh and the solvers. [`run`] does all of it, as
//! `eitmesh run` does:
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("eitmesh-doc-{}", std::process::id()));
//! // A synthetic hand-held scan with 32 markers, as a scanner writes it.
//! let scan = eitmesh::phantom::generate(&eitmesh::phantom::Params::default())?;
//! eitmesh::phantom::write(&scan, &dir, eitmesh::ImageFormat::Png, false)?;
//! // The whole pipeline, every output into dir/out.
//! let done = eitmesh::run(&eitmesh::RunJob::new(dir.join("scan.obj"), dir.join("out")))?;
//! assert_eq!(done.electrodes.electrodes.len(), 32);
//! assert!(done.mesh.quality.radius_ratio_mean >= 0.9);
//! assert!(dir.join("out").join("mesh.msh").exists());
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The modules are the stages, one folder each (`surface`, `electrodes`, `outlines`,
//! `volume`), standing on [`geometry`] and [`mesh`]; their items are public for the tests
//! and the benchmarks, and documented in the source.

#![warn(missing_docs)]

#[doc(hidden)]
pub mod bench;
#[doc(hidden)]
pub mod bridge;
#[doc(hidden)]
pub mod electrodes;
#[doc(hidden)]
pub mod format;
#[doc(hidden)]
pub mod forward;
pub mod geometry;
#[doc(hidden)]
pub mod hash;
#[doc(hidden)]
pub mod info;
pub mod io;
#[doc(hidden)]
pub mod memory;
pub mod mesh;
#[doc(hidden)]
pub mod outlines;
pub mod phantom;
#[doc(hidden)]
pub mod pipeline;
#[doc(hidden)]
pub mod progress;
/// Temporary files removed when a command is stopped by a signal.
pub mod signals;
#[doc(hidden)]
pub mod report;
#[doc(hidden)]
pub mod surface;
#[cfg(test)]
mod testing;
#[doc(hidden)]
pub mod volume;

pub use electrodes::detect::{detect, DetectError, Detection, Options as DetectOptions};
pub use io::texture::ImageFormat;
pub use io::{read_surface, write_surface, IoError};
pub use mesh::{Electrode, ElectrodeSet, Expect, Rejected, SurfaceMesh, TaggedSurface, TetMesh};
pub use outlines::draw_outlines;
pub use pipeline::{run, PipelineError, RunJob, RunSummary};
pub use surface::fix::{fix as fix_surface, FixError, FixParams, FixReport, PlaneChoice};
pub use volume::mesher::{mesh_volume, MeshError, MeshParams, MeshReport, VolumeMesh};
