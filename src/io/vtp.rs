//! VTK XML PolyData (.vtp): triangle surfaces with point and cell data.

use std::path::Path;

use vtkio::model::{Attributes, ByteOrder, DataSet, PolyDataPiece, Version, VertexNumbers, Vtk};

use crate::io::atomic::write_atomic;
use crate::io::error::{At, IoError};
use crate::io::field::Field;
use crate::mesh::SurfaceMesh;

/// Reads the triangles (polygons are fan-triangulated) of a .vtp file, and its per-point
/// colour if a 3-component unsigned-char point array is present.
pub fn read_vtp(path: &Path) -> Result<SurfaceMesh, IoError> {
    let whole = |msg: String| IoError::malformed(path, At::Whole, msg);
    // Opened here first: the XML parser's own error for a missing file is a debug dump.
    std::fs::File::open(path).map_err(|source| IoError::Open { path: path.into(), source })?;
    let vtk = Vtk::import(path).map_err(|e| whole(format!("not a readable VTK XML PolyData file: {e}")))?;
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        return Err(whole("not PolyData (expected a surface)".into()));
    };
    let mut mesh = SurfaceMesh::default();
    let mut colour: Vec<[u8; 3]> = Vec::new();
    for piece in pieces {
        let piece = piece.into_loaded_piece_data(path.parent()).map_err(|e| whole(format!("piece cannot be loaded: {e}")))?;
        let base = mesh.v.len() as u64;
        let pts: Vec<f64> = piece.points.cast_into().ok_or_else(|| whole("points are not numbers".into()))?;
        let n = pts.len() as u64 / 3;
        for c in pts.chunks_exact(3) {
            if c.iter().any(|x| !x.is_finite()) {
                return Err(whole(format!("point {} is not finite", mesh.v.len())));
            }
            mesh.v.push([c[0], c[1], c[2]]);
        }
        if let Some(polys) = piece.polys {
            let (conn, offsets) = polys.into_xml();
            let mut start = 0usize;
            for (ci, &end) in offsets.iter().enumerate() {
                let cell = conn.get(start..end as usize).ok_or_else(|| whole(format!("polygon {ci}: offsets run past the connectivity")))?;
                if cell.len() < 3 || cell.iter().any(|&i| i >= n) {
                    return Err(whole(format!("polygon {ci} has {} corners or an index beyond the {n} points", cell.len())));
                }
                for k in 1..cell.len() - 1 {
                    mesh.f.push([cell[0], cell[k], cell[k + 1]].map(|i| (i + base) as u32));
                }
                start = end as usize;
            }
        }
        let rgb = piece.data.point.iter().find_map(|a| match a {
            vtkio::model::Attribute::DataArray(d) if d.elem.num_comp() == 3 => match &d.data {
                vtkio::model::IOBuffer::U8(v) => Some(v.clone()),
                _ => None,
            },
            _ => None,
        });
        if let Some(rgb) = rgb {
            colour.extend(rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        }
    }
    if mesh.f.is_empty() {
        return Err(whole("no polygons".into()));
    }
    if colour.len() == mesh.v.len() {
        mesh.colour = Some(colour);
    }
    Ok(mesh)
}

/// Writes `mesh` as uncompressed binary .vtp; per-vertex colour goes out as a point array
/// `colour`, followed by `point_data` and `cell_data`.
pub fn write_vtp(path: &Path, mesh: &SurfaceMesh, point_data: &[Field], cell_data: &[Field]) -> Result<(), IoError> {
    write_vtp_with(path, mesh, point_data, cell_data, None)
}

/// [`write_vtp`] with `meta` as FieldData (`units`, `eitmesh`, `h`, `seed`).
pub fn write_vtp_with(path: &Path, mesh: &SurfaceMesh, point_data: &[Field], cell_data: &[Field], meta: Option<&crate::mesh::MeshMeta>) -> Result<(), IoError> {
    let mut attrs = Attributes::new();
    if let Some(c) = &mesh.colour {
        attrs.point.push(Field::u8("colour", 3, c.as_flattened().to_vec()).to_attribute());
    }
    attrs.point.extend(point_data.iter().map(Field::to_attribute));
    attrs.cell.extend(cell_data.iter().map(Field::to_attribute));
    let piece = PolyDataPiece {
        points: mesh.v.as_flattened().to_vec().into(),
        polys: Some(VertexNumbers::XML {
            connectivity: mesh.f.as_flattened().iter().map(|&i| i as u64).collect(),
            offsets: (1..=mesh.f.len() as u64).map(|i| 3 * i).collect(),
        }),
        data: attrs,
        ..Default::default()
    };
    write_xml_with(path, DataSet::inline(piece), meta)
}

/// Writes the electrodes as points (vertex cells) for ParaView to show and label: point data
/// `id` (marker ID), `index` (1-based, electrodes.json's order), `normal`, `radius`;
/// coordinates and radii times `meta.scale()`.
pub fn write_electrodes_vtp(path: &Path, electrodes: &[crate::mesh::Electrode], meta: &crate::mesh::MeshMeta) -> Result<(), IoError> {
    let s = meta.scale();
    let n = electrodes.len() as u64;
    let mut attrs = Attributes::new();
    attrs.point.push(Field::i32("id", electrodes.iter().map(|e| e.id as i32).collect()).to_attribute());
    attrs.point.push(Field::i32("index", (1..=electrodes.len() as i32).collect()).to_attribute());
    attrs.point.push(Field::f64("normal", 3, electrodes.iter().flat_map(|e| e.normal).collect()).to_attribute());
    attrs.point.push(Field::f64("radius", 1, electrodes.iter().map(|e| e.radius * s).collect()).to_attribute());
    let piece = PolyDataPiece {
        points: electrodes.iter().flat_map(|e| e.centre.map(|x| x * s)).collect::<Vec<f64>>().into(),
        verts: Some(VertexNumbers::XML { connectivity: (0..n).collect(), offsets: (1..=n).collect() }),
        data: attrs,
        ..Default::default()
    };
    write_xml_with(path, DataSet::inline(piece), Some(meta))
}

/// zlib level of the VTK XML files: 1, the fastest, already halves mesh.vtu (4.4 to 2.2 MB
/// on the demo).
const ZLIB_LEVEL: u32 = 1;

/// Writes `data` zlib-compressed, with `meta` (units, eitmesh's version, h, seed) as the
/// data set's FieldData where given.
pub(crate) fn write_xml_with(path: &Path, data: DataSet, meta: Option<&crate::mesh::MeshMeta>) -> Result<(), IoError> {
    let fail = |e: String| IoError::Write { path: path.into(), source: std::io::Error::other(e) };
    let vtk = Vtk { version: Version::new_xml(1, 0), byte_order: ByteOrder::LittleEndian, title: String::new(), file_path: None, data };
    let xml = vtk.try_into_xml_format(vtkio::xml::Compressor::ZLib, ZLIB_LEVEL).map_err(|e| fail(format!("{e:?}")))?;
    let mut bytes = Vec::new();
    xml.write(&mut bytes).map_err(|e| fail(format!("{e:?}")))?;
    if let Some(meta) = meta {
        bytes = with_field_data(bytes, meta).ok_or_else(|| fail("no data set element to give FieldData".into()))?;
    }
    write_atomic(path, |w| std::io::Write::write_all(w, &bytes))
}

/// VTK's string arrays in ASCII: each string's bytes as numbers, then a 0.
fn string_array(name: &str, value: &str) -> String {
    let codes: Vec<String> = value.bytes().map(|b| b.to_string()).chain(["0".to_string()]).collect();
    format!(r#"<Array type="String" Name="{name}" NumberOfTuples="1" format="ascii">{}</Array>"#, codes.join(" "))
}

/// `xml` with a FieldData element as the data set's first child.
fn with_field_data(xml: Vec<u8>, meta: &crate::mesh::MeshMeta) -> Option<Vec<u8>> {
    let text = String::from_utf8(xml).ok()?;
    let at = ["<UnstructuredGrid>", "<PolyData>"].iter().find_map(|tag| text.find(tag).map(|i| i + tag.len()))?;
    let field = format!(
        r#"<FieldData>{}{}<DataArray type="Float64" Name="h" NumberOfTuples="1" format="ascii">{}</DataArray><DataArray type="Int64" Name="seed" NumberOfTuples="1" format="ascii">{}</DataArray></FieldData>"#,
        string_array("units", meta.units.symbol()),
        string_array("eitmesh", env!("CARGO_PKG_VERSION")),
        meta.h,
        meta.seed
    );
    Some(format!("{}{field}{}", &text[..at], &text[at..]).into_bytes())
}
