//! Optimal Delaunay triangulation smoothing (Chen and Holst 2004; Alliez et al. 2005): each
//! interior node moves to the mean of the circumcentres of the tets round it, weighted by
//! their volume and density (ρ = h⁻ᵏ, so the nodes keep the spacing h(x) asks for), then the
//! nodes are triangulated again (Delaunay) if a move turned a tet over; repeated, and
//! triangulated after the last. This is the minimiser of the
//! triangulation's interpolation error of |x|² for the node's star, and it takes the spring
//! mesher's equilibrium on to better shaped tets, above all next to a fixed boundary.

use rayon::prelude::*;

use crate::geometry::level_set::LevelSet;
use crate::geometry::vec3::{sq, sub};
use crate::volume::boundary::faces::on_boundary;
use crate::volume::incidence::Stars;
use crate::volume::quality::{circumcentre_numerator, volume};
use crate::volume::sizing::Sizing;

use crate::geometry::vec3::P3;

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OdtReport {
    pub iterations: usize,
    /// Largest move of the last iteration, as a share of the local h.
    pub last_move: f64,
}

/// Volume times circumcentre of tet (a, b, c, d), and its volume: |T|·o = |T|·a + n / 12
/// (n from `circumcentre_numerator`), so a flat tet adds nearly nothing however far away its
/// circumcentre.
fn weighted_circumcentre(a: P3, b: P3, c: P3, d: P3) -> (P3, f64) {
    let vol = volume(a, b, c, d);
    let n = circumcentre_numerator(a, b, c, d);
    (std::array::from_fn(|k| vol * a[k] + n[k] / 12.0), vol)
}

/// The density's power: ρ = h⁻³ (on the phantom, mean radius ratio 0.861 against 0.855 for
/// h⁻⁵ and 0.810 for a uniform density, which crowds the nodes out of the fine places).
const DENSITY_POWER: f64 = 3.0;
/// No node is moved to within this share of h from the surface.
const MARGIN: f64 = 0.3;

/// Moves the free interior nodes of `(p, t)` (`frozen[i]` nodes and nodes on the boundary
/// stay) `iterations` times. `retriangulate` gives the domain's tets of the moved nodes,
/// and which nodes are on their boundary if it knows (else they are found from the tets);
/// `on_boundary_now`, if known, says which are on the boundary of `t` to begin with, and
/// `depth` is a lower bound of each node's distance inside to begin with (0: not known).
pub fn odt_smooth<E>(
    level_set: &LevelSet,
    sizing: &Sizing,
    p: &mut [P3],
    t: &mut Vec<[u32; 4]>,
    frozen: &[bool],
    iterations: usize,
    on_boundary_now: Option<Vec<bool>>,
    mut depth: Vec<f64>,
    retriangulate: &mut dyn FnMut(&[P3]) -> Result<(Vec<[u32; 4]>, Option<Vec<bool>>), E>,
) -> Result<OdtReport, E> {
    let mut last_move = 0.0;
    let mut done = 0;
    assert_eq!(depth.len(), p.len(), "odt_smooth: one depth per node");
    let mut triangulations = 0;
    // The tets round each node and the nodes on the boundary of the tets (found again only
    // when the tets change).
    let mut stars = Stars::new(p.len(), t);
    let mut boundary = on_boundary_now.unwrap_or_else(|| on_boundary(p.len(), t, &stars));
    // h at each node: a tet's is the mean of its corners' (h grows linearly, within its
    // gradient limit), a lookup per node rather than per tet. A moved node's is the one
    // found at its target.
    let mut node_h: Vec<f64> = p.par_iter().map(|&x| sizing.at(x)).collect();
    for _ in 0..iterations {
        done += 1;
        let parts: Vec<(P3, f64)> = t
            .par_iter()
            .map(|tet| {
                let [a, b, c, d] = tet.map(|i| p[i as usize]);
                let (vc, vol) = weighted_circumcentre(a, b, c, d);
                let h = 0.25 * tet.iter().map(|&i| node_h[i as usize]).sum::<f64>();
                let rho = h.powf(-DENSITY_POWER);
                (vc.map(|x| rho * x), rho * vol)
            })
            .collect();
        // Each node sums its own tets' parts, in the tets' order.
        let sum: Vec<(P3, f64)> = (0..p.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| {
                let mut s = ([0.0f64; 3], 0.0f64);
                for &j in stars.of(i) {
                    let (vc, w) = parts[j as usize];
                    for k in 0..3 {
                        s.0[k] += vc[k];
                    }
                    s.1 += w;
                }
                s
            })
            .collect();
        let moves: Vec<Option<(P3, f64, f64, f64)>> = (0..p.len())
            .into_par_iter()
            .map(|i| {
                if frozen[i] || boundary[i] || sum[i].1 <= 0.0 {
                    return None;
                }
                let target = sum[i].0.map(|x| x / sum[i].1);
                let h = sizing.at(target);
                // The distance is 1-Lipschitz: a target nearer the node than the node's
                // depth less the margin is inside without asking the level set.
                let bound = depth[i] - sq(sub(target, p[i])).sqrt();
                let inside = if bound > MARGIN * h { bound } else { -level_set.distance(target) };
                if inside < MARGIN * h {
                    return None;
                }
                Some((target, sq(sub(target, p[i])).sqrt() / h, inside, h))
            })
            .collect();
        last_move = 0.0;
        for (i, m) in moves.into_iter().enumerate() {
            if let Some((q, share, inside, h)) = m {
                p[i] = q;
                depth[i] = inside;
                node_h[i] = h;
                last_move = f64::max(last_move, share);
            }
        }
        // The nodes move on in the same tets unless a move turned one over (the first two
        // or three iterations, whose moves are the largest), and are triangulated after the
        // last. Triangulated every other iteration as well, phantom seeds 1-6 at 10k-13k
        // nodes had a mean radius ratio 0.0003 higher on average (at most 0.0007), with 8
        // triangulations instead of 4 at 50k nodes (ODT 0.53 s against 0.32 s; every
        // iteration took 25-30 % more than every other, for the same mean). The ball's mean
        // is the same.
        let turned = || {
            t.par_iter().any(|x| {
                let [a, b, c, d] = x.map(|i| p[i as usize]);
                crate::geometry::predicates::orient(a, b, c, d) <= 0
            })
        };
        if done == iterations || turned() {
            let (tets, on) = retriangulate(p)?;
            *t = tets;
            triangulations += 1;
            if done < iterations {
                stars = Stars::new(p.len(), t);
                boundary = on.unwrap_or_else(|| on_boundary(p.len(), t, &stars));
            }
        }
    }
    log::debug!("odt: {done} iterations, {triangulations} triangulations");
    Ok(OdtReport { iterations: done, last_move })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_circumcentre_is_volume_times_the_equidistant_point() {
        let (a, b, c, d) = ([0.3, -0.2, 0.1], [2.0, 0.1, 0.0], [0.4, 1.7, 0.2], [0.1, 0.3, 1.9]);
        let (vc, vol) = weighted_circumcentre(a, b, c, d);
        assert!((vol - volume(a, b, c, d)).abs() < 1e-12);
        let centre = vc.map(|x| x / vol);
        let r: Vec<f64> = [a, b, c, d].iter().map(|&x| sq(sub(x, centre)).sqrt()).collect();
        assert!(r.iter().all(|x| (x - r[0]).abs() < 1e-12), "{r:?}");
    }
}
