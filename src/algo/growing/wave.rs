//! One growth wave, in parallel over the coarse grid cells the frontier occupies.
//!
//! Frontier points are grouped by the grid cell of the first level whose cells are at
//! least `r` wide, so a group's candidates all lie in the 3×3×3 block of such cells
//! around it. Inside the block only fine cells that still hold open (unlabeled, eligible)
//! points and lie within `r` of the group's bounding box are scanned; their points'
//! positions, normals and colours are copied side by side, so each member of the group
//! tests them in one sequential, branch-free pass and touches the shared claim array only
//! for the candidates that pass.

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use super::candidates::{Candidates, Criteria};
use super::{ClassCount, GrowingInput, GrowingParams, NormalReference, lab_in_slot_order};
use crate::algo::color::{Lab, delta_e76_squared};
use crate::algo::spatial_index::{LevelCells, SpatialIndex};

/// Marks a candidate no class has claimed in this wave.
const UNCLAIMED: u64 = u64::MAX;

/// Marks a class id that does not grow.
const NOT_GROWING: u16 = u16::MAX;

/// Running statistics of one growing class.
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
pub(super) struct State {
    class: Vec<u16>,
    open: Vec<bool>,
    normals: Vec<[f32; 3]>,
    lab: Option<Vec<Lab>>,
    claims: Vec<AtomicU64>,
    open_per_cell: Vec<u32>,
    classes: Vec<ClassState>,
    class_index: Vec<u16>,
    frontier: Vec<u32>,
    levels: LevelCells,
}

impl State {
    pub(super) fn new(
        index: &SpatialIndex,
        input: &GrowingInput,
        class_in_cloud_order: &[u16],
        params: &GrowingParams,
    ) -> Self {
        let class = index.to_slot_order(class_in_cloud_order);
        let eligible = input.eligible.map(|e| index.to_slot_order(e));
        let open: Vec<bool> = class
            .par_iter()
            .enumerate()
            .map(|(s, &c)| c == 0 && eligible.as_ref().is_none_or(|e| e[s]))
            .collect();
        let normals = index.to_slot_order(input.normals);
        let lab = lab_in_slot_order(index, input.colors);
        let open_per_cell: Vec<u32> = (0..index.cell_count())
            .into_par_iter()
            .map(|id| index.cell_slots(id).filter(|&s| open[s]).count() as u32)
            .collect();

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
        let mut frontier = Vec::new();
        for (slot, &c) in class.iter().enumerate() {
            let ci = class_index[usize::from(c)];
            if ci != NOT_GROWING {
                classes[usize::from(ci)].add(lab.as_ref().map(|l| l[slot]), normals[slot]);
                frontier.push(slot as u32);
            }
        }
        classes.iter_mut().for_each(ClassState::update_means);
        if let Some(lab) = &lab {
            let mut spread2 = vec![0.0f64; classes.len()];
            for &slot in &frontier {
                let ci = usize::from(class_index[usize::from(class[slot as usize])]);
                let de2 = delta_e76_squared(lab[slot as usize], classes[ci].mean_lab);
                spread2[ci] += f64::from(de2);
            }
            for (c, sum) in classes.iter_mut().zip(spread2) {
                let spread = (sum / c.count.max(1) as f64).sqrt() as f32;
                c.max_delta_e = params.delta_e_threshold(spread);
            }
        }
        Self {
            claims: (0..class.len())
                .map(|_| AtomicU64::new(UNCLAIMED))
                .collect(),
            class,
            open,
            normals,
            lab,
            open_per_cell,
            classes,
            class_index,
            frontier,
            levels: index.level_cells(index.level_for_radius(params.radius_m())),
        }
    }

    /// Members per growing class.
    pub(super) fn class_counts(&self) -> Vec<ClassCount> {
        self.classes
            .iter()
            .map(|c| ClassCount {
                class: c.id,
                points: c.count,
            })
            .collect()
    }

    /// Runs one wave from the frontier: the points it adds as (slot, class, confidence),
    /// ascending slot.
    pub(super) fn expand(
        &self,
        index: &SpatialIndex,
        params: &GrowingParams,
    ) -> Vec<(u32, u16, f32)> {
        let radius = params.radius_m();
        if self.frontier.is_empty() || radius.is_nan() || radius <= 0.0 {
            return Vec::new();
        }
        let level = self.levels.level();
        let coarse = |slot: &u32| index.coarse_coords(index.cell_of(*slot as usize), level);
        let groups: Vec<&[u32]> = self
            .frontier
            .chunk_by(|a, b| coarse(a) == coarse(b))
            .collect();
        let criteria = Criteria::new(params);
        let mut added: Vec<u32> = groups
            .par_iter()
            .map_init(Candidates::default, |candidates, group| {
                self.gather_candidates(index, group, radius, candidates);
                let mut claimed = Vec::new();
                let first = self.class[group[0] as usize];
                let group_class = group
                    .iter()
                    .all(|&m| self.class[m as usize] == first)
                    .then_some(first);
                for &member in *group {
                    let member = member as usize;
                    self.try_claims(
                        index,
                        member,
                        group_class,
                        candidates,
                        &criteria,
                        &mut claimed,
                    );
                }
                claimed
            })
            .flatten()
            .collect();
        added.par_sort_unstable();
        added
            .into_iter()
            .map(|slot| {
                let key = self.claims[slot as usize].load(Ordering::Relaxed);
                let class = (key & 0xffff) as u16;
                let delta_e = f32::from_bits((key >> 16) as u32).sqrt();
                let threshold =
                    self.classes[usize::from(self.class_index[usize::from(class)])].max_delta_e;
                let confidence = if self.lab.is_some() && threshold > 0.0 {
                    (1.0 - delta_e / threshold).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                (slot, class, confidence)
            })
            .collect()
    }

    /// Copies the open points near a frontier group into `candidates`, cell by cell.
    fn gather_candidates(
        &self,
        index: &SpatialIndex,
        group: &[u32],
        radius: f32,
        candidates: &mut Candidates,
    ) {
        candidates.clear();
        let levels = &self.levels;
        let level = levels.level();
        let positions = index.sorted_positions();
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for &s in group {
            let p = positions[s as usize];
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let center = index
            .coarse_coords(index.cell_of(group[0] as usize), level)
            .map(i64::from);
        for c in SpatialIndex::block_coords(level, center) {
            for id in levels.ids(c) {
                if self.open_per_cell[id] == 0 {
                    continue;
                }
                let (cell_lo, cell_hi) = index.cell_box(id);
                let gap2: f32 = (0..3)
                    .map(|a| {
                        (cell_lo[a] - hi[a])
                            .max(lo[a] - cell_hi[a])
                            .max(0.0)
                            .powi(2)
                    })
                    .sum();
                if gap2 > radius * radius {
                    continue;
                }
                let start = candidates.slots.len();
                for s in index.cell_slots(id).filter(|&s| self.open[s]) {
                    candidates.push(s, positions[s], self.normals[s], self.lab_of(s));
                }
                candidates
                    .cells
                    .push((cell_lo, cell_hi, start..candidates.slots.len()));
            }
        }
    }

    /// The colour of `slot` (zero without colours, where every ΔE is 0).
    fn lab_of(&self, slot: usize) -> Lab {
        self.lab.as_ref().map_or([0.0; 3], |lab| lab[slot])
    }

    /// Lets `member` claim every candidate that passes the three criteria for its class;
    /// `group_class` is the class of every member of the group, if they share one.
    fn try_claims(
        &self,
        index: &SpatialIndex,
        member: usize,
        group_class: Option<u16>,
        candidates: &mut Candidates,
        criteria: &Criteria,
        claimed: &mut Vec<u32>,
    ) {
        let ci = self.class_index[usize::from(self.class[member])];
        let Some(class) = self.classes.get(usize::from(ci)) else {
            return;
        };
        let n = match criteria.reference {
            NormalReference::Local => self.normals[member],
            NormalReference::Global => class.mean_normal,
        };
        if n == [0.0; 3] {
            return;
        }
        let p = index.sorted_positions()[member];
        let mean = if self.lab.is_some() {
            class.mean_lab
        } else {
            [0.0; 3]
        };
        let max_delta_e2 = class.max_delta_e * class.max_delta_e;
        let single_class = group_class == Some(class.id);
        for k in 0..candidates.cells.len() {
            let (lo, hi, range) = &candidates.cells[k];
            let gap2: f32 = (0..3)
                .map(|a| (lo[a] - p[a]).max(p[a] - hi[a]).max(0.0).powi(2))
                .sum();
            if gap2 > criteria.radius2 {
                continue;
            }
            let range = range.clone();
            let passed = candidates.scan(range, criteria, p, n, mean, max_delta_e2);
            for i in 0..passed {
                let j = candidates.passed(i);
                let c = candidates.slots[j] as usize;
                let de2 = delta_e76_squared(candidates.lab(j), mean);
                let key = u64::from(de2.to_bits()) << 16 | u64::from(class.id);
                if self.claims[c].load(Ordering::Relaxed) > key
                    && self.claims[c].fetch_min(key, Ordering::Relaxed) == UNCLAIMED
                {
                    claimed.push(c as u32);
                }
                if single_class {
                    // Every member of the group offers this same key: none can do better.
                    candidates.retire(j);
                }
            }
        }
    }

    /// Makes a wave's points members and the next frontier.
    pub(super) fn commit(&mut self, index: &SpatialIndex, added: &[(u32, u16, f32)]) {
        self.frontier.clear();
        for &(slot, class, _) in added {
            let s = slot as usize;
            self.class[s] = class;
            self.open[s] = false;
            self.open_per_cell[index.cell_of(s)] -= 1;
            let ci = usize::from(self.class_index[usize::from(class)]);
            let lab = self.lab.as_ref().map(|l| l[s]);
            self.classes[ci].add(lab, self.normals[s]);
            self.frontier.push(slot);
        }
        self.classes.iter_mut().for_each(ClassState::update_means);
    }
}
