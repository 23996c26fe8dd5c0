//! Current patterns, as EIDORS's `mk_stim_patterns(N, 1, [0 k], ..., I)` makes them:
//! pattern j draws the current out through electrode j and drives it in through electrode
//! j + k (cyclic, in the order of electrodes.json): −I at j, +I at j + k.

/// Which electrode pairs drive the current.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Pattern {
    /// Neighbours: j and j + 1.
    #[default]
    Adjacent,
    /// Opposites: j and j + N/2.
    Opposite,
}

/// The N patterns of `pattern` on `n` electrodes, current `current` (A).
pub fn currents(pattern: Pattern, n: usize, current: f64) -> Vec<Vec<f64>> {
    let skip = match pattern {
        Pattern::Adjacent => 1,
        Pattern::Opposite => (n / 2).max(1),
    };
    (0..n)
        .map(|j| {
            let mut p = vec![0.0; n];
            if n > 1 {
                p[j] -= current;
                p[(j + skip) % n] += current;
            }
            p
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_follow_eidors() {
        let p = currents(Pattern::Adjacent, 4, 1e-3);
        assert_eq!(p[0], vec![-1e-3, 1e-3, 0.0, 0.0]);
        assert_eq!(p[3], vec![1e-3, 0.0, 0.0, -1e-3]);
        let q = currents(Pattern::Opposite, 4, 1.0);
        assert_eq!(q[1], vec![0.0, -1.0, 0.0, 1.0]);
        assert!(p.iter().chain(&q).all(|x| x.iter().sum::<f64>().abs() < 1e-15));
    }
}
