//! The stages in order. So far: the phantom scan → read back → checked → surface for
//! ParaView; surface fixing, electrode detection and volume meshing join as they land.

use std::path::{Path, PathBuf};

use crate::electrodes::detect::{detect, Options};
use crate::electrodes::overlay::overlay;
use crate::electrodes::positions::from_positions;
use crate::electrodes::set::{ElectrodeSet, Expect};
use crate::info::{info, Info};
use crate::io::electrodes_json::write_electrodes;
use crate::io::texture::ImageFormat;
use crate::io::{read_surface, Field};
use crate::phantom::{self, sample, Params};
use crate::progress::Stage;

#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error(transparent)]
    Phantom(#[from] phantom::PhantomError),
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    #[error(transparent)]
    Detect(#[from] crate::electrodes::detect::DetectError),
    #[error("{}: electrodes incomplete: {why} (electrodes.json lists what was found, marked incomplete)", scan.display())]
    Incomplete { scan: PathBuf, why: String },
}

/// What `eitmesh electrodes` is asked for.
#[derive(Debug, Clone)]
pub struct ElectrodeJob {
    pub scan: PathBuf,
    pub texture: Option<PathBuf>,
    pub out: PathBuf,
    pub png: Option<PathBuf>,
    pub diameter: f64,
    pub expect: Expect,
    /// Electrode centres from a file instead of detection.
    pub from: Option<PathBuf>,
}

/// Finds the electrodes of a scan (from its markers, or from a positions file), writes
/// electrodes.json (and the overlay), and fails if what was expected is not all there.
pub fn electrodes(job: &ElectrodeJob) -> Result<ElectrodeSet, PipelineError> {
    let stage = Stage::start("read scan");
    let scan = read_surface(&job.scan, job.texture.as_deref())?;
    stage.finish(format!("{} vertices, {} triangles", scan.v.len(), scan.f.len()));
    let set = match &job.from {
        Some(csv) => {
            let stage = Stage::start("electrode positions");
            let found = from_positions(&scan, csv, job.diameter)?;
            stage.finish(format!("{} centres from {} snapped to the surface", found.len(), csv.display()));
            ElectrodeSet::new(found, Vec::new(), "mm", &job.expect)
        }
        None => {
            let stage = Stage::start("detect markers");
            let det = detect(&scan, &Options { diameter: job.diameter, pixel: None })?;
            stage.finish(format!(
                "{} identified, {} rejected ({}×{} px projection)",
                det.electrodes.len(),
                det.rejected.len(),
                det.image.width,
                det.image.height
            ));
            if let Some(png) = &job.png {
                crate::io::texture::write_image(png, &overlay(&det), ImageFormat::Png)?;
            }
            ElectrodeSet::new(det.electrodes, det.rejected, "mm", &job.expect)
        }
    };
    for r in &set.rejected {
        log::warn!("marker at [{:.1}, {:.1}, {:.1}] rejected ({}): {}", r.centre[0], r.centre[1], r.centre[2], r.colours_read, r.reason);
    }
    write_electrodes(&job.out, &set)?;
    match set.shortfall(&job.expect) {
        Some(why) => Err(PipelineError::Incomplete { scan: job.scan.clone(), why }),
        None => Ok(set),
    }
}

/// What the demo made.
#[derive(Debug, Clone)]
pub struct DemoSummary {
    pub files: Vec<PathBuf>,
    pub scan: Info,
    pub electrodes: usize,
}

/// Writes the built-in phantom scan to `out`, reads it back as a user's scan would be read,
/// and writes `scan.vtp` (colour per vertex, and the truth's electrode ID under each marker).
pub fn demo(out: &Path, seed: u64) -> Result<DemoSummary, PipelineError> {
    let stage = Stage::start("phantom");
    let ph = phantom::generate(&Params { seed, ..Params::default() })?;
    let mut files = phantom::write(&ph, out, ImageFormat::Png, false)?;
    stage.finish(format!("{} triangles, {} markers, {} holes", ph.scan.f.len(), ph.truth.electrodes.len(), ph.truth.holes.len()));

    let stage = Stage::start("read scan");
    let mut scan = read_surface(&out.join("scan.obj"), None)?;
    let scan_info = info(&scan);
    stage.finish(format!(
        "{} vertices, {} triangles, {} boundary loops, {} non-manifold edges",
        scan_info.vertices, scan_info.triangles, scan_info.boundary_loops, scan_info.non_manifold_edges
    ));

    let stage = Stage::start("surface for ParaView");
    let img = &scan.texture.as_ref().expect("the phantom is textured").image;
    let uv = scan.uv.as_ref().expect("the phantom has UVs");
    let mut colour = vec![[0u8; 3]; scan.v.len()];
    for (t, tri) in scan.f.iter().enumerate() {
        for k in 0..3 {
            colour[tri[k] as usize] = sample(img, uv[t][k]);
        }
    }
    let electrode: Vec<i32> = scan
        .v
        .iter()
        .map(|p| {
            ph.truth
                .electrodes
                .iter()
                .find(|e| (0..3).map(|k| (p[k] - e.centre[k]).powi(2)).sum::<f64>() <= e.radius * e.radius)
                .map_or(0, |e| e.id as i32)
        })
        .collect();
    scan.colour = Some(colour);
    let vtp = out.join("scan.vtp");
    crate::io::vtp::write_vtp(&vtp, &scan, &[Field::i32("electrode", electrode)], &[])?;
    files.push(vtp);
    stage.finish("scan.vtp with colour and electrode point data");
    Ok(DemoSummary { files, scan: scan_info, electrodes: ph.truth.electrodes.len() })
}
