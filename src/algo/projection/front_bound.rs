//! Culling blocks whose points cannot matter, found from what mapping's first pass
//! computes anyway.
//!
//! While the first pass projects a block it notes the block's [`BlockReach`]: the pixel
//! bounds of its points, their largest footprint, their closest range and their smallest
//! `range − tolerance`. Two questions are answered from it:
//! - in the first pass, whether splatting the block would lower any cell of the worker's
//!   grid ([`BlockReach::splat_changes_nothing`]; blocks are splatted nearest first, so
//!   most blocks behind a front wall find it already there);
//! - in the second pass, whether any of its points can pass the depth test. A max pyramid
//!   over the merged grid's front ranges ([`FrontBound`], "hierarchical z") bounds the
//!   farthest front over the block's cells with at most 16 reads; a block whose nearest
//!   point, less its tolerance, is still behind that bound has no visible point and is
//!   not projected again. On the benchmark's photos about 70 % of the blocks in view are
//!   such: most of a building faces away from any one camera or lies behind its front
//!   walls.

use rayon::prelude::*;

use super::depth::DepthGrid;
use super::tilt::{TILT_MASK, encode};

/// Relative margin on the bound, far above the rounding of `range − tolerance` and of
/// the second pass's `front + tolerance`: a block this close to the front is tested
/// point by point, so skipping never changes a result.
const MARGIN: f32 = 1.0 / 16_384.0;

/// Texels a query reads per axis at most (the level is chosen to fit).
const QUERY_TEXELS: usize = 4;

/// Where one culling block's in-image points fall, from the first pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockReach {
    /// Smallest and largest pixel coordinates `[u, v]` of the points.
    lo: [f32; 2],
    hi: [f32; 2],
    /// The largest half-side of their footprints, px.
    half_footprint_px: f32,
    /// Their smallest range, m.
    closest: f32,
    /// Their smallest `range − tolerance`, m (`+∞` without points).
    nearest: f32,
}

impl BlockReach {
    /// A block with no point in the image (culled, or all its points outside).
    pub const EMPTY: Self = Self {
        lo: [0.0; 2],
        hi: [0.0; 2],
        half_footprint_px: 0.0,
        closest: f32::INFINITY,
        nearest: f32::INFINITY,
    };

    /// The reach of projected points (`[u, v, range]`, a NaN range for points not in
    /// the image) with footprints of `footprint_px[j]` pixels, where
    /// `tolerance(j, range)` is point `j`'s depth tolerance.
    pub fn of(
        points: &[[f32; 3]],
        footprint_px: &[f32],
        tolerance: impl Fn(usize, f32) -> f32,
    ) -> Self {
        let mut reach = Self {
            lo: [f32::INFINITY; 2],
            hi: [f32::NEG_INFINITY; 2],
            ..Self::EMPTY
        };
        let mut any = false;
        for (j, (&[u, v, range], &footprint)) in points.iter().zip(footprint_px).enumerate() {
            if range.is_nan() {
                continue;
            }
            any = true;
            reach.lo = [reach.lo[0].min(u), reach.lo[1].min(v)];
            reach.hi = [reach.hi[0].max(u), reach.hi[1].max(v)];
            // `max` skips a NaN footprint, which covers the point's own cell only.
            reach.half_footprint_px = reach.half_footprint_px.max(0.5 * footprint);
            reach.closest = reach.closest.min(range);
            reach.nearest = reach.nearest.min(range - tolerance(j, range));
        }
        if any { reach } else { Self::EMPTY }
    }

    /// Whether the block has no point in the image.
    pub fn is_empty(&self) -> bool {
        self.nearest == f32::INFINITY
    }

    /// Whether splatting the block into `grid` would lower no cell: every cell its
    /// footprints can reach already holds a front no farther than its closest point.
    /// (The pixel bounds widened by the largest half-footprint map to cells as the
    /// splat's spans do, floored and clamped into the grid, so the rectangle holds every
    /// cell the splat would write.)
    pub fn splat_changes_nothing(&self, grid: &DepthGrid) -> bool {
        if self.is_empty() {
            return true;
        }
        let h = self.half_footprint_px;
        let (x0, y0) = grid.cell_at(self.lo[0] - h, self.lo[1] - h);
        let (x1, y1) = grid.cell_at(self.hi[0] + h, self.hi[1] + h);
        // The smallest value a splat of the closest range can write, whatever its tilt.
        let bits = encode(self.closest, 0);
        (y0..=y1).all(|y| (x0..=x1).all(|x| grid.bits(x, y) <= bits))
    }

    /// The inclusive rectangle `[x0, y0, x1, y1]` of the points' own cells in `grid`.
    fn cells(&self, grid: &DepthGrid) -> [usize; 4] {
        let (x0, y0) = grid.cell_at(self.lo[0], self.lo[1]);
        let (x1, y1) = grid.cell_at(self.hi[0], self.hi[1]);
        [x0, y0, x1, y1]
    }
}

/// Upper bounds on a depth grid's front ranges over rectangles of cells.
pub struct FrontBound<'a> {
    grid: &'a DepthGrid,
    /// Level `k + 1`: the largest front range bits over squares of `2^(k+1)` cells, 0
    /// where no cell was splatted (a point there is never visible), down to one texel.
    levels: Vec<Level>,
}

/// One level of the pyramid.
struct Level {
    bits: Vec<u32>,
    width: usize,
    height: usize,
}

impl Level {
    fn get(&self, x: usize, y: usize) -> u32 {
        self.bits[y * self.width + x]
    }

    /// The level above `width × height` texels read by `texel`.
    fn halving(width: usize, height: usize, texel: impl Fn(usize, usize) -> u32 + Sync) -> Self {
        let (w, h) = (width.div_ceil(2), height.div_ceil(2));
        let mut bits = vec![0; w * h];
        bits.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let (x0, y0) = (2 * x, 2 * y);
                let (x1, y1) = ((x0 + 1).min(width - 1), (y0 + 1).min(height - 1));
                *out = texel(x0, y0)
                    .max(texel(x1, y0))
                    .max(texel(x0, y1))
                    .max(texel(x1, y1));
            }
        });
        Self {
            bits,
            width: w,
            height: h,
        }
    }
}

impl<'a> FrontBound<'a> {
    /// The pyramid over `grid`'s front ranges.
    pub fn of(grid: &'a DepthGrid) -> Self {
        let (width, height) = grid.size();
        let mut levels: Vec<Level> = Vec::new();
        while levels
            .last()
            .map_or(width > 1 || height > 1, |l| l.width > 1 || l.height > 1)
        {
            let level = match levels.last() {
                None => Level::halving(width, height, |x, y| occluder(grid.bits(x, y))),
                Some(below) => Level::halving(below.width, below.height, |x, y| below.get(x, y)),
            };
            levels.push(level);
        }
        Self { grid, levels }
    }

    /// A range no cell of the inclusive rectangle `[x0, y0, x1, y1]` has a farther
    /// splatted front than (0 when none was splatted), read from the finest level where
    /// the rectangle spans at most [`QUERY_TEXELS`] texels per axis.
    pub fn farthest(&self, [x0, y0, x1, y1]: [usize; 4]) -> f32 {
        let fits =
            |k: usize| (x1 >> k) - (x0 >> k) < QUERY_TEXELS && (y1 >> k) - (y0 >> k) < QUERY_TEXELS;
        let k = (0..=self.levels.len())
            .find(|&k| fits(k))
            .unwrap_or(self.levels.len());
        let mut bits = 0;
        for y in y0 >> k..=y1 >> k {
            for x in x0 >> k..=x1 >> k {
                let texel = match k {
                    0 => occluder(self.grid.bits(x, y)),
                    _ => self.levels[k - 1].get(x, y),
                };
                bits = bits.max(texel);
            }
        }
        // The farthest range a cell value can stand for, whatever its tilt bits (0 where
        // no cell was splatted).
        f32::from_bits(if bits == 0 { 0 } else { bits | TILT_MASK })
    }

    /// Whether every point of `block` is behind the front (or in no splatted cell):
    /// then none is visible.
    pub fn hides(&self, block: &BlockReach) -> bool {
        let farthest = self.farthest(block.cells(self.grid));
        block.nearest > farthest + farthest * MARGIN
    }
}

/// A cell's range bits as an occluder: an empty cell (`u32::MAX`) hides everything and
/// counts as 0, below every range.
fn occluder(bits: u32) -> u32 {
    if bits == u32::MAX { 0 } else { bits }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of 37 × 23 cells (odd sizes: partial texels on every level) with random
    /// fronts and empty cells.
    fn random_grid(seed: u64) -> (DepthGrid, Vec<Option<f32>>) {
        let (cell, cols, rows) = (4u32, 37usize, 23usize);
        let mut grid = DepthGrid::new(cols as u32 * cell, rows as u32 * cell, cell);
        let mut rng = crate::util::rng::SplitMix64::new(seed);
        let mut random = move || rng.unit_f32();
        let mut fronts = vec![None; cols * rows];
        for (i, front) in fronts.iter_mut().enumerate() {
            if random() < 0.8 {
                let range = 1.0 + 40.0 * random();
                let (x, y) = ((i % cols) as f32, (i / cols) as f32);
                let c = cell as f32;
                grid.splat(&[[(x + 0.5) * c, (y + 0.5) * c, range]], &[0.0], &[0]);
                // The farthest range the cell's value stands for, tilt bits aside.
                *front = Some(f32::from_bits(encode(range, TILT_MASK)));
            }
        }
        (grid, fronts)
    }

    /// The bound is at least the farthest splatted front of every rectangle (and exact
    /// on rectangles small enough to be read cell by cell), on all sizes and positions.
    #[test]
    fn farthest_bounds_every_rectangle() {
        let (grid, fronts) = random_grid(3);
        let (cols, rows) = grid.size();
        let bound = FrontBound::of(&grid);
        for y0 in 0..rows {
            for y1 in y0..rows {
                for (x0, x1) in [(0, 0), (3, 5), (0, cols - 1), (10, 30), (36, 36), (7, 11)] {
                    let exact = (y0..=y1)
                        .flat_map(|y| (x0..=x1).map(move |x| (x, y)))
                        .filter_map(|(x, y)| fronts[y * cols + x])
                        .fold(0.0f32, f32::max);
                    let got = bound.farthest([x0, y0, x1, y1]);
                    assert!(got >= exact, "[{x0}, {y0}, {x1}, {y1}]: {got} < {exact}");
                    if x1 - x0 < QUERY_TEXELS && y1 - y0 < QUERY_TEXELS {
                        assert_eq!(got, exact, "[{x0}, {y0}, {x1}, {y1}]");
                    }
                }
            }
        }
        let everything = bound.farthest([0, 0, cols - 1, rows - 1]);
        let exact = fronts.iter().flatten().fold(0.0f32, |a, &b| a.max(b));
        assert_eq!(
            everything, exact,
            "the top level is the grid's farthest front"
        );
    }

    /// A block behind every front of its cells is hidden; one whose nearest point
    /// reaches the farthest front is not; an empty grid hides every block.
    #[test]
    fn blocks_behind_the_front_are_hidden() {
        let mut grid = DepthGrid::new(400, 300, 4);
        for x in 0..100 {
            grid.splat(
                &[[x as f32 * 4.0 + 2.0, 150.0, 10.0 + x as f32 * 0.01]],
                &[2.0],
                &[0],
            );
        }
        let bound = FrontBound::of(&grid);
        let block = |range: f32| {
            let points: Vec<[f32; 3]> = (0..50)
                .map(|i| [100.0 + i as f32 * 2.0, 150.0, range])
                .chain([[5.0, 5.0, f32::NAN]])
                .collect();
            BlockReach::of(&points, &vec![1.0; points.len()], |_, _| 0.05)
        };
        // Cells 25..49 of row 37 hold fronts 10.25..10.49; the bound reads the level-3
        // texels over cells 24..55 (fronts up to 10.55).
        let behind = block(10.7);
        assert_eq!(behind.cells(&grid), [25, 37, 49, 37]);
        assert!(bound.hides(&behind));
        assert!(
            !bound.hides(&block(10.54)),
            "10.54 − 0.05 is not behind 10.49"
        );
        assert!(
            !bound.hides(&block(10.6)),
            "nor is 10.6 − 0.05 behind the bound"
        );
        let nowhere = BlockReach::of(&[[5.0, 5.0, f32::NAN]], &[1.0], |_, _| 0.05);
        assert!(nowhere.is_empty());
        let empty = DepthGrid::new(400, 300, 4);
        assert!(FrontBound::of(&empty).hides(&behind));
    }

    /// A block's splat changes nothing exactly when every cell its footprints reach
    /// already holds a front no farther than its closest point: checked against a copy
    /// of the grid the block is really splatted into.
    #[test]
    fn a_splat_that_changes_nothing_is_recognised() {
        let mut grid = DepthGrid::new(400, 300, 4);
        for y in 30..40 {
            for x in 20..60 {
                let (u, v) = (x as f32 * 4.0 + 2.0, y as f32 * 4.0 + 2.0);
                grid.splat(&[[u, v, 10.0 + (x + y) as f32 * 0.001]], &[0.0], &[0]);
            }
        }
        let cells = |g: &DepthGrid| -> Vec<u32> {
            let (w, h) = g.size();
            (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| g.bits(x, y))
                .collect()
        };
        let before = cells(&grid);
        // (centre pixel, range, footprint px): inside and behind; in front; a hair (2 cm)
        // in front of the cells there (10.073–10.081); one point's footprint reaching an
        // empty cell; a block with a NaN footprint.
        let cases = [
            ((160.0, 140.0), 11.0, 8.0),
            ((160.0, 140.0), 9.0, 8.0),
            ((160.0, 140.0), 10.05, 8.0),
            ((100.0, 140.0), 11.0, 30.0),
            ((160.0, 140.0), 11.0, f32::NAN),
        ];
        for ((u, v), range, footprint) in cases {
            let points: Vec<[f32; 3]> = (0..16)
                .map(|i| [u + (i % 4) as f32 * 3.0, v + (i / 4) as f32 * 3.0, range])
                .collect();
            let footprints = vec![footprint; points.len()];
            let reach = BlockReach::of(&points, &footprints, |_, _| 0.0);
            let mut splatted = DepthGrid::new(400, 300, 4);
            splatted.merge_min(&grid);
            splatted.splat(&points, &footprints, &vec![0; points.len()]);
            let unchanged = cells(&splatted) == before;
            assert_eq!(
                reach.splat_changes_nothing(&grid),
                unchanged,
                "centre ({u}, {v}), range {range}, footprint {footprint}"
            );
        }
    }
}
