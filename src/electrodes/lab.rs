//! Colour spaces: sRGB bytes ↔ linear RGB ↔ CIELAB (D65).

/// sRGB byte to linear intensity in [0, 1].
pub fn to_linear(c: u8) -> f32 {
    let x = c as f32 / 255.0;
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// A 256-entry table of [`to_linear`], for per-pixel use.
pub fn linear_table() -> [f32; 256] {
    std::array::from_fn(|i| to_linear(i as u8))
}

/// Linear RGB to CIELAB (D65 white), `[L, a, b]`.
pub fn linear_to_lab(rgb: [f32; 3]) -> [f32; 3] {
    let [r, g, b] = rgb.map(|c| c.max(0.0));
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    let f = |t: f32| if t > 0.008856 { t.cbrt() } else { 7.787 * t + 16.0 / 116.0 };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

pub fn srgb_to_lab(c: [u8; 3]) -> [f32; 3] {
    linear_to_lab(c.map(to_linear))
}

/// Squared CIE76 colour difference.
pub fn delta_e2(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        let white = srgb_to_lab([255, 255, 255]);
        assert!((white[0] - 100.0).abs() < 0.1 && white[1].abs() < 0.1 && white[2].abs() < 0.1);
        let red = srgb_to_lab([255, 0, 0]);
        assert!((red[0] - 53.24).abs() < 0.2 && (red[1] - 80.09).abs() < 0.3 && (red[2] - 67.20).abs() < 0.3, "{red:?}");
        assert_eq!(srgb_to_lab([0, 0, 0])[0], 0.0);
    }
}
