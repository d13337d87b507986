//! k-nearest-neighbour and radius queries over a [`SpatialIndex`].

use std::ops::Range;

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

/// Squared distance from `q` to the box `(lo, hi)` (0 inside it).
pub(crate) fn box_gap2(q: [f32; 3], (lo, hi): ([f32; 3], [f32; 3])) -> f32 {
    (0..3)
        .map(|a| (lo[a] - q[a]).max(q[a] - hi[a]).max(0.0).powi(2))
        .sum()
}

/// Total order on candidates: distance, then slot.
fn by_distance(a: &SlotNeighbor, b: &SlotNeighbor) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// Reduces candidate keys `dist².to_bits() << 32 | slot` to the `k` smallest, ascending.
/// Squared distances are never negative, so their bits order like the floats (NaN last).
pub(crate) fn keep_k_smallest(keys: &mut Vec<u64>, k: usize) {
    if keys.len() > k && k > 0 {
        keys.select_nth_unstable(k - 1);
    }
    keys.truncate(k);
    keys.sort_unstable();
}

impl SpatialIndex {
    /// Continuous grid coordinates of a local position.
    pub(crate) fn grid_coords(&self, q: [f32; 3]) -> [f32; 3] {
        std::array::from_fn(|a| (q[a] - self.min[a]) / self.cell_size)
    }

    /// The level-`level` cell holding grid coordinates `g`, and the distance from `g`'s
    /// position to the boundary of the 3×3×3 block of such cells around it (metres).
    pub(crate) fn block_at(&self, g: [f32; 3], level: u32) -> ([i64; 3], f32) {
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
        self.coarse_box(level, self.coarse_coords(id, level))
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
        self.for_block_cells(level, center, |_, ids| {
            if !ids.is_empty() {
                visit(self.slots_of_cells(ids));
            }
        });
    }

    /// Calls `visit(coordinates, fine-cell numbers)` for every level-`level` cell of the
    /// 3×3×3 block around `center` inside the grid (in [`Self::block_coords`] order).
    pub(crate) fn for_block_cells(
        &self,
        level: u32,
        center: [i64; 3],
        mut visit: impl FnMut([u32; 3], Range<usize>),
    ) {
        if level == 0 {
            for c in Self::block_coords(0, center) {
                visit(c, self.cell_ids(0, c));
            }
            return;
        }
        let limit = Self::max_coord(level);
        if center.iter().any(|&v| v < -1 || v > limit + 1) {
            return;
        }
        let corner = |d: i64| center.map(|v| (v + d).clamp(0, limit) as u32);
        self.for_box_cells(level, corner(-1), corner(1), visit);
    }

    /// Calls `visit(coordinates, fine-cell numbers)` for every level-`level` cell with
    /// coordinates from `lo` to `hi` (inclusive), z outermost and x innermost.
    ///
    /// The cells are found by binary search, first of the key range of the whole box
    /// (Morton order grows with each coordinate, so its corners hold the smallest and
    /// largest keys), then of each cell within that range: the searches of one box stay
    /// within a few cache lines.
    fn for_box_cells(
        &self,
        level: u32,
        lo: [u32; 3],
        hi: [u32; 3],
        mut visit: impl FnMut([u32; 3], Range<usize>),
    ) {
        let shift = 3 * level;
        let keys = &self.cell_keys;
        let first = keys.partition_point(|&k| k < morton::encode(lo) << shift);
        let end = first + keys[first..].partition_point(|&k| k < (morton::encode(hi) + 1) << shift);
        let window = &keys[first..end];
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    let key = morton::encode([x, y, z]);
                    let from = window.partition_point(|&k| k < key << shift);
                    let to = from + window[from..].partition_point(|&k| k < (key + 1) << shift);
                    visit([x, y, z], first + from..first + to);
                }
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
    ///
    /// The 3×3×3 block of fine cells around `q` answers most queries. Otherwise a bound
    /// on the k-th distance is found (that block's k-th candidate, or for a query with
    /// few points near it, `k` points of the nearest cells of the first coarser block that
    /// holds `k`), and the cells that the ball of that bound touches are searched
    /// ([`Self::knn_within`]).
    pub(crate) fn knn_slots(&self, q: [f32; 3], k: usize, best: &mut Vec<SlotNeighbor>) {
        best.clear();
        if k == 0 || self.is_empty() || !q.iter().all(|c| c.is_finite()) {
            return;
        }
        let g = self.grid_coords(q);
        let (center, margin) = self.block_at(g, 0);
        self.for_block(0, center, |range| {
            for slot in range {
                push_top_k(best, k, (dist2(q, self.positions[slot]), slot as u32));
            }
        });
        if best.len() == k {
            let reach2 = best[k - 1].0;
            if reach2 > margin * margin {
                self.knn_within(q, k, reach2, best);
            }
            return;
        }
        for level in 1..=self.top_level {
            let (center, _) = self.block_at(g, level);
            if let Some(reach2) = self.reach_bound(q, k, level, center) {
                self.knn_within(q, k, reach2, best);
                return;
            }
        }
        // Fewer than k points in all, or a query far outside the grid. A point at a
        // non-finite position is nobody's neighbour.
        best.clear();
        for (slot, p) in self.positions.iter().enumerate() {
            let d = dist2(q, *p);
            if d.is_finite() {
                push_top_k(best, k, (d, slot as u32));
            }
        }
    }

    /// An upper bound on the squared distance from `q` to its k-th neighbour: the
    /// farthest of `k` points taken from the occupied cells of the level-`level` block
    /// around `center`, nearest cell first; `None` when the block holds fewer than `k`.
    fn reach_bound(&self, q: [f32; 3], k: usize, level: u32, center: [i64; 3]) -> Option<f32> {
        let mut cells: Vec<(f32, Range<usize>)> = Vec::with_capacity(27);
        self.for_block_cells(level, center, |c, ids| {
            if !ids.is_empty() {
                cells.push((
                    box_gap2(q, self.coarse_box(level, c)),
                    self.slots_of_cells(ids),
                ));
            }
        });
        if cells.iter().map(|(_, slots)| slots.len()).sum::<usize>() < k {
            return None;
        }
        cells.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut reach2 = 0.0f32;
        let mut taken = 0;
        for (_, slots) in cells {
            for slot in slots.take(k - taken) {
                reach2 = reach2.max(dist2(q, self.positions[slot]));
                taken += 1;
            }
            if taken == k {
                break;
            }
        }
        // A non-finite position must not make the bound useless.
        reach2.is_finite().then_some(reach2)
    }

    /// The `k` nearest points to `q`, given that at least `k` lie within `reach2`
    /// (squared): the cells of the first level at least half the bound wide that the
    /// ball of the bound touches are visited nearest first, and only their fine cells
    /// whose boxes come closer than the current k-th distance are scanned.
    fn knn_within(&self, q: [f32; 3], k: usize, reach2: f32, best: &mut Vec<SlotNeighbor>) {
        best.clear();
        // Slack, so that rounding in a box's bounds never drops a cell holding a point at
        // exactly the bound.
        let slack = |d2: f32| d2 * (1.0 + 1e-5) + (self.cell_size * 1e-6).powi(2);
        let reach = slack(reach2).sqrt();
        let level = self.level_for_radius(0.5 * reach);
        let size = self.cell_size * (1u64 << level) as f32;
        let limit = Self::max_coord(level);
        let at =
            |a: usize, x: f32| ((x - self.min[a]) / size).floor().clamp(0.0, limit as f32) as u32;
        let lo: [u32; 3] = std::array::from_fn(|a| at(a, q[a] - reach));
        let hi: [u32; 3] = std::array::from_fn(|a| at(a, q[a] + reach));
        let mut cells: Vec<(f32, [u32; 3], Range<usize>)> = Vec::new();
        self.for_box_cells(level, lo, hi, |c, ids| {
            let gap2 = box_gap2(q, self.coarse_box(level, c));
            if !ids.is_empty() && gap2 <= slack(reach2) {
                cells.push((gap2, c, ids));
            }
        });
        cells.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let bound = |best: &Vec<SlotNeighbor>| {
            slack(if best.len() == k {
                best[k - 1].0
            } else {
                reach2
            })
        };
        for (gap2, coarse, ids) in cells {
            if gap2 > bound(best) {
                break;
            }
            for id in ids {
                if box_gap2(q, self.cell_box_within(id, level, coarse)) > bound(best) {
                    continue;
                }
                for slot in self.cell_slots(id) {
                    let d = dist2(q, self.positions[slot]);
                    if d <= reach2 {
                        push_top_k(best, k, (d, slot as u32));
                    }
                }
            }
        }
    }

    /// The box of the level-`level` cell with grid coordinates `cell`.
    pub(crate) fn coarse_box(&self, level: u32, cell: [u32; 3]) -> ([f32; 3], [f32; 3]) {
        let size = self.cell_size * (1u64 << level) as f32;
        let lo: [f32; 3] = std::array::from_fn(|a| self.min[a] + cell[a] as f32 * size);
        (lo, lo.map(|x| x + size))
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
}
