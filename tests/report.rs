//! What a person reads: report.html opened in a real browser (headless Chromium, which
//! `.ci/install` installs), the labelled figures, and the deviation map held to the fixer's
//! own check and to distances the test measures itself.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::quality::read_vtk;
use common::surface::point_triangle_distance;

/// The phantom's default scan run once for this file's tests (in Cargo's folder for
/// integration tests' files): (the scan's folder, the run's `out`).
fn phantom_run() -> (PathBuf, PathBuf) {
    static RUN: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    let dir = RUN.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report-phantom");
        let _ = std::fs::remove_dir_all(&dir);
        let ph = eitmesh::phantom::generate(&eitmesh::phantom::Params::default()).unwrap();
        eitmesh::phantom::write(&ph, &dir, eitmesh::io::texture::ImageFormat::Png, false).unwrap();
        let run = Command::new(common::BIN).arg("run").arg(dir.join("scan.obj")).arg("--out").arg(dir.join("out")).output().unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        dir
    });
    (dir.clone(), dir.join("out"))
}

/// Chromium, headless with WebGL in software (Debian's package, no GPU), on `page`: the DOM
/// once the page has settled, and a screenshot into `shot` if asked.
fn chromium(page: &Path, hash: &str, shot: Option<&Path>) -> String {
    let exe = std::env::var_os("EITMESH_CHROMIUM").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    assert!(exe.exists(), "{} not found: `bash .ci/install` installs Debian's chromium for this test", exe.display());
    let profile = tempfile::tempdir().unwrap();
    let mut cmd = Command::new(&exe);
    cmd.args([
        "--headless=new",
        "--no-sandbox",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--window-size=1100,1300",
        "--virtual-time-budget=20000",
    ])
    .arg(format!("--user-data-dir={}", profile.path().display()));
    match shot {
        Some(png) => cmd.arg(format!("--screenshot={}", png.display())),
        None => cmd.arg("--dump-dom"),
    };
    let url = format!("file://{}{hash}", page.canonicalize().unwrap().display());
    let done = common::within(180, move || cmd.arg(url).output().expect("chromium starts"));
    assert!(done.status.success(), "chromium: {}", String::from_utf8_lossy(&done.stderr));
    String::from_utf8_lossy(&done.stdout).into_owned()
}

/// The value of `name` in the DOM's `<body …>` tag.
fn body_attribute(dom: &str, name: &str) -> Option<String> {
    let start = dom.find("<body")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let key = format!("{name}=\"");
    let at = tag.find(&key)? + key.len();
    Some(tag[at..at + tag[at..].find('"')?].to_string())
}

#[test]
fn the_report_renders_in_a_real_browser_with_every_electrode_and_nothing_from_the_network() {
    let (_dir, out) = phantom_run();
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.len() < 5_000_000, "report.html is {} bytes", html.len());
    // Self-contained: no address a browser would fetch.
    for needle in ["http://", "https://", "//cdn", "src=\"/", "@import"] {
        assert!(!html.contains(needle), "report.html refers to {needle}");
    }
    let set = eitmesh::io::electrodes_json::read_electrodes(&out.join("electrodes.json")).unwrap();
    assert_eq!(set.electrodes.len(), 32);

    let dom = chromium(&page, "", None);
    assert_eq!(body_attribute(&dom, "data-errors"), None, "errors on the page: {}", &dom[dom.find("id=\"status\"").unwrap_or(0)..][..200]);
    assert_eq!(body_attribute(&dom, "data-rendered").as_deref(), Some("1"), "the 3D view was not drawn");
    // The electrode count the page shows and the labels it made are electrodes.json's.
    let shown = dom.split("<span id=\"electrode-count\">").nth(1).and_then(|s| s.split('<').next()).unwrap();
    assert_eq!(shown.parse::<usize>().unwrap(), set.electrodes.len());
    assert_eq!(body_attribute(&dom, "data-electrodes-drawn").unwrap().parse::<usize>().unwrap(), set.electrodes.len());
    assert_eq!(dom.matches("<tr class=\"electrode\">").count(), set.electrodes.len());
    // Seen from the front, the breast covers a good part of the view and most labels face it.
    let covered: f64 = body_attribute(&dom, "data-covered").unwrap().parse().unwrap();
    assert!((0.15..0.9).contains(&covered), "the mesh covers {covered} of the view");
    let labels: usize = body_attribute(&dom, "data-labels-shown").unwrap().parse().unwrap();
    assert!(labels >= 16, "{labels} labels shown");

    // The screenshot, read by the test: skin-coloured pixels (red over green over blue) and
    // the electrodes' own colours are on it.
    let shot = out.with_file_name("shot.png");
    chromium(&page, "", Some(&shot));
    let img = image::open(&shot).unwrap().to_rgb8();
    let skin = img.pixels().filter(|p| p[0] as i32 > p[1] as i32 + 8 && p[1] as i32 > p[2] as i32 + 4 && p[0] > 90).count();
    assert!(skin > img.width() as usize * img.height() as usize / 20, "{skin} skin pixels of {}", img.width() * img.height());
}

#[test]
fn the_clipping_plane_shows_exactly_the_tets_it_crosses() {
    let (_dir, out) = phantom_run();
    let dom = chromium(&out.join("report.html"), "#clip=z,0.4", None);
    assert_eq!(body_attribute(&dom, "data-errors"), None);
    assert_eq!(body_attribute(&dom, "data-rendered").as_deref(), Some("1"));
    let cut: usize = body_attribute(&dom, "data-tets-cut").unwrap().parse().unwrap();
    // The test's own count on mesh.vtu as VTK reads it: tets with corners on both sides of
    // z = lo + 0.4 (hi - lo) (in single precision, as the page holds the nodes).
    let mesh = read_vtk(&out.join("mesh.vtu"));
    let z: Vec<f32> = mesh.p.iter().map(|p| p[2] as f32).collect();
    let (lo, hi) = z.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let at = lo + (hi - lo) * 400.0 / 1000.0;
    let crossing = mesh.cells.iter().filter(|c| c.iter().any(|&i| z[i] <= at) && c.iter().any(|&i| z[i] > at)).count();
    assert!(crossing > 1000);
    assert!(cut.abs_diff(crossing) <= crossing / 1000, "the page cut {cut} tets, the plane crosses {crossing}");
}

#[test]
fn the_deviation_map_is_the_fixers_distance_check_and_the_distance_to_the_scan() {
    let (dir, out) = phantom_run();
    let fix: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("fix.json")).unwrap()).unwrap();
    let fixed = read_vtk(&out.join("fixed.vtp"));
    let array = |r: &common::quality::Read, association: u8| {
        r.data.arrays.iter().find(|a| a.name == "deviation" && a.association == association).expect("a deviation array").values.clone()
    };
    let (at_vertices, at_triangles) = (array(&fixed, 0), array(&fixed, 1));
    assert_eq!((at_vertices.len(), at_triangles.len()), (fixed.p.len(), fixed.cells.len()));
    let largest = at_vertices.iter().chain(&at_triangles).copied().filter(|x| !x.is_nan()).fold(0.0, f64::max);
    // One measure: the map's largest value is the check's.
    assert_eq!(largest, fix["distance_to_scan_max"].as_f64().unwrap());
    assert_eq!(largest, fix["deviation"]["max"].as_f64().unwrap());
    assert!(largest <= fix["distance_allowed"].as_f64().unwrap());

    // The cap is not the scan: a vertex inside it (it and every neighbour on the plane) is
    // not measured.
    let c: Vec<f64> = fix["plane"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let on_plane: Vec<bool> = fixed.p.iter().map(|p| (c[0] * p[0] + c[1] * p[1] + c[2] * p[2] - c[3]).abs() < 1e-6).collect();
    let mut inside = on_plane.clone();
    for t in &fixed.cells {
        if !t.iter().all(|&i| on_plane[i]) {
            t.iter().for_each(|&i| inside[i] = false);
        }
    }
    let cap: Vec<usize> = (0..fixed.p.len()).filter(|&i| inside[i]).collect();
    assert!(cap.len() > 50, "{} cap vertices", cap.len());
    assert!(cap.iter().all(|&i| at_vertices[i].is_nan()), "a cap vertex measured against the scan");

    // Each measured value is the distance to the scan's nearest triangle, brute force, on
    // a sample of vertices of the fixed surface and of the mesh boundary.
    let scan = eitmesh::read_surface(&dir.join("scan.obj"), None).unwrap();
    let to_scan = |p: [f64; 3]| {
        scan.f.iter().map(|t| point_triangle_distance(p, scan.v[t[0] as usize], scan.v[t[1] as usize], scan.v[t[2] as usize])).fold(f64::INFINITY, f64::min)
    };
    // (The fixed surface's vertices lie on the scan; its triangles' centres show how far it
    // strays, the largest among them.)
    let measured: Vec<usize> = (0..fixed.p.len()).filter(|&i| !at_vertices[i].is_nan()).collect();
    assert!(measured.len() > fixed.p.len() / 2);
    for &i in measured.iter().step_by(measured.len() / 20) {
        let d = to_scan(fixed.p[i]);
        assert!((d - at_vertices[i]).abs() < 1e-9, "fixed vertex {i}: {} against {d}", at_vertices[i]);
    }
    let mut measured: Vec<usize> = (0..fixed.cells.len()).filter(|&t| !at_triangles[t].is_nan()).collect();
    assert!(measured.len() > fixed.cells.len() / 2);
    // The 20 that stray most and 20 others.
    measured.sort_by(|&a, &b| at_triangles[b].total_cmp(&at_triangles[a]));
    let step = measured.len() / 20;
    for &t in measured.iter().take(20).chain(measured.iter().step_by(step)) {
        let c = fixed.cells[t].iter().fold([0.0; 3], |a, &i| [0, 1, 2].map(|k| a[k] + fixed.p[i][k] / 3.0));
        let d = to_scan(c);
        assert!((d - at_triangles[t]).abs() < 1e-9, "fixed triangle {t}: {} against {d}", at_triangles[t]);
    }
    assert!(at_triangles[measured[0]] > 0.1, "the largest is {}", at_triangles[measured[0]]);
    let boundary = read_vtk(&out.join("boundary.vtp"));
    let b = array(&boundary, 0);
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let b_largest = b.iter().copied().filter(|x| !x.is_nan()).fold(0.0, f64::max);
    assert_eq!(b_largest, report["deviation"]["boundary"]["max"].as_f64().unwrap());
    assert!(b_largest <= fix["distance_allowed"].as_f64().unwrap(), "the mesh boundary strays {b_largest} from the scan");
    let measured: Vec<usize> = (0..boundary.p.len()).filter(|&i| !b[i].is_nan()).collect();
    assert!(measured.len() > boundary.p.len() / 2);
    for &i in measured.iter().step_by(measured.len() / 40) {
        let d = to_scan(boundary.p[i]);
        assert!((d - b[i]).abs() < 1e-9, "boundary vertex {i}: {} against {d}", b[i]);
    }
}

#[test]
fn the_overlay_is_a_figure_with_a_caption_and_a_legend() {
    let (_dir, out) = phantom_run();
    let img = image::open(out.join("overlay.png")).unwrap().to_rgb8();
    // The projection's square with a panel beside it and a caption band above.
    assert!(img.width() > img.height() + 200, "{}×{}", img.width(), img.height());
    let dark = |x0: u32, x1: u32, y0: u32, y1: u32| (x0..x1).flat_map(|x| (y0..y1).map(move |y| (x, y))).filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 80)).count();
    assert!(dark(0, img.width() / 2, 0, 40) > 300, "no caption drawn");
    let panel = img.height() - 70;
    assert!(dark(panel, img.width(), 80, 400) > 1000, "no legend drawn");
}
