//! Gmsh .msh, ASCII, in 2.2 (the default: EIDORS, Gmsh and meshio read it, EIDORS ten times
//! faster than 4.1) or 4.1. Physical groups: `volume` (3D, tag 1), `skin` (2D, tag 1) and
//! `electrode-1` ... `electrode-N` (2D, tag 100 + k), numbered consecutively in the order of
//! electrodes.json whatever the marker IDs (EIDORS's `gmsh_mk_fwd_model` wants no gap). A
//! `$Comments` section, which readers skip, records the units, eitmesh's version, h, seed
//! and each group's marker ID.

use std::io::Write;
use std::path::Path;

use crate::io::atomic::write_atomic;
use crate::io::error::IoError;
use crate::mesh::{Electrode, MeshMeta, TetMesh};

/// The .msh format version written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MshVersion {
    /// MSH 2.2 ASCII.
    #[default]
    V22,
    /// MSH 4.1 ASCII.
    V41,
}

/// The physical surface tag of a boundary face under electrode `k` (1-based; 0 = skin).
pub fn physical_surface(k: u32) -> i32 {
    if k == 0 {
        1
    } else {
        100 + k as i32
    }
}

/// The boundary faces of one physical surface group.
struct Group {
    tag: i32,
    name: String,
    faces: Vec<usize>,
}

/// Skin first, then the electrodes in the order given, each with its faces.
fn groups(mesh: &TetMesh, electrodes: &[Electrode]) -> Vec<Group> {
    let skin: Vec<usize> = (0..mesh.faces.len()).filter(|&k| mesh.face_tag[k] == 0).collect();
    let mut out = vec![Group { tag: physical_surface(0), name: "skin".into(), faces: skin }];
    for (k, faces) in mesh.electrode_faces(electrodes).into_iter().enumerate() {
        out.push(Group { tag: physical_surface(k as u32 + 1), name: format!("electrode-{}", k + 1), faces });
    }
    out
}

/// Writes `mesh` as Gmsh ASCII of `version`, coordinates times `meta.scale`, with the
/// physical groups above; `electrodes` are the set's, in the order of electrodes.json.
pub fn write_msh(path: &Path, mesh: &TetMesh, electrodes: &[Electrode], meta: &MeshMeta, version: MshVersion) -> Result<(), IoError> {
    let groups = groups(mesh, electrodes);
    let s = meta.scale();
    write_atomic(path, |w| {
        let format = match version {
            MshVersion::V22 => "2.2",
            MshVersion::V41 => "4.1",
        };
        writeln!(w, "$MeshFormat\n{format} 0 8\n$EndMeshFormat")?;
        writeln!(w, "$Comments\n{}", meta.describe())?;
        for (g, e) in groups[1..].iter().zip(electrodes) {
            writeln!(w, "{} = marker {} ({})", g.name, e.id, e.code)?;
        }
        writeln!(w, "$EndComments")?;
        writeln!(w, "$PhysicalNames\n{}", groups.len() + 1)?;
        for g in &groups {
            writeln!(w, "2 {} \"{}\"", g.tag, g.name)?;
        }
        writeln!(w, "3 1 \"volume\"\n$EndPhysicalNames")?;
        let n = mesh.p.len();
        let face = |k: usize| mesh.faces[k].map(|i| i + 1);
        let tet = |t: &[u32; 4]| t.map(|i| i + 1);
        match version {
            MshVersion::V22 => {
                writeln!(w, "$Nodes\n{n}")?;
                for (i, p) in mesh.p.iter().enumerate() {
                    writeln!(w, "{} {} {} {}", i + 1, p[0] * s, p[1] * s, p[2] * s)?;
                }
                writeln!(w, "$EndNodes")?;
                writeln!(w, "$Elements\n{}", mesh.faces.len() + mesh.t.len())?;
                let mut id = 1;
                // elm-number elm-type number-of-tags physical elementary node-list
                for g in &groups {
                    for &k in &g.faces {
                        let [a, b, c] = face(k);
                        writeln!(w, "{id} 2 2 {} {} {a} {b} {c}", g.tag, g.tag)?;
                        id += 1;
                    }
                }
                for t in &mesh.t {
                    let [a, b, c, d] = tet(t);
                    writeln!(w, "{id} 4 2 1 1 {a} {b} {c} {d}")?;
                    id += 1;
                }
                writeln!(w, "$EndElements")
            }
            MshVersion::V41 => {
                let (lo, hi) = crate::mesh::bounding_box(&mesh.p).unwrap_or_default();
                let bbox = format!("{} {} {} {} {} {}", lo[0] * s, lo[1] * s, lo[2] * s, hi[0] * s, hi[1] * s, hi[2] * s);
                // One surface entity per physical group (entity tag = physical tag), one volume bounded by all.
                writeln!(w, "$Entities\n0 0 {} 1", groups.len())?;
                for g in &groups {
                    writeln!(w, "{} {bbox} 1 {} 0", g.tag, g.tag)?;
                }
                let bounding: Vec<String> = groups.iter().map(|g| g.tag.to_string()).collect();
                writeln!(w, "1 {bbox} 1 1 {} {}\n$EndEntities", groups.len(), bounding.join(" "))?;
                writeln!(w, "$Nodes\n1 {n} 1 {n}\n3 1 0 {n}")?;
                for i in 1..=n {
                    writeln!(w, "{i}")?;
                }
                for p in &mesh.p {
                    writeln!(w, "{} {} {}", p[0] * s, p[1] * s, p[2] * s)?;
                }
                writeln!(w, "$EndNodes")?;
                let total = mesh.faces.len() + mesh.t.len();
                writeln!(w, "$Elements\n{} {total} 1 {total}", groups.len() + 1)?;
                let mut id = 1;
                for g in &groups {
                    writeln!(w, "2 {} 2 {}", g.tag, g.faces.len())?;
                    for &k in &g.faces {
                        let [a, b, c] = face(k);
                        writeln!(w, "{id} {a} {b} {c}")?;
                        id += 1;
                    }
                }
                writeln!(w, "3 1 4 {}", mesh.t.len())?;
                for t in &mesh.t {
                    let [a, b, c, d] = tet(t);
                    writeln!(w, "{id} {a} {b} {c} {d}")?;
                    id += 1;
                }
                writeln!(w, "$EndElements")
            }
        }
    })
}
