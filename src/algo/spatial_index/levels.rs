//! Constant-time lookup of the fine cells inside a coarse cell of one level.
//!
//! The fine cells of a level-`j` cell are one contiguous run of cell numbers (Morton
//! order), so a hash table from the level-`j` key to the run's number answers
//! [`super::SpatialIndex::cell_ids`] without its two binary searches over all cell keys —
//! region growing looks up each run's 3×3×3 block of runs in it once. Runs are numbered in Morton
//! order, so ascending runs hold ascending slots.

use std::ops::Range;

use super::cell_table::CellTable;
use super::{SpatialIndex, morton};

/// The occupied level-`level` cells of an index and their fine-cell runs.
pub(crate) struct LevelCells {
    level: u32,
    table: CellTable,
    first: Vec<u32>,
    run_of_cell: Vec<u32>,
}

impl LevelCells {
    /// The level of the cells.
    pub(crate) fn level(&self) -> u32 {
        self.level
    }

    /// Number of occupied level cells (runs).
    pub(crate) fn run_count(&self) -> usize {
        self.first.len() - 1
    }

    /// The run of the level cell with coordinates `cell`, if it holds points.
    pub(crate) fn run(&self, cell: [u32; 3]) -> Option<usize> {
        self.table.get(morton::encode(cell)).map(|run| run as usize)
    }

    /// The fine-cell numbers of run `run`.
    pub(crate) fn cells(&self, run: usize) -> Range<usize> {
        self.first[run] as usize..self.first[run + 1] as usize
    }

    /// The run holding fine cell `id`.
    pub(crate) fn run_of(&self, id: usize) -> usize {
        self.run_of_cell[id] as usize
    }
}

impl SpatialIndex {
    /// Number of occupied level-`level` cells, counted without building [`LevelCells`]
    /// (which hashes every one of them).
    pub(crate) fn level_cell_count(&self, level: u32) -> usize {
        let shift = 3 * level.min(morton::BITS);
        self.cell_keys
            .chunk_by(|a, b| a >> shift == b >> shift)
            .count()
    }

    /// Prepares [`LevelCells`] for `level`.
    pub(crate) fn level_cells(&self, level: u32) -> LevelCells {
        let shift = 3 * level.min(morton::BITS);
        let mut keys = Vec::new();
        let mut first = Vec::new();
        let mut run_of_cell = Vec::with_capacity(self.cell_keys.len());
        for (id, &key) in self.cell_keys.iter().enumerate() {
            let coarse = key >> shift;
            if keys.last() != Some(&coarse) {
                keys.push(coarse);
                first.push(id as u32);
            }
            run_of_cell.push((keys.len() - 1) as u32);
        }
        first.push(self.cell_keys.len() as u32);
        LevelCells {
            level,
            table: CellTable::new(&keys),
            first,
            run_of_cell,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::algo::spatial_index::{IndexParams, SpatialIndex};

    /// Every coarse cell of the grid, occupied or not, gives the same fine cells as the
    /// binary-search lookup.
    #[test]
    fn agrees_with_the_binary_search_lookup() {
        let positions: Vec<[f32; 3]> = (0..3000)
            .map(|i| {
                let t = i as f32;
                [
                    (t * 0.618).sin() * 3.0,
                    (t * 0.414).cos() * 2.0,
                    (t * 0.1).sin(),
                ]
            })
            .collect();
        let index = SpatialIndex::build(
            &positions,
            &IndexParams {
                cell_size_m: Some(0.2),
                ..IndexParams::default()
            },
        );
        for level in 0..4 {
            let cells = index.level_cells(level);
            assert_eq!(cells.level(), level);
            let dims = (6.0 / 0.2) as u32 >> level;
            let (mut found, mut occupied) = (0, 0);
            for z in 0..=dims {
                for y in 0..=dims {
                    for x in 0..=dims {
                        // Empty runs may sit anywhere; only their emptiness matters.
                        let want = Some(index.cell_ids(level, [x, y, z])).filter(|r| !r.is_empty());
                        found += want.as_ref().map_or(0, |r| r.len());
                        occupied += usize::from(want.is_some());
                        let got = cells.run([x, y, z]).map(|run| cells.cells(run));
                        assert_eq!(got, want, "level {level} {x} {y} {z}");
                        for id in got.into_iter().flatten() {
                            assert_eq!(
                                cells.cells(cells.run_of(id)).start,
                                want.clone().unwrap().start
                            );
                        }
                    }
                }
            }
            assert_eq!(found, index.cell_count());
            assert_eq!(cells.run_count(), occupied);
            assert_eq!(index.level_cell_count(level), occupied);
            let runs: usize = (0..cells.run_count()).map(|r| cells.cells(r).len()).sum();
            assert_eq!(runs, index.cell_count());
            for run in 0..cells.run_count() {
                let coarse = index.coarse_coords(cells.cells(run).start, level);
                for id in cells.cells(run) {
                    assert_eq!(
                        index.cell_box_within(id, level, coarse),
                        index.level_box(id, 0)
                    );
                }
            }
        }
    }
}
