//! The seeds of each class split into patches: growth judges a candidate's colour against
//! the patch it grows from, not the whole class (the lichen of one wall is not the lichen
//! of another: a grey-green patch among yellow ones must not be judged by the yellow).
//!
//! A patch is a connected set of runs (cells at least the growth radius wide, linked with
//! their 26 neighbours) holding seeds of one class. Patches of fewer than
//! [`MIN_PATCH_SEEDS`] seeds are too few for a colour model of their own and share one per
//! class (a patch numbered after all others), judged by the model of the whole class.

use rayon::prelude::*;

use crate::algo::spatial_index::{LevelCells, SpatialIndex};

/// Seeds a patch needs for a colour model of its own.
pub const MIN_PATCH_SEEDS: usize = 400;

/// The seeds' patches.
pub(super) struct SeedPatches {
    /// The growing class (index) of each patch.
    pub class_of_patch: Vec<u16>,
    /// The first of the classes' shared patches (one per class, in class order).
    pub shared: usize,
    /// The patch of every slot holding a seed, in slot order: `(slot, patch)`.
    pub seeds: Vec<(u32, u16)>,
}

/// Splits the seeds (slots whose class index, by `class_of`, is not `not_growing`) of
/// `classes` growing classes into patches over the runs `levels`, whose 3 × 3 × 3
/// neighbourhoods are `block_of(run)`.
pub(super) fn seed_patches<'b>(
    index: &SpatialIndex,
    levels: &LevelCells,
    block_of: impl Fn(usize) -> &'b [u32] + Sync,
    class_of: impl Fn(usize) -> u16 + Sync,
    classes: usize,
    not_growing: u16,
) -> SeedPatches {
    let runs = levels.run_count();
    // Per run: the classes with seeds in it, and how many.
    let present: Vec<Vec<(u16, u32)>> = (0..runs)
        .into_par_iter()
        .map(|run| {
            let mut counts: Vec<(u16, u32)> = Vec::new();
            for slot in index.slots_of_cells(levels.cells(run)) {
                let ci = class_of(slot);
                if ci == not_growing {
                    continue;
                }
                match counts.iter_mut().find(|(c, _)| *c == ci) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((ci, 1)),
                }
            }
            counts.sort_unstable();
            counts
        })
        .collect();
    // Nodes: (run, class) pairs, numbered in run order.
    let mut first = Vec::with_capacity(runs + 1);
    first.push(0usize);
    for counts in &present {
        first.push(first.last().copied().unwrap_or(0) + counts.len());
    }
    let node = |run: usize, ci: u16| -> Option<usize> {
        let at = present[run].binary_search_by_key(&ci, |&(c, _)| c).ok()?;
        Some(first[run] + at)
    };
    let nodes = first[runs];
    let mut parent: Vec<usize> = (0..nodes).collect();
    for (run, counts) in present.iter().enumerate() {
        for &(ci, _) in counts {
            let Some(a) = node(run, ci) else { continue };
            for &other in block_of(run) {
                if let Some(b) = node(other as usize, ci) {
                    let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                    if ra != rb {
                        parent[ra.max(rb)] = ra.min(rb);
                    }
                }
            }
        }
    }
    // Seeds per component, then patch numbers: large components their own, small ones
    // the shared patch of their class.
    let mut seeds_in = vec![0usize; nodes];
    for (run, counts) in present.iter().enumerate() {
        for &(ci, n) in counts {
            if let Some(a) = node(run, ci) {
                let r = root(&mut parent, a);
                seeds_in[r] += n as usize;
            }
        }
    }
    let mut patch_of_root = vec![u16::MAX; nodes];
    let mut class_of_patch: Vec<u16> = Vec::new();
    let limit = usize::from(u16::MAX) - classes - 1;
    for r in 0..nodes {
        if parent[r] == r && seeds_in[r] >= MIN_PATCH_SEEDS && class_of_patch.len() < limit {
            patch_of_root[r] = class_of_patch.len() as u16;
            // The component's class: that of any of its nodes (they share one).
            class_of_patch.push(u16::MAX);
        }
    }
    let shared_base = class_of_patch.len();
    class_of_patch.extend(0..classes as u16);
    for (run, counts) in present.iter().enumerate() {
        for &(ci, _) in counts {
            if let Some(a) = node(run, ci) {
                let r = root(&mut parent, a);
                let patch = patch_of_root[r];
                if patch != u16::MAX {
                    class_of_patch[usize::from(patch)] = ci;
                }
            }
        }
    }
    let patch_of = |run: usize, ci: u16| -> u16 {
        match node(run, ci).map(|a| patch_of_root[find(&parent, a)]) {
            Some(p) if p != u16::MAX => p,
            _ => (shared_base + usize::from(ci)) as u16,
        }
    };
    let seeds: Vec<(u32, u16)> = (0..runs)
        .into_par_iter()
        .flat_map_iter(|run| {
            let patch_of = &patch_of;
            let class_of = &class_of;
            index
                .slots_of_cells(levels.cells(run))
                .filter_map(move |slot| {
                    let ci = class_of(slot);
                    (ci != not_growing).then(|| (slot as u32, patch_of(run, ci)))
                })
        })
        .collect();
    SeedPatches {
        class_of_patch,
        shared: shared_base,
        seeds,
    }
}

/// The root of `i`, halving the path.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// The root of `i` without changing the forest.
fn find(parent: &[usize], mut i: usize) -> usize {
    while parent[i] != i {
        i = parent[i];
    }
    i
}
