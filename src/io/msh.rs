//! Gmsh 4.1 ASCII: one physical volume (`volume`, tag 1), physical surfaces `skin` (tag 1)
//! and `electrode-<id>` (tag 100 + id), one geometric entity per physical group, as
//! EIDORS's and pyEIT's gmsh readers expect.

use std::io::Write;
use std::path::Path;

use crate::io::atomic::write_atomic;
use crate::io::error::IoError;
use crate::mesh::TetMesh;

/// Physical surface tag of a boundary face tag (0 = skin, else electrode ID).
pub fn physical_surface(tag: i32) -> i32 {
    if tag == 0 {
        1
    } else {
        100 + tag
    }
}

/// Writes Gmsh 4.1 ASCII: the tets in physical volume `volume` (1), the boundary faces in `skin` (1) and `electrode-<id>` (100 + id).
pub fn write_msh(path: &Path, mesh: &TetMesh) -> Result<(), IoError> {
    let mut groups: Vec<i32> = mesh.face_tag.iter().map(|&t| physical_surface(t)).collect();
    groups.sort_unstable();
    groups.dedup();
    let (lo, hi) = crate::mesh::bounding_box(&mesh.p).unwrap_or_default();
    let bbox = format!("{} {} {} {} {} {}", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    write_atomic(path, |w| {
        writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
        writeln!(w, "$PhysicalNames\n{}", groups.len() + 1)?;
        for &g in &groups {
            let name = if g == 1 { "skin".to_string() } else { format!("electrode-{}", g - 100) };
            writeln!(w, "2 {g} \"{name}\"")?;
        }
        writeln!(w, "3 1 \"volume\"\n$EndPhysicalNames")?;
        // Entities: surface entity tag = physical tag; one volume bounded by all of them.
        writeln!(w, "$Entities\n0 0 {} 1", groups.len())?;
        for &g in &groups {
            writeln!(w, "{g} {bbox} 1 {g} 0")?;
        }
        let bounding: Vec<String> = groups.iter().map(|g| g.to_string()).collect();
        writeln!(w, "1 {bbox} 1 1 {} {}\n$EndEntities", groups.len(), bounding.join(" "))?;
        let n = mesh.p.len();
        writeln!(w, "$Nodes\n1 {n} 1 {n}\n3 1 0 {n}")?;
        for i in 1..=n {
            writeln!(w, "{i}")?;
        }
        for p in &mesh.p {
            writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
        }
        writeln!(w, "$EndNodes")?;
        let total = mesh.faces.len() + mesh.t.len();
        writeln!(w, "$Elements\n{} {total} 1 {total}", groups.len() + 1)?;
        let mut tag = 1;
        for &g in &groups {
            let faces: Vec<&[u32; 3]> = mesh.faces.iter().zip(&mesh.face_tag).filter(|(_, &t)| physical_surface(t) == g).map(|(f, _)| f).collect();
            writeln!(w, "2 {g} 2 {}", faces.len())?;
            for f in faces {
                writeln!(w, "{tag} {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1)?;
                tag += 1;
            }
        }
        writeln!(w, "3 1 4 {}", mesh.t.len())?;
        for t in &mesh.t {
            writeln!(w, "{tag} {} {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1)?;
            tag += 1;
        }
        writeln!(w, "$EndElements")
    })
}
