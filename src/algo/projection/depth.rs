//! A coarse per-image depth grid filled by footprint splats.
//!
//! Each cell of `cell_px × cell_px` pixels keeps the smallest range (distance from the
//! optic centre) of any point whose footprint square touches it. A point's footprint is
//! the image of a square of side `splat_scale × point spacing` at its range, so the
//! footprints of a surface sampled at that spacing tile the image without holes, however
//! sparse the points are in pixels: background points cannot "see through" the gaps of a
//! foreground surface.
//!
//! Cells hold the bits of positive `f32` ranges (ordered like the floats). Each worker
//! splats into a grid of its own with plain writes, and the workers' grids are merged by
//! [`DepthGrid::merge_min`]: `min` does not care about order, so the result does not
//! depend on thread scheduling, and no splat pays for an atomic or a shared cache line.

use rayon::prelude::*;

/// Largest footprint, in cells per axis, one point may cover (near points).
const MAX_SPLAT_CELLS: i32 = 16;

/// Points whose footprints [`DepthGrid::splat`] bounds together.
const LANES: usize = 8;

/// Footprints of up to `SMALL × SMALL` cells (the common case: the cell is the median
/// footprint) are written as a whole square, without branches.
const SMALL: usize = 3;

/// Front ranges over a grid of square pixel blocks.
pub struct DepthGrid {
    /// `stride × (height + SMALL − 1)` range bits: spare columns and rows on the far
    /// sides let a small footprint be written as a whole square.
    cells: Vec<u32>,
    stride: usize,
    width: usize,
    height: usize,
    cell_px: f32,
    /// `1 / cell_px`: splats multiply instead of dividing.
    per_px: f32,
}

impl DepthGrid {
    /// An empty grid covering a `width × height` image with `cell_px` blocks.
    pub fn new(width: u32, height: u32, cell_px: u32) -> Self {
        let (stride, rows, width, height) = Self::layout(width, height, cell_px);
        let cell = cell_px.max(1);
        Self {
            cells: vec![u32::MAX; stride * rows],
            stride,
            width,
            height,
            cell_px: cell as f32,
            per_px: 1.0 / cell as f32,
        }
    }

    /// The size of [`Self::new`]'s grid in bytes, without making it.
    pub fn bytes_for(width: u32, height: u32, cell_px: u32) -> usize {
        let (stride, rows, ..) = Self::layout(width, height, cell_px);
        stride * rows * std::mem::size_of::<u32>()
    }

    /// `(stride, allocated rows, cells across, cells down)` of a grid.
    fn layout(width: u32, height: u32, cell_px: u32) -> (usize, usize, usize, usize) {
        let cell = cell_px.max(1);
        let (width, height) = (
            width.div_ceil(cell) as usize,
            height.div_ceil(cell) as usize,
        );
        (width + SMALL - 1, height + SMALL - 1, width, height)
    }

    /// Block edge in pixels.
    pub fn cell_px(&self) -> f32 {
        self.cell_px
    }

    /// Records projected points (`[u, v, range]` with the pixel inside the image, a NaN
    /// range for points not in it) whose footprints in pixels `footprint_px(i, range)`
    /// gives: each cell a point's footprint square touches keeps the smallest range.
    pub fn splat(&mut self, points: &[[f32; 3]], footprint_px: impl Fn(usize, f32) -> f32) {
        for (group, points) in points.chunks(LANES).enumerate() {
            let spans = self.spans(points, |i, range| footprint_px(group * LANES + i, range));
            for (&[x0, x1, y0, y1], &[_, _, range]) in spans.iter().zip(points) {
                if !range.is_nan() {
                    self.splat_cells([x0, x1, y0, y1].map(|c| c as usize), range.to_bits());
                }
            }
        }
    }

    /// The cells `[x0, x1, y0, y1]` (inclusive) the footprints of up to [`LANES`] points
    /// cover, without branches so the lanes are computed side by side. Along each axis
    /// the footprint `[c − f/2, c + f/2]` px reaches at most [`MAX_SPLAT_CELLS`] cells
    /// from the point's own and is clamped into the grid; for a pixel `c ≥ 0` (inside the
    /// image) truncation is the floor, and below zero the clamp gives 0 either way.
    #[inline]
    fn spans(
        &self,
        points: &[[f32; 3]],
        footprint_px: impl Fn(usize, f32) -> f32,
    ) -> [[i32; 4]; LANES] {
        let mut half = [0.0f32; LANES];
        let mut pixel = [[0.0f32; LANES]; 2];
        for (i, &[u, v, range]) in points.iter().enumerate() {
            // NaN or negative footprints cover the point's own cell only.
            half[i] = (0.5 * footprint_px(i, range)).max(0.0);
            (pixel[0][i], pixel[1][i]) = (u, v);
        }
        let last = [self.width as i32 - 1, self.height as i32 - 1];
        let mut out = [[0i32; 4]; LANES];
        for axis in 0..2 {
            for i in 0..LANES {
                let c = pixel[axis][i];
                // Bounded so that `center ± reach` cannot overflow off the image.
                let center = (c * self.per_px).clamp(-1e9, 1e9) as i32;
                let reach = MAX_SPLAT_CELLS;
                let lo = (((c - half[i]) * self.per_px).max(0.0) as i32).max(center - reach);
                let hi = (((c + half[i]) * self.per_px) as i32).min(center + reach);
                // A NaN pixel can leave lo past hi; it then covers one cell.
                let hi = hi.clamp(0, last[axis]);
                out[i][2 * axis] = lo.clamp(0, last[axis]).min(hi);
                out[i][2 * axis + 1] = hi;
            }
        }
        out
    }

    /// Lowers the cells `x0..=x1`, `y0..=y1` to the range whose bits are `bits`.
    #[inline]
    fn splat_cells(&mut self, [x0, x1, y0, y1]: [usize; 4], bits: u32) {
        let (w, h) = (x1 - x0, y1 - y0);
        if w < SMALL && h < SMALL {
            // Cells beyond the footprint take `min` with MAX, which changes nothing.
            for dy in 0..SMALL {
                let row = &mut self.cells[(y0 + dy) * self.stride + x0..][..SMALL];
                for (dx, cell) in row.iter_mut().enumerate() {
                    let inside = dy <= h && dx <= w;
                    *cell = (*cell).min(if inside { bits } else { u32::MAX });
                }
            }
        } else {
            for y in y0..=y1 {
                for cell in &mut self.cells[y * self.stride + x0..=y * self.stride + x1] {
                    *cell = (*cell).min(bits);
                }
            }
        }
    }

    /// Lowers every cell to `other`'s where that is nearer: afterwards this grid holds
    /// the splats of both. The grids must have been made alike.
    pub fn merge_min(&mut self, other: &DepthGrid) {
        assert_eq!(self.cells.len(), other.cells.len(), "grids made alike");
        self.cells
            .par_chunks_mut(1 << 16)
            .zip(other.cells.par_chunks(1 << 16))
            .for_each(|(mine, theirs)| {
                for (a, &b) in mine.iter_mut().zip(theirs) {
                    *a = (*a).min(b);
                }
            });
    }

    /// The front range of the cell holding pixel `(u, v)`.
    pub fn front(&self, u: f32, v: f32) -> f32 {
        let x = ((u * self.per_px) as usize).min(self.width - 1);
        let y = ((v * self.per_px) as usize).min(self.height - 1);
        f32::from_bits(self.cells[y * self.stride + x])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Splats one point.
    fn splat(grid: &mut DepthGrid, u: f32, v: f32, range: f32, footprint_px: f32) {
        grid.splat(&[[u, v, range]], |_, _| footprint_px);
    }

    #[test]
    fn splats_cover_their_footprint_and_keep_the_nearest() {
        let mut grid = DepthGrid::new(100, 60, 4);
        splat(&mut grid, 50.0, 30.0, 5.0, 10.0);
        splat(&mut grid, 50.0, 30.0, 7.0, 30.0);
        assert_eq!(grid.front(50.0, 30.0), 5.0);
        // 10 px footprint around x = 50 covers pixels 45..55 → cells 11..13.
        assert_eq!(grid.front(44.5, 30.0), 5.0);
        assert_eq!(grid.front(54.9, 30.0), 5.0);
        assert_eq!(grid.front(40.0, 30.0), 7.0);
        assert!(grid.front(0.0, 0.0).is_nan());
        // Off-image splats are clamped, never out of bounds; NaN ranges are skipped.
        splat(&mut grid, -500.0, 1e9, 1.0, 3.0);
        splat(&mut grid, f32::NAN, 3.0, 1.0, 3.0);
        splat(&mut grid, 10.0, 10.0, f32::NAN, 3.0);
        assert!(grid.front(10.0, 10.0).is_nan());
    }

    /// Blocks of every kind (compact, spread, near points with huge footprints, points not
    /// in the image), split between two grids then merged, against the rule applied
    /// cell by cell, the image's last rows and columns included: a cell
    /// keeps the smallest range of the points whose footprint square
    /// `[u ± f/2] × [v ± f/2]` reaches into it, within 16 cells of the point's own cell.
    #[test]
    fn block_splats_equal_the_rule_cell_by_cell() {
        let (width, height, cell) = (640u32, 480u32, 4u32);
        let mut seed = 7u64;
        let mut random = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut grids = [0, 1].map(|_| DepthGrid::new(width, height, cell));
        let mut all = Vec::new();
        for block in 0..300 {
            let (cu, cv) = (random() * width as f32, random() * height as f32);
            let spread = [6.0, 40.0, 400.0][block % 3];
            let points: Vec<([f32; 3], f32)> = (0..97)
                .map(|_| {
                    let u = (cu + (random() - 0.5) * spread).clamp(0.0, width as f32 - 0.01);
                    let v = (cv + (random() - 0.5) * spread).clamp(0.0, height as f32 - 0.01);
                    let range = if random() < 0.1 {
                        f32::NAN
                    } else {
                        1.0 + 50.0 * random()
                    };
                    let footprint = if random() < 0.05 {
                        200.0
                    } else {
                        12.0 * random()
                    };
                    ([u, v, range], footprint)
                })
                .collect();
            let pixels: Vec<[f32; 3]> = points.iter().map(|p| p.0).collect();
            grids[block % 2].splat(&pixels, |i, _| points[i].1);
            all.extend(points);
        }
        let [mut grid, other] = grids;
        grid.merge_min(&other);
        // The rule, drawn point by point into a plain grid.
        let (cols, rows) = (width.div_ceil(cell) as i64, height.div_ceil(cell) as i64);
        let c = cell as f32;
        let mut want = vec![f32::NAN; (cols * rows) as usize];
        for ([u, v, range], f) in all.iter().filter(|(p, _)| !p[2].is_nan()) {
            let reach = |p: f32, len: i64| {
                let own = (p / c).floor() as i64;
                let lo = ((p - f / 2.0) / c).floor() as i64;
                let hi = ((p + f / 2.0) / c).floor() as i64;
                lo.max(own - 16).max(0)..=hi.min(own + 16).min(len - 1)
            };
            for y in reach(*v, rows) {
                for x in reach(*u, cols) {
                    let cell = &mut want[(y * cols + x) as usize];
                    *cell = cell.min(*range);
                }
            }
        }
        let mut touched = 0;
        for y in 0..rows {
            for x in 0..cols {
                let want = want[(y * cols + x) as usize];
                let (u, v) = ((x as f32 + 0.5) * c, (y as f32 + 0.5) * c);
                let got = grid.front(u, v);
                if want.is_nan() {
                    assert!(got.is_nan(), "cell {x}, {y}: {got}");
                } else {
                    assert_eq!(got.to_bits(), want.to_bits(), "cell {x}, {y}");
                }
                touched += usize::from(!want.is_nan());
            }
        }
        assert!(touched > 1000, "{touched}");
    }
}
