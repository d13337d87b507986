//! Which projected labels growth takes back before it starts (SPEC §4.3): a label growth
//! does not trust (a narrow margin, or seen only near mask borders) is reopened when its
//! colour speaks against its class — its patch's surround explains it better
//! ([`ClassColour::contradicts`]) — or when another class seeded next to it does
//! ([`ClassColour::explains_better`]).
//!
//! The second test is what a mask a few pixels short of its region needs: the ring it
//! misses reads as the class around it, near that mask's border, so those labels are
//! untrusted, and the class seeded a few pixels inwards explains their colour. A large
//! patch's surround, sampled around a spread of its seeds, rarely holds a small
//! neighbour's colour; the neighbour's own model does. Only classes with seeds in
//! the label's 3 × 3 × 3 block of runs count: a class's look elsewhere in the cloud is no
//! evidence about this point. A reopened point is open to growth like any other, so the
//! class it joins is decided by the growth criteria.

use rayon::prelude::*;

use super::colour_model::ClassColour;
use super::patches::SeedPatches;
use crate::algo::color::srgb_to_lab;
use crate::algo::spatial_index::{LevelCells, SpatialIndex};
use crate::util::bitset::BitSet;

/// What the reopening reads, in slot order.
pub(super) struct ReopenInputs<'a> {
    /// The seeds' patches.
    pub patches: &'a SeedPatches,
    /// The colour criterion of each patch.
    pub models: &'a [Option<ClassColour>],
    /// Labelled slots growth does not trust.
    pub weak: &'a BitSet,
    /// Colours per slot.
    pub colors: &'a [[u8; 3]],
    /// The occupied runs of every run's block, flattened, and where each run's list
    /// starts.
    pub block: (&'a [u32], &'a [u32]),
}

/// The untrusted seeds whose colour speaks against their class, ascending slot.
pub(super) fn reopened_seeds(
    index: &SpatialIndex,
    levels: &LevelCells,
    inputs: &ReopenInputs,
) -> Vec<u32> {
    let (patches, runs) = (inputs.patches, levels.run_count());
    // Runs are consecutive slot ranges in slot order, and so are the seeds: each run's
    // seeds are one range of them.
    let seed_start: Vec<usize> = (0..=runs)
        .into_par_iter()
        .map(|run| {
            let slot = if run == runs {
                index.len()
            } else {
                index.slots_of_cells(levels.cells(run)).start
            };
            patches.seeds.partition_point(|&(s, _)| (s as usize) < slot)
        })
        .collect();
    let seeds_of = |run: usize| &patches.seeds[seed_start[run]..seed_start[run + 1]];
    // The patches with seeds in each run (a patch may repeat). Any seed says the class
    // was seen there; what the class looks like comes from its model, fitted on its
    // trusted seeds.
    let present: Vec<(u32, u16)> = (0..runs)
        .into_par_iter()
        .flat_map_iter(|run| {
            seeds_of(run)
                .chunk_by(|a, b| a.1 == b.1)
                .map(move |same| (run as u32, same[0].1))
        })
        .collect();
    let present_start: Vec<usize> = (0..=runs)
        .into_par_iter()
        .map(|run| present.partition_point(|&(r, _)| (r as usize) < run))
        .collect();
    let patches_in = |run: usize| &present[present_start[run]..present_start[run + 1]];
    let (block, block_start) = inputs.block;
    (0..runs)
        .into_par_iter()
        .flat_map_iter(|run| {
            let seeds = seeds_of(run);
            let weak = move |slot: u32| inputs.weak.contains(slot as usize);
            // The patches seeded in the block, once per run that has untrusted seeds.
            let mut near: Vec<u16> = Vec::new();
            if seeds.iter().any(|&(slot, _)| weak(slot)) {
                near.extend(
                    block[block_start[run] as usize..block_start[run + 1] as usize]
                        .iter()
                        .flat_map(|&r| patches_in(r as usize))
                        .map(|&(_, patch)| patch),
                );
                near.sort_unstable();
                near.dedup();
            }
            seeds
                .iter()
                .filter(move |&&(slot, patch)| {
                    if !weak(slot) {
                        return false;
                    }
                    let Some(own) = inputs.models[usize::from(patch)].as_ref() else {
                        return false;
                    };
                    let lab = srgb_to_lab(inputs.colors[slot as usize]);
                    if own.contradicts(lab) {
                        return true;
                    }
                    let class = patches.class_of_patch[usize::from(patch)];
                    let own_log_density = own.class_log_density(lab);
                    near.iter().any(|&rival| {
                        patches.class_of_patch[usize::from(rival)] != class
                            && inputs.models[usize::from(rival)]
                                .as_ref()
                                .is_some_and(|r| r.explains_better(lab, own_log_density))
                    })
                })
                .map(|&(slot, _)| slot)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::color::Lab;
    use crate::algo::growing::colour_model::ColourModel;
    use crate::algo::growing::wave::{block_runs, run_level};
    use crate::algo::spatial_index::IndexParams;
    use crate::testing::clouds::jittered_plane;
    use crate::util::rng::SplitMix64;

    const GREY: [u8; 3] = [128, 128, 128];
    const MORTAR: [u8; 3] = [200, 185, 150];

    fn model(rgb: [u8; 3], rng: &mut SplitMix64) -> ColourModel {
        let samples: Vec<Lab> = (0..400)
            .map(|_| srgb_to_lab(rgb).map(|c| c + 2.0 * rng.gaussian() as f32))
            .collect();
        ColourModel::fit(&samples).unwrap()
    }

    /// A grey wall with two mortar-coloured discs, as an eroded mask labels them: disc A's
    /// core is healing material and its rim reads as stone, near the mask's border (weak);
    /// disc B is stone through and through, its rim weak too, with no healing seed near.
    /// The stone's surround holds no mortar colour (a large patch's samples miss small
    /// neighbours), so only the rival test can take back A's rim.
    #[test]
    fn untrusted_labels_reopen_where_a_neighbouring_class_explains_them() {
        let mut rng = SplitMix64::new(5);
        let positions = jittered_plane(1.0, 0.6, 0.0, 0.01, &mut rng);
        let index = SpatialIndex::build(&positions, &IndexParams::default());
        let distance = |p: &[f32; 3], c: [f32; 2]| (p[0] - c[0]).hypot(p[1] - c[1]);
        let (a, b) = ([0.25, 0.3], [0.75, 0.3]);
        let (core, disc, halo) = (0.06, 0.09, 0.12);
        let colors: Vec<[u8; 3]> = positions
            .iter()
            .map(|p| {
                if distance(p, a) < disc || distance(p, b) < disc {
                    MORTAR
                } else {
                    GREY
                }
            })
            .collect();
        // Patch 0: stone; patch 1: healing material. Weak: within the rims and halos.
        let patch: Vec<u16> = positions
            .iter()
            .map(|p| u16::from(distance(p, a) < core))
            .collect();
        let weak_rows: Vec<bool> = positions
            .iter()
            .map(|p| {
                [a, b]
                    .iter()
                    .any(|&c| (core..halo).contains(&distance(p, c)))
            })
            .collect();
        let (patch, weak_slots, slot_colors) = (
            index.to_slot_order(&patch),
            index.to_slot_order(&weak_rows),
            index.to_slot_order(&colors),
        );
        let weak = BitSet::from_fn(weak_slots.len(), |s| weak_slots[s]);
        let patches = SeedPatches {
            class_of_patch: vec![0, 1],
            shared: 2,
            seeds: (0..patch.len() as u32)
                .map(|s| (s, patch[s as usize]))
                .collect(),
        };
        let dark = [60, 55, 50];
        let models = vec![
            Some(ClassColour::new(
                model(GREY, &mut rng),
                Some(model(dark, &mut rng)),
                None,
            )),
            Some(ClassColour::new(
                model(MORTAR, &mut rng),
                Some(model(GREY, &mut rng)),
                None,
            )),
        ];
        let levels = run_level(&index, 0.025);
        let (block, block_start) = block_runs(&index, &levels);
        let reopened = reopened_seeds(
            &index,
            &levels,
            &ReopenInputs {
                patches: &patches,
                models: &models,
                weak: &weak,
                colors: &slot_colors,
                block: (&block, &block_start),
            },
        );
        let sorted = index.sorted_positions();
        let (mut rim_a, mut rim_a_reopened) = (0, 0);
        for (s, p) in sorted.iter().enumerate() {
            let is_reopened = reopened.binary_search(&(s as u32)).is_ok();
            let in_rim = |c| (core..disc).contains(&distance(p, c));
            if in_rim(a) {
                rim_a += 1;
                rim_a_reopened += usize::from(is_reopened);
            } else {
                assert!(
                    !is_reopened,
                    "only disc A's rim is reopened, not {p:?} (disc B, a halo or a trusted seed)"
                );
            }
        }
        assert!(
            rim_a_reopened * 10 >= rim_a * 9,
            "disc A's rim: {rim_a_reopened} of {rim_a} reopened"
        );
    }
}
