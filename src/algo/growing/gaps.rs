//! Squared distances from points and boxes to boxes: the tests that tell which frontier
//! members can reach which runs and cells.

/// How far apart the intervals `[lo_a, hi_a]` and `[lo_b, hi_b]` lie (0 when they meet,
/// NaN when an end is NaN). Written with compares rather than `f32::max`, whose NaN rule
/// costs extra instructions, in vector code per lane.
#[inline]
fn interval_gap(lo_a: f32, hi_a: f32, lo_b: f32, hi_b: f32) -> f32 {
    let (below, above) = (lo_b - hi_a, lo_a - hi_b);
    let outside = if below > above { below } else { above };
    if outside <= 0.0 { 0.0 } else { outside }
}

/// Squared distance between the boxes `[lo_a, hi_a]` and `[lo_b, hi_b]` (0 when they meet).
#[inline]
pub(super) fn box_box_gap2(lo_a: [f32; 3], hi_a: [f32; 3], lo_b: [f32; 3], hi_b: [f32; 3]) -> f32 {
    // Spelled out per axis: an `array::map` over the axes is not always inlined.
    let x = interval_gap(lo_a[0], hi_a[0], lo_b[0], hi_b[0]);
    let y = interval_gap(lo_a[1], hi_a[1], lo_b[1], hi_b[1]);
    let z = interval_gap(lo_a[2], hi_a[2], lo_b[2], hi_b[2]);
    x * x + y * y + z * z
}

/// Squared distance from `p` to the box `[lo, hi]` (0 inside; NaN for a NaN `p`, so a
/// padding member is never within reach).
#[inline]
pub(super) fn box_gap2(p: [f32; 3], lo: [f32; 3], hi: [f32; 3]) -> f32 {
    box_box_gap2(p, p, lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_euclidean_distances_to_the_box() {
        let (lo, hi) = ([0.0, 0.0, 0.0], [1.0, 2.0, 3.0]);
        assert_eq!(box_gap2([0.5, 1.0, 2.9], lo, hi), 0.0);
        assert_eq!(box_gap2([-3.0, 1.0, 1.0], lo, hi), 9.0);
        // Beyond a corner: the distance to the corner (1, 2, 3).
        assert_eq!(box_gap2([2.0, 4.0, 5.0], lo, hi), 1.0 + 4.0 + 4.0);
        assert!(box_gap2([f32::NAN; 3], lo, hi).is_nan());
        // Boxes: overlapping, touching, and apart along two axes.
        assert_eq!(box_box_gap2([0.5; 3], [5.0; 3], lo, hi), 0.0);
        assert_eq!(box_box_gap2([1.0, -1.0, 0.0], [2.0, 0.0, 1.0], lo, hi), 0.0);
        assert_eq!(
            box_box_gap2([-2.0, 4.0, 1.0], [-1.0, 5.0, 2.0], lo, hi),
            1.0 + 4.0
        );
    }
}
