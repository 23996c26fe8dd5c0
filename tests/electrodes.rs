//! Electrode detection on phantoms against their truth.json: every marker found and
//! identified, no wrong ID, centres within 0.5 mm, radii within 5 %, under the lighting,
//! white balance, compression, blur and resolution a real scan has.

mod common;

use common::eitmesh;
use eitmesh::electrodes::detect::{detect, Detection, Options};
use eitmesh::mesh::SurfaceMesh;
use eitmesh::phantom::{self, Params, Phantom};

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Checks detection against the truth; returns (max centre error, max radius error %).
fn compare(ph: &Phantom, d: &Detection, what: &str) -> (f64, f64) {
    assert!(d.rejected.is_empty(), "{what}: rejected {:?}", d.rejected);
    assert_eq!(d.electrodes.len(), ph.truth.electrodes.len(), "{what}: found {:?}", d.electrodes.iter().map(|e| e.id).collect::<Vec<_>>());
    let mut worst = (0.0f64, 0.0f64);
    let mut signed = Vec::new();
    for t in &ph.truth.electrodes {
        let e = d.electrodes.iter().find(|e| e.id == t.id).unwrap_or_else(|| panic!("{what}: electrode {} not found", t.id));
        assert_eq!(e.code, t.code, "{what}: electrode {}", t.id);
        let err = dist(e.centre, t.centre);
        let rerr = 100.0 * (e.radius - t.radius).abs() / t.radius;
        signed.push(100.0 * (e.radius - t.radius) / t.radius);
        worst = (worst.0.max(err), worst.1.max(rerr));
        let dot: f64 = (0..3).map(|k| e.normal[k] * t.normal[k]).sum();
        assert!(dot > 0.98, "{what}: electrode {} normal off by {:.1}°", t.id, dot.acos().to_degrees());
    }
    signed.sort_by(f64::total_cmp);
    eprintln!("{what}: radius error % min {:.2} median {:.2} max {:.2}", signed[0], signed[signed.len() / 2], signed[signed.len() - 1]);
    assert!(worst.0 <= 0.5, "{what}: centre error {:.3} mm", worst.0);
    assert!(worst.1 <= 5.0, "{what}: radius error {:.2} %", worst.1);
    worst
}

fn run(ph: &Phantom, scan: &SurfaceMesh, what: &str) -> (f64, f64) {
    let d = detect(scan, &Options::default()).unwrap();
    if let Ok(dir) = std::env::var("EITMESH_DEBUG_DIR") {
        let name = what.replace(' ', "_").replace(['(', ')'], "");
        eitmesh::electrodes::overlay::overlay(&d).save(format!("{dir}/{name}.png")).unwrap();
    }
    compare(ph, &d, what)
}

#[test]
fn default_phantom() {
    let ph = phantom::generate(&Params::default()).unwrap();
    let w = run(&ph, &ph.scan, "seed 1");
    eprintln!("seed 1: max centre error {:.3} mm, max radius error {:.2} %", w.0, w.1);
}

/// What a scan does to the texture: white balance (±10 %), blur (σ ≤ 1 texel), JPEG.
fn degrade(img: &image::RgbImage, seed: u64) -> image::RgbImage {
    let gains = [1.0 + 0.1 * ((seed * 7 % 5) as f32 / 2.0 - 1.0), 1.0, 1.0 - 0.1 * ((seed * 3 % 5) as f32 / 2.0 - 1.0)];
    let mut out = img.clone();
    for p in out.pixels_mut() {
        for k in 0..3 {
            p.0[k] = (p.0[k] as f32 * gains[k]).round().clamp(0.0, 255.0) as u8;
        }
    }
    let sigma = (seed % 4) as f32 / 3.0;
    if sigma > 0.0 {
        out = image::imageops::blur(&out, sigma);
    }
    if seed % 2 == 0 {
        let mut bytes = Vec::new();
        out.write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 85)).unwrap();
        out = image::load_from_memory(&bytes).unwrap().to_rgb8();
    }
    out
}

fn robust_seeds(seeds: std::ops::RangeInclusive<u64>) {
    for seed in seeds {
        let size = [1024, 2048, 3072, 4096][(seed % 4) as usize];
        let ph = phantom::generate(&Params { seed, electrodes: 64, texture_size: size, ..Params::default() }).unwrap();
        let mut scan = ph.scan.clone();
        let tex = scan.texture.as_mut().unwrap();
        tex.image = degrade(&tex.image, seed);
        let w = run(&ph, &scan, &format!("seed {seed} ({size} px)"));
        eprintln!("seed {seed} ({size} px): max centre error {:.3} mm, max radius error {:.2} %", w.0, w.1);
    }
}

#[test]
fn seeds_1_to_5() {
    robust_seeds(1..=5);
}
#[test]
fn seeds_6_to_10() {
    robust_seeds(6..=10);
}
#[test]
fn seeds_11_to_15() {
    robust_seeds(11..=15);
}
#[test]
fn seeds_16_to_20() {
    robust_seeds(16..=20);
}

#[test]
fn per_vertex_colour_scans() {
    for seed in [3, 8] {
        let ph = phantom::generate(&Params { seed, electrodes: 64, resolution: 0.5, ..Params::default() }).unwrap();
        let dir = tempfile::tempdir().unwrap();
        phantom::write(&ph, dir.path(), eitmesh::io::texture::ImageFormat::Png, true).unwrap();
        let scan = eitmesh::io::read_surface(&dir.path().join("scan.ply"), None).unwrap();
        assert!(scan.texture.is_none() && scan.colour.is_some());
        let w = run(&ph, &scan, &format!("PLY seed {seed}"));
        eprintln!("PLY seed {seed}: max centre error {:.3} mm, max radius error {:.2} %", w.0, w.1);
    }
}

#[test]
fn duplicate_ids_are_refused_with_their_positions() {
    let mut ids: Vec<u32> = (1..=12).collect();
    ids[7] = 3;
    let ph = phantom::generate(&Params { seed: 4, electrodes: 12, ids: Some(ids), ..Params::default() }).unwrap();
    let d = detect(&ph.scan, &Options::default()).unwrap();
    assert!(!d.electrodes.iter().any(|e| e.id == 3), "a doubled ID is not handed on");
    assert_eq!(d.electrodes.len(), 10);
    let dups: Vec<_> = d.rejected.iter().filter(|r| r.reason.contains("ID 3 is read on 2 markers")).collect();
    assert_eq!(dups.len(), 2);
    for t in ph.truth.electrodes.iter().filter(|t| t.id == 3) {
        assert!(dups.iter().any(|r| dist(r.centre, t.centre) < 0.5), "each doubled marker is reported where it is");
    }
}

#[test]
fn marker_cut_by_a_hole_is_reported() {
    let ph = phantom::generate(&Params { seed: 2, electrodes: 8, ..Params::default() }).unwrap();
    let victim = &ph.truth.electrodes[5];
    let mut scan = ph.scan.clone();
    // A 3 mm hole at the marker's edge.
    let n = victim.normal;
    let side = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let d = [n[1] * side[2] - n[2] * side[1], n[2] * side[0] - n[0] * side[2], n[0] * side[1] - n[1] * side[0]];
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let hole = [0, 1, 2].map(|k| victim.centre[k] + victim.radius * d[k] / l);
    let keep: Vec<bool> = scan.f.iter().map(|t| t.iter().all(|&i| dist(scan.v[i as usize], hole) > 1.5)).collect();
    let uv = scan.uv.take().unwrap();
    scan.uv = Some(uv.iter().zip(&keep).filter(|(_, k)| **k).map(|(u, _)| *u).collect());
    scan.f = scan.f.iter().zip(&keep).filter(|(_, k)| **k).map(|(t, _)| *t).collect();
    let det = detect(&scan, &Options::default()).unwrap();
    assert!(!det.electrodes.iter().any(|e| e.id == victim.id));
    let r = det.rejected.iter().find(|r| dist(r.centre, victim.centre) < 2.0).expect("the cut marker is reported");
    assert!(r.reason.contains("cut by a hole"), "{}", r.reason);
    assert_eq!(det.electrodes.len(), 7);
}

#[test]
fn cli_writes_json_and_overlay_and_fails_when_short() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = |p: &str| d.join(p).to_str().unwrap().to_string();
    let out = eitmesh(&["phantom", "--seed", "6", "--electrodes", "16", "--out", &s("ph")]);
    assert!(out.status.success());
    let out = eitmesh(&["electrodes", &s("ph/scan.obj"), "--out", &s("e.json"), "--png", &s("o.png"), "--expect-ids", "1-16"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let set = eitmesh::io::electrodes_json::read_electrodes(&d.join("e.json")).unwrap();
    assert!(set.complete && set.electrodes.len() == 16 && set.units == "mm");
    let png = image::open(d.join("o.png")).unwrap().to_rgb8();
    assert!(png.pixels().filter(|p| p.0 == [0, 255, 0]).count() > 16 * 50, "green outlines drawn");

    let out = eitmesh(&["electrodes", &s("ph/scan.obj"), "--out", &s("f.json"), "--expect", "20"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("16 electrodes found, 20 expected"));
    let set = eitmesh::io::electrodes_json::read_electrodes(&d.join("f.json")).unwrap();
    assert!(!set.complete && set.electrodes.len() == 16, "what was found is still listed, marked incomplete");

    // No colour at all: a clear error, no file.
    let out = eitmesh(&["electrodes", "data/NNscalp.stl", "--out", &s("g.json")]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no colour"));
    assert!(!d.join("g.json").exists());
}

#[test]
fn positions_from_a_file_are_snapped_to_the_surface() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("nn.json");
    let out = eitmesh(&["electrodes", "data/NNscalp.stl", "--from", "data/NNelecposorig.txt", "--out", json.to_str().unwrap(), "--expect", "33"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let set = eitmesh::io::electrodes_json::read_electrodes(&json).unwrap();
    assert_eq!(set.electrodes.len(), 33);
    let scalp = eitmesh::io::read_surface(std::path::Path::new("data/NNscalp.stl"), None).unwrap();
    let given: Vec<[f64; 3]> = std::fs::read_to_string("data/NNelecposorig.txt")
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let centroid = [0, 1, 2].map(|k| scalp.v.iter().map(|p| p[k]).sum::<f64>() / scalp.v.len() as f64);
    for (e, g) in set.electrodes.iter().zip(&given) {
        // On the surface: some triangle passes through the snapped centre.
        let on = scalp.f.iter().any(|t| {
            let [a, b, c] = t.map(|i| scalp.v[i as usize]);
            eitmesh::geometry::closest_point::closest_point_on_triangle(e.centre, a, b, c).iter().zip(&e.centre).all(|(x, y)| (x - y).abs() < 1e-9)
        });
        assert!(on, "electrode {} is on the scalp", e.id);
        let moved = dist(e.centre, *g);
        assert!(moved <= 2.5, "electrode {} moved {moved} mm (the file's points are 0.3-2.2 mm off)", e.id);
        // And to the nearest point of the scalp: no farther than VTK's distance from the given point.
        let mut nearest = [0.0];
        eitmesh::bridge::vtk::ImplicitDistance::new(&scalp.v, &scalp.f).unwrap().evaluate(&[*g], &mut nearest).unwrap();
        assert!((moved - nearest[0].abs()).abs() < 1e-6, "electrode {} moved {moved} mm, the scalp is {} mm from its given point", e.id, nearest[0].abs());
        let out = [0, 1, 2].map(|k| e.centre[k] - centroid[k]);
        assert!((0..3).map(|k| out[k] * e.normal[k]).sum::<f64>() > 0.0, "electrode {} normal points out of the head", e.id);
        assert_eq!(e.radius, 5.0);
    }
}

#[test]
fn printed_sheet_reads_back_counter_clockwise() {
    let svg = eitmesh::electrodes::sheet::sheet_svg(&(1..=64).collect::<Vec<_>>(), 10.0);
    assert!(svg.contains("width=\"210mm\""));
    // Decode each marker from its four sector paths: mid-angle of each arc, y up.
    let mut found = 0;
    for group in svg.split("<g id=\"marker-").skip(1) {
        let id: u32 = group[..group.find('"').unwrap()].parse().unwrap();
        let mut sectors: Vec<(f64, eitmesh::electrodes::palette::Colour)> = Vec::new();
        for path in group.split("<path d=\"").skip(1) {
            let nums: Vec<f64> = path[..path.find('"').unwrap()].split_whitespace().filter_map(|w| w.parse().ok()).collect();
            // M cx cy L x0 y0 A r r 0 0 0 x1 y1
            let (cx, cy, x0, y0, x1, y1) = (nums[0], nums[1], nums[2], nums[3], nums[9], nums[10]);
            let mid = ((y0 - cy) + (y1 - cy)).atan2((x0 - cx) + (x1 - cx));
            let angle = -mid; // page y points down
            let fill = &path[path.find("rgb(").unwrap() + 4..];
            let rgb: Vec<u8> = fill[..fill.find(')').unwrap()].split(',').map(|x| x.parse().unwrap()).collect();
            let colour = eitmesh::electrodes::palette::PALETTE.iter().copied().find(|c| c.rgb().to_vec() == rgb).unwrap();
            sectors.push((angle.rem_euclid(std::f64::consts::TAU), colour));
        }
        sectors.sort_by(|a, b| a.0.total_cmp(&b.0));
        let code = [sectors[0].1, sectors[1].1, sectors[2].1, sectors[3].1];
        assert_eq!(eitmesh::electrodes::codebook::lookup(code), Some(id));
        found += 1;
    }
    assert_eq!(found, 64);
}

/// Detection's memory is estimated before its image is made: the phantom in micrometres
/// (1000× too large) is refused naming its size and the units, where it once asked for
/// 2.9 TB and aborted; under `ulimit -v` of 3 GB, markers of 1.5 mm (an image of 5 GB) are
/// refused naming the ulimit, before anything is written.
#[test]
fn detection_too_large_for_memory_is_refused_before_it_starts() {
    let mut ph = eitmesh::phantom::generate(&eitmesh::phantom::Params { texture_size: 512, ..Default::default() }).unwrap();
    ph.scan.v.iter_mut().for_each(|p| *p = p.map(|c| 1000.0 * c));
    let err = eitmesh::electrodes::detect::detect(&ph.scan, &Default::default()).map(|_| ()).unwrap_err().to_string();
    assert!(err.contains("GiB), more than the") && err.contains("units across: if it is not in mm, scale it"), "{err}");

    let dir = tempfile::tempdir().unwrap();
    let ph = eitmesh::phantom::generate(&eitmesh::phantom::Params { texture_size: 512, ..Default::default() }).unwrap();
    eitmesh::phantom::write(&ph, dir.path(), eitmesh::io::texture::ImageFormat::Png, false).unwrap();
    let (scan, json) = (dir.path().join("scan.obj"), dir.path().join("e.json"));
    let ran = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v 3000000 && exec {} electrodes {} --diameter 1.5 --out {}", common::BIN, scan.display(), json.display()))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&ran.stderr);
    assert_eq!(ran.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("more than the 2.9 GiB of ulimit -v") && !stderr.contains("panicked"), "{stderr}");
    assert!(!json.exists());
}

/// A scan in cm (the phantom at a tenth of its size) shows markers too small to read: the
/// error says so and names the units, with what to do.
#[test]
fn a_scan_in_centimetres_is_refused_naming_the_units() {
    let dir = tempfile::tempdir().unwrap();
    let mut ph = eitmesh::phantom::generate(&eitmesh::phantom::Params { texture_size: 512, ..Default::default() }).unwrap();
    ph.scan.v.iter_mut().for_each(|p| *p = p.map(|c| 0.1 * c));
    eitmesh::phantom::write(&ph, dir.path(), eitmesh::io::texture::ImageFormat::Png, false).unwrap();
    let (scan, json) = (dir.path().join("scan.obj"), dir.path().join("e.json"));
    let ran = common::eitmesh(&["electrodes", scan.to_str().unwrap(), "--out", json.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&ran.stderr);
    assert_eq!(ran.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no electrode marker identified") && stderr.contains("small for a breast in mm") && stderr.contains("scale it to mm"), "{stderr}");
    // The reader says it first, naming the likely unit.
    assert!(stderr.contains("If it is in cm, scale it by 10"), "{stderr}");
}
