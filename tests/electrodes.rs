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
    for t in &ph.truth.electrodes {
        let e = d.electrodes.iter().find(|e| e.id == t.id).unwrap_or_else(|| panic!("{what}: electrode {} not found", t.id));
        assert_eq!(e.code, t.code, "{what}: electrode {}", t.id);
        let err = dist(e.centre, t.centre);
        let rerr = 100.0 * (e.radius - t.radius).abs() / t.radius;
        worst = (worst.0.max(err), worst.1.max(rerr));
        let dot: f64 = (0..3).map(|k| e.normal[k] * t.normal[k]).sum();
        assert!(dot > 0.98, "{what}: electrode {} normal off by {:.1}°", t.id, dot.acos().to_degrees());
    }
    assert!(worst.0 <= 0.5, "{what}: centre error {:.3} mm", worst.0);
    assert!(worst.1 <= 5.0, "{what}: radius error {:.2} %", worst.1);
    worst
}

fn run(ph: &Phantom, scan: &SurfaceMesh, what: &str) -> (f64, f64) {
    let d = detect(scan, &Options::default()).unwrap();
    compare(ph, &d, what)
}

#[test]
fn default_phantom() {
    let ph = phantom::generate(&Params::default()).unwrap();
    let w = run(&ph, &ph.scan, "seed 1");
    eprintln!("seed 1: max centre error {:.3} mm, max radius error {:.2} %", w.0, w.1);
}
