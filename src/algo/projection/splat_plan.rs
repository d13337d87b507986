//! Which worker splats which culling block, and in what order: nearest first, so that
//! most blocks hidden behind a front wall find it already in the worker's grid and are
//! not splatted at all ([`super::front_bound::BlockReach::splat_changes_nothing`]).
//!
//! Each worker takes a vertical strip of the image (the blocks whose box centre projects
//! into it, equal counts per strip; blocks whose centre is outside the image are dealt
//! out in turn), since a block's occluders lie in the same part of the image. Within a
//! strip, blocks go by the distance from the optic centre to their box. The plan only
//! decides how fast the grid fills: a block is skipped only when its splat would change
//! nothing, so the merged grid is the same for any plan.

use super::LocalView;
use super::cone::ViewCone;

/// The blocks of each worker, in splatting order.
pub(super) struct SplatPlan {
    pub strips: Vec<Vec<usize>>,
}

impl SplatPlan {
    /// The plan for `workers` workers over blocks with boxes `bounds` (blocks outside
    /// `cone` are left out).
    pub fn new(
        view: &LocalView,
        cone: &ViewCone,
        bounds: &[([f32; 3], [f32; 3])],
        workers: usize,
    ) -> Self {
        let workers = workers.max(1);
        // (column of the box centre's pixel, distance to the box, block).
        let mut placed: Vec<(f32, f32, usize)> = Vec::new();
        let mut elsewhere: Vec<(f32, usize)> = Vec::new();
        for (block, &(lo, hi)) in bounds.iter().enumerate() {
            if !cone.may_see(lo, hi) {
                continue;
            }
            let center = std::array::from_fn(|a| 0.5 * (lo[a] + hi[a]));
            let distance = box_distance(view.center, lo, hi);
            match view.project(center) {
                Some([u, ..]) => placed.push((u, distance, block)),
                None => elsewhere.push((distance, block)),
            }
        }
        placed.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.2.cmp(&b.2)));
        let per_strip = placed.len().div_ceil(workers).max(1);
        let mut strips: Vec<Vec<(f32, usize)>> = placed
            .chunks(per_strip)
            .map(|strip| strip.iter().map(|&(_, d, block)| (d, block)).collect())
            .collect();
        strips.resize_with(workers, Vec::new);
        for (k, entry) in elsewhere.into_iter().enumerate() {
            strips[k % workers].push(entry);
        }
        let strips = strips
            .into_iter()
            .map(|mut strip| {
                strip.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                strip.into_iter().map(|(_, block)| block).collect()
            })
            .collect();
        Self { strips }
    }
}

/// Distance from `p` to the box `[lo, hi]` (0 inside).
fn box_distance(p: [f32; 3], lo: [f32; 3], hi: [f32; 3]) -> f32 {
    (0..3)
        .map(|a| (lo[a] - p[a]).max(p[a] - hi[a]).max(0.0).powi(2))
        .sum::<f32>()
        .sqrt()
}
