//! The Propagate panel: growth thresholds, the run / pause / cancel buttons, live wave
//! counts while the worker grows the labels, and afterwards seed 002's Table 2 (points
//! labelled from the images vs after growing, per class) and what the run warns about.

use std::time::Duration;

use crate::algo::growing::GrowingParams;
use crate::algo::propagate::{Criteria, PropagateParams};
use crate::algo::summary::PropagationSummary;
use crate::model::LabelSet;

use super::jobs::propagation::PropagationJob;

/// The growth settings the user can change (the criteria's angles, the radius, and seed
/// 002's criteria for comparison).
#[derive(Clone, Debug, PartialEq)]
pub struct GrowthControls {
    /// Search radius in GSDs.
    pub radius_gsd: f32,
    /// Criterion 1, degrees.
    pub normal_angle_deg: f32,
    /// Criterion 2, degrees.
    pub plane_angle_deg: f32,
    /// Seed 002's colour criterion, CIE76 ΔE (used with `seed002_criteria`).
    pub delta_e: f32,
    /// Grow by seed 002's three criteria instead of SPEC §4.4's.
    pub seed002_criteria: bool,
    /// Shortest display time per wave, milliseconds.
    pub wave_ms: u64,
}

impl Default for GrowthControls {
    fn default() -> Self {
        let g = GrowingParams::default();
        Self {
            radius_gsd: g.radius_gsd_factor,
            normal_angle_deg: g.max_normal_angle_deg,
            plane_angle_deg: g.max_plane_angle_deg,
            delta_e: g.max_delta_e,
            seed002_criteria: false,
            wave_ms: 40,
        }
    }
}

impl GrowthControls {
    /// The propagation parameters for a scene of GSD `gsd_m`.
    pub fn params(&self, gsd_m: f64) -> PropagateParams {
        let mut params = PropagateParams::default();
        params.growing.gsd_m = gsd_m as f32;
        params.growing.radius_gsd_factor = self.radius_gsd;
        params.growing.max_normal_angle_deg = self.normal_angle_deg;
        params.growing.max_plane_angle_deg = self.plane_angle_deg;
        params.growing.max_delta_e = self.delta_e;
        if self.seed002_criteria {
            params.criteria = Criteria::Seed002;
        }
        params
    }

    /// The minimum time each wave stays on screen.
    pub fn min_wave(&self) -> Duration {
        Duration::from_millis(self.wave_ms)
    }
}

/// What the panel shows and runs.
#[derive(Default)]
pub struct PropagatePanel {
    /// Thresholds.
    pub controls: GrowthControls,
    /// The running job.
    pub job: Option<PropagationJob>,
    /// Photos mapped and to map, while the masks are mapped.
    pub mapping: Option<(usize, usize)>,
    /// The last wave seen.
    pub wave: usize,
    /// Estimated fraction of the growth done after the last wave (`None`: none yet).
    pub estimate: Option<f32>,
    /// Class counts after the last wave.
    pub counts: Vec<(u16, usize)>,
    /// The last finished run's Table 2.
    pub summary: Option<PropagationSummary>,
    /// The last failure.
    pub error: Option<String>,
    /// What the last finished run warned about.
    pub warnings: Vec<String>,
}

/// What the user pressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PanelAction {
    /// Start (or re-run) propagation.
    Run,
    /// Pause or resume.
    TogglePause,
    /// Stop after this photo (mapping) or wave (growth).
    Cancel,
}

impl PropagatePanel {
    /// Where growth stands, in words: the wave and the estimated share done. Growth has
    /// no known total, so the share is a forecast from the shrinking waves, said to be
    /// one.
    pub fn growth_status(&self) -> String {
        match self.estimate {
            Some(fraction) => format!(
                "growing: wave {}, about {:.0} % (forecast from the shrinking waves)",
                self.wave,
                fraction * 100.0
            ),
            None => format!("growing: wave {}", self.wave),
        }
    }

    /// Whether a propagation is running.
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// Draws the panel; returns the button pressed.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        labels: &LabelSet,
        can_run: bool,
    ) -> Option<PanelAction> {
        ui.heading("Propagate");
        let mut action = None;
        let c = &mut self.controls;
        ui.add_enabled_ui(self.job.is_none(), |ui| {
            ui.add(egui::Slider::new(&mut c.radius_gsd, 1.0..=20.0).text("radius (× GSD)"));
            ui.add(egui::Slider::new(&mut c.normal_angle_deg, 1.0..=90.0).text("normal angle (°)"));
            ui.add(egui::Slider::new(&mut c.plane_angle_deg, 1.0..=90.0).text("plane angle (°)"));
            ui.checkbox(&mut c.seed002_criteria, "seed 002 criteria (ΔE threshold)")
                .on_hover_text(
                    "grow by a colour threshold, without the photos' evidence against a \
                     class (for comparison; floods low-contrast patches)",
                );
            ui.add_enabled(
                c.seed002_criteria,
                egui::Slider::new(&mut c.delta_e, 1.0..=60.0).text("colour ΔE"),
            );
            ui.add(egui::Slider::new(&mut c.wave_ms, 0..=500).text("ms per wave"));
        });
        ui.horizontal(|ui| match &self.job {
            None => {
                let run = ui
                    .add_enabled(can_run, egui::Button::new("Propagate (G)"))
                    .on_disabled_hover_text("accept a mask on a photo first");
                if run.clicked() {
                    action = Some(PanelAction::Run);
                }
            }
            Some(job) => {
                let label = if job.control.is_paused() {
                    "Resume"
                } else {
                    "Pause"
                };
                if ui.button(label).clicked() {
                    action = Some(PanelAction::TogglePause);
                }
                if ui.button("Cancel").clicked() {
                    action = Some(PanelAction::Cancel);
                }
            }
        });
        if let (Some(_), Some((done, total))) = (&self.job, self.mapping) {
            ui.add(
                egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                    .text(format!("mapping the masks: photo {done} of {total}")),
            );
        } else if self.job.is_some() {
            match self.estimate {
                Some(fraction) => {
                    ui.add(egui::ProgressBar::new(fraction).text(self.growth_status()));
                }
                None => {
                    ui.label(self.growth_status());
                }
            }
            for (class, count) in &self.counts {
                let name = labels.get(*class).map_or("?", |c| c.name.as_str());
                ui.label(format!("  {name}: {count} points"));
            }
        }
        if let Some(error) = &self.error {
            ui.colored_label(egui::Color32::from_rgb(255, 120, 100), error);
        }
        for warning in &self.warnings {
            ui.colored_label(
                egui::Color32::from_rgb(240, 190, 80),
                format!("Warning: {warning}"),
            );
        }
        if let Some(summary) = &self.summary {
            ui.separator();
            ui.label("Points per class (seed 002, Table 2)");
            egui::Grid::new("summary").striped(true).show(ui, |ui| {
                ui.strong("class");
                ui.strong("from images");
                ui.strong("after growing");
                ui.end_row();
                for row in &summary.rows {
                    ui.label(&row.name);
                    ui.label(row.from_images.to_string());
                    ui.label(row.after_growing.to_string());
                    ui.end_row();
                }
            });
        }
        action
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_map_onto_the_growth_parameters() {
        let controls = GrowthControls {
            radius_gsd: 7.0,
            normal_angle_deg: 15.0,
            plane_angle_deg: 25.0,
            delta_e: 9.0,
            seed002_criteria: true,
            wave_ms: 0,
        };
        let p = controls.params(0.004);
        assert_eq!(p.growing.gsd_m, 0.004);
        assert_eq!(p.growing.radius_gsd_factor, 7.0);
        assert_eq!(p.growing.max_normal_angle_deg, 15.0);
        assert_eq!(p.growing.max_plane_angle_deg, 25.0);
        assert_eq!(p.growing.max_delta_e, 9.0);
        assert_eq!(p.criteria, Criteria::Seed002);
        assert_eq!(
            GrowthControls::default().params(0.004).criteria,
            Criteria::Robust
        );
        assert_eq!(GrowthControls::default().radius_gsd, 5.0);
    }
}
