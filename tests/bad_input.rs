//! Malformed input gives an error that names the file, where in it, and what was expected;
//! never a panic, never a partial output file.

mod common;

use std::path::{Path, PathBuf};

use common::{data, eitmesh};
use eitmesh::io::{self, atomic::write_atomic};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Reads `bytes` as file `name` and returns the error message, which must name the file.
fn error_of(name: &str, bytes: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), name, bytes);
    let err = io::read_surface(&path, None).expect_err(&format!("{name} should be rejected")).to_string();
    assert!(err.contains(name), "error names the file: {err}");
    err
}

fn expect(name: &str, bytes: &[u8], fragments: &[&str]) {
    let err = error_of(name, bytes);
    for f in fragments {
        assert!(err.contains(f), "error for {name} should contain '{f}': {err}");
    }
}

const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

#[test]
fn obj_errors() {
    expect("empty.obj", b"", &["no surface"]);
    expect("short.obj", b"v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", &["line 1", "3 coordinates"]);
    expect("nan.obj", b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", &["line 2", "finite"]);
    expect("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", &["line 4", "index 4 is out of range"]);
    expect("word.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", &["line 4", "'x'"]);
    expect("mtl.obj", b"mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", &["line 1", "missing.mtl"]);
}

#[test]
fn obj_with_missing_texture() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.mtl", b"newmtl a\nmap_Kd gone.png\n");
    let obj = write(dir.path(), "t.obj", b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
    let err = io::read_surface(&obj, None).unwrap_err().to_string();
    assert!(err.contains("gone.png") && err.contains("does not exist"), "{err}");
    // A texture given on the command line that is not an image.
    let not_image = write(dir.path(), "fake.png", b"not a png");
    let err = io::read_surface(&obj, Some(&not_image)).unwrap_err().to_string();
    assert!(err.contains("fake.png") && err.contains("image"), "{err}");
}

#[test]
fn ply_errors() {
    expect("empty.ply", b"", &["byte 0", "'ply'"]);
    expect("nohead.ply", b"ply\nformat ascii 1.0\nelement vertex 3\n", &["end_header"]);
    expect("format.ply", b"ply\nformat binary_middle_endian 1.0\nend_header\n", &["line 2", "binary_middle_endian"]);
    expect("type.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", &["line 4", "float128"]);
    let body = format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
    expect("range.ply", body.as_bytes(), &["face 0", "vertex 7"]);
    let body = format!("{PLY_HEAD}0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n");
    expect("inf.ply", body.as_bytes(), &["vertex 1", "not finite"]);
    let body = format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n");
    expect("truncated_ascii.ply", body.as_bytes(), &["line 13", "ends while reading"]);
    let body = format!("{PLY_HEAD}0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n");
    expect("word.ply", body.as_bytes(), &["line 11", "'zero'"]);
    let mut bin = std::fs::read(data("owl_decimated.ply")).unwrap();
    bin.truncate(bin.len() - 100);
    expect("truncated.ply", &bin, &["byte", "truncated"]);
    // A binary file that claims more vertices than it holds.
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    bin.extend([0u8; 12]);
    expect("count.ply", &bin, &["promises 2 of element 'vertex'", "holds 12", "truncated"]);
}

#[test]
fn stl_errors() {
    expect("tiny.stl", b"sol", &["must start with 'solid'"]);
    let mut bin = vec![0u8; 80];
    bin.extend(10u32.to_le_bytes());
    bin.extend([0u8; 50 * 3]);
    expect("short.stl", &bin, &["announces 10 triangles", "truncated"]);
    expect("ascii.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 zz\n", &["line 5", "'zz'"]);
    expect("open.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n", &["truncated"]);
    expect("empty.stl", b"solid x\nendsolid x\n", &["no triangles"]);
}

#[test]
fn off_errors() {
    expect("magic.off", b"COFF\n3 1 0\n", &["line 1", "'OFF'"]);
    expect("short.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n", &["truncated"]);
    expect("range.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", &["line 6", "vertex 3"]);
    expect("nan.off", b"OFF\n3 1 0\n0 0 0\n1 NaN 0\n0 1 0\n3 0 1 2\n", &["line 4", "finite"]);
}

#[test]
fn other_errors() {
    expect("garbage.vtp", b"<VTKFile type=\"PolyData\"><nonsense", &["VTK XML"]);
    expect("mesh.xyz", b"1 2 3\n", &["unknown file type", ".obj"]);
    let err = io::read_surface(Path::new("/nonexistent/scan.ply"), None).unwrap_err().to_string();
    assert!(err.contains("/nonexistent/scan.ply") && err.contains("cannot read"), "{err}");
}

#[test]
fn failed_write_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("out.vtp");
    let err = write_atomic(&target, |w| {
        std::io::Write::write_all(w, b"half a file")?;
        Err(std::io::Error::other("disk full"))
    })
    .unwrap_err();
    assert!(err.to_string().contains("disk full"));
    assert!(!target.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no temporary file left behind");
}

#[test]
fn cli_reports_errors_with_nonzero_exit_and_no_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bad = write(dir.path(), "bad.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n");
    let out = eitmesh(&["info", bad.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: ") && stderr.contains("bad.ply: line 4") && !stderr.contains("panicked"), "{stderr}");

    let out = eitmesh(&["phantom", "--electrodes", "65", "--out", dir.path().join("p").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 to 64"));
    assert!(!dir.path().join("p").exists(), "nothing written for bad parameters");

    // --out is an existing file: an error, and the file is untouched.
    let file = write(dir.path(), "occupied", b"keep me");
    let out = eitmesh(&["phantom", "--texture-size", "128", "--resolution", "3", "--out", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    assert_eq!(std::fs::read(&file).unwrap(), b"keep me");

    // A growth of h that is not positive: refused before anything is read or written.
    for g in ["0", "-0.1", "nan"] {
        let out_dir = dir.path().join(format!("g{g}"));
        let out = eitmesh(&["mesh", bad.to_str().unwrap(), &format!("--gradient={g}"), "--out", out_dir.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("--gradient") && stderr.contains("above 0") && !stderr.contains("panicked"), "{stderr}");
        assert!(!out_dir.exists());
    }
}

#[test]
fn an_open_surface_is_refused_by_mesh_with_the_way_to_close_it() {
    // fran_cut is a face mask: one open boundary of 184 edges round its rim.
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("m");
    let out = eitmesh(&["mesh", data("fran_cut.obj").to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("fran_cut.obj: the surface is not closed (184 edges on 1 open boundary loop)") && stderr.contains("eitmesh fix"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out_dir.exists(), "nothing written");
}

#[test]
fn run_on_a_scan_with_no_markers_stops_before_fixing_and_meshing() {
    // fran_cut has a texture (a face) and no marker on it.
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("r");
    let out = eitmesh(&["run", data("fran_cut.obj").to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("fran_cut.obj: no electrode marker identified") && stderr.contains("--from"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for file in ["fixed.vtp", "mesh.vtu", "mesh.msh", "fwd_model.mat", "mesh_pyeit.npz", "electrodes.json"] {
        assert!(!out_dir.join(file).exists(), "{file} written");
    }
    // `electrodes` alone: an error too (it once said "0 electrodes identified (complete)"
    // and exited 0); its electrodes.json lists what was rejected and is not complete.
    let json = dir.path().join("e.json");
    let out = eitmesh(&["electrodes", data("fran_cut.obj").to_str().unwrap(), "--out", json.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("fran_cut.obj: no electrode marker identified") && stderr.contains("--from positions.csv"), "{stderr}");
    let set = eitmesh::io::electrodes_json::read_electrodes(&json).unwrap();
    assert!(set.electrodes.is_empty() && !set.complete);
}

#[test]
fn header_counts_beyond_the_file_and_mistyped_properties_are_refused() {
    // A 100-byte PLY promising four billion vertices, an OFF promising 2^64 - 1 faces or
    // corners: an error naming the promise, before anything is made for it.
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    bin.extend([0u8; 10]);
    expect("huge.ply", &bin, &["promises 4000000000 of element 'vertex'", "holds 10"]);
    expect("huge.off", b"OFF\n3 18446744073709551615 0\n0 0 0\n1 0 0\n0 1 0\n", &["line 2", "promises 3 vertices and 18446744073709551615 faces"]);
    expect("corners.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n18446744073709551615 0 1 2\n", &["line 6", "corners announced"]);
    expect("binary.off", b"OFF\n3 1 0\n\xff\xfe\x00\x01", &["not text"]);
    // A list where a number belongs (a coordinate, a colour, a UV) or a number where the
    // index list belongs.
    let head = |x: &str, extra: &str| {
        format!("ply\nformat ascii 1.0\nelement vertex 3\nproperty {x}\nproperty float y\nproperty float z\n{extra}element face 1\nproperty list uchar int vertex_indices\nend_header\n")
    };
    let body = format!("{}0 0 0 0\n1 1 0 0\n0 1 1 0\n3 0 1 2\n", head("list uchar float x", ""));
    expect("listx.ply", body.as_bytes(), &["'x'", "declared as a list"]);
    let body = format!("{}0 0 0 1 9\n1 0 0 1 9\n0 1 0 1 9\n3 0 1 2\n", head("float x", "property list uchar uchar red\n"));
    expect("listred.ply", body.as_bytes(), &["'red'", "declared as a list"]);
    let body = format!("{}0 0 0 1 9 0\n1 0 0 1 9 0\n0 1 0 1 9 0\n3 0 1 2\n", head("float x", "property list uchar float u\nproperty float v\n"));
    expect("listu.ply", body.as_bytes(), &["'u'", "declared as a list"]);
    // Face indices that are not whole numbers are refused, not truncated.
    let body = format!("{}0 0 0\n1 0 0\n0 1 0\n3 0 1.7 2\n", PLY_HEAD.replace("list uchar int", "list uchar float"));
    expect("float_index.ply", body.as_bytes(), &["face 0", "vertex 1.7"]);
}

#[test]
fn given_electrodes_are_checked_against_the_surface_before_meshing() {
    let dir = tempfile::tempdir().unwrap();
    let scalp = data("NNscalp.stl");
    let run = |args: &[&str]| {
        let out = eitmesh(args);
        (out.status.code(), String::from_utf8_lossy(&out.stderr).to_string())
    };
    // A spreadsheet's byte-order mark loses no electrode.
    let positions = std::fs::read_to_string(data("NNelecposorig.txt")).unwrap();
    let bom = write(dir.path(), "bom.csv", format!("\u{feff}{positions}").as_bytes());
    let json = dir.path().join("nn.json");
    let (code, stderr) = run(&["electrodes", scalp.to_str().unwrap(), "--from", bom.to_str().unwrap(), "--out", json.to_str().unwrap(), "--expect", "33"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(eitmesh::io::electrodes_json::read_electrodes(&json).unwrap().electrodes.len(), 33);
    // Positions in metres for a scan in mm: refused, with the likely unit, and nothing written.
    let metres: String = positions
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|x| format!("{}", x.trim().parse::<f64>().unwrap() / 1000.0)).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    let m = write(dir.path(), "m.csv", metres.as_bytes());
    let mjson = dir.path().join("m.json");
    let (code, stderr) = run(&["electrodes", scalp.to_str().unwrap(), "--from", m.to_str().unwrap(), "--out", mjson.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("m.csv: line 1") && stderr.contains("metres"), "{stderr}");
    assert!(!mjson.exists());
    // electrodes.json edited by hand: each fault named by its electrode, before any meshing.
    let text = std::fs::read_to_string(&json).unwrap();
    let mut set: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases: [(&str, &dyn Fn(&mut serde_json::Value), &str); 4] = [
        ("radius", &|s| s["electrodes"][2]["radius"] = 1e15.into(), "electrode 3 has radius"),
        ("zero", &|s| s["electrodes"][4]["radius"] = 0.0.into(), "electrode 5 has radius 0"),
        ("twice", &|s| s["electrodes"][1]["id"] = 1.into(), "ID 1 is given twice"),
        ("overlap", &|s| s["electrodes"][1]["centre"] = s["electrodes"][0]["centre"].clone(), "electrodes 1 and 2 overlap"),
    ];
    for (name, edit, want) in cases {
        let mut bad = set.clone();
        edit(&mut bad);
        let path = write(dir.path(), &format!("{name}.json"), serde_json::to_string(&bad).unwrap().as_bytes());
        let out_dir = dir.path().join(format!("mesh-{name}"));
        let (code, stderr) =
            run(&["mesh", scalp.to_str().unwrap(), "--electrodes", path.to_str().unwrap(), "--fixed-surface", "--out", out_dir.to_str().unwrap()]);
        assert_eq!(code, Some(1), "{name}: {stderr}");
        assert!(stderr.contains(&format!("{name}.json: ")) && stderr.contains(want) && !stderr.contains("panicked"), "{name}: {stderr}");
        assert!(!out_dir.join("mesh.vtu").exists(), "{name}: a mesh was written");
    }
    set["electrodes"][0]["centre"] = serde_json::json!([1e308, 0.0, 0.0]);
    let path = write(dir.path(), "far.json", serde_json::to_string(&set).unwrap().as_bytes());
    let (code, stderr) =
        run(&["mesh", scalp.to_str().unwrap(), "--electrodes", path.to_str().unwrap(), "--fixed-surface", "--out", dir.path().join("far").to_str().unwrap()]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("electrode 1 at") && stderr.contains("from the surface"), "{stderr}");
}

/// Sizes out of range are refused by the argument parser (exit 2, naming the option)
/// before the scan is read; a missing input is named with exit 1; a bad --plane says what
/// it expects; none of them leaves an output file or folder behind.
#[test]
fn bad_arguments_and_missing_inputs_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let bunny = data("bun_zipper.ply");
    let scan = bunny.to_str().unwrap();
    let o = out.to_str().unwrap();
    let bad_values: &[(&[&str], &str)] = &[
        (&["fix", scan, "--out", o, "--h", "0"], "--h"),
        (&["fix", scan, "--out", o, "--h=-2"], "--h"),
        (&["fix", scan, "--out", o, "--max-hole", "nan"], "--max-hole"),
        (&["mesh", scan, "--out", o, "--h", "inf"], "--h"),
        (&["mesh", scan, "--out", o, "--ratio", "0.5"], "--ratio"),
        (&["mesh", scan, "--out", o, "--ratio", "nan"], "--ratio"),
        (&["run", scan, "--out", o, "--ratio", "0.99"], "--ratio"),
        (&["run", scan, "--out", o, "--diameter", "0"], "--diameter"),
        (&["run", scan, "--out", o, "--h", "nan"], "--h"),
        (&["electrodes", scan, "--out", o, "--diameter=-1e9"], "--diameter"),
    ];
    for (args, option) in bad_values {
        let ran = eitmesh(args);
        let stderr = String::from_utf8_lossy(&ran.stderr);
        assert_eq!(ran.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(&format!("for '{option} <")) && !stderr.contains("read scan"), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
    let missing = dir.path().join("nothere.vtp");
    for command in ["fix", "mesh", "run", "electrodes", "info"] {
        let mut args = vec![command, missing.to_str().unwrap()];
        if command != "info" {
            args.extend(["--out", o]);
        }
        let ran = eitmesh(&args);
        let stderr = String::from_utf8_lossy(&ran.stderr);
        assert_eq!(ran.status.code(), Some(1), "{command}: {stderr}");
        assert!(stderr.contains("nothere.vtp: cannot read: No such file") && !stderr.contains("Os {"), "{command}: {stderr}");
        assert!(!out.exists(), "{command} left {}", out.display());
    }
    // An --out that cannot be written (under a file) fails before the input is read.
    let nowhere = write(dir.path(), "a-file", b"");
    for command in ["fix", "electrodes", "mesh"] {
        let target = nowhere.join(if command == "mesh" { "m" } else { "f.vtp" });
        let ran = eitmesh(&[command, scan, "--out", target.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&ran.stderr);
        assert_eq!(ran.status.code(), Some(1), "{command}: {stderr}");
        assert!(stderr.contains("cannot write") && !stderr.contains("read s"), "{command}: {stderr}");
    }
    for (plane, says) in [("1,2", "expected four numbers"), ("up", "expected auto, none or nx,ny,nz,d"), ("0,0,0,5", "non-zero"), ("nan,0,1,0", "finite")] {
        let ran = eitmesh(&["fix", scan, "--out", o, "--plane", plane]);
        let stderr = String::from_utf8_lossy(&ran.stderr);
        assert_eq!(ran.status.code(), Some(1), "--plane {plane}: {stderr}");
        assert!(stderr.contains(&format!("--plane {plane}: ")) && stderr.contains(says), "--plane {plane}: {stderr}");
        assert!(!out.exists());
    }
}

/// `--plane none` on a closed surface: no plane, nothing cut, the surface closed (counted
/// from VTK's cells); on an open scan it leaves the open base as a hole, refused by size.
#[test]
fn plane_none_cuts_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (out, report) = (dir.path().join("spot.vtp"), dir.path().join("spot.json"));
    let ran = eitmesh(&[
        "fix",
        data("spot_triangulated.obj").to_str().unwrap(),
        "--plane",
        "none",
        "--out",
        out.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    let fix: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(fix["plane"].is_null() && fix["cap_triangles"].as_u64() == Some(0), "{fix}");
    let vtk = eitmesh::bridge::vtk::read_file(&out).unwrap();
    let f: Vec<[u32; 3]> = vtk.offsets.windows(2).map(|w| [0, 1, 2].map(|k| vtk.connectivity[w[0] as usize + k] as u32)).collect();
    assert_eq!(common::surface::edges_not_in_two(&f), 0);
    let open = dir.path().join("owl.vtp");
    let ran = eitmesh(&["fix", data("owl_decimated.ply").to_str().unwrap(), "--plane", "none", "--out", open.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&ran.stderr);
    assert_eq!(ran.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("is larger than --max-hole") && stderr.contains("is not the base"), "{stderr}");
    assert!(!open.exists());
}

/// `info --json` gives exactly the keys README.md lists, with the bunny's counts as the
/// readers' test knows them; `markers` writes one group per ID asked at true scale; `demo`
/// runs the whole pipeline on the phantom into its folder.
#[test]
fn info_json_markers_and_demo_do_what_the_readme_says() {
    let ran = eitmesh(&["info", data("bun_zipper.ply").to_str().unwrap(), "--json"]);
    assert!(ran.status.success());
    let info: serde_json::Value = serde_json::from_slice(&ran.stdout).unwrap();
    let keys: Vec<&str> = info.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys, ["boundary_loops", "bounding_box", "components", "has_colour", "has_texture", "non_manifold_edges", "triangles", "vertices"]);
    assert_eq!((info["vertices"].as_u64(), info["triangles"].as_u64(), info["boundary_loops"].as_u64()), (Some(35947), Some(69451), Some(5)));
    let bunny = io::read_surface(&data("bun_zipper.ply"), None).unwrap();
    let lo = [0, 1, 2].map(|k| bunny.v.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min));
    for k in 0..3 {
        assert!((info["bounding_box"][0][k].as_f64().unwrap() - lo[k]).abs() < 1e-6);
    }

    let dir = tempfile::tempdir().unwrap();
    let sheet = dir.path().join("sheet.svg");
    let ran = eitmesh(&["markers", "--ids", "3-6", "--diameter", "12", "--out", sheet.to_str().unwrap()]);
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    let svg = std::fs::read_to_string(&sheet).unwrap();
    let ids: Vec<&str> = svg.split("<g id=\"marker-").skip(1).map(|g| &g[..g.find('"').unwrap()]).collect();
    assert_eq!(ids, ["3", "4", "5", "6"]);
    assert!(svg.contains("width=\"210mm\""));

    let demo = dir.path().join("demo");
    let ran = eitmesh(&["demo", "--out", demo.to_str().unwrap()]);
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    let found: Vec<std::path::PathBuf> = walk(&demo);
    for name in ["truth.json", "scan.obj", "mesh.vtu", "mesh.msh", "electrodes.json", "report.json"] {
        assert!(found.iter().any(|p| p.file_name().unwrap() == name), "demo wrote no {name}: {found:?}");
    }
    let json = found.iter().find(|p| p.file_name().unwrap() == "electrodes.json").unwrap();
    assert_eq!(eitmesh::io::electrodes_json::read_electrodes(json).unwrap().electrodes.len(), 32);
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            found.extend(walk(&p));
        } else {
            found.push(p);
        }
    }
    found
}

/// A folder used again holds one run's files only: a run that fails after detection leaves
/// its overlay.png and electrodes.json and none of the earlier run's mesh files, one with
/// an --h far too fine fails before detection and leaves nothing; a run stopped by SIGTERM
/// exits 143 and leaves no temporary file.
#[test]
fn a_reused_folder_never_mixes_two_runs_and_a_stopped_run_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let ph = eitmesh::phantom::generate(&eitmesh::phantom::Params { texture_size: 512, ..Default::default() }).unwrap();
    eitmesh::phantom::write(&ph, dir.path(), eitmesh::io::texture::ImageFormat::Png, false).unwrap();
    let (scan, out) = (dir.path().join("scan.obj"), dir.path().join("out"));
    let listing = || {
        let mut names: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    };
    let ran = eitmesh(&["run", scan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-forward-check"]);
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    assert_eq!(listing().len(), 14, "{:?}", listing());
    // 32 markers where 40 are expected: the run fails after detection.
    let ran = eitmesh(&["run", scan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--expect", "40"]);
    assert_eq!(ran.status.code(), Some(1), "{}", String::from_utf8_lossy(&ran.stderr));
    assert_eq!(listing(), ["electrodes.json", "overlay.png"], "only the failed run's own files");
    // A given h far too fine fails before detection, and leaves nothing.
    let ran = eitmesh(&["run", scan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--h", "0.0001"]);
    assert_eq!(ran.status.code(), Some(1), "{}", String::from_utf8_lossy(&ran.stderr));
    let stderr = String::from_utf8_lossy(&ran.stderr);
    assert!(stderr.contains("give a larger --h") && !stderr.contains("detect markers"), "{stderr}");
    assert!(listing().is_empty(), "{:?}", listing());

    let child = std::process::Command::new(common::BIN)
        .args(["run", scan.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(2500));
    // SAFETY: kill sends a signal to the child's process ID; it touches no memory.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let stopped = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&stopped.stderr);
    assert_eq!(stopped.status.code(), Some(143), "{stderr}");
    assert!(stderr.contains("stopped by signal 15"), "{stderr}");
    assert!(listing().iter().all(|n| !n.ends_with(".tmp")), "{:?}", listing());
}

/// Text in a .stl and binary bytes in a .obj are named as such, not as a truncated STL of a
/// billion triangles or an I/O error.
#[test]
fn text_in_an_stl_and_bytes_in_an_obj_are_named_for_what_they_are() {
    let words = b"hello, this is not an stl file at all: just some words, enough of them to pass eighty-four bytes.\n";
    expect("words.stl", words, &["text that is not an STL", "starts with 'solid'"]);
    expect("bytes.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\x00\x01\xff\xfe", &["byte 34", "bytes that are not text: an OBJ file is text"]);
}
