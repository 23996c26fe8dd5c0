//! The few 3-vector operations the stages share, on plain `[f64; 3]`.

/// A point or vector in 3D.
pub type P3 = [f64; 3];

/// a − b.
pub fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Dot product.
pub fn dot(a: P3, b: P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
pub fn cross(a: P3, b: P3) -> P3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Squared length.
pub fn sq(a: P3) -> f64 {
    dot(a, a)
}

/// Length.
pub fn norm(a: P3) -> f64 {
    dot(a, a).sqrt()
}

/// `a` scaled to length 1.
pub fn normalise(a: P3) -> P3 {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}
