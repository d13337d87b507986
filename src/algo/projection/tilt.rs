//! How obliquely a camera sees a point's surface, as the tangent of the angle θ between
//! the surface normal and the viewing ray, packed into the low bits of the depth grid's
//! range cells.
//!
//! A surface seen at θ changes its range by `s · tan θ` across a lateral distance `s`, so
//! the nearest splat over a cell can lie that much in front of the cell's own surface: the
//! depth test's tolerance grows with `tan θ` (see the parent module). Each cell keeps the
//! tilt of the point that set its front, so a point is tested with the smaller of its own
//! tilt and the front's: a surface seen obliquely does not hide itself, while a frontal
//! occluder still hides an oblique surface behind it, and an oblique occluder a frontal one.
//!
//! The code is `round(63 · ln(1 + tan θ) / ln(1 + TAN_MAX))` in six bits; a range's lowest
//! six mantissa bits give way to it, which moves the range by under 8 parts per million.

use std::sync::LazyLock;

/// Bits of a depth cell that hold the tilt code.
pub const TILT_BITS: u32 = 6;

/// Mask of those bits.
pub const TILT_MASK: u32 = (1 << TILT_BITS) - 1;

/// Largest tangent coded (88°): more grazing views count as this.
pub const TAN_MAX: f32 = 32.0;

/// Equal slices of the cosine's range [0, 1] with a code each: the codes' limits lie at
/// least 0.0019 apart (closest at grazing angles), so a slice of 1/1024 holds at most one.
const SLICES: usize = 1024;

/// The tangent of every code, and the cosines at which the codes change: the tilt is
/// coded for every point splatted and tested, where a logarithm and an exponential each
/// would cost more than the rest of the test, and a search among the limits a fifth of
/// the mapping.
struct Codes {
    tan: [f32; 1 << TILT_BITS],
    /// `cos_limits[k]`: the cosine between codes `k` and `k + 1` (decreasing).
    cos_limits: [f32; TILT_MASK as usize],
    /// `slice_codes[s]`: the code at the top of slice `s`, the cosine `(s + 1) / SLICES`
    /// (the number of limits above it).
    slice_codes: [u8; SLICES],
}

static CODES: LazyLock<Codes> = LazyLock::new(|| {
    let step = TAN_MAX.ln_1p() / TILT_MASK as f32;
    let tan_at = |code: f32| (code * step).exp_m1();
    let cos_limits: [f32; TILT_MASK as usize] =
        std::array::from_fn(|k| 1.0 / tan_at(k as f32 + 0.5).hypot(1.0));
    let slice_codes = std::array::from_fn(|s| {
        let top = (s + 1) as f32 / SLICES as f32;
        cos_limits.iter().filter(|&&limit| limit > top).count() as u8
    });
    Codes {
        tan: std::array::from_fn(|k| tan_at(k as f32)),
        cos_limits,
        slice_codes,
    }
});

/// The code of a point whose normal makes `|cos θ| = cos` with its viewing ray (1 when it
/// has no normal: treated as seen head-on): `round(63 · ln(1 + tan θ) / ln(1 + TAN_MAX))`,
/// the number of the codes' limits above `cos`: its slice's code, or the next when the
/// one limit the slice may hold is above it too.
#[inline]
pub fn tan_code(cos: f32) -> u32 {
    let cos = cos.abs();
    if cos.is_nan() {
        // A broken normal: head-on.
        return 0;
    }
    let codes = &*CODES;
    let slice = ((cos * SLICES as f32) as usize).min(SLICES - 1);
    let code = usize::from(codes.slice_codes[slice]);
    match codes.cos_limits.get(code) {
        Some(&limit) if cos < limit => code as u32 + 1,
        _ => code as u32,
    }
}

/// The tangent a code stands for.
#[inline]
pub fn tan_of(code: u32) -> f32 {
    CODES.tan[(code & TILT_MASK) as usize]
}

/// A depth cell's value: the range's bits with the tilt code in the low bits.
#[inline]
pub fn encode(range: f32, code: u32) -> u32 {
    (range.to_bits() & !TILT_MASK) | code
}

/// The range a cell value stands for (`NaN` for an empty cell).
#[inline]
pub fn range_of(bits: u32) -> f32 {
    if bits == u32::MAX {
        f32::NAN
    } else {
        f32::from_bits(bits & !TILT_MASK)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_within_a_few_percent_and_keep_the_range() {
        for deg in [0.0f32, 10.0, 30.0, 45.0, 60.0, 75.0, 85.0, 87.0] {
            let cos = deg.to_radians().cos();
            let tan = deg.to_radians().tan();
            let back = tan_of(tan_code(cos));
            assert!(
                (back - tan).abs() <= 0.04 * (1.0 + tan),
                "{deg}°: {tan} → {back}"
            );
        }
        // The limits give the documented rounding (ties aside) at any angle.
        for step in 0..9000 {
            let cos = (step as f32 * 0.01).to_radians().cos();
            let tan = ((1.0 - cos * cos).sqrt() / cos).min(TAN_MAX);
            let exact = tan.ln_1p() * TILT_MASK as f32 / TAN_MAX.ln_1p();
            let code = tan_code(cos) as f32;
            assert!(
                (code - exact).abs() <= 0.5001,
                "cos {cos}: code {code}, exact {exact}"
            );
        }
        // Every cosine, on a grid far finer than the slices and on each limit and its
        // neighbours, gets the number of limits above it.
        let limits = &CODES.cos_limits;
        let above = |cos: f32| limits.iter().filter(|&&l| cos < l).count() as u32;
        let on_limits = limits.iter().flat_map(|&l| {
            [
                l,
                f32::from_bits(l.to_bits() - 1),
                f32::from_bits(l.to_bits() + 1),
            ]
        });
        for cos in (0..=200_000).map(|i| i as f32 / 200_000.0).chain(on_limits) {
            assert_eq!(tan_code(cos), above(cos), "cos {cos}");
            assert_eq!(tan_code(-cos), above(cos), "cos {}", -cos);
        }
        assert_eq!(tan_code(1.5), 0, "an unnormalized normal's cosine above 1");
        assert_eq!(tan_code(0.0), TILT_MASK, "edge-on is the largest code");
        assert_eq!(tan_code(f32::NAN), 0, "a broken normal counts as head-on");
        assert_eq!(tan_code(1.0), 0);
        for range in [0.37f32, 5.0, 123.25, 4000.0] {
            let bits = encode(range, 37);
            assert_eq!(bits & TILT_MASK, 37);
            assert!((range_of(bits) - range).abs() <= 8e-6 * range);
        }
        // Nearer ranges keep smaller cell values whatever their codes.
        assert!(encode(10.0, TILT_MASK) < encode(10.001, 0));
        assert!(range_of(u32::MAX).is_nan());
    }
}
