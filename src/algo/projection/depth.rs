//! A coarse per-image depth grid filled by footprint splats.
//!
//! Each cell of `cell_px × cell_px` pixels keeps the smallest range (distance from the
//! optic centre) of any point whose footprint square touches it. A point's footprint is
//! the image of a square of side `splat_scale × point spacing` at its range, so the
//! footprints of a surface sampled at that spacing tile the image without holes, however
//! sparse the points are in pixels: background points cannot "see through" the gaps of a
//! foreground surface. Writes are `AtomicU32::fetch_min` on the bits of positive `f32`
//! ranges (ordered like the floats), so the result does not depend on thread scheduling.

use std::sync::atomic::{AtomicU32, Ordering};

/// Largest footprint, in cells per axis, one point may cover (near points).
const MAX_SPLAT_CELLS: i64 = 16;

/// `⌊x⌋` as an integer (saturating, NaN → 0) without a call to libm's `floorf`, which
/// baseline x86-64 has no instruction for.
#[inline]
fn floor(x: f32) -> i64 {
    let t = x as i64;
    t - i64::from((t as f32) > x)
}

/// Front ranges over a grid of square pixel blocks.
pub struct DepthGrid {
    cells: Vec<AtomicU32>,
    width: usize,
    height: usize,
    cell_px: f32,
    /// `1 / cell_px`: splats multiply instead of dividing.
    per_px: f32,
}

impl DepthGrid {
    /// An empty grid covering a `width × height` image with `cell_px` blocks.
    pub fn new(width: u32, height: u32, cell_px: u32) -> Self {
        let cell = cell_px.max(1);
        let (width, height) = (
            width.div_ceil(cell) as usize,
            height.div_ceil(cell) as usize,
        );
        Self {
            cells: (0..width * height)
                .map(|_| AtomicU32::new(u32::MAX))
                .collect(),
            width,
            height,
            cell_px: cell as f32,
            per_px: 1.0 / cell as f32,
        }
    }

    /// Block edge in pixels.
    pub fn cell_px(&self) -> f32 {
        self.cell_px
    }

    /// The cell range `[lo, hi]` along one axis covered by `[c − half, c + half]` px.
    #[inline]
    fn span(&self, c: f32, half: f32, len: usize) -> (usize, usize) {
        let center = floor(c * self.per_px);
        let lo = floor((c - half) * self.per_px).max(center - MAX_SPLAT_CELLS);
        let hi = floor((c + half) * self.per_px).min(center + MAX_SPLAT_CELLS);
        let last = len as i64 - 1;
        (lo.clamp(0, last) as usize, hi.clamp(0, last) as usize)
    }

    /// Records a point at pixel `(u, v)` and `range` whose footprint is `footprint_px` wide.
    pub fn splat(&self, u: f32, v: f32, range: f32, footprint_px: f32) {
        let half = 0.5 * footprint_px;
        let (x0, x1) = self.span(u, half, self.width);
        let (y0, y1) = self.span(v, half, self.height);
        let bits = range.to_bits();
        for y in y0..=y1 {
            for cell in &self.cells[y * self.width + x0..=y * self.width + x1] {
                // A plain load first: most splats lose, and losing costs no atomic write.
                if bits < cell.load(Ordering::Relaxed) {
                    cell.fetch_min(bits, Ordering::Relaxed);
                }
            }
        }
    }

    /// The front range of the cell holding pixel `(u, v)`.
    pub fn front(&self, u: f32, v: f32) -> f32 {
        let x = ((u * self.per_px) as usize).min(self.width - 1);
        let y = ((v * self.per_px) as usize).min(self.height - 1);
        f32::from_bits(self.cells[y * self.width + x].load(Ordering::Relaxed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splats_cover_their_footprint_and_keep_the_nearest() {
        let grid = DepthGrid::new(100, 60, 4);
        grid.splat(50.0, 30.0, 5.0, 10.0);
        grid.splat(50.0, 30.0, 7.0, 30.0);
        assert_eq!(grid.front(50.0, 30.0), 5.0);
        // 10 px footprint around x = 50 covers pixels 45..55 → cells 11..13.
        assert_eq!(grid.front(44.5, 30.0), 5.0);
        assert_eq!(grid.front(54.9, 30.0), 5.0);
        assert_eq!(grid.front(40.0, 30.0), 7.0);
        assert!(grid.front(0.0, 0.0).is_nan());
        // Off-image splats are clamped, never out of bounds.
        grid.splat(-500.0, 1e9, 1.0, 3.0);
        grid.splat(f32::NAN, 3.0, 1.0, 3.0);
    }

    #[test]
    fn floor_matches_the_float_floor() {
        for x in [-2.5f32, -2.0, -0.1, 0.0, 0.3, 1.0, 7.999, 1e12, -1e12] {
            assert_eq!(floor(x), x.floor() as i64, "{x}");
        }
        assert_eq!(floor(f32::NAN), 0);
    }
}
