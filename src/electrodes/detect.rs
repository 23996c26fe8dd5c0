//! Electrode detection, the stages in order: frame → projection → segmentation →
//! regions (watershed) → discs on the surface → codes → IDs, with every doubt reported.

use crate::electrodes::frame::{breast_frame, Frame};
use crate::electrodes::identify::read;
use crate::electrodes::locate::{disc, unmixed_area, Disc};
use crate::electrodes::projection::{project, Projected};
use crate::electrodes::segmentation::{segment, SKIN};
use crate::electrodes::watershed::{close, regions};
use crate::mesh::{Electrode, Rejected, SurfaceMesh};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Marker diameter (scan units, mm).
    pub diameter: f64,
    /// Projection pixel size; default diameter / 50.
    pub pixel: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options { diameter: 10.0, pixel: None }
    }
}

/// Everything detection found, with the projected image and region map for the overlay.
#[derive(Debug, Clone)]
pub struct Detection {
    pub electrodes: Vec<Electrode>,
    pub rejected: Vec<Rejected>,
    pub image: Projected,
    pub labels: Vec<u32>,
    /// Per region label (index = label): the electrode ID, or 0 if rejected, or None if ignored.
    pub region_id: Vec<Option<u32>>,
    pub frame: Frame,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectError {
    #[error("the surface has no colour (neither per-vertex colours nor UVs with a texture): markers cannot be seen; give the texture with --texture, or electrode positions with --from")]
    NoColour,
    #[error("the surface is empty")]
    Empty,
}

/// Detects the markers of diameter `opts.diameter`.
pub fn detect(mesh: &SurfaceMesh, opts: &Options) -> Result<Detection, DetectError> {
    if !mesh.has_colour() {
        return Err(DetectError::NoColour);
    }
    let frame = breast_frame(mesh).ok_or(DetectError::Empty)?;
    let pixel = opts.pixel.unwrap_or(opts.diameter / 50.0);
    let image = project(mesh, &frame, pixel);
    Ok(find(mesh, frame, image, Some(opts.diameter)))
}

/// The pixel (mm) of [`detect_any_size`]'s first pass: the standard 10 mm marker's, 20
/// pixels across the smallest (4 mm) marker.
pub const ANY_SIZE_PIXEL: f64 = 0.2;

/// Detects markers of a size not given: a first pass reads every marker it can at any size,
/// their median diameter (rounded to 0.5 mm) is the markers' size, and a second pass at that
/// size detects them as [`detect`] does. Returns the detection and the diameter used, or
/// `None` for the diameter where no marker was readable (the detection then is at the
/// standard 10 mm).
pub fn detect_any_size(mesh: &SurfaceMesh) -> Result<(Detection, Option<f64>), DetectError> {
    if !mesh.has_colour() {
        return Err(DetectError::NoColour);
    }
    let frame = breast_frame(mesh).ok_or(DetectError::Empty)?;
    let image = project(mesh, &frame, ANY_SIZE_PIXEL);
    let first = find(mesh, frame.clone(), image, None);
    let mut diameters: Vec<f64> = first.electrodes.iter().map(|e| 2.0 * e.radius).collect();
    diameters.sort_by(f64::total_cmp);
    let measured = diameters.get(diameters.len() / 2).map(|d| (2.0 * d).round() / 2.0);
    let diameter = measured.unwrap_or(Options::default().diameter);
    // The first pass's projection is the second's when the size is the standard one.
    let image = if (diameter / 50.0 - ANY_SIZE_PIXEL).abs() < 1e-12 { first.image } else { project(mesh, &frame, diameter / 50.0) };
    Ok((find(mesh, frame, image, Some(diameter)), measured))
}

/// The stages after the projection. `diameter`: the markers' size, or `None` to read
/// markers of any size (no area check; sizes only bound below, by the smallest marker).
fn find(mesh: &SurfaceMesh, frame: Frame, image: Projected, diameter: Option<f64>) -> Detection {
    let pixel = image.pixel;
    // Without a size the filters are set for the smallest markers (4 mm: a 3.5 mm radius
    // keeps them, as their area is over 0.15 of its disc's).
    let r = diameter.map_or(3.5, |d| d / 2.0);
    let r_px = r / pixel;
    let seg = segment(&image, (2.0 * r_px) as usize);
    let mask: Vec<bool> = seg.class.iter().map(|&c| c < SKIN).collect();
    let mask = close(&mask, image.width, image.height, (0.06 * r_px).max(1.5) as f32);
    let mask: Vec<bool> = mask.iter().zip(&image.triangle).map(|(&m, &t)| m && t != crate::electrodes::projection::NO_TRIANGLE).collect();
    let (labels, count) = regions(&mask, image.width, image.height, (0.3 * r_px) as f32);
    let mut pixels: Vec<Vec<usize>> = vec![Vec::new(); count as usize + 1];
    for (i, &l) in labels.iter().enumerate() {
        if l > 0 {
            pixels[l as usize].push(i);
        }
    }

    let expected = std::f64::consts::PI * r * r;
    let mut found: Vec<(u32, Electrode)> = Vec::new();
    let mut rejected = Vec::new();
    let mut region_id: Vec<Option<u32>> = vec![None; count as usize + 1];
    for label in 1..=count as usize {
        let px = &pixels[label];
        // Specks far smaller than a marker are noise, not candidates.
        if (px.len() as f64) < 0.1 * std::f64::consts::PI * r_px * r_px {
            continue;
        }
        let d = disc(mesh, &image, px, frame.origin);
        if d.area < 0.15 * expected {
            continue;
        }
        region_id[label] = Some(0);
        let n = d.normal;
        let t1 = {
            let e = frame.e1;
            let s = e[0] * n[0] + e[1] * n[1] + e[2] * n[2];
            let t = [e[0] - s * n[0], e[1] - s * n[1], e[2] - s * n[2]];
            let l = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
            t.map(|x| x / l)
        };
        let t2 = [n[1] * t1[2] - n[2] * t1[1], n[2] * t1[0] - n[0] * t1[2], n[0] * t1[1] - n[1] * t1[0]];
        // Polar coordinates of a pixel's point in the disc's tangent plane.
        let polar = |i: usize| {
            let p = image.point[i].map(f64::from);
            let v = [p[0] - d.centre[0], p[1] - d.centre[1], p[2] - d.centre[2]];
            let (x, y) = (v[0] * t1[0] + v[1] * t1[1] + v[2] * t1[2], v[0] * t2[0] + v[1] * t2[1] + v[2] * t2[2]);
            (x.hypot(y), y.atan2(x))
        };
        let samples: Vec<(f64, u8)> = px
            .iter()
            .filter_map(|&i| {
                let (rho, angle) = polar(i);
                (rho > 0.2 * d.radius && rho < 0.85 * d.radius).then(|| (angle, seg.class[i]))
            })
            .collect();
        let reading = read(&samples);
        // One colour all over is a nipple, a mole, a shadow or a highlight: not a marker.
        if reading.dominant_share > 0.8 {
            region_id[label] = None;
            log::debug!("ignored a uniform {} region of {:.0} mm² at {:?}", reading.letters(), d.area, d.centre);
            continue;
        }
        let reach = if diameter.is_some() { r } else { d.radius };
        let sector_of = |i: usize| {
            let (rho, angle) = polar(i);
            (rho < 1.3 * reach).then(|| (((angle - reading.start).rem_euclid(std::f64::consts::TAU) / std::f64::consts::FRAC_PI_2) as usize).min(3))
        };
        let area = unmixed_area(&image, px, &seg.linear, &seg.local_skin, sector_of, 3, d.normal);
        let d = Disc { area, radius: (area / std::f64::consts::PI).sqrt(), ..d };
        let reject = |reason: String| Rejected { centre: d.centre, colours_read: reading.letters(), reason };
        if d.cut {
            rejected.push(reject("the marker is cut by a hole or by the edge of the scan".into()));
        } else if diameter.is_some() && !(0.6..=1.5).contains(&(d.area / expected)) {
            rejected.push(reject(format!("area {:.1} mm² does not fit a {:.1} mm marker ({:.1} mm²)", d.area, 2.0 * r, expected)));
        } else if reading.purity < 0.6 {
            rejected.push(reject(format!("sectors unreadable ({:.0} % of pixels agree)", 100.0 * reading.purity)));
        } else {
            match reading.id {
                Some(id) => {
                    region_id[label] = Some(id);
                    let e = Electrode { id, code: reading.letters(), centre: d.centre, normal: d.normal, radius: d.radius, confidence: reading.purity };
                    found.push((label as u32, e));
                }
                None => rejected.push(reject(format!("code {} is not in the marker table", reading.letters()))),
            }
        }
    }
    // Two markers with one ID: neither can be trusted.
    let mut electrodes = Vec::new();
    for (label, e) in &found {
        let same: Vec<&Electrode> = found.iter().filter(|(_, o)| o.id == e.id).map(|(_, o)| o).collect();
        if same.len() > 1 {
            region_id[*label as usize] = Some(0);
            rejected.push(Rejected { centre: e.centre, colours_read: e.code.clone(), reason: format!("ID {} is read on {} markers", e.id, same.len()) });
        } else {
            electrodes.push(e.clone());
        }
    }
    electrodes.sort_by_key(|e| e.id);
    Detection { electrodes, rejected, image, labels, region_id, frame }
}
