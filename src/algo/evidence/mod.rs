//! What a photo's mask says about a point, and how much it counts (SPEC §4.2–4.3).
//!
//! Every photo that sees a point casts one vote: for the class of the mask pixel it falls
//! on, or — when the photo is complete (every object it shows is masked) and the pixel is
//! unlabeled — for *background*, evidence against growing any class there. A vote weighs
//!
//! `w = confidence × |cos θ| × resolution × boundary`
//!
//! - `confidence`: the mask's (SAM's predicted IoU; 1 for hand-made or ground-truth masks);
//! - `|cos θ|` between the point's normal and the viewing ray (votes beyond `min_view_cos`
//!   are dropped: a pixel there spans many of its own widths of surface);
//! - `resolution`: the photo's pixels per unit length on the surface over the scene's
//!   (`focal / range × gsd`, at most [`MAX_RESOLUTION`]), so a close photo outweighs a far
//!   one, in any unit;
//! - `boundary`: how far the pixel lies inside its mask region, `(k + ½) / BOUNDARY_PX`
//!   for a pixel `k` pixels from the nearest change of mask value, at most 1
//!   ([`boundary`]): masks a few pixels off (as every segmenter's are) are uncertain at
//!   their borders and certain inside.
//!
//! Class votes are kept per observation (they are few: masks cover little of a photo);
//! background votes are summed per point as they are cast ([`BackgroundVotes`]), so a
//! hundred complete photos cost two bytes per point, not a list per photo.

pub mod boundary;

use crate::util::bitset::BitSet;

/// Pixels from a mask boundary at which a vote counts in full.
pub const BOUNDARY_PX: u8 = 4;

/// Largest resolution factor: a photo far finer than the scene's typical GSD counts twice.
pub const MAX_RESOLUTION: f32 = 2.0;

/// How votes are weighed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoteWeights {
    /// Weigh by `|cos θ|`.
    pub use_view_angle: bool,
    /// Weigh by resolution on the surface.
    pub use_distance: bool,
    /// Weigh by distance from the mask boundary.
    pub use_boundary: bool,
    /// Votes at a more grazing angle than this `|cos θ|` are dropped.
    pub min_view_cos: f32,
    /// The scene's ground sampling distance (its units per pixel), the resolution
    /// factor's reference.
    pub gsd: f32,
}

impl Default for VoteWeights {
    fn default() -> Self {
        Self {
            use_view_angle: true,
            use_distance: true,
            use_boundary: true,
            min_view_cos: 0.1,
            gsd: 0.0,
        }
    }
}

/// What a vote is weighed on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sighting {
    /// Mask confidence in [0, 1].
    pub confidence: f32,
    /// `|cos θ|`, 1 without normals.
    pub view_cos: f32,
    /// Photo pixels per unit length on the surface (`focal_px / range`).
    pub pixels_per_m: f32,
    /// Pixels to the nearest change of mask value ([`boundary`], capped at
    /// [`BOUNDARY_PX`]).
    pub boundary_px: u8,
}

impl VoteWeights {
    /// The weight of a vote (0 when it is dropped).
    pub fn weight(&self, s: &Sighting) -> f32 {
        if s.view_cos < self.min_view_cos {
            return 0.0;
        }
        let mut w = s.confidence.clamp(0.0, 1.0);
        if self.use_view_angle {
            w *= s.view_cos.min(1.0);
        }
        if self.use_distance && self.gsd > 0.0 {
            // `min` would let a NaN through as the cap; a NaN weight is dropped below.
            let resolution = s.pixels_per_m * self.gsd;
            w *= if resolution > MAX_RESOLUTION {
                MAX_RESOLUTION
            } else {
                resolution
            };
        }
        if self.use_boundary {
            w *= ((f32::from(s.boundary_px) + 0.5) / f32::from(BOUNDARY_PX)).min(1.0);
        }
        if w.is_finite() { w.max(0.0) } else { 0.0 }
    }
}

/// Summed background votes per point, in the order the points are mapped (a fixed-point
/// `u16` each: [`Self::UNIT`] is a weight of 1, so 32 votes of the largest weight fit).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BackgroundVotes {
    sums: Vec<u16>,
}

impl BackgroundVotes {
    /// The fixed-point value of a weight of 1.
    pub const UNIT: f32 = 1024.0;

    /// No votes yet for `count` points.
    pub fn new(count: usize) -> Self {
        Self {
            sums: vec![0; count],
        }
    }

    /// The sums, for writing by row ranges in parallel.
    pub fn sums_mut(&mut self) -> &mut [u16] {
        &mut self.sums
    }

    /// Adds a vote of `weight` to one sum.
    #[inline]
    pub fn add(sum: &mut u16, weight: f32) {
        let units = (weight * Self::UNIT)
            .round()
            .clamp(0.0, f32::from(u16::MAX));
        *sum = sum.saturating_add(units as u16);
    }

    /// The summed weight at `row`.
    pub fn weight(&self, row: usize) -> f32 {
        self.sums
            .get(row)
            .map_or(0.0, |&s| f32::from(s) / Self::UNIT)
    }

    /// The rows whose summed weight reaches `weight`, as a set.
    pub fn at_least(&self, weight: f32) -> BitSet {
        let units = (weight * Self::UNIT).round() as u32;
        BitSet::from_fn(self.sums.len(), |i| u32::from(self.sums[i]) >= units.max(1))
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.sums.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.sums.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sighting(view_cos: f32, pixels_per_m: f32, boundary_px: u8) -> Sighting {
        Sighting {
            confidence: 1.0,
            view_cos,
            pixels_per_m,
            boundary_px,
        }
    }

    #[test]
    fn weights_follow_angle_resolution_and_boundary() {
        let w = VoteWeights {
            gsd: 0.01,
            ..VoteWeights::default()
        };
        // Head-on, at the scene's resolution, deep inside its mask: 1.
        assert!((w.weight(&sighting(1.0, 100.0, 4)) - 1.0).abs() < 1e-6);
        // 60°: half; twice as close: twice, at most MAX_RESOLUTION.
        assert!((w.weight(&sighting(0.5, 100.0, 9)) - 0.5).abs() < 1e-6);
        assert!((w.weight(&sighting(1.0, 200.0, 4)) - 2.0).abs() < 1e-6);
        assert!((w.weight(&sighting(1.0, 900.0, 4)) - MAX_RESOLUTION).abs() < 1e-6);
        // On the boundary pixel: (0 + ½)/4; one pixel in: 1.5/4.
        assert!((w.weight(&sighting(1.0, 100.0, 0)) - 0.125).abs() < 1e-6);
        assert!((w.weight(&sighting(1.0, 100.0, 1)) - 0.375).abs() < 1e-6);
        // Grazing votes drop; broken inputs weigh nothing.
        assert_eq!(w.weight(&sighting(0.05, 100.0, 4)), 0.0);
        assert_eq!(w.weight(&sighting(1.0, f32::NAN, 4)), 0.0);
        // Scale-free: the same scene in centimetres weighs the same.
        let cm = VoteWeights { gsd: 1.0, ..w };
        assert_eq!(
            w.weight(&sighting(0.7, 130.0, 2)),
            cm.weight(&sighting(0.7, 1.3, 2))
        );
        // Each factor can be switched off.
        let flat = VoteWeights {
            use_view_angle: false,
            use_distance: false,
            use_boundary: false,
            ..w
        };
        assert_eq!(flat.weight(&sighting(0.3, 900.0, 0)), 1.0);
    }

    #[test]
    fn background_votes_add_in_fixed_point_and_saturate() {
        let mut votes = BackgroundVotes::new(3);
        let sums = votes.sums_mut();
        BackgroundVotes::add(&mut sums[0], 0.25);
        BackgroundVotes::add(&mut sums[0], 0.5);
        for _ in 0..100 {
            BackgroundVotes::add(&mut sums[2], 2.0);
        }
        assert!((votes.weight(0) - 0.75).abs() < 1e-3);
        assert_eq!(votes.weight(1), 0.0);
        assert!(votes.weight(2) > 63.0, "saturates, never wraps");
        let strong = votes.at_least(0.5);
        assert!(strong.contains(0) && !strong.contains(1) && strong.contains(2));
    }
}
