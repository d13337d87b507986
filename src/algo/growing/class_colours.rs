//! The colour models of the seed patches ([`super::patches`], [`super::colour_model`]),
//! from the points growth starts with.
//!
//! A patch's samples are its trusted seeds (every seed of it when none is trusted). Its
//! surround's samples are the points in the 3 × 3 × 3 block of runs around a spread of
//! those seeds (runs are cells at least the growth radius wide) that are known not to be
//! its class: blocked by the photos' evidence, or trusted seeds of other classes. Its
//! class's elsewhere samples are such points over the whole cloud, found among
//! [`ELSEWHERE_CANDIDATES`] slots evenly spread over it (slots are in Morton order). Each
//! model takes at most [`MAX_SAMPLES`] samples, evenly strided.

use rayon::prelude::*;

use super::colour_model::{ClassColour, ColourModel};
use super::patches::SeedPatches;
use crate::algo::color::{Lab, srgb_to_lab};
use crate::algo::spatial_index::{LevelCells, SpatialIndex};
use crate::util::bitset::BitSet;

/// Most samples per model.
const MAX_SAMPLES: usize = 4096;

/// Trusted seeds per patch whose surroundings are sampled.
const SURROUND_SEEDS: usize = 256;

/// Slots looked at for a class's elsewhere samples: a bounded scan of any cloud that
/// still finds a few hundred samples where a hundredth of it is known.
const ELSEWHERE_CANDIDATES: usize = 1 << 16;

/// What the models are built from, in slot order.
pub(super) struct ColourInputs<'a> {
    /// Class per slot (0 = none).
    pub class: &'a [u16],
    /// Colours per slot.
    pub colors: &'a [[u8; 3]],
    /// Labelled slots growth does not trust.
    pub weak: Option<&'a BitSet>,
    /// Slots the photos' evidence keeps from growing.
    pub blocked: Option<&'a BitSet>,
}

impl ColourInputs<'_> {
    fn trusted(&self, slot: usize) -> bool {
        self.class[slot] != 0 && self.weak.is_none_or(|w| !w.contains(slot))
    }

    /// Whether `slot` is known not to be class `id`: blocked by the photos' evidence, or
    /// a trusted seed of another class.
    fn known_not(&self, slot: usize, id: u16) -> bool {
        self.blocked.is_some_and(|b| b.contains(slot))
            || (self.trusted(slot) && self.class[slot] != id)
    }

    fn lab(&self, slot: usize) -> Lab {
        srgb_to_lab(self.colors[slot])
    }
}

/// The colour criterion of each patch (`None` for a patch without seeds). A class's shared
/// patch is judged by the whole class: its trusted seeds, or all its seeds when none is.
pub(super) fn class_colours(
    index: &SpatialIndex,
    levels: &LevelCells,
    inputs: &ColourInputs,
    patches: &SeedPatches,
) -> Vec<Option<ClassColour>> {
    let count = patches.class_of_patch.len();
    let lists = count + (count - patches.shared);
    // Per patch, then per class (for the shared patches), the seeds a model reads: an even
    // stride of its own seeds, the trusted ones (all when none is), picked in two walks
    // over the seeds rather than listing every seed of every patch and class.
    let lists_of = |patch: u16| {
        let patch = usize::from(patch);
        [patch, count + usize::from(patches.class_of_patch[patch])]
    };
    let (mut all, mut trusted) = (vec![0usize; lists], vec![0usize; lists]);
    for &(slot, patch) in &patches.seeds {
        let is_trusted = inputs.trusted(slot as usize);
        for list in lists_of(patch) {
            all[list] += 1;
            trusted[list] += usize::from(is_trusted);
        }
    }
    let own_count: Vec<usize> = (0..lists)
        .map(|l| if trusted[l] > 0 { trusted[l] } else { all[l] })
        .collect();
    let mut own = vec![Picks::default(); lists];
    for &(slot, patch) in &patches.seeds {
        let is_trusted = inputs.trusted(slot as usize);
        for list in lists_of(patch) {
            if is_trusted || trusted[list] == 0 {
                own[list].offer(slot as usize, own_count[list]);
            }
        }
    }
    let mut present = vec![false; usize::from(u16::MAX) + 1];
    for &(slot, _) in &patches.seeds {
        present[usize::from(inputs.class[slot as usize])] = true;
    }
    let ids: Vec<u16> = (0..=u16::MAX)
        .filter(|&id| present[usize::from(id)])
        .collect();
    let elsewhere: Vec<(u16, Option<ColourModel>)> = ids
        .par_iter()
        .map(|&id| (id, ColourModel::fit(&elsewhere_samples(inputs, id))))
        .collect();
    (0..count)
        .into_par_iter()
        .map(|p| {
            let list = if p >= patches.shared {
                count + usize::from(patches.class_of_patch[p])
            } else {
                p
            };
            let own = &own[list];
            let samples: Vec<Lab> = own.samples.iter().map(|&s| inputs.lab(s)).collect();
            let class = ColourModel::fit(&samples)?;
            let id = inputs.class[*own.samples.first()?];
            let surround = surround_samples(index, levels, inputs, &own.around, id);
            let elsewhere = elsewhere
                .iter()
                .find(|(class, _)| *class == id)
                .and_then(|(_, model)| model.clone());
            Some(ClassColour::new(
                class,
                ColourModel::fit(&surround),
                elsewhere,
            ))
        })
        .collect()
}

/// The colours known not to be class `id` around the seeds `around`.
fn surround_samples(
    index: &SpatialIndex,
    levels: &LevelCells,
    inputs: &ColourInputs,
    around: &[usize],
    id: u16,
) -> Vec<Lab> {
    let level = levels.level();
    let mut runs: Vec<usize> = around
        .iter()
        .flat_map(|&slot| {
            let cell = index.cell_of_slot(slot);
            let centre = index.coarse_coords(cell, level).map(i64::from);
            SpatialIndex::block_coords(level, centre).filter_map(|c| levels.run(c))
        })
        .collect();
    runs.sort_unstable();
    runs.dedup();
    let not_class: Vec<usize> = runs
        .iter()
        .flat_map(|&run| index.slots_of_cells(levels.cells(run)))
        .filter(|&s| inputs.known_not(s, id))
        .collect();
    strided(&not_class, MAX_SAMPLES)
        .map(|&s| inputs.lab(s))
        .collect()
}

/// The colours known not to be class `id` among [`ELSEWHERE_CANDIDATES`] slots spread
/// over the whole cloud.
fn elsewhere_samples(inputs: &ColourInputs, id: u16) -> Vec<Lab> {
    let stride = inputs.class.len().div_ceil(ELSEWHERE_CANDIDATES).max(1);
    let not_class: Vec<usize> = (0..inputs.class.len())
        .step_by(stride)
        .filter(|&s| inputs.known_not(s, id))
        .collect();
    strided(&not_class, MAX_SAMPLES)
        .map(|&s| inputs.lab(s))
        .collect()
}

/// The seeds a patch's or class's models read, out of its `n` own seeds offered in slot
/// order: every `⌈n / MAX_SAMPLES⌉`-th for the class model, every
/// `⌈n / SURROUND_SEEDS⌉`-th for where its surround is sampled (the first of each).
#[derive(Clone, Debug, Default)]
struct Picks {
    offered: usize,
    samples: Vec<usize>,
    around: Vec<usize>,
}

impl Picks {
    fn offer(&mut self, slot: usize, n: usize) {
        let k = self.offered;
        self.offered += 1;
        if k.is_multiple_of(stride(n, MAX_SAMPLES)) {
            self.samples.push(slot);
        }
        if k.is_multiple_of(stride(n, SURROUND_SEEDS)) {
            self.around.push(slot);
        }
    }
}

/// The step that keeps at most `max` of `n` items.
fn stride(n: usize, max: usize) -> usize {
    n.div_ceil(max.max(1)).max(1)
}

/// At most `max` items of `items`, evenly strided.
fn strided<T>(items: &[T], max: usize) -> impl Iterator<Item = &T> {
    items.iter().step_by(stride(items.len(), max))
}
