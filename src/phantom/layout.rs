//! Where the phantom's markers and holes go, in chart coordinates.

use std::f64::consts::TAU;

use rand::Rng;

use crate::geometry::vec3::{cross, dot, normalise, sub};
use crate::phantom::shape::Shape;

/// A marker placed on the shape (local frame): chart position, centre, normal and the
/// in-plane direction of its first sector's start edge.
#[derive(Debug, Clone)]
pub struct Placed {
    pub id: u32,
    pub chart: [f64; 2],
    pub centre: [f64; 3],
    pub normal: [f64; 3],
    pub e1: [f64; 3],
    pub e2: [f64; 3],
}

#[derive(Debug, Clone)]
pub struct Hole {
    pub chart: [f64; 2],
    pub centre: [f64; 3],
    pub diameter: f64,
}

/// Places `n` markers of diameter `d` in rings from near the areola to the profile's τ =
/// `top_tau` (the fold starts at 1), the
/// number per ring proportional to its circumference, so that neighbours stay about 1.3 d apart.
pub fn place_markers(shape: &Shape, n: usize, d: f64, top_tau: f64, rng: &mut impl Rng) -> Result<Vec<Placed>, String> {
    let lo = shape.areola_radius + d / 2.0 + 3.0;
    let hi = shape.sigma_of_tau(top_tau) - d / 2.0 - 2.0;
    place_markers_between(shape, n, d, (lo, hi), rng)
}

/// The rings' chart radii from `lo` to `hi` and how many markers of diameter `d` each takes.
fn rings(shape: &Shape, d: f64, (lo, hi): (f64, f64)) -> (Vec<f64>, Vec<usize>) {
    let pitch = 1.3 * d;
    let rings = (((hi - lo) / pitch).floor().max(0.0) as usize + 1).max(1);
    let sigma: Vec<f64> = (0..rings).map(|i| if rings == 1 { lo } else { lo + (hi - lo) * i as f64 / (rings - 1) as f64 }).collect();
    // Keep a tenth of the pitch spare for the jitter below.
    let capacity: Vec<usize> = sigma.iter().map(|&s| ((circumference(shape, s) / (pitch * 1.1)).floor() as usize).min(24)).collect();
    (sigma, capacity)
}

/// How many markers of diameter `d` fit in rings between chart radii `lo` and `hi`.
pub fn capacity(shape: &Shape, d: f64, range: (f64, f64)) -> usize {
    rings(shape, d, range).1.iter().sum()
}

/// [`place_markers`] in rings between chart radii `lo` and `hi`.
pub fn place_markers_between(shape: &Shape, n: usize, d: f64, range: (f64, f64), rng: &mut impl Rng) -> Result<Vec<Placed>, String> {
    let pitch = 1.3 * d;
    let (sigma, capacity) = rings(shape, d, range);
    let rings = sigma.len();
    let total: usize = capacity.iter().sum();
    if total < n {
        return Err(format!("only {total} markers of {d} mm fit on this phantom's breast, {n} asked for"));
    }
    let mut count: Vec<usize> = capacity.iter().map(|&c| n * c / total).collect();
    while count.iter().sum::<usize>() < n {
        let i = (0..rings).max_by_key(|&i| (capacity[i] - count[i], i)).expect("rings");
        count[i] += 1;
    }
    let offset = rng.random_range(0.0..TAU);
    let mut placed = Vec::with_capacity(n);
    for (i, (&s, &k)) in sigma.iter().zip(&count).enumerate() {
        let step = TAU / k.max(1) as f64;
        let ring_offset = offset + if i % 2 == 1 { step / 2.0 } else { 0.0 };
        for j in 0..k {
            let phi = ring_offset + step * j as f64 + rng.random_range(-0.04..0.04) * step;
            let s = s + rng.random_range(-0.04..0.04) * pitch;
            let chart = [s * phi.cos(), s * phi.sin()];
            let centre = shape.point(chart[0], chart[1]);
            let normal = shape.normal(chart[0], chart[1]);
            let tangent = sub(shape.point(chart[0] + 1e-3, chart[1]), shape.point(chart[0] - 1e-3, chart[1]));
            let t0 = normalise(sub(tangent, scale(normal, dot(tangent, normal))));
            let rot = rng.random_range(0.0..TAU);
            let b0 = cross(normal, t0);
            let e1 = normalise([0, 1, 2].map(|c| rot.cos() * t0[c] + rot.sin() * b0[c]));
            let e2 = cross(normal, e1);
            placed.push(Placed { id: placed.len() as u32 + 1, chart, centre, normal, e1, e2 });
        }
    }
    Ok(placed)
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn circumference(shape: &Shape, sigma: f64) -> f64 {
    let n = 128;
    let pts: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let a = TAU * i as f64 / n as f64;
            shape.point(sigma * a.cos(), sigma * a.sin())
        })
        .collect();
    (0..n)
        .map(|i| {
            let d = sub(pts[(i + 1) % n], pts[i]);
            dot(d, d).sqrt()
        })
        .sum()
}

/// Places `count` holes (diameters 1-5 mm) on the skin, clear of the markers and each other.
pub fn place_holes(shape: &Shape, count: usize, markers: &[Placed], marker_radius: f64, rng: &mut impl Rng) -> Vec<Hole> {
    let mut holes: Vec<Hole> = Vec::new();
    let max_sigma = shape.sigma_of_tau(1.7);
    for _ in 0..10_000 {
        if holes.len() == count {
            break;
        }
        let s = rng.random_range(10.0..max_sigma);
        let phi = rng.random_range(0.0..TAU);
        let diameter = rng.random_range(1.0..5.0);
        let chart = [s * phi.cos(), s * phi.sin()];
        let centre = shape.point(chart[0], chart[1]);
        let far = |c: [f64; 3], min: f64| {
            let d = sub(c, centre);
            dot(d, d).sqrt() > min
        };
        if markers.iter().all(|m| far(m.centre, marker_radius + diameter / 2.0 + 3.0)) && holes.iter().all(|h| far(h.centre, 10.0)) {
            holes.push(Hole { chart, centre, diameter });
        }
    }
    holes
}

/// The varied family's holes: `skin` holes of diameter 1 mm to `max` clear of the markers,
/// `bites` of 0.5-3 mm within 1-6 mm of the open edge (chart radius `edge(φ)`), and
/// `on_markers` of 2-6 mm each cutting into a marker.
pub fn place_varied_holes(
    shape: &Shape,
    (skin, max, bites, on_markers): (usize, f64, usize, usize),
    edge: &impl Fn(f64) -> f64,
    markers: &[Placed],
    marker_radius: f64,
    rng: &mut impl Rng,
) -> Vec<Hole> {
    let mut holes: Vec<Hole> = Vec::new();
    let at = |s: f64, phi: f64| {
        let chart = [s * phi.cos(), s * phi.sin()];
        (chart, shape.point(chart[0], chart[1]))
    };
    let distance = |a: [f64; 3], b: [f64; 3]| dot(sub(a, b), sub(a, b)).sqrt();
    let mut placed = 0;
    for _ in 0..10_000 {
        if placed == skin {
            break;
        }
        let phi = rng.random_range(0.0..TAU);
        let diameter = rng.random_range(1.0..max.max(1.0 + 1e-9));
        let (chart, centre) = at(rng.random_range(10.0..(edge(phi) - diameter).max(10.5)), phi);
        let clear = markers.iter().all(|m| distance(m.centre, centre) > marker_radius + diameter / 2.0 + 3.0);
        if clear && holes.iter().all(|h| distance(h.centre, centre) > (h.diameter + diameter) / 2.0 + 5.0) {
            holes.push(Hole { chart, centre, diameter });
            placed += 1;
        }
    }
    for _ in 0..bites {
        let phi = rng.random_range(0.0..TAU);
        let (chart, centre) = at(edge(phi) - rng.random_range(1.0..6.0), phi);
        holes.push(Hole { chart, centre, diameter: rng.random_range(0.5..3.0) });
    }
    for k in 0..on_markers.min(markers.len()) {
        let m = &markers[(k * 7 + 3) % markers.len()];
        let diameter = rng.random_range(2.0..6.0);
        let a = rng.random_range(0.0..TAU);
        let reach = marker_radius * rng.random_range(0.3..0.9);
        let centre = [0, 1, 2].map(|c| m.centre[c] + reach * (a.cos() * m.e1[c] + a.sin() * m.e2[c]));
        holes.push(Hole { chart: m.chart, centre, diameter });
    }
    holes
}
