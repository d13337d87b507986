//! A coarse per-image depth grid filled by footprint splats.
//!
//! Each cell of `cell_px × cell_px` pixels keeps the smallest range (distance from the
//! optic centre) of any point whose footprint square touches it. A point's footprint is
//! the image of a square of side `splat_scale × point spacing` at its range, so the
//! footprints of a surface sampled at that spacing tile the image without holes, however
//! sparse the points are in pixels: background points cannot "see through" the gaps of a
//! foreground surface.
//!
//! Cells hold the bits of positive `f32` ranges (ordered like the floats), with the tilt
//! of the point that set the front in the lowest bits ([`super::tilt`]). Each worker
//! splats into a grid of its own with plain writes, and the workers' grids are merged by
//! [`DepthGrid::merge_min`]: `min` does not care about order, so the result does not
//! depend on thread scheduling, and no splat pays for an atomic or a shared cache line.

use rayon::prelude::*;

use super::tilt::encode;
#[cfg(test)]
use super::tilt::range_of;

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

    /// Records projected points (`[u, v, range]` with the pixel inside the image, a NaN
    /// range for points not in it) with footprints of `footprint_px[i]` pixels and tilt
    /// codes `tilt[i]`: each cell a point's footprint square touches keeps the smallest
    /// range, with its point's tilt.
    pub fn splat(&mut self, points: &[[f32; 3]], footprint_px: &[f32], tilt: &[u32]) {
        assert_eq!(points.len(), footprint_px.len(), "one footprint per point");
        assert_eq!(points.len(), tilt.len(), "one tilt per point");
        for ((points, footprint), tilt) in points
            .chunks(LANES)
            .zip(footprint_px.chunks(LANES))
            .zip(tilt.chunks(LANES))
        {
            // NaN or negative footprints cover the point's own cell only.
            let mut half = [0.0f32; LANES];
            for (h, &f) in half.iter_mut().zip(footprint) {
                *h = (0.5 * f).max(0.0);
            }
            let spans = self.spans(points, &half);
            for ((&[x0, x1, y0, y1], &[_, _, range]), &code) in spans.iter().zip(points).zip(tilt) {
                if !range.is_nan() {
                    self.splat_cells([x0, x1, y0, y1].map(|c| c as usize), encode(range, code));
                }
            }
        }
    }

    /// The cells `[x0, x1, y0, y1]` (inclusive) the footprints of up to [`LANES`] points
    /// of half-sides `half` (≥ 0) cover. Along each axis the footprint `[c − f/2, c + f/2]`
    /// px reaches at most [`MAX_SPLAT_CELLS`] cells from the point's own and is clamped
    /// into the grid. Computed in `f32` without branches or float-to-int casts (Rust's
    /// saturating casts do not vectorise), so the lanes run side by side: cell numbers are
    /// clamped to `[0, CELL_LIMIT]` (a NaN becomes 0), floored exactly (below 2²²), and
    /// read off as integers from the bits of `k + 2²³`. Pixels left of or above the image
    /// count as 0; a point outside the image still covers only cells inside the grid.
    #[inline]
    fn spans(&self, points: &[[f32; 3]], half: &[f32; LANES]) -> [[i32; 4]; LANES] {
        let reach = MAX_SPLAT_CELLS as f32;
        let last = [self.width as f32 - 1.0, self.height as f32 - 1.0];
        let mut pixel = [[0.0f32; LANES]; 2];
        for (i, &[u, v, _]) in points.iter().enumerate() {
            (pixel[0][i], pixel[1][i]) = (u, v);
        }
        let mut out = [[0i32; 4]; LANES];
        for axis in 0..2 {
            for i in 0..LANES {
                let c = pixel[axis][i];
                let center = floor(cells(c * self.per_px));
                let lo = floor(cells((c - half[i]) * self.per_px)).max(center - reach);
                let hi = floor(cells((c + half[i]) * self.per_px))
                    .min(center + reach)
                    .min(last[axis]);
                out[i][2 * axis] = int(lo.min(last[axis]).min(hi)) as i32;
                out[i][2 * axis + 1] = int(hi) as i32;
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

    /// Pulls every splatted cell's front back to the farthest front among the splatted
    /// cells of its 3 × 3 block: the erosion that, after the splats' dilation, makes a
    /// morphological closing. A gap inside a surface, covered by splats from all sides,
    /// stays covered; the rim the splats spread past a surface's silhouette, covered from
    /// one side only, goes, so a foreground's splats no longer hide the background beside
    /// it. Empty cells (no point there) stay empty.
    pub fn close(&mut self) {
        let (w, h, stride) = (self.width, self.height, self.stride);
        let mut across = vec![u32::MAX; stride * h];
        across
            .par_chunks_mut(stride)
            .zip(self.cells.par_chunks(stride))
            .for_each(|(out, row)| {
                for (x, cell) in out.iter_mut().enumerate().take(w) {
                    let lo = x.saturating_sub(1);
                    let hi = (x + 1).min(w - 1);
                    *cell = farthest(row[lo..=hi].iter().copied());
                }
            });
        self.cells[..stride * h]
            .par_chunks_mut(stride)
            .enumerate()
            .for_each(|(y, out)| {
                let lo = y.saturating_sub(1);
                let hi = (y + 1).min(h - 1);
                for (x, cell) in out.iter_mut().enumerate().take(w) {
                    if *cell != u32::MAX {
                        *cell = farthest((lo..=hi).map(|r| across[r * stride + x]));
                    }
                }
            });
    }

    /// The front range of the cell holding pixel `(u, v)` (NaN where nothing was
    /// splatted).
    #[cfg(test)]
    pub fn front(&self, u: f32, v: f32) -> f32 {
        range_of(self.front_bits(u, v))
    }

    /// The cell value (range and tilt, [`super::tilt`]) of the cell holding `(u, v)`.
    pub fn front_bits(&self, u: f32, v: f32) -> u32 {
        let (x, y) = self.cell_at(u, v);
        self.bits(x, y)
    }

    /// The cell `(x, y)` holding pixel `(u, v)`, clamped into the grid (each coordinate
    /// never decreases as the pixel's does).
    pub fn cell_at(&self, u: f32, v: f32) -> (usize, usize) {
        (
            ((u * self.per_px) as usize).min(self.width - 1),
            ((v * self.per_px) as usize).min(self.height - 1),
        )
    }

    /// Cells across and down.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The front range bits of cell `(x, y)` (`u32::MAX` where nothing was splatted).
    pub fn bits(&self, x: usize, y: usize) -> u32 {
        self.cells[y * self.stride + x]
    }
}

/// The farthest of splatted cells' values (`u32::MAX`, empty, when all are empty).
#[inline]
fn farthest(cells: impl Iterator<Item = u32>) -> u32 {
    cells.filter(|&c| c != u32::MAX).max().unwrap_or(u32::MAX)
}

/// Largest cell number [`cells`] lets through: far beyond any grid, below 2²² so that
/// [`floor`] is exact.
const CELL_LIMIT: f32 = 4_000_000.0;

/// 2²³: adding it to a float in `[0, 2²²)` leaves an integer in the mantissa.
const TWO_23: f32 = 8_388_608.0;

/// A cell number clamped to `[0, CELL_LIMIT]`, NaN to 0.
#[inline]
#[expect(
    clippy::manual_clamp,
    reason = "`clamp` would keep a NaN; `max` turns it into 0"
)]
fn cells(x: f32) -> f32 {
    x.max(0.0).min(CELL_LIMIT)
}

/// `⌊x⌋` for `x` in `[0, 2²²)`, from adding and removing 2²³ (which rounds to nearest).
#[inline]
fn floor(x: f32) -> f32 {
    let nearest = (x + TWO_23) - TWO_23;
    nearest - if nearest > x { 1.0 } else { 0.0 }
}

/// The integer `k` (in `[0, 2²²)`) as a `u32`, read off the bits of `k + 2²³`.
#[inline]
fn int(k: f32) -> u32 {
    (k + TWO_23).to_bits() - TWO_23.to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cast-free floor and integer read-off agree with `f32::floor` and `as u32` on
    /// integers, their neighbours one ulp away, halves, and values up to the limit.
    #[test]
    fn float_floor_and_int_are_exact_below_the_limit() {
        let mut values = vec![0.0f32, 0.25, 0.5, 0.75, 1.0, 1.5, 2.5, CELL_LIMIT];
        for k in [1u32, 2, 3, 7, 255, 1024, 65_535, 1_000_001, 3_999_999] {
            let k = k as f32;
            values.extend([k, k.next_down(), k.next_up(), k + 0.5, k - 0.5]);
        }
        let mut rng = crate::util::rng::SplitMix64::new(3);
        for _ in 0..100_000 {
            values.push(rng.unit_f32() * CELL_LIMIT);
        }
        for x in values {
            assert_eq!(floor(x), x.floor(), "floor({x})");
            assert_eq!(int(x.floor()), x.floor() as u32, "int({x})");
        }
        assert_eq!(cells(f32::NAN), 0.0);
        assert_eq!(cells(-3.0), 0.0);
        assert_eq!(cells(f32::INFINITY), CELL_LIMIT);
    }

    /// Splats one point.
    fn splat(grid: &mut DepthGrid, u: f32, v: f32, range: f32, footprint_px: f32) {
        grid.splat(&[[u, v, range]], &[footprint_px], &[0]);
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
        let mut rng = crate::util::rng::SplitMix64::new(7);
        let mut random = move || rng.unit_f32();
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
            let (pixels, footprints): (Vec<[f32; 3]>, Vec<f32>) = points.iter().copied().unzip();
            grids[block % 2].splat(&pixels, &footprints, &vec![0; pixels.len()]);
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
                    let want = range_of(encode(want, 0));
                    assert_eq!(got.to_bits(), want.to_bits(), "cell {x}, {y}");
                }
                touched += usize::from(!want.is_nan());
            }
        }
        assert!(touched > 1000, "{touched}");
    }
}
