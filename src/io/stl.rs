//! STL, ASCII and binary. A binary file may start with `solid` too (many exporters write
//! that header), so the size decides: binary if it is exactly 84 + 50·n bytes.
//! Identical vertex positions are merged.

use crate::hash::HashMap;
use std::path::Path;

use crate::io::error::{At, IoError};
use crate::mesh::SurfaceMesh;

/// Reads an STL surface (ASCII or binary), merging repeated vertices.
pub fn read_stl(path: &Path) -> Result<SurfaceMesh, IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.into(), source })?;
    let soup = if is_binary(&bytes) { read_binary(path, &bytes)? } else { read_ascii(path, &bytes)? };
    if soup.is_empty() {
        return Err(IoError::malformed(path, At::Whole, "no triangles"));
    }
    Ok(merge(&soup))
}

fn is_binary(bytes: &[u8]) -> bool {
    if bytes.len() < 84 {
        return false;
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    84 + 50 * n == bytes.len() as u64 || !bytes.starts_with(b"solid")
}

fn read_binary(path: &Path, bytes: &[u8]) -> Result<Vec<[[f64; 3]; 3]>, IoError> {
    if bytes.len() < 84 {
        return Err(IoError::malformed(path, At::Byte(bytes.len() as u64), "binary STL shorter than its 84-byte header"));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    let expected = 84 + 50 * n as u64;
    let text = bytes.iter().all(|&b| matches!(b, b'\n' | b'\r' | b'\t' | 0x20..=0x7e));
    if text && (bytes.len() as u64) != expected {
        return Err(IoError::malformed(path, At::Whole, "text that is not an STL: an ASCII STL starts with 'solid' (is this another format?)"));
    }
    if (bytes.len() as u64) < expected {
        return Err(IoError::malformed(
            path,
            At::Byte(bytes.len() as u64),
            format!("truncated: the header announces {n} triangles ({expected} bytes), the file has {} bytes", bytes.len()),
        ));
    }
    let mut soup = Vec::with_capacity(n);
    for t in 0..n {
        let base = 84 + 50 * t + 12; // skip the normal
        let mut tri = [[0.0; 3]; 3];
        for (k, corner) in tri.iter_mut().enumerate() {
            for (c, x) in corner.iter_mut().enumerate() {
                let o = base + 12 * k + 4 * c;
                *x = f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
                if !x.is_finite() {
                    return Err(IoError::malformed(path, At::Byte(o as u64), format!("triangle {t}: coordinate is not finite")));
                }
            }
        }
        soup.push(tri);
    }
    Ok(soup)
}

fn read_ascii(path: &Path, bytes: &[u8]) -> Result<Vec<[[f64; 3]; 3]>, IoError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        IoError::malformed(path, At::Byte(e.valid_up_to() as u64), "neither a binary STL (size does not match its triangle count) nor ASCII text")
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err(IoError::malformed(path, At::Line(1), "ASCII STL must start with 'solid'"));
    }
    let mut soup = Vec::new();
    let mut corners: Vec<[f64; 3]> = Vec::with_capacity(3);
    let mut in_facet = false;
    let mut last_line = 0;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        last_line = line_no;
        let mut w = line.split_ascii_whitespace();
        match w.next() {
            Some("facet") => {
                in_facet = true;
                corners.clear();
            }
            Some("vertex") => {
                let nums: Vec<&str> = w.collect();
                if nums.len() != 3 {
                    return Err(IoError::malformed(path, At::Line(line_no), format!("a vertex needs 3 coordinates, found {}", nums.len())));
                }
                let mut p = [0.0; 3];
                for (k, s) in nums.iter().enumerate() {
                    p[k] = s
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| IoError::malformed(path, At::Line(line_no), format!("expected a finite number, found '{s}'")))?;
                }
                corners.push(p);
            }
            Some("endfacet") => {
                if corners.len() != 3 {
                    return Err(IoError::malformed(path, At::Line(line_no), format!("a facet needs 3 vertices, found {}", corners.len())));
                }
                soup.push([corners[0], corners[1], corners[2]]);
                in_facet = false;
            }
            _ => {}
        }
    }
    if in_facet {
        return Err(IoError::malformed(path, At::Line(last_line), "file ends inside a facet (truncated)"));
    }
    Ok(soup)
}

fn merge(soup: &[[[f64; 3]; 3]]) -> SurfaceMesh {
    let mut index: HashMap<[u64; 3], u32> = crate::hash::map_with_capacity(soup.len());
    let mut v = Vec::new();
    let mut f = Vec::with_capacity(soup.len());
    for tri in soup {
        f.push(tri.map(|p| {
            *index.entry(p.map(|c| (c + 0.0).to_bits())).or_insert_with(|| {
                v.push(p);
                (v.len() - 1) as u32
            })
        }));
    }
    SurfaceMesh::new(v, f)
}
