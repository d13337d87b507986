//! One spatial index per cloud, shared by normals, outlier removal, mapping and growing.
//!
//! # How it works
//! A uniform grid of cubic cells (edge `cell_size`) covers the cloud's bounding box. Each
//! point gets the 63-bit Morton key of its cell; the points are sorted by (key, index) in
//! parallel, so every cell is one contiguous *slot* range and, because of the Z-order,
//! every aligned cube of `2^j` cells per axis ("level j") is one contiguous range too.
//! Positions are copied in slot order, so a query scans memory sequentially.
//!
//! - Occupied cells are found by an open-addressing hash table (level 0) or by binary
//!   search over the sorted cell keys (levels ≥ 1).
//! - A k-NN query scans the 3×3×3 block of cells around the query at level 0; the result
//!   is exact when the k-th distance does not exceed the distance from the query to the
//!   block's boundary. Otherwise that distance (or, with fewer than k points in the
//!   block, `k` points of the nearest cells of the first coarser block holding `k`) bounds
//!   the search: the cells the ball of the bound touches are visited nearest first, and
//!   only fine cells closer than the current k-th distance are scanned.
//! - A radius query scans the 3×3×3 block at the first level whose cells are ≥ the radius.
//! - Batched k-NN over the cloud's own points (`SpatialIndex::par_map_knn`) gathers the
//!   candidates of a cell's block once for all of that cell's points, and widens the
//!   block only by the cells a point's k-th candidate distance reaches (`batched_knn`).
//!
//! The cell size defaults to the value that puts about `target_points_per_cell` points
//! in an occupied cell, found on a subsample under the assumption that scans sample
//! surfaces (occupancy ∝ cell area). It never changes a query's result (neighbours, and so
//! normals and spacing, are exact); region growing samples its colour models by cells
//! (`growing::class_colours`), so its samples, and marginally what grows, follow it.

mod batched_knn;
mod cell_table;
mod isolated;
mod levels;
pub mod morton;
mod query;

use std::borrow::Cow;

use rayon::prelude::*;

use cell_table::CellTable;

pub(crate) use levels::LevelCells;

pub use query::Neighbor;
pub(crate) use query::SlotNeighbor;

/// How to build a [`SpatialIndex`].
#[derive(Clone, Debug, PartialEq)]
pub struct IndexParams {
    /// Cell edge in metres; `None` picks one from the point density.
    pub cell_size_m: Option<f32>,
    /// Mean points per occupied cell aimed at when `cell_size_m` is `None`.
    pub target_points_per_cell: f32,
}

impl Default for IndexParams {
    fn default() -> Self {
        Self {
            cell_size_m: None,
            target_points_per_cell: 8.0,
        }
    }
}

/// A Morton-ordered uniform grid over a cloud's local positions (at most 2³² points).
#[derive(Clone, Debug, Default)]
pub struct SpatialIndex {
    cell_size: f32,
    min: [f32; 3],
    top_level: u32,
    positions: Vec<[f32; 3]>,
    original: Vec<u32>,
    cell_keys: Vec<u64>,
    cell_start: Vec<u32>,
    /// `None` once [`Self::release_neighbour_queries`] has freed it.
    table: Option<CellTable>,
}

impl SpatialIndex {
    /// Indexes `positions` (a cloud's local coordinates).
    pub fn build(positions: &[[f32; 3]], params: &IndexParams) -> Self {
        Self::build_from(Cow::Borrowed(positions), params)
    }

    /// [`Self::build`] that consumes the positions: they are freed as soon as their
    /// slot-ordered copy exists, before the cell table is made, which lowers the build's
    /// peak by the table (24 MiB for 8 M points).
    pub fn build_owning(positions: Vec<[f32; 3]>, params: &IndexParams) -> Self {
        Self::build_from(Cow::Owned(positions), params)
    }

    fn build_from(positions: Cow<'_, [[f32; 3]]>, params: &IndexParams) -> Self {
        let indexed = &positions[..positions.len().min(u32::MAX as usize)];
        // Without a finite position, every point lands in the one cell at the origin.
        let (min, max) = finite_bounds(indexed).unwrap_or(([0.0; 3], [0.0; 3]));
        let extent = (0..3).map(|a| max[a] - min[a]).fold(0.0f32, f32::max);
        let cell_size = choose_cell_size(indexed, min, extent, params)
            .max(extent / morton::MAX_COORD as f32)
            .max(f32::MIN_POSITIVE);
        let dims = ((extent / cell_size).floor() as u32).saturating_add(1);
        let top_level = 32 - (dims - 1).leading_zeros();
        let key_of = |p: &[f32; 3]| morton::encode(cell_coords(p, min, cell_size));
        let (original, cell_keys, cell_start) = sort_by_cell(indexed, top_level, key_of);
        let sorted_positions: Vec<[f32; 3]> =
            original.par_iter().map(|&i| indexed[i as usize]).collect();
        drop(positions);
        Self {
            cell_size,
            min,
            top_level,
            positions: sorted_positions,
            original,
            table: Some(CellTable::new(&cell_keys)),
            cell_keys,
            cell_start,
        }
    }

    /// Frees the fine cells' hash table (24 MiB for 8 M points) once no more k-NN or
    /// radius queries will be made: mapping and region growing walk cells and runs
    /// without it. A k-NN or radius query afterwards panics.
    pub fn release_neighbour_queries(&mut self) {
        self.table = None;
    }

    /// Ends the index: its positions put back into cloud order. The cells are freed first
    /// and the slot-ordered positions as soon as they are scattered, so the copy costs
    /// 12 B/point for the scatter's duration, as building the index did; other
    /// slot-ordered columns go back before, through [`Self::to_cloud_order`].
    pub fn into_cloud_positions(self) -> Vec<[f32; 3]> {
        let Self {
            positions,
            original,
            table,
            cell_keys,
            cell_start,
            ..
        } = self;
        drop((table, cell_keys, cell_start));
        cloud_order(&original, &positions)
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether no point was indexed.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Cell edge in metres.
    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    /// Number of occupied cells.
    pub fn cell_count(&self) -> usize {
        self.cell_keys.len()
    }

    /// Positions in slot (Morton) order.
    pub fn sorted_positions(&self) -> &[[f32; 3]] {
        &self.positions
    }

    /// The cloud index of each slot.
    pub fn original(&self) -> &[u32] {
        &self.original
    }

    /// Reorders a per-point column from cloud order into slot order.
    pub fn to_slot_order<T: Copy + Send + Sync>(&self, values: &[T]) -> Vec<T> {
        self.to_slot_order_with(values, |&v| v)
    }

    /// [`Self::to_slot_order`], storing each value as `f` makes it (e.g. packed).
    pub fn to_slot_order_with<T: Sync, U: Send>(
        &self,
        values: &[T],
        f: impl Fn(&T) -> U + Sync,
    ) -> Vec<U> {
        self.original
            .par_iter()
            .map(|&i| f(&values[i as usize]))
            .collect()
    }

    /// Reorders a per-slot column back into cloud order.
    pub fn to_cloud_order<T: Copy + Send + Sync>(&self, values: &[T]) -> Vec<T> {
        cloud_order(&self.original, values)
    }

    /// Per-point local spacing in slot order: the mean distance to the `k` nearest other
    /// points (0 where a point has no other point), for footprints that follow density.
    pub fn local_spacing_by_slot(&self, k: usize) -> Vec<f32> {
        let k = k.max(1);
        self.par_map_knn(k + 1, |slot, neighbours| spacing_of(slot, neighbours, k))
    }

    /// The mean distance from a point to its nearest other point, over an evenly strided
    /// sample of at most `sample` points (0 for fewer than two points).
    pub fn mean_spacing(&self, sample: usize) -> f32 {
        if self.len() < 2 {
            return 0.0;
        }
        let stride = (self.len() / sample.max(1)).max(1);
        let slots: Vec<usize> = (0..self.len()).step_by(stride).collect();
        let sum: f64 = slots
            .par_iter()
            .map_init(Vec::new, |scratch, &slot| {
                self.knn_slots(self.positions[slot], 2, scratch);
                scratch
                    .iter()
                    .find(|n| n.1 as usize != slot)
                    .map_or(0.0, |n| f64::from(n.0.sqrt()))
            })
            .sum();
        (sum / slots.len() as f64) as f32
    }
}

/// Reorders a per-slot column back into cloud order, `original[slot]` being the cloud
/// index of each slot.
///
/// No cloud index → slot map is kept (4 B/point for as long as the index lives): the
/// values are scattered through `original`, one range of cloud indices per task
/// ([`crate::util::scatter`]).
fn cloud_order<T: Copy + Send + Sync>(original: &[u32], values: &[T]) -> Vec<T> {
    assert_eq!(values.len(), original.len(), "one value per slot");
    let Some(&first) = values.first() else {
        return Vec::new();
    };
    let mut out = vec![first; values.len()];
    let part = crate::util::scatter::part_len(values.len());
    out.par_chunks_mut(part)
        .enumerate()
        .for_each(|(task, range)| {
            for (k, j) in crate::util::scatter::in_part(original, task * part, range.len()) {
                range[j] = values[k];
            }
        });
    out
}

/// The mean distance from `slot` to the first `k` of its ascending `neighbours` other than
/// itself (0 when there are none): [`SpatialIndex::local_spacing_by_slot`], also taken
/// from the neighbourhoods normals are estimated from.
pub(crate) fn spacing_of(slot: usize, neighbours: &[SlotNeighbor], k: usize) -> f32 {
    let (sum, count) = neighbours
        .iter()
        .filter(|n| n.1 as usize != slot)
        .take(k)
        .fold((0.0f32, 0u32), |(s, c), n| (s + n.0.sqrt(), c + 1));
    if count == 0 { 0.0 } else { sum / count as f32 }
}

/// The slot order of `positions` sorted by (cell key, cloud index): the cloud index of
/// each slot, the occupied cells' keys and their first slots (with the end appended).
///
/// Keys of a grid `2^top_level` cells wide fit in `3 × top_level` bits; when they and the
/// point index fit in 64 bits together, one `u64` per point is sorted (8 B/point at the
/// index build's peak instead of 16 for a `(key, index)` pair).
fn sort_by_cell(
    positions: &[[f32; 3]],
    top_level: u32,
    key_of: impl Fn(&[f32; 3]) -> u64 + Sync,
) -> (Vec<u32>, Vec<u64>, Vec<u32>) {
    let index_bits = u64::BITS - (positions.len().max(2) as u64 - 1).leading_zeros();
    let mut cell_keys = Vec::new();
    let mut cell_start = Vec::new();
    let mut note = |slot: usize, key: u64| {
        if cell_keys.last() != Some(&key) {
            cell_keys.push(key);
            cell_start.push(slot as u32);
        }
    };
    let original: Vec<u32> = if 3 * top_level + index_bits <= u64::BITS {
        let mask = (1u64 << index_bits) - 1;
        let mut packed: Vec<u64> = positions
            .par_iter()
            .enumerate()
            .map(|(i, p)| key_of(p) << index_bits | i as u64)
            .collect();
        packed.par_sort_unstable();
        packed
            .iter()
            .enumerate()
            .for_each(|(slot, &k)| note(slot, k >> index_bits));
        packed.par_iter().map(|&k| (k & mask) as u32).collect()
    } else {
        let mut keyed: Vec<(u64, u32)> = positions
            .par_iter()
            .enumerate()
            .map(|(i, p)| (key_of(p), i as u32))
            .collect();
        keyed.par_sort_unstable();
        keyed
            .iter()
            .enumerate()
            .for_each(|(slot, &(key, _))| note(slot, key));
        keyed.par_iter().map(|&(_, i)| i).collect()
    };
    cell_start.push(positions.len() as u32);
    (original, cell_keys, cell_start)
}

/// Bounds of the finite positions, `None` when there are none.
fn finite_bounds(positions: &[[f32; 3]]) -> Option<([f32; 3], [f32; 3])> {
    let (lo, hi) = positions.par_chunks(1 << 14).map(finite_box).reduce(
        || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
        |(lo_a, hi_a), (lo_b, hi_b)| {
            (
                std::array::from_fn(|i| lo_a[i].min(lo_b[i])),
                std::array::from_fn(|i| hi_a[i].max(hi_b[i])),
            )
        },
    );
    (lo[0] <= hi[0]).then_some((lo, hi))
}

/// The bounding box of the finite `positions`, inverted (`lo > hi`) when there are none;
/// one sequential pass, for blocks that are already a parallel task's share.
pub(crate) fn finite_box(positions: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in positions {
        // Without branches: a point with a non-finite coordinate moves neither bound.
        let finite = p.iter().all(|c| c.is_finite());
        for a in 0..3 {
            lo[a] = lo[a].min(if finite { p[a] } else { f32::INFINITY });
            hi[a] = hi[a].max(if finite { p[a] } else { f32::NEG_INFINITY });
        }
    }
    (lo, hi)
}

/// Grid coordinates of a position, clamped into the grid (non-finite values land in 0).
fn cell_coords(p: &[f32; 3], min: [f32; 3], cell_size: f32) -> [u32; 3] {
    std::array::from_fn(|a| {
        (((p[a] - min[a]) / cell_size).floor() as i64).clamp(0, i64::from(morton::MAX_COORD)) as u32
    })
}

/// The cell size that puts about `target_points_per_cell` points in an occupied cell.
///
/// Measured on an evenly strided subsample of about 65 536 points; keeping every `m`-th
/// point of a surface and growing cells by `√m` keeps the occupancy, so the subsample's
/// occupancy at `c·√m` estimates the full cloud's at `c`.
fn choose_cell_size(
    positions: &[[f32; 3]],
    min: [f32; 3],
    extent: f32,
    params: &IndexParams,
) -> f32 {
    if let Some(size) = params.cell_size_m.filter(|s| s.is_finite() && *s > 0.0) {
        return size;
    }
    if extent.is_nan() || extent <= 0.0 || positions.len() < 2 {
        return 1.0;
    }
    let target = params.target_points_per_cell.clamp(1.0, 1e6);
    let stride = (positions.len() / 65_536).max(1);
    let sample: Vec<[f32; 3]> = positions
        .iter()
        .step_by(stride)
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .copied()
        .collect();
    let scale = (stride as f32).sqrt();
    let mut size = extent * (target / positions.len() as f32).sqrt();
    let mut keys = Vec::with_capacity(sample.len());
    for _ in 0..8 {
        let cell = (size * scale).max(extent / morton::MAX_COORD as f32);
        keys.clear();
        keys.extend(
            sample
                .iter()
                .map(|p| morton::encode(cell_coords(p, min, cell))),
        );
        keys.sort_unstable();
        keys.dedup();
        let occupancy = sample.len() as f32 / keys.len().max(1) as f32;
        let ratio = (target / occupancy).sqrt().clamp(0.25, 4.0);
        size *= ratio;
        if (0.9..=1.1).contains(&ratio) {
            break;
        }
    }
    size
}

#[cfg(test)]
mod tests;
