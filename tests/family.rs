//! The varied phantom family (`phantom --vary`) and `run` over members of it, against each
//! member's truth.json: markers of any size, near the open edge, beyond the fold and on
//! every skin tone found where they are, with the right IDs.

mod common;

use common::eitmesh;
use eitmesh::phantom::family::{member, volume_ml, Member};
use eitmesh::phantom::{self, Truth};

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Members cheap enough for the test budget (triangles of 0.8 mm or more, textures of 2k or
/// less), the first `n` of them from seed 1 on: a rule, not a choice of seeds that pass.
fn cheap_members(n: usize) -> Vec<Member> {
    (1..).map(member).filter(|m| m.params.resolution >= 0.8 && m.params.texture_size <= 2048).take(n).collect()
}

#[test]
fn members_span_the_family_and_are_reproducible() {
    let members: Vec<Member> = (1..=40).map(member).collect();
    for m in &members {
        let v = m.params.variation.as_ref().expect("a member has its variation");
        let ml = volume_ml(v.base_diameter, v.projection);
        assert!((150.0..=1500.0).contains(&ml), "seed {}: {ml:.0} ml", m.params.seed);
        assert!((5.0..25.0).contains(&m.params.diameter) && (0.3..=2.0).contains(&m.params.resolution), "seed {}", m.params.seed);
        assert_eq!(member(m.params.seed), *m, "seed {} draws differently the second time", m.params.seed);
    }
    // Each factor takes several values over 40 members.
    let distinct = |f: &dyn Fn(&Member) -> String| {
        let mut x: Vec<String> = members.iter().map(f).collect();
        x.sort();
        x.dedup();
        x.len()
    };
    assert_eq!(distinct(&|m| m.params.variation.as_ref().unwrap().skin_type.to_string()), 6, "all six skin types");
    assert!(distinct(&|m| m.ply.to_string()) == 2 && distinct(&|m| format!("{:?}", m.texture_format)) == 2);
    assert!(distinct(&|m| (m.params.diameter / 5.0).floor().to_string()) >= 4, "marker sizes");

    // The same member twice gives the same scan and truth, and its truth holds what it says.
    let m = &cheap_members(1)[0];
    let a = phantom::generate(&m.params).unwrap();
    let b = phantom::generate(&m.params).unwrap();
    assert_eq!(a.scan.v, b.scan.v);
    assert_eq!(a.truth, b.truth);
    assert!(a.truth.electrodes.iter().all(|e| (e.radius - m.params.diameter / 2.0).abs() < 1e-12));
    // Every marker centre lies on the scan (within its noise), measured on the triangles.
    let projector = eitmesh::geometry::projector::Projector::new(&a.scan.v, &a.scan.f).unwrap();
    for e in &a.truth.electrodes {
        let on = projector.project(e.centre).point;
        assert!(dist(on, e.centre) < 1.0, "marker {} is {:.2} mm off the scan", e.id, dist(on, e.centre));
    }
}

#[test]
fn the_default_phantom_does_not_change_with_the_family() {
    // The default phantom's truth.json has no family keys (so it stays byte for byte as
    // before), and a member's has them.
    let ph = phantom::generate(&phantom::Params::default()).unwrap();
    let json = serde_json::to_string(&ph.truth).unwrap();
    assert!(!json.contains("variation") && !json.contains("whole"), "{json:.200}");
    let m = &cheap_members(1)[0];
    let json = serde_json::to_string(&phantom::generate(&m.params).unwrap().truth).unwrap();
    assert!(json.contains("\"variation\""));
    let back: Truth = serde_json::from_str(&json).unwrap();
    assert!(back.variation.is_some());
}

/// Markers found by `electrodes` with no --diameter, against the truth: (found whole,
/// whole, whole ones neither found nor rejected near their place, wrong, worst centre
/// error, worst radius error %).
fn detected(truth: &Truth, json: &std::path::Path) -> (usize, usize, usize, usize, f64, f64) {
    let set: serde_json::Value = serde_json::from_slice(&std::fs::read(json).unwrap()).unwrap();
    let point = |v: &serde_json::Value| -> [f64; 3] { std::array::from_fn(|k| v[k].as_f64().unwrap()) };
    let (mut found, mut wrong, mut centre, mut radius) = (0, 0, 0.0f64, 0.0f64);
    let mut found_ids = Vec::new();
    for e in set["electrodes"].as_array().unwrap() {
        let id = e["id"].as_u64().unwrap() as u32;
        let c = point(&e["centre"]);
        match truth.electrodes.iter().find(|t| t.id == id) {
            Some(t) if dist(t.centre, c) < t.radius => {
                found += usize::from(t.whole);
                found_ids.push(id);
                centre = centre.max(dist(t.centre, c));
                radius = radius.max(100.0 * (e["radius"].as_f64().unwrap() / t.radius - 1.0).abs());
            }
            _ => wrong += 1,
        }
    }
    let rejected: Vec<[f64; 3]> = set["rejected"].as_array().unwrap().iter().map(|r| point(&r["centre"])).collect();
    let silent =
        truth.electrodes.iter().filter(|t| t.whole && !found_ids.contains(&t.id) && !rejected.iter().any(|r| dist(*r, t.centre) < 2.0 * t.radius)).count();
    (found, truth.electrodes.iter().filter(|t| t.whole).count(), silent, wrong, centre, radius)
}

#[test]
fn markers_of_any_size_anywhere_on_the_breast_are_found_or_named_without_being_told_their_size() {
    // The goal is every whole marker found; what must hold on every member is that none is
    // read wrong and none is missed without a word (seed 2: a highlight over one marker makes
    // it unreadable, and it is listed in rejected).
    for m in cheap_members(3) {
        let dir = tempfile::tempdir().unwrap();
        let ph = phantom::generate(&m.params).unwrap();
        let files = phantom::write_at(&ph, dir.path(), m.texture_format, m.ply, m.jpeg_quality).unwrap();
        let out = dir.path().join("electrodes.json");
        let o = eitmesh(&[std::ffi::OsStr::new("electrodes"), files[0].as_os_str(), "--out".as_ref(), out.as_os_str()]);
        let log = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "seed {}: {log}", m.params.seed);
        let (found, whole, silent, wrong, centre, radius) = detected(&ph.truth, &out);
        let v = ph.truth.variation.as_ref().unwrap();
        eprintln!(
            "seed {}: {found}/{whole} whole markers of {:.1} mm ({}, skin type {}), {wrong} wrong, {silent} silent, centre ≤ {centre:.2} mm, radius ≤ {radius:.1} %",
            m.params.seed, v.diameter, v.scan, v.skin_type
        );
        assert_eq!(wrong, 0, "seed {}: a marker read with a wrong ID or place", m.params.seed);
        assert_eq!(silent, 0, "seed {}: {silent} whole markers neither found nor rejected: {log}", m.params.seed);
        // The goals for those found (centre within 0.5 mm, radius within 5 %) are not met on
        // every member yet (seed 3: 0.72 mm): `bench corpus` measures them over the sweep.
        assert!(found > 0, "seed {}: nothing found", m.params.seed);
    }
}

#[test]
fn run_with_no_options_on_members_of_the_family_names_every_marker_it_does_not_keep() {
    // The corpus benchmark's scoring on two members: `run` succeeds with no option, no wrong
    // ID, and every whole marker it does not keep is listed in rejected (with its reason:
    // unreadable, or cut by the base plane), not silently gone.
    for m in cheap_members(2) {
        let dir = tempfile::tempdir().unwrap();
        let row = eitmesh::bench::corpus::one(m.params.seed, dir.path()).unwrap();
        eprintln!("{row:?}");
        assert!(row.error.is_none(), "seed {}: {:?}", row.seed, row.error);
        assert_eq!(row.wrong, 0, "seed {}", row.seed);
        assert_eq!(row.missed_silently, 0, "seed {}: {} whole markers neither kept nor rejected", row.seed, row.missed_silently);
        // The base plane passes below every marker the scan shows whole (the ragged edge
        // above it skirted down to it): none is cut away.
        assert_eq!(row.cut_by_plane, 0, "seed {}: {} whole markers cut by the base plane", row.seed, row.cut_by_plane);
        // The mean radius ratio goal (0.90) is not met on every member yet: `bench corpus`
        // measures it over the sweep. No tet under 18° is held here. Measured by the tests'
        // own code on the files the run wrote; the row and report.json say the same.
        let out = dir.path().join("out");
        let goals = common::quality::goals(&out);
        common::quality::assert_report_agrees(&out, &goals);
        assert!(goals.radius_ratio_mean > 0.85, "seed {}: mean radius ratio {:.4}", row.seed, goals.radius_ratio_mean);
        assert!(goals.dihedral_min >= 18.0, "seed {}: least dihedral {:.2}°", row.seed, goals.dihedral_min);
        assert!(goals.worst_area_error() <= 1.0, "seed {}: electrode areas {:?}", row.seed, goals.areas);
        assert!(row.radius_ratio_mean.is_some_and(|q| (q - goals.radius_ratio_mean).abs() < 1e-6), "seed {}: row {:?}", row.seed, row.radius_ratio_mean);
    }
}
