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
