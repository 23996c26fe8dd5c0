//! Electrode detection on phantoms against their truth.json: every marker found and
//! identified, no wrong ID, centres within 0.5 mm, radii within 5 %, under the lighting,
//! white balance, compression, blur and resolution a real scan has.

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

