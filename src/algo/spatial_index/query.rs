//! k-nearest-neighbour and radius queries over a [`SpatialIndex`].

use std::ops::Range;

use rayon::prelude::*;

use super::{SpatialIndex, morton};
use crate::util::prefetch::prefetch;

/// A neighbour found by a query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbor {
    /// Index of the point in the cloud.
    pub index: u32,
    /// Squared distance to the query, m².
    pub dist2: f32,
}

/// A candidate as `(squared distance, slot)`; ties break on the slot, so results are
/// deterministic.
pub(crate) type SlotNeighbor = (f32, u32);

/// Squared Euclidean distance.
pub(crate) fn dist2(a: [f32; 3], b: [f32; 3]) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// Keeps `best` as the `k` smallest candidates seen, in ascending order.
fn push_top_k(best: &mut Vec<SlotNeighbor>, k: usize, candidate: SlotNeighbor) {
    if best.len() == k {
        match best.last() {
            Some(&worst) if candidate < worst => {
                best.pop();
            }
            _ => return,
        }
    } else if candidate.0.is_nan() {
        return;
    }
    let mut at = best.len();
    while at > 0 && candidate < best[at - 1] {
        at -= 1;
    }
    best.insert(at, candidate);
}

/// Total order on candidates: distance, then slot.
fn by_distance(a: &SlotNeighbor, b: &SlotNeighbor) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// Reduces candidate keys `dist².to_bits() << 32 | slot` to the `k` smallest, ascending.
/// Squared distances are never negative, so their bits order like the floats (NaN last).
fn keep_k_smallest(keys: &mut Vec<u64>, k: usize) {
    if keys.len() > k && k > 0 {
        keys.select_nth_unstable(k - 1);
    }
    keys.truncate(k);
    keys.sort_unstable();
}

impl SpatialIndex {
    /// Continuous grid coordinates of a local position.
    fn grid_coords(&self, q: [f32; 3]) -> [f32; 3] {
        std::array::from_fn(|a| (q[a] - self.min[a]) / self.cell_size)
    }

    /// The level-`level` cell holding grid coordinates `g`, and the distance from `g`'s
    /// position to the boundary of the 3×3×3 block of such cells around it (metres).
    fn block_at(&self, g: [f32; 3], level: u32) -> ([i64; 3], f32) {
        let scale = (1u64 << level) as f32;
        let center = g.map(|x| (x / scale).floor() as i64);
        let inside = (0..3)
            .map(|a| {
                let t = g[a] / scale - center[a] as f32;
                t.min(1.0 - t)
            })
            .fold(f32::INFINITY, f32::min);
        (center, self.cell_size * scale * (1.0 + inside.max(0.0)))
    }

    /// The range of occupied fine-cell numbers inside the level-`level` cell `cell`.
    pub(crate) fn cell_ids(&self, level: u32, cell: [u32; 3]) -> Range<usize> {
        let key = morton::encode(cell);
        if level == 0 {
            let table = self
                .table
                .as_ref()
                .expect("a neighbour query after SpatialIndex::release_neighbour_queries");
            return match table.get(key) {
                Some(id) => id as usize..id as usize + 1,
                None => 0..0,
            };
        }
        let shift = 3 * level;
        let lo = self.cell_keys.partition_point(|&k| k < key << shift);
        let hi = lo + self.cell_keys[lo..].partition_point(|&k| k < (key + 1) << shift);
        lo..hi
    }

    /// The slot range of the level-`level` cell `cell`, if it holds points.
    pub(crate) fn cell_range(&self, level: u32, cell: [u32; 3]) -> Option<Range<usize>> {
        let ids = self.cell_ids(level, cell);
        (!ids.is_empty()).then(|| self.slots_of_cells(ids))
    }

    /// The slots of fine cell `id`.
    pub(crate) fn cell_slots(&self, id: usize) -> Range<usize> {
        self.cell_start[id] as usize..self.cell_start[id + 1] as usize
    }

    /// The fine cell holding `slot`.
    pub(crate) fn cell_of_slot(&self, slot: usize) -> usize {
        self.cell_start.partition_point(|&s| s as usize <= slot) - 1
    }

    /// The slots of the consecutive fine cells `cells`.
    pub(crate) fn slots_of_cells(&self, cells: Range<usize>) -> Range<usize> {
        self.cell_start[cells.start] as usize..self.cell_start[cells.end] as usize
    }

    /// Starts loading what a walk over the consecutive fine cells `cells` reads first:
    /// their keys and slot bounds ([`prefetch`]).
    pub(crate) fn prefetch_cells(&self, cells: Range<usize>) {
        prefetch(&self.cell_keys[cells.clone()], 256);
        prefetch(&self.cell_start[cells.start..=cells.end], 128);
    }

    /// Grid coordinates of the level-`level` cell holding fine cell `id`.
    pub(crate) fn coarse_coords(&self, id: usize, level: u32) -> [u32; 3] {
        morton::decode(self.cell_keys[id] >> (3 * level))
    }

    /// The box of fine cell `id`, bit for bit as [`Self::level_box`] gives it at level 0, from
    /// `coarse`, the coordinates of the level-`level` cell holding it: only the key's low
    /// bits are decoded (region growing finds the boxes of a run's cells at every wave
    /// that judges the run).
    pub(crate) fn cell_box_within(
        &self,
        id: usize,
        level: u32,
        coarse: [u32; 3],
    ) -> ([f32; 3], [f32; 3]) {
        let low = morton::decode_low(self.cell_keys[id], level);
        let c: [u32; 3] = std::array::from_fn(|a| coarse[a] << level | low[a]);
        debug_assert_eq!(
            c,
            self.coarse_coords(id, 0),
            "cell {id} is outside {coarse:?}"
        );
        let size = self.cell_size;
        let lo: [f32; 3] = std::array::from_fn(|a| self.min[a] + c[a] as f32 * size);
        (lo, lo.map(|x| x + size))
    }

    /// The axis-aligned box of the level-`level` cell holding fine cell `id`.
    pub(crate) fn level_box(&self, id: usize, level: u32) -> ([f32; 3], [f32; 3]) {
        let size = self.cell_size * (1u64 << level) as f32;
        let c = self.coarse_coords(id, level);
        let lo: [f32; 3] = std::array::from_fn(|a| self.min[a] + c[a] as f32 * size);
        (lo, lo.map(|x| x + size))
    }

    /// The first level whose cells are at least `radius` wide (capped at the top level).
    pub(crate) fn level_for_radius(&self, radius: f32) -> u32 {
        (0..=self.top_level)
            .find(|&j| self.cell_size * (1u64 << j) as f32 >= radius)
            .unwrap_or(self.top_level)
    }

    /// The largest grid coordinate of any level-`level` cell.
    pub(crate) fn max_coord(level: u32) -> i64 {
        i64::from(morton::MAX_COORD >> level)
    }

    /// Calls `visit` with the slot range of every occupied level-`level` cell of the
    /// 3×3×3 block around `center`.
    pub(crate) fn for_block(
        &self,
        level: u32,
        center: [i64; 3],
        mut visit: impl FnMut(Range<usize>),
    ) {
        for c in Self::block_coords(level, center) {
            if let Some(range) = self.cell_range(level, c) {
                visit(range);
            }
        }
    }

    /// The coordinates of the level-`level` cells of the 3×3×3 block around `center` that
    /// lie inside the grid, z outermost and x innermost (a fixed, deterministic order).
    pub(crate) fn block_coords(level: u32, center: [i64; 3]) -> impl Iterator<Item = [u32; 3]> {
        let limit = Self::max_coord(level);
        (-1..=1)
            .flat_map(move |dz| {
                (-1..=1).flat_map(move |dy| {
                    (-1..=1).map(move |dx| [center[0] + dx, center[1] + dy, center[2] + dz])
                })
            })
            .filter(move |c| c.iter().all(|&v| (0..=limit).contains(&v)))
            .map(|c| c.map(|v| v as u32))
    }

    /// The `k` nearest indexed points to `q` as (dist², slot), ascending.
    pub(crate) fn knn_slots(&self, q: [f32; 3], k: usize, best: &mut Vec<SlotNeighbor>) {
        best.clear();
        if k == 0 || self.is_empty() || !q.iter().all(|c| c.is_finite()) {
            return;
        }
        let g = self.grid_coords(q);
        for level in 0..=self.top_level {
            best.clear();
            let (center, margin) = self.block_at(g, level);
            self.for_block(level, center, |range| {
                for slot in range {
                    push_top_k(best, k, (dist2(q, self.positions[slot]), slot as u32));
                }
            });
            let covers_all = level == self.top_level && center.iter().all(|c| (-1..=1).contains(c));
            if covers_all || (best.len() == k && best[k - 1].0 <= margin * margin) {
                return;
            }
        }
        best.clear();
        for (slot, p) in self.positions.iter().enumerate() {
            push_top_k(best, k, (dist2(q, *p), slot as u32));
        }
    }

    /// The indexed points within `radius` of `q` as (dist², slot), in slot-range order.
    pub(crate) fn radius_slots(&self, q: [f32; 3], radius: f32, out: &mut Vec<SlotNeighbor>) {
        out.clear();
        if self.is_empty() || radius.is_nan() || radius < 0.0 || !q.iter().all(|c| c.is_finite()) {
            return;
        }
        let r2 = radius * radius;
        let mut push = |range: Range<usize>| {
            for slot in range {
                let d = dist2(q, self.positions[slot]);
                if d <= r2 {
                    out.push((d, slot as u32));
                }
            }
        };
        let level = (0..=self.top_level).find(|&j| self.cell_size * (1u64 << j) as f32 >= radius);
        match level {
            Some(level) => {
                let (center, _) = self.block_at(self.grid_coords(q), level);
                self.for_block(level, center, push);
            }
            None => push(0..self.positions.len()),
        }
    }

    /// The `k` nearest indexed points to `query` (the point itself included when `query`
    /// is an indexed position), nearest first; ties go to the lower slot.
    pub fn knn(&self, query: [f32; 3], k: usize, out: &mut Vec<Neighbor>) {
        let mut best = Vec::with_capacity(k);
        self.knn_slots(query, k, &mut best);
        self.to_neighbors(&best, out);
    }

    /// All indexed points within `radius_m` of `query`, nearest first.
    pub fn radius(&self, query: [f32; 3], radius_m: f32, out: &mut Vec<Neighbor>) {
        let mut found = Vec::new();
        self.radius_slots(query, radius_m, &mut found);
        found.sort_unstable_by(by_distance);
        self.to_neighbors(&found, out);
    }

    /// Converts slot neighbours to cloud indices.
    fn to_neighbors(&self, found: &[SlotNeighbor], out: &mut Vec<Neighbor>) {
        out.clear();
        out.extend(found.iter().map(|&(dist2, slot)| Neighbor {
            index: self.original[slot as usize],
            dist2,
        }));
    }

    /// Runs `f(slot, neighbours)` for every indexed point with its `k` nearest neighbours
    /// (itself included), in parallel; results come back in slot order.
    ///
    /// The candidates of a cell's 3×3×3 block are gathered once for all its points; a
    /// point whose k-th neighbour could lie outside the block falls back to
    /// [`Self::knn_slots`].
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
        const CELLS_PER_TASK: usize = 64;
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
            let mut candidate_slots: Vec<u32> = Vec::new();
            let mut candidate_positions: Vec<[f32; 3]> = Vec::new();
            let mut best = Vec::new();
            let mut keys: Vec<u64> = Vec::new();
            let mut distances: Vec<f32> = Vec::new();
            let mut previous_kth2 = f32::INFINITY;
            for cell in cells {
                candidate_slots.clear();
                candidate_positions.clear();
                let center = morton::decode(self.cell_keys[cell]).map(i64::from);
                self.for_block(0, center, |range| {
                    candidate_slots.extend(range.start as u32..range.end as u32);
                    candidate_positions.extend_from_slice(&self.positions[range]);
                });
                let own = self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize;
                for slot in own {
                    let q = self.positions[slot];
                    // Neighbouring points have similar k-th distances: keep only the
                    // candidates within 1.5× the previous one (all of them if that
                    // leaves fewer than k), so the selection works on few keys.
                    distances.clear();
                    distances.extend(candidate_positions.iter().map(|p| dist2(q, *p)));
                    let mut cutoff = 2.25 * previous_kth2;
                    loop {
                        keys.clear();
                        keys.extend(
                            distances
                                .iter()
                                .zip(&candidate_slots)
                                .filter(|(d, _)| **d <= cutoff)
                                .map(|(d, &s)| u64::from(d.to_bits()) << 32 | u64::from(s)),
                        );
                        if keys.len() >= k || cutoff == f32::INFINITY {
                            break;
                        }
                        cutoff = f32::INFINITY;
                    }
                    keep_k_smallest(&mut keys, k);
                    if let Some(&last) = keys.last() {
                        previous_kth2 = f32::from_bits((last >> 32) as u32);
                    }
                    best.clear();
                    best.extend(
                        keys.iter()
                            .map(|&key| (f32::from_bits((key >> 32) as u32), key as u32))
                            .filter(|n| !n.0.is_nan()),
                    );
                    let (_, margin) = self.block_at(self.grid_coords(q), 0);
                    let exact = best.len() == k && best[k - 1].0 <= margin * margin;
                    if !exact {
                        self.knn_slots(q, k, &mut best);
                    }
                    (out.0[slot - first_slot], out.1[slot - first_slot]) = f(slot, &best);
                }
            }
        });
        results
    }
}
