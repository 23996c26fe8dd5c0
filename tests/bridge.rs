//! The VTK bridge: hole filling, plane clipping and signed distance against analytic truth.

mod common;

use common::{data, icosphere};
use eitmesh::bridge::vtk::{clip_plane, fill_holes, ImplicitDistance};
use eitmesh::geometry::orient::signed_volume as volume;
use eitmesh::info::info;
use eitmesh::io::read_surface;
use eitmesh::mesh::SurfaceMesh;

/// A sphere with `centres.len()` small holes: the triangles with a vertex within `r` of a centre removed.
fn holed_sphere(centres: &[[f64; 3]], r: f64) -> SurfaceMesh {
    let s = icosphere(10.0, 4);
    let f =
        s.f.iter()
            .copied()
            .filter(|t| t.iter().all(|&i| centres.iter().all(|c| (0..3).map(|k| (s.v[i as usize][k] - c[k]).powi(2)).sum::<f64>() > r * r)))
            .collect();
    SurfaceMesh::new(s.v, f)
}

#[test]
fn fill_holes_closes_small_holes_only() {
    let holed = holed_sphere(&[[10.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, -10.0]], 1.2);
    assert_eq!(info(&holed).boundary_loops, 3);
    let (v, mut f) = fill_holes(&holed.v, &holed.f, 5.0).unwrap();
    // VTK leaves the patches' orientation to us.
    assert!(eitmesh::geometry::orient::orient_consistently(&mut f) > 0);
    let filled = SurfaceMesh::new(v, f);
    let i = info(&filled);
    assert_eq!((i.boundary_loops, i.non_manifold_edges, i.components), (0, 0, 1));
    // The patches are nearly flat: the volume is the whole icosphere's less three thin caps.
    let whole = icosphere(10.0, 4);
    let sphere = volume(&whole.v, &whole.f);
    let vol = volume(&filled.v, &filled.f).abs();
    assert!(vol < sphere && (vol - sphere).abs() / sphere < 1e-3, "volume {vol} vs {sphere}");
    // A limit below the holes' size leaves them open.
    let (v, f) = fill_holes(&holed.v, &holed.f, 0.1).unwrap();
    assert_eq!(info(&SurfaceMesh::new(v, f)).boundary_loops, 3);
}

#[test]
fn fill_holes_on_the_bunny_fills_some_of_its_base() {
    // VTK's filter closes the bunny's two planar holes; its triangulation of the three
    // strongly non-planar base loops fails, which the surface stage has to handle.
    let bunny = read_surface(&data("bun_zipper.ply"), None).unwrap();
    let (v, f) = fill_holes(&bunny.v, &bunny.f, 1.0).unwrap();
    let i = info(&SurfaceMesh::new(v, f));
    assert!(i.boundary_loops == 3 && i.non_manifold_edges == 0, "{i:?}");
}

#[test]
fn clip_keeps_the_side_the_normal_points_to() {
    let s = icosphere(10.0, 4);
    let (v, f) = clip_plane(&s.v, &s.f, [0.0, 0.0, 2.0], [0.0, 0.0, 1.0]).unwrap();
    assert!(v.iter().all(|p| p[2] >= 2.0 - 1e-6), "only z >= 2 kept");
    let cap = SurfaceMesh::new(v.clone(), f.clone());
    let i = info(&cap);
    assert_eq!((i.boundary_loops, i.components), (1, 1));
    // The cut edge lies on the circle of radius sqrt(100 - 4) in the plane.
    let r = (100.0f64 - 4.0).sqrt();
    let uses = eitmesh::geometry::topology::edge_use(&f);
    for ((a, _), n) in uses {
        if n == 1 {
            let p = v[a as usize];
            assert!((p[2] - 2.0).abs() < 1e-6);
            assert!((p[0].hypot(p[1]) - r).abs() < 0.1, "rim point off the circle");
        }
    }
}

#[test]
fn signed_distance_matches_the_sphere() {
    let s = icosphere(50.0, 5);
    let mut d = ImplicitDistance::new(&s.v, &s.f).unwrap();
    let pts: Vec<[f64; 3]> = (0..500)
        .map(|i| {
            let a = i as f64 * 0.7;
            let r = 5.0 + (i as f64 * 37.0) % 90.0;
            [r * a.cos() * (a * 0.3).sin(), r * a.sin() * (a * 0.3).sin(), r * (a * 0.3).cos()]
        })
        .collect();
    let mut out = vec![0.0; pts.len()];
    d.evaluate(&pts, &mut out).unwrap();
    // Chord error of a level-5 icosphere of radius 50 is below 0.05 mm.
    for (p, got) in pts.iter().zip(&out) {
        let truth = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 50.0;
        assert!((got - truth).abs() < 0.05, "at {p:?}: {got} vs {truth}");
    }
    assert!(d.evaluate(&pts, &mut [0.0; 3]).is_err(), "mismatched lengths are an error, not a crash");
}

#[test]
fn one_distance_per_thread_agrees_with_one_thread() {
    let s = icosphere(30.0, 4);
    let pts: Vec<[f64; 3]> = (0..2000).map(|i| [(i % 40) as f64 - 20.0, ((i / 40) % 50) as f64 - 25.0, (i % 7) as f64]).collect();
    let mut single = vec![0.0; pts.len()];
    ImplicitDistance::new(&s.v, &s.f).unwrap().evaluate(&pts, &mut single).unwrap();
    let halves: Vec<Vec<f64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = pts
            .chunks(1000)
            .map(|chunk| {
                let s = &s;
                scope.spawn(move || {
                    let mut d = ImplicitDistance::new(&s.v, &s.f).unwrap();
                    let mut out = vec![0.0; chunk.len()];
                    d.evaluate(chunk, &mut out).unwrap();
                    out
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(halves.concat(), single);
    assert!(volume(&s.v, &s.f) > 0.0);
}

#[test]
fn bad_arrays_are_errors() {
    let s = icosphere(1.0, 1);
    let mut f = s.f.clone();
    f[0][1] = 10_000;
    assert!(fill_holes(&s.v, &f, 1.0).unwrap_err().to_string().contains("out of range"));
    assert!(ImplicitDistance::new(&s.v, &f).is_err());
}
