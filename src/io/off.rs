//! OFF (Object File Format): `OFF`, counts, vertices, then one face a line as
//! `n i1 .. in` (polygons are fan-triangulated; colour values after the indices are ignored).

use std::path::Path;

use crate::io::error::{At, IoError};
use crate::mesh::SurfaceMesh;

/// Reads an OFF surface.
pub fn read_off(path: &Path) -> Result<SurfaceMesh, IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open { path: path.into(), source })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        IoError::malformed(path, At::Byte(e.utf8_error().valid_up_to() as u64), "bytes that are not text: an OFF file is text (is this another format?)")
    })?;
    let lines: Vec<(usize, Vec<&str>)> = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").split_ascii_whitespace().collect::<Vec<_>>()))
        .filter(|(_, w)| !w.is_empty())
        .collect();
    let bad = |l: usize, msg: String| IoError::malformed(path, At::Line(l), msg);
    let last = lines.last().map_or(1, |l| l.0);
    let mut rows = lines.iter();
    let mut row = |what: &str| rows.next().ok_or_else(|| bad(last, format!("file ends while reading {what} (truncated)")));

    let (l, head) = row("the header")?;
    if head[0] != "OFF" {
        return Err(bad(*l, format!("expected 'OFF', found '{}'", head[0])));
    }
    // Counts may follow `OFF` on the same line or stand on the next.
    let (l, counts) = if head.len() >= 3 {
        (l, &head[1..])
    } else {
        let (l, c) = row("the counts")?;
        (l, &c[..])
    };
    let count = |k: usize, what: &str| -> Result<usize, IoError> {
        counts.get(k).and_then(|w| w.parse().ok()).ok_or_else(|| bad(*l, format!("expected the {what} count")))
    };
    let (nv, nf) = (count(0, "vertex")?, count(1, "face")?);
    // A line a vertex or face: counts beyond the lines left are refused before anything is
    // made for them.
    let left = lines.len() - if head.len() >= 3 { 1 } else { 2 };
    if nv.saturating_add(nf) > left {
        return Err(bad(*l, format!("the header promises {nv} vertices and {nf} faces, but only {left} lines follow (truncated, or a wrong count)")));
    }

    let mut v = Vec::with_capacity(nv);
    for i in 0..nv {
        let (l, w) = row(&format!("vertex {i}"))?;
        if w.len() < 3 {
            return Err(bad(*l, format!("vertex {i} needs 3 coordinates, found {}", w.len())));
        }
        let mut p = [0.0; 3];
        for (c, s) in p.iter_mut().zip(w) {
            *c = s.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| bad(*l, format!("vertex {i}: expected a finite number, found '{s}'")))?;
        }
        v.push(p);
    }
    let mut f = Vec::with_capacity(nf);
    for i in 0..nf {
        let (l, w) = row(&format!("face {i}"))?;
        let n: usize = w[0].parse().map_err(|_| bad(*l, format!("face {i}: expected a corner count, found '{}'", w[0])))?;
        if n < 3 || n > w.len() - 1 {
            return Err(bad(*l, format!("face {i}: {n} corners announced, {} indices given (at least 3 needed)", w.len() - 1)));
        }
        let mut poly = Vec::with_capacity(n);
        for s in &w[1..=n] {
            let idx: usize = s.parse().map_err(|_| bad(*l, format!("face {i}: expected a vertex index, found '{s}'")))?;
            if idx >= nv {
                return Err(bad(*l, format!("face {i} refers to vertex {idx}, but there are {nv} vertices")));
            }
            poly.push(idx as u32);
        }
        for k in 1..n - 1 {
            f.push([poly[0], poly[k], poly[k + 1]]);
        }
    }
    if f.is_empty() {
        return Err(IoError::malformed(path, At::Whole, "no faces"));
    }
    Ok(SurfaceMesh::new(v, f))
}
