//! The spring's force law, shared by the pairs' first iterations and the edges' after them.

use crate::geometry::vec3::P3;

/// The spring's force law: a spring of rest length `l0` whose ends are `l` apart along `d`
/// (from the other end) adds (l0 − l) d / l to the force, if compressed.
pub fn push(f: &mut P3, d: P3, l: f64, l0: f64) {
    if l < l0 && l > 0.0 {
        let s = (l0 - l) / l;
        for k in 0..3 {
            f[k] += s * d[k];
        }
    }
}
