//! VTK XML UnstructuredGrid (.vtu): tetrahedral meshes with point and cell data.

use std::path::Path;

use vtkio::model::{Attributes, CellType, Cells, DataSet, UnstructuredGridPiece, VertexNumbers};

use crate::io::error::IoError;
use crate::io::field::Field;
use crate::io::vtp::write_xml_with;
use crate::mesh::TetMesh;

/// Writes the tets of `mesh` as zlib-compressed binary .vtu, with the tet tags as cell array
/// `region`, then `point_data` and `cell_data`.
pub fn write_vtu(path: &Path, mesh: &TetMesh, point_data: &[Field], cell_data: &[Field]) -> Result<(), IoError> {
    write_vtu_with(path, mesh, point_data, cell_data, None)
}

/// [`write_vtu`] with `meta` as FieldData (`units`, `eitmesh`, `h`, `seed`).
pub fn write_vtu_with(path: &Path, mesh: &TetMesh, point_data: &[Field], cell_data: &[Field], meta: Option<&crate::mesh::MeshMeta>) -> Result<(), IoError> {
    let mut attrs = Attributes::new();
    attrs.point.extend(point_data.iter().map(Field::to_attribute));
    if mesh.tet_tag.len() == mesh.t.len() {
        attrs.cell.push(Field::i32("region", mesh.tet_tag.clone()).to_attribute());
    }
    attrs.cell.extend(cell_data.iter().map(Field::to_attribute));
    let piece = UnstructuredGridPiece {
        points: mesh.p.as_flattened().to_vec().into(),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity: mesh.t.as_flattened().iter().map(|&i| i as u64).collect(),
                offsets: (1..=mesh.t.len() as u64).map(|i| 4 * i).collect(),
            },
            types: vec![CellType::Tetra; mesh.t.len()],
        },
        data: attrs,
    };
    write_xml_with(path, DataSet::inline(piece), meta)
}
