//! The stages in order. So far: the phantom scan → read back → checked → surface for
//! ParaView; surface fixing, electrode detection and volume meshing join as they land.

use std::path::{Path, PathBuf};

use crate::electrodes::detect::{detect, detect_any_size, Detection, Options};
use crate::electrodes::given::{check_given, check_set};
use crate::electrodes::positions::from_positions;
use crate::info::{info, Info};
use crate::io::electrodes_json::write_electrodes;
use crate::io::texture::ImageFormat;
use crate::io::{read_surface, Field, IoError};
use crate::mesh::{ElectrodeSet, Expect};
use crate::phantom::{self, Params};
use crate::progress::Stage;

#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error(transparent)]
    Phantom(#[from] phantom::PhantomError),
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    #[error(transparent)]
    Detect(#[from] crate::electrodes::detect::DetectError),
    #[error(transparent)]
    Mesh(#[from] crate::volume::mesher::MeshError),
    #[error("{}: {source}", scan.display())]
    Fix { scan: PathBuf, source: crate::surface::fix::FixError },
    #[error("{}: electrodes incomplete: {why} (electrodes.json lists what was found, marked incomplete)", scan.display())]
    Incomplete { scan: PathBuf, why: String },
    #[error("{}: {source}. The surface's nodes were sliding (the `mesh` default); if the surface is remeshed already (as `eitmesh fix` writes it), add --fixed-surface to keep its vertices as the boundary, as `run` does; if not, fix it first (`eitmesh fix SURFACE --out fixed.vtp`) and mesh that with --fixed-surface", surface.display())]
    Sliding { surface: PathBuf, source: crate::volume::validate::ValidationError },
    #[error("{}: {source}. The surface's own vertices and triangles were the boundary (--fixed-surface), which wants a surface remeshed evenly, as `eitmesh fix` writes it: fix it first (`eitmesh fix SURFACE --out fixed.vtp`) and mesh that, or leave out --fixed-surface to let the boundary nodes slide on it", surface.display())]
    Fixed { surface: PathBuf, source: crate::volume::validate::ValidationError },
    #[error("{}: no electrode marker identified ({rejected} rejected; the overlay image shows what was seen): an EIT mesh wants its electrodes. Check the texture and --diameter, or give the electrode centres with --from positions.csv (x,y,z[,id] per line){units}", scan.display())]
    NoElectrodes { scan: PathBuf, rejected: usize, units: String },
    #[error("{}: {source}", surface.display())]
    MeshOf { surface: PathBuf, source: crate::volume::mesher::MeshError },
    #[error("{}: {why}", electrodes.display())]
    Given { electrodes: PathBuf, why: String },
    #[error("{}: forward solve: {source}", model.display())]
    Forward { model: PathBuf, source: crate::forward::CemError },
}

/// What `eitmesh electrodes` is asked for.
#[derive(Debug, Clone)]
pub struct ElectrodeJob {
    pub scan: PathBuf,
    pub texture: Option<PathBuf>,
    pub out: PathBuf,
    pub png: Option<PathBuf>,
    /// Marker diameter, mm; `None`: measured from the markers.
    pub diameter: Option<f64>,
    pub expect: Expect,
    /// Electrode centres from a file instead of detection.
    pub from: Option<PathBuf>,
}

/// Finds the electrodes of a scan (from its markers, or from a positions file), writes
/// electrodes.json (and the overlay), and fails if what was expected is not all there.
pub fn electrodes(job: &ElectrodeJob) -> Result<ElectrodeSet, PipelineError> {
    for path in std::iter::once(&job.out).chain(&job.png) {
        crate::io::atomic::check_writable(path)?;
    }
    let stage = Stage::start("read scan");
    let scan = read_surface(&job.scan, job.texture.as_deref())?;
    stage.finish(format!("{} vertices, {} triangles", scan.v.len(), scan.f.len()));
    let mut set = match &job.from {
        Some(csv) => {
            let stage = Stage::start("electrode positions");
            let found = from_positions(&scan, csv, job.diameter.unwrap_or(STANDARD_DIAMETER))?;
            check_set(&scan, &found).map_err(|why| PipelineError::Given { electrodes: csv.clone(), why })?;
            stage.finish(format!("{} centres from {} snapped to the surface", found.len(), csv.display()));
            ElectrodeSet::new(found, Vec::new(), "mm", &job.expect)
        }
        None => {
            let (det, _) = detect_markers(&scan, job.diameter)?;
            if let Some(png) = &job.png {
                write_overlay(png, &det)?;
            }
            ElectrodeSet::new(det.electrodes, det.rejected, "mm", &job.expect)
        }
    };
    for r in &set.rejected {
        log::warn!("marker at [{:.1}, {:.1}, {:.1}] rejected ({}): {}", r.centre[0], r.centre[1], r.centre[2], r.colours_read, r.reason);
    }
    // No marker at all is never complete, whatever was expected.
    set.complete &= !set.electrodes.is_empty();
    write_electrodes(&job.out, &set)?;
    if set.electrodes.is_empty() && job.from.is_none() {
        return Err(PipelineError::NoElectrodes { scan: job.scan.clone(), rejected: set.rejected.len(), units: units_hint(&scan) });
    }
    match set.shortfall(&job.expect) {
        Some(why) => Err(PipelineError::Incomplete { scan: job.scan.clone(), why }),
        None => Ok(set),
    }
}

/// The marker diameter (mm) of the standard (`markers.md`), where none is given or readable.
pub const STANDARD_DIAMETER: f64 = 10.0;

/// A scan this many units across or less is small for a breast in mm (80-400 mm).
const SMALL_FOR_MM: f64 = 50.0;

/// A sentence for an error when the scan is too small to be in mm (a scan in cm or m shows
/// markers too small to read).
fn units_hint(scan: &crate::mesh::SurfaceMesh) -> String {
    let across = scan.bounding_box().map_or(0.0, |(lo, hi)| (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt());
    if across > 0.0 && across < SMALL_FOR_MM {
        format!(". The scan is {} units across, small for a breast in mm (80-400 mm): if it is in cm or m, scale it to mm first (lengths are kept in the file's units)", crate::format::g(across))
    } else {
        String::new()
    }
}

/// Detects the markers at `diameter`, or at the size measured from them where it is not
/// given; returns the detection and the diameter it was made at.
fn detect_markers(scan: &crate::mesh::SurfaceMesh, diameter: Option<f64>) -> Result<(Detection, f64), PipelineError> {
    let stage = Stage::start("detect markers");
    let (det, diameter, how) = match diameter {
        Some(d) => (detect(scan, &Options { diameter: d, pixel: None })?, d, "given"),
        None => match detect_any_size(scan)? {
            (det, Some(d)) => (det, d, "measured"),
            (det, None) => (det, STANDARD_DIAMETER, "the standard's: no marker readable at any size"),
        },
    };
    stage.finish(format!(
        "{} identified, {} rejected; markers of {diameter} mm ({how}); {}×{} px projection",
        det.electrodes.len(),
        det.rejected.len(),
        det.image.width,
        det.image.height
    ));
    Ok((det, diameter))
}

/// What the demo made.
#[derive(Debug, Clone)]
pub struct DemoSummary {
    pub files: Vec<PathBuf>,
    pub scan: Info,
    pub electrodes: usize,
    pub run: RunSummary,
}

/// The full pipeline on the built-in phantom: writes the synthetic scan (and truth.json) to
/// `out`, then runs `run` on it as on a user's scan: markers, fixed surface, volume mesh.
pub fn demo(out: &Path, seed: u64) -> Result<DemoSummary, PipelineError> {
    let stage = Stage::start("phantom");
    let ph = phantom::generate(&Params { seed, ..Params::default() })?;
    let mut files = phantom::write(&ph, out, ImageFormat::Png, false)?;
    stage.finish(format!("{} triangles, {} markers, {} holes", ph.scan.f.len(), ph.truth.electrodes.len(), ph.truth.holes.len()));
    let scan_info = info(&ph.scan);
    let job = RunJob { expect: Expect::Count(ph.truth.electrodes.len()), ..RunJob::new(out.join("scan.obj"), out) };
    let run = run(&job)?;
    files.extend(run.files.iter().cloned());
    Ok(DemoSummary { files, scan: scan_info, electrodes: ph.truth.electrodes.len(), run })
}

/// How the mesh files are written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputOptions {
    /// mesh.msh's version.
    pub msh: crate::io::msh::MshVersion,
    /// Units of mesh.vtu, boundary.vtp and mesh.msh (fwd_model.mat and mesh_pyeit.npz are
    /// always in metres).
    pub units: crate::mesh::Units,
    /// Contact impedance written into fwd_model.mat, Ω·m².
    pub z_contact: f64,
    /// Check the mesh by the forward solve (report.json's `forward`).
    pub forward_check: bool,
}

/// EIDORS's default contact impedance (`gmsh_mk_fwd_model`), Ω·m².
pub const Z_CONTACT: f64 = 0.01;

impl Default for OutputOptions {
    fn default() -> Self {
        OutputOptions { msh: crate::io::msh::MshVersion::V22, units: crate::mesh::Units::Mm, z_contact: Z_CONTACT, forward_check: true }
    }
}

/// The files [`write_mesh_outputs`] writes, in its order.
const MESH_OUTPUTS: [&str; 10] =
    ["mesh.vtu", "boundary.vtp", "mesh.msh", "electrodes.json", "report.json", "quality.png", "fwd_model.mat", "mesh_pyeit.npz", "electrodes.vtp", "report.html"];

/// The files `run` writes besides them.
const RUN_OUTPUTS: [&str; 4] = ["overlay.png", "fixed.vtp", "fix.json", "deviation.png"];

/// Writes a checked volume mesh and its companions into `dir`: mesh.vtu, boundary.vtp,
/// mesh.msh, fwd_model.mat (EIDORS), mesh_pyeit.npz (pyEIT), electrodes.json,
/// electrodes.vtp, report.json, quality.png.
pub fn write_mesh_outputs(
    dir: &Path,
    vm: &crate::volume::mesher::VolumeMesh,
    electrodes: &ElectrodeSet,
    options: &OutputOptions,
) -> Result<Vec<PathBuf>, PipelineError> {
    write_mesh_outputs_from(dir, vm, electrodes, options, Provenance::default())
}

/// Where a mesh came from, for its report: `run`'s fixed surface, with its fix (whose scan
/// the boundary's deviation is measured against).
#[derive(Debug, Default)]
pub struct Provenance<'a> {
    pub fixed: Option<(&'a crate::mesh::SurfaceMesh, &'a crate::surface::fix::FixReport)>,
    /// The scan's closest points (taken from the fix's report, so that they are freed as
    /// soon as the boundary is measured, before the forward check's peak).
    pub scan: Option<std::sync::Arc<crate::geometry::projector::Projector>>,
}

/// [`write_mesh_outputs`] for a mesh of `from`.
pub fn write_mesh_outputs_from(
    dir: &Path,
    vm: &crate::volume::mesher::VolumeMesh,
    electrodes: &ElectrodeSet,
    options: &OutputOptions,
    from: Provenance,
) -> Result<Vec<PathBuf>, PipelineError> {
    std::fs::create_dir_all(dir).map_err(|source| crate::io::IoError::Write { path: dir.into(), source })?;
    let m = &vm.mesh;
    let mut node_electrode = vec![0i32; m.p.len()];
    for (f, &tag) in m.faces.iter().zip(&m.face_tag) {
        if tag != 0 {
            for &i in f {
                node_electrode[i as usize] = tag;
            }
        }
    }
    let files = MESH_OUTPUTS.map(|f| dir.join(f));
    let meta = crate::mesh::MeshMeta { units: options.units, h: vm.report.h, seed: vm.report.seed };
    let scaled;
    let written = if options.units == crate::mesh::Units::Mm {
        m
    } else {
        scaled = crate::mesh::TetMesh { p: m.p.iter().map(|p| p.map(|x| x * meta.scale())).collect(), ..m.clone() };
        &scaled
    };
    // The boundary's distance to the scan, where the fixed surface under it stands for the
    // scan (in mm, as the scan).
    let Provenance { fixed: from_fixed, scan } = from;
    let nodes = boundary_nodes(m);
    let boundary_deviation = from_fixed.zip(scan.as_ref()).and_then(|((surface, fix), scan)| {
        let on_fixed = crate::geometry::projector::Projector::new(&surface.v, &surface.f)?;
        let reference = crate::geometry::deviation::ScanReference {
            scan,
            fixed: &on_fixed,
            fixed_f: &surface.f,
            fixed_at_vertices: &fix.deviation_at_vertices,
            fixed_at_triangles: &fix.deviation_at_triangles,
        };
        let points: Vec<[f64; 3]> = nodes.iter().map(|&i| m.p[i as usize]).collect();
        let d = crate::geometry::deviation::deviation_from(&reference, &points);
        let summary = crate::geometry::deviation::summarize(&d, &points, fix.deviation.allowed);
        Some((d, summary))
    });
    drop(scan);
    // Without electrodes there is nothing for a solver: no model, no check.
    let model = (!electrodes.electrodes.is_empty())
        .then(|| crate::mesh::EitModel::new(m, &electrodes.electrodes, crate::mesh::Units::M.from_mm(), options.z_contact))
        .transpose()
        .map_err(|e| crate::io::IoError::Write { path: files[6].clone(), source: std::io::Error::other(format!("no EIT model: {e}")) })?;
    if model.is_none() {
        log::info!("no electrodes: fwd_model.mat, mesh_pyeit.npz and the forward check are left out");
        // Those of an earlier mesh in this folder would no longer match it.
        for f in &files[6..8] {
            if f.exists() {
                std::fs::remove_file(f).map_err(|source| crate::io::IoError::Write { path: f.clone(), source })?;
            }
        }
    }
    let forward = match &model {
        Some(model) if options.forward_check => {
            let stage = Stage::start("forward check");
            let check = crate::forward::check::forward_check(model, crate::forward::ForwardParams::default().sigma)
                .map_err(|source| PipelineError::Forward { model: files[6].clone(), source })?;
            stage.finish(format!("reciprocity error {:.1e}; {}", check.reciprocity_error, check.verdict));
            Some(check)
        }
        _ => None,
    };
    // The mesh's two large files are written side by side.
    let (vtu, rest) = rayon::join(
        || -> Result<(), PipelineError> {
            crate::io::vtu::write_vtu_with(
                &files[0],
                written,
                &[Field::i32("electrode", node_electrode)],
                &[Field::f64("radius_ratio", 1, vm.radius_ratio.clone()), Field::f64("min_dihedral", 1, vm.min_dihedral.clone())],
                Some(&meta),
            )?;
            Ok(())
        },
        || -> Result<(), PipelineError> {
            crate::io::msh::write_msh(&files[2], m, &electrodes.electrodes, &meta, options.msh)?;
            if let Some(model) = &model {
                crate::io::mat::write_fwd_model(&files[6], model, "eitmesh", &meta.describe(), options.units.symbol())?;
                crate::io::npz::write_pyeit(&files[7], model)?;
            }
            // Only the nodes its faces use, renumbered in their order.
            let mut new_index = vec![u32::MAX; written.p.len()];
            let points: Vec<[f64; 3]> = nodes.iter().map(|&i| written.p[i as usize]).collect();
            for (k, &i) in nodes.iter().enumerate() {
                new_index[i as usize] = k as u32;
            }
            let faces = m.faces.iter().map(|f| f.map(|i| new_index[i as usize])).collect();
            let boundary = crate::mesh::SurfaceMesh::new(points, faces);
            let point_data: Vec<Field> = boundary_deviation
                .iter()
                .map(|(d, _)| Field::f64("deviation", 1, d.iter().map(|x| x * meta.scale()).collect()))
                .collect();
            crate::io::vtp::write_vtp_with(&files[1], &boundary, &point_data, &[Field::i32("electrode", m.face_tag.clone())], Some(&meta))?;
            write_electrodes(&files[3], electrodes)?;
            crate::io::vtp::write_electrodes_vtp(&files[8], &electrodes.electrodes, &meta)?;
            let mut report = serde_json::to_value(&vm.report).expect("report serialises");
            if let (Some(check), Some(map)) = (&forward, report.as_object_mut()) {
                map.insert("forward".into(), serde_json::to_value(check).expect("check serialises"));
            }
            if let (Some((_, fix)), Some((_, summary)), Some(map)) = (from_fixed, &boundary_deviation, report.as_object_mut()) {
                let deviation = serde_json::json!({ "units": "mm", "fixed_surface": fix.deviation, "boundary": summary });
                map.insert("deviation".into(), deviation);
            }
            let json = serde_json::to_string_pretty(&report).expect("report serialises");
            crate::io::atomic::write_atomic(&files[4], |w| std::io::Write::write_all(w, json.as_bytes()))?;
            let figure = crate::report::quality_figure::quality_figure(&vm.first_radius_ratio, &vm.radius_ratio, &vm.min_dihedral)
                .map_err(|source| IoError::Write { path: files[5].clone(), source })?;
            let mut png = Vec::new();
            figure
                .write_with_encoder(image::codecs::png::PngEncoder::new(&mut png))
                .map_err(|e| IoError::Write { path: files[5].clone(), source: std::io::Error::other(e) })?;
            crate::io::atomic::write_atomic(&files[5], |w| std::io::Write::write_all(w, &png))?;
            let deviation = boundary_deviation.as_ref().map(|(d, s)| (d.as_slice(), s));
            write_report_html(&files[9], vm, electrodes, &report, from_fixed, &nodes, deviation, png)?;
            Ok(())
        },
    );
    vtu?;
    rest?;
    Ok(files.into_iter().enumerate().filter(|(k, _)| model.is_some() || !(6..8).contains(k)).map(|(_, f)| f).collect())
}

/// Writes deviation.png: the fixed surface by its distance to the scan, seen from the front
/// (down the base plane's normal; without a plane, down the electrodes' mean normal).
fn write_deviation_figure(path: &Path, fixed: &crate::mesh::SurfaceMesh, fix: &crate::surface::fix::FixReport, set: &ElectrodeSet) -> Result<(), IoError> {
    let mean = set.electrodes.iter().fold([0.0; 3], |a, e| [a[0] + e.normal[0], a[1] + e.normal[1], a[2] + e.normal[2]]);
    let front = match fix.plane {
        Some(c) => [c[0], c[1], c[2]],
        None if crate::geometry::vec3::norm(mean) > 0.0 => mean,
        None => [0.0, 0.0, 1.0],
    };
    let figure = crate::report::deviation_figure::deviation_figure(&fixed.v, &fixed.f, &fix.deviation_at_triangles, front, fix.deviation.allowed)
        .map_err(|source| IoError::Write { path: path.to_path_buf(), source })?;
    crate::io::texture::write_image(path, &figure, ImageFormat::Png)
}

/// Writes the labelled overlay of what detection saw.
fn write_overlay(path: &Path, det: &Detection) -> Result<(), IoError> {
    let figure = crate::report::overlay_figure::overlay_figure(det).map_err(|source| IoError::Write { path: path.to_path_buf(), source })?;
    crate::io::texture::write_image(path, &figure, ImageFormat::Png)
}

/// report.html beside the files of `dir` it shows: quality.png (given as its bytes), and in
/// a run deviation.png and overlay.png (read back). `boundary_deviation` is per node of
/// `nodes`, the boundary's.
#[allow(clippy::too_many_arguments)]
fn write_report_html(
    path: &Path,
    vm: &crate::volume::mesher::VolumeMesh,
    electrodes: &ElectrodeSet,
    report: &serde_json::Value,
    fixed: Option<(&crate::mesh::SurfaceMesh, &crate::surface::fix::FixReport)>,
    nodes: &[u32],
    boundary_deviation: Option<(&[f64], &crate::geometry::deviation::DeviationSummary)>,
    quality_png: Vec<u8>,
) -> Result<(), IoError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut figures = vec![("The tets' quality: radius ratio before and after, least dihedral angle".to_string(), quality_png)];
    // The overlay and the deviation map are pictures more than charts: as JPEG (q85) they
    // take a fifth of their PNG's place in the page.
    let shown = if fixed.is_some() {
        vec![("deviation.png", "The fixed surface's distance to the scan"), ("overlay.png", "The markers detection saw")]
    } else {
        Vec::new()
    };
    for (file, caption) in shown {
        let Ok(mut bytes) = std::fs::read(dir.join(file)) else { continue };
        if let Ok(img) = image::load_from_memory(&bytes) {
            let mut jpeg = Vec::new();
            if img.to_rgb8().write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 85)).is_ok() {
                bytes = jpeg;
            }
        }
        figures.push((caption.to_string(), bytes));
    }
    let deviation = boundary_deviation.map(|(d, s)| {
        let mut per_node = vec![f64::NAN; vm.mesh.p.len()];
        for (&i, &x) in nodes.iter().zip(d) {
            per_node[i as usize] = x;
        }
        (per_node, serde_json::to_value(s).expect("summary serialises"))
    });
    let page = crate::report::html::Page {
        mesh: &vm.mesh,
        radius_ratio: &vm.radius_ratio,
        deviation,
        electrodes,
        report,
        fix: fixed.map(|(_, f)| serde_json::to_value(f).expect("report serialises")),
        figures,
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    let html = crate::report::html::report_html(&page);
    crate::io::atomic::write_atomic(path, |w| std::io::Write::write_all(w, html.as_bytes()))
}

/// The nodes the boundary faces of `m` use, in the order they first appear.
fn boundary_nodes(m: &crate::mesh::TetMesh) -> Vec<u32> {
    let mut seen = vec![false; m.p.len()];
    let mut nodes = Vec::new();
    for &i in m.faces.iter().flatten() {
        if !std::mem::replace(&mut seen[i as usize], true) {
            nodes.push(i);
        }
    }
    nodes
}

/// What `eitmesh mesh` is asked for.
#[derive(Debug, Clone)]
pub struct MeshJob {
    pub surface: PathBuf,
    pub electrodes: Option<PathBuf>,
    pub out: PathBuf,
    pub h: Option<f64>,
    pub ratio: f64,
    pub gradient: f64,
    pub fixed_surface: bool,
    pub outputs: OutputOptions,
}

/// Default h: a fifth of the electrode diameter (16 nodes round a contour); without
/// electrodes, the mean edge of a surface kept as the boundary (`fixed`: its triangles set
/// the sizes next to it, and an h far above them leaves poor tets between the two), or a
/// thirtieth of the surface's extent.
pub fn default_h(surface: &crate::mesh::SurfaceMesh, electrodes: &ElectrodeSet, fixed: bool) -> f64 {
    match electrodes.electrodes.iter().map(|e| e.radius).fold(None, |a: Option<f64>, r| Some(a.map_or(r, |a| a.min(r)))) {
        Some(r) => 2.0 * r / 5.0,
        None if fixed && !surface.f.is_empty() => crate::surface::clean::mean_edge(&surface.v, &surface.f),
        None => {
            let (lo, hi) = surface.bounding_box().unwrap_or_default();
            (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max) / 30.0
        }
    }
}

/// Meshes a closed surface with its electrodes and writes the outputs.
pub fn mesh(job: &MeshJob) -> Result<(crate::volume::mesher::MeshReport, Vec<PathBuf>), PipelineError> {
    in_folder(&job.out, || mesh_into(job))
}

fn mesh_into(job: &MeshJob) -> Result<(crate::volume::mesher::MeshReport, Vec<PathBuf>), PipelineError> {
    let stage = Stage::start("read surface");
    let surface = read_surface(&job.surface, None)?;
    stage.finish(format!("{} vertices, {} triangles", surface.v.len(), surface.f.len()));
    let electrodes = match &job.electrodes {
        Some(p) => {
            let set = crate::io::electrodes_json::read_electrodes(p)?;
            check_given(&surface, &set.electrodes).map_err(|why| PipelineError::Given { electrodes: p.clone(), why })?;
            set
        }
        None => ElectrodeSet::new(Vec::new(), Vec::new(), "mm", &Expect::Anything),
    };
    mesh_surface(&surface, &electrodes, job.h, (job.ratio, job.gradient), job.fixed_surface, &job.out, &job.outputs, Provenance::default()).map_err(|e| match e {
        PipelineError::Mesh(crate::volume::mesher::MeshError::Invalid(source)) if !job.fixed_surface => {
            PipelineError::Sliding { surface: job.surface.clone(), source }
        }
        PipelineError::Mesh(crate::volume::mesher::MeshError::Invalid(source)) => PipelineError::Fixed { surface: job.surface.clone(), source },
        PipelineError::Mesh(source) => PipelineError::MeshOf { surface: job.surface.clone(), source },
        other => other,
    })
}

/// The outlines stage before the volume's, for a fixed surface with electrodes: each
/// electrode's outline drawn into the surface (the parameters checked first, since drawing
/// at an h far too small would take the machine's memory). `None` where nothing is drawn.
pub fn draw_outlines(
    surface: &crate::mesh::SurfaceMesh,
    electrodes: &[crate::mesh::Electrode],
    params: &crate::volume::mesher::MeshParams,
) -> Result<Option<crate::mesh::TaggedSurface>, crate::volume::mesher::MeshError> {
    use crate::outlines::OutlineError;
    use crate::volume::mesher::MeshError;
    if !params.fixed_surface || electrodes.is_empty() {
        return Ok(None);
    }
    crate::volume::mesher::check_params(surface, params)?;
    let stage = Stage::start("draw outlines");
    let tagged = crate::outlines::draw_outlines(surface, electrodes, params.h).map_err(|e| match e {
        OutlineError::Spacing(h) => MeshError::Params(format!("h = {h} must be positive")),
        OutlineError::Surface(e) => MeshError::LevelSet(e),
        OutlineError::ElectrodeOff { id, distance, radius } => MeshError::ElectrodeOff { id, distance, radius },
    })?;
    stage.finish(format!("{} of {} outlines drawn with the surface's edges", tagged.exact.iter().filter(|x| **x).count(), tagged.exact.len()));
    Ok(Some(tagged))
}

/// The volume stage on surfaces in memory, with a progress bar over the spring iterations.
pub fn mesh_surface(
    surface: &crate::mesh::SurfaceMesh,
    electrodes: &ElectrodeSet,
    h: Option<f64>,
    (ratio, gradient): (f64, f64),
    fixed_surface: bool,
    out: &Path,
    outputs: &OutputOptions,
    from: Provenance,
) -> Result<(crate::volume::mesher::MeshReport, Vec<PathBuf>), PipelineError> {
    let h = h.unwrap_or_else(|| default_h(surface, electrodes, fixed_surface));
    let params = crate::volume::mesher::MeshParams { fixed_surface, gradient, ..crate::volume::mesher::MeshParams::new(h, ratio) };
    let bar = indicatif::ProgressBar::new(params.spring.max_iterations as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} iterations {elapsed}").expect("template"));
    bar.set_message("spring mesher");
    let tagged = draw_outlines(surface, &electrodes.electrodes, &params)?;
    let (surface, tags) = match &tagged {
        Some(t) => (&t.surface, Some(&t.face_electrode[..])),
        None => (surface, None),
    };
    let stage = Stage::start("mesh volume");
    let vm = crate::volume::mesher::mesh_volume_retrying(surface, tags, &electrodes.electrodes, &params, 3, &|_, i| bar.set_position(i as u64));
    bar.finish_and_clear();
    let vm = vm?;
    let r = &vm.report;
    stage.finish(format!(
        "{} nodes, {} tets, radius ratio mean {:.3} min {:.3}, dihedral min {:.1}°, {} iterations, slivers {} → {}",
        r.nodes, r.tets, r.quality.radius_ratio_mean, r.quality.radius_ratio_min, r.quality.dihedral_min, r.iterations, r.slivers.before, r.slivers.after
    ));
    if r.quality.dihedral_min < params.min_dihedral {
        let bad = vm.min_dihedral.iter().filter(|d| **d < params.min_dihedral).count();
        log::warn!(
            "the mesh is valid but keeps {bad} tets with a dihedral angle under {}° (smallest {:.1}°): see report.json and the min_dihedral cell data in mesh.vtu",
            params.min_dihedral,
            r.quality.dihedral_min
        );
    }
    if let Some(warning) = crate::volume::mesher::area_warning(&r.electrodes, crate::volume::mesher::AREA_ERROR_GOAL) {
        log::warn!("{warning}");
    }
    let stage = Stage::start("write mesh");
    let files = write_mesh_outputs_from(out, &vm, electrodes, outputs, from)?;
    stage.finish(format!("{} files in {}", files.len(), out.display()));
    Ok((vm.report, files))
}

/// What `eitmesh fix` is asked for.
#[derive(Debug, Clone)]
pub struct FixJob {
    pub scan: PathBuf,
    pub texture: Option<PathBuf>,
    pub out: PathBuf,
    pub report: Option<PathBuf>,
    pub params: crate::surface::fix::FixParams,
}

/// Reads a scan, fixes it into a closed surface and writes it (.vtp with the scan's colour
/// per vertex, or any surface format by extension) and the report.
pub fn fix(job: &FixJob) -> Result<(crate::mesh::SurfaceMesh, crate::surface::fix::FixReport), PipelineError> {
    for path in std::iter::once(&job.out).chain(&job.report) {
        crate::io::atomic::check_writable(path)?;
    }
    let stage = Stage::start("read scan");
    let scan = read_surface(&job.scan, job.texture.as_deref())?;
    stage.finish(format!("{} vertices, {} triangles", scan.v.len(), scan.f.len()));
    let stage = Stage::start("fix surface");
    let (fixed, report) = crate::surface::fix::fix(&scan, &job.params, None).map_err(|source| PipelineError::Fix { scan: job.scan.clone(), source })?;
    stage.finish(format!(
        "{} → {} triangles at h = {:.2} mm: {} loops ({} holes filled, cap of {} triangles), angles ≥ 30° {:.1} %, min {:.1}°, {:.3} mm from the scan at most",
        report.input.triangles,
        report.output.triangles,
        report.h,
        report.loops.len(),
        report.holes.len(),
        report.cap_triangles,
        100.0 * report.angles.share_at_least_30,
        report.angles.min_angle,
        report.distance_to_scan_max
    ));
    if job.out.extension().is_some_and(|e| e.eq_ignore_ascii_case("vtp")) {
        crate::io::vtp::write_vtp(&job.out, &fixed, &[deviation_field(&report.deviation_at_vertices)], &[deviation_field(&report.deviation_at_triangles)])?;
    } else {
        crate::io::write_surface(&job.out, &fixed)?;
    }
    if let Some(path) = &job.report {
        let json = serde_json::to_string_pretty(&report).expect("report serialises");
        crate::io::atomic::write_atomic(path, |w| std::io::Write::write_all(w, json.as_bytes()))?;
    }
    Ok((fixed, report))
}

/// The fixed surface's `deviation` array (distance to the scan, NaN off it).
fn deviation_field(values: &[f64]) -> Field {
    Field::f64("deviation", 1, values.to_vec())
}

/// The electrodes given in a file for a scan without colour markers: an `electrodes.json`
/// (as `eitmesh electrodes` writes it) taken as it is, or a file of centres snapped onto
/// `scan` with radius `diameter`/2.
fn electrodes_from_file(scan: &crate::mesh::SurfaceMesh, path: &Path, diameter: f64) -> Result<Vec<crate::mesh::Electrode>, PipelineError> {
    let stage = Stage::start("electrode positions");
    // Positions from a file are snapped within reach of the scan already (from_positions).
    let (checked, found) = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
        let found = crate::io::electrodes_json::read_electrodes(path)?.electrodes;
        (check_given(scan, &found), found)
    } else {
        let found = from_positions(scan, path, diameter)?;
        (check_set(scan, &found), found)
    };
    checked.map_err(|why| PipelineError::Given { electrodes: path.to_path_buf(), why })?;
    stage.finish(format!("{} electrodes from {}", found.len(), path.display()));
    Ok(found)
}

/// How many times `run` shortens its default h (by 0.85 each) for a fixed surface that strays
/// from the scan.
const SHORTENINGS: usize = 3;

/// What `eitmesh run` is asked for.
#[derive(Debug, Clone)]
pub struct RunJob {
    pub scan: PathBuf,
    pub texture: Option<PathBuf>,
    pub out: PathBuf,
    /// Electrode (marker) diameter, mm; `None`: measured from the markers (the standard's
    /// 10 mm for electrodes from a file).
    pub diameter: Option<f64>,
    pub expect: Expect,
    /// Edge length under the electrodes; default a fifth of the diameter.
    pub h: Option<f64>,
    pub ratio: f64,
    /// Growth of h per unit length away from the electrodes.
    pub gradient: f64,
    pub plane: crate::surface::fix::PlaneChoice,
    pub max_hole: Option<f64>,
    /// The electrodes from a file instead of the scan's colour: centres (`x,y,z[,id]` per
    /// line, snapped onto the scan) or an `electrodes.json`.
    pub from: Option<PathBuf>,
    pub outputs: OutputOptions,
}

impl RunJob {
    /// `run`'s defaults (as the command line's): markers of the size measured, none required, h from the
    /// markers, ratio 3, the default gradient, the base plane found, holes up to 6 h filled.
    pub fn new(scan: impl Into<PathBuf>, out: impl Into<PathBuf>) -> RunJob {
        RunJob {
            scan: scan.into(),
            texture: None,
            out: out.into(),
            diameter: None,
            expect: Expect::Anything,
            h: None,
            ratio: 3.0,
            gradient: crate::volume::sizing::GRADIENT,
            plane: crate::surface::fix::PlaneChoice::Auto,
            max_hole: None,
            from: None,
            outputs: OutputOptions::default(),
        }
    }
}

/// What `run` made.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub fix: crate::surface::fix::FixReport,
    pub electrodes: ElectrodeSet,
    pub mesh: crate::volume::mesher::MeshReport,
    pub files: Vec<PathBuf>,
}

/// The whole pipeline on a scan: electrodes found on the scan's colour, the surface fixed
/// at the electrodes' h, the electrodes moved onto it (those the base plane cut away are
/// rejected), the volume meshed; every output into `out`.
pub fn run(job: &RunJob) -> Result<RunSummary, PipelineError> {
    in_folder(&job.out, || {
        // An earlier run's outputs go first, so that the folder never mixes two runs' files
        // (a failed or stopped run leaves only what it wrote itself). The run's own inputs
        // stay, wherever they are.
        let inputs: Vec<PathBuf> =
            [Some(&job.scan), job.from.as_ref(), job.texture.as_ref()].into_iter().flatten().filter_map(|p| p.canonicalize().ok()).collect();
        let earlier: Vec<PathBuf> = MESH_OUTPUTS
            .iter()
            .chain(&RUN_OUTPUTS)
            .map(|f| job.out.join(f))
            .filter(|p| p.is_file() && p.canonicalize().is_ok_and(|c| !inputs.contains(&c)))
            .collect();
        for path in &earlier {
            std::fs::remove_file(path).map_err(|source| crate::io::IoError::Write { path: path.clone(), source })?;
        }
        if !earlier.is_empty() {
            log::info!("run: {} outputs of an earlier run removed from {}", earlier.len(), job.out.display());
        }
        run_into(job)
    })
}

/// Makes the folder `out` at once (an --out that cannot be written fails before any work),
/// then does `work`; work that fails takes away the folder it made, if it left it empty.
fn in_folder<T>(out: &Path, work: impl FnOnce() -> Result<T, PipelineError>) -> Result<T, PipelineError> {
    let existed = out.exists();
    std::fs::create_dir_all(out).map_err(|source| crate::io::IoError::Write { path: out.into(), source })?;
    let done = work();
    if done.is_err() && !existed {
        let _ = std::fs::remove_dir(out);
    }
    done
}

fn run_into(job: &RunJob) -> Result<RunSummary, PipelineError> {
    let stage = Stage::start("read scan");
    let scan = read_surface(&job.scan, job.texture.as_deref())?;
    stage.finish(format!("{} vertices, {} triangles", scan.v.len(), scan.f.len()));
    // A given h is checked against the memory before detection, on the least volume the
    // scan can close (a quarter of its box's: a hemisphere fills half of its box), so that a
    // mistyped --h fails at once, not after the markers are found.
    if let (Some(h), Some(bbox)) = (job.h, scan.bounding_box()) {
        let box_volume: f64 = (0..3).map(|k| bbox.1[k] - bbox.0[k]).product();
        let params = crate::volume::mesher::MeshParams::new(h, job.ratio);
        crate::volume::domain::fits(0.25 * box_volume, 0.0, &params, bbox)?;
    }

    let (found, det_rejected, diameter) = match &job.from {
        Some(path) => {
            let diameter = job.diameter.unwrap_or(STANDARD_DIAMETER);
            (electrodes_from_file(&scan, path, diameter)?, Vec::new(), diameter)
        }
        None => {
            let (det, diameter) = detect_markers(&scan, job.diameter)?;
            write_overlay(&job.out.join("overlay.png"), &det)?;
            // The projection and its labels are done with: dropped here (moving two fields
            // out would leave the rest alive until the run ends, through the meshing).
            (det.electrodes, det.rejected, diameter)
        }
    };
    if found.is_empty() {
        return Err(PipelineError::NoElectrodes { scan: job.scan.clone(), rejected: det_rejected.len(), units: units_hint(&scan) });
    }

    // A plane lowered below every marker whose mesh then fails is chosen again as if there
    // were no markers (those it cuts rejected, as before), so that lowering never costs a run.
    let mut scan = Some(scan);
    let mut lower = true;
    loop {
        let Some(held) = scan.as_ref() else { unreachable!("the scan is held while a retry may come") };
        // Without a given h, one that leaves the fixed surface too far from the scan is
        // shortened (as `fix` does its own default).
        let stage = Stage::start("fix surface");
        let params = crate::surface::fix::FixParams { plane: job.plane, max_hole: job.max_hole, ..Default::default() };
        let shortenings = if job.h.is_some() { 0 } else { SHORTENINGS };
        let (fv, h) = fix_for_volume_shortening(held, found.clone(), lower, job.h.unwrap_or(diameter / 5.0), (job.ratio, job.gradient), &params, shortenings)
            .map_err(|source| PipelineError::Fix { scan: job.scan.clone(), source })?;
        let lowered = fv.report.plane_lowered > 0.0;
        if !lowered {
            // So is the scan, with its texture; and the fixing's freed memory goes back before
            // the meshing (on the paper-size phantom the run's peak was 50 MB over the mesher's own).
            scan = None;
            crate::memory::give_back_freed();
        }
        stage.finish(format!(
            "{} triangles, {} holes filled, cap of {} triangles, angles ≥ 30° {:.1} %",
            fv.surface.f.len(),
            fv.report.holes.len(),
            fv.report.cap_triangles,
            100.0 * fv.report.angles.share_at_least_30
        ));
        let (fixed, mut fix_report, kept) = (fv.surface, fv.report, fv.electrodes);
        let rejected: Vec<_> = det_rejected.iter().cloned().chain(fv.cut).collect();
        let set = ElectrodeSet::new(kept, rejected, "mm", &job.expect);
        for r in &set.rejected {
            log::warn!("marker at [{:.1}, {:.1}, {:.1}] rejected ({}): {}", r.centre[0], r.centre[1], r.centre[2], r.colours_read, r.reason);
        }
        if let Some(why) = set.shortfall(&job.expect) {
            write_electrodes(&job.out.join("electrodes.json"), &set)?;
            return Err(PipelineError::Incomplete { scan: job.scan.clone(), why });
        }

        // The fixed surface is written first: if meshing fails, it is there to look at.
        let fixed_path = job.out.join("fixed.vtp");
        crate::io::vtp::write_vtp(&fixed_path, &fixed, &[deviation_field(&fix_report.deviation_at_vertices)], &[deviation_field(&fix_report.deviation_at_triangles)])?;
        let deviation_path = job.out.join("deviation.png");
        write_deviation_figure(&deviation_path, &fixed, &fix_report, &set)?;
        let fix_path = job.out.join("fix.json");
        let json = serde_json::to_string_pretty(&fix_report).expect("report serialises");
        crate::io::atomic::write_atomic(&fix_path, |w| std::io::Write::write_all(w, json.as_bytes()))?;
        let scan = fix_report.scan.take();
        let from = Provenance { fixed: Some((&fixed, &fix_report)), scan };
        match mesh_surface(&fixed, &set, Some(h), (job.ratio, job.gradient), true, &job.out, &job.outputs, from) {
            Err(e @ PipelineError::Mesh(_)) if lowered => {
                log::info!("with the base plane lowered below every marker, {e}; fixing again with the plane chosen without them");
                lower = false;
            }
            meshed => {
                let (mesh_report, mut files) = meshed?;
                files.extend([fixed_path, fix_path, deviation_path]);
                if job.from.is_none() {
                    files.push(job.out.join("overlay.png"));
                }
                return Ok(RunSummary { fix: fix_report, electrodes: set, mesh: mesh_report, files });
            }
        }
    }
}

/// [`fix_for_volume`], shortening h by 0.85 (up to `tries` times) while the fixed surface
/// strays from the scan; returns the h it was fixed at.
pub fn fix_for_volume_shortening(
    scan: &crate::mesh::SurfaceMesh,
    electrodes: Vec<crate::mesh::Electrode>,
    lower: bool,
    mut h: f64,
    (ratio, gradient): (f64, f64),
    params: &crate::surface::fix::FixParams,
    tries: usize,
) -> Result<(FixedForVolume, f64), crate::surface::fix::FixError> {
    use crate::surface::fix::{FixError, FixParams};
    for tried in 0.. {
        let at = FixParams { h: Some(h), ..params.clone() };
        match fix_for_volume(scan, electrodes.clone(), lower, h, (ratio, gradient), &at) {
            Err(e @ (FixError::Strays { .. } | FixError::Misses { .. })) if tried < tries => {
                log::info!("fix: at h = {h:.3} {e}; trying h = {:.3}", 0.85 * h);
                h *= 0.85;
            }
            other => return other.map(|f| (f, h)),
        }
    }
    unreachable!("the loop returns")
}

/// A scan fixed for the volume mesher, with its electrodes on the fixed surface.
#[derive(Debug, Clone)]
pub struct FixedForVolume {
    pub surface: crate::mesh::SurfaceMesh,
    pub report: crate::surface::fix::FixReport,
    /// The electrodes moved onto the fixed surface.
    pub electrodes: Vec<crate::mesh::Electrode>,
    /// Those the base plane cuts (reaching below it).
    pub cut: Vec<crate::mesh::Rejected>,
}

/// Fixes `scan` with its surface remeshed to the volume's h(x) (h under the electrodes, up
/// to ratio·h) and moves the electrodes onto it; a marker reaching below the base plane is
/// cut away with the base and rejected. With `lower`, an automatic plane goes below the
/// markers, however it would be chosen without them.
pub fn fix_for_volume(
    scan: &crate::mesh::SurfaceMesh,
    electrodes: Vec<crate::mesh::Electrode>,
    lower: bool,
    h: f64,
    (ratio, gradient): (f64, f64),
    params: &crate::surface::fix::FixParams,
) -> Result<FixedForVolume, crate::surface::fix::FixError> {
    use crate::surface::fix::FixError;
    let bbox = scan.bounding_box().ok_or(FixError::Empty)?;
    let table = crate::volume::sizing::Sizing::table_bytes(h, bbox);
    if let Some(limit) = crate::memory::over_memory(table) {
        return Err(crate::surface::fix::too_fine(h, "a table of sizes too large", table, &limit));
    }
    let sizing =
        crate::volume::sizing::Sizing::new(h, ratio, electrodes.iter().map(|e| (e.centre, e.radius)).collect()).with_gradient(gradient).tabulated(bbox);
    let size = |x: [f64; 3]| sizing.at(x);
    // With `lower`, an automatic plane passes below every marker found (those it still cuts
    // are rejected).
    let whole = if lower { electrodes.iter().map(|e| (e.centre, e.radius)).collect() } else { Vec::new() };
    let params = crate::surface::fix::FixParams { whole, ..params.clone() };
    let (surface, report) = crate::surface::fix::fix(scan, &params, Some(&size))?;
    let on_fixed = crate::geometry::projector::Projector::new(&surface.v, &surface.f).ok_or(FixError::Empty)?;
    let plane = report.plane.and_then(crate::surface::base_plane::Plane::from_coefficients);
    let (mut kept, mut cut) = (Vec::new(), Vec::new());
    for mut e in electrodes {
        if plane.is_some_and(|p| p.height(e.centre) < e.radius) {
            cut.push(crate::mesh::Rejected { centre: e.centre, colours_read: e.code.clone(), reason: format!("electrode {} is cut by the base plane", e.id) });
            continue;
        }
        e.centre = on_fixed.project(e.centre).point;
        kept.push(e);
    }
    Ok(FixedForVolume { surface, report, electrodes: kept, cut })
}

/// What `eitmesh forward` is asked for.
#[derive(Debug, Clone)]
pub struct ForwardJob {
    /// The folder `run` or `mesh` wrote (its fwd_model.mat and mesh.vtu's units).
    pub dir: PathBuf,
    pub params: crate::forward::ForwardParams,
    /// voltages.csv; default in `dir`.
    pub out: Option<PathBuf>,
    /// Also the forward check, at the job's σ.
    pub check: bool,
}

/// Solves the complete electrode model on a mesh folder's fwd_model.mat for every current
/// pattern; writes voltages.csv (one row per pattern, one column per electrode, mean zero)
/// and potential.vtu (the first pattern's potential, in mesh.vtu's units); with the forward
/// check where asked.
pub fn forward(job: &ForwardJob) -> Result<(crate::forward::Forward, Option<crate::forward::check::ForwardCheck>, Vec<PathBuf>), PipelineError> {
    let path = job.dir.join("fwd_model.mat");
    let stage = Stage::start("read model");
    let (model, units) = crate::io::mat::read_fwd_model(&path)?;
    stage.finish(format!("{} nodes, {} tets, {} electrodes", model.nodes.len(), model.tets.len(), model.electrode_ids.len()));
    let stage = Stage::start("forward solve");
    let solved = crate::forward::forward(&model, &job.params).map_err(|source| PipelineError::Forward { model: path.clone(), source })?;
    stage.finish(format!(
        "{} {:?} patterns of {} A, σ = {} S/m, z = {} Ω·m²",
        solved.currents.len(),
        job.params.pattern,
        job.params.current,
        job.params.sigma,
        job.params.z_contact.unwrap_or(model.z_contact)
    ));
    let csv = job.out.clone().unwrap_or_else(|| job.dir.join("voltages.csv"));
    let vtu = csv.with_file_name("potential.vtu");
    crate::io::atomic::write_atomic(&csv, |w| {
        use std::io::Write;
        let names: Vec<String> = (1..=model.electrode_ids.len()).map(|k| format!("electrode-{k}")).collect();
        writeln!(w, "{}", names.join(","))?;
        for row in &solved.electrodes {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
            writeln!(w, "{}", cells.join(","))?;
        }
        Ok(())
    })?;
    let back = 1.0 / crate::mesh::Units::M.from_mm() * units.from_mm();
    let mesh = crate::mesh::TetMesh { p: model.nodes.iter().map(|p| p.map(|x| x * back)).collect(), t: model.tets.clone(), ..Default::default() };
    crate::io::vtu::write_vtu(&vtu, &mesh, &[Field::f64("potential", 1, solved.first_nodes.clone())], &[])?;
    let checked = if job.check {
        let stage = Stage::start("forward check");
        let check = crate::forward::check::forward_check(&model, job.params.sigma).map_err(|source| PipelineError::Forward { model: path.clone(), source })?;
        stage.finish(format!("reciprocity error {:.1e}; {}", check.reciprocity_error, check.verdict));
        Some(check)
    } else {
        None
    };
    Ok((solved, checked, vec![csv, vtu]))
}
