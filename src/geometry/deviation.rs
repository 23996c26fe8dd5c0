//! The deviation map: how far each point of a surface made from a scan lies from the scan,
//! where it stands for the scan (not over a cap or a filled hole). The fixer's distance
//! check and the deviation arrays of fixed.vtp and boundary.vtp are this one measure.

use rayon::prelude::*;
use serde::Serialize;

use crate::geometry::projector::Projector;
use crate::geometry::vec3::P3;

/// The distance to `scan` of each probe for which `over_scan` holds; NaN for the others.
pub fn deviation(probes: &[P3], over_scan: &(dyn Fn(P3) -> bool + Sync), scan: &Projector) -> Vec<f64> {
    probes.par_iter().map(|&p| if over_scan(p) { scan.project(p).distance } else { f64::NAN }).collect()
}

/// What a surface made from a scan is measured against: the scan, and the fixed surface
/// with its triangles' deviations (NaN over a cap or a filled hole).
pub struct ScanReference<'a> {
    /// The scan's closest points.
    pub scan: &'a Projector,
    /// The fixed surface's closest points.
    pub fixed: &'a Projector,
    /// The fixed surface's triangles.
    pub fixed_f: &'a [[u32; 3]],
    /// The deviation at each fixed vertex and each fixed triangle's centre.
    pub fixed_at_vertices: &'a [f64],
    #[allow(missing_docs)]
    pub fixed_at_triangles: &'a [f64],
}

/// The deviation of `points` of a surface remade from the fixed one (the mesh boundary):
/// measured where the fixed triangle under a point stands wholly for the scan (its corners
/// and centre measured; one next to a filled hole may reach over the hole).
pub fn deviation_from(reference: &ScanReference, points: &[P3]) -> Vec<f64> {
    let over_scan = |p: P3| {
        let t = reference.fixed.project(p).triangle;
        let measured = |d: Option<&f64>| d.is_some_and(|d| !d.is_nan());
        measured(reference.fixed_at_triangles.get(t)) && reference.fixed_f.get(t).is_some_and(|c| c.iter().all(|&i| measured(reference.fixed_at_vertices.get(i as usize))))
    };
    deviation(points, &over_scan, reference.scan)
}

/// Bins of the deviation histogram, each a tenth of the allowance wide; the last holds
/// everything beyond.
pub const BINS: usize = 20;

/// The deviation map in a few numbers (report.json, fix.json, report.html).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct DeviationSummary {
    /// The largest distance, and where.
    pub max: f64,
    /// Where the largest is.
    pub at: P3,
    /// The mean over the points measured.
    pub mean: f64,
    /// Points measured (those over the scan).
    pub probes: usize,
    /// The allowance the fixer holds the surface to (0.1 h + 4σ).
    pub allowed: f64,
    /// Width of each bin of `histogram` (a tenth of `allowed`).
    pub bin_width: f64,
    /// Points per bin from 0; the last bin holds the rest.
    pub histogram: Vec<usize>,
}

/// The summary of the measured points of `values` (NaN ones skipped), in their order.
pub fn summarize(values: &[f64], points: &[P3], allowed: f64) -> DeviationSummary {
    let bin_width = allowed / 10.0;
    let mut s = DeviationSummary { allowed, bin_width, histogram: vec![0; BINS], ..Default::default() };
    let mut sum = 0.0;
    for (&d, &p) in values.iter().zip(points) {
        if d.is_nan() {
            continue;
        }
        if d > s.max {
            (s.max, s.at) = (d, p);
        }
        sum += d;
        s.probes += 1;
        let bin = if bin_width > 0.0 { (d / bin_width) as usize } else { BINS - 1 };
        s.histogram[bin.min(BINS - 1)] += 1;
    }
    s.mean = if s.probes == 0 { 0.0 } else { sum / s.probes as f64 };
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_skips_what_is_not_over_the_scan() {
        // Bins of 0.01: 0.005 in the first, 0.055 in the sixth, 0.25 beyond the last.
        let values = [0.005, f64::NAN, 0.25, 0.055];
        let points = [[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
        let s = summarize(&values, &points, 0.1);
        assert_eq!((s.max, s.at, s.probes), (0.25, [2.0, 0.0, 0.0], 3));
        assert!((s.mean - 0.31 / 3.0).abs() < 1e-15, "{}", s.mean);
        assert_eq!((s.histogram[0], s.histogram[5], s.histogram[BINS - 1]), (1, 1, 1));
    }

    #[test]
    fn a_unit_sphere_lies_its_radius_minus_one_from_a_sphere_inside_it() {
        let inner = crate::geometry::icosphere::icosphere(1.0, 4);
        let scan = Projector::new(&inner.v, &inner.f).expect("triangles");
        let probes: Vec<P3> = inner.v.iter().map(|p| p.map(|x| 1.1 * x)).collect();
        let d = deviation(&probes, &|p| p[2] > 0.0, &scan);
        for (x, p) in d.iter().zip(&probes) {
            if p[2] > 0.0 {
                assert!((x - 0.1).abs() < 1e-12, "{x}");
            } else {
                assert!(x.is_nan());
            }
        }
    }
}
