//! The reference meshers through their bridges (feature `reference`): they agree with each
//! other and with analytic volumes, and bad input is an error, not a crash.
#![cfg(feature = "reference")]

mod common;

use common::icosphere;
use eitmesh::bridge::{cgal, tetgen};
use rand::{Rng, SeedableRng};

fn tet_volume(p: &[[f64; 3]], t: [u32; 4]) -> f64 {
    let [a, b, c, d] = t.map(|i| p[i as usize]);
    let u = [0, 1, 2].map(|k| b[k] - a[k]);
    let v = [0, 1, 2].map(|k| c[k] - a[k]);
    let w = [0, 1, 2].map(|k| d[k] - a[k]);
    (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0
}

fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| [rng.random::<f64>(), rng.random::<f64>(), rng.random::<f64>()]).collect()
}

#[test]
fn tetgen_and_cgal_delaunay_agree_on_random_points() {
    let pts = random_points(5000, 1);
    let a = tetgen::delaunay(&pts).unwrap();
    let b = cgal::delaunay(&pts).unwrap();
    assert_eq!(a.len(), b.len());
    let va: f64 = a.iter().map(|&t| tet_volume(&pts, t).abs()).sum();
    let vb: f64 = b.iter().map(|&t| tet_volume(&pts, t).abs()).sum();
    assert!((va - vb).abs() < 1e-9, "hull volumes {va} vs {vb}");
    assert!(va > 0.9 && va < 1.0);
}

#[test]
fn tetgen_and_cgal_mesh_a_ball_to_its_volume() {
    let s = icosphere(10.0, 3);
    let surface_volume = eitmesh::geometry::orient::signed_volume(&s.v, &s.f);
    let (p, t) = tetgen::mesh_surface(&s.v, &s.f, tetgen::Quality { radius_edge: 1.414, max_volume: Some(2.0), keep_surface: true }).unwrap();
    let vol: f64 = t.iter().map(|&x| tet_volume(&p, x)).sum();
    assert!(t.iter().all(|&x| tet_volume(&p, x) > 0.0), "TetGen's tets are positively oriented");
    assert!((vol - surface_volume).abs() / surface_volume < 1e-9, "-Y keeps the surface: {vol} vs {surface_volume}");

    let (p, t) = cgal::mesh3(&s.v, &s.f, cgal::Mesh3Criteria::for_size(2.0)).unwrap();
    let vol: f64 = t.iter().map(|&x| tet_volume(&p, x).abs()).sum();
    assert!(t.len() > 500);
    assert!(vol < surface_volume && (vol - surface_volume).abs() / surface_volume < 0.015, "CGAL approximates the ball: {vol} vs {surface_volume}");
}

#[test]
fn self_intersecting_surface_is_an_error() {
    // Two spheres overlapping: every triangle is fine, the union intersects itself.
    let a = icosphere(10.0, 2);
    let mut v = a.v.clone();
    let mut f = a.f.clone();
    let off = v.len() as u32;
    v.extend(a.v.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    f.extend(a.f.iter().map(|t| t.map(|i| i + off)));
    let err = tetgen::mesh_surface(&v, &f, tetgen::Quality { radius_edge: 1.414, max_volume: None, keep_surface: false }).unwrap_err();
    assert!(err.to_string().contains("intersect"), "{err}");
    assert!(cgal::mesh3(&a.v, &a.f[1..], cgal::Mesh3Criteria::for_size(2.0)).unwrap_err().to_string().contains("closed"));
}
