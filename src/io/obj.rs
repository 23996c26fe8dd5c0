//! Wavefront OBJ: `v` (with optional `r g b` after the coordinates), `vt`, `vn` (ignored),
//! `f` with polygons fan-triangulated, `mtllib` + `map_Kd` for the texture.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::io::atomic::write_atomic;
use crate::io::error::{At, IoError};
use crate::io::texture::read_texture;
use crate::mesh::SurfaceMesh;

/// Reads an OBJ file. Its texture is the `map_Kd` of the material library it names, or
/// `texture` when given (for OBJ files without `mtllib`, which is common).
pub fn read_obj(path: &Path, texture: Option<&Path>) -> Result<SurfaceMesh, IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.into(), source })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        IoError::malformed(path, At::Byte(e.utf8_error().valid_up_to() as u64), "bytes that are not text: an OBJ file is text (is this another format?)")
    })?;
    let bad = |line: usize, msg: String| IoError::malformed(path, At::Line(line), msg);

    let mut v: Vec<[f64; 3]> = Vec::new();
    let mut colour: Vec<[u8; 3]> = Vec::new();
    let mut vt: Vec<[f64; 2]> = Vec::new();
    // Faces as corner lists of (vertex, optional texture vertex), resolved after parsing.
    let mut f: Vec<[u32; 3]> = Vec::new();
    let mut ft: Vec<[u32; 3]> = Vec::new();
    let mut faces_without_vt = 0usize;
    let mut mtllib: Option<(usize, String)> = None;

    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut words = line.split_ascii_whitespace();
        let Some(key) = words.next() else { continue };
        match key {
            "v" => {
                let nums = parse_numbers(words, line_no, &bad)?;
                if nums.len() != 3 && nums.len() != 4 && nums.len() != 6 && nums.len() != 7 {
                    return Err(bad(line_no, format!("a vertex needs 3 coordinates (optionally w or r g b), found {} numbers", nums.len())));
                }
                v.push([nums[0], nums[1], nums[2]]);
                if nums.len() >= 6 {
                    let c = &nums[nums.len() - 3..];
                    colour.push(std::array::from_fn(|k| unit_to_byte(c[k])));
                }
            }
            "vt" => {
                let nums = parse_numbers(words, line_no, &bad)?;
                if nums.len() < 2 || nums.len() > 3 {
                    return Err(bad(line_no, format!("a texture vertex needs 2 numbers, found {}", nums.len())));
                }
                vt.push([nums[0], nums[1]]);
            }
            "f" => {
                let mut corners: Vec<(u32, Option<u32>)> = Vec::with_capacity(4);
                for word in words {
                    let mut parts = word.split('/');
                    let vi = resolve_index(parts.next().unwrap_or(""), v.len(), line_no, "vertex", &bad)?;
                    let ti = match parts.next() {
                        Some(s) if !s.is_empty() => Some(resolve_index(s, vt.len(), line_no, "texture vertex", &bad)?),
                        _ => None,
                    };
                    corners.push((vi, ti));
                }
                if corners.len() < 3 {
                    return Err(bad(line_no, format!("a face needs at least 3 corners, found {}", corners.len())));
                }
                let has_vt = corners.iter().all(|c| c.1.is_some());
                if !has_vt {
                    faces_without_vt += 1;
                }
                for k in 1..corners.len() - 1 {
                    let tri = [corners[0], corners[k], corners[k + 1]];
                    f.push(tri.map(|c| c.0));
                    ft.push(tri.map(|c| c.1.unwrap_or(0)));
                }
            }
            "mtllib" => {
                let name = line["mtllib".len()..].trim().to_string();
                mtllib.get_or_insert((line_no, name));
            }
            _ => {}
        }
    }
    if v.is_empty() || f.is_empty() {
        return Err(IoError::malformed(path, At::Whole, format!("no surface: {} vertices and {} faces (expected both)", v.len(), f.len())));
    }
    if !colour.is_empty() && colour.len() != v.len() {
        return Err(IoError::malformed(path, At::Whole, format!("{} of {} vertices have a colour (expected all or none)", colour.len(), v.len())));
    }

    let mut mesh = SurfaceMesh::new(v, f);
    if !colour.is_empty() {
        mesh.colour = Some(colour);
    }
    if !vt.is_empty() && faces_without_vt == 0 {
        mesh.uv = Some(ft.iter().map(|t| t.map(|i| vt[i as usize])).collect());
    } else if !vt.is_empty() {
        log::warn!("{}: {faces_without_vt} faces have no texture coordinates; texture ignored", path.display());
    }

    let texture_path = match (texture, &mtllib) {
        (Some(t), _) => Some(t.to_path_buf()),
        (None, Some((line_no, name))) => map_kd(path, *line_no, name)?,
        (None, None) => None,
    };
    if let Some(tp) = texture_path {
        if mesh.uv.is_none() {
            log::warn!("{}: a texture is given but the faces have no texture coordinates", path.display());
        } else {
            mesh.texture = Some(read_texture(&tp)?);
        }
    }
    Ok(mesh)
}

fn parse_numbers<'a>(words: impl Iterator<Item = &'a str>, line_no: usize, bad: &impl Fn(usize, String) -> IoError) -> Result<Vec<f64>, IoError> {
    words
        .map(|w| match w.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(bad(line_no, format!("'{w}' is not a finite number"))),
            Err(_) => Err(bad(line_no, format!("expected a number, found '{w}'"))),
        })
        .collect()
}

/// OBJ indices are 1-based; negative ones count back from the last element so far.
fn resolve_index(s: &str, count: usize, line_no: usize, what: &str, bad: &impl Fn(usize, String) -> IoError) -> Result<u32, IoError> {
    let i: i64 = s.parse().map_err(|_| bad(line_no, format!("expected a {what} index, found '{s}'")))?;
    let idx = if i > 0 { i - 1 } else { count as i64 + i };
    if i == 0 || idx < 0 || idx >= count as i64 {
        return Err(bad(line_no, format!("{what} index {i} is out of range (1..={count} defined so far)")));
    }
    Ok(idx as u32)
}

fn unit_to_byte(x: f64) -> u8 {
    // OBJ vertex colours are 0..1 by convention; accept 0..255 too.
    let scaled = if x > 1.0 { x } else { x * 255.0 };
    scaled.round().clamp(0.0, 255.0) as u8
}

/// The texture image named by the first `map_Kd` in the material library.
fn map_kd(obj: &Path, line_no: usize, name: &str) -> Result<Option<PathBuf>, IoError> {
    let dir = obj.parent().unwrap_or(Path::new("."));
    let mtl = dir.join(name);
    let text = std::fs::read_to_string(&mtl)
        .map_err(|e| IoError::malformed(obj, At::Line(line_no), format!("material library {} cannot be read: {e}", mtl.display())))?;
    for line in text.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix("map_Kd") {
            // Options such as `-s 1 1 1` may precede the file name, which comes last.
            let file = rest.split_ascii_whitespace().last().unwrap_or("");
            if file.is_empty() {
                return Err(IoError::malformed(&mtl, At::Whole, "map_Kd names no file"));
            }
            let tex = mtl.parent().unwrap_or(Path::new(".")).join(file);
            if !tex.exists() {
                return Err(IoError::malformed(&mtl, At::Whole, format!("texture {} does not exist", tex.display())));
            }
            return Ok(Some(tex));
        }
    }
    Ok(None)
}

/// Writes `mesh` as OBJ (+ `mtl_name` material library with `map_Kd texture_name` when the
/// mesh has UVs and a texture name is given). Texture coordinates are shared between
/// corners that have the same value.
pub fn write_obj(path: &Path, mesh: &SurfaceMesh, texture_name: Option<&str>) -> Result<(), IoError> {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scan".into());
    let mtl_name = format!("{stem}.mtl");
    let with_texture = mesh.uv.is_some() && texture_name.is_some();
    if let Some(tex) = texture_name.filter(|_| with_texture) {
        let mtl_path = path.with_file_name(&mtl_name);
        write_atomic(&mtl_path, |w| writeln!(w, "newmtl skin\nKa 1 1 1\nKd 1 1 1\nmap_Kd {tex}"))?;
    }
    write_atomic(path, |w| {
        writeln!(w, "# written by eitmesh")?;
        if with_texture {
            writeln!(w, "mtllib {mtl_name}\nusemtl skin")?;
        }
        for (i, p) in mesh.v.iter().enumerate() {
            match &mesh.colour {
                Some(c) => {
                    let c = c[i];
                    writeln!(w, "v {} {} {} {:.4} {:.4} {:.4}", p[0], p[1], p[2], c[0] as f64 / 255.0, c[1] as f64 / 255.0, c[2] as f64 / 255.0)?
                }
                None => writeln!(w, "v {} {} {}", p[0], p[1], p[2])?,
            }
        }
        match (&mesh.uv, with_texture) {
            (Some(uv), true) => {
                let (table, corner_ids) = dedup_uv(uv);
                for t in &table {
                    writeln!(w, "vt {} {}", t[0], t[1])?;
                }
                for (tri, ids) in mesh.f.iter().zip(&corner_ids) {
                    writeln!(w, "f {}/{} {}/{} {}/{}", tri[0] + 1, ids[0] + 1, tri[1] + 1, ids[1] + 1, tri[2] + 1, ids[2] + 1)?;
                }
            }
            _ => {
                for tri in &mesh.f {
                    writeln!(w, "f {} {} {}", tri[0] + 1, tri[1] + 1, tri[2] + 1)?;
                }
            }
        }
        Ok(())
    })
}

fn dedup_uv(uv: &[[[f64; 2]; 3]]) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let mut index = crate::hash::HashMap::default();
    let mut table = Vec::new();
    let ids = uv
        .iter()
        .map(|corners| {
            corners.map(|c| {
                *index.entry((c[0].to_bits(), c[1].to_bits())).or_insert_with(|| {
                    table.push(c);
                    (table.len() - 1) as u32
                })
            })
        })
        .collect();
    (table, ids)
}
