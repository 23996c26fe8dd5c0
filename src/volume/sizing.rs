//! Target edge length h(x): h under the electrodes and along sharp creases, growing with a
//! limited gradient to ratio·h away from them (the paper's 1:3); uniform h when there is
//! nothing to refine. Tabulated on a grid once, so a lookup is a trilinear interpolation.

type P3 = [f64; 3];

#[derive(Debug, Clone, PartialEq)]
pub struct Sizing {
    pub h: f64,
    pub ratio: f64,
    /// Growth of h per unit distance from a refined place.
    pub gradient: f64,
    /// Places that want a finer size: centre, radius within which the size holds, and the
    /// size there (electrodes and creases want h; curved places what their curvature asks).
    pub sources: Vec<(P3, f64, f64)>,
    grid: Option<Grid>,
}

#[derive(Debug, Clone, PartialEq)]
struct Grid {
    lo: P3,
    step: f64,
    n: [usize; 3],
    values: Vec<f64>,
}

impl Sizing {
    /// Sizing refined to h round `sources` (centre, radius).
    pub fn new(h: f64, ratio: f64, sources: Vec<(P3, f64)>) -> Sizing {
        Sizing { h, ratio: ratio.max(1.0), gradient: 0.3, sources: sources.into_iter().map(|(c, r)| (c, r, h)).collect(), grid: None }
    }

    /// Adds places that want size `size` (at least h/3: a tight curve such as the nipple's
    /// tip may need less than h to stay within 0.1 h of the surface) within `radius` of `centre`.
    pub fn with_sources(mut self, more: impl IntoIterator<Item = (P3, f64, f64)>) -> Sizing {
        let floor = self.h / 3.0;
        self.sources.extend(more.into_iter().map(|(c, r, s)| (c, r, s.max(floor))));
        self
    }

    /// Tabulates h over `bbox` at spacing h (exact lookups remain available via `direct`).
    pub fn tabulated(mut self, bbox: (P3, P3)) -> Sizing {
        if self.sources.is_empty() || self.ratio == 1.0 {
            return self;
        }
        // Sources closer together than a grid step add nothing but time.
        let step0 = self.h;
        let mut seen = std::collections::HashMap::new();
        for (c, r, size) in std::mem::take(&mut self.sources) {
            let key = c.map(|x| (x / step0).floor() as i64);
            let e = seen.entry(key).or_insert((c, r, size));
            if size < e.2 || r > e.1 {
                *e = (c, r.max(e.1), size.min(e.2));
            }
        }
        let mut sources: Vec<(P3, f64, f64)> = seen.into_values().collect();
        sources.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
        self.sources = sources;
        let step = self.h;
        let lo = bbox.0.map(|x| x - 2.0 * step);
        let n: [usize; 3] = std::array::from_fn(|k| ((bbox.1[k] - bbox.0[k]) / step).ceil() as usize + 5);
        use rayon::prelude::*;
        let values: Vec<f64> = (0..n[0] * n[1] * n[2])
            .into_par_iter()
            .map(|i| {
                let (x, y, z) = (i % n[0], (i / n[0]) % n[1], i / (n[0] * n[1]));
                self.direct([lo[0] + x as f64 * step, lo[1] + y as f64 * step, lo[2] + z as f64 * step])
            })
            .collect();
        self.grid = Some(Grid { lo, step, n, values });
        self
    }

    /// h(x) from the sources themselves.
    pub fn direct(&self, x: P3) -> f64 {
        if self.sources.is_empty() {
            return self.h;
        }
        self.sources
            .iter()
            .map(|(c, r, size)| size + self.gradient * (((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt() - r).max(0.0))
            .fold(self.ratio * self.h, f64::min)
    }

    pub fn at(&self, x: P3) -> f64 {
        let Some(g) = &self.grid else { return self.direct(x) };
        let f: [f64; 3] = std::array::from_fn(|k| ((x[k] - g.lo[k]) / g.step).clamp(0.0, (g.n[k] - 2) as f64));
        let i: [usize; 3] = f.map(|v| v as usize);
        let i = [i[0].min(g.n[0] - 2), i[1].min(g.n[1] - 2), i[2].min(g.n[2] - 2)];
        let t: [f64; 3] = std::array::from_fn(|k| f[k] - i[k] as f64);
        let at = |a: usize, b: usize, c: usize| g.values[(i[2] + c) * g.n[0] * g.n[1] + (i[1] + b) * g.n[0] + i[0] + a];
        let mut v = 0.0;
        for (a, wa) in [(0, 1.0 - t[0]), (1, t[0])] {
            for (b, wb) in [(0, 1.0 - t[1]), (1, t[1])] {
                for (c, wc) in [(0, 1.0 - t[2]), (1, t[2])] {
                    v += wa * wb * wc * at(a, b, c);
                }
            }
        }
        v
    }

    /// The smallest and largest target lengths.
    pub fn range(&self) -> (f64, f64) {
        if self.sources.is_empty() { (self.h, self.h) } else { (self.h, self.ratio * self.h) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grows_from_the_sources_and_the_table_agrees() {
        let s = Sizing::new(2.0, 3.0, vec![([0.0; 3], 5.0)]);
        assert_eq!(s.direct([3.0, 0.0, 0.0]), 2.0);
        assert!((s.direct([15.0, 0.0, 0.0]) - 5.0).abs() < 1e-12);
        assert_eq!(s.direct([100.0, 0.0, 0.0]), 6.0);
        let t = s.clone().tabulated(([-50.0; 3], [50.0; 3]));
        for x in [[1.0, 2.0, 3.0], [12.3, -4.0, 7.7], [40.0, 40.0, -40.0]] {
            assert!((t.at(x) - s.direct(x)).abs() < 0.3 * 2.0, "{x:?}: {} vs {}", t.at(x), s.direct(x));
        }
    }
}
