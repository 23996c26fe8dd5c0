//! Target edge length h(x): h under the electrodes, growing with a limited gradient to
//! ratio·h away from them (the paper's 1:3), uniform h when there are no electrodes.

type P3 = [f64; 3];

#[derive(Debug, Clone, PartialEq)]
pub struct Sizing {
    pub h: f64,
    pub ratio: f64,
    /// Growth of h per unit distance from an electrode's edge.
    pub gradient: f64,
    /// Electrode centres and radii.
    pub electrodes: Vec<(P3, f64)>,
}

impl Sizing {
    pub fn new(h: f64, ratio: f64, electrodes: Vec<(P3, f64)>) -> Sizing {
        Sizing { h, ratio: ratio.max(1.0), gradient: 0.3, electrodes }
    }

    pub fn at(&self, x: P3) -> f64 {
        if self.electrodes.is_empty() {
            return self.h;
        }
        let gap = self
            .electrodes
            .iter()
            .map(|(c, r)| (((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt() - r).max(0.0))
            .fold(f64::MAX, f64::min);
        (self.h + self.gradient * gap).min(self.ratio * self.h)
    }

    /// The smallest and largest target lengths.
    pub fn range(&self) -> (f64, f64) {
        if self.electrodes.is_empty() { (self.h, self.h) } else { (self.h, self.ratio * self.h) }
    }
}
