//! k-NN of every indexed point at once (normals, spacing, outlier removal).
//!
//! The points are taken cell by cell in Morton order. A cell's candidates are the points
//! of the 3×3×3 block of fine cells around it, gathered once for all its points. A point
//! whose k-th candidate lies farther than the block's boundary is finished by widening:
//! the fine cells outside the block that the ball of that k-th distance reaches are added
//! (the true k nearest lie inside that ball). Only a point whose ball reaches past the
//! 5×5×5 block falls back to [`SpatialIndex::knn_slots`]. Consecutive cells share most
//! of their blocks, so each task looks fine cells up through [`NearCells`], a small cache
//! in front of the index's hash table.

use std::ops::Range;

use rayon::prelude::*;

use super::query::{SlotNeighbor, box_gap2, dist2, keep_k_smallest};
use super::{SpatialIndex, morton};

/// Fine cells per parallel task.
const CELLS_PER_TASK: usize = 64;

/// Cells per axis of the widest block a point is finished in before falling back.
const WIDEST_BLOCK: i64 = 5;

/// A direct-mapped cache of fine-cell lookups, indexed by the low 3 bits of each
/// coordinate: cells closer than 8 along every axis never evict each other, so a task's
/// run of neighbouring cells finds its blocks in it.
struct NearCells {
    /// `(Morton key, first slot, end slot)`; `u64::MAX` marks an empty entry.
    entries: Vec<(u64, u32, u32)>,
}

impl NearCells {
    fn new() -> Self {
        Self {
            entries: vec![(u64::MAX, 0, 0); 512],
        }
    }

    /// The slot range of fine cell `cell` (empty when it holds no points).
    fn slots(&mut self, index: &SpatialIndex, cell: [u32; 3]) -> Range<usize> {
        let key = morton::encode(cell);
        let entry = &mut self.entries[(key & 511) as usize];
        if entry.0 != key {
            let range = index.cell_range(0, cell).unwrap_or(0..0);
            *entry = (key, range.start as u32, range.end as u32);
        }
        entry.1 as usize..entry.2 as usize
    }
}

/// Packs a candidate as a key that sorts by distance, then slot (distances are never
/// negative, so their bits order like the floats).
fn candidate_key(d2: f32, slot: u32) -> u64 {
    u64::from(d2.to_bits()) << 32 | u64::from(slot)
}

impl SpatialIndex {
    /// Runs `f(slot, neighbours)` for every indexed point with its `k` nearest neighbours
    /// (itself included, nearest first, ties to the lower slot), in parallel; results
    /// come back in slot order.
    pub(crate) fn par_map_knn<T, F>(&self, k: usize, f: F) -> Vec<T>
    where
        T: Send + Default + Clone,
        F: Fn(usize, &[SlotNeighbor]) -> T + Sync,
    {
        self.par_map_knn_pair(k, |slot, n| (f(slot, n), ())).0
    }

    /// [`Self::par_map_knn`] for an `f` with two results, returned as two columns in slot
    /// order. Each is written in place: no column of pairs to split afterwards (which
    /// would hold both columns' memory twice).
    pub(crate) fn par_map_knn_pair<T, U, F>(&self, k: usize, f: F) -> (Vec<T>, Vec<U>)
    where
        T: Send + Default + Clone,
        U: Send + Default + Clone,
        F: Fn(usize, &[SlotNeighbor]) -> (T, U) + Sync,
    {
        let task_cells = |task: usize| {
            task * CELLS_PER_TASK..((task + 1) * CELLS_PER_TASK).min(self.cell_keys.len())
        };
        // Each task owns the consecutive slots of its cells and writes their results in
        // place: no per-task vectors to concatenate (a second copy of the output).
        let mut results = (
            vec![T::default(); self.len()],
            vec![U::default(); self.len()],
        );
        let mut parts = Vec::new();
        let mut rest = (results.0.as_mut_slice(), results.1.as_mut_slice());
        for task in 0..self.cell_keys.len().div_ceil(CELLS_PER_TASK) {
            let cells = task_cells(task);
            let len = (self.cell_start[cells.end] - self.cell_start[cells.start]) as usize;
            let (part_a, tail_a) = std::mem::take(&mut rest.0).split_at_mut(len);
            let (part_b, tail_b) = std::mem::take(&mut rest.1).split_at_mut(len);
            parts.push((part_a, part_b));
            rest = (tail_a, tail_b);
        }
        parts.into_par_iter().enumerate().for_each(|(task, out)| {
            let cells = task_cells(task);
            let first_slot = self.cell_start[cells.start] as usize;
            let mut search = CellSearch::new(self, k);
            for cell in cells {
                search.gather_block(cell);
                let own = self.cell_slots(cell);
                for slot in own {
                    let best = search.nearest(slot);
                    (out.0[slot - first_slot], out.1[slot - first_slot]) = f(slot, best);
                }
            }
        });
        results
    }
}

/// One task's k-NN state: the current cell's block of candidates and the scratch buffers.
struct CellSearch<'a> {
    index: &'a SpatialIndex,
    k: usize,
    near: NearCells,
    /// The current cell's grid coordinates.
    centre: [i64; 3],
    candidate_slots: Vec<u32>,
    candidate_positions: Vec<[f32; 3]>,
    distances: Vec<f32>,
    keys: Vec<u64>,
    best: Vec<SlotNeighbor>,
    /// The previous point's k-th squared distance (neighbouring points have similar
    /// ones).
    previous_kth2: f32,
}

impl<'a> CellSearch<'a> {
    fn new(index: &'a SpatialIndex, k: usize) -> Self {
        Self {
            index,
            k,
            near: NearCells::new(),
            centre: [0; 3],
            candidate_slots: Vec::new(),
            candidate_positions: Vec::new(),
            distances: Vec::new(),
            keys: Vec::new(),
            best: Vec::new(),
            previous_kth2: f32::INFINITY,
        }
    }

    /// Collects the points of the 3×3×3 block around fine cell `cell`.
    fn gather_block(&mut self, cell: usize) {
        let index = self.index;
        self.candidate_slots.clear();
        self.candidate_positions.clear();
        self.centre = morton::decode(index.cell_keys[cell]).map(i64::from);
        for c in SpatialIndex::block_coords(0, self.centre) {
            let range = self.near.slots(index, c);
            self.candidate_slots
                .extend(range.start as u32..range.end as u32);
            self.candidate_positions
                .extend_from_slice(&index.positions[range]);
        }
    }

    /// The `k` nearest points to the point in `slot` (of the current cell), nearest first.
    fn nearest(&mut self, slot: usize) -> &[SlotNeighbor] {
        let (index, k) = (self.index, self.k);
        let q = index.positions[slot];
        // Keep only the candidates within 1.2× the previous k-th distance (within 2× if
        // that leaves fewer than k, then all of them), so the selection works on few keys.
        self.distances.clear();
        self.distances
            .extend(self.candidate_positions.iter().map(|p| dist2(q, *p)));
        let mut cutoff = 1.44 * self.previous_kth2;
        let mut widened = false;
        loop {
            self.keys.clear();
            self.keys.extend(
                self.distances
                    .iter()
                    .zip(&self.candidate_slots)
                    .filter(|(d, _)| **d <= cutoff)
                    .map(|(d, &s)| candidate_key(*d, s)),
            );
            if self.keys.len() >= k || cutoff == f32::INFINITY {
                break;
            }
            cutoff = if widened {
                f32::INFINITY
            } else {
                4.0 * self.previous_kth2
            };
            widened = true;
        }
        keep_k_smallest(&mut self.keys, k);
        let kth2 = self.kth2();
        if let Some(kth2) = kth2 {
            self.previous_kth2 = kth2;
        }
        let (_, margin) = index.block_at(index.grid_coords(q), 0);
        let inside_block = kth2.is_some_and(|d| d <= margin * margin);
        let finished = inside_block || kth2.is_some_and(|d| self.widen(q, d));
        if finished {
            self.best.clear();
            self.best.extend(
                self.keys
                    .iter()
                    .map(|&key| (f32::from_bits((key >> 32) as u32), key as u32)),
            );
        } else {
            index.knn_slots(q, k, &mut self.best);
        }
        &self.best
    }

    /// The k-th squared distance of the kept keys, when there are k finite ones.
    fn kth2(&self) -> Option<f32> {
        let last = *self.keys.get(self.k.checked_sub(1)?)?;
        Some(f32::from_bits((last >> 32) as u32)).filter(|d| d.is_finite())
    }

    /// Adds to the kept keys the points, outside the current block, of the fine cells
    /// that the ball of squared radius `reach2` around `q` touches, and keeps the k
    /// nearest. `false` (keys untouched) when the ball leaves the 5×5×5 block.
    fn widen(&mut self, q: [f32; 3], reach2: f32) -> bool {
        let index = self.index;
        // A little slack: a cell the rounding would drop must still be searched.
        let reach = reach2.sqrt() * (1.0 + 1e-5) + index.cell_size * 1e-6;
        let half = WIDEST_BLOCK / 2;
        let span: [(i64, i64); 3] = std::array::from_fn(|a| {
            let at = |x: f32| ((x - index.min[a]) / index.cell_size).floor() as i64;
            (at(q[a] - reach), at(q[a] + reach))
        });
        if (0..3).any(|a| span[a].0 < self.centre[a] - half || span[a].1 > self.centre[a] + half) {
            return false;
        }
        let limit = SpatialIndex::max_coord(0);
        for z in span[2].0.max(0)..=span[2].1.min(limit) {
            for y in span[1].0.max(0)..=span[1].1.min(limit) {
                for x in span[0].0.max(0)..=span[0].1.min(limit) {
                    let c = [x, y, z];
                    if (0..3).all(|a| (c[a] - self.centre[a]).abs() <= 1) {
                        continue;
                    }
                    let c = c.map(|v| v as u32);
                    if box_gap2(q, index.coarse_box(0, c)) > reach * reach {
                        continue;
                    }
                    let range = self.near.slots(index, c);
                    for slot in range {
                        let d2 = dist2(q, index.positions[slot]);
                        if d2 <= reach2 {
                            self.keys.push(candidate_key(d2, slot as u32));
                        }
                    }
                }
            }
        }
        keep_k_smallest(&mut self.keys, self.k);
        true
    }
}
