//! The rings an electrode's outline is drawn from, on the surface round its centre (the
//! outlines stage draws them into the surface; a sliding mesh fixes its nodes on them).

use rayon::prelude::*;

use crate::geometry::level_set::LevelSet;
use crate::geometry::vec3::{cross, norm, normalise, sub, P3};
use crate::mesh::Electrode;

/// One electrode's outline: its ID, centre, radius and the contour points in order.
#[derive(Debug, Clone)]
pub struct Outline {
    /// The electrode's ID.
    pub id: u32,
    /// Its centre.
    pub centre: P3,
    /// Its radius.
    pub radius: f64,
    /// The contour points, on the surface, in order round the centre.
    pub points: Vec<P3>,
    /// The same outline half a side on (none if empty), drawn instead where `points` cannot
    /// be drawn edge for edge.
    pub shifted: Vec<P3>,
}

/// Each electrode's outline: points on the circle in its tangent plane, moved onto the
/// surface, at spacing about h. Its size is set so that the surface inside the polygon
/// has the disc's area, πr²: a 16-gon of radius r would lose 2.6 %, and on a curved skin
/// the area within a chord distance differs from πr² by a percent or two.
pub fn outline_rings(level_set: &LevelSet, electrodes: &[Electrode], h: f64) -> Vec<Outline> {
    // Each outline on its own (in parallel: 0.05 s for the phantom's 32 at h = 0.97).
    electrodes
        .par_iter()
        .map(|e| {
            let n = e.normal;
            let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
            let t1 = normalise(cross(n, helper));
            let t2 = cross(n, t1);
            let count = ((std::f64::consts::TAU * e.radius / h).ceil() as usize).max(6);
            let step = std::f64::consts::TAU / count as f64;
            let centre = level_set.query(e.centre).1;
            // The points on the surface at chord distance r from the centre: each point of
            // the tangent circle moved onto the surface, its distance in the tangent plane
            // corrected twice for the curvature.
            let ring = |r: f64, phase: f64| -> Vec<P3> {
                (0..count)
                    .map(|k| {
                        let a = step * k as f64 + phase;
                        let at = |rho: f64| level_set.query([0, 1, 2].map(|j| e.centre[j] + rho * (a.cos() * t1[j] + a.sin() * t2[j]))).1;
                        let mut rho = r;
                        let mut q = at(rho);
                        for _ in 0..2 {
                            let chord = norm(sub(q, e.centre));
                            if chord > 0.0 {
                                rho *= r / chord;
                                q = at(rho);
                            }
                        }
                        q
                    })
                    .collect()
            };
            // The surface's area inside a ring: each fan triangle from the centre split
            // into 36, their corners moved onto the surface.
            let area_inside = |points: &[P3]| -> f64 {
                const M: usize = 6;
                let mut total = 0.0;
                for k in 0..points.len() {
                    let (b, c) = (points[k], points[(k + 1) % points.len()]);
                    let at = |i: usize, j: usize| {
                        let (u, v) = (i as f64 / M as f64, j as f64 / M as f64);
                        level_set.query([0, 1, 2].map(|m| centre[m] + u * (b[m] - centre[m]) + v * (c[m] - centre[m]))).1
                    };
                    let grid: Vec<Vec<P3>> = (0..=M).map(|i| (0..=M - i).map(|j| at(i, j)).collect()).collect();
                    let tri = |p: P3, q: P3, r: P3| 0.5 * norm(cross(sub(q, p), sub(r, p)));
                    for i in 0..M {
                        for j in 0..M - i {
                            total += tri(grid[i][j], grid[i + 1][j], grid[i][j + 1]);
                            if j + 1 < M - i {
                                total += tri(grid[i + 1][j], grid[i + 1][j + 1], grid[i][j + 1]);
                            }
                        }
                    }
                }
                total
            };
            let disc = std::f64::consts::PI * e.radius * e.radius;
            let mut r = e.radius * (step / step.sin()).sqrt();
            let mut points = ring(r, 0.0);
            for _ in 0..3 {
                let a = area_inside(&points);
                if a <= 0.0 {
                    break;
                }
                r *= (disc / a).sqrt();
                points = ring(r, 0.0);
            }
            let shifted = ring(r, 0.5 * step);
            Outline { id: e.id, centre: e.centre, radius: e.radius, points, shifted }
        })
        .collect()
}
