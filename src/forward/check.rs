//! The forward check of a finished mesh: are its adjacent-pattern voltages reciprocal, and
//! do they hold when every tet is split into eight? The change on refinement estimates the
//! discretisation error (P1's error falls about fourfold per halving of h, so the coarse
//! mesh's error is about 4/3 of the change).

use serde::Serialize;

use crate::forward::red_refinement::red_refinement;
use crate::forward::two_grid::solve_refined;
use crate::forward::{currents, Cem, CemError, Pattern};
use crate::mesh::EitModel;

/// The voltage error an EIT measurement tolerates: 0.1 %, a 60 dB signal-to-noise ratio.
pub const FINE_ENOUGH: f64 = 1e-3;

/// Patterns, evenly spread, solved on the refined model: its iterations take most of the
/// check's time (at the paper's size 18 s for all 32, against the mesher's 10 s).
pub const REFINED_PATTERNS: usize = 8;

/// report.json's `forward`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForwardCheck {
    /// Adjacent patterns of 1 mA, adjacent measurements, σ = 0.3 S/m, the model's z.
    pub patterns: usize,
    /// Of them, solved on the refined model too (evenly spread).
    pub refined_patterns: usize,
    /// max |M − Mᵀ| / max |M| of the adjacent transfer matrix M (pattern × measurement).
    pub reciprocity_error: f64,
    /// ‖M_refined − M‖ / ‖M_refined‖ (Frobenius) with every tet split into eight.
    pub refinement_change: f64,
    /// The measurement that changed most: electrodes (in electrodes.json's order, 1-based) and
    /// their marker IDs.
    pub most_changed_between: [usize; 2],
    pub most_changed_ids: [u32; 2],
    /// Tets of the refined model, and the conjugate-gradient iterations its solve took.
    pub refined_tets: usize,
    pub iterations: usize,
    /// One line for the user.
    pub verdict: String,
}

/// The adjacent measurements U_{k+1} − U_k of each pattern's electrode potentials.
fn adjacent(potentials: &[Vec<f64>]) -> Vec<Vec<f64>> {
    potentials.iter().map(|u| (0..u.len()).map(|k| u[(k + 1) % u.len()] - u[k]).collect()).collect()
}

/// Checks `model` at conductivity `sigma` (S/m).
pub fn forward_check(model: &EitModel, sigma: f64) -> Result<ForwardCheck, CemError> {
    let n = model.electrode_ids.len();
    let cem = Cem::new(model, &[sigma], model.z_contact)?;
    let patterns = currents(Pattern::Adjacent, n, 1e-3);
    let coarse = adjacent(&cem.solve(&patterns)?.into_iter().map(|s| s.electrodes).collect::<Vec<_>>());
    let most = coarse.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut asym = 0.0f64;
    for j in 0..n {
        for k in 0..n {
            asym = asym.max((coarse[j][k] - coarse[k][j]).abs());
        }
    }
    let (refined, parents) = red_refinement(model);
    let step = n.div_ceil(REFINED_PATTERNS.min(n));
    let chosen: Vec<usize> = (0..n).step_by(step).collect();
    let subset: Vec<Vec<f64>> = chosen.iter().map(|&j| patterns[j].clone()).collect();
    let (fine, iterations) = solve_refined(model, &cem, &refined, &parents, sigma, &subset)?;
    let fine = adjacent(&fine);
    let (mut diff, mut norm, mut worst, mut at) = (0.0, 0.0, 0.0f64, 0);
    for (f, &j) in chosen.iter().enumerate() {
        for k in 0..n {
            let d = fine[f][k] - coarse[j][k];
            diff += d * d;
            norm += fine[f][k] * fine[f][k];
            if d.abs() > worst {
                (worst, at) = (d.abs(), k);
            }
        }
    }
    let change = (diff / norm.max(f64::MIN_POSITIVE)).sqrt();
    let pair = [at + 1, (at + 1) % n + 1];
    let ids = [model.electrode_ids[at], model.electrode_ids[(at + 1) % n]];
    let verdict = if change <= FINE_ENOUGH {
        format!(
            "fine enough for EIT: the adjacent voltages change by {:.2} % when every tet is split into eight (goal: at most {} %)",
            100.0 * change,
            100.0 * FINE_ENOUGH
        )
    } else {
        format!(
            "the adjacent voltages change by {:.2} % when every tet is split into eight (goal: at most {} %): enough for time-difference EIT, where the model's error cancels to first order, not for absolute EIT at {} %; the largest change is between electrodes {} and {} (markers {} and {}), a smaller --h brings it down",
            100.0 * change,
            100.0 * FINE_ENOUGH,
            100.0 * FINE_ENOUGH,
            pair[0],
            pair[1],
            ids[0],
            ids[1]
        )
    };
    Ok(ForwardCheck {
        patterns: n,
        refined_patterns: chosen.len(),
        reciprocity_error: asym / most.max(f64::MIN_POSITIVE),
        refinement_change: change,
        most_changed_between: pair,
        most_changed_ids: ids,
        refined_tets: refined.tets.len(),
        iterations,
        verdict,
    })
}
