//! Every shipped scan reads with the counts its SOURCES.md row gives, and with the same
//! geometry VTK's own readers see.

mod common;

use common::data;
use eitmesh::bridge::vtk;
use eitmesh::info::info;
use eitmesh::io::read_surface;

struct Expect {
    file: &'static str,
    vertices: usize,
    triangles: usize,
    loops: usize,
    non_manifold: usize,
}

const EXPECTED: &[Expect] = &[
    Expect { file: "bun_zipper.ply", vertices: 35947, triangles: 69451, loops: 5, non_manifold: 0 },
    Expect { file: "owl_decimated.ply", vertices: 12442, triangles: 24407, loops: 5, non_manifold: 1 },
    Expect { file: "angel_decimated.ply", vertices: 18412, triangles: 35804, loops: 199, non_manifold: 41 },
    Expect { file: "fran_cut.obj", vertices: 2205, triangles: 4224, loops: 1, non_manifold: 0 },
    Expect { file: "pepper.ply", vertices: 14980, triangles: 29956, loops: 0, non_manifold: 0 },
    Expect { file: "spot_triangulated.obj", vertices: 2930, triangles: 5856, loops: 0, non_manifold: 0 },
    Expect { file: "NNscalp.stl", vertices: 12704, triangles: 25404, loops: 0, non_manifold: 0 },
    Expect { file: "fandisk.off", vertices: 6475, triangles: 12946, loops: 0, non_manifold: 0 },
];

#[test]
fn counts_match_sources() {
    for e in EXPECTED {
        let mesh = read_surface(&data(e.file), None).unwrap_or_else(|err| panic!("{}: {err}", e.file));
        let i = info(&mesh);
        assert_eq!((i.vertices, i.triangles, i.boundary_loops, i.non_manifold_edges), (e.vertices, e.triangles, e.loops, e.non_manifold), "{}", e.file);
    }
}

#[test]
fn bunny_holes_have_the_listed_sizes() {
    let mesh = read_surface(&data("bun_zipper.ply"), None).unwrap();
    let uses = eitmesh::geometry::topology::edge_use(&mesh.f);
    // Boundary vertices per loop, found by flood fill over boundary edges.
    let mut adj: std::collections::HashMap<u32, Vec<u32>> = Default::default();
    for (&(a, b), &n) in &uses {
        if n == 1 {
            adj.entry(a).or_default().push(b);
            adj.entry(b).or_default().push(a);
        }
    }
    let mut seen = std::collections::HashSet::new();
    let mut sizes = Vec::new();
    for &start in adj.keys() {
        if !seen.insert(start) {
            continue;
        }
        let mut stack = vec![start];
        let mut n = 0;
        while let Some(x) = stack.pop() {
            n += 1;
            for &y in &adj[&x] {
                if seen.insert(y) {
                    stack.push(y);
                }
            }
        }
        sizes.push(n);
    }
    sizes.sort_unstable();
    assert_eq!(sizes, vec![22, 39, 40, 42, 80]);
}

#[test]
fn geometry_matches_vtk_readers() {
    // VTK's PLY and STL readers keep the file's vertex order (STL: merged points), so the
    // positions and triangles must agree exactly, up to float precision.
    for file in ["bun_zipper.ply", "owl_decimated.ply", "pepper.ply", "NNscalp.stl"] {
        let ours = read_surface(&data(file), None).unwrap();
        let theirs = vtk::read_file(&data(file)).unwrap();
        assert_eq!(theirs.cell_types.len(), ours.f.len(), "{file}: triangles");
        let vtk_points = theirs.points.len() / 3;
        if file.ends_with(".ply") {
            assert_eq!(vtk_points, ours.v.len(), "{file}: points");
            for (i, p) in ours.v.iter().enumerate() {
                for c in 0..3 {
                    assert!((p[c] - theirs.points[3 * i + c]).abs() <= 1e-6 * (1.0 + p[c].abs()), "{file}: vertex {i}");
                }
            }
            for (t, tri) in ours.f.iter().enumerate() {
                let conn = &theirs.connectivity[theirs.offsets[t] as usize..theirs.offsets[t + 1] as usize];
                assert_eq!(conn, tri.map(i64::from), "{file}: triangle {t}");
            }
        } else {
            assert_eq!(vtk_points, ours.v.len(), "{file}: merged points");
            let lo = |pts: &mut dyn Iterator<Item = [f64; 3]>| pts.fold([f64::MAX; 3], |a, p| [0, 1, 2].map(|k| a[k].min(p[k])));
            let a = lo(&mut ours.v.iter().copied());
            let b = lo(&mut theirs.points.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() < 1e-4, "{file}: bounding box");
            }
        }
    }
}

#[test]
fn textures_and_uvs_are_read() {
    let fran = read_surface(&data("fran_cut.obj"), None).unwrap();
    let tex = fran.texture.as_ref().expect("fran_cut names its texture in the mtl");
    assert_eq!(tex.image.dimensions(), (256, 256));
    let uv = fran.uv.as_ref().expect("uvs");
    assert_eq!(uv.len(), fran.f.len());
    assert!(uv.iter().flatten().all(|c| (0.0..=1.0).contains(&c[0]) && (0.0..=1.0).contains(&c[1])));

    // Spot has no mtllib: without a texture argument it has UVs only; with one it is textured.
    let plain = read_surface(&data("spot_triangulated.obj"), None).unwrap();
    assert!(plain.uv.is_some() && plain.texture.is_none());
    let spot = read_surface(&data("spot_triangulated.obj"), Some(&data("spot_texture.png"))).unwrap();
    assert_eq!(spot.texture.as_ref().unwrap().image.dimensions(), (1024, 1024));
    // Its 3,225 texture vertices for 2,930 vertices: seams give some vertices several UVs.
    let mut per_vertex: std::collections::HashMap<u32, std::collections::HashSet<(u64, u64)>> = Default::default();
    for (t, tri) in spot.f.iter().enumerate() {
        for k in 0..3 {
            let c = spot.uv.as_ref().unwrap()[t][k];
            per_vertex.entry(tri[k]).or_default().insert((c[0].to_bits(), c[1].to_bits()));
        }
    }
    let distinct: usize = per_vertex.values().map(|s| s.len()).sum();
    assert_eq!(distinct, 3225);

    // Artec's per-corner UVs in pepper.ply: every corner gets one in [0, 1].
    let pepper = read_surface(&data("pepper.ply"), None).unwrap();
    let uv = pepper.uv.as_ref().expect("multi_texture UVs");
    assert_eq!(uv.len(), 29956);
    assert!(uv.iter().flatten().all(|c| c.iter().all(|x| x.is_finite() && (-1e-6..=1.0 + 1e-6).contains(x))));
}

#[test]
fn stl_with_solid_header_is_read_as_binary_and_ascii_stl_agrees() {
    let bin = read_surface(&data("NNscalp.stl"), None).unwrap();
    // Write the same triangles as ASCII STL and read them back.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scalp_ascii.stl");
    let mut s = String::from("solid scalp\n");
    for t in &bin.f {
        s.push_str("facet normal 0 0 0\nouter loop\n");
        for &i in t {
            let p = bin.v[i as usize];
            s.push_str(&format!("vertex {} {} {}\n", p[0] as f32, p[1] as f32, p[2] as f32));
        }
        s.push_str("endloop\nendfacet\n");
    }
    s.push_str("endsolid scalp\n");
    std::fs::write(&path, s).unwrap();
    let ascii = read_surface(&path, None).unwrap();
    assert_eq!((ascii.v.len(), ascii.f.len()), (bin.v.len(), bin.f.len()));
    assert_eq!(ascii.f, bin.f);
}

#[test]
fn big_endian_and_ascii_ply_match_little_endian() {
    let owl = read_surface(&data("owl_decimated.ply"), None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    // Big-endian copy written by hand (an independent encoder).
    let be = dir.path().join("owl_be.ply");
    let mut bytes = format!(
        "ply\nformat binary_big_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        owl.v.len(),
        owl.f.len()
    )
    .into_bytes();
    for (i, p) in owl.v.iter().enumerate() {
        for c in p {
            bytes.extend((*c as f32).to_be_bytes());
        }
        bytes.extend([(i % 256) as u8, 7, 200]);
    }
    for t in &owl.f {
        bytes.push(3);
        for &i in t {
            bytes.extend((i as i32).to_be_bytes());
        }
    }
    std::fs::write(&be, bytes).unwrap();
    let back = read_surface(&be, None).unwrap();
    assert_eq!(back.v, owl.v);
    assert_eq!(back.f, owl.f);
    let colour = back.colour.expect("vertex colours");
    assert_eq!(colour[300], [(300 % 256) as u8, 7, 200]);

    let ascii = dir.path().join("owl_ascii.ply");
    let mut s = format!("ply\nformat ascii 1.0\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", owl.v.len(), owl.f.len());
    for p in &owl.v {
        s.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
    }
    for t in &owl.f {
        s.push_str(&format!("3 {} {} {}\n", t[0], t[1], t[2]));
    }
    std::fs::write(&ascii, s).unwrap();
    let back = read_surface(&ascii, None).unwrap();
    assert_eq!(back.v, owl.v);
    assert_eq!(back.f, owl.f);
}
