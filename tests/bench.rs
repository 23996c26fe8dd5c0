//! `bench mesh`: the suites come out at about the node count asked for, every mesher meshes
//! the same surface at a matched size, and the electrode area column is measured.

mod common;

use eitmesh::bench::mesh::{run, suite, table, Case};

/// The case's surface is closed, manifold and in one piece.
fn assert_closed_in_one_piece(case: &Case) {
    let t = eitmesh::geometry::topology::topology(case.surface.v.len(), &case.surface.f);
    assert_eq!((t.boundary_edges, t.non_manifold_edges, t.components), (0, 0, 1), "{t:?}");
}

#[test]
fn the_ball_suite_meets_its_node_target_and_the_peers_are_matched_to_our_tet_count() {
    let case = suite("ball", 10_000, &common::data("")).unwrap();
    let rows = run(&case, false).unwrap();
    let ours = &rows[0];
    assert_eq!(ours.mesher, "eitmesh");
    assert!((ours.nodes as f64 / 10_000.0 - 1.0).abs() < 0.3, "{} nodes for a target of 10,000", ours.nodes);
    // A ball of radius 50: the volume of each mesh against the analytic one is in the
    // mesher tests; here every row must be a real mesh of it.
    // Ours to the goals README.md claims for it (the quality code is held to the
    // definitions in tests/oracle.rs).
    assert!(ours.radius_ratio_mean >= 0.93 && ours.dihedral_min >= 18.0 && ours.under_10 == 0, "{ours:?}");
    for r in &rows {
        assert!(r.tets > 1000 && r.radius_ratio_mean > 0.5 && r.boundary_distance < 0.5 * case.h, "{r:?}");
        assert!(r.electrode_area_error.is_none());
    }
    #[cfg(feature = "reference")]
    {
        assert_eq!(rows.len(), 4, "eitmesh, two TetGen rows, CGAL");
        // TetGen -pY keeps the 20k-triangle sphere and cannot go as coarse: only -pq and CGAL
        // are held to the matched count.
        for r in rows.iter().filter(|r| r.mesher == "tetgen -pq1.414a" || r.mesher == "cgal mesh_3") {
            let ratio = r.tets as f64 / ours.tets as f64;
            assert!((0.5..2.0).contains(&ratio), "{}: {} tets against our {}", r.mesher, r.tets, ours.tets);
        }
    }
    let t = table(&rows);
    assert_eq!(t.lines().filter(|l| l.starts_with("| ")).count(), rows.len() + 1, "{t}");
}

#[test]
fn the_phantom_suite_measures_electrode_areas_for_every_mesher() {
    let case = suite("phantom", 4000, &common::data("")).unwrap();
    assert_eq!(case.electrodes.len(), 32, "electrodes on the fixed phantom");
    let rows = run(&case, false).unwrap();
    assert_eq!(rows[0].mesher, "eitmesh");
    let ours = rows[0].electrode_area_error.unwrap();
    assert!(ours <= 1.0, "our electrode area error {ours} %");
    for r in &rows {
        let e = r.electrode_area_error.unwrap_or_else(|| panic!("{}: no electrode area", r.mesher));
        assert!(e.is_finite() && e < 100.0, "{}: electrode area error {e} %", r.mesher);
    }
}

#[test]
fn the_phantom_suite_meets_its_node_target_with_no_tet_under_18_degrees() {
    // h from the volume alone gave 12.4k nodes for 10k; set again from the spring's first
    // node count it comes within a few per cent. At that h (2.19) an outline once drew an
    // edge 0.07 h long, and four tets under 10° stood on it.
    let case = suite("phantom", 10_000, &common::data("")).unwrap_or_else(|e| panic!("{e}"));
    let rows = run(&case, false).unwrap();
    let ours = &rows[0];
    assert!((ours.nodes as f64 / 10_000.0 - 1.0).abs() < 0.08, "{} nodes for a target of 10,000 (h = {})", ours.nodes, case.h);
    assert!(ours.radius_ratio_mean >= 0.90 && ours.dihedral_min >= 18.0, "{ours:?}");
    assert!(ours.electrode_area_error.is_some_and(|e| e <= 1.0), "{ours:?}");
    assert!(ours.dihedral_min >= 18.0 && ours.under_10 == 0, "{ours:?}");
}

#[test]
fn an_unknown_suite_is_an_error_naming_the_suites() {
    let e = suite("teapot", 1000, &common::data("")).unwrap_err();
    assert!(e.contains("ball") && e.contains("phantom") && e.contains("scalp") && e.contains("bunny"), "{e}");
}

#[test]
fn the_bunny_suite_is_fixed_at_a_fine_h_with_the_holes_its_default_fix_fills() {
    // At 200k nodes h is 1.7 mm, whose own hole limit (6 h) is under the bunny's 12 mm
    // holes: the suite keeps the limit its default fix used, so the surface still closes.
    let case = suite("bunny", 200_000, &common::data("")).unwrap_or_else(|e| panic!("{e}"));
    assert!(case.h < 2.0, "h = {} (the test wants the finer h)", case.h);
    assert_closed_in_one_piece(&case);
}

#[test]
fn the_phantom_suite_is_fixed_at_a_fine_h_with_the_holes_its_default_fix_fills() {
    // At 200k nodes h is about 0.6 mm, whose own hole limit (6 h) is under the phantom
    // scan's largest hole (4.8 mm across for seed 1): as for the bunny, the suite keeps the
    // limit its default fix used.
    let case = suite("phantom", 200_000, &common::data("")).unwrap_or_else(|e| panic!("{e}"));
    assert!(case.h < 0.8, "h = {} (the test wants the finer h)", case.h);
    assert_closed_in_one_piece(&case);
    assert_eq!(case.electrodes.len(), 32, "electrodes on the fixed phantom");
}
