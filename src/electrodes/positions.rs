//! Electrodes from a file of centres (`x,y,z` per line, optionally a fourth column `id`),
//! snapped to the surface: the nearest surface point, the surface normal there (outward),
//! the radius from the electrode diameter.

use std::path::Path;

use crate::geometry::closest_point::closest_point;
use crate::geometry::orient::signed_volume;
use crate::io::{At, IoError};
use crate::mesh::Electrode;
use crate::mesh::SurfaceMesh;

/// Reads `path` and snaps each centre to `mesh`. IDs are the fourth column or 1, 2, ...
pub fn from_positions(mesh: &SurfaceMesh, path: &Path, diameter: f64) -> Result<Vec<Electrode>, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Open { path: path.into(), source })?;
    // A spreadsheet's byte-order mark would make the first row unreadable.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut rows: Vec<([f64; 3], Option<u32>, usize)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let words: Vec<&str> = line.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|w| !w.is_empty()).collect();
        let nums: Option<Vec<f64>> = words.iter().map(|w| w.parse::<f64>().ok().filter(|x| x.is_finite())).collect();
        match nums {
            Some(n) if n.len() == 3 || n.len() == 4 => {
                let id = if n.len() == 4 {
                    if n[3] < 1.0 || n[3].fract() != 0.0 {
                        return Err(IoError::malformed(path, At::Line(i + 1), format!("id '{}' is not a positive whole number", words[3])));
                    }
                    Some(n[3] as u32)
                } else {
                    None
                };
                rows.push(([n[0], n[1], n[2]], id, i + 1));
            }
            // A header line (words, no numbers) is allowed before the first row.
            None if rows.is_empty() && i == 0 && words.iter().all(|w| w.parse::<f64>().is_err()) => {}
            _ => return Err(IoError::malformed(path, At::Line(i + 1), format!("expected 'x,y,z' or 'x,y,z,id', found '{line}'"))),
        }
    }
    if rows.is_empty() {
        return Err(IoError::malformed(path, At::Whole, "no electrode positions"));
    }
    // Outward: the triangles' own orientation if the surface encloses a positive volume.
    let flip = if signed_volume(&mesh.v, &mesh.f) < 0.0 { -1.0 } else { 1.0 };
    let r = diameter / 2.0;
    let extent = mesh.bounding_box().map_or(0.0, |(lo, hi)| crate::geometry::vec3::norm(crate::geometry::vec3::sub(hi, lo)));
    let mut out = Vec::with_capacity(rows.len());
    for (k, &(p, id, line)) in rows.iter().enumerate() {
        let (q, _) = closest_point(p, &mesh.v, &mesh.f, 0..mesh.f.len()).ok_or_else(|| IoError::malformed(path, At::Whole, "the surface has no triangles"))?;
        // A centre is moved onto the surface only from near it: one far off is another
        // surface's, or in other units, and would be put somewhere silently.
        let d = crate::geometry::vec3::norm(crate::geometry::vec3::sub(q, p));
        let limit = crate::electrodes::given::off_surface_limit(r, extent);
        if !(d <= limit) {
            return Err(IoError::malformed(
                path,
                At::Line(line),
                format!("the centre ({}, {}, {}) is {d:.3} from the surface, more than {limit:.1}{}", p[0], p[1], p[2], units_hint(&rows, extent)),
            ));
        }
        let mut n = [0.0; 3];
        for t in &mesh.f {
            let [a, b, c] = t.map(|i| mesh.v[i as usize]);
            let centroid = [0, 1, 2].map(|j| (a[j] + b[j] + c[j]) / 3.0);
            if (0..3).map(|j| (centroid[j] - q[j]).powi(2)).sum::<f64>() <= r * r {
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let tn = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
                for j in 0..3 {
                    n[j] += flip * tn[j];
                }
            }
        }
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let normal = if len > 0.0 { n.map(|x| x / len) } else { [0.0, 0.0, 1.0] };
        out.push(Electrode { id: id.unwrap_or(k as u32 + 1), code: String::new(), centre: q, normal, radius: r, confidence: 1.0 });
    }
    let mut ids: Vec<u32> = out.iter().map(|e| e.id).collect();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        return Err(IoError::malformed(path, At::Whole, format!("id {} is given twice", w[0])));
    }
    Ok(out)
}

/// What the size of the positions, beside the surface's, says of their units.
fn units_hint(rows: &[([f64; 3], Option<u32>, usize)], extent: f64) -> String {
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for (p, _, _) in rows {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let spread = crate::geometry::vec3::norm(crate::geometry::vec3::sub(hi, lo));
    let ratio = extent / spread;
    if rows.len() > 1 && ratio > 300.0 {
        format!(": the positions span {spread:.3} and the surface {extent:.1}, about {:.0}× more: are the positions in metres and the surface in mm? (scale them by 1000)", ratio)
    } else if rows.len() > 1 && ratio < 1.0 / 300.0 {
        format!(
            ": the positions span {spread:.1} and the surface {extent:.3}, about {:.0}× less: are the positions in mm and the surface in metres?",
            1.0 / ratio
        )
    } else {
        ": are these positions for this surface, and in its units (mm)?".to_string()
    }
}
