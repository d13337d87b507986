//! Local spacing that a point off the surface cannot inflate.
//!
//! A point's spacing (mean distance to its nearest neighbours) sizes its splat in the
//! depth buffer, so that a sparse surface still hides what lies behind it. A point
//! floating off a surface (a photogrammetric outlier) has its nearest neighbours far away,
//! and its spacing would let one stray point hide metres of surface around it. Splats
//! exist to close the gaps between neighbouring points of a surface; a point far from
//! neighbours that lie close together has no gap to close. So a point whose spacing
//! exceeds [`MAX_OVER_MEDIAN`] times the median spacing of its [`NEIGHBOURS`] nearest
//! points gets spacing 0: its splat covers its own depth cell only. A point of a sparse
//! surface keeps its spacing, since its neighbours share it.
//!
//! Only suspects are queried: points in coarse cells (of at least [`GROUP_POINTS`] points
//! on average) whose 3 × 3 × 3 block holds few points, or whose spacing exceeds
//! [`MAX_OVER_MEDIAN`] times the block's median. Any lone point is such a suspect.

use rayon::prelude::*;

use super::SpatialIndex;

/// Points a coarse cell holds on average, at least.
const GROUP_POINTS: usize = 48;

/// Neighbours whose spacing a suspect is compared with.
const NEIGHBOURS: usize = 16;

/// Largest spacing a point may have, in medians of its neighbours', before it counts as
/// lone.
pub const MAX_OVER_MEDIAN: f32 = 3.0;

impl SpatialIndex {
    /// Sets the spacing of each lone slot (`spacing_by_slot`, slot order) to 0 (see the
    /// module docs). Needs the neighbour queries (before
    /// [`Self::release_neighbour_queries`]).
    pub fn zero_lone_spacing(&self, spacing_by_slot: &mut [f32]) {
        assert_eq!(spacing_by_slot.len(), self.len(), "one spacing per slot");
        if self.is_empty() {
            return;
        }
        let suspects = self.lone_suspects(spacing_by_slot);
        let spacing = &*spacing_by_slot;
        let lone: Vec<usize> = suspects
            .into_par_iter()
            .map_init(Vec::new, |near, slot| {
                self.knn_slots(self.positions[slot], NEIGHBOURS + 1, near);
                let mut theirs: Vec<f32> = near
                    .iter()
                    .filter(|n| n.1 as usize != slot)
                    .map(|n| spacing[n.1 as usize])
                    .collect();
                if theirs.is_empty() {
                    return None;
                }
                let mid = theirs.len() / 2;
                let (_, median, _) = theirs.select_nth_unstable_by(mid, f32::total_cmp);
                (spacing[slot] > MAX_OVER_MEDIAN * *median).then_some(slot)
            })
            .flatten()
            .collect();
        for slot in lone {
            spacing_by_slot[slot] = 0.0;
        }
    }

    /// The slots worth a neighbour query (see the module docs), ascending.
    fn lone_suspects(&self, spacing: &[f32]) -> Vec<usize> {
        let mut level = 0;
        while level < self.top_level && self.len() < GROUP_POINTS * self.level_cell_count(level) {
            level += 1;
        }
        let cells = self.level_cells(level);
        let runs = cells.run_count();
        // Per coarse cell: the median spacing of its points, and how many they are.
        let medians: Vec<(f32, usize)> = (0..runs)
            .into_par_iter()
            .map(|run| {
                let mut values = spacing[self.slots_of_cells(cells.cells(run))].to_vec();
                let n = values.len();
                let (_, median, _) = values.select_nth_unstable_by(n / 2, f32::total_cmp);
                (*median, n)
            })
            .collect();
        (0..runs)
            .into_par_iter()
            .flat_map_iter(|run| {
                let centre = self
                    .coarse_coords(cells.cells(run).start, level)
                    .map(i64::from);
                let mut block: Vec<(f32, usize)> = SpatialIndex::block_coords(level, centre)
                    .filter_map(|c| cells.run(c))
                    .map(|r| medians[r])
                    .collect();
                let points: usize = block.iter().map(|&(_, n)| n).sum();
                // The block's median spacing, each cell's median weighted by its points.
                block.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
                let mut seen = 0;
                let median = block
                    .iter()
                    .find(|&&(_, n)| {
                        seen += n;
                        seen > points / 2
                    })
                    .map_or(0.0, |&(m, _)| m);
                let few = points < GROUP_POINTS;
                let slots = self.slots_of_cells(cells.cells(run));
                slots.filter(move |&s| few || spacing[s] > MAX_OVER_MEDIAN * median)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use crate::algo::spatial_index::{IndexParams, SpatialIndex};
    use crate::testing::clouds::jittered_plane;
    use crate::util::rng::SplitMix64;

    /// Points floating off a dense wall lose their large spacing; a sparse wall beside it
    /// keeps its own.
    #[test]
    fn lone_points_lose_their_spacing_and_sparse_surfaces_do_not() {
        let mut rng = SplitMix64::new(4);
        let dense = jittered_plane(2.0, 2.0, 0.0, 0.01, &mut rng);
        let sparse: Vec<[f32; 3]> = jittered_plane(2.0, 2.0, 0.0, 0.08, &mut rng)
            .into_iter()
            .map(|p| [p[0] + 3.0, p[1], p[2]])
            .collect();
        let lone = [[0.5, 0.5, 0.3], [1.5, 1.2, -0.4], [1.0, 1.7, 0.08]];
        let positions = [dense.clone(), sparse.clone(), lone.to_vec()].concat();
        let index = SpatialIndex::build(&positions, &IndexParams::default());
        let raw = index.local_spacing_by_slot(4);
        let mut capped = raw.clone();
        index.zero_lone_spacing(&mut capped);
        let (raw, capped) = (index.to_cloud_order(&raw), index.to_cloud_order(&capped));
        for k in 0..lone.len() {
            let i = dense.len() + sparse.len() + k;
            assert!(
                raw[i] > 0.07,
                "a lone point's raw spacing is large: {}",
                raw[i]
            );
            assert_eq!(capped[i], 0.0, "lone point {k}");
        }
        let sparse_points = dense.len()..dense.len() + sparse.len();
        let kept = sparse_points
            .clone()
            .filter(|&i| capped[i] == raw[i])
            .count();
        assert!(
            kept * 100 >= 99 * sparse.len(),
            "{kept} of {} kept",
            sparse.len()
        );
        let changed = raw.iter().zip(&capped).filter(|(a, b)| a != b).count();
        assert!(
            changed < positions.len() / 100,
            "{changed} spacings changed"
        );
    }
}
