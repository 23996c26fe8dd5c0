//! The Delaunay kernel: exact empty spheres on hard point sets, the same triangulation as
//! CGAL's (reference feature), determinism, degenerate input.

use eitmesh::bench::points::{points, Distribution};
use eitmesh::volume::delaunay::{Delaunay, DelaunayError, Inserted, Location, Moved};

fn sorted_tets(it: impl Iterator<Item = [u32; 4]>) -> Vec<[u32; 4]> {
    let mut v: Vec<[u32; 4]> = it
        .map(|mut t| {
            t.sort_unstable();
            t
        })
        .collect();
    v.sort_unstable();
    v
}

fn hull_volume(dt: &Delaunay) -> f64 {
    dt.finite_tets().map(|t| dt.volume(t)).sum()
}

/// Points nearly on one plane: z is a rounding error away from 0.
fn nearly_coplanar(n: usize) -> Vec<[f64; 3]> {
    let mut p = points(n, Distribution::Uniform, 7);
    for (i, q) in p.iter_mut().enumerate() {
        q[2] = if i % 50 == 0 { 1e-3 * q[2] } else { q[2] * 1e-15 };
    }
    p
}

#[test]
fn empty_spheres_on_hard_sets() {
    let sets = [
        ("uniform", points(20_000, Distribution::Uniform, 1)),
        ("clustered", points(20_000, Distribution::Clustered, 2)),
        ("sphere", points(5_000, Distribution::Surface, 3)),
        ("grid", points(4096, Distribution::Grid, 0)),
        ("nearly coplanar", nearly_coplanar(3000)),
    ];
    for (name, pts) in sets {
        let dt = Delaunay::new(&pts).unwrap();
        dt.check().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(dt.num_finite_tets() > pts.len(), "{name}");
        assert!(dt.finite_tets().all(|t| dt.volume(t) > 0.0), "{name}: positive tets");
    }
}

#[test]
fn grid_fills_its_box_exactly() {
    let pts = points(1000, Distribution::Grid, 0);
    let dt = Delaunay::new(&pts).unwrap();
    assert!((hull_volume(&dt) - 729.0).abs() < 1e-9);
    // Every unit cube of a grid is cut into tets of its own 8 corners (no flat tets).
    assert!(dt.finite_tets().all(|t| (dt.volume(t) * 6.0).round() >= 1.0));
}

#[test]
fn same_triangulation_whatever_the_input_order() {
    let pts = points(5000, Distribution::Grid, 0);
    let a = Delaunay::new(&pts).unwrap();
    let mut perm: Vec<usize> = (0..pts.len()).collect();
    perm.reverse();
    let shuffled: Vec<[f64; 3]> = perm.iter().map(|&i| pts[i]).collect();
    let b = Delaunay::new(&shuffled).unwrap();
    let back = sorted_tets(b.finite_tets().map(|t| t.map(|i| perm[i as usize] as u32)));
    assert_eq!(sorted_tets(a.finite_tets()), back, "perturbation is by position, not by index");
}

#[test]
fn deterministic_across_threads() {
    let pts = points(30_000, Distribution::Clustered, 5);
    let reference: Vec<[u32; 4]> = Delaunay::new(&pts).unwrap().finite_tets().collect();
    let runs: Vec<Vec<[u32; 4]>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..2).map(|_| s.spawn(|| Delaunay::new(&pts).unwrap().finite_tets().collect())).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for r in runs {
        assert_eq!(r, reference);
    }
    // And in pools of other sizes (the tets' renumbering in space order runs in parallel).
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let r: Vec<[u32; 4]> = pool.install(|| Delaunay::new(&pts).unwrap().finite_tets().collect());
        assert_eq!(r, reference, "{threads} threads");
    }
}

#[test]
fn neighbouring_tets_lie_near_each_other_in_memory() {
    // After a build the tets are in the order of their first vertex along the Hilbert
    // curve: nine neighbours in ten within 2 % of the slots of each other (in insertion
    // order a quarter of them are farther apart than a tenth of the slots).
    for (name, pts) in [("uniform", points(20_000, Distribution::Uniform, 4)), ("clustered", points(20_000, Distribution::Clustered, 6))] {
        let dt = Delaunay::new(&pts).unwrap();
        let mut gaps: Vec<u32> = dt.finite_tet_ids().into_iter().flat_map(|t| dt.neighbours(t).into_iter().flatten().map(move |n| t.abs_diff(n))).collect();
        let at = gaps.len() * 9 / 10;
        let p90 = *gaps.select_nth_unstable(at).1;
        assert!((p90 as usize) * 50 < dt.slots(), "{name}: nine in ten neighbours within {p90} of {} slots", dt.slots());
    }
}

#[test]
fn duplicates_are_reported_and_skipped() {
    let mut pts = points(1000, Distribution::Uniform, 9);
    pts.push(pts[10]);
    pts.push(pts[500]);
    let dt = Delaunay::new(&pts).unwrap();
    let mut d = dt.duplicates().to_vec();
    d.sort_unstable();
    assert_eq!(d.len(), 2);
    for (dup, of) in d {
        assert_eq!(pts[dup as usize], pts[of as usize]);
    }
    dt.check().unwrap();
}

#[test]
fn degenerate_input_is_an_error() {
    let flat: Vec<[f64; 3]> = (0..100).map(|i| [(i % 10) as f64, (i / 10) as f64, 0.0]).collect();
    assert!(matches!(Delaunay::new(&flat), Err(DelaunayError::Degenerate { what: "coplanar", .. })));
    let line: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 2.0 * i as f64, 0.5]).collect();
    assert!(matches!(Delaunay::new(&line), Err(DelaunayError::Degenerate { what: "collinear", .. })));
    let mut bad = points(10, Distribution::Uniform, 1);
    bad[3][1] = f64::NAN;
    assert!(matches!(Delaunay::new(&bad), Err(DelaunayError::NonFinite { index: 3, .. })));
    assert!(Delaunay::new(&[]).is_err());
}

#[test]
fn insert_locate_and_move() {
    let pts = points(2000, Distribution::Uniform, 11);
    let mut dt = Delaunay::new(&pts[..1000]).unwrap();
    for p in &pts[1000..] {
        assert_eq!(dt.insert(*p).unwrap(), Inserted::Vertex);
    }
    assert_eq!(dt.insert(pts[0]).unwrap(), Inserted::Duplicate { of: 0 });
    dt.check().unwrap();
    let all = Delaunay::new(&pts).unwrap();
    assert_eq!(sorted_tets(dt.finite_tets()), sorted_tets(all.finite_tets()), "incremental = batch");

    match dt.locate([0.5, 0.5, 0.5]) {
        Location::Inside(t) => {
            let v = dt.tet(t);
            assert!(dt.volume(v) > 0.0);
            for n in dt.neighbours(t).into_iter().flatten() {
                let shared = dt.tet(n).iter().filter(|x| v.contains(x)).count();
                assert_eq!(shared, 3);
            }
        }
        other => panic!("centre located {other:?}"),
    }
    assert!(matches!(dt.locate([5.0, 0.5, 0.5]), Location::Outside(_)));

    // No move keeps it; a big shake ends in the Delaunay triangulation of the new points.
    let none = vec![false; pts.len()];
    assert_eq!(dt.move_points(&none, &pts).unwrap(), Moved::Kept);
    let shaken = points(2000, Distribution::Uniform, 12);
    dt.move_points(&none, &shaken).unwrap();
    dt.check().unwrap();
    assert_eq!(sorted_tets(dt.finite_tets()), sorted_tets(Delaunay::new(&shaken).unwrap().finite_tets()));
}

/// A small xorshift for the tests' moves.
fn jitter(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

#[test]
fn moved_and_thinned_points_are_repaired_to_the_triangulation_a_rebuild_gives() {
    // Spacing about 0.03 for 40k uniform points; the grid's spacing is 1.
    let sets = [
        ("uniform", points(40_000, Distribution::Uniform, 21), 0.0015),
        ("grid (cospherical)", points(4096, Distribution::Grid, 0), 0.0),
        ("sphere (all on the hull)", points(3000, Distribution::Surface, 22), 0.0),
    ];
    // A body-centred cubic lattice, as the spring starts from: its cubes' corners are
    // cospherical, so the perturbation decides there, in the repair as in the rebuild.
    let bcc: Vec<[f64; 3]> = (0..2 * 12 * 12 * 12)
        .map(|i| {
            let (c, k) = (i % 2, i / 2);
            let half = 0.5 * c as f64;
            [(k % 12) as f64 + half, ((k / 12) % 12) as f64 + half, (k / 144) as f64 + half]
        })
        .collect();
    let sets = [sets[0].clone(), sets[1].clone(), sets[2].clone(), ("body-centred lattice", bcc, 1e-3)];
    for (name, mut pts, step) in sets {
        let mut dt = Delaunay::new(&pts).unwrap();
        let mut rnd = jitter(pts.len() as u64);
        let mut repaired = 0;
        for round in 0..4 {
            // One vertex in 50 goes; the others move by up to `step`. The grid's and the
            // sphere's points only go: on the grid any move breaks the ties of the cospherical
            // cubes round it, on the sphere the hull, too much for a repair (it rebuilds).
            let gone: Vec<bool> = (0..pts.len()).map(|_| rnd() > 0.48).collect();
            let mut moved: Vec<[f64; 3]> = pts
                .iter()
                .zip(&gone)
                .filter(|(_, g)| !**g)
                .map(|(p, _)| {
                    // The lattice's flat sides stay (as the spring's fixed surface does).
                    let step = if name.starts_with("body") && p.iter().any(|&c| c <= 0.0 || c >= 11.0) { 0.0 } else { step };
                    [p[0] + step * rnd(), p[1] + step * rnd(), p[2] + step * rnd()]
                })
                .collect();
            // The uniform set also gains 40 new points (as the sliver rounds put some in).
            let new = if name == "uniform" { 40 } else { 0 };
            moved.extend((0..new).map(|_| [rnd() + 0.5, rnd() + 0.5, rnd() + 0.5]));
            let how = dt.move_points(&gone, &moved).unwrap();
            if let Moved::Repaired(r) = how {
                repaired += 1;
                assert_eq!(r.removed, gone.iter().filter(|g| **g).count(), "{name} round {round}");
                assert_eq!(r.inserted, new, "{name} round {round}");
            }
            dt.check().unwrap_or_else(|e| panic!("{name} round {round} ({how:?}): {e}"));
            let rebuilt = Delaunay::new(&moved).unwrap();
            assert_eq!(dt.num_finite_tets(), rebuilt.num_finite_tets(), "{name} round {round}");
            assert_eq!(sorted_tets(dt.finite_tets()), sorted_tets(rebuilt.finite_tets()), "{name} round {round} ({how:?})");
            pts = moved;
        }
        assert_eq!(repaired, 4, "{name}: repaired {repaired} of 4 rounds");
    }
}

#[cfg(feature = "reference")]
#[test]
fn same_tets_as_cgal() {
    for (name, pts) in [
        ("uniform", points(50_000, Distribution::Uniform, 1)),
        ("clustered", points(30_000, Distribution::Clustered, 2)),
        ("sphere", points(10_000, Distribution::Surface, 3)),
    ] {
        let ours = Delaunay::new(&pts).unwrap();
        let theirs = eitmesh::bridge::cgal::delaunay(&pts).unwrap();
        assert_eq!(ours.num_finite_tets(), theirs.len(), "{name}: tet count");
        let vol: f64 = theirs.iter().map(|&t| ours.volume(t).abs()).sum();
        assert!((hull_volume(&ours) - vol).abs() <= 1e-12 * vol.max(1.0) * 100.0, "{name}: hull volume");
        // In general position the Delaunay triangulation is unique: the same tets.
        assert_eq!(sorted_tets(ours.finite_tets()), sorted_tets(theirs.into_iter()), "{name}: tets");
    }
}

#[cfg(feature = "reference")]
#[test]
fn cospherical_grid_like_cgal() {
    // Both break the ties of a grid by the same symbolic perturbation, so even here the
    // triangulations agree in count and volume.
    let pts = points(3375, Distribution::Grid, 0);
    let ours = Delaunay::new(&pts).unwrap();
    let theirs = eitmesh::bridge::cgal::delaunay(&pts).unwrap();
    assert_eq!(ours.num_finite_tets(), theirs.len());
    let vol: f64 = theirs.iter().map(|&t| ours.volume(t).abs()).sum();
    assert!((hull_volume(&ours) - vol).abs() < 1e-9);
}

#[test]
fn hull_vertices_pushed_out_or_in_are_repaired_or_rebuilt_to_the_same_triangulation() {
    // A few points of a sphere (all on the hull) move out or in: hull faces turn, and the
    // vertices held back include ones whose hull face stayed while a neighbour moved.
    let mut pts = points(3000, Distribution::Surface, 31);
    let mut dt = Delaunay::new(&pts).unwrap();
    let none = vec![false; pts.len()];
    for round in 0..6 {
        let scale = if round % 2 == 0 { 1.05 } else { 0.97 };
        let moved: Vec<[f64; 3]> = pts.iter().enumerate().map(|(i, p)| if (i + round) % 499 == 0 { p.map(|c| c * scale) } else { *p }).collect();
        let how = dt.move_points(&none, &moved).unwrap();
        dt.check().unwrap_or_else(|e| panic!("round {round} ({how:?}): {e}"));
        assert_eq!(sorted_tets(dt.finite_tets()), sorted_tets(Delaunay::new(&moved).unwrap().finite_tets()), "round {round} ({how:?})");
        pts = moved;
    }
}

#[test]
fn a_few_points_moved_among_many_still_are_repaired_to_the_triangulation_a_rebuild_gives() {
    // As in the sliver rounds: one point in a hundred moves (by up to a fifth of a spacing, so
    // that tets turn over and faces stop being Delaunay), the others stay; the faces of the
    // points that stayed are not looked at again.
    let mut pts = points(20_000, Distribution::Uniform, 41);
    let mut dt = Delaunay::new(&pts).unwrap();
    let mut rnd = jitter(41);
    let none = vec![false; pts.len()];
    for round in 0..4 {
        let moved: Vec<[f64; 3]> = pts.iter().enumerate().map(|(i, p)| if (i * 7 + round) % 100 == 0 { p.map(|c| c + 0.015 * rnd()) } else { *p }).collect();
        let how = dt.move_points(&none, &moved).unwrap();
        assert!(matches!(how, Moved::Repaired(r) if r.flips > 0), "round {round}: {how:?}");
        dt.check().unwrap_or_else(|e| panic!("round {round} ({how:?}): {e}"));
        assert_eq!(sorted_tets(dt.finite_tets()), sorted_tets(Delaunay::new(&moved).unwrap().finite_tets()), "round {round} ({how:?})");
        pts = moved;
    }
}

#[test]
fn a_hull_face_moved_onto_a_line_is_repaired_or_rebuilt_not_a_panic() {
    // A hull vertex moved to the midpoint of the opposite edge of one of its hull faces
    // leaves that face collinear (its infinite tet flat): the repair must see the hull
    // is no longer as it was, not ask which side of a collinear face a point lies.
    let pts = points(125, Distribution::Grid, 0);
    let dt0 = Delaunay::new(&pts).unwrap();
    let hull: Vec<[u32; 3]> = dt0
        .finite_tet_ids()
        .into_iter()
        .flat_map(|t| {
            let v = dt0.tet(t);
            let n = dt0.neighbours(t);
            (0..4).filter(move |&i| n[i].is_none()).map(move |i| [v[(i + 1) % 4], v[(i + 2) % 4], v[(i + 3) % 4]])
        })
        .collect();
    assert!(hull.len() > 50, "{} hull faces", hull.len());
    let mut tried = 0;
    for f in hull.iter().step_by(7) {
        let [a, b, c] = f.map(|i| pts[i as usize]);
        let mut moved = pts.clone();
        moved[f[2] as usize] = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])];
        assert_ne!(moved[f[2] as usize], c);
        let mut dt = Delaunay::new(&pts).unwrap();
        let how = dt.move_points(&vec![false; pts.len()], &moved).unwrap();
        dt.check().unwrap_or_else(|e| panic!("face {f:?} ({how:?}): {e}"));
        assert_eq!(sorted_tets(dt.finite_tets()), sorted_tets(Delaunay::new(&moved).unwrap().finite_tets()), "face {f:?} ({how:?})");
        tried += 1;
    }
    assert!(tried > 5);
}
