//! Electrodes given by the user (a positions file or an electrodes.json) checked against
//! the surface they are for, before anything is made from them: a radius out of range, an
//! ID given twice, two electrodes on top of each other, or a centre far from the surface
//! each named by ID, instead of a mesher that hangs, runs out of memory or blames the
//! surface.

use crate::geometry::projector::Projector;
use crate::geometry::vec3::{norm, sub};
use crate::mesh::{Electrode, SurfaceMesh};

/// The radii a flat skin electrode may have (mm): the documented marker diameters, 1-50 mm.
pub const RADIUS_RANGE: (f64, f64) = (0.5, 25.0);

/// How far a given centre may lie from the surface: a diameter, or 5 % of the surface's
/// size if that is more (a digitiser's positions sit on the electrodes, a few mm off).
pub fn off_surface_limit(radius: f64, extent: f64) -> f64 {
    (2.0 * radius).max(0.05 * extent)
}

/// Why a given electrode set cannot be used: [`check_set`], and each centre near the surface.
pub fn check_given(surface: &SurfaceMesh, electrodes: &[Electrode]) -> Result<(), String> {
    check_set(surface, electrodes)?;
    let Some((lo, hi)) = surface.bounding_box() else { return Err("the surface has no vertices".into()) };
    let extent = norm(sub(hi, lo));
    let on = Projector::new(&surface.v, &surface.f).ok_or("the surface has no triangles")?;
    for e in electrodes {
        let limit = off_surface_limit(e.radius, extent);
        // Outside the surface's box grown by the limit it is far whatever the projection
        // says (parry's answer for a centre at 1e308 is not a distance).
        let outside = (0..3).map(|k| (lo[k] - e.centre[k]).max(e.centre[k] - hi[k])).fold(0.0, f64::max);
        let d = if outside > limit { outside } else { on.project(e.centre).distance };
        // (NaN from a centre far beyond the surface counts as far.)
        if !(d <= limit) {
            return Err(format!(
                "electrode {} at ({:.1}, {:.1}, {:.1}) is {d:.1} mm from the surface, more than {limit:.1}: is it for this surface, and in its units?",
                e.id, e.centre[0], e.centre[1], e.centre[2]
            ));
        }
    }
    Ok(())
}

/// Why a set of electrodes cannot be used on `surface`, their centres aside: a radius out
/// of range, an ID given twice, two that overlap (centres already snapped onto the surface
/// need no more).
pub fn check_set(surface: &SurfaceMesh, electrodes: &[Electrode]) -> Result<(), String> {
    let Some((lo, hi)) = surface.bounding_box() else { return Err("the surface has no vertices".into()) };
    let extent = norm(sub(hi, lo));
    for e in electrodes {
        if !e.centre.iter().chain(&e.normal).all(|x| x.is_finite()) {
            return Err(format!("electrode {} has a centre or normal that is not finite: {:?}, {:?}", e.id, e.centre, e.normal));
        }
        let (least, most) = RADIUS_RANGE;
        if !(least..=most).contains(&e.radius) {
            return Err(format!(
                "electrode {} has radius {} mm, outside {least}-{most} mm (diameters 1-50 mm): is it a diameter, or in other units?",
                e.id, e.radius
            ));
        }
        if e.radius > 0.25 * extent {
            return Err(format!("electrode {} has radius {} mm, more than a quarter of the surface's size ({extent:.1} mm across): are the surface and the electrodes in the same units?", e.id, e.radius));
        }
    }
    let mut ids: Vec<u32> = electrodes.iter().map(|e| e.id).collect();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!("electrode ID {} is given twice: each electrode needs its own ID", w[0]));
    }
    // Overlapping electrodes would share faces; their areas and groups would be wrong.
    for (i, a) in electrodes.iter().enumerate() {
        for b in &electrodes[i + 1..] {
            let d = norm(sub(a.centre, b.centre));
            if d < a.radius + b.radius {
                return Err(format!(
                    "electrodes {} and {} overlap: their centres are {d:.2} mm apart, less than their radii's sum {:.2} mm: give each electrode once, and check their radii",
                    a.id,
                    b.id,
                    a.radius + b.radius
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> SurfaceMesh {
        SurfaceMesh::new(vec![[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 100.0, 0.0], [0.0, 100.0, 0.0]], vec![[0, 1, 2], [0, 2, 3]])
    }

    fn at(id: u32, x: f64, y: f64, z: f64, radius: f64) -> Electrode {
        Electrode { id, code: String::new(), centre: [x, y, z], normal: [0.0, 0.0, 1.0], radius, confidence: 1.0 }
    }

    #[test]
    fn each_fault_is_named_by_its_electrode() {
        let s = square();
        assert_eq!(check_given(&s, &[at(1, 20.0, 20.0, 0.0, 5.0), at(2, 60.0, 60.0, 1.0, 5.0)]), Ok(()));
        let fault = |set: &[Electrode], want: &[&str]| {
            let e = check_given(&s, set).expect_err(&format!("{:?}", set.iter().map(|e| (e.id, e.centre, e.radius)).collect::<Vec<_>>()));
            assert!(want.iter().all(|w| e.contains(w)), "{e}");
        };
        fault(&[at(1, 20.0, 20.0, 0.0, 5.0), at(7, 60.0, 60.0, 0.0, 0.0)], &["electrode 7", "radius 0"]);
        fault(&[at(3, 20.0, 20.0, 0.0, 1e15)], &["electrode 3", "radius"]);
        fault(&[at(3, 20.0, 20.0, 0.0, f64::NAN)], &["electrode 3"]);
        fault(&[at(4, 20.0, 20.0, 0.0, 5.0), at(4, 60.0, 60.0, 0.0, 5.0)], &["ID 4", "twice"]);
        fault(&[at(4, 20.0, 20.0, 0.0, 5.0), at(5, 24.0, 20.0, 0.0, 5.0)], &["electrodes 4 and 5 overlap"]);
        fault(&[at(6, 20.0, 20.0, 30.0, 5.0)], &["electrode 6", "30.0 mm from the surface"]);
        fault(&[at(6, 1e308, 20.0, 0.0, 5.0)], &["electrode 6"]);
    }
}
