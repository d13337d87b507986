//! sRGB → CIELAB (D65) and the CIE76 colour difference ΔE*ab, used by region growing's
//! colour criterion (seed 002 §4.2.2 compares point colours; Ashlar compares them in
//! CIELAB so the threshold means roughly the same perceived difference everywhere).
//!
//! Formulas (IEC 61966-2-1 sRGB; CIE 15:2004 for L*a*b*):
//! - linearise: `c ≤ 0.04045 → c / 12.92`, else `((c + 0.055) / 1.055)^2.4`;
//! - `XYZ = M · rgb_lin` with the sRGB D65 matrix below;
//! - `f(t) = t^(1/3)` for `t > (6/29)³`, else `t / (3 (6/29)²) + 4/29`;
//! - `L* = 116 f(Y/Yn) − 16`, `a* = 500 (f(X/Xn) − f(Y/Yn))`, `b* = 200 (f(Y/Yn) − f(Z/Zn))`
//!   with the D65 white `(Xn, Yn, Zn) = (0.95047, 1, 1.08883)`.
//! - ΔE*ab (CIE76) is the Euclidean distance in L*a*b*.

use std::sync::LazyLock;

/// A CIELAB colour `[L*, a*, b*]`.
pub type Lab = [f32; 3];

/// sRGB → linear RGB for every 8-bit value, computed once.
static SRGB_TO_LINEAR: LazyLock<[f32; 256]> = LazyLock::new(|| {
    let mut table = [0.0; 256];
    for (i, value) in table.iter_mut().enumerate() {
        let c = i as f64 / 255.0;
        let linear = if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        };
        *value = linear as f32;
    }
    table
});

/// The sRGB (D65) → XYZ matrix of IEC 61966-2-1, rows X, Y, Z, each divided by the white
/// point component so that white maps to (1, 1, 1).
const RGB_TO_XYZ_OVER_WHITE: [[f32; 3]; 3] = [
    [
        0.412_456_4 / 0.950_47,
        0.357_576_1 / 0.950_47,
        0.180_437_5 / 0.950_47,
    ],
    [0.212_672_9, 0.715_152_2, 0.072_175_0],
    [
        0.019_333_9 / 1.088_83,
        0.119_192 / 1.088_83,
        0.950_304_1 / 1.088_83,
    ],
];

/// `∛t` for positive normal `t`: Kahan's exponent-thirding bit guess (within 4 %), then two
/// Halley steps `y ← y (y³ + 2t) / (2y³ + t)`, each cubing the relative error — a few
/// times cheaper than libm's `cbrtf`, which growth calls for every point.
fn cbrt_positive(t: f32) -> f32 {
    let mut y = f32::from_bits(t.to_bits() / 3 + 709_921_077);
    for _ in 0..2 {
        let y3 = y * y * y;
        y *= (y3 + 2.0 * t) / (2.0 * y3 + t);
    }
    y
}

/// CIE's companding function `f(t)` of the L*a*b* definition.
fn lab_f(t: f32) -> f32 {
    const DELTA: f32 = 6.0 / 29.0;
    if t > DELTA * DELTA * DELTA {
        cbrt_positive(t)
    } else {
        t / (3.0 * DELTA * DELTA) + 4.0 / 29.0
    }
}

/// Converts an 8-bit sRGB colour to CIELAB under D65.
pub fn srgb_to_lab(rgb: [u8; 3]) -> Lab {
    let table = &*SRGB_TO_LINEAR;
    let linear = rgb.map(|c| table[usize::from(c)]);
    let [fx, fy, fz] = RGB_TO_XYZ_OVER_WHITE
        .map(|row| lab_f(row[0] * linear[0] + row[1] * linear[1] + row[2] * linear[2]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// The CIE76 colour difference ΔE*ab between two CIELAB colours.
pub fn delta_e76(a: Lab, b: Lab) -> f32 {
    delta_e76_squared(a, b).sqrt()
}

/// The squared CIE76 difference (cheaper when only comparing against a threshold).
pub fn delta_e76_squared(a: Lab, b: Lab) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_lab(rgb: [u8; 3], expected: [f32; 3]) {
        let lab = srgb_to_lab(rgb);
        for axis in 0..3 {
            assert!(
                (lab[axis] - expected[axis]).abs() < 0.02,
                "{rgb:?}: got {lab:?}, expected {expected:?}"
            );
        }
    }

    #[test]
    fn primaries_and_greys_match_published_values() {
        // Reference values: Bruce Lindbloom's CIE colour calculator (sRGB, D65, no
        // adaptation), the same numbers easyrgb.com publishes.
        assert_lab([255, 0, 0], [53.24, 80.09, 67.20]);
        assert_lab([0, 255, 0], [87.73, -86.18, 83.18]);
        assert_lab([0, 0, 255], [32.30, 79.19, -107.86]);
        assert_lab([255, 255, 255], [100.0, 0.0, 0.0]);
        assert_lab([0, 0, 0], [0.0, 0.0, 0.0]);
        // Mid grey sRGB 128 has Y = 0.2158605, L* = 53.585 (hand-derived from the formulas).
        assert_lab([128, 128, 128], [53.59, 0.0, 0.0]);
    }

    #[test]
    fn fast_cube_root_matches_libm() {
        let mut t = (6.0f32 / 29.0).powi(3);
        while t < 1.2 {
            let (fast, exact) = (cbrt_positive(t), t.cbrt());
            // Within a relative 4e-7 (f32 rounding of the Halley steps).
            assert!(
                (fast - exact).abs() <= 4e-7 * exact,
                "{t}: {fast} vs {exact}"
            );
            t *= 1.001;
        }
    }

    #[test]
    fn delta_e_is_euclidean_in_lab() {
        assert!((delta_e76([50.0, 10.0, -10.0], [53.0, 14.0, -10.0]) - 5.0).abs() < 1e-6);
        let red = srgb_to_lab([255, 0, 0]);
        assert_eq!(delta_e76(red, red), 0.0);
    }
}
