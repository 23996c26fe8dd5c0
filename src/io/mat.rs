//! `fwd_model.mat`: an [`EitModel`] as an EIDORS forward model (MATLAB level-5 MAT file,
//! which MATLAB and Octave `load`), in SI units: the struct `gmsh_mk_fwd_model` would build
//! from mesh.msh, with each electrode's boundary faces given (EIDORS then takes exactly
//! them) and the fields `fwd_solve` asks for set; beside it `electrode_ids` (the marker ID
//! of each electrode), `units` and `eitmesh`.

use std::path::Path;

use matrw::{CellArray, MatFile, MatVariable, MatlabType, NumericArray, Structure, StructureArray};

use crate::io::error::{At, IoError};
use crate::mesh::EitModel;

fn matrix(rows: usize, cols: usize, column_major: Vec<f64>) -> MatVariable {
    MatVariable::NumericArray(NumericArray::new(vec![rows, cols], MatlabType::F64(column_major), None).expect("dimensions match the values"))
}

fn scalar(x: f64) -> MatVariable {
    matrix(1, 1, vec![x])
}

fn text(s: &str) -> MatVariable {
    MatVariable::NumericArray(NumericArray::new(vec![1, s.chars().count()], MatlabType::from(s), None).expect("a row of characters"))
}

/// Index rows (0-based) as a 1-based rows × K matrix.
fn indices<const K: usize>(rows: &[[u32; K]]) -> MatVariable {
    let data = (0..K).flat_map(|k| rows.iter().map(move |r| (r[k] + 1) as f64)).collect();
    matrix(rows.len(), K, data)
}

fn structure(fields: Vec<(&str, MatVariable)>) -> MatVariable {
    MatVariable::Structure(Structure::new(fields.into_iter().map(|(k, v)| (k.to_string(), v)).collect()))
}

fn variables(model: &EitModel, name: &str, about: &str, mesh_units: &str) -> MatFile {
    let nodes = (0..3).flat_map(|k| model.nodes.iter().map(move |p| p[k])).collect();
    let numbers: Vec<f64> = model.boundary_electrode.iter().map(|&k| crate::io::msh::physical_surface(k) as f64).collect();
    let names = ["nodes", "z_contact", "faces"].map(String::from).to_vec();
    let mut values = Vec::new();
    for tris in model.electrode_faces() {
        let mut on: Vec<u32> = tris.iter().flatten().copied().collect();
        on.sort_unstable();
        on.dedup();
        values.push(matrix(on.len(), 1, on.iter().map(|&i| (i + 1) as f64).collect()));
        values.push(scalar(model.z_contact));
        values.push(indices(&tris));
    }
    let electrode = StructureArray::new(vec![1, model.electrode_ids.len()], names, values).expect("three fields per electrode");
    let all: Vec<f64> = (1..=model.tets.len()).map(|i| i as f64).collect();
    let mat_idx = CellArray::new(vec![1, 1], vec![matrix(model.tets.len(), 1, all)]).expect("one cell");
    let fwd_model = structure(vec![
        ("type", text("fwd_model")),
        ("name", text(name)),
        ("nodes", matrix(model.nodes.len(), 3, nodes)),
        ("elems", indices(&model.tets)),
        ("boundary", indices(&model.boundary)),
        ("boundary_numbers", matrix(numbers.len(), 1, numbers)),
        ("gnd_node", scalar((model.ground + 1) as f64)),
        ("electrode", MatVariable::StructureArray(electrode)),
        ("mat_idx", MatVariable::CellArray(mat_idx)),
        ("normalize_measurements", scalar(0.0)),
        ("solve", text("eidors_default")),
        ("jacobian", text("eidors_default")),
        ("system_mat", text("eidors_default")),
    ]);
    let mut mat = MatFile::new();
    mat.insert("fwd_model", fwd_model);
    mat.insert("electrode_ids", matrix(1, model.electrode_ids.len(), model.electrode_ids.iter().map(|&id| id as f64).collect()));
    mat.insert("units", text("m"));
    mat.insert("eitmesh", text(about));
    mat.insert("mesh_files_units", text(mesh_units));
    mat
}

/// Writes fwd_model.mat (compressed), all at once or not at all: to a temporary file that is
/// read back (the MAT crate does not report write errors) before it takes `path`'s name.
/// `about` says how the mesh was made (version, h, seed); `mesh_units` are mesh.vtu's.
pub fn write_fwd_model(path: &Path, model: &EitModel, name: &str, about: &str, mesh_units: &str) -> Result<(), IoError> {
    let tmp = crate::io::atomic::temp_path(path);
    let fail = |msg: String| {
        let _ = std::fs::remove_file(&tmp);
        IoError::Write { path: path.into(), source: std::io::Error::other(msg) }
    };
    let tmp_str = tmp.to_str().ok_or_else(|| fail("the path is not UTF-8".into()))?;
    matrw::save_matfile_v7(tmp_str, variables(model, name, about, mesh_units), true).map_err(|e| fail(e.to_string()))?;
    // The header's free text carries the time of writing; ours does not, so the same mesh
    // gives the same bytes.
    let text = format!("MATLAB 5.0 MAT-file, Platform: GLNXA64, Created by: eitmesh {}", env!("CARGO_PKG_VERSION"));
    {
        use std::io::{Seek, Write};
        let mut f = std::fs::OpenOptions::new().write(true).open(&tmp).map_err(|e| fail(e.to_string()))?;
        f.seek(std::io::SeekFrom::Start(0)).and_then(|_| f.write_all(format!("{text:<116}").as_bytes())).map_err(|e| fail(e.to_string()))?;
    }
    let back = matrw::load_matfile(tmp_str).map_err(|e| fail(format!("the file written does not read back: {e}")))?;
    let rows = back["fwd_model"]["elems"].dim();
    if rows != [model.tets.len(), 4] {
        return Err(fail(format!("the file written reads back with elems {rows:?}, not {} × 4", model.tets.len())));
    }
    std::fs::rename(&tmp, path).map_err(|e| fail(e.to_string()))
}

/// Reads a fwd_model.mat as [`write_fwd_model`] writes it (electrodes given by their faces),
/// and the units of the mesh files beside it (`mesh_files_units`; mm if absent).
pub fn read_fwd_model(path: &Path) -> Result<(EitModel, crate::mesh::Units), IoError> {
    let bad = |msg: String| IoError::malformed(path, At::Whole, msg);
    let path_str = path.to_str().ok_or_else(|| bad("the path is not UTF-8".into()))?;
    if !path.is_file() {
        return Err(IoError::Open { path: path.into(), source: std::io::Error::from(std::io::ErrorKind::NotFound) });
    }
    let mat = matrw::load_matfile(path_str).map_err(|e| bad(format!("not a readable MAT file: {e}")))?;
    let m = &mat["fwd_model"];
    let table = |v: &MatVariable, what: &str, cols: usize| -> Result<Vec<Vec<f64>>, IoError> {
        let dim = v.dim();
        let data =
            v.to_vec::<f64>().filter(|_| dim.len() == 2 && dim[1] == cols).ok_or_else(|| bad(format!("{what} is not an n × {cols} matrix of doubles")))?;
        let rows = dim[0];
        Ok((0..rows).map(|r| (0..cols).map(|c| data[c * rows + r]).collect()).collect())
    };
    let index_rows = |v: &MatVariable, what: &str, cols: usize, n: usize| -> Result<Vec<Vec<u32>>, IoError> {
        table(v, what, cols)?
            .into_iter()
            .map(|r| {
                r.iter()
                    .map(|&x| {
                        if x >= 1.0 && x <= n as f64 && x.fract() == 0.0 {
                            Ok(x as u32 - 1)
                        } else {
                            Err(bad(format!("{what} holds {x}, not a node number 1..{n}")))
                        }
                    })
                    .collect()
            })
            .collect()
    };
    let nodes: Vec<[f64; 3]> = table(&m["nodes"], "fwd_model.nodes", 3)?.into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let n = nodes.len();
    let tets: Vec<[u32; 4]> = index_rows(&m["elems"], "fwd_model.elems", 4, n)?.into_iter().map(|r| [r[0], r[1], r[2], r[3]]).collect();
    let boundary: Vec<[u32; 3]> = index_rows(&m["boundary"], "fwd_model.boundary", 3, n)?.into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    let count = m["electrode"].dim().iter().product::<usize>();
    if count == 0 {
        return Err(bad("fwd_model.electrode is missing or empty".into()));
    }
    let mut index: std::collections::HashMap<[u32; 3], usize> = std::collections::HashMap::new();
    for (k, f) in boundary.iter().enumerate() {
        let mut key = *f;
        key.sort_unstable();
        index.insert(key, k);
    }
    let mut boundary_electrode = vec![0u32; boundary.len()];
    let mut z_contact = None;
    for e in 0..count {
        let el = &m["electrode"][e];
        let what = format!("fwd_model.electrode({})", e + 1);
        for f in index_rows(&el["faces"], &format!("{what}.faces"), 3, n)? {
            let mut key = [f[0], f[1], f[2]];
            key.sort_unstable();
            let k = *index
                .get(&key)
                .ok_or_else(|| bad(format!("{what}.faces holds {:?}, not a face of fwd_model.boundary", f.iter().map(|i| i + 1).collect::<Vec<_>>())))?;
            boundary_electrode[k] = e as u32 + 1;
        }
        z_contact = z_contact.or(el["z_contact"].to_scalar::<f64>());
    }
    let ids = mat["electrode_ids"].to_vec::<f64>().unwrap_or_else(|| (1..=count).map(|k| k as f64).collect());
    let ground =
        m["gnd_node"].to_scalar::<f64>().filter(|g| *g >= 1.0 && *g <= n as f64).ok_or_else(|| bad("fwd_model.gnd_node is not a node number".into()))?;
    let mut model = EitModel {
        nodes,
        tets,
        boundary,
        boundary_electrode,
        electrode_ids: ids.iter().map(|&x| x as u32).collect(),
        electrode_centres: Vec::new(),
        ground: ground as u32 - 1,
        z_contact: z_contact.ok_or_else(|| bad("fwd_model.electrode has no z_contact".into()))?,
    };
    if model.electrode_ids.len() != count {
        return Err(bad(format!("electrode_ids has {} entries for {count} electrodes", model.electrode_ids.len())));
    }
    // Each electrode's centre: the area-weighted centroid of its faces.
    model.electrode_centres = model
        .electrode_faces()
        .iter()
        .map(|faces| {
            let (mut c, mut total) = ([0.0; 3], 0.0);
            for &f in faces {
                let a = crate::geometry::measures::triangle_area(&model.nodes, f);
                let g = crate::geometry::measures::triangle_centroid(&model.nodes, f);
                (0..3).for_each(|k| c[k] += a * g[k]);
                total += a;
            }
            c.map(|x| x / total.max(f64::MIN_POSITIVE))
        })
        .collect();
    let units = match mat["mesh_files_units"].to_vec::<char>().map(|c| c.into_iter().collect::<String>()).as_deref() {
        Some("m") => crate::mesh::Units::M,
        _ => crate::mesh::Units::Mm,
    };
    Ok((model, units))
}
