//! Edge lengths asked for round given places: where the remeshed surface strayed from the
//! scan, the next remesh makes its edges there half as long, growing back at a gradient
//! of one half away from each place.

use crate::geometry::vec3::{norm, sub, P3};
use crate::hash::HashMap;

/// How fast the asked length grows away from a place (mm per mm).
const GROWTH: f64 = 0.5;

/// Places with the edge length each asks for, on a grid of cells of `reach` (past which a
/// place asks for no less than the surface's h anyway).
pub struct LocalSizes {
    reach: f64,
    cells: HashMap<[i64; 3], Vec<(P3, f64)>>,
    /// How many times places were added.
    pub rounds: usize,
    /// How many places were kept, over all rounds.
    pub places: usize,
}

impl LocalSizes {
    /// No places yet; `h` is the surface's edge length.
    pub fn new(h: f64) -> LocalSizes {
        LocalSizes { reach: h / GROWTH, cells: HashMap::default(), rounds: 0, places: 0 }
    }

    /// Whether no place asks for anything.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    fn cell(&self, x: P3) -> [i64; 3] {
        x.map(|c| (c / self.reach).floor() as i64)
    }

    /// The edge length asked for at `x`: infinite where no place is near.
    pub fn at(&self, x: P3) -> f64 {
        let c = self.cell(x);
        let mut least = f64::INFINITY;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.cells.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                        for &(q, s) in list {
                            least = least.min(s + GROWTH * norm(sub(x, q)));
                        }
                    }
                }
            }
        }
        least
    }

    /// Asks for half of the length asked so far (`size(x)`, or a place's ask if less) at
    /// each place `x` of `strays`, one place standing for all within a quarter of its
    /// reach's growth; returns how many places were kept.
    pub fn add(&mut self, strays: &[P3], size: &dyn Fn(P3) -> f64) -> usize {
        self.rounds += 1;
        // The asks from before this round, so that places added now do not halve each other.
        let wants: Vec<f64> = strays.iter().map(|&x| 0.5 * size(x).min(self.at(x))).collect();
        let mut added = 0;
        for (&x, &want) in strays.iter().zip(&wants) {
            if self.at(x) <= want * (1.0 + 0.25 * GROWTH) {
                continue;
            }
            let c = self.cell(x);
            self.cells.entry(c).or_default().push((x, want));
            added += 1;
        }
        self.places += added;
        added
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_place_asks_for_half_its_size_and_the_ask_grows_away_from_it() {
        let mut sizes = LocalSizes::new(2.0);
        assert!(sizes.is_empty() && sizes.at([0.0; 3]).is_infinite());
        let added = sizes.add(&[[0.0; 3], [0.01, 0.0, 0.0], [10.0, 0.0, 0.0]], &|_| 1.0);
        assert_eq!(added, 2, "the second place is within reach of the first");
        assert_eq!(sizes.at([0.0; 3]), 0.5);
        assert!((sizes.at([1.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
        // Past the reach (h / GROWTH = 4 cells' worth) nothing is asked.
        assert!(sizes.at([5.0, 30.0, 0.0]).is_infinite());
        // A second round halves again where it strays again.
        sizes.add(&[[0.0; 3]], &|x| sizes_at_half(x));
        fn sizes_at_half(_: P3) -> f64 {
            0.5
        }
        assert_eq!(sizes.at([0.0; 3]), 0.25);
        assert_eq!(sizes.rounds, 2);
    }
}
