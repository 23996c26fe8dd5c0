//! Everything we write is read by VTK's own readers (what ParaView does) with the same
//! counts, geometry and arrays, and by our readers back to the same mesh.

mod common;

use common::{data, icosphere};
use eitmesh::bridge::vtk;
use eitmesh::io::{self, Field};
use eitmesh::mesh::TetMesh;

fn array<'a>(d: &'a vtk::VtkData, name: &str, association: u8) -> &'a vtk::VtkArray {
    d.arrays.iter().find(|a| a.name == name && a.association == association).unwrap_or_else(|| panic!("array {name} missing"))
}

#[test]
fn vtp_is_read_by_vtk_with_points_cells_and_arrays() {
    let mut sphere = icosphere(50.0, 3);
    sphere.colour = Some((0..sphere.v.len()).map(|i| [(i % 251) as u8, 3, 250]).collect());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sphere.vtp");
    let tag: Vec<i32> = (0..sphere.f.len() as i32).map(|i| i % 7).collect();
    let height: Vec<f64> = sphere.v.iter().map(|p| p[2]).collect();
    io::vtp::write_vtp(&path, &sphere, &[Field::f64("height", 1, height.clone())], &[Field::i32("electrode", tag.clone())]).unwrap();

    let d = vtk::read_file(&path).unwrap();
    assert_eq!(d.points.len(), 3 * sphere.v.len());
    assert_eq!(d.points, sphere.v.as_flattened());
    assert_eq!(d.cell_types.len(), sphere.f.len());
    assert!(d.cell_types.iter().all(|&t| t == 5), "VTK_TRIANGLE");
    assert_eq!(d.connectivity, sphere.f.as_flattened().iter().map(|&i| i as i64).collect::<Vec<_>>());
    assert_eq!(array(&d, "height", 0).values, height);
    assert_eq!(array(&d, "electrode", 1).values, tag.iter().map(|&t| t as f64).collect::<Vec<_>>());
    let colour = array(&d, "colour", 0);
    assert_eq!(colour.components, 3);
    assert_eq!(colour.values[3 * 17..3 * 17 + 3], [17.0, 3.0, 250.0]);

    // And our reader gets the same surface back.
    let back = io::read_surface(&path, None).unwrap();
    assert_eq!(back.v, sphere.v);
    assert_eq!(back.f, sphere.f);
    assert_eq!(back.colour, sphere.colour);
}

#[test]
fn vtu_is_read_by_vtk_with_tets_and_arrays() {
    // A unit cube split into 6 tets around its diagonal 0-7.
    let p: Vec<[f64; 3]> = (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]).collect();
    let t: Vec<[u32; 4]> = vec![[0, 1, 3, 7], [0, 1, 7, 5], [0, 2, 7, 3], [0, 2, 6, 7], [0, 4, 5, 7], [0, 4, 7, 6]];
    let mesh = TetMesh { p: p.clone(), t: t.clone(), tet_tag: vec![1; 6], faces: vec![], face_tag: vec![] };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cube.vtu");
    let quality: Vec<f64> = (0..6).map(|i| 0.5 + i as f64 / 100.0).collect();
    io::vtu::write_vtu(&path, &mesh, &[Field::i32("electrode", vec![0, 1, 2, 3, 4, 5, 6, 7])], &[Field::f64("radius_ratio", 1, quality.clone())]).unwrap();

    let d = vtk::read_file(&path).unwrap();
    assert_eq!(d.points, p.as_flattened());
    assert_eq!(d.cell_types, vec![10; 6], "VTK_TETRA");
    assert_eq!(d.connectivity, t.as_flattened().iter().map(|&i| i as i64).collect::<Vec<_>>());
    assert_eq!(array(&d, "radius_ratio", 1).values, quality);
    assert_eq!(array(&d, "region", 1).values, vec![1.0; 6]);
    assert_eq!(array(&d, "electrode", 0).values, (0..8).map(f64::from).collect::<Vec<_>>());
}

#[test]
fn ply_roundtrip_through_vtk_and_our_reader() {
    let mut owl = io::read_surface(&data("owl_decimated.ply"), None).unwrap();
    owl.colour = Some((0..owl.v.len()).map(|i| [(i % 256) as u8, 128, 9]).collect());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("owl.ply");
    io::ply::write_ply(&path, &owl, None).unwrap();

    let d = vtk::read_file(&path).unwrap();
    assert_eq!(d.points.len(), 3 * owl.v.len());
    for (a, b) in d.points.iter().zip(owl.v.as_flattened()) {
        assert!((a - b).abs() < 1e-4);
    }
    assert_eq!(d.cell_types.len(), owl.f.len());

    let back = io::read_surface(&path, None).unwrap();
    assert_eq!(back.v, owl.v);
    assert_eq!(back.f, owl.f);
    assert_eq!(back.colour, owl.colour);
}

#[test]
fn obj_with_texture_roundtrip() {
    let fran = io::read_surface(&data("fran_cut.obj"), None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(data("fran_cut.png"), dir.path().join("face.png")).unwrap();
    let path = dir.path().join("face.obj");
    io::obj::write_obj(&path, &fran, Some("face.png")).unwrap();
    let back = io::read_surface(&path, None).unwrap();
    assert_eq!(back.v, fran.v);
    assert_eq!(back.f, fran.f);
    assert_eq!(back.uv, fran.uv);
    assert_eq!(back.texture.unwrap().image, fran.texture.unwrap().image);
    let d = vtk::read_file(&path).unwrap();
    assert_eq!(d.cell_types.len(), fran.f.len());
}
