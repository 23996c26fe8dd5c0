//! What the volume stage reports of a checked mesh (`report.json`): quality, each
//! electrode's area against its disc's, the sizes under and away from the electrodes.

use serde::Serialize;

use crate::geometry::vec3::P3;
use crate::mesh::{Electrode, TetMesh};
use crate::volume::boundary::faces::area;
use crate::volume::improve::odt::OdtReport;
use crate::volume::improve::slivers::SliverReport;
use crate::volume::improve::star_smoothing::SmoothingReport;
use crate::volume::params::MeshParams;
use crate::volume::quality::QualityReport;
use crate::volume::sizing::Sizing;
use crate::volume::spring::SpringResult;
use crate::volume::validate::Validation;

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

/// The report of a checked mesh.
#[allow(clippy::too_many_arguments)]
pub(crate) fn mesh_report(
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
