//! The phantom looks like a raw hand-held scan and its truth.json is true: the markers read
//! back from the texture decode to the IDs in truth.json, the geometry matches the stated
//! sizes and plane, and the same seed gives the same bytes.

mod common;

use eitmesh::bridge::vtk;
use eitmesh::electrodes::codebook::{canonical, code_string, lookup};
use eitmesh::electrodes::palette::{Colour, PALETTE};
use eitmesh::info::info;
use eitmesh::io::texture::ImageFormat;
use eitmesh::mesh::SurfaceMesh;
use eitmesh::phantom::{self, sample, Params, Phantom};

fn small(seed: u64) -> Params {
    Params { seed, texture_size: 256, resolution: 2.0, ..Params::default() }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    a.map(|c| c / n)
}

/// The texture coordinate where the line through `q` along `n` meets the mesh (nearest hit).
fn uv_under(mesh: &SurfaceMesh, tris: &[usize], q: [f64; 3], n: [f64; 3]) -> Option<[f64; 2]> {
    let uv = mesh.uv.as_ref()?;
    let mut best: Option<(f64, [f64; 2])> = None;
    for &t in tris {
        let [a, b, c] = mesh.f[t].map(|i| mesh.v[i as usize]);
        // Möller-Trumbore along ±n.
        let (e1, e2) = (sub(b, a), sub(c, a));
        let p = cross(n, e2);
        let det = dot(e1, p);
        if det.abs() < 1e-12 {
            continue;
        }
        let s = sub(q, a);
        let u = dot(s, p) / det;
        let qv = cross(s, e1);
        let v = dot(n, qv) / det;
        if u < -1e-9 || v < -1e-9 || u + v > 1.0 + 1e-9 {
            continue;
        }
        let dist = (dot(e2, qv) / det).abs();
        let w = uv[t];
        let hit = [0, 1].map(|k| (1.0 - u - v) * w[0][k] + u * w[1][k] + v * w[2][k]);
        if best.is_none_or(|(d, _)| dist < d) {
            best = Some((dist, hit));
        }
    }
    best.map(|b| b.1)
}

/// Nearest palette colour, robust to the scan's overall shading: black is what is much
/// darker than the brightest sample of the marker; the rest is told apart by chromaticity.
fn classify(rgb: [u8; 3], brightest: f64) -> Colour {
    let c = rgb.map(f64::from);
    let max = c.iter().cloned().fold(0.0, f64::max);
    if max < 0.35 * brightest {
        return Colour::K;
    }
    let chroma = |x: [f64; 3]| {
        let s = x[0] + x[1] + x[2] + 1e-9;
        x.map(|v| v / s)
    };
    let q = chroma(c);
    *PALETTE[1..]
        .iter()
        .min_by(|a, b| {
            let d = |p: &Colour| {
                let r = chroma(p.rgb().map(f64::from));
                (0..3).map(|k| (r[k] - q[k]).powi(2)).sum::<f64>()
            };
            d(a).total_cmp(&d(b))
        })
        .unwrap()
}

/// Reads every marker back from the texture, 48 samples round a circle of 0.6 r, and checks
/// that the colour runs decode to the truth's code and ID.
fn check_markers(ph: &Phantom) {
    let img = &ph.scan.texture.as_ref().unwrap().image;
    for e in &ph.truth.electrodes {
        let near: Vec<usize> = (0..ph.scan.f.len())
            .filter(|&t| {
                ph.scan.f[t].iter().any(|&i| dot(sub(ph.scan.v[i as usize], e.centre), sub(ph.scan.v[i as usize], e.centre)) < (2.0 * e.radius).powi(2))
            })
            .collect();
        let n = unit(e.normal);
        let t1 = unit(cross(n, if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] }));
        let t2 = cross(n, t1);
        let samples: Vec<[u8; 3]> = (0..48)
            .map(|k| {
                let a = std::f64::consts::TAU * (k as f64 + 0.5) / 48.0;
                let q = [0, 1, 2].map(|c| e.centre[c] + 0.6 * e.radius * (a.cos() * t1[c] + a.sin() * t2[c]));
                let uv = uv_under(&ph.scan, &near, q, n).unwrap_or_else(|| panic!("electrode {}: no surface under sample {k}", e.id));
                sample(img, uv)
            })
            .collect();
        let brightest = samples.iter().map(|s| s.iter().cloned().max().unwrap() as f64).fold(0.0, f64::max);
        let colours: Vec<Colour> = samples.iter().map(|&s| classify(s, brightest)).collect();
        // Runs of equal colour, cyclically; boundary samples may blur, so drop runs of one.
        let mut runs: Vec<(Colour, usize)> = Vec::new();
        let start = (0..48).find(|&k| colours[k] != colours[(k + 47) % 48]).expect("more than one colour");
        for k in 0..48 {
            let c = colours[(start + k) % 48];
            match runs.last_mut() {
                Some((last, n)) if *last == c => *n += 1,
                _ => runs.push((c, 1)),
            }
        }
        let code: Vec<Colour> = runs.iter().filter(|r| r.1 >= 4).map(|r| r.0).collect();
        assert_eq!(code.len(), 4, "electrode {}: sector runs {runs:?}", e.id);
        let code = [code[0], code[1], code[2], code[3]];
        assert_eq!(code_string(canonical(code)), e.code, "electrode {}", e.id);
        assert_eq!(lookup(code), Some(e.id), "electrode {}", e.id);
    }
}

#[test]
fn markers_in_the_texture_decode_to_the_truth() {
    for seed in [1, 2] {
        check_markers(&phantom::generate(&Params { seed, ..Params::default() }).unwrap());
    }
    check_markers(&phantom::generate(&Params { seed: 7, electrodes: 64, texture_size: 3072, ..Params::default() }).unwrap());
}

#[test]
fn open_scan_topology_sizes_and_plane() {
    for seed in 1..=6 {
        let ph = phantom::generate(&small(seed)).unwrap();
        let i = info(&ph.scan);
        assert_eq!(i.components, 1, "seed {seed}");
        assert_eq!(i.non_manifold_edges, 0, "seed {seed}");
        assert_eq!(i.boundary_loops, 1 + ph.truth.holes.len(), "seed {seed}: the jagged base and each hole");
        assert!((2..=5).contains(&ph.truth.holes.len()));
        assert!((100.0..=160.0).contains(&ph.truth.base_diameter));
        assert!((60.0..=110.0).contains(&ph.truth.projection));
        // The nipple stands `projection` above the base plane, and no vertex higher.
        let [nx, ny, nz, d] = ph.truth.base_plane;
        let height = |p: [f64; 3]| nx * p[0] + ny * p[1] + nz * p[2] + d;
        let top = ph.scan.v.iter().map(|&p| height(p)).fold(f64::MIN, f64::max);
        assert!((top - ph.truth.projection).abs() < 0.5, "seed {seed}: top {top} vs projection {}", ph.truth.projection);
        assert!((height(ph.truth.nipple) - ph.truth.projection).abs() < 1e-6);
        // The jagged rim lies below the plane: the clip must cut it all away.
        let bottom = ph.scan.v.iter().map(|&p| height(p)).fold(f64::MAX, f64::min);
        assert!(bottom < -0.5, "seed {seed}: rim below the base plane");
        // The footprint on the plane, measured: the outline of the scan above a height (the
        // farthest vertex from the base's centre in each of 72 sectors) encloses a disc's
        // area. The fold meets the chest plane tangentially, so the base lies between the
        // outline 0.5 mm up (5 σ of the noise) and that of all the scan above the plane
        // (which the noise spreads onto the nearly flat chest).
        let n = [nx, ny, nz];
        let e1 = unit(cross(n, if nx.abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] }));
        let e2 = cross(n, e1);
        let ring: Vec<[f64; 2]> = ph.scan.v.iter().filter(|&&p| height(p) > 0.5 && height(p) < 2.0).map(|&p| [dot(p, e1), dot(p, e2)]).collect();
        let centre = [0, 1].map(|k| ring.iter().map(|q| q[k]).sum::<f64>() / ring.len() as f64);
        let footprint = |over: f64| {
            let mut far = [0.0f64; 72];
            for p in ph.scan.v.iter().filter(|&&p| height(p) > over) {
                let (x, y) = (dot(*p, e1) - centre[0], dot(*p, e2) - centre[1]);
                let sector = (((y.atan2(x) + std::f64::consts::PI) / std::f64::consts::TAU * 72.0) as usize).min(71);
                far[sector] = far[sector].max((x * x + y * y).sqrt());
            }
            let area: f64 = far.iter().map(|r| 0.5 * r * r * std::f64::consts::TAU / 72.0).sum();
            2.0 * (area / std::f64::consts::PI).sqrt()
        };
        let (inner, outer) = (footprint(0.5), footprint(0.0));
        assert!(
            inner < ph.truth.base_diameter && ph.truth.base_diameter < outer,
            "seed {seed}: base diameter {:.1} outside the measured {inner:.1}-{outer:.1}",
            ph.truth.base_diameter
        );
        assert!(outer - inner < 0.2 * ph.truth.base_diameter, "seed {seed}: footprints {inner:.1}-{outer:.1}");
        // Each hole, measured: twice the mean distance from its centre of the open-edge
        // vertices round it.
        let mut uses = std::collections::HashMap::new();
        for t in &ph.scan.f {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        let edge_vertices: std::collections::BTreeSet<u32> = uses.iter().filter(|(_, &n)| n == 1).flat_map(|(&(a, b), _)| [a, b]).collect();
        for hole in &ph.truth.holes {
            let d: Vec<f64> = edge_vertices
                .iter()
                .map(|&i| dot(sub(ph.scan.v[i as usize], hole.centre), sub(ph.scan.v[i as usize], hole.centre)).sqrt())
                .filter(|&d| d < 0.5 * hole.diameter + 4.0)
                .collect();
            let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
            // Triangles are cut out whole, so the edge lies up to a triangle (2 mm here) outside.
            assert!(
                d.len() >= 3 && (hole.diameter - 0.25..=hole.diameter + 2.0).contains(&(2.0 * mean)),
                "seed {seed}: hole of {:.2} measured {:.2} across",
                hole.diameter,
                2.0 * mean
            );
        }
        for e in &ph.truth.electrodes {
            assert!(height(e.centre) > 0.0, "electrode {} above the base plane", e.id);
            let nearest = ph.scan.v.iter().map(|&p| dot(sub(p, e.centre), sub(p, e.centre))).fold(f64::MAX, f64::min).sqrt();
            assert!(nearest < 2.0, "electrode {} lies on the scan ({nearest} mm from the nearest vertex)", e.id);
        }
    }
}

#[test]
fn triangles_are_about_the_resolution() {
    let ph = phantom::generate(&Params { seed: 4, texture_size: 256, ..Params::default() }).unwrap();
    let mut edges: Vec<f64> = ph
        .scan
        .f
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .map(|(a, b)| dot(sub(ph.scan.v[a as usize], ph.scan.v[b as usize]), sub(ph.scan.v[a as usize], ph.scan.v[b as usize])).sqrt())
        .collect();
    edges.sort_by(f64::total_cmp);
    let median = edges[edges.len() / 2];
    assert!((0.6..=1.2).contains(&median), "median edge {median} mm for 1 mm resolution");
    // Irregular: not all one length.
    assert!(edges[edges.len() / 10] < 0.85 * edges[9 * edges.len() / 10]);
}

#[test]
fn every_hole_is_open_in_the_mesh() {
    let ph = phantom::generate(&small(3)).unwrap();
    let uses = eitmesh::geometry::topology::edge_use(&ph.scan.f);
    let boundary: Vec<[f64; 3]> = uses.iter().filter(|(_, n)| **n == 1).map(|(e, _)| ph.scan.v[e.0 as usize]).collect();
    for h in &ph.truth.holes {
        let d = boundary.iter().map(|&p| dot(sub(p, h.centre), sub(p, h.centre))).fold(f64::MAX, f64::min).sqrt();
        assert!(d < h.diameter / 2.0 + 3.0, "hole at {:?}: boundary {d} mm away", h.centre);
    }
}

#[test]
fn closed_phantom_is_a_closed_outward_manifold() {
    let ph = phantom::generate(&Params { closed: true, ..small(5) }).unwrap();
    let i = info(&ph.scan);
    assert_eq!((i.boundary_loops, i.non_manifold_edges, i.components), (0, 0, 1));
    assert!(ph.truth.holes.is_empty());
    let vol = eitmesh::geometry::orient::signed_volume(&ph.scan.v, &ph.scan.f);
    assert!(vol > 1e5, "outward orientation gives a positive volume: {vol}");
    // Every edge used exactly twice, in opposite directions (consistent orientation).
    let mut directed = std::collections::HashSet::new();
    for t in &ph.scan.f {
        for k in 0..3 {
            assert!(directed.insert((t[k], t[(k + 1) % 3])), "edge used twice in one direction");
        }
    }
}

#[test]
fn many_markers_fit_on_every_seed() {
    for seed in 1..=20 {
        let ph = phantom::generate(&Params { electrodes: 64, resolution: 4.0, texture_size: 64, ..small(seed) }).unwrap();
        assert_eq!(ph.truth.electrodes.len(), 64);
        let mut ids: Vec<u32> = ph.truth.electrodes.iter().map(|e| e.id).collect();
        ids.dedup();
        assert_eq!(ids, (1..=64).collect::<Vec<_>>());
        // Markers do not overlap.
        for a in &ph.truth.electrodes {
            for b in &ph.truth.electrodes {
                if a.id < b.id {
                    let d = dot(sub(a.centre, b.centre), sub(a.centre, b.centre)).sqrt();
                    assert!(d > 2.0 * a.radius, "seed {seed}: markers {} and {} overlap ({d} mm)", a.id, b.id);
                }
            }
        }
    }
}

#[test]
fn same_seed_same_bytes_and_vtk_reads_the_files() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let p = Params { texture_size: 512, ..small(9) };
    phantom::write(&phantom::generate(&p).unwrap(), &a, ImageFormat::Png, false).unwrap();
    phantom::write(&phantom::generate(&p).unwrap(), &b, ImageFormat::Png, false).unwrap();
    for f in ["scan.obj", "scan.mtl", "scan_texture.png", "truth.json"] {
        assert_eq!(std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap(), "{f} differs between two runs");
    }
    let other = phantom::generate(&small(10)).unwrap();
    assert_ne!(other.truth, phantom::generate(&p).unwrap().truth);

    let ours = eitmesh::io::read_surface(&a.join("scan.obj"), None).unwrap();
    let theirs = vtk::read_file(&a.join("scan.obj")).unwrap();
    assert_eq!(theirs.points.len() / 3, ours.v.len());
    assert_eq!(theirs.cell_types.len(), ours.f.len());
    let png = vtk::read_file(&a.join("scan_texture.png")).unwrap();
    assert_eq!(png.image_dimensions, vec![512, 512, 1]);
    let truth: phantom::Truth = serde_json::from_slice(&std::fs::read(a.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth.units, "mm");
    assert_eq!(truth.electrodes.len(), 32);
}

#[test]
fn ply_and_jpeg_variants() {
    let dir = tempfile::tempdir().unwrap();
    let ph = phantom::generate(&small(2)).unwrap();
    phantom::write(&ph, dir.path(), ImageFormat::Png, true).unwrap();
    let ply = eitmesh::io::read_surface(&dir.path().join("scan.ply"), None).unwrap();
    assert_eq!((ply.v.len(), ply.f.len()), (ph.scan.v.len(), ph.scan.f.len()));
    let colour = ply.colour.expect("per-vertex colour");
    assert!(colour.iter().any(|c| c[0] > 150 && c[1] > 100), "skin tones present");

    phantom::write(&ph, &dir.path().join("j"), ImageFormat::Jpeg, false).unwrap();
    let obj = eitmesh::io::read_surface(&dir.path().join("j/scan.obj"), None).unwrap();
    assert_eq!(obj.texture.unwrap().image.dimensions(), (256, 256));
}
