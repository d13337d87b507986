//! The open points near one frontier group, copied column by column (structure of
//! arrays) so that each member tests all of them in one branch-free, vectorisable pass.

use std::ops::Range;

use super::{GrowingParams, NormalReference};
use crate::algo::color::Lab;

/// The thresholds in the form the inner loop compares.
pub(super) struct Criteria {
    pub reference: NormalReference,
    pub radius2: f32,
    min_normal_cos: f32,
    max_plane_sin2: f32,
}

impl Criteria {
    pub fn new(params: &GrowingParams) -> Self {
        let plane = params
            .max_plane_angle_deg
            .clamp(0.0, 90.0)
            .to_radians()
            .sin();
        Self {
            reference: params.normal_reference,
            radius2: params.radius_m().powi(2),
            min_normal_cos: params
                .max_normal_angle_deg
                .clamp(0.0, 180.0)
                .to_radians()
                .cos(),
            max_plane_sin2: plane * plane,
        }
    }
}

/// A fine cell's box and its candidates' index range.
pub(super) type CellRun = ([f32; 3], [f32; 3], Range<usize>);

/// Open points near a frontier group, by fine cell.
#[derive(Default)]
pub(super) struct Candidates {
    /// Slot of each candidate.
    pub slots: Vec<u32>,
    /// Fine cells holding candidates.
    pub cells: Vec<CellRun>,
    position: [Vec<f32>; 3],
    normal: [Vec<f32>; 3],
    lab: [Vec<f32>; 3],
    passed: Vec<u32>,
}

impl Candidates {
    /// Empties the set, keeping its buffers.
    pub fn clear(&mut self) {
        self.slots.clear();
        self.cells.clear();
        for column in self
            .position
            .iter_mut()
            .chain(&mut self.normal)
            .chain(&mut self.lab)
        {
            column.clear();
        }
    }

    /// Adds one candidate.
    pub fn push(&mut self, slot: usize, position: [f32; 3], normal: [f32; 3], lab: Lab) {
        self.slots.push(slot as u32);
        for a in 0..3 {
            self.position[a].push(position[a]);
            self.normal[a].push(normal[a]);
            self.lab[a].push(lab[a]);
        }
    }

    /// The colour of candidate `j`.
    pub fn lab(&self, j: usize) -> Lab {
        [self.lab[0][j], self.lab[1][j], self.lab[2][j]]
    }

    /// Takes candidate `j` out of every later scan (its position becomes NaN).
    pub fn retire(&mut self, j: usize) {
        self.position[0][j] = f32::NAN;
    }

    /// The `i`-th candidate the last [`Self::scan`] passed.
    pub fn passed(&self, i: usize) -> usize {
        self.passed[i] as usize
    }

    /// Counts the candidates of `range` that pass the three criteria from a member at `p`
    /// with reference normal `n`, class colour `mean` and squared colour threshold
    /// `max_delta_e2` (no NaN passes); they are then [`Self::passed`] `0..count`.
    pub fn scan(
        &mut self,
        range: Range<usize>,
        criteria: &Criteria,
        p: [f32; 3],
        n: [f32; 3],
        mean: Lab,
        max_delta_e2: f32,
    ) -> usize {
        if self.passed.len() < range.len() {
            self.passed.resize(range.len(), 0);
        }
        let start = range.start;
        let [x, y, z] = self.position.each_ref().map(|c| &c[range.clone()]);
        let [nx, ny, nz] = self.normal.each_ref().map(|c| &c[range.clone()]);
        let [l, a, b] = self.lab.each_ref().map(|c| &c[range.clone()]);
        let mut count = 0;
        for j in 0..x.len() {
            let d = [x[j] - p[0], y[j] - p[1], z[j] - p[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let e = [l[j] - mean[0], a[j] - mean[1], b[j] - mean[2]];
            let de2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            let cos = nx[j] * n[0] + ny[j] * n[1] + nz[j] * n[2];
            let along = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
            let ok = (d2 <= criteria.radius2)
                & (de2 <= max_delta_e2)
                & (cos >= criteria.min_normal_cos)
                & (along * along <= criteria.max_plane_sin2 * d2);
            self.passed[count] = (start + j) as u32;
            count += usize::from(ok);
        }
        count
    }
}
