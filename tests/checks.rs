//! Every check the pipeline relies on, shown firing: `validate()` on meshes broken one way
//! at a time, the fixer's topology, orientation and crossing checks on surfaces that fail
//! them (and the tests' own versions of those checks agreeing), and `fix` refusing a scan
//! whose surface would cross itself.

mod common;

use common::icosphere;
use common::surface::{crossing_pairs, edges_not_in_two, enclosed_volume, pieces};
use eitmesh::geometry::level_set::LevelSet;
use eitmesh::mesh::{SurfaceMesh, TetMesh};
use eitmesh::volume::validate::validate;

/// A valid mesh of a ball of radius 50 with one electrode (ID 5) on top, its surface's
/// level set and volume.
fn ball() -> (TetMesh, LevelSet, f64) {
    let s = icosphere(50.0, 5);
    let electrode = eitmesh::mesh::Electrode { id: 5, code: String::new(), centre: [0.0, 0.0, 50.0], normal: [0.0, 0.0, 1.0], radius: 5.0, confidence: 1.0 };
    let vm = eitmesh::volume::mesher::mesh_volume(&s, None, &[electrode], &eitmesh::volume::mesher::MeshParams::new(4.0, 1.0), &|_, _| {}).unwrap();
    let level_set = LevelSet::new(&s.v, &s.f).unwrap();
    (vm.mesh, level_set, eitmesh::geometry::orient::signed_volume(&s.v, &s.f))
}

/// The validation's verdict on `mesh`, with h = 4 everywhere and electrode 5 expected.
fn verdict(mesh: &TetMesh, level_set: &LevelSet, volume: f64, expected: &[u32]) -> Result<(), String> {
    validate(mesh, level_set, volume, expected, &|_| 4.0).1.map_err(|e| e.to_string())
}

#[test]
fn validate_passes_the_ball_and_refuses_each_fault_by_name() {
    let (mesh, level_set, volume) = ball();
    assert_eq!(verdict(&mesh, &level_set, volume, &[5]), Ok(()));

    // One tet inverted (two corners swapped).
    let mut inverted = mesh.clone();
    inverted.t[7].swap(0, 1);
    let why = verdict(&inverted, &level_set, volume, &[5]).unwrap_err();
    assert!(why.contains("1 tets are not positively oriented"), "{why}");

    // A boundary face given twice: three of its edges in three faces.
    let mut non_manifold = mesh.clone();
    non_manifold.faces.push(mesh.faces[0]);
    non_manifold.face_tag.push(0);
    let why = verdict(&non_manifold, &level_set, volume, &[5]).unwrap_err();
    assert!(why.contains("not a closed manifold (3 edges"), "{why}");

    // The nodes moved 1.05 times outward: the boundary 2.5 off the surface (0.4 allowed),
    // the volume 16 % over.
    let mut off = mesh.clone();
    off.p.iter_mut().for_each(|x| *x = x.map(|c| 1.05 * c));
    let why = verdict(&off, &level_set, volume, &[5]).unwrap_err();
    assert!(why.contains("the boundary lies 2.5") && why.contains("limit 0.1 h = 0.400"), "{why}");
    assert!(why.contains("the volume differs from the surface's by 15.") || why.contains("by 16."), "{why}");

    // An electrode expected that has no faces.
    let why = verdict(&mesh, &level_set, volume, &[5, 9]).unwrap_err();
    assert!(why.contains("electrodes without faces: [9]"), "{why}");
    let mut untagged = mesh.clone();
    untagged.face_tag.iter_mut().for_each(|t| *t = 0);
    let why = verdict(&untagged, &level_set, volume, &[5]).unwrap_err();
    assert!(why.contains("electrodes without faces: [5]"), "{why}");
}

#[test]
fn the_surface_checks_fire_on_open_inward_and_crossing_surfaces_and_agree_with_the_tests_own() {
    use eitmesh::geometry::orient::signed_volume;
    use eitmesh::geometry::topology::topology;
    use eitmesh::surface::self_intersection::self_intersections;
    let s = icosphere(10.0, 3);
    let t = topology(s.v.len(), &s.f);
    assert_eq!((t.boundary_edges, t.non_manifold_edges, t.components), (0, 0, 1));
    assert_eq!((edges_not_in_two(&s.f), pieces(&s.f)), (0, 1));
    assert!(self_intersections(&s.v, &s.f).is_empty() && crossing_pairs(&s.v, &s.f) == 0);

    // Open: one triangle gone leaves its three edges in one triangle each.
    let open = &s.f[1..];
    assert_eq!(topology(s.v.len(), open).boundary_edges, 3);
    assert_eq!(edges_not_in_two(open), 3);

    // Inward: every triangle turned.
    let inward: Vec<[u32; 3]> = s.f.iter().map(|&[a, b, c]| [a, c, b]).collect();
    assert!(signed_volume(&s.v, &inward) < 0.0 && enclosed_volume(&s.v, &inward) < 0.0);
    let exact = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
    assert!((enclosed_volume(&s.v, &s.f) - signed_volume(&s.v, &s.f)).abs() < 1e-9 * exact);

    // Two pieces, then crossing: a second sphere beside the first, then moved into it (off
    // the axes, or the two would mirror each other and meet edge on edge).
    let both = |shift: f64| {
        let mut v = s.v.clone();
        v.extend(s.v.iter().map(|x| [x[0] + shift, x[1] + 0.37, x[2] + 0.21]));
        let n = s.v.len() as u32;
        let mut f = s.f.clone();
        f.extend(s.f.iter().map(|t| t.map(|i| i + n)));
        (v, f)
    };
    let (v, f) = both(25.0);
    assert_eq!((topology(v.len(), &f).components, pieces(&f)), (2, 2));
    assert!(self_intersections(&v, &f).is_empty() && crossing_pairs(&v, &f) == 0);
    let (v, f) = both(12.0);
    let (ours, theirs) = (self_intersections(&v, &f).len(), crossing_pairs(&v, &f));
    assert!(ours > 20 && ours == theirs, "{ours} crossing pairs found by the crate, {theirs} by the test");
}

/// Two balls pressed into each other, a scan crossing itself along their circle of contact,
/// are refused as two bodies, with the place of the second; as the same two balls apart
/// (fix once kept the larger and dropped the other without a word); a speck beside one
/// ball is dropped and the ball fixed.
#[test]
fn two_bodies_are_refused_and_a_speck_is_dropped() {
    let s = icosphere(20.0, 4);
    let with = |shift: [f64; 3], scale: f64| {
        let mut v = s.v.clone();
        v.extend(s.v.iter().map(|x| [0, 1, 2].map(|k| scale * x[k] + shift[k])));
        let n = s.v.len() as u32;
        let mut f = s.f.clone();
        f.extend(s.f.iter().map(|t| t.map(|i| i + n)));
        SurfaceMesh::new(v, f)
    };
    for shift in [[30.0, 0.37, 0.21], [60.0, 0.0, 0.0]] {
        let scan = with(shift, 1.0);
        let err = eitmesh::surface::fix::fix(&scan, &Default::default(), None).map(|_| ()).unwrap_err().to_string();
        assert!(err.contains("separate pieces of similar size: besides the largest, one of 100 % of its area (5120 triangles centred at ("), "{err}");
    }
    assert!(crossing_pairs(&with([30.0, 0.37, 0.21], 1.0).v, &with([30.0, 0.37, 0.21], 1.0).f) > 0);
    // The speck: a copy a tenth the size (its triangles as many, so this holds by area:
    // of the same count the pieces are told apart by area, and 1 % is a speck).
    let scan = with([40.0, 0.0, 0.0], 0.1);
    let (fixed, report) = eitmesh::surface::fix::fix(&scan, &Default::default(), None).unwrap();
    assert_eq!(report.clean.dropped_components.len(), 1);
    assert_eq!((edges_not_in_two(&fixed.f), pieces(&fixed.f)), (0, 1));
    assert!(fixed.v.iter().all(|x| x[0] < 25.0), "the large ball is the one kept");
}
