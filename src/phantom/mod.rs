//! The built-in synthetic scan: a pendant breast on a rim of chest, as a hand-held scanner
//! exports it (irregular ~1 mm triangles, 0.1 mm noise, a jagged open base, small holes, a
//! shaded skin texture with the electrode markers), and the truth it was made from.

#[doc(hidden)]
pub mod family;
#[doc(hidden)]
pub mod layout;
#[doc(hidden)]
pub mod shape;
#[doc(hidden)]
pub mod texture;
#[doc(hidden)]
pub mod triangulate;

use std::f64::consts::TAU;
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::electrodes::codebook::{code_of, code_string};
use crate::geometry::vec3::{dot, sub};
use crate::io::texture::ImageFormat;
use crate::io::IoError;
use crate::mesh::{SurfaceMesh, Texture};
use shape::Shape;

/// What to make. `Default` is the demo's phantom.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// The seed: the same seed, the same bytes.
    pub seed: u64,
    /// How many markers.
    pub electrodes: usize,
    /// Electrode (marker) diameter, mm.
    pub diameter: f64,
    /// Target triangle edge length, mm.
    pub resolution: f64,
    /// Texture width and height, pixels.
    pub texture_size: u32,
    /// Closed surface (breast capped at the chest plane, no holes) instead of a raw scan.
    pub closed: bool,
    /// The marker IDs to draw, in placement order; default 1..=electrodes. (Tests draw
    /// one ID twice to see that detection refuses it.)
    pub ids: Option<Vec<u32>>,
    /// A member of the varied family (`phantom --vary`): its shape, scan, edge, holes,
    /// markers and colour as drawn there; `None` is the default phantom.
    pub variation: Option<family::Variation>,
}

impl Default for Params {
    fn default() -> Self {
        Params { seed: 1, electrodes: 32, diameter: 10.0, resolution: 1.0, texture_size: 2048, closed: false, ids: None, variation: None }
    }
}

/// A marker as drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthElectrode {
    /// Its ID.
    pub id: u32,
    /// Its sectors' colour letters.
    pub code: String,
    /// Centre, on the skin.
    pub centre: [f64; 3],
    /// Outward normal.
    pub normal: [f64; 3],
    /// Marker radius: surface points within this straight-line distance of the centre.
    pub radius: f64,
    /// Whether the scan shows it whole (no hole cuts into it).
    #[serde(default = "whole", skip_serializing_if = "is_whole")]
    pub whole: bool,
}

fn whole() -> bool {
    true
}

fn is_whole(w: &bool) -> bool {
    *w
}

/// A hole cut in the scan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthHole {
    /// Its centre.
    pub centre: [f64; 3],
    /// Its diameter.
    pub diameter: f64,
}

/// `truth.json`: what the phantom was made from, in the scan's frame and units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// The markers.
    pub electrodes: Vec<TruthElectrode>,
    /// `[nx, ny, nz, d]`: the chest plane at the breast's base, n·x + d = 0, n into the breast.
    pub base_plane: [f64; 4],
    /// Length units (`mm`).
    pub units: String,
    /// The seed it was made from.
    pub seed: u64,
    /// The nipple's tip.
    pub nipple: [f64; 3],
    /// Diameter of the breast's base.
    pub base_diameter: f64,
    /// Height of the breast over its base.
    pub projection: f64,
    /// The holes.
    pub holes: Vec<TruthHole>,
    /// Whether the scan is closed (capped at the chest plane).
    pub closed: bool,
    /// What the varied family drew (`phantom --vary`); absent for the default phantom.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variation: Option<family::Variation>,
}

/// A synthetic scan and what is known about it.
#[derive(Debug, Clone)]
pub struct Phantom {
    /// The scan, as a scanner would export it.
    pub scan: SurfaceMesh,
    /// Its truth (`truth.json`).
    pub truth: Truth,
}

/// Why a phantom could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum PhantomError {
    /// A parameter out of range.
    #[error("invalid phantom parameters: {0}")]
    Params(String),
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] IoError),
}

/// Makes the phantom for `params`; the same parameters always give the same phantom.
pub fn generate(params: &Params) -> Result<Phantom, PhantomError> {
    check(params)?;
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let radius = params.diameter / 2.0;
    let var = params.variation.as_ref();
    // A small breast may not take many large markers: draw shapes until one does (a varied
    // member keeps its shape and takes as many as fit).
    let mut attempt = 0;
    let (shape, markers) = loop {
        let shape = Shape::random(&mut rng);
        if let Some(v) = var {
            let shape = v.shape(shape);
            let edge = v.edge(&shape);
            let lo = if v.on_areola { shape.nipple_radius + radius + 3.0 } else { shape.areola_radius + radius + 3.0 };
            let hi = (edge_min(&edge) - radius - v.edge_clearance).max(lo);
            let n = params.electrodes.min(layout::capacity(&shape, params.diameter, (lo, hi))).max(1);
            let m = layout::place_markers_between(&shape, n, params.diameter, (lo, hi), &mut rng).map_err(PhantomError::Params)?;
            break (shape, m);
        }
        // A closed phantom is cut where the breast meets the chest; its markers stay above.
        let top = if params.closed { 0.95 } else { 1.15 };
        match layout::place_markers(&shape, params.electrodes, params.diameter, top, &mut rng) {
            Ok(m) => break (shape, m),
            Err(e) if attempt == 200 => return Err(PhantomError::Params(e)),
            Err(_) => attempt += 1,
        }
    };
    let look = texture::Look::random(&mut rng);
    let look = match var {
        Some(v) => v.look(look),
        None => look,
    };
    let holes = match var {
        Some(v) => {
            let edge = v.edge(&shape);
            layout::place_varied_holes(&shape, (v.holes, v.hole_max, v.edge_bites, v.holes_on_markers), &edge, &markers, radius, &mut rng)
        }
        None => {
            let n_holes = if params.closed { 0 } else { rng.random_range(2..=5) };
            layout::place_holes(&shape, n_holes, &markers, radius, &mut rng)
        }
    };

    // The scan's jagged edge lies on the chest rim, past the fold.
    let rim_start = shape.sigma_of_tau(2.0);
    let edge: Box<dyn Fn(f64) -> f64> = match var {
        Some(v) => Box::new(v.edge(&shape)),
        None => {
            let jag: Vec<(f64, f64, f64)> = (1..=24).map(|k| (k as f64, rng.random_range(0.0..TAU), 0.25 * shape.rim / k as f64)).collect();
            Box::new(move |phi: f64| {
                let wiggle: f64 = jag.iter().map(|(k, ph, a)| a * (k * phi + ph).sin()).sum();
                (rim_start + 0.55 * shape.rim + wiggle).clamp(rim_start + 2.0, rim_start + shape.rim)
            })
        }
    };
    // Closed: cut where the wall is vertical, so the cap meets the skin at a right angle.
    let cut_sigma = shape.sigma_of_tau(1.0);
    let half = if params.closed { cut_sigma } else { rim_start + shape.rim } + 2.0 * params.resolution;

    let skin = if params.closed {
        closed_mesh(&shape, cut_sigma, params.resolution, &mut rng)
    } else {
        open_mesh(&shape, params.resolution, var.map_or(0.22, |v| v.jitter), &edge, &holes, &mut rng)
    };
    let SkinMesh { chart, f, on_rim, cap } = skin;

    // Geometry: analytic points, 0.1 mm normal noise on the skin, then a rigid motion
    // (scans come in the scanner's frame, not the body's).
    let motion = rigid_motion(&mut rng);
    let mut v = Vec::with_capacity(chart.len() + cap.as_ref().map_or(0, |c| c.0.len()));
    for (i, c) in chart.iter().enumerate() {
        let p = shape.point(c[0], c[1]);
        let noise = if on_rim[i] { 0.0 } else { var.map_or(0.1, |v| v.noise) * rng.sample::<f64, _>(rand_distr::StandardNormal) };
        let n = shape.normal(c[0], c[1]);
        v.push([0, 1, 2].map(|k| p[k] + noise * n[k]));
    }
    let mut uv: Vec<[[f64; 2]; 3]> = f.iter().map(|t| t.map(|i| chart_uv(chart[i as usize], half))).collect();
    let mut f = f;
    if let Some((cap_points, cap_tris)) = cap {
        // Cap triangles index the rim vertices (0..rim) and the cap's interior points after
        // all chart vertices; the cap has no texture (UV of a background corner texel).
        let z = shape.point(cut_sigma, 0.0)[2];
        let base = v.len() as u32;
        let rim: Vec<u32> = (0..chart.len() as u32).filter(|&i| on_rim[i as usize]).collect();
        v.extend(cap_points.iter().map(|p| [p[0], p[1], z]));
        for t in cap_tris {
            let tri = t.map(|i| if (i as usize) < rim.len() { rim[i as usize] } else { base + i - rim.len() as u32 });
            // The cap faces down (out of the body): reverse the planar counter-clockwise order.
            f.push([tri[0], tri[2], tri[1]]);
            uv.push([[0.0005, 0.0005]; 3]);
        }
    }
    if let Some(var) = var {
        scanner_faults(&mut v, &mut f, &mut uv, (var.flipped, var.duplicates, var.specks), &mut rng);
    }
    for p in v.iter_mut() {
        *p = motion.apply(*p);
    }

    let mut markers = markers;
    if let Some(ids) = &params.ids {
        for (m, &id) in markers.iter_mut().zip(ids) {
            m.id = id;
        }
    }
    let codes: Vec<_> = markers.iter().map(|m| code_of(m.id).expect("ids 1..=64")).collect();
    let mut image = texture::render(&shape, half, params.texture_size, &markers, &codes, radius, &look, params.seed);
    if let Some(blur) = var.map(|v| v.blur).filter(|b| *b > 0.0) {
        image = image::imageops::blur(&image, blur as f32);
    }
    let whole = |m: &layout::Placed| holes.iter().all(|h| dot(sub(h.centre, m.centre), sub(h.centre, m.centre)).sqrt() >= radius + h.diameter / 2.0);

    let truth = Truth {
        electrodes: markers
            .iter()
            .zip(&codes)
            .map(|(m, c)| TruthElectrode {
                id: m.id,
                code: code_string(*c),
                centre: motion.apply(m.centre),
                normal: motion.rotate(m.normal),
                radius,
                whole: whole(m),
            })
            .collect(),
        base_plane: {
            let n = motion.rotate([0.0, 0.0, 1.0]);
            let o = motion.apply([0.0, 0.0, -shape.fold]);
            [n[0], n[1], n[2], -dot(n, o)]
        },
        units: "mm".into(),
        seed: params.seed,
        nipple: motion.apply(shape.point(0.0, 0.0)),
        base_diameter: shape.base_diameter(),
        projection: shape.projection(),
        holes: holes.iter().map(|h| TruthHole { centre: motion.apply(h.centre), diameter: h.diameter }).collect(),
        closed: params.closed,
        variation: params.variation.clone(),
    };
    let scan = SurfaceMesh { v, f, colour: None, uv: Some(uv), texture: Some(Texture { image, source: None }) };
    Ok(Phantom { scan, truth })
}

fn check(p: &Params) -> Result<(), PhantomError> {
    let bad = |m: String| Err(PhantomError::Params(m));
    if let Some(ids) = &p.ids {
        if ids.len() != p.electrodes || ids.iter().any(|i| !(1..=64).contains(i)) {
            return bad(format!("{} marker IDs for {} electrodes (IDs are 1 to 64)", ids.len(), p.electrodes));
        }
    }
    if !(1..=64).contains(&p.electrodes) {
        return bad(format!("--electrodes {} is out of range (1 to 64, one per marker ID)", p.electrodes));
    }
    if !(0.05..=5.0).contains(&p.resolution) {
        return bad(format!("--resolution {} mm is out of range (0.05 to 5)", p.resolution));
    }
    if !(3.0..=30.0).contains(&p.diameter) {
        return bad(format!("--diameter {} mm is out of range (3 to 30)", p.diameter));
    }
    if !(64..=16384).contains(&p.texture_size) {
        return bad(format!("--texture-size {} is out of range (64 to 16384 pixels)", p.texture_size));
    }
    Ok(())
}

/// Texture coordinate of a chart point: the chart square [-half, half]² is the whole image.
fn chart_uv(c: [f64; 2], half: f64) -> [f64; 2] {
    [0.5 + c[0] / (2.0 * half), 0.5 + c[1] / (2.0 * half)]
}

struct SkinMesh {
    chart: Vec<[f64; 2]>,
    f: Vec<[u32; 3]>,
    /// Vertices on the cap's rim (closed phantom): kept exactly planar.
    on_rim: Vec<bool>,
    cap: Option<(Vec<[f64; 2]>, Vec<[u32; 3]>)>,
}

fn open_mesh(shape: &Shape, h: f64, jitter: f64, edge: &impl Fn(f64) -> f64, holes: &[layout::Hole], rng: &mut impl Rng) -> SkinMesh {
    let reach = edge_max(edge) + 2.0 * h;
    let pts = triangulate::hex_points(reach, h, jitter, rng, |x, y| x.hypot(y) <= edge(y.atan2(x)) + 2.0 * h);
    let centroid = |t: &[u32; 3]| [0, 1].map(|k| t.iter().map(|&i| pts[i as usize][k]).sum::<f64>() / 3.0);
    let mut tris: Vec<[u32; 3]> = triangulate::delaunay(&pts)
        .into_iter()
        .filter(|t| {
            let c = centroid(t);
            c[0].hypot(c[1]) <= edge(c[1].atan2(c[0]))
        })
        .collect();
    for hole in holes {
        // Triangles whose centroid lies in the hole go; a hole smaller than the triangles
        // takes the one nearest its centre, so that every hole is really there.
        let dist: Vec<f64> = tris
            .iter()
            .map(|t| {
                let c = centroid(t);
                let d = sub(shape.point(c[0], c[1]), hole.centre);
                dot(d, d).sqrt()
            })
            .collect();
        let nearest = (0..tris.len()).min_by(|&a, &b| dist[a].total_cmp(&dist[b]));
        let mut k = 0;
        tris.retain(|_| {
            let keep = dist[k] > hole.diameter / 2.0 && Some(k) != nearest;
            k += 1;
            keep
        });
    }
    let (old, f) = triangulate::largest_component(pts.len(), &tris);
    let chart: Vec<[f64; 2]> = old.iter().map(|&i| pts[i as usize]).collect();
    let on_rim = vec![false; chart.len()];
    SkinMesh { chart, f, on_rim, cap: None }
}

fn edge_max(edge: &impl Fn(f64) -> f64) -> f64 {
    (0..720).map(|i| edge(TAU * i as f64 / 720.0)).fold(0.0, f64::max)
}

fn edge_min(edge: &impl Fn(f64) -> f64) -> f64 {
    (0..720).map(|i| edge(TAU * i as f64 / 720.0)).fold(f64::INFINITY, f64::min)
}

/// What a scanner's meshing leaves behind: `flipped` triangles reversed, `duplicates`
/// repeated, and `specks` floating fragments (a few triangles 3-20 mm off the skin).
fn scanner_faults(
    v: &mut Vec<[f64; 3]>,
    f: &mut Vec<[u32; 3]>,
    uv: &mut Vec<[[f64; 2]; 3]>,
    (flipped, duplicates, specks): (usize, usize, usize),
    rng: &mut impl Rng,
) {
    let n = f.len();
    for _ in 0..flipped {
        let t = rng.random_range(0..n);
        f[t].swap(1, 2);
        uv[t].swap(1, 2);
    }
    for _ in 0..duplicates {
        let t = rng.random_range(0..n);
        f.push(f[t]);
        uv.push(uv[t]);
    }
    for _ in 0..specks {
        let t = f[rng.random_range(0..n)];
        let tuv = uv[rng.random_range(0..n)];
        let a = [0, 1, 2].map(|k| v[t[0] as usize][k]);
        let (e1, e2) = (sub(v[t[1] as usize], a), sub(v[t[2] as usize], a));
        let normal = crate::geometry::vec3::normalise(crate::geometry::vec3::cross(e1, e2));
        let lift = rng.random_range(3.0..20.0);
        let base = v.len() as u32;
        let size = rng.random_range(1.0..4.0);
        // A small fan of 3-8 triangles round a centre above the picked triangle.
        let k = rng.random_range(3..=8usize);
        let centre = [0, 1, 2].map(|c| a[c] + lift * normal[c]);
        let u = crate::geometry::vec3::normalise(e1);
        let w = crate::geometry::vec3::cross(normal, u);
        v.push(centre);
        for j in 0..k {
            let ang = TAU * j as f64 / k as f64;
            v.push([0, 1, 2].map(|c| centre[c] + size * (ang.cos() * u[c] + ang.sin() * w[c])));
        }
        for j in 0..k as u32 {
            f.push([base, base + 1 + j, base + 1 + (j + 1) % k as u32]);
            uv.push(tuv);
        }
    }
}

fn closed_mesh(shape: &Shape, cut: f64, h: f64, rng: &mut impl Rng) -> SkinMesh {
    // Rim points at spacing h along the cut circle (in 3D), interior points inside it.
    let rim_len: f64 = {
        let n = 256;
        (0..n)
            .map(|i| {
                let (a, b) = (TAU * i as f64 / n as f64, TAU * (i + 1) as f64 / n as f64);
                let d = sub(shape.point(cut * b.cos(), cut * b.sin()), shape.point(cut * a.cos(), cut * a.sin()));
                dot(d, d).sqrt()
            })
            .sum()
    };
    let n_rim = (rim_len / h).round().max(12.0) as usize;
    let mut chart: Vec<[f64; 2]> = (0..n_rim)
        .map(|i| {
            let a = TAU * i as f64 / n_rim as f64;
            [cut * a.cos(), cut * a.sin()]
        })
        .collect();
    let chart_step = TAU * cut / n_rim as f64;
    chart.extend(triangulate::hex_points(cut, h, 0.22, rng, |x, y| x.hypot(y) < cut - 0.6 * chart_step.min(h)));
    let f = triangulate::delaunay(&chart);
    let mut on_rim = vec![false; chart.len()];
    on_rim[..n_rim].iter_mut().for_each(|r| *r = true);
    let ring: Vec<[f64; 2]> = chart[..n_rim]
        .iter()
        .map(|c| {
            let p = shape.point(c[0], c[1]);
            [p[0], p[1]]
        })
        .collect();
    let cap = triangulate::cap(&ring, h, rng);
    SkinMesh { chart, f, on_rim, cap: Some(cap) }
}

/// A rotation of up to 20° about a random axis and a shift of up to 100 mm.
struct Motion {
    rotation: Matrix3<f64>,
    shift: Vector3<f64>,
}

impl Motion {
    fn rotate(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotation * Vector3::from(p);
        [r.x, r.y, r.z]
    }
    fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotation * Vector3::from(p) + self.shift;
        [r.x, r.y, r.z]
    }
}

fn rigid_motion(rng: &mut impl Rng) -> Motion {
    let axis = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
    let angle = rng.random_range(0.0..20f64.to_radians());
    let rotation = match Unit::try_new(axis, 1e-6) {
        Some(a) => *Rotation3::from_axis_angle(&a, angle).matrix(),
        None => Matrix3::identity(),
    };
    let shift = Vector3::new(rng.random_range(-100.0..100.0), rng.random_range(-100.0..100.0), rng.random_range(-100.0..100.0));
    Motion { rotation, shift }
}

/// Writes `scan.obj` + `scan.mtl` + `scan_texture.<ext>` and `truth.json` into `dir`, or
/// with `ply`, `scan.ply` with per-vertex colour sampled from the texture instead.
pub fn write(phantom: &Phantom, dir: &Path, format: ImageFormat, ply: bool) -> Result<Vec<std::path::PathBuf>, IoError> {
    write_at(phantom, dir, format, ply, 92)
}

/// [`write`] with the texture's JPEG quality given.
pub fn write_at(phantom: &Phantom, dir: &Path, format: ImageFormat, ply: bool, jpeg_quality: u8) -> Result<Vec<std::path::PathBuf>, IoError> {
    std::fs::create_dir_all(dir).map_err(|source| IoError::Write { path: dir.into(), source })?;
    let mut written = Vec::new();
    let texture = phantom.scan.texture.as_ref().expect("the phantom has a texture");
    if ply {
        let mut mesh = phantom.scan.clone();
        mesh.colour = Some(vertex_colours(&mesh, &texture.image));
        mesh.uv = None;
        mesh.texture = None;
        let path = dir.join("scan.ply");
        crate::io::ply::write_ply(&path, &mesh, None)?;
        written.push(path);
    } else {
        let tex_name = format!("scan_texture.{}", format.extension());
        let tex_path = dir.join(&tex_name);
        crate::io::texture::write_image_at(&tex_path, &texture.image, format, jpeg_quality)?;
        let path = dir.join("scan.obj");
        crate::io::obj::write_obj(&path, &phantom.scan, Some(&tex_name))?;
        written.extend([path, dir.join("scan.mtl"), tex_path]);
    }
    let truth_path = dir.join("truth.json");
    let json = serde_json::to_string_pretty(&phantom.truth).expect("truth serialises");
    crate::io::atomic::write_atomic(&truth_path, |w| std::io::Write::write_all(w, json.as_bytes()))?;
    written.push(truth_path);
    Ok(written)
}

/// Colour of each vertex: the texel under its UV (any corner's; the phantom's are shared).
fn vertex_colours(mesh: &SurfaceMesh, img: &image::RgbImage) -> Vec<[u8; 3]> {
    let mut colour = vec![[0u8; 3]; mesh.v.len()];
    let uv = mesh.uv.as_ref().expect("uv");
    for (t, tri) in mesh.f.iter().enumerate() {
        for k in 0..3 {
            colour[tri[k] as usize] = sample(img, uv[t][k]);
        }
    }
    colour
}

/// Nearest texel at texture coordinate `uv` (v up).
pub fn sample(img: &image::RgbImage, uv: [f64; 2]) -> [u8; 3] {
    let (w, h) = img.dimensions();
    let x = ((uv[0] * w as f64).floor() as i64).clamp(0, w as i64 - 1) as u32;
    let y = (((1.0 - uv[1]) * h as f64).floor() as i64).clamp(0, h as i64 - 1) as u32;
    img.get_pixel(x, y).0
}
