//! Electrode detection, the stages in order: frame → projection → segmentation →
//! regions (watershed) → discs on the surface → codes → IDs, with every doubt reported.

use crate::electrodes::frame::{breast_frame, Frame};
use crate::electrodes::identify::read;
use crate::electrodes::local_chart::{local_chart, TriangleGrid};
use crate::electrodes::locate::{disc, unmixed_area, Disc};
use crate::electrodes::projection::{project, Projected};
use crate::electrodes::segmentation::{segment, SKIN};
use crate::electrodes::watershed::{close, regions};
use crate::geometry::vec3::P3;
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
    #[error("finding markers of {diameter} mm would take an image of {side:.0}×{side:.0} pixels (about {} GiB), more than {limit}; the scan is {extent:.4} units across: if it is not in mm, scale it to mm (lengths are kept in the file's units), else give the markers' --diameter", crate::memory::gib_text(*gib))]
    TooLarge { diameter: f64, side: f64, gib: f64, limit: String, extent: f64 },
}

/// Bytes per pixel of the projected image and what detection makes of it (colour,
/// triangle, 3D point, depth, the segmentation's labels): the peak of `electrodes` on
/// phantom seed 1 at --diameter 2 over that at 10 (2.63 GB more for 23.4M more pixels,
/// 115 bytes each), rounded up.
const DETECT_BYTES_PER_PIXEL: f64 = 120.0;

/// Refuses, before it is made, an image at `pixel` mm that would not fit in memory.
fn check_size(mesh: &SurfaceMesh, frame: &Frame, pixel: f64) -> Result<(), DetectError> {
    let side = crate::electrodes::projection::image_side(mesh, frame, pixel);
    let bytes = side * side * DETECT_BYTES_PER_PIXEL;
    log::debug!("detection image {side}×{side} pixels at {pixel} mm, about {:.2} GiB", crate::memory::gib(bytes));
    match crate::memory::over_memory(bytes) {
        Some(limit) => {
            let extent = mesh.bounding_box().map_or(0.0, |(lo, hi)| (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt());
            Err(DetectError::TooLarge { diameter: 50.0 * pixel, side, gib: crate::memory::gib(bytes), limit, extent })
        }
        None => Ok(()),
    }
}

/// A word or two for a rejection's reason (the overlay's labels), from the reasons
/// `read_disc` and the duplicate check give.
pub fn short_reason(reason: &str) -> &'static str {
    if reason.starts_with("the marker is cut") {
        "cut"
    } else if reason.starts_with("area") {
        "size"
    } else if reason.starts_with("sectors unreadable") {
        "unreadable"
    } else if reason.starts_with("code") {
        "unknown code"
    } else if reason.starts_with("ID") {
        "ID twice"
    } else {
        "rejected"
    }
}

/// Detects the markers of diameter `opts.diameter`.
pub fn detect(mesh: &SurfaceMesh, opts: &Options) -> Result<Detection, DetectError> {
    if !mesh.has_colour() {
        return Err(DetectError::NoColour);
    }
    let frame = breast_frame(mesh).ok_or(DetectError::Empty)?;
    let pixel = opts.pixel.unwrap_or(opts.diameter / 50.0);
    check_size(mesh, &frame, pixel)?;
    let image = project(mesh, &frame, pixel, None);
    let outward = outward_faces(mesh, &frame);
    Ok(find(mesh, frame, &outward, image, Some(opts.diameter)))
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
    check_size(mesh, &frame, ANY_SIZE_PIXEL)?;
    let image = project(mesh, &frame, ANY_SIZE_PIXEL, None);
    let outward = outward_faces(mesh, &frame);
    let first = find(mesh, frame.clone(), &outward, image, None);
    let mut diameters: Vec<f64> = first.electrodes.iter().map(|e| 2.0 * e.radius).collect();
    diameters.sort_by(f64::total_cmp);
    let measured = diameters.get(diameters.len() / 2).map(|d| (2.0 * d).round() / 2.0);
    let diameter = measured.unwrap_or(Options::default().diameter);
    // The first pass's projection is the second's when the size is the standard one.
    let image = if (diameter / 50.0 - ANY_SIZE_PIXEL).abs() < 1e-12 {
        first.image
    } else {
        check_size(mesh, &frame, diameter / 50.0)?;
        project(mesh, &frame, diameter / 50.0, None)
    };
    Ok((find(mesh, frame, &outward, image, Some(diameter)), measured))
}

/// The stages after the projection. `diameter`: the markers' size, or `None` to read
/// markers of any size (no area check; sizes only bound below, by the smallest marker).
/// The scan's triangles turned outward piece by piece, for the markers' normals (and so the
/// sense their sectors are read in): the scan's own orientation is not trusted, and the
/// direction from the frame's origin turns inward on the chest beyond the fold.
fn outward_faces(mesh: &SurfaceMesh, frame: &Frame) -> Vec<[u32; 3]> {
    let mut outward = mesh.f.clone();
    crate::geometry::orient::orient_away_from(&mesh.v, &mut outward, frame.origin, frame.axis);
    outward
}

fn find(mesh: &SurfaceMesh, frame: Frame, outward: &[[u32; 3]], image: Projected, diameter: Option<f64>) -> Detection {
    let pixel = image.pixel;
    // Without a size the filters are set for the smallest markers (4 mm: a 3.5 mm radius
    // keeps them, as their area is over 0.15 of its disc's).
    let r = diameter.map_or(3.5, |d| d / 2.0);
    let expected = std::f64::consts::PI * r * r;
    // What the view from inside the breast does not show (the chest beyond the fold, behind
    // the breast's wall) is looked at again from below the base, if a marker could hide there.
    let mut hidden = vec![true; mesh.f.len()];
    image.triangle.iter().filter(|&&t| t != crate::electrodes::projection::NO_TRIANGLE).for_each(|&t| hidden[t as usize] = false);
    let hidden_area: f64 = (0..mesh.f.len()).filter(|&t| hidden[t]).map(|t| crate::geometry::measures::triangle_area(&mesh.v, mesh.f[t])).sum();
    let from_below = (hidden_area >= 0.15 * expected).then(|| project(mesh, &frame.below(), pixel, Some(&hidden)));

    let (labels, pixels, seg) = candidates(&image, r / pixel, (2.0 * r.min(LIGHT_BLOCK_RADIUS) / pixel) as usize);
    let mut region_id: Vec<Option<u32>> = vec![None; pixels.len()];
    let mut found: Vec<(Option<u32>, Electrode)> = Vec::new();
    let mut rejected = Vec::new();
    // Where markers were read already: a marker the projection split in two is read once.
    let mut read_at: Vec<P3> = Vec::new();
    let grid = TriangleGrid::new(mesh, 4.0 * r);
    let below = from_below.as_ref().map(|view| (view, candidates(view, r / view.pixel, (2.0 * r.min(LIGHT_BLOCK_RADIUS) / view.pixel) as usize)));
    let views = std::iter::once((&image, &pixels, &seg, true)).chain(below.as_ref().map(|(view, (_, px, seg))| (*view, px, seg, false)));
    for (view, pixels, seg, main) in views {
        for (label, px) in pixels.iter().enumerate().skip(1) {
            // Specks of a few pixels are noise; the rest is judged by its area on the surface
            // (near the open edge the projection squeezes a whole marker into a few rows).
            if px.len() < 4 {
                continue;
            }
            let d = disc(mesh, view, px, outward);
            if d.area < 0.15 * expected {
                continue;
            }
            let outcome = read_candidate(mesh, (&grid, outward, &frame), (view, seg, px), &d, (r, diameter.is_some()));
            let at = match &outcome {
                Outcome::Ignored => {
                    log::debug!("ignored a uniform region of {:.0} mm² at {:?}", d.area, d.centre);
                    continue;
                }
                Outcome::Found(e) => e.centre,
                Outcome::Rejected(x) => x.centre,
            };
            let label = main.then_some(label);
            if let Some(l) = label {
                region_id[l] = Some(0);
            }
            if read_at.iter().any(|c| crate::geometry::vec3::norm(crate::geometry::vec3::sub(*c, at)) < 0.5 * r) {
                continue;
            }
            read_at.push(at);
            match outcome {
                Outcome::Found(e) => {
                    if let Some(l) = label {
                        region_id[l] = Some(e.id);
                    }
                    found.push((label.map(|l| l as u32), e));
                }
                Outcome::Rejected(x) => rejected.push(x),
                Outcome::Ignored => unreachable!("skipped above"),
            }
        }
    }
    // Two markers with one ID: neither can be trusted.
    let mut electrodes = Vec::new();
    for (label, e) in &found {
        let same: Vec<&Electrode> = found.iter().filter(|(_, o)| o.id == e.id).map(|(_, o)| o).collect();
        if same.len() > 1 {
            if let Some(l) = label {
                region_id[*l as usize] = Some(0);
            }
            rejected.push(Rejected { centre: e.centre, colours_read: e.code.clone(), reason: format!("ID {} is read on {} markers", e.id, same.len()) });
        } else {
            electrodes.push(e.clone());
        }
    }
    electrodes.sort_by_key(|e| e.id);
    Detection { electrodes, rejected, image, labels, region_id, frame }
}

/// Half the size (mm) of the blocks over which the light is taken as constant, at most:
/// about a marker's radius, but no larger than this, since the shade changes within 25 mm
/// across a fold (corpus seed 2: 25 mm markers read as a shadow band at 25 mm blocks).
const LIGHT_BLOCK_RADIUS: f64 = 6.0;

/// The marker-coloured regions of a view (markers of radius `r_px` pixels, the light taken
/// as constant over `block` pixels): its label image, each label's pixels (index 0 unused)
/// and its segmentation.
fn candidates(image: &Projected, r_px: f64, block: usize) -> (Vec<u32>, Vec<Vec<usize>>, crate::electrodes::segmentation::Segmented) {
    let seg = segment(image, block);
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
    (labels, pixels, seg)
}

/// A candidate (region `px` of `view`, seen as disc `d`) read again in its own tangent
/// plane, at the view's pixel size (unless the size is unknown: then at a 25th of its own
/// radius), the chart moved onto the disc read there until it stays (the view's centre of a
/// squeezed region may be off by a radius); read in the view where no chart shows it.
fn read_candidate(
    mesh: &SurfaceMesh,
    (grid, outward, frame): (&TriangleGrid, &[[u32; 3]], &Frame),
    (view, seg, px): (&Projected, &crate::electrodes::segmentation::Segmented, &[usize]),
    d: &Disc,
    (r, sized): (f64, bool),
) -> Outcome {
    let own = if sized { r } else { 1.3 * d.radius.max(r) };
    let chart_pixel = if sized { view.pixel } else { own / 25.0 };
    let (mut centre, mut normal) = (d.centre, d.normal);
    let mut outcome = None;
    for _ in 0..CHART_MOVES {
        let chart = local_chart(mesh, grid, centre, normal, 2.0 * own, chart_pixel);
        let Some((chart_seg, lpx)) = centre_region(&chart, r / chart_pixel, own / chart_pixel) else { break };
        let (disc, o) = read_region(mesh, &chart, &chart_seg, &lpx, (frame, outward), r, sized);
        let moved = crate::geometry::vec3::norm(crate::geometry::vec3::sub(disc.centre, centre));
        (centre, normal) = (disc.centre, disc.normal);
        outcome = Some(o);
        if moved < 0.1 * r {
            break;
        }
    }
    outcome.unwrap_or_else(|| read_region(mesh, view, seg, px, (frame, outward), r, sized).1)
}

/// How many times a candidate's chart is moved onto the disc read in it, at most.
const CHART_MOVES: usize = 3;

/// What one candidate turned out to be.
enum Outcome {
    /// One colour all over: a nipple, a mole, a shadow or a highlight, not a marker.
    Ignored,
    Rejected(Rejected),
    Found(Electrode),
}

/// The marker region at the middle of a candidate's chart (`r_px`: the markers' radius in
/// its pixels, `own_px`: the candidate's): the chart segmented on its own light, and the
/// region's pixels; `None` if no marker colour lies near the middle.
fn centre_region(chart: &Projected, r_px: f64, own_px: f64) -> Option<(crate::electrodes::segmentation::Segmented, Vec<usize>)> {
    let (labels, _, seg) = candidates(chart, r_px, (2.0 * own_px.min(LIGHT_BLOCK_RADIUS / chart.pixel)) as usize);
    let (mx, my) = (chart.width as f64 / 2.0, chart.height as f64 / 2.0);
    // Of the regions reaching within the candidate's radius of the middle, the nearest
    // one of several colours (a highlight or a shadow beside a marker is of one colour).
    let mut nearest: Vec<(f64, u32)> = Vec::new();
    for (i, &l) in labels.iter().enumerate() {
        if l == 0 {
            continue;
        }
        let d2 = ((i % chart.width) as f64 + 0.5 - mx).powi(2) + ((i / chart.width) as f64 + 0.5 - my).powi(2);
        if d2 > own_px * own_px {
            continue;
        }
        match nearest.iter_mut().find(|(_, k)| *k == l) {
            Some(e) => e.0 = e.0.min(d2),
            None => nearest.push((d2, l)),
        }
    }
    nearest.sort_by(|a, b| a.0.total_cmp(&b.0));
    let pixels_of = |label: u32| -> Vec<usize> { (0..labels.len()).filter(|&i| labels[i] == label).collect() };
    let uniform = |px: &[usize]| {
        let mut count = [0usize; 9];
        px.iter().for_each(|&i| count[(seg.class[i] as usize).min(8)] += 1);
        *count.iter().max().expect("nine") as f64 > 0.8 * px.len() as f64
    };
    let mut first = None;
    for &(_, label) in &nearest {
        let px = pixels_of(label);
        if !uniform(&px) {
            return Some((seg, px));
        }
        first.get_or_insert(px);
    }
    let px = first?;
    Some((seg, px))
}

/// Reads the marker region `px` of `image`: its disc on the surface, sectors and code, and
/// whether it is whole and (with `sized`) of the markers' radius `r`.
fn read_region(
    mesh: &SurfaceMesh,
    image: &Projected,
    seg: &crate::electrodes::segmentation::Segmented,
    px: &[usize],
    (frame, outward): (&Frame, &[[u32; 3]]),
    r: f64,
    sized: bool,
) -> (Disc, Outcome) {
    let expected = std::f64::consts::PI * r * r;
    let d = disc(mesh, image, px, outward);
    // Seen close up, a candidate may shrink to a speck (a highlight's rim, a mole): not a marker.
    if d.area < 0.15 * expected {
        return (d, Outcome::Ignored);
    }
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
    // A marker's four colours all differ, so at least two are chromatic: a region read in
    // white and black only is a highlight, a shadow or the scan's edge, not a marker (one
    // with a chromatic sector is listed in rejected if it cannot be read).
    let achromatic = reading.letters().chars().all(|c| matches!(c, 'W' | 'K' | '?'));
    if reading.dominant_share > 0.8 || achromatic {
        return (d, Outcome::Ignored);
    }
    let reach = if sized { r } else { d.radius };
    let sector_of = |i: usize| {
        let (rho, angle) = polar(i);
        (rho < 1.3 * reach).then(|| (((angle - reading.start).rem_euclid(std::f64::consts::TAU) / std::f64::consts::FRAC_PI_2) as usize).min(3))
    };
    let area = unmixed_area(image, px, &seg.linear, &seg.local_skin, sector_of, 3, d.normal);
    let d = Disc { area, radius: (area / std::f64::consts::PI).sqrt(), ..d };
    let reject = |reason: String| Outcome::Rejected(Rejected { centre: d.centre, colours_read: reading.letters(), reason });
    let outcome = if d.cut {
        reject("the marker is cut by a hole or by the edge of the scan".into())
    } else if sized && !(0.6..=1.5).contains(&(d.area / expected)) {
        reject(format!("area {:.1} mm² does not fit a {:.1} mm marker ({:.1} mm²)", d.area, 2.0 * r, expected))
    } else if reading.purity < 0.6 {
        reject(format!("sectors unreadable ({:.0} % of pixels agree)", 100.0 * reading.purity))
    } else {
        match reading.id {
            Some(id) => {
                Outcome::Found(Electrode { id, code: reading.letters(), centre: d.centre, normal: d.normal, radius: d.radius, confidence: reading.purity })
            }
            None => reject(format!("code {} is not in the marker table", reading.letters())),
        }
    };
    (d, outcome)
}
