//! The frontier members near one fine cell, copied column by column (structure of
//! arrays) and grouped by class, so that a candidate tests them eight at a time and stops
//! at the first one that accepts it.

use std::ops::Range;

use super::{GrowingParams, NormalReference};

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

/// One frontier member: its class (index into the growing classes), position and normal
/// (its own in the frontier; the reference normal once gathered for a run).
#[derive(Clone, Copy)]
pub(super) struct Member {
    pub class: u16,
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// Frontier members by class: `runs` holds (class, index range), ascending class.
#[derive(Default)]
pub(super) struct Members {
    pub runs: Vec<(u16, Range<usize>)>,
    position: [Vec<f32>; 3],
    normal: [Vec<f32>; 3],
}

impl Members {
    /// Refills the set with the members of `sorted` (ordered by class) that `keep` accepts.
    pub fn fill(&mut self, sorted: &[Member], keep: impl Fn(&Member) -> bool) {
        self.runs.clear();
        for column in self.position.iter_mut().chain(&mut self.normal) {
            column.clear();
        }
        for m in sorted.iter().filter(|m| keep(m)) {
            let at = self.position[0].len();
            match self.runs.last_mut() {
                Some((class, range)) if *class == m.class => range.end = at + 1,
                _ => self.runs.push((m.class, at..at + 1)),
            }
            for a in 0..3 {
                self.position[a].push(m.position[a]);
                self.normal[a].push(m.normal[a]);
            }
        }
    }

    /// Whether no member is left.
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }

    /// Whether any member of `range` accepts a candidate at `q` with normal `nq` by the
    /// geometric criteria: within the radius, normals within the angle, and the expansion
    /// vector `q − member` within the plane angle of the member's reference plane.
    pub fn any_accepts(
        &self,
        range: Range<usize>,
        q: [f32; 3],
        nq: [f32; 3],
        c: &Criteria,
    ) -> bool {
        let [x, y, z] = self.position.each_ref().map(|col| &col[range.clone()]);
        let [nx, ny, nz] = self.normal.each_ref().map(|col| &col[range.clone()]);
        let mut start = 0;
        while start < x.len() {
            let end = (start + 8).min(x.len());
            let mut any = false;
            for j in start..end {
                let d = [q[0] - x[j], q[1] - y[j], q[2] - z[j]];
                let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let cos = nq[0] * nx[j] + nq[1] * ny[j] + nq[2] * nz[j];
                let along = d[0] * nx[j] + d[1] * ny[j] + d[2] * nz[j];
                any |= (d2 <= c.radius2)
                    & (cos >= c.min_normal_cos)
                    & (along * along <= c.max_plane_sin2 * d2);
            }
            if any {
                return true;
            }
            start = end;
        }
        false
    }
}
