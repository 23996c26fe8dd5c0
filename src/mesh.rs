//! The plain types that flow between stages: a triangle surface, the electrodes found on it
//! (and those rejected), and a tetrahedral mesh.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// A colour texture image (RGB, 8 bits per channel) and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// The image.
    pub image: image::RgbImage,
    /// The file it was read from, if any (an OBJ writer refers to it).
    pub source: Option<PathBuf>,
}

/// A triangle surface: vertices `v`, triangles `f` (indices into `v`, counter-clockwise
/// seen from outside), and optional colour: per-vertex RGB, or per-corner UVs into a texture.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceMesh {
    /// Vertices.
    pub v: Vec<[f64; 3]>,
    /// Triangles, indices into `v`.
    pub f: Vec<[u32; 3]>,
    /// One RGB colour per vertex.
    pub colour: Option<Vec<[u8; 3]>>,
    /// Texture coordinates per triangle corner (`uv[t][k]` for corner `k` of `f[t]`),
    /// origin at the image's bottom-left as in OBJ and PLY.
    pub uv: Option<Vec<[[f64; 2]; 3]>>,
    /// The texture the UVs point into.
    pub texture: Option<Texture>,
}

impl SurfaceMesh {
    /// A surface with geometry only.
    pub fn new(v: Vec<[f64; 3]>, f: Vec<[u32; 3]>) -> Self {
        Self { v, f, ..Default::default() }
    }

    /// True if colour can be looked up: per-vertex colours, or UVs with a texture.
    pub fn has_colour(&self) -> bool {
        self.colour.is_some() || (self.uv.is_some() && self.texture.is_some())
    }

    /// Axis-aligned bounding box `(min, max)`; `None` for an empty mesh.
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        bounding_box(&self.v)
    }
}

/// A tetrahedral mesh: points `p`, tets `t` (positively oriented), a tag per tet, and the
/// boundary faces `faces` (outward) with a tag each (0 = skin, otherwise an electrode ID).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TetMesh {
    /// Nodes.
    pub p: Vec<[f64; 3]>,
    /// Tets, indices into `p`, positively oriented.
    pub t: Vec<[u32; 4]>,
    /// A region tag per tet (1).
    pub tet_tag: Vec<i32>,
    /// Boundary triangles, outward.
    pub faces: Vec<[u32; 3]>,
    /// A tag per boundary triangle: 0 skin, otherwise the electrode's ID.
    pub face_tag: Vec<i32>,
}

/// Length units of the mesh files. Scans are taken to be in mm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Millimetres, as the scan.
    #[default]
    Mm,
    /// Metres (SI), as a solver with σ in S/m wants.
    M,
}

impl Units {
    /// The factor from the scan's mm to these units.
    pub fn from_mm(self) -> f64 {
        match self {
            Units::Mm => 1.0,
            Units::M => 1e-3,
        }
    }
    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Units::Mm => "mm",
            Units::M => "m",
        }
    }
}

/// What every mesh file records of how it was made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshMeta {
    /// Units of the coordinates written.
    pub units: Units,
    /// Edge length under the electrodes, mm.
    pub h: f64,
    /// The mesher's seed.
    pub seed: u64,
}

impl MeshMeta {
    /// The factor applied to the mesh's (mm) coordinates on writing.
    pub fn scale(&self) -> f64 {
        self.units.from_mm()
    }
    /// One line: units, version, h and seed.
    pub fn describe(&self) -> String {
        format!("eitmesh {}; units {}; h {} mm; seed {}", env!("CARGO_PKG_VERSION"), self.units.symbol(), self.h, self.seed)
    }
}

impl TetMesh {
    /// The boundary faces (indices into `faces`) under each of `electrodes`, in their order:
    /// the solvers' electrode k + 1 is `electrodes[k]`, whatever its marker ID.
    pub fn electrode_faces(&self, electrodes: &[Electrode]) -> Vec<Vec<usize>> {
        let mut by_id: std::collections::HashMap<i32, Vec<usize>> = std::collections::HashMap::new();
        for (k, &tag) in self.face_tag.iter().enumerate() {
            if tag != 0 {
                by_id.entry(tag).or_default().push(k);
            }
        }
        electrodes.iter().map(|e| by_id.remove(&(e.id as i32)).unwrap_or_default()).collect()
    }

    /// The node grounded in a solve: the one nearest the centroid of the nodes among those on
    /// no electrode (deterministic, and away from the currents' way in).
    pub fn ground_node(&self) -> Option<u32> {
        let mut on_electrode = vec![false; self.p.len()];
        for (f, &tag) in self.faces.iter().zip(&self.face_tag) {
            if tag != 0 {
                f.iter().for_each(|&i| on_electrode[i as usize] = true);
            }
        }
        let n = self.p.len().max(1) as f64;
        let c = [0, 1, 2].map(|k| self.p.iter().map(|p| p[k]).sum::<f64>() / n);
        let d2 = |p: &[f64; 3]| (0..3).map(|k| (p[k] - c[k]).powi(2)).sum::<f64>();
        (0..self.p.len()).filter(|&i| !on_electrode[i]).min_by(|&a, &b| d2(&self.p[a]).total_cmp(&d2(&self.p[b]))).map(|i| i as u32)
    }
}

/// A mesh as EIT solvers take it: SI units, electrodes numbered 1..N in the order of
/// electrodes.json (whatever their marker IDs), each with its boundary triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct EitModel {
    /// Nodes, m.
    pub nodes: Vec<[f64; 3]>,
    /// Tets, positively oriented (0-based).
    pub tets: Vec<[u32; 4]>,
    /// All boundary triangles, outward.
    pub boundary: Vec<[u32; 3]>,
    /// Per boundary triangle: 0 skin, k for electrode k (1-based).
    pub boundary_electrode: Vec<u32>,
    /// Per electrode, its marker ID.
    pub electrode_ids: Vec<u32>,
    /// Per electrode, its centre (m).
    pub electrode_centres: Vec<[f64; 3]>,
    /// The node held at potential 0: on no electrode.
    pub ground: u32,
    /// Contact impedance of every electrode, Ω·m².
    pub z_contact: f64,
}

/// Why a mesh gives no EIT model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EitModelError {
    /// An electrode has no boundary triangle.
    #[error("electrode {index} (marker {id}) has no face on the mesh's boundary")]
    NoFaces {
        /// Its place in electrodes.json (1-based).
        index: usize,
        /// Its marker ID.
        id: u32,
    },
    /// No node is free of the electrodes.
    #[error("every node lies on an electrode: none to ground")]
    NoGround,
}

impl EitModel {
    /// The model of `mesh` (coordinates times `to_metres`) with `electrodes` in their order.
    pub fn new(mesh: &TetMesh, electrodes: &[Electrode], to_metres: f64, z_contact: f64) -> Result<EitModel, EitModelError> {
        let faces_of = mesh.electrode_faces(electrodes);
        if let Some(k) = faces_of.iter().position(Vec::is_empty) {
            return Err(EitModelError::NoFaces { index: k + 1, id: electrodes[k].id });
        }
        let mut boundary_electrode = vec![0u32; mesh.faces.len()];
        for (k, faces) in faces_of.iter().enumerate() {
            faces.iter().for_each(|&f| boundary_electrode[f] = k as u32 + 1);
        }
        Ok(EitModel {
            nodes: mesh.p.iter().map(|p| p.map(|x| x * to_metres)).collect(),
            tets: mesh.t.clone(),
            boundary: mesh.faces.clone(),
            boundary_electrode,
            electrode_ids: electrodes.iter().map(|e| e.id).collect(),
            electrode_centres: electrodes.iter().map(|e| e.centre.map(|x| x * to_metres)).collect(),
            ground: mesh.ground_node().ok_or(EitModelError::NoGround)?,
            z_contact,
        })
    }

    /// Per electrode (0-based), its boundary triangles.
    pub fn electrode_faces(&self) -> Vec<Vec<[u32; 3]>> {
        let mut out = vec![Vec::new(); self.electrode_ids.len()];
        for (f, &k) in self.boundary.iter().zip(&self.boundary_electrode) {
            if k > 0 {
                out[k as usize - 1].push(*f);
            }
        }
        out
    }
}

/// The surface with the outlines drawn in, and which electrode each triangle lies under
/// (0: skin). `exact[k]` says whether outline k was drawn edge for edge; the others are
/// tagged by the centroid rule (within the radius of the centre).
#[derive(Debug, Clone)]
pub struct TaggedSurface {
    /// The surface with the outlines' vertices and edges in it.
    pub surface: SurfaceMesh,
    /// Per triangle, the ID of the electrode it lies under (0: skin).
    pub face_electrode: Vec<u32>,
    /// Per electrode, whether its outline was drawn edge for edge.
    pub exact: Vec<bool>,
}

/// Axis-aligned bounding box of a point set; `None` if it is empty.
pub fn bounding_box(points: &[[f64; 3]]) -> Option<([f64; 3], [f64; 3])> {
    let first = *points.first()?;
    let mut lo = first;
    let mut hi = first;
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    Some((lo, hi))
}

/// One identified electrode, in the scan's frame and units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Electrode {
    /// The marker's ID (1-64).
    pub id: u32,
    /// Its four sectors' colours, read counter-clockwise from outside.
    pub code: String,
    /// Centre, on the surface.
    pub centre: [f64; 3],
    /// Outward normal.
    pub normal: [f64; 3],
    /// Radius: the marker is the surface within this straight-line distance of the centre.
    pub radius: f64,
    /// Share of the marker's pixels that agree with the code read (1 = all).
    pub confidence: f64,
}

/// A marker-like region that did not give an electrode, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rejected {
    /// Where the region is.
    pub centre: [f64; 3],
    /// The colours read on it.
    pub colours_read: String,
    /// Why it gave no electrode.
    pub reason: String,
}

/// The electrodes a stage hands on (`electrodes.json`): what was found, what was rejected,
/// and whether that is all that was expected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElectrodeSet {
    /// The electrodes found, in the order of their IDs.
    pub electrodes: Vec<Electrode>,
    /// Marker-like regions that gave none, with the reason.
    pub rejected: Vec<Rejected>,
    /// Length units of the positions (`mm`).
    pub units: String,
    /// False when an expected electrode is missing or an ID was read twice.
    pub complete: bool,
    /// Expected IDs not found.
    #[serde(default)]
    pub missing: Vec<u32>,
}

/// What the user says should be there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Expect {
    /// Whatever is found.
    Anything,
    /// At least this many electrodes.
    Count(usize),
    /// Exactly these IDs.
    Ids(Vec<u32>),
}

impl ElectrodeSet {
    /// The set of `electrodes` and `rejected`, complete if it holds what `expect` asks.
    pub fn new(electrodes: Vec<Electrode>, rejected: Vec<Rejected>, units: &str, expect: &Expect) -> ElectrodeSet {
        let duplicates = rejected.iter().any(|r| r.reason.contains("is read on"));
        let missing: Vec<u32> = match expect {
            Expect::Ids(ids) => ids.iter().copied().filter(|id| !electrodes.iter().any(|e| e.id == *id)).collect(),
            _ => Vec::new(),
        };
        let short = matches!(expect, Expect::Count(n) if electrodes.len() < *n);
        ElectrodeSet { complete: missing.is_empty() && !short && !duplicates, missing, electrodes, rejected, units: units.into() }
    }

    /// Why the set is incomplete, for the error message; None when complete.
    pub fn shortfall(&self, expect: &Expect) -> Option<String> {
        if self.complete {
            return None;
        }
        let mut why = Vec::new();
        if !self.missing.is_empty() {
            why.push(format!("expected IDs not found: {:?}", self.missing));
        }
        if let Expect::Count(n) = expect {
            if self.electrodes.len() < *n {
                why.push(format!("{} electrodes found, {n} expected", self.electrodes.len()));
            }
        }
        for r in &self.rejected {
            why.push(format!("rejected at [{:.1}, {:.1}, {:.1}] ({}): {}", r.centre[0], r.centre[1], r.centre[2], r.colours_read, r.reason));
        }
        Some(why.join("; "))
    }
}
