//! `mesh_pyeit.npz`: the mesh as pyEIT builds its `PyEITMesh` from it, with no glue:
//! `node` (metres), `element` in pyEIT's orientation (`pyeit.mesh.utils.tet_volume` > 0,
//! the opposite of ours: corners 1 and 2 swapped), `el_pos` (the node nearest each
//! electrode's centre), `ref_node` (grounded, on no electrode), and what the point
//! electrodes leave out: `electrode_ids` (marker IDs in the order of electrodes.json),
//! `electrode_faces` (their boundary triangles) and `electrode_of_face`.

use std::path::Path;

use npyz::WriterBuilder;

use crate::io::atomic::write_atomic;
use crate::io::error::IoError;
use crate::mesh::EitModel;

/// The node of `faces` nearest `centre`.
fn nearest_node(nodes: &[[f64; 3]], faces: &[[u32; 3]], centre: [f64; 3]) -> u32 {
    let d2 = |i: u32| (0..3).map(|k| (nodes[i as usize][k] - centre[k]).powi(2)).sum::<f64>();
    faces.iter().flatten().copied().min_by(|&a, &b| d2(a).total_cmp(&d2(b)).then(a.cmp(&b))).expect("an electrode with faces")
}

/// Writes mesh_pyeit.npz.
pub fn write_pyeit(path: &Path, model: &EitModel) -> Result<(), IoError> {
    let faces_of = model.electrode_faces();
    let el_pos: Vec<i64> = faces_of.iter().zip(&model.electrode_centres).map(|(f, &c)| nearest_node(&model.nodes, f, c) as i64).collect();
    let node: Vec<f64> = model.nodes.as_flattened().to_vec();
    let element: Vec<i64> = model.tets.iter().flat_map(|t| [t[0], t[2], t[1], t[3]].map(i64::from)).collect();
    let faces: Vec<i64> = faces_of.iter().flatten().flat_map(|f| f.map(i64::from)).collect();
    let of_face: Vec<i64> = faces_of.iter().enumerate().flat_map(|(k, f)| std::iter::repeat_n(k as i64, f.len())).collect();
    let ids: Vec<i64> = model.electrode_ids.iter().map(|&id| id as i64).collect();
    let ground = model.ground;
    let (nodes, tets) = (model.nodes.len(), model.tets.len());
    write_atomic(path, |w| {
        let mut zip = zip::ZipWriter::new(w);
        let deflate = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        put(&mut zip, deflate, "node", &[nodes as u64, 3], &node)?;
        put(&mut zip, deflate, "element", &[tets as u64, 4], &element)?;
        put(&mut zip, deflate, "el_pos", &[el_pos.len() as u64], &el_pos)?;
        put(&mut zip, deflate, "ref_node", &[], &[ground as i64])?;
        put(&mut zip, deflate, "electrode_ids", &[ids.len() as u64], &ids)?;
        put(&mut zip, deflate, "electrode_faces", &[(faces.len() / 3) as u64, 3], &faces)?;
        put(&mut zip, deflate, "electrode_of_face", &[of_face.len() as u64], &of_face)?;
        zip.finish().map(|_| ()).map_err(std::io::Error::other)
    })
}

/// One array as `<name>.npy` in the archive (C order, the type's default dtype).
fn put<W: std::io::Write + std::io::Seek, T: npyz::AutoSerialize + Copy>(
    zip: &mut zip::ZipWriter<W>,
    options: zip::write::SimpleFileOptions,
    name: &str,
    shape: &[u64],
    data: &[T],
) -> std::io::Result<()> {
    let mut bytes = Vec::new();
    let mut npy = npyz::WriteOptions::new().default_dtype().shape(shape).writer(&mut bytes).begin_nd()?;
    npy.extend(data.iter().copied())?;
    npy.finish()?;
    zip.start_file(format!("{name}.npy"), options).map_err(std::io::Error::other)?;
    std::io::Write::write_all(zip, &bytes)
}
