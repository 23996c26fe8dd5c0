//! Mesh measures written out here from their textbook definitions, apart from the crate's
//! quality, area and writer code, and the outputs of a run read back as VTK and a solver
//! read them: the oracle for the goals README.md claims.
#![allow(dead_code)]

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

fn v3(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// Radius ratio 3·r_in/R_circ and least dihedral angle (degrees) of tet (a, b, c, d): the
/// inradius as 3V/S, the circumcentre solved from |x − a| = |x − b| = |x − c| = |x − d|,
/// each dihedral angle between the two faces at an edge from the opposite corners'
/// perpendiculars to it. None for a flat tet.
pub fn tet_shape(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> Option<(f64, f64)> {
    let p = [v3(a), v3(b), v3(c), v3(d)];
    let volume = (p[1] - p[0]).dot(&(p[2] - p[0]).cross(&(p[3] - p[0]))).abs() / 6.0;
    let area: f64 = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]].iter().map(|&[i, j, k]| triangle_area(a_of(&p, i), a_of(&p, j), a_of(&p, k))).sum();
    let r_in = 3.0 * volume / area;
    // 2 (p_i − p_0)·x = |p_i|² − |p_0|² for i = 1, 2, 3.
    let m = Matrix3::from_rows(&[(p[1] - p[0]).transpose(), (p[2] - p[0]).transpose(), (p[3] - p[0]).transpose()]) * 2.0;
    let rhs = Vector3::new(p[1].norm_squared() - p[0].norm_squared(), p[2].norm_squared() - p[0].norm_squared(), p[3].norm_squared() - p[0].norm_squared());
    let centre = m.lu().solve(&rhs)?;
    let r_circ = (centre - p[0]).norm();
    let mut least: f64 = 180.0;
    for i in 0..4 {
        for j in i + 1..4 {
            // The edge (i, j) and the two other corners k, l.
            let (k, l) = {
                let mut rest = (0..4).filter(|&x| x != i && x != j);
                (rest.next().unwrap(), rest.next().unwrap())
            };
            let e = (p[j] - p[i]).normalize();
            let perp = |q: Vector3<f64>| {
                let w = q - p[i];
                w - e * w.dot(&e)
            };
            let (u, w) = (perp(p[k]), perp(p[l]));
            least = least.min((u.dot(&w) / (u.norm() * w.norm())).clamp(-1.0, 1.0).acos().to_degrees());
        }
    }
    (volume > 0.0 && r_in.is_finite() && r_circ.is_finite()).then_some((3.0 * r_in / r_circ, least))
}

fn a_of(p: &[Vector3<f64>; 4], i: usize) -> [f64; 3] {
    [p[i].x, p[i].y, p[i].z]
}

/// Heron's formula on the side lengths (stable form, sides sorted).
pub fn triangle_area(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let mut s = [(v3(b) - v3(a)).norm(), (v3(c) - v3(b)).norm(), (v3(a) - v3(c)).norm()];
    s.sort_by(|x, y| y.total_cmp(x));
    let [x, y, z] = s;
    0.25 * ((x + (y + z)) * (z - (x - y)) * (z + (x - y)) * (x + (y - z))).max(0.0).sqrt()
}

/// Six times the signed volume of (a, b, c, d): positive when d sees a, b, c counter-clockwise.
pub fn six_volume(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> f64 {
    (v3(b) - v3(a)).dot(&(v3(c) - v3(a)).cross(&(v3(d) - v3(a))))
}

/// The goals a run's mesh is held to, measured here.
#[derive(Debug, Clone)]
pub struct Goals {
    pub tets: usize,
    pub radius_ratio_mean: f64,
    pub radius_ratio_min: f64,
    pub dihedral_min: f64,
    /// Each electrode of electrodes.json (in its order): ID, the area of its boundary faces,
    /// πr², and the error in %.
    pub areas: Vec<(u32, f64, f64, f64)>,
}

impl Goals {
    pub fn worst_area_error(&self) -> f64 {
        self.areas.iter().map(|a| a.3.abs()).fold(0.0, f64::max)
    }
}

/// A triangle or tet mesh as one of VTK's readers made it: points and cells.
pub struct Read {
    pub p: Vec<[f64; 3]>,
    pub cells: Vec<Vec<usize>>,
    pub data: eitmesh::bridge::vtk::VtkData,
}

pub fn read_vtk(path: &Path) -> Read {
    let data = eitmesh::bridge::vtk::read_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let p = data.points.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let cells = data.offsets.windows(2).map(|w| data.connectivity[w[0] as usize..w[1] as usize].iter().map(|&i| i as usize).collect()).collect();
    Read { p, cells, data }
}

impl Read {
    pub fn cell_array(&self, name: &str) -> Vec<f64> {
        self.data.arrays.iter().find(|a| a.name == name && a.association == 1).unwrap_or_else(|| panic!("no cell data {name}")).values.clone()
    }
}

/// The goals of the run written to `out`: every tet of mesh.vtu and every electrode's
/// triangles in boundary.vtp, as VTK reads them, against electrodes.json's radii.
pub fn goals(out: &Path) -> Goals {
    let mesh = read_vtk(&out.join("mesh.vtu"));
    assert!(mesh.data.cell_types.iter().all(|&c| c == 10), "tetrahedra only");
    let tets: Vec<[u32; 4]> = mesh.cells.iter().map(|t| [0, 1, 2, 3].map(|k| t[k] as u32)).collect();
    let (radius_ratio_mean, radius_ratio_min, dihedral_min) = of_tets(&mesh.p, &tets);
    let boundary = read_vtk(&out.join("boundary.vtp"));
    let tags = boundary.cell_array("electrode");
    let set = eitmesh::io::electrodes_json::read_electrodes(&out.join("electrodes.json")).unwrap();
    let areas = set
        .electrodes
        .iter()
        .map(|e| {
            let area: f64 = boundary
                .cells
                .iter()
                .zip(&tags)
                .filter(|(_, &t)| t == e.id as f64)
                .map(|(f, _)| triangle_area(boundary.p[f[0]], boundary.p[f[1]], boundary.p[f[2]]))
                .sum();
            let disc = std::f64::consts::PI * e.radius * e.radius;
            (e.id, area, disc, 100.0 * (area - disc) / disc)
        })
        .collect();
    Goals { tets: tets.len(), radius_ratio_mean, radius_ratio_min, dihedral_min, areas }
}

/// The run's report.json says what `goals` measured (to round-off): its figures are the
/// mesh's, not a number of its own.
pub fn assert_report_agrees(out: &Path, g: &Goals) {
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let q = &report["quality"];
    let close = |what: &str, got: f64, want: f64| assert!((got - want).abs() <= 1e-6 * want.abs().max(1.0), "report.json {what} {got} against {want} measured");
    assert_eq!(report["tets"].as_u64().unwrap() as usize, g.tets);
    close("radius_ratio_mean", q["radius_ratio_mean"].as_f64().unwrap(), g.radius_ratio_mean);
    close("radius_ratio_min", q["radius_ratio_min"].as_f64().unwrap(), g.radius_ratio_min);
    close("dihedral_min", q["dihedral_min"].as_f64().unwrap(), g.dihedral_min);
    let listed = report["electrodes"].as_array().unwrap();
    assert_eq!(listed.len(), g.areas.len());
    for (r, a) in listed.iter().zip(&g.areas) {
        assert_eq!(r["id"].as_u64().unwrap() as u32, a.0);
        close("electrode area", r["area"].as_f64().unwrap(), a.1);
    }
}

/// A Gmsh file (2.2 or 4.1 ASCII) as a solver reads it, parsed here on its own: the nodes,
/// and the elements (0-based node indices) of each physical group, by the group's name.
pub fn read_msh(path: &Path) -> (Vec<[f64; 3]>, BTreeMap<String, Vec<Vec<usize>>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let version = lines[lines.iter().position(|l| *l == "$MeshFormat").unwrap() + 1].split(' ').next().unwrap().to_string();
    let names_at = lines.iter().position(|l| *l == "$PhysicalNames").unwrap();
    let mut names = BTreeMap::new();
    for l in &lines[names_at + 2..names_at + 2 + lines[names_at + 1].parse::<usize>().unwrap()] {
        let mut w = l.splitn(3, ' ');
        let (dim, tag): (usize, usize) = (w.next().unwrap().parse().unwrap(), w.next().unwrap().parse().unwrap());
        names.insert((dim, tag), w.next().unwrap().trim_matches('"').to_string());
    }
    let floats = |l: &str| -> Vec<f64> { l.split(' ').map(|v| v.parse().unwrap()).collect() };
    let ints = |l: &str| -> Vec<usize> { l.split(' ').map(|v| v.parse().unwrap()).collect() };
    let nodes_at = lines.iter().position(|l| *l == "$Nodes").unwrap();
    let el = lines.iter().position(|l| *l == "$Elements").unwrap();
    let mut groups: BTreeMap<String, Vec<Vec<usize>>> = BTreeMap::new();
    let p: Vec<[f64; 3]> = if version == "2.2" {
        let n: usize = lines[nodes_at + 1].parse().unwrap();
        let p = lines[nodes_at + 2..nodes_at + 2 + n].iter().enumerate().map(|(i, l)| {
            let x = floats(l);
            assert_eq!(x[0] as usize, i + 1, "nodes numbered in order");
            [x[1], x[2], x[3]]
        });
        let p = p.collect();
        let count: usize = lines[el + 1].parse().unwrap();
        for l in &lines[el + 2..el + 2 + count] {
            // number type ntags physical elementary nodes...
            let x = ints(l);
            let dim = match x[1] {
                2 => 2,
                4 => 3,
                t => panic!("element type {t}"),
            };
            let nodes: Vec<usize> = x[3 + x[2]..].iter().map(|i| i - 1).collect();
            assert_eq!(nodes.len(), dim + 1);
            groups.entry(names[&(dim, x[3])].clone()).or_default().push(nodes);
        }
        assert_eq!(lines[el + 2 + count], "$EndElements");
        p
    } else {
        assert_eq!(version, "4.1");
        let n: usize = lines[nodes_at + 1].split(' ').nth(1).unwrap().parse().unwrap();
        let first = nodes_at + 3 + n;
        let p = lines[first..first + n].iter().map(|l| {
            let x = floats(l);
            [x[0], x[1], x[2]]
        });
        let p = p.collect();
        let blocks: usize = lines[el + 1].split(' ').next().unwrap().parse().unwrap();
        let mut i = el + 2;
        for _ in 0..blocks {
            // Our writer's entity tag is its physical tag.
            let b = ints(lines[i]);
            let (dim, tag, count) = (b[0], b[1], b[3]);
            let elements = lines[i + 1..i + 1 + count].iter().map(|l| ints(l)[1..].iter().map(|k| k - 1).collect());
            groups.entry(names[&(dim, tag)].clone()).or_default().extend(elements);
            i += count + 1;
        }
        assert_eq!(lines[i], "$EndElements");
        p
    };
    (p, groups)
}

/// mesh.msh of the run in `out` (mm) against its mesh.vtu and boundary.vtp as VTK reads
/// them: the same nodes and tets, every tet positive, the boundary triangles exactly the
/// faces that one tet alone has, each seen counter-clockwise from outside (its tet's fourth
/// corner behind it), and electrode-k's triangles those boundary.vtp tags with the k-th
/// ID of electrodes.json.
pub fn assert_msh_is_the_mesh(out: &Path) {
    let (p, groups) = read_msh(&out.join("mesh.msh"));
    let mesh = read_vtk(&out.join("mesh.vtu"));
    assert_eq!(p, mesh.p, "mesh.msh and mesh.vtu nodes");
    let tets = &groups["volume"];
    assert_eq!(tets, &mesh.cells, "mesh.msh and mesh.vtu tets");
    // Each face of a tet, sorted, with the corner it leaves out.
    let mut faces: HashMap<[usize; 3], Vec<usize>> = HashMap::new();
    for t in tets {
        assert!(six_volume(p[t[0]], p[t[1]], p[t[2]], p[t[3]]) > 0.0, "tet {t:?} is not positive");
        for k in 0..4 {
            let mut f = [t[(k + 1) % 4], t[(k + 2) % 4], t[(k + 3) % 4]];
            f.sort();
            faces.entry(f).or_default().push(t[k]);
        }
    }
    let mut boundary: Vec<[usize; 3]> = faces.iter().filter(|(_, o)| o.len() == 1).map(|(f, _)| *f).collect();
    assert!(faces.values().all(|o| o.len() <= 2), "a face shared by three tets");
    let set = eitmesh::io::electrodes_json::read_electrodes(&out.join("electrodes.json")).unwrap();
    let mut in_groups: Vec<[usize; 3]> = Vec::new();
    let mut by_group: HashMap<[usize; 3], String> = HashMap::new();
    for (name, tris) in groups.iter().filter(|(n, _)| *n != "volume") {
        for t in tris {
            let mut key = [t[0], t[1], t[2]];
            key.sort();
            let opposite = faces.get(&key).unwrap_or_else(|| panic!("{name} triangle {t:?} is no tet's face"));
            assert_eq!(opposite.len(), 1, "{name} triangle {t:?} is inside the mesh");
            assert!(six_volume(p[t[0]], p[t[1]], p[t[2]], p[opposite[0]]) < 0.0, "{name} triangle {t:?} faces inward");
            in_groups.push(key);
            by_group.insert(key, name.clone());
        }
    }
    boundary.sort();
    in_groups.sort();
    assert_eq!(in_groups, boundary, "the skin and electrode groups are the boundary, each face once");
    // boundary.vtp numbers its own nodes: match its triangles by their corners' coordinates.
    let vtp = read_vtk(&out.join("boundary.vtp"));
    let tags = vtp.cell_array("electrode");
    let node_of: HashMap<[u64; 3], usize> = p.iter().enumerate().map(|(i, x)| (x.map(f64::to_bits), i)).collect();
    for (f, &tag) in vtp.cells.iter().zip(&tags) {
        let mut key = [0, 1, 2].map(|k| node_of[&vtp.p[f[k]].map(f64::to_bits)]);
        key.sort();
        let want = if tag == 0.0 {
            "skin".to_string()
        } else {
            let k = set.electrodes.iter().position(|e| e.id as f64 == tag).unwrap_or_else(|| panic!("tag {tag} is no electrode of electrodes.json"));
            format!("electrode-{}", k + 1)
        };
        assert_eq!(by_group.get(&key), Some(&want), "boundary.vtp triangle {f:?} (tag {tag})");
    }
    assert_eq!(vtp.cells.len(), boundary.len());
}

/// Mean and least radius ratio and least dihedral angle of tets `t` over nodes `p`, by
/// `tet_shape`: for meshes held in memory.
pub fn of_tets(p: &[[f64; 3]], t: &[[u32; 4]]) -> (f64, f64, f64) {
    let shapes: Vec<(f64, f64)> = t
        .iter()
        .map(|t| tet_shape(p[t[0] as usize], p[t[1] as usize], p[t[2] as usize], p[t[3] as usize]).unwrap_or_else(|| panic!("flat tet {t:?}")))
        .collect();
    let mean = shapes.iter().map(|s| s.0).sum::<f64>() / shapes.len() as f64;
    (mean, shapes.iter().map(|s| s.0).fold(f64::INFINITY, f64::min), shapes.iter().map(|s| s.1).fold(180.0, f64::min))
}
