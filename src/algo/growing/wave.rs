//! One growth wave, in parallel over the coarse grid cells ("runs") that hold open
//! points next to the frontier.
//!
//! Coarse cells are those of the first level at least `r` wide, so every member that can
//! reach a candidate lies in the 3×3×3 block of runs around the candidate's run. Each
//! run is judged by one task (a task takes `RUNS_PER_TASK` in a row), which collects the
//! frontier members of the block within `r` of the run's open cells, then, fine cell by
//! fine cell, the members within `r` of that cell. A candidate first finds the classes
//! one of whose members accepts it geometrically (each class's search stops at its first
//! accepting member); only if there is one is its colour converted to CIELAB, and it joins
//! the class of closest colour within that class's threshold. No two tasks ever judge the
//! same candidate (no shared claims; the only atomics mark the runs a wave has listed).
//! Runs are processed and their results concatenated in Morton order, which is ascending
//! slot order. While a task judges one run it prefetches the data of the next ones,
//! which lie elsewhere in the arrays.

use std::borrow::Cow;
use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;

use super::class_colours::{ColourInputs, class_colours};
use super::colour_model::ClassColour;
use super::gaps::{box_box_gap2, box_gap2};
use super::members::{Criteria, Member, Members};
use super::patches::{SeedPatches, seed_patches};
use super::reopen::{ReopenInputs, reopened_seeds};
use super::{
    ClassCount, Colors, ColourRule, GrowingInput, GrowingParams, NormalReference, Normals,
};
use crate::algo::color::{Lab, delta_e76_squared, srgb_to_lab};
use crate::algo::spatial_index::{LevelCells, SpatialIndex};
use crate::util::bitset::BitSet;
use crate::util::packed_normal::PackedNormal;
use crate::util::prefetch::prefetch;

/// Marks a class id that does not grow.
const NOT_GROWING: u16 = u16::MAX;

/// Seeds per task when the classes' starting sums are taken.
const SEED_CHUNK: usize = 1 << 16;

/// Runs a task judges in a row, adding to one list: one list per run would cost about a
/// million small allocations per growth on 8 M points, while 16 runs still split a wave
/// into enough tasks to balance.
const RUNS_PER_TASK: usize = 16;

/// Marks a run without frontier members in the current wave.
const NO_GROUP: u32 = u32::MAX;

/// Running statistics of one growing class.
#[derive(Clone)]
struct ClassState {
    id: u16,
    count: usize,
    lab_sum: [f64; 3],
    normal_sum: [f64; 3],
    mean_lab: Lab,
    mean_normal: [f32; 3],
    /// Colour threshold, ΔE.
    max_delta_e: f32,
}

impl ClassState {
    fn add(&mut self, lab: Option<Lab>, normal: [f32; 3]) {
        self.count += 1;
        if let Some(lab) = lab {
            for (sum, x) in self.lab_sum.iter_mut().zip(lab) {
                *sum += f64::from(x);
            }
        }
        for (sum, x) in self.normal_sum.iter_mut().zip(normal) {
            *sum += f64::from(x);
        }
    }

    /// Adds the sums of `part`, the same class's over other points.
    fn merge(&mut self, part: &ClassState) {
        self.count += part.count;
        for (sum, x) in self.lab_sum.iter_mut().zip(part.lab_sum) {
            *sum += x;
        }
        for (sum, x) in self.normal_sum.iter_mut().zip(part.normal_sum) {
            *sum += x;
        }
    }

    fn update_means(&mut self) {
        let n = self.count.max(1) as f64;
        self.mean_lab = self.lab_sum.map(|s| (s / n) as f32);
        let len = self.normal_sum.iter().map(|x| x * x).sum::<f64>().sqrt();
        self.mean_normal = if len > 0.0 {
            self.normal_sum.map(|x| (x / len) as f32)
        } else {
            [0.0; 3]
        };
    }
}

/// Growth state in slot order.
pub(super) struct State<'a> {
    /// The slots growth may still label (a bit each: a `bool` per point would be 7 MiB
    /// more at growth's peak on the 8 M-point benchmark).
    open: BitSet,
    normals: Cow<'a, [PackedNormal]>,
    /// Colours in slot order (3 B/point; CIELAB is computed where a candidate is judged,
    /// instead of being kept for every point at 12 B).
    colors: Option<Cow<'a, [[u8; 3]]>>,
    open_per_cell: Vec<u32>,
    open_per_run: Vec<u32>,
    classes: Vec<ClassState>,
    /// The members that grow the next wave, ascending slot, each with its class (index
    /// into `classes`: the only class lookups growth makes, so no class column is kept per
    /// point), position and own normal, copied once so that the runs around it read them
    /// in a row.
    frontier: Vec<Member>,
    /// The frontier by run, ascending, with each run's members and their box.
    groups: Vec<Group>,
    levels: LevelCells,
    /// The box of each run's cell, found once instead of by a Morton decode at every
    /// wave that considers the run.
    run_box: Vec<CellBox>,
    /// The occupied runs of each run's 3×3×3 block: `block[block_start[r]..block_start[r + 1]]`.
    block: Vec<u32>,
    block_start: Vec<u32>,
    /// The frontier group of each run during a wave ([`NO_GROUP`] otherwise).
    group_of_run: Vec<u32>,
    /// The last wave that listed each run for judging, so that each run is listed once
    /// per wave by whichever frontier group reaches it first (instead of once per group,
    /// then sorted and deduplicated).
    judged_in: Vec<AtomicU32>,
    /// Waves expanded so far.
    wave: u32,
    /// Each growing class's colour criterion with [`ColourRule::Contrast`] and colours
    /// (`None` inside for a class without seeds); `None` for the threshold rule.
    colours: Option<Vec<Option<ClassColour>>>,
    /// Untrusted labelled slots whose colour failed their class, now open to growth.
    reopened: Vec<u32>,
}

/// The frontier members of one run in a wave.
struct Group {
    run: usize,
    /// Their range in the frontier.
    members: Range<usize>,
    /// Their bounding box.
    lo: [f32; 3],
    hi: [f32; 3],
}

/// A point a wave adds.
#[derive(Clone, Copy)]
pub(super) struct Joined {
    /// Its slot.
    slot: u32,
    /// Its index in the cloud (read beside its position, in slot order, rather than
    /// looked up at random when the wave's labels are written).
    pub point: u32,
    /// Its fine cell.
    cell: u32,
    /// Its position.
    position: [f32; 3],
    /// Its normal, as loaded for judging (the commit would otherwise load it again, at
    /// random).
    normal: PackedNormal,
    /// The class it joins.
    pub class: u16,
    /// The patch of that class it joins (index into the growth state's patches).
    patch: u16,
    /// `1 − ΔE / threshold` (1 without colours).
    pub confidence: f32,
    /// Its CIELAB colour (zero without colours), for the class's running mean.
    lab: Lab,
}

/// Per-task buffers of a wave.
#[derive(Default)]
struct Scratch {
    block: Vec<Member>,
    /// `block` sorted by class, column by column.
    block_columns: Members,
    near: Members,
    /// A bit per member of `block_columns`: whether it is near the cell at hand.
    near_bits: Vec<u64>,
    /// Per class of `near`: whether one of its members accepts the candidate
    /// geometrically.
    accepting: Vec<bool>,
    /// The run's cells with open points, with their boxes.
    open_cells: Vec<(usize, CellBox)>,
}

/// An axis-aligned box `(lo, hi)`, local metres.
type CellBox = ([f32; 3], [f32; 3]);

impl<'a> State<'a> {
    pub(super) fn new(
        index: &SpatialIndex,
        input: &GrowingInput<'a>,
        class_in_cloud_order: &[u16],
        params: &GrowingParams,
    ) -> Self {
        let colors = input.colors.map(|colors| match colors {
            Colors::CloudOrder(c) => Cow::Owned(index.to_slot_order(c)),
            Colors::SlotOrder(c) => Cow::Borrowed(c),
        });
        let levels = run_level(index, params.radius_m());
        let (block, block_start) = block_runs(index, &levels);
        // The classes in slot order are needed only to find the open points, the seeds
        // and the colour models: they are dropped before the per-point columns growth
        // keeps are made.
        let (open, classes, seeds, seed_patch, colours, reopened) = {
            let mut class = index.to_slot_order(class_in_cloud_order);
            let eligible = input.eligible.map(|e| index.to_slot_order(e));
            let (class_states, class_index) = growing_classes(&class, params);
            let class_of = |slot: usize| class_index[usize::from(class[slot])];
            let contrast = params.colour == ColourRule::Contrast;
            // Patches of seeds are what colours are judged against; under the threshold
            // rule (or without colours) each class is one patch.
            let patches = match colors.as_deref() {
                Some(_) if contrast => seed_patches(
                    index,
                    &levels,
                    |run| &block[block_start[run] as usize..block_start[run + 1] as usize],
                    class_of,
                    class_states.len(),
                    NOT_GROWING,
                ),
                _ => SeedPatches {
                    class_of_patch: (0..class_states.len() as u16).collect(),
                    shared: 0,
                    seeds: (0..class.len() as u32)
                        .into_par_iter()
                        .filter_map(|s| {
                            let ci = class_of(s as usize);
                            (ci != NOT_GROWING).then_some((s, ci))
                        })
                        .collect(),
                },
            };
            let classes: Vec<ClassState> = patches
                .class_of_patch
                .iter()
                .map(|&ci| class_states[usize::from(ci)].clone())
                .collect();
            let colours = match colors.as_deref() {
                Some(colors) if contrast => Some(class_colours(
                    index,
                    &levels,
                    &ColourInputs {
                        class: &class,
                        colors,
                        weak: input.weak,
                        blocked: input.blocked,
                    },
                    &patches,
                )),
                _ => None,
            };
            // Untrusted labels keep their class unless their colour speaks against it.
            let reopened = match (&colours, input.weak, colors.as_deref()) {
                (Some(models), Some(weak), Some(colors)) => reopened_seeds(
                    index,
                    &levels,
                    &ReopenInputs {
                        patches: &patches,
                        models,
                        weak,
                        colors,
                        block: (&block, &block_start),
                    },
                ),
                _ => Vec::new(),
            };
            for &s in &reopened {
                class[s as usize] = 0;
            }
            let open = BitSet::from_fn(class.len(), |s| {
                class[s] == 0
                    && eligible.as_ref().is_none_or(|e| e[s])
                    && input.blocked.is_none_or(|b| !b.contains(s))
            });
            let (seeds, seed_patch): (Vec<u32>, Vec<u16>) = patches
                .seeds
                .into_par_iter()
                .filter(|&(s, _)| class[s as usize] != 0)
                .unzip();
            (open, classes, seeds, seed_patch, colours, reopened)
        };
        let normals = match input.normals {
            Normals::CloudOrder(n) => {
                Cow::Owned(index.to_slot_order_with(n, |n| PackedNormal::pack(*n)))
            }
            Normals::SlotOrder(n) => Cow::Borrowed(n),
        };
        let mut state = Self {
            open,
            normals,
            colors,
            open_per_cell: Vec::new(),
            group_of_run: Vec::new(),
            judged_in: Vec::new(),
            wave: 0,
            open_per_run: Vec::new(),
            classes,
            frontier: Vec::new(),
            groups: Vec::new(),
            levels,
            run_box: Vec::new(),
            block,
            block_start,
            colours,
            reopened,
        };
        let normals = &state.normals;
        state.frontier = seeds
            .par_iter()
            .zip(seed_patch)
            .map(|(&slot, class)| Member {
                class,
                position: index.sorted_positions()[slot as usize],
                normal: normals[slot as usize].unpack(),
            })
            .collect();
        state.seed_class_sums(&seeds, params);
        state.open_per_cell = (0..index.cell_count())
            .into_par_iter()
            .map(|id| state.open.count_in(index.cell_slots(id)) as u32)
            .collect();
        let levels = &state.levels;
        state.open_per_run = (0..levels.run_count())
            .into_par_iter()
            .map(|run| levels.cells(run).map(|id| state.open_per_cell[id]).sum())
            .collect();
        state.groups = seed_groups(index, levels, &seeds);
        state.run_box = (0..levels.run_count())
            .into_par_iter()
            .map(|run| index.level_box(levels.cells(run).start, levels.level()))
            .collect();
        state.group_of_run = vec![NO_GROUP; levels.run_count()];
        state.judged_in = (0..levels.run_count()).map(|_| AtomicU32::new(0)).collect();
        state
    }

    /// The classes' starting colours, normals and colour thresholds, from the seeds (the
    /// first frontier, whose slots are `seeds`). Sums are taken over fixed chunks and added
    /// up in chunk order, so they do not depend on the thread count.
    fn seed_class_sums(&mut self, seeds: &[u32], params: &GrowingParams) {
        let colors = self.colors.as_deref();
        let lab_at = |slot: u32| lab_in(colors, slot as usize);
        let seeds = || {
            seeds
                .par_chunks(SEED_CHUNK)
                .zip(self.frontier.par_chunks(SEED_CHUNK))
        };
        let parts: Vec<Vec<ClassState>> = seeds()
            .map(|(slots, members)| {
                let mut part = self.classes.clone();
                for (&slot, m) in slots.iter().zip(members) {
                    part[usize::from(m.class)].add(lab_at(slot), m.normal);
                }
                part
            })
            .collect();
        for part in &parts {
            self.classes
                .iter_mut()
                .zip(part)
                .for_each(|(c, p)| c.merge(p));
        }
        self.classes.iter_mut().for_each(ClassState::update_means);
        if colors.is_none() {
            return;
        }
        let means: Vec<Lab> = self.classes.iter().map(|c| c.mean_lab).collect();
        let parts: Vec<Vec<f64>> = seeds()
            .map(|(slots, members)| {
                let mut spread2 = vec![0.0f64; means.len()];
                for (&slot, m) in slots.iter().zip(members) {
                    let ci = usize::from(m.class);
                    let lab = lab_at(slot).unwrap_or_default();
                    spread2[ci] += f64::from(delta_e76_squared(lab, means[ci]));
                }
                spread2
            })
            .collect();
        let mut spread2 = vec![0.0f64; means.len()];
        for part in parts {
            spread2.iter_mut().zip(part).for_each(|(sum, x)| *sum += x);
        }
        for (c, sum) in self.classes.iter_mut().zip(spread2) {
            let spread = (sum / c.count.max(1) as f64).sqrt() as f32;
            c.max_delta_e = params.delta_e_threshold(spread);
        }
    }

    /// The untrusted labelled slots whose colour failed their class (once; they are open
    /// to growth now).
    pub(super) fn take_reopened(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.reopened)
    }

    /// Members per growing class.
    pub(super) fn class_counts(&self) -> Vec<ClassCount> {
        let mut counts: Vec<ClassCount> = Vec::new();
        for c in &self.classes {
            match counts.iter_mut().find(|k| k.class == c.id) {
                Some(k) => k.points += c.count,
                None => counts.push(ClassCount {
                    class: c.id,
                    points: c.count,
                }),
            }
        }
        counts.sort_unstable_by_key(|k| k.class);
        counts
    }

    /// Runs one wave from the frontier; `added` becomes the points it adds ([`Joined`]),
    /// ascending slot (the waves share its allocation).
    pub(super) fn expand(
        &mut self,
        index: &SpatialIndex,
        params: &GrowingParams,
        added: &mut Vec<Joined>,
    ) {
        added.clear();
        let radius = params.radius_m();
        if self.frontier.is_empty() || radius.is_nan() || radius <= 0.0 {
            return;
        }
        let groups = std::mem::take(&mut self.groups);
        for (g, group) in groups.iter().enumerate() {
            self.group_of_run[group.run] = g as u32;
        }

        self.wave += 1;
        let this = &*self;
        let radius2 = radius * radius;
        let wave = this.wave;
        let mut targets: Vec<u32> = groups
            .par_iter()
            .flat_map_iter(|group| {
                this.block_runs(group.run)
                    .filter(move |&r| {
                        this.open_per_run[r] > 0
                            && {
                                let (lo, hi) = this.run_box[r];
                                box_box_gap2(group.lo, group.hi, lo, hi) <= radius2
                            }
                            && this.judged_in[r].swap(wave, Ordering::Relaxed) != wave
                    })
                    .map(|r| r as u32)
            })
            .collect();
        targets.par_sort_unstable();
        let criteria = Criteria::new(params);
        let parts: Vec<Vec<Joined>> = targets
            .par_chunks(RUNS_PER_TASK)
            .map_init(Scratch::default, |scratch, runs| {
                let mut joined = Vec::new();
                // The next runs' data load while this one is judged: their cells' arrays
                // two runs ahead, their points (found from those arrays) one run ahead.
                for (k, &run) in runs.iter().enumerate() {
                    if let Some(&later) = runs.get(k + 2) {
                        this.prefetch_cells(index, later as usize);
                    }
                    if let Some(&next) = runs.get(k + 1) {
                        this.prefetch_points(index, next as usize);
                    }
                    this.claim_run(
                        index,
                        &groups,
                        run as usize,
                        &criteria,
                        scratch,
                        &mut joined,
                    );
                }
                joined
            })
            .collect();

        for group in &groups {
            self.group_of_run[group.run] = NO_GROUP;
        }
        parts.iter().for_each(|part| added.extend_from_slice(part));
    }

    /// Starts loading what judging run `run` reads first: its cells' open counts, keys
    /// and slot bounds, and its block's list of runs.
    fn prefetch_cells(&self, index: &SpatialIndex, run: usize) {
        let cells = self.levels.cells(run);
        prefetch(&self.open_per_cell[cells.clone()], 256);
        index.prefetch_cells(cells);
        let block = self.block_start[run] as usize..self.block_start[run + 1] as usize;
        prefetch(&self.block[block], 128);
    }

    /// Starts loading the points of run `run`: their positions, normals, colours and open
    /// bits (the first 2 KiB of positions: about 170 points, and a run holds about 100
    /// on average).
    fn prefetch_points(&self, index: &SpatialIndex, run: usize) {
        let slots = index.slots_of_cells(self.levels.cells(run));
        prefetch(&index.sorted_positions()[slots.clone()], 2048);
        prefetch(&self.normals[slots.clone()], 1024);
        if let Some(colors) = &self.colors {
            prefetch(&colors[slots.clone()], 512);
        }
        prefetch(self.open.words_of(slots), 64);
    }

    /// The occupied runs of the 3×3×3 block around run `run`.
    fn block_runs(&self, run: usize) -> impl Iterator<Item = usize> {
        let range = self.block_start[run] as usize..self.block_start[run + 1] as usize;
        self.block[range].iter().map(|&r| r as usize)
    }

    /// Judges the open points of run `run` against the frontier members in reach; the
    /// points that join ([`Joined`]) are added to `joined`, ascending slot.
    fn claim_run(
        &self,
        index: &SpatialIndex,
        groups: &[Group],
        run: usize,
        criteria: &Criteria,
        scratch: &mut Scratch,
        joined: &mut Vec<Joined>,
    ) {
        let positions = index.sorted_positions();
        // The run's cells with open points, and their boxes (found once per run).
        let (cells, level) = (self.levels.cells(run), self.levels.level());
        let coarse = index.coarse_coords(cells.start, level);
        scratch.open_cells.clear();
        scratch.open_cells.extend(
            cells
                .filter(|&id| self.open_per_cell[id] > 0)
                .map(|id| (id, index.cell_box_within(id, level, coarse))),
        );
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for &(_, (cell_lo, cell_hi)) in &scratch.open_cells {
            for a in 0..3 {
                lo[a] = lo[a].min(cell_lo[a]);
                hi[a] = hi[a].max(cell_hi[a]);
            }
        }
        scratch.block.clear();
        for neighbour in self.block_runs(run) {
            let group = self.group_of_run[neighbour];
            if group == NO_GROUP {
                continue;
            }
            let group = &groups[group as usize];
            if box_box_gap2(group.lo, group.hi, lo, hi) > criteria.radius2 {
                continue;
            }
            for m in &self.frontier[group.members.clone()] {
                if box_gap2(m.position, lo, hi) > criteria.radius2 {
                    continue;
                }
                let normal = match criteria.reference {
                    NormalReference::Local => m.normal,
                    NormalReference::Global => self.classes[usize::from(m.class)].mean_normal,
                };
                if normal != [0.0; 3] {
                    scratch.block.push(Member { normal, ..*m });
                }
            }
        }
        if scratch.block.is_empty() {
            return;
        }
        scratch.block.sort_unstable_by_key(|m| m.class);
        // The members' box: a cell farther than `r` from it has no member in reach,
        // found with one test instead of one per member.
        let (mut block_lo, mut block_hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for m in &scratch.block {
            for a in 0..3 {
                block_lo[a] = block_lo[a].min(m.position[a]);
                block_hi[a] = block_hi[a].max(m.position[a]);
            }
        }

        let Scratch {
            block,
            block_columns,
            near,
            near_bits,
            accepting,
            open_cells,
        } = scratch;
        block_columns.fill(block);
        for &(id, (cell_lo, cell_hi)) in &*open_cells {
            if box_box_gap2(cell_lo, cell_hi, block_lo, block_hi) > criteria.radius2 {
                continue;
            }
            near.fill_near(
                block_columns,
                (cell_lo, cell_hi),
                criteria.radius2,
                near_bits,
            );
            if near.is_empty() {
                continue;
            }
            for slot in index.cell_slots(id).filter(|&s| self.open.contains(s)) {
                // Geometry first: most candidates (57 % on the benchmark) have no member
                // in reach that accepts them, and then need no colour at all.
                let (q, packed) = (positions[slot], self.normals[slot]);
                let nq = packed.unpack();
                accepting.clear();
                accepting.extend(
                    near.runs
                        .iter()
                        .map(|(_, members)| near.any_accepts(members.clone(), q, nq, criteria)),
                );
                if !accepting.contains(&true) {
                    continue;
                }
                // Of the classes that accept it, the closest colour that passes the
                // class's colour criterion wins, then the lowest class id.
                let lab = self.lab_of(slot);
                let mut best: Option<(u64, u16, f32)> = None;
                for ((class, _), _) in near.runs.iter().zip(&*accepting).filter(|(_, ok)| **ok) {
                    let state = &self.classes[usize::from(*class)];
                    let Some((de2, confidence)) = self.colour_passes(state, *class, lab) else {
                        continue;
                    };
                    let key = u64::from(de2.to_bits()) << 16 | u64::from(state.id);
                    if best.is_none_or(|(b, ..)| key < b) {
                        best = Some((key, *class, confidence));
                    }
                }
                if let Some((_, class, confidence)) = best {
                    let state = &self.classes[usize::from(class)];
                    joined.push(Joined {
                        slot: slot as u32,
                        point: index.original()[slot],
                        cell: id as u32,
                        position: q,
                        normal: packed,
                        class: state.id,
                        patch: class,
                        confidence,
                        lab,
                    });
                }
            }
        }
    }

    /// Whether colour `lab` passes class `state` (growing class `class`): `Some((rank,
    /// confidence))` under the colour rule — the contrast criterion's
    /// ([`ClassColour::judge`]), or within the class's ΔE threshold of its running mean
    /// (rank ΔE², confidence `1 − ΔE / threshold`). Always
    /// passes, with confidence 1, without colours.
    #[inline]
    fn colour_passes(&self, state: &ClassState, class: u16, lab: Lab) -> Option<(f32, f32)> {
        if self.colors.is_none() {
            return Some((0.0, 1.0));
        }
        match &self.colours {
            Some(models) => models[usize::from(class)].as_ref()?.judge(lab),
            None => {
                let de2 = delta_e76_squared(lab, state.mean_lab);
                (de2 <= state.max_delta_e * state.max_delta_e).then(|| {
                    let confidence = if state.max_delta_e > 0.0 {
                        (1.0 - de2.sqrt() / state.max_delta_e).clamp(0.0, 1.0)
                    } else {
                        1.0
                    };
                    (de2, confidence)
                })
            }
        }
    }

    /// The colour of `slot` (zero without colours, where every ΔE is 0).
    fn lab_of(&self, slot: usize) -> Lab {
        lab_in(self.colors.as_deref(), slot).unwrap_or_default()
    }

    /// Makes a wave's points members and the next frontier.
    pub(super) fn commit(&mut self, added: &[Joined]) {
        self.frontier.clear();
        self.groups.clear();
        for &Joined {
            slot,
            cell,
            position,
            normal,
            patch,
            lab,
            ..
        } in added
        {
            let (s, cell) = (slot as usize, cell as usize);
            self.open.remove(s);
            self.open_per_cell[cell] -= 1;
            let run = self.levels.run_of(cell);
            self.open_per_run[run] -= 1;
            let at = self.frontier.len();
            match self.groups.last_mut() {
                Some(group) if group.run == run => group.add(at, position),
                _ => self.groups.push(Group::new(run, at, position)),
            }
            let ci = usize::from(patch);
            let lab = self.colors.is_some().then_some(lab);
            let normal = normal.unpack();
            self.classes[ci].add(lab, normal);
            self.frontier.push(Member {
                class: ci as u16,
                position,
                normal,
            });
        }
        self.classes.iter_mut().for_each(ClassState::update_means);
    }
}

/// The classes that grow (present among the points and allowed by `params`), and the
/// index into them of every class id ([`NOT_GROWING`] for the others).
fn growing_classes(class: &[u16], params: &GrowingParams) -> (Vec<ClassState>, Vec<u16>) {
    let present = class
        .par_chunks(1 << 16)
        .fold(
            || vec![false; usize::from(u16::MAX) + 1],
            |mut present, chunk| {
                chunk.iter().for_each(|&c| present[usize::from(c)] = true);
                present
            },
        )
        .reduce_with(|mut a, b| {
            a.iter_mut().zip(b).for_each(|(x, y)| *x |= y);
            a
        })
        .unwrap_or_default();
    let mut class_index = vec![NOT_GROWING; usize::from(u16::MAX) + 1];
    let mut classes = Vec::new();
    for id in 1..u16::MAX {
        let allowed = params
            .classes
            .as_ref()
            .is_none_or(|list| list.contains(&id));
        if present.get(usize::from(id)) == Some(&true) && allowed {
            class_index[usize::from(id)] = classes.len() as u16;
            classes.push(ClassState {
                id,
                count: 0,
                lab_sum: [0.0; 3],
                normal_sum: [0.0; 3],
                mean_lab: [0.0; 3],
                mean_normal: [0.0; 3],
                max_delta_e: params.max_delta_e,
            });
        }
    }
    (classes, class_index)
}

/// The CIELAB colour of `slot` in slot-ordered `colors`, if there are colours.
fn lab_in(colors: Option<&[[u8; 3]]>, slot: usize) -> Option<Lab> {
    colors.map(|c| srgb_to_lab(c[slot]))
}

/// The groups of the seeds (a frontier ascending by slot): each run is one slot range,
/// so its members are found with two searches.
fn seed_groups(index: &SpatialIndex, levels: &LevelCells, frontier: &[u32]) -> Vec<Group> {
    let positions = index.sorted_positions();
    (0..levels.run_count())
        .into_par_iter()
        .filter_map(|run| {
            let slots = index.slots_of_cells(levels.cells(run));
            let (first, last) = (slots.start, slots.end);
            let start = frontier.partition_point(|&s| (s as usize) < first);
            let end = start + frontier[start..].partition_point(|&s| (s as usize) < last);
            let mut members = (start..end).map(|k| (k, positions[frontier[k] as usize]));
            let (k, p) = members.next()?;
            let mut group = Group::new(run, k, p);
            members.for_each(|(k, p)| group.add(k, p));
            Some(group)
        })
        .collect()
}

impl Group {
    /// A group of one member: frontier entry `at`, at `position`.
    fn new(run: usize, at: usize, position: [f32; 3]) -> Self {
        Self {
            run,
            members: at..at + 1,
            lo: position,
            hi: position,
        }
    }

    /// Adds frontier entry `at` (the one after the group's last) at `position`.
    fn add(&mut self, at: usize, position: [f32; 3]) {
        self.members.end = at + 1;
        for (a, x) in position.into_iter().enumerate() {
            self.lo[a] = self.lo[a].min(x);
            self.hi[a] = self.hi[a].max(x);
        }
    }
}

/// Points a run should hold on average: smaller runs make the per-run bookkeeping (block
/// lists, member gathering) outweigh the candidate tests.
const MIN_POINTS_PER_RUN: usize = 48;

/// The runs growth works on: cells of the first level at least `radius` wide that hold
/// [`MIN_POINTS_PER_RUN`] points on average.
pub(super) fn run_level(index: &SpatialIndex, radius: f32) -> LevelCells {
    let mut level = index.level_for_radius(radius);
    loop {
        let runs = index.level_cell_count(level);
        if runs <= 1 || index.len() >= MIN_POINTS_PER_RUN * runs {
            return index.level_cells(level);
        }
        level += 1;
    }
}

/// Runs per task when the block lists are built (one list per task, not per run).
const BLOCK_CHUNK: usize = 1024;

/// The occupied runs of every run's 3×3×3 block, flattened, and where each run's list
/// starts (looked up once: a wave would otherwise hash 27 coordinates per run it visits).
pub(super) fn block_runs(index: &SpatialIndex, levels: &LevelCells) -> (Vec<u32>, Vec<u32>) {
    let (level, runs) = (levels.level(), levels.run_count());
    let parts: Vec<(Vec<u32>, Vec<u32>)> = (0..runs.div_ceil(BLOCK_CHUNK))
        .into_par_iter()
        .map(|part| {
            let (mut list, mut ends) = (Vec::new(), Vec::new());
            for run in part * BLOCK_CHUNK..((part + 1) * BLOCK_CHUNK).min(runs) {
                let center = index
                    .coarse_coords(levels.cells(run).start, level)
                    .map(i64::from);
                list.extend(
                    SpatialIndex::block_coords(level, center)
                        .filter_map(|c| levels.run(c))
                        .map(|r| r as u32),
                );
                ends.push(list.len() as u32);
            }
            (list, ends)
        })
        .collect();
    let mut starts = Vec::with_capacity(runs + 1);
    starts.push(0);
    let mut block = Vec::with_capacity(parts.iter().map(|(list, _)| list.len()).sum());
    for (list, ends) in parts {
        let offset = block.len() as u32;
        starts.extend(ends.iter().map(|end| offset + end));
        block.extend_from_slice(&list);
    }
    (block, starts)
}
