//! The spring mesher on a ball (analytic truth): valid, good and sliver-free; its outputs
//! read back by VTK's readers and an independent Gmsh 2.2 and 4.1 parse; against TetGen's volume.

mod common;

use common::{icosphere, quality};
use eitmesh::bridge::vtk;
use eitmesh::mesh::Electrode;
use eitmesh::mesh::{ElectrodeSet, Expect};
use eitmesh::volume::mesher::{mesh_volume, MeshParams};
use eitmesh::volume::quality::volume;

fn ball_electrodes() -> Vec<Electrode> {
    // Four electrodes of radius 5 on a ball of radius 50.
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-0.6, -0.8, 0.0]]
        .iter()
        .enumerate()
        .map(|(i, n)| Electrode { id: i as u32 + 1, code: String::new(), centre: n.map(|c| 50.0 * c), normal: *n, radius: 5.0, confidence: 1.0 })
        .collect()
}

#[test]
fn ball_is_valid_good_and_sliver_free() {
    let s = icosphere(50.0, 5);
    let vm = mesh_volume(&s, None, &[], &MeshParams::new(4.0, 1.0), &|_, _| {}).unwrap();
    let r = &vm.report;
    assert_eq!(r.validation.negative_tets, 0);
    assert_eq!(r.validation.boundary_edges_not_shared_twice, 0);
    assert!(r.validation.volume_error_percent.abs() <= 0.5, "volume error {:.3} %", r.validation.volume_error_percent);
    let (mean, _, least) = quality::of_tets(&vm.mesh.p, &vm.mesh.t);
    assert!(mean >= 0.90, "mean radius ratio {mean:.3}");
    assert!(least >= 18.0, "min dihedral {least:.2}°");
    // Every tet positive by its own volume too, and the tets fill the ball.
    let total: f64 = vm
        .mesh
        .t
        .iter()
        .map(|t| {
            let [a, b, c, d] = t.map(|i| vm.mesh.p[i as usize]);
            let v = volume(a, b, c, d);
            assert!(v > 0.0);
            v
        })
        .sum();
    assert!((total - r.validation.volume).abs() < 1e-6 * total);
    // Boundary nodes lie on the sphere.
    for f in &vm.mesh.faces {
        for &i in f {
            let p = vm.mesh.p[i as usize];
            let rho = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!((rho - 50.0).abs() < 0.3, "boundary node at radius {rho}");
        }
    }
}

/// A spring step too large for the springs (DistMesh's explicit Euler step diverges past
/// about 0.25 on the phantom) is halved as soon as the moves grow, and the mesh comes out
/// nearly as good as at the default step instead of falling apart (without the halving,
/// step 0.45 on this ball did not finish in 17 minutes).
#[test]
fn a_step_too_large_is_halved_and_the_mesh_stays_good() {
    use eitmesh::volume::spring::SpringParams;
    let at = |delta_t: f64| {
        common::within(300, move || {
            let s = icosphere(50.0, 5);
            mesh_volume(&s, None, &[], &MeshParams { spring: SpringParams { delta_t, ..SpringParams::default() }, ..MeshParams::new(4.0, 1.0) }, &|_, _| {})
                .unwrap()
                .report
        })
    };
    let (usual, large) = (at(SpringParams::default().delta_t), at(0.45));
    assert!(
        large.quality.radius_ratio_mean >= usual.quality.radius_ratio_mean - 0.07,
        "mean radius ratio {:.3} at step 0.45, {:.3} at the default",
        large.quality.radius_ratio_mean,
        usual.quality.radius_ratio_mean
    );
    assert!(large.nodes as f64 >= 0.9 * usual.nodes as f64, "{} nodes at step 0.45, {} at the default", large.nodes, usual.nodes);
}

/// A spring that comes apart (the ball at step 0.45 with the step's guard off: its moves
/// grow until the nodes collapse) is refused with what was measured, in the time the
/// spring takes, instead of handing its mostly flat tets to the later stages (which then
/// ran for more than 17 minutes).
#[test]
fn a_spring_that_comes_apart_is_refused_not_passed_on() {
    use eitmesh::volume::mesher::MeshError;
    use eitmesh::volume::spring::SpringParams;
    let params = MeshParams { spring: SpringParams { delta_t: 0.45, steady: f64::INFINITY, ..SpringParams::default() }, ..MeshParams::new(4.0, 1.0) };
    match common::within(300, move || mesh_volume(&icosphere(50.0, 5), None, &[], &params, &|_, _| {})) {
        Err(e @ MeshError::Unsettled { share, .. }) => {
            assert!(share > 0.1, "{share}");
            assert!(e.to_string().contains("did not settle") && e.to_string().contains("--h"), "{e}");
        }
        other => panic!("expected Unsettled, got {:?}", other.map(|m| m.report.quality.radius_ratio_mean)),
    }
}

/// Same surface and seed, the same mesh, node for node and tet for tet: with the global
/// thread pool and with one thread (the spring triangulates on a thread of its own and
/// takes each triangulation up at a fixed iteration, so thread timing cannot show).
#[test]
fn same_mesh_every_time_and_on_one_thread() {
    let s = icosphere(50.0, 5);
    let params = MeshParams::new(4.0, 1.0);
    let a = mesh_volume(&s, None, &[], &params, &|_, _| {}).unwrap();
    let b = mesh_volume(&s, None, &[], &params, &|_, _| {}).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let c = one.install(|| mesh_volume(&s, None, &[], &params, &|_, _| {}).unwrap());
    assert!(a.mesh.t.len() > 1000);
    for other in [&b, &c] {
        assert_eq!(a.mesh.p, other.mesh.p);
        assert_eq!(a.mesh.t, other.mesh.t);
    }
}

#[test]
fn electrodes_get_finer_elements_and_their_faces() {
    let s = icosphere(50.0, 5);
    let electrodes = ball_electrodes();
    let vm = mesh_volume(&s, None, &electrodes, &MeshParams::new(2.0, 2.0), &|_, _| {}).unwrap();
    let r = &vm.report;
    for e in &electrodes {
        let m = &vm.mesh;
        let area: f64 = m
            .faces
            .iter()
            .zip(&m.face_tag)
            .filter(|(_, &t)| t == e.id as i32)
            .map(|(f, _)| quality::triangle_area(m.p[f[0] as usize], m.p[f[1] as usize], m.p[f[2] as usize]))
            .sum();
        let disc = std::f64::consts::PI * e.radius * e.radius;
        assert!((area - disc).abs() <= 0.01 * disc, "electrode {} area {area:.2} against πr² = {disc:.2}", e.id);
    }
    assert!(r.size_ratio.is_some_and(|x| x > 1.5), "elements away from the electrodes are coarser: ratio {:?}", r.size_ratio);
    let (_, _, least) = quality::of_tets(&vm.mesh.p, &vm.mesh.t);
    assert!(least >= 18.0, "min dihedral {least:.2}°");
}

/// A gentler growth of h away from the electrodes and the surface: more nodes, the same h
/// under the electrodes.
#[test]
fn a_gentler_gradient_gives_more_nodes_and_the_same_size_under_the_electrodes() {
    let s = icosphere(50.0, 4);
    let electrodes = ball_electrodes();
    // The sphere's own vertices as the boundary (its edges are about 4.6 long): the
    // gradient shows inside.
    let at = |gradient: f64| {
        let params = MeshParams { gradient, fixed_surface: true, ..MeshParams::new(4.6, 3.0) };
        let drawn = eitmesh::pipeline::draw_outlines(&s, &electrodes, &params).unwrap().expect("a fixed surface with electrodes");
        mesh_volume(&drawn.surface, Some(&drawn.face_electrode), &electrodes, &params, &|_, _| {}).unwrap().report
    };
    let (steep, gentle) = (at(0.6), at(0.15));
    assert!(gentle.nodes as f64 > 1.3 * steep.nodes as f64, "nodes {} at 0.15 against {} at 0.6", gentle.nodes, steep.nodes);
    let under = (steep.edge_under_electrodes.unwrap(), gentle.edge_under_electrodes.unwrap());
    assert!((under.0 - under.1).abs() < 0.15 * under.0, "edges under the electrodes {:.2} and {:.2}", under.0, under.1);
}

#[test]
fn outputs_are_read_by_vtk_and_as_gmsh_2_2_and_4_1() {
    let s = icosphere(50.0, 5);
    // Marker IDs with gaps, as when markers go unfound: the groups are still 1..N.
    let electrodes: Vec<Electrode> = ball_electrodes().into_iter().zip([3, 7, 12, 40]).map(|(e, id)| Electrode { id, ..e }).collect();
    let vm = mesh_volume(&s, None, &electrodes, &MeshParams::new(3.0, 1.3), &|_, _| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let set = ElectrodeSet::new(electrodes.clone(), Vec::new(), "mm", &Expect::Anything);
    let files = eitmesh::pipeline::write_mesh_outputs(dir.path(), &vm, &set, &Default::default()).unwrap();
    assert!(files.iter().all(|f| f.exists()));

    let vtu = vtk::read_file(&dir.path().join("mesh.vtu")).unwrap();
    assert_eq!(vtu.cell_types.len(), vm.mesh.t.len());
    assert!(vtu.cell_types.iter().all(|&c| c == 10));
    for name in ["radius_ratio", "min_dihedral", "region"] {
        assert!(vtu.arrays.iter().any(|a| a.name == name && a.association == 1), "{name}");
    }
    let vtp = vtk::read_file(&dir.path().join("boundary.vtp")).unwrap();
    assert_eq!(vtp.cell_types.len(), vm.mesh.faces.len());
    // Only the boundary's own nodes, and in both files what made them, as VTK reads it.
    let on_boundary: std::collections::BTreeSet<u32> = vm.mesh.faces.iter().flatten().copied().collect();
    assert_eq!(vtp.points.len(), 3 * on_boundary.len());
    let points = vtk::read_file(&dir.path().join("electrodes.vtp")).unwrap();
    assert_eq!(points.points.len(), 3 * electrodes.len());
    assert!(points.cell_types.iter().all(|&c| c == 1), "vertex cells");
    let array = |name: &str| points.arrays.iter().find(|a| a.name == name && a.association == 0).unwrap_or_else(|| panic!("{name}")).values.clone();
    assert_eq!(array("id"), vec![3.0, 7.0, 12.0, 40.0]);
    assert_eq!(array("index"), vec![1.0, 2.0, 3.0, 4.0]);
    assert_eq!(array("radius"), vec![5.0; 4]);
    for (k, e) in electrodes.iter().enumerate() {
        assert_eq!(points.points[3 * k..3 * k + 3], e.centre[..]);
    }
    for file in [&vtu, &vtp, &points] {
        let field = |name: &str, association: u8| {
            file.arrays.iter().find(|a| a.name == name && a.association == association).unwrap_or_else(|| panic!("FieldData {name}")).values.clone()
        };
        assert_eq!(field("h", 2), vec![vm.report.h]);
        assert_eq!(field("seed", 2), vec![vm.report.seed as f64]);
        assert_eq!(field("units", 3), "mm".bytes().map(f64::from).collect::<Vec<_>>());
        assert_eq!(field("eitmesh", 3), env!("CARGO_PKG_VERSION").bytes().map(f64::from).collect::<Vec<_>>());
    }

    // mesh.msh (2.2 by default, then 4.1) parsed here, independently of the writer: every
    // group named as EIDORS wants it, electrode-k the k-th of electrodes.json, whatever its ID.
    let mut options = eitmesh::pipeline::OutputOptions::default();
    for version in ["2.2", "4.1"] {
        let text = std::fs::read_to_string(dir.path().join("mesh.msh")).unwrap();
        assert_eq!(&text.lines().take(3).collect::<Vec<_>>(), &["$MeshFormat", &format!("{version} 0 8"), "$EndMeshFormat"]);
        let (p, groups) = quality::read_msh(&dir.path().join("mesh.msh"));
        assert_eq!(p, vm.mesh.p, "{version}");
        assert_eq!(groups["volume"].len(), vm.mesh.t.len(), "{version}");
        let names: Vec<String> =
            std::iter::once("skin".to_string()).chain((1..=electrodes.len()).map(|k| format!("electrode-{k}"))).chain(["volume".into()]).collect();
        assert_eq!(groups.keys().cloned().collect::<std::collections::BTreeSet<_>>(), names.iter().cloned().collect(), "{version}");
        for (k, e) in electrodes.iter().enumerate() {
            let want: Vec<usize> = (0..vm.mesh.faces.len()).filter(|&f| vm.mesh.face_tag[f] == e.id as i32).collect();
            let got = &groups[&format!("electrode-{}", k + 1)];
            assert_eq!(got.len(), want.len(), "{version}: electrode-{} (ID {})", k + 1, e.id);
            for (g, &f) in got.iter().zip(&want) {
                assert_eq!(g[..], vm.mesh.faces[f].map(|i| i as usize)[..], "{version}");
            }
        }
        options.msh = eitmesh::io::msh::MshVersion::V41;
        eitmesh::pipeline::write_mesh_outputs(dir.path(), &vm, &set, &options).unwrap();
    }
    // --units m: the mesh files in metres, and saying so.
    options.units = eitmesh::mesh::Units::M;
    eitmesh::pipeline::write_mesh_outputs(dir.path(), &vm, &set, &options).unwrap();
    let (p, _) = quality::read_msh(&dir.path().join("mesh.msh"));
    for (a, b) in p.iter().zip(&vm.mesh.p) {
        assert!((0..3).all(|k| (a[k] - b[k] * 1e-3).abs() <= 1e-15 * b[k].abs().max(1.0)), "{a:?} against {b:?} mm");
    }
    let vtu = vtk::read_file(&dir.path().join("mesh.vtu")).unwrap();
    assert!((vtu.points[0] - vm.mesh.p[0][0] * 1e-3).abs() < 1e-15);
    assert_eq!(vtu.arrays.iter().find(|a| a.name == "units").unwrap().values, vec![109.0]);

    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap()).unwrap();
    assert_eq!(report["tets"].as_u64().unwrap() as usize, vm.mesh.t.len());
    let png = image::open(dir.path().join("quality.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1400, 520));
}

#[test]
fn an_open_surface_is_refused_without_output() {
    let s = icosphere(50.0, 3);
    let mut open = s.clone();
    open.f.truncate(open.f.len() - 10);
    let err = mesh_volume(&open, None, &[], &MeshParams::new(8.0, 1.0), &|_, _| {}).map(|_| ()).unwrap_err();
    assert!(
        matches!(err, eitmesh::volume::mesher::MeshError::LevelSet(eitmesh::geometry::level_set::LevelSetError::Open { loops: 1, non_manifold: 0, .. })),
        "{err}"
    );
}

#[test]
fn an_h_needing_more_memory_than_the_machine_has_is_refused_at_once() {
    // A ball of radius 50 at h = 0.01: at least 7e11 nodes.
    let err = mesh_volume(&icosphere(50.0, 3), None, &[], &MeshParams::new(0.01, 1.0), &|_, _| {}).map(|_| ()).unwrap_err();
    assert!(matches!(err, eitmesh::volume::mesher::MeshError::TooLarge { nodes, .. } if nodes > 5e11), "{err}");
    assert!(err.to_string().contains("larger --h"), "{err}");
}

#[test]
fn electrodes_off_the_surface_are_refused_before_meshing() {
    // Electrode 3 of the ball's four put 20 mm out (its radius is 5): another surface's.
    let s = icosphere(50.0, 3);
    let mut electrodes = ball_electrodes();
    electrodes[2].centre = [0.0, 0.0, 70.0];
    let err = mesh_volume(&s, None, &electrodes, &MeshParams::new(4.0, 3.0), &|_, _| {}).map(|_| ()).unwrap_err();
    match err {
        eitmesh::volume::mesher::MeshError::ElectrodeOff { id, distance, .. } => assert!(id == 3 && (distance - 20.0).abs() < 0.5, "{err}"),
        other => panic!("{other}"),
    }
}

#[cfg(feature = "reference")]
#[test]
fn same_volume_as_tetgen() {
    let s = icosphere(50.0, 5);
    let vm = mesh_volume(&s, None, &[], &MeshParams::new(4.0, 1.0), &|_, _| {}).unwrap();
    let (p, t) =
        eitmesh::bridge::tetgen::mesh_surface(&s.v, &s.f, eitmesh::bridge::tetgen::Quality { radius_edge: 1.414, max_volume: Some(8.0), keep_surface: true })
            .unwrap();
    let theirs: f64 = t
        .iter()
        .map(|x| {
            let [a, b, c, d] = x.map(|i| p[i as usize]);
            volume(a, b, c, d)
        })
        .sum();
    let ours = vm.report.validation.volume;
    assert!((ours - theirs).abs() / theirs < 0.005, "ours {ours}, TetGen {theirs}");
}

#[test]
fn level_set_agrees_with_vtk() {
    use rand::{Rng, SeedableRng};
    // The closed phantom (noisy skin, a flat cap, a sharp rim) and a ball.
    let ph = eitmesh::phantom::generate(&eitmesh::phantom::Params { closed: true, texture_size: 64, resolution: 2.0, ..Default::default() }).unwrap();
    for s in [ph.scan, icosphere(50.0, 4)] {
        let ours = eitmesh::geometry::level_set::LevelSet::new(&s.v, &s.f).unwrap();
        let mut theirs = vtk::ImplicitDistance::new(&s.v, &s.f).unwrap();
        let (lo, hi) = s.bounding_box().unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let pts: Vec<[f64; 3]> = (0..5000).map(|_| std::array::from_fn(|k| lo[k] - 5.0 + rng.random::<f64>() * (hi[k] - lo[k] + 10.0))).collect();
        let mut d = vec![0.0; pts.len()];
        theirs.evaluate(&pts, &mut d).unwrap();
        for (p, v) in pts.iter().zip(&d) {
            let o = ours.distance(*p);
            assert!((o - v).abs() < 1e-9, "at {p:?}: parry {o}, VTK {v}");
        }
    }
}

/// A scan without colour through `run`, its electrodes from a file of centres: NNscalp with
/// its 33 measured positions. Judged from its files as VTK and a solver read them: mesh.msh the
/// same mesh as mesh.vtu, every tet positive, each electrode's faces covering πr² within 1 %.
#[test]
fn run_meshes_a_scan_without_colour_from_electrode_positions() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (scan, positions) = (common::data("NNscalp.stl"), common::data("NNelecposorig.txt"));
    let ran = common::eitmesh(&[
        std::ffi::OsStr::new("run"),
        scan.as_os_str(),
        "--from".as_ref(),
        positions.as_os_str(),
        "--expect".as_ref(),
        "33".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    assert!(!out.join("overlay.png").exists(), "no markers were looked for");
    let set = eitmesh::io::electrodes_json::read_electrodes(&out.join("electrodes.json")).unwrap();
    assert_eq!(set.electrodes.len(), 33);
    quality::assert_msh_is_the_mesh(&out);
    let g = quality::goals(&out);
    quality::assert_report_agrees(&out, &g);
    assert!(g.worst_area_error() <= 1.0, "electrode areas against πr²: {:?}", g.areas);
    assert!(g.dihedral_min >= 18.0, "least dihedral {:.2}°", g.dihedral_min);
}

/// Breast scans of another family than the phantom's, with sharp nipples, through `run`
/// with no options: every marker found with its ID, centre and radius as painted (their
/// truth.json), and the mesh as mesh.msh holds it meeting the goals (mean radius ratio 0.90,
/// no dihedral under 18°, each electrode's area within 1 % of πr²).
#[test]
fn run_takes_unseen_breast_scans_unaided() {
    for name in ["breast_cap_fails", "breast_strays"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let scan = common::data(&format!("unseen/{name}.ply"));
        let ran = common::eitmesh(&[std::ffi::OsStr::new("run"), scan.as_os_str(), "--out".as_ref(), out.as_os_str()]);
        assert!(ran.status.success(), "{name}: {}", String::from_utf8_lossy(&ran.stderr));
        let truth: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(common::data(&format!("unseen/{name}.truth.json"))).unwrap()).unwrap();
        let truth = truth["electrodes"].as_array().unwrap();
        let set = eitmesh::io::electrodes_json::read_electrodes(&out.join("electrodes.json")).unwrap();
        assert_eq!(set.electrodes.len(), truth.len(), "{name}: every marker found");
        for e in &set.electrodes {
            let t = truth.iter().find(|t| t["id"].as_u64() == Some(e.id as u64)).unwrap_or_else(|| panic!("{name}: ID {} is not painted", e.id));
            assert_eq!(t["code"].as_str().unwrap(), e.code, "{name}: electrode {}", e.id);
            let c: Vec<f64> = t["centre"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            let off = ((e.centre[0] - c[0]).powi(2) + (e.centre[1] - c[1]).powi(2) + (e.centre[2] - c[2]).powi(2)).sqrt();
            assert!(off <= 0.5, "{name}: electrode {} is {off:.2} mm from its painted centre", e.id);
            let r = t["radius"].as_f64().unwrap();
            assert!((e.radius - r).abs() <= 0.05 * r, "{name}: electrode {} radius {:.2} against {r:.2}", e.id, e.radius);
        }
        quality::assert_msh_is_the_mesh(&out);
        let g = quality::goals(&out);
        quality::assert_report_agrees(&out, &g);
        assert!(g.radius_ratio_mean >= 0.90, "{name}: mean radius ratio {:.4}", g.radius_ratio_mean);
        assert!(g.dihedral_min >= 18.0, "{name}: least dihedral {:.2}°", g.dihedral_min);
        assert!(g.worst_area_error() <= 1.0, "{name}: electrode areas against πr²: {:?}", g.areas);
    }
}

/// A ball of radius 50 written as OFF by the test, four electrodes of radius 5 given in an
/// electrodes.json, through `mesh --electrodes --fixed-surface` as a user calls it: each
/// electrode's triangles (boundary.vtp as VTK reads it) cover πr² within 1 %, lie within
/// its disc (no corner more than r + one edge from its centre) and take every boundary node
/// within 0.8 r; the goals hold on the tests' own measure, and mesh.msh is that mesh.
#[test]
fn mesh_with_given_electrodes_gives_each_its_disc_on_a_ball() {
    let dir = tempfile::tempdir().unwrap();
    let ball = icosphere(50.0, 5);
    let mut off = format!("OFF\n{} {} 0\n", ball.v.len(), ball.f.len());
    ball.v.iter().for_each(|p| off += &format!("{} {} {}\n", p[0], p[1], p[2]));
    ball.f.iter().for_each(|t| off += &format!("3 {} {} {}\n", t[0], t[1], t[2]));
    std::fs::write(dir.path().join("ball.off"), off).unwrap();
    let electrodes = ball_electrodes();
    let listed: Vec<String> = electrodes
        .iter()
        .map(|e| format!(r#"{{"id": {}, "code": "", "centre": {:?}, "normal": {:?}, "radius": 5.0, "confidence": 1.0}}"#, e.id, e.centre, e.normal))
        .collect();
    std::fs::write(
        dir.path().join("e.json"),
        format!(r#"{{"electrodes": [{}], "rejected": [], "units": "mm", "complete": true, "missing": []}}"#, listed.join(", ")),
    )
    .unwrap();
    let out = dir.path().join("out");
    let ran = common::eitmesh(&[
        std::ffi::OsStr::new("mesh"),
        dir.path().join("ball.off").as_os_str(),
        "--electrodes".as_ref(),
        dir.path().join("e.json").as_os_str(),
        "--fixed-surface".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    quality::assert_msh_is_the_mesh(&out);
    let g = quality::goals(&out);
    quality::assert_report_agrees(&out, &g);
    assert!(g.radius_ratio_mean >= 0.90 && g.dihedral_min >= 18.0, "{g:?}");
    assert!(g.worst_area_error() <= 1.0, "{:?}", g.areas);
    let boundary = quality::read_vtk(&out.join("boundary.vtp"));
    let tags = boundary.cell_array("electrode");
    let edge = 50.0 * 1.1 / 32.0 * 1.5;
    for e in &electrodes {
        let d = |x: [f64; 3]| ((x[0] - e.centre[0]).powi(2) + (x[1] - e.centre[1]).powi(2) + (x[2] - e.centre[2]).powi(2)).sqrt();
        let mut own = std::collections::HashSet::new();
        for (f, &t) in boundary.cells.iter().zip(&tags) {
            if t == e.id as f64 {
                own.extend(f.iter().copied());
                assert!(f.iter().all(|&i| d(boundary.p[i]) <= 5.0 + edge), "electrode {}: a triangle reaches beyond its disc", e.id);
            }
        }
        let inside: Vec<usize> = (0..boundary.p.len()).filter(|&i| d(boundary.p[i]) < 0.8 * 5.0).collect();
        assert!(!inside.is_empty() && inside.iter().all(|i| own.contains(i)), "electrode {}: a node within 0.8 r is not its own", e.id);
    }
}

/// NNscalp as a user takes a scan without colour: `fix`, `electrodes --from` its 33
/// measured positions on the fixed surface, `mesh --electrodes --fixed-surface`: every
/// electrode's area within 1 % of πr², mean radius ratio 0.90 and no tet under 18°, on the
/// tests' own measure.
#[test]
fn nnscalp_through_fix_electrodes_and_mesh_keeps_its_33_discs() {
    let dir = tempfile::tempdir().unwrap();
    let (fixed, json, out) = (dir.path().join("fixed.vtp"), dir.path().join("e.json"), dir.path().join("out"));
    let steps: [Vec<std::ffi::OsString>; 3] = [
        vec!["fix".into(), common::data("NNscalp.stl").into(), "--out".into(), fixed.clone().into()],
        vec![
            "electrodes".into(),
            fixed.clone().into(),
            "--from".into(),
            common::data("NNelecposorig.txt").into(),
            "--expect".into(),
            "33".into(),
            "--out".into(),
            json.clone().into(),
        ],
        vec!["mesh".into(), fixed.clone().into(), "--electrodes".into(), json.clone().into(), "--fixed-surface".into(), "--out".into(), out.clone().into()],
    ];
    for args in &steps {
        let ran = common::eitmesh(args);
        assert!(ran.status.success(), "{args:?}: {}", String::from_utf8_lossy(&ran.stderr));
    }
    quality::assert_msh_is_the_mesh(&out);
    let g = quality::goals(&out);
    quality::assert_report_agrees(&out, &g);
    assert_eq!(g.areas.len(), 33);
    assert!(g.radius_ratio_mean >= 0.90, "mean radius ratio {:.4}", g.radius_ratio_mean);
    assert!(g.worst_area_error() <= 1.0, "{:?}", g.areas);
    assert!(g.dihedral_min >= 18.0, "least dihedral {:.2}°", g.dihedral_min);
}
