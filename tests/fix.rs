//! Surface fixing: real scans and the phantom come out closed, manifold, outward, without
//! self-intersections, with well-shaped triangles and on the scan; an analytic open sphere
//! gives the spherical cap's volume; a scan it cannot fix is refused with a diagnosis.

mod common;

use common::{data, quality};
use eitmesh::geometry::orient::signed_volume;
use eitmesh::mesh::SurfaceMesh;
use eitmesh::surface::fix::{fix, FixError, FixParams, FixReport, PlaneChoice};

/// The goals every fixed surface must meet, measured by the tests' own code (the fixer
/// refuses a surface by the crate's checks, so those cannot fail here): closed, manifold,
/// one piece, outward, not crossing itself, and the scan kept above the plane within the
/// allowance of it (VTK's distance to the fixed surface).
fn assert_good(name: &str, scan: &SurfaceMesh, s: &SurfaceMesh, r: &FixReport) {
    use common::surface::{crossing_pairs, edges_not_in_two, enclosed_volume, pieces};
    assert_eq!((edges_not_in_two(&s.f), pieces(&s.f)), (0, 1), "{name}: open or non-manifold edges, or pieces");
    assert!(enclosed_volume(&s.v, &s.f) > 0.0, "{name}: faces inward");
    assert_eq!(crossing_pairs(&s.v, &s.f), 0, "{name}: self-intersecting");
    let a = eitmesh::surface::fix::angle_report(&s.v, &s.f);
    assert!(a.share_at_least_30 >= 0.99, "{name}: only {:.3} of triangles have all angles ≥ 30°", a.share_at_least_30);
    assert_eq!(a.under_15, 0, "{name}: {} triangles under 15° (min {:.1}°)", a.under_15, a.min_angle);
    assert!(r.distance_allowed <= 0.1 * r.h + 4.0 * r.scan_noise + 1e-12);
    let above = |x: &[f64; 3]| r.plane.is_none_or(|p| p[0] * x[0] + p[1] * x[1] + p[2] * x[2] - p[3] > 0.0);
    let mut used = vec![false; scan.v.len()];
    scan.f.iter().flatten().for_each(|&i| used[i as usize] = true);
    let kept: Vec<[f64; 3]> = scan.v.iter().zip(&used).filter(|(x, &u)| u && above(x)).map(|(x, _)| *x).collect();
    let mut d = vec![0.0; kept.len()];
    eitmesh::bridge::vtk::ImplicitDistance::new(&s.v, &s.f).unwrap().evaluate(&kept, &mut d).unwrap();
    let far = d.iter().filter(|x| x.abs() > r.distance_allowed).count();
    assert!(
        kept.len() > 1000 && far as f64 <= 0.005 * kept.len() as f64,
        "{name}: {far} of {} scan vertices farther than {:.3} from the fixed surface",
        kept.len(),
        r.distance_allowed
    );
}

fn fixed(name: &str, params: &FixParams) -> (SurfaceMesh, FixReport, SurfaceMesh) {
    let scan = eitmesh::io::read_surface(&data(name), None).unwrap();
    let (s, r) = fix(&scan, params, None).unwrap_or_else(|e| panic!("{name}: {e}"));
    (s, r, scan)
}

/// Real scans and meshes (open and closed, a CAD part with sharp creases, an Artec scan with
/// its texture atlas, a textured cow), fixed with no options.
#[test]
fn real_scans_come_out_closed_and_well_shaped() {
    for name in ["bun_zipper.ply", "owl_decimated.ply", "NNscalp.stl", "fandisk.off", "pepper.ply", "spot_triangulated.obj"] {
        let (s, r, scan) = fixed(name, &FixParams::default());
        assert_good(name, &scan, &s, &r);
        assert!(r.volume_change_percent.abs() < 2.0, "{name}: volume changed {:.2} %", r.volume_change_percent);
    }
}

#[test]
fn the_bunny_base_is_cut_at_its_largest_hole_and_the_owl_gets_a_base() {
    let (_, r, _) = fixed("bun_zipper.ply", &FixParams::default());
    assert_eq!(r.loops.len(), 5, "the bunny's five base holes");
    assert_eq!(r.loops.iter().filter(|l| l.role == "base").count(), 1);
    assert!(r.plane.is_some() && r.cap_triangles > 0);
    let (_, owl, _) = fixed("owl_decimated.ply", &FixParams::default());
    assert!(owl.plane.is_some() && owl.cap_triangles > 0);
    assert_eq!(owl.clean.non_manifold_edges.len(), 1, "the owl's one non-manifold edge is reported");
}

#[test]
fn the_phantom_is_cut_parallel_to_its_chest_and_keeps_its_colour() {
    let ph = eitmesh::phantom::generate(&eitmesh::phantom::Params::default()).unwrap();
    let (s, r) = fix(&ph.scan, &FixParams::default(), None).unwrap();
    assert_good("phantom", &ph.scan, &s, &r);
    let plane = r.plane.expect("an open scan gets a base plane");
    let n = ph.truth.base_plane;
    let cos = plane[0] * n[0] + plane[1] * n[1] + plane[2] * n[2];
    assert!(cos > 0.99, "base plane normal {plane:?} vs truth {n:?}");
    assert_eq!(r.holes.len(), ph.truth.holes.len(), "every hole found and filled");
    // The markers' colours came along: vertices at a marker's centre are not skin-coloured.
    let colour = s.colour.as_ref().expect("colour kept");
    // The skin's colour: the per-channel median (most of the surface is skin).
    let skin: [i64; 3] = std::array::from_fn(|k| {
        let mut c: Vec<u8> = colour.iter().map(|x| x[k]).collect();
        let m = c.len() / 2;
        *c.select_nth_unstable(m).1 as i64
    });
    // Every marker: most of the fixed surface's vertices within 0.7 of its radius of its
    // centre are far from the skin's colour (its sectors' colours came along).
    for e in &ph.truth.electrodes {
        let near: Vec<usize> = (0..s.v.len()).filter(|&i| (0..3).map(|k| (s.v[i][k] - e.centre[k]).powi(2)).sum::<f64>() < (0.7 * e.radius).powi(2)).collect();
        let differ = near.iter().filter(|&&i| (0..3).map(|k| (colour[i][k] as i64 - skin[k]).abs()).sum::<i64>() > 60).count();
        assert!(near.len() >= 5 && 2 * differ > near.len(), "marker {}: only {differ} of {} vertices near its centre unlike skin", e.id, near.len());
    }
}

/// At the paper's resolution (h about 1 mm) the automatic plane first meets the phantom's
/// skin where it folds, so the cut outline nearly touches itself: the plane rises past it
/// and the surface comes out good (it used to fail its self-intersection check).
#[test]
fn the_phantom_fixes_at_1_mm_past_the_folds_of_its_cut() {
    let ph = eitmesh::phantom::generate(&eitmesh::phantom::Params::default()).unwrap();
    let (s, r) = fix(&ph.scan, &FixParams { h: Some(0.97), ..FixParams::default() }, None).unwrap();
    assert_good("phantom at h = 0.97", &ph.scan, &s, &r);
    // The rim, cut just above the cap, keeps a quarter of h clear of itself.
    let [nx, ny, nz, d] = r.plane.expect("a base plane");
    let n = [nx, ny, nz];
    let outline = eitmesh::surface::pinch::plane_outline(&s.v, &s.f, n.map(|c| c * (d + 0.05)), n);
    assert!(!outline.is_empty());
    assert_eq!(eitmesh::surface::pinch::pinch(&outline, 0.25 * 0.97, 0.97), None);
    assert!(r.plane_raised > 0.0, "the plane stayed where the outline pinches");
}

/// A sphere of radius 40 open below a wavy rim, with two small holes: the fixed surface
/// holds the spherical cap above the plane it chose.
#[test]
fn an_open_sphere_gives_the_volume_of_its_cap() {
    let ball = eitmesh::geometry::icosphere::icosphere(40.0, 6);
    let keep = |t: &[u32; 3]| {
        let c = [0, 1, 2].map(|k| t.iter().map(|&i| ball.v[i as usize][k]).sum::<f64>() / 3.0);
        let a = c[1].atan2(c[0]);
        let rim = -10.0 + 3.0 * (5.0 * a).sin();
        let hole = |x: [f64; 3]| (0..3).map(|k| (c[k] - x[k]).powi(2)).sum::<f64>() < 9.0;
        c[2] > rim && !hole([0.0, 0.0, 40.0]) && !hole([28.28, 0.0, 28.28])
    };
    let f: Vec<[u32; 3]> = ball.f.iter().filter(|t| keep(t)).copied().collect();
    let open = SurfaceMesh::new(ball.v.clone(), f);
    let (s, r) = fix(&open, &FixParams { h: Some(2.5), ..FixParams::default() }, None).unwrap();
    assert_good("open sphere", &open, &s, &r);
    let p = r.plane.unwrap();
    assert!(p[2] > 0.999, "plane normal {p:?}");
    let d = p[3] / p[2];
    assert!(d > -7.0 && d < -5.5, "the plane sits just above the rim (highest -7, plus a triangle and a margin): {d}");
    let hc = 40.0 - d;
    let cap = std::f64::consts::PI * hc * hc * (3.0 * 40.0 - hc) / 3.0;
    let v = signed_volume(&s.v, &s.f);
    assert!((v - cap).abs() < 0.01 * cap, "volume {v:.0} vs cap {cap:.0}");
    assert_eq!(r.holes.len(), 2);
}

#[test]
fn a_face_mask_whose_rim_no_plane_can_cut_is_capped_where_it_is_whole() {
    // fran_cut's open edge runs round a face: a plane past its deepest point would keep only
    // the tip of the nose (5 % of the scan). Its top and bottom rows run edge-on from the
    // front, so no membrane over the edge clears the skin; a cone to a point behind it does.
    let scan = eitmesh::io::read_surface(&data("fran_cut.obj"), None).unwrap();
    let (s, r) = fix(&scan, &FixParams::default(), None).unwrap_or_else(|e| panic!("fran_cut: {e}"));
    assert_good("fran_cut", &scan, &s, &r);
    assert_eq!((r.plane, r.capped_in_place), (None, Some("cone")));
    // The whole face is kept: all but a handful of the scan's vertices (the edge's hanging
    // triangles dropped) lie within the allowance of the fixed surface.
    assert!(r.scan_far_share < 0.002, "{:.2} % of the face is far from the fixed surface", 100.0 * r.scan_far_share);
    // The face's colour came along from its texture: dark and light both.
    let colour = s.colour.as_ref().expect("colour carried from the texture");
    let lightness: Vec<u32> = colour.iter().map(|c| c[0] as u32 + c[1] as u32 + c[2] as u32).collect();
    assert!(lightness.iter().max().unwrap() - lightness.iter().min().unwrap() > 200, "the face's colours vary");
}

#[test]
fn a_given_plane_that_cuts_the_scan_into_pieces_is_refused_naming_the_share_kept() {
    // The plane past fran_cut's open edge (what `auto` would fit): given by hand, it is the
    // user's choice, so it is refused rather than replaced.
    let scan = eitmesh::io::read_surface(&data("fran_cut.obj"), None).unwrap();
    let plane = eitmesh::surface::base_plane::Plane::from_coefficients([0.8113, -0.03146, -0.5837, 0.1239]).unwrap();
    match fix(&scan, &FixParams { plane: PlaneChoice::Given(plane), ..FixParams::default() }, None) {
        Err(e @ FixError::PlaneSplits { kept, .. }) => {
            assert!(kept < 0.5, "{kept}");
            assert!(e.to_string().contains("--plane"), "{e}");
        }
        other => panic!("expected PlaneSplits, got {:?}", other.map(|(_, r)| r.output)),
    }
}

#[test]
fn a_surface_that_misses_the_scan_is_refused() {
    // At h = a fifth of the bunny, remeshing would leave a handful of triangles that lie on
    // the scan but miss most of it: refused either way (h too coarse, or the scan missed).
    let scan = eitmesh::io::read_surface(&data("bun_zipper.ply"), None).unwrap();
    for h in [0.04, 0.02] {
        let r = fix(&scan, &FixParams { h: Some(h), ..Default::default() }, None);
        assert!(matches!(r, Err(FixError::Params(_) | FixError::Misses { .. } | FixError::Strays { .. })), "h = {h}: {:?}", r.map(|(_, r)| r.output));
    }
}

#[test]
fn the_angel_is_refused_with_the_hole_named_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fixed.vtp");
    let run = std::process::Command::new(common::BIN).arg("fix").arg(data("angel_decimated.ply")).arg("--out").arg(&out).output().unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("hole") && err.contains("centred at") && err.contains("--max-hole"), "{err}");
    assert!(!out.exists());
    let scan = eitmesh::io::read_surface(&data("angel_decimated.ply"), None).unwrap();
    assert!(matches!(fix(&scan, &FixParams::default(), None), Err(FixError::HoleTooLarge { .. })));
}

#[test]
fn the_cli_writes_a_surface_vtk_reads_and_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let (out, json) = (dir.path().join("fixed.vtp"), dir.path().join("fix.json"));
    let run = std::process::Command::new(common::BIN)
        .arg("fix")
        .arg(data("owl_decimated.ply"))
        .args(["--h", "4", "--out"])
        .arg(&out)
        .arg("--report")
        .arg(&json)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let ours = eitmesh::io::read_surface(&out, None).unwrap();
    let vtk = eitmesh::bridge::vtk::read_file(&out).unwrap();
    assert_eq!(vtk.points.len(), 3 * ours.v.len());
    assert_eq!(vtk.cell_types.len(), ours.f.len());
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in ["plane", "loops", "holes", "clean", "angles", "distance_to_scan_max", "volume_change_percent", "seconds"] {
        assert!(r.get(key).is_some(), "fix.json lacks {key}");
    }
    assert_eq!(r["output"]["triangles"].as_u64().unwrap() as usize, ours.f.len());
}

#[test]
fn a_fixed_scan_meshes_to_the_goals_at_the_default_h_of_its_own_edges() {
    // `fix` at its default h, then `mesh --fixed-surface` with no h and no electrodes: h is
    // the fixed surface's mean edge. (A thirtieth of the owl's extent, 2.3 times that, gave
    // a mean radius ratio of 0.887 between the fine boundary and the coarse inside.)
    let dir = tempfile::tempdir().unwrap();
    let (fixed, out) = (dir.path().join("fixed.vtp"), dir.path().join("m"));
    let eitmesh = |args: &[&std::ffi::OsStr]| std::process::Command::new(common::BIN).args(args).output().unwrap();
    let run = eitmesh(&["fix".as_ref(), data("owl_decimated.ply").as_os_str(), "--out".as_ref(), fixed.as_os_str()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let run = eitmesh(&["mesh".as_ref(), fixed.as_os_str(), "--fixed-surface".as_ref(), "--out".as_ref(), out.as_os_str()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let surface = eitmesh::io::read_surface(&fixed, None).unwrap();
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let h = r["h"].as_f64().unwrap();
    assert!((h - eitmesh::surface::clean::mean_edge(&surface.v, &surface.f)).abs() < 1e-9 * h, "h {h}");
    assert!(r["fixed_surface"].as_bool().unwrap());
    let (mean, least) = (r["quality"]["radius_ratio_mean"].as_f64().unwrap(), r["quality"]["dihedral_min"].as_f64().unwrap());
    assert!(mean >= 0.90 && least >= 18.0, "radius ratio mean {mean:.3}, least dihedral {least:.1}°");
}

#[test]
fn a_given_plane_is_used_and_a_plane_missing_the_scan_is_an_error() {
    let (_, r, _) = fixed("owl_decimated.ply", &FixParams::default());
    let auto = r.plane.unwrap();
    let lifted = [auto[0], auto[1], auto[2], auto[3] + 5.0];
    let given = eitmesh::surface::base_plane::Plane::from_coefficients(lifted).unwrap();
    let (_, r2, _) = fixed("owl_decimated.ply", &FixParams { plane: PlaneChoice::Given(given), ..FixParams::default() });
    assert!((r2.plane.unwrap()[3] - lifted[3]).abs() < 1e-9);
    assert!(r2.volume < r.volume);
    let away = eitmesh::surface::base_plane::Plane::from_coefficients([auto[0], auto[1], auto[2], auto[3] + 1e4]).unwrap();
    let scan = eitmesh::io::read_surface(&data("owl_decimated.ply"), None).unwrap();
    assert!(fix(&scan, &FixParams { plane: PlaneChoice::Given(away), ..FixParams::default() }, None).is_err());
}

/// `eitmesh run` on the phantom: every output written and readable by VTK, every electrode
/// identified, on the fixed surface near its true place and tagged on the boundary.
#[test]
fn run_takes_the_phantom_scan_to_a_tagged_volume_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let ph = eitmesh::phantom::generate(&eitmesh::phantom::Params::default()).unwrap();
    eitmesh::phantom::write(&ph, dir.path(), eitmesh::io::texture::ImageFormat::Png, false).unwrap();
    let out = dir.path().join("out");
    let run =
        std::process::Command::new(common::BIN).arg("run").arg(dir.path().join("scan.obj")).arg("--out").arg(&out).args(["--expect", "32"]).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    for f in [
        "mesh.vtu",
        "boundary.vtp",
        "mesh.msh",
        "fwd_model.mat",
        "mesh_pyeit.npz",
        "electrodes.json",
        "report.json",
        "quality.png",
        "fixed.vtp",
        "fix.json",
        "overlay.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let vtk = eitmesh::bridge::vtk::read_file(&out.join("mesh.vtu")).unwrap();
    assert!(vtk.cell_types.iter().all(|&c| c == 10), "tetrahedra only");
    let boundary = eitmesh::bridge::vtk::read_file(&out.join("boundary.vtp")).unwrap();
    let tags = boundary.arrays.iter().find(|a| a.name == "electrode").expect("electrode cell data");
    let set = eitmesh::io::electrodes_json::read_electrodes(&out.join("electrodes.json")).unwrap();
    assert_eq!(set.electrodes.len(), 32);
    for e in &set.electrodes {
        assert!(tags.values.iter().any(|&t| t as u32 == e.id), "electrode {} has no faces", e.id);
        let truth = ph.truth.electrodes.iter().find(|t| t.id == e.id).expect("a true ID");
        let d = (0..3).map(|k| (truth.centre[k] - e.centre[k]).powi(2)).sum::<f64>().sqrt();
        assert!(d < 1.0, "electrode {} is {d:.2} mm from its true centre", e.id);
    }
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert!(report["validation"].is_object());
    // The goals (mean radius ratio 0.90, no tet under 18°, electrode area within 1 %)
    // measured by the tests' own code on the files as VTK reads them; report.json and the
    // .msh a solver reads hold the same mesh. The least radius ratio is held at the cap
    // lift's floor of 0.4.
    quality::assert_msh_is_the_mesh(&out);
    let goals = quality::goals(&out);
    quality::assert_report_agrees(&out, &goals);
    assert!(goals.dihedral_min >= 18.0, "least dihedral {:.2}°", goals.dihedral_min);
    let rr = goals.radius_ratio_mean;
    assert!(rr >= 0.90, "mean radius ratio {rr}");
    let least = goals.radius_ratio_min;
    assert!(least >= 0.40, "least radius ratio {least}");
    // The .vtu's min_dihedral array, as ParaView shows it, is each tet's own.
    let vtu_min: Vec<f64> = vtk.arrays.iter().find(|a| a.name == "min_dihedral").expect("min_dihedral cell data").values.clone();
    let read = quality::read_vtk(&out.join("mesh.vtu"));
    for (t, &d) in read.cells.iter().zip(&vtu_min) {
        let (_, least) = quality::tet_shape(read.p[t[0]], read.p[t[1]], read.p[t[2]], read.p[t[3]]).unwrap();
        assert!((least - d).abs() < 1e-4, "min_dihedral {d} for a tet of {least}°");
    }
    let worst = goals.worst_area_error();
    assert!(worst <= 1.0, "electrode area error up to {worst:.2} %");
    // The skin's edges far from the electrodes are coarser than theirs (3 asked; measured
    // 2.56 on this seed, 1.5-2.6 on seeds 1-5: the skin keeps sizes of its own there).
    let ratio = report["size_ratio"].as_f64().unwrap_or(0.0);
    assert!((1.3..4.0).contains(&ratio), "size ratio {ratio} (3 asked)");
    // Same input, same seed, another process (other hash orders): the same mesh.
    let again = dir.path().join("again");
    let run = std::process::Command::new(common::BIN).arg("run").arg(dir.path().join("scan.obj")).arg("--out").arg(&again).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    for f in ["mesh.vtu", "mesh.msh", "fwd_model.mat", "mesh_pyeit.npz"] {
        assert!(std::fs::read(out.join(f)).unwrap() == std::fs::read(again.join(f)).unwrap(), "two runs gave different {f}");
    }
    // The forward check: reciprocal to round-off, and a change on refinement that is neither
    // nothing nor gross (2.9 % measured at the default h).
    let fwd = &report["forward"];
    assert!(fwd["reciprocity_error"].as_f64().unwrap() < 1e-9, "{fwd}");
    let change = fwd["refinement_change"].as_f64().unwrap();
    assert!(change > 1e-4 && change < 0.1, "{fwd}");
    assert_eq!(fwd["refined_tets"].as_u64().unwrap(), 8 * report["tets"].as_u64().unwrap());
}

/// `eitmesh run` with `args` on a phantom written to a new folder (its output in `out`
/// there): the folder and the run.
fn run_on_phantom(params: eitmesh::phantom::Params, args: &[&str]) -> (tempfile::TempDir, std::process::Output) {
    let dir = tempfile::tempdir().unwrap();
    let ph = eitmesh::phantom::generate(&params).unwrap();
    eitmesh::phantom::write(&ph, dir.path(), eitmesh::io::texture::ImageFormat::Png, false).unwrap();
    let run = std::process::Command::new(common::BIN)
        .arg("run")
        .arg(dir.path().join("scan.obj"))
        .arg("--out")
        .arg(dir.path().join("out"))
        .args(args)
        .output()
        .unwrap();
    (dir, run)
}

/// The report.json of a run that must have succeeded, and its mesh's goals measured by the
/// tests' own code from mesh.vtu and boundary.vtp (report.json saying the same).
fn report_of((dir, run): &(tempfile::TempDir, std::process::Output)) -> (serde_json::Value, quality::Goals) {
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let out = dir.path().join("out");
    let goals = quality::goals(&out);
    quality::assert_report_agrees(&out, &goals);
    (serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap(), goals)
}

#[test]
fn run_halves_the_edges_where_the_fixed_surface_strays_from_the_scan() {
    // 14 mm markers: at h = 2.8 (a fifth of them) the remeshed skin strays about 0.9 mm
    // from the scan by the nipple, over the 0.68 allowed. The edges there are halved and
    // the surface remeshed: the run keeps its h, and the surface keeps to its allowance.
    let params = eitmesh::phantom::Params { diameter: 14.0, ..Default::default() };
    let ran = run_on_phantom(params, &["--diameter", "14"]);
    let (report, _) = report_of(&ran);
    assert_eq!(report["h"].as_f64().unwrap(), 2.8);
    assert_eq!(report["electrodes"].as_array().unwrap().len(), 32);
    let fix: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(ran.0.path().join("out").join("fix.json")).unwrap()).unwrap();
    assert!(fix["refined_places"].as_u64().is_some_and(|n| n > 0), "no place refined: {}", fix["refined_places"]);
    // Measured here again: VTK reads the fixed surface and measures each of its vertices'
    // distance to the scan (vtkImplicitPolyDataDistance), over the skin (more than 3 h
    // above the base plane's cap, away from the scan's holes in its truth.json).
    let allowed = fix["distance_allowed"].as_f64().unwrap();
    let plane: Vec<f64> = fix["plane"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let truth: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(ran.0.path().join("truth.json")).unwrap()).unwrap();
    let holes: Vec<([f64; 3], f64)> = truth["holes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| {
            let c: Vec<f64> = h["centre"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            ([c[0], c[1], c[2]], h["diameter"].as_f64().unwrap())
        })
        .collect();
    let fixed = eitmesh::bridge::vtk::read_file(&ran.0.path().join("out").join("fixed.vtp")).unwrap();
    let skin: Vec<[f64; 3]> = fixed
        .points
        .chunks(3)
        .map(|p| [p[0], p[1], p[2]])
        .filter(|p| plane[0] * p[0] + plane[1] * p[1] + plane[2] * p[2] - plane[3] > 3.0 * 2.8)
        .filter(|p| holes.iter().all(|(c, d)| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt() > 0.5 * d + 2.8))
        .collect();
    let scan = eitmesh::io::read_surface(&ran.0.path().join("scan.obj"), None).unwrap();
    let mut distance = vec![0.0; skin.len()];
    eitmesh::bridge::vtk::ImplicitDistance::new(&scan.v, &scan.f).unwrap().evaluate(&skin, &mut distance).unwrap();
    let worst = distance.iter().map(|d| d.abs()).fold(0.0, f64::max);
    assert!(skin.len() > 1000 && worst <= allowed, "{} skin vertices, the farthest {worst:.3} from the scan (allowed {allowed:.3})", skin.len());
}

#[test]
fn every_electrode_outline_is_kept_in_the_boundary_on_phantom_seed_10() {
    // Electrode 21's outline had one edge the boundary lacked (its flip left a tet of 9.4°,
    // under the floor of 10° then): a triangle crossed the outline, 1.38 % of the area lost.
    let (_, goals) = report_of(&run_on_phantom(eitmesh::phantom::Params { seed: 10, ..Default::default() }, &[]));
    let worst = goals.worst_area_error();
    assert!(worst <= 1.0, "electrode area error {worst:.2} %");
    assert!(goals.dihedral_min >= 18.0);
}

#[test]
fn no_tet_is_left_under_radius_ratio_0_35_on_phantom_seeds_1_and_6() {
    // Seed 1 kept a cap of 0.24 by the rim that no collapse mended, seed 6 one of 0.22 that
    // the sliver lift made; their nodes move to raise their star's least (then 0.40 each;
    // the lift works on tets under 0.4, and cannot always reach it).
    for seed in [1, 6] {
        let (_, goals) = report_of(&run_on_phantom(eitmesh::phantom::Params { seed, ..Default::default() }, &[]));
        let least = goals.radius_ratio_min;
        assert!(least >= 0.35, "seed {seed}: least radius ratio {least:.3}");
        assert!(goals.dihedral_min >= 18.0);
    }
}

#[test]
fn every_outline_is_drawn_on_phantom_seed_1() {
    // Electrode 24's outline had a side that could not be drawn (it passed next to a vertex
    // its own outline had taken): tagged by distance, its area was 0.90 % off. Drawn half a
    // side on: 0.20 %.
    let (_, goals) = report_of(&run_on_phantom(eitmesh::phantom::Params { seed: 1, ..Default::default() }, &[]));
    let worst = goals.worst_area_error();
    assert!(worst <= 0.5, "electrode area error {worst:.2} %");
}

#[test]
fn electrode_areas_hold_at_a_steep_gradient() {
    // At --gradient 0.5 the skin next to electrode 30 of seed 1 is coarse; one of its outline
    // points went into a triangle 2.4 off the surface, which held the point more centrally
    // than the one it lay on: the electrode was 5.1 % too large. Now 0.27 %.
    let (_, goals) = report_of(&run_on_phantom(eitmesh::phantom::Params { seed: 1, ..Default::default() }, &["--gradient", "0.5"]));
    let worst = goals.worst_area_error();
    assert!(worst <= 1.0, "electrode area error {worst:.2} %");
    assert!(goals.dihedral_min >= 18.0);
}

#[test]
fn the_base_plane_of_phantom_seed_8_rises_as_far_as_it_may_and_the_mean_holds() {
    // Its skin meets the cap at 59.9° at the highest plane allowed, under the 60° wanted:
    // the plane stayed where it was, and the rim's wedge (interior angle 25-42°) held the
    // mean radius ratio at 0.897. Raised as far as it may: 0.902.
    let run = run_on_phantom(eitmesh::phantom::Params { seed: 8, ..Default::default() }, &[]);
    let (_, goals) = report_of(&run);
    let fix: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.0.path().join("out").join("fix.json")).unwrap()).unwrap();
    let raised = fix["plane_raised"].as_f64().unwrap();
    assert!(raised > 6.0, "base plane raised {raised}");
    let mean = goals.radius_ratio_mean;
    assert!(mean >= 0.90, "mean radius ratio {mean:.4}");
    assert!(goals.dihedral_min >= 18.0);
}

#[test]
fn the_rim_is_not_refined_and_the_mean_holds_with_16_electrodes() {
    // The curvature sizes read the rim's skin and cap together, as strong curvature: the
    // rim's triangles came out at 0.65-0.7 h, the cap graded from them to its coarse middle
    // within a few mm (those tets at a mean radius ratio of 0.83), and the mesh with 16
    // electrodes averaged 0.898. Read on each side apart: 0.906.
    let run = run_on_phantom(eitmesh::phantom::Params { electrodes: 16, ..Default::default() }, &[]);
    let (report, goals) = report_of(&run);
    let mean = goals.radius_ratio_mean;
    assert!(mean >= 0.904, "mean radius ratio {mean:.4}");
    assert!(goals.dihedral_min >= 18.0);
    // The rim's edges (the cap's boundary, on the base plane) are about h long.
    let fixed = eitmesh::io::read_surface(&run.0.path().join("out").join("fixed.vtp"), None).unwrap();
    let fix: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.0.path().join("out").join("fix.json")).unwrap()).unwrap();
    let plane: Vec<f64> = fix["plane"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let height = |x: [f64; 3]| x[0] * plane[0] + x[1] * plane[1] + x[2] * plane[2] - plane[3];
    let on_plane = |i: u32| height(fixed.v[i as usize]).abs() < 1e-3;
    let creases = eitmesh::geometry::features::sharp_edges(&fixed.v, &fixed.f, 60.0);
    let rim: Vec<f64> = creases
        .iter()
        .filter(|&&(a, b)| on_plane(a) && on_plane(b))
        .map(|&(a, b)| {
            let (p, q) = (fixed.v[a as usize], fixed.v[b as usize]);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .collect();
    assert!(rim.len() > 100, "{} rim edges", rim.len());
    let mean_rim = rim.iter().sum::<f64>() / rim.len() as f64;
    let h = report["h"].as_f64().unwrap();
    assert!(mean_rim > 0.85 * h, "rim edges {mean_rim:.2} long at h = {h}");
}

/// A mesh keeping tets under the floor angle is made again from the next seeds and the
/// best given. No input at hand keeps any under 18° (phantom seed 5 at h = 2.1 kept three,
/// the least 13.9°, by the base's rim, until its base plane rose to steeper skin): a floor
/// of 42°, which none of the seeds' meshes of a capped sphere reaches, stands in. The
/// first of a few sizes where a later seed beats the first is used (were the first seed's
/// the best, a mesher that never tried again would pass).
#[test]
fn a_mesh_keeping_slivers_is_tried_again_from_the_next_seeds_and_the_best_given() {
    use eitmesh::volume::mesher::{mesh_volume, mesh_volume_retrying, MeshParams};
    let ball = eitmesh::geometry::icosphere::icosphere(50.0, 4);
    let f: Vec<[u32; 3]> = ball.f.iter().filter(|t| t.iter().map(|&i| ball.v[i as usize][2]).sum::<f64>() / 3.0 > -20.0).copied().collect();
    let open = SurfaceMesh::new(ball.v.clone(), f);
    let mut tried = Vec::new();
    for h in [6.0, 5.0, 7.0, 5.5, 6.5] {
        let (surface, _) = fix(&open, &FixParams { h: Some(h), ..FixParams::default() }, None).unwrap();
        let params = MeshParams { fixed_surface: true, min_dihedral: 42.0, ..MeshParams::new(h, 1.0) };
        let each: Vec<f64> = (0..4)
            .map(|k| {
                let seeded = MeshParams { spring: eitmesh::volume::spring::SpringParams { seed: 1 + k, ..params.spring.clone() }, ..params.clone() };
                mesh_volume(&surface, None, &[], &seeded, &|_, _| {}).unwrap().report.quality.dihedral_min
            })
            .collect();
        assert!(each.iter().all(|&d| d >= 18.0), "least angles of seeds 1-4 at h = {h}: {each:?}");
        let best = (0..4).max_by(|&i, &j| each[i].total_cmp(&each[j])).unwrap();
        tried.push((h, each.clone()));
        if best == 0 || each[best] >= 42.0 {
            continue;
        }
        let vm = mesh_volume_retrying(&surface, None, &[], &params, 3, &|_, _| {}).unwrap();
        assert_eq!(vm.report.seed, 1 + best as u64, "least angles of seeds 1-4 at h = {h}: {each:?}");
        assert_eq!(vm.report.quality.dihedral_min, each[best]);
        return;
    }
    panic!("no size where a later seed is best and all stay under 42°: {tried:?}");
}

/// A sphere cut flat and capped by `fix`, meshed with its surface nodes fixed (as `run`
/// does): the flat cap's coplanar nodes must not leave flat tets, and the quality goals hold.
#[test]
fn a_capped_sphere_meshes_to_the_quality_goals_with_its_surface_fixed() {
    let ball = eitmesh::geometry::icosphere::icosphere(50.0, 5);
    let f: Vec<[u32; 3]> = ball.f.iter().filter(|t| t.iter().map(|&i| ball.v[i as usize][2]).sum::<f64>() / 3.0 > -20.0).copied().collect();
    let (surface, _) = fix(&SurfaceMesh::new(ball.v.clone(), f), &FixParams { h: Some(4.0), ..FixParams::default() }, None).unwrap();
    let params = eitmesh::volume::mesher::MeshParams { fixed_surface: true, ..eitmesh::volume::mesher::MeshParams::new(4.0, 1.0) };
    let vm = eitmesh::volume::mesher::mesh_volume(&surface, None, &[], &params, &|_, _| {}).unwrap();
    let (mean, _, least) = quality::of_tets(&vm.mesh.p, &vm.mesh.t);
    assert!(mean >= 0.90, "radius ratio mean {mean:.3}");
    assert!(least >= 18.0, "min dihedral {least:.1}°");
    let v: f64 = signed_volume(&surface.v, &surface.f);
    let mesh_volume: f64 = vm
        .mesh
        .t
        .iter()
        .map(|t| {
            let [a, b, c, d] = t.map(|i| vm.mesh.p[i as usize]);
            eitmesh::volume::quality::volume(a, b, c, d)
        })
        .sum();
    assert!((mesh_volume - v).abs() < 0.005 * v, "{mesh_volume} vs {v}");
}

#[test]
fn an_h_needing_more_memory_than_the_machine_has_is_refused_at_once() {
    // The owl (about 200 mm across) at h = 0.001: some 1e11 triangles.
    let scan = eitmesh::io::read_surface(&data("owl_decimated.ply"), None).unwrap();
    let err = fix(&scan, &FixParams { h: Some(0.001), ..FixParams::default() }, None).map(|_| ()).unwrap_err();
    assert!(matches!(err, FixError::Params(_)), "{err}");
    assert!(err.to_string().contains("triangles") && err.to_string().contains("larger --h"), "{err}");
    // As `run` fixes it, to the volume's sizes: their table is refused first.
    let err = eitmesh::pipeline::fix_for_volume(&scan, Vec::new(), true, 0.001, (3.0, 0.25), &FixParams { h: Some(0.001), ..FixParams::default() })
        .map(|_| ())
        .unwrap_err();
    assert!(err.to_string().contains("table of sizes") && err.to_string().contains("larger --h"), "{err}");
}

/// The unseen scan whose jagged base left the cap open at the automatic plane: `fix` with no
/// options raises the plane instead, and the surface VTK reads back is closed and manifold
/// (every edge in exactly two triangles, counted here from VTK's cells).
#[test]
fn a_cap_left_open_by_the_plane_is_cut_again_higher() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fixed.vtp");
    let run = std::process::Command::new(common::BIN).arg("fix").arg(data("unseen/breast_cap_fails.ply")).arg("--out").arg(&out).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let vtk = eitmesh::bridge::vtk::read_file(&out).unwrap();
    assert!(vtk.cell_types.iter().all(|&c| c == 5), "triangles only");
    let mut edges = std::collections::HashMap::new();
    for w in vtk.offsets.windows(2) {
        let t = &vtk.connectivity[w[0] as usize..w[1] as usize];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let bad = edges.values().filter(|&&n| n != 2).count();
    assert!(!edges.is_empty() && bad == 0, "{bad} of {} edges not in exactly two triangles", edges.len());
}

/// `run` at the paper's size (h = 0.97 on the phantom, the README's table row of some 280k
/// tets): the goals on the tests' own measure of the files, and mesh.msh that mesh.
#[test]
fn run_at_the_papers_size_meets_the_goals() {
    let ran = run_on_phantom(eitmesh::phantom::Params::default(), &["--h", "0.97", "--no-forward-check"]);
    let (_, goals) = report_of(&ran);
    quality::assert_msh_is_the_mesh(&ran.0.path().join("out"));
    assert!(goals.tets > 250_000, "{} tets", goals.tets);
    assert!(goals.radius_ratio_mean >= 0.90, "mean radius ratio {:.4}", goals.radius_ratio_mean);
    assert!(goals.dihedral_min >= 18.0, "least dihedral {:.3}°", goals.dihedral_min);
    assert!(goals.worst_area_error() <= 1.0, "electrode areas {:?}", goals.areas);
}
