//! Starting, steering and finishing a propagation from the workspace.

use std::sync::mpsc::TryRecvError;

use super::Workspace;
use crate::ui::jobs::propagation::{PropagationInput, PropagationJob, PropagationMessage};
use crate::ui::propagate_panel::PanelAction;

impl Workspace {
    pub(super) fn panel_action(&mut self, ctx: &egui::Context, action: PanelAction) {
        match action {
            PanelAction::Run => self.start_propagation(ctx),
            PanelAction::TogglePause => {
                if let Some(job) = &self.panel.job {
                    let paused = !job.control.is_paused();
                    job.control.set_paused(paused);
                    self.status = if paused {
                        "propagation paused"
                    } else {
                        "propagation resumed"
                    }
                    .into();
                }
            }
            PanelAction::Cancel => {
                if let Some(job) = &self.panel.job {
                    job.control.cancel();
                    self.status = "cancelling after this wave…".into();
                }
            }
        }
    }

    /// Projects every accepted mask into the cloud and grows the labels on a worker.
    pub fn start_propagation(&mut self, ctx: &egui::Context) {
        if self.panel.running() {
            return;
        }
        if self.scene.cloud.is_none() {
            self.status = "the scene has no point cloud".into();
            return;
        }
        let input = PropagationInput {
            scene: self.scene.clone(),
            annotations: self.doc.annotations.clone(),
            seed: self.doc.propagation_seed(),
            params: self.panel.controls.params(self.gsd_m),
            min_wave: self.panel.controls.min_wave(),
        };
        let wake = ctx.clone();
        match PropagationJob::spawn(input, move || wake.request_repaint()) {
            Ok(job) => {
                self.preview = Some(self.doc.propagation_seed());
                self.view3d
                    .labels_changed(Some(0..self.doc.point_labels.class.len()));
                self.panel.job = Some(job);
                self.panel.wave = 0;
                self.panel.counts.clear();
                self.panel.error = None;
                self.status = "projecting the masks into the cloud…".into();
            }
            Err(e) => self.status = format!("could not start propagation: {e}"),
        }
    }

    pub(super) fn poll_propagation(&mut self) {
        loop {
            let Some(job) = &self.panel.job else {
                return;
            };
            let message = match job.messages.try_recv() {
                Ok(m) => m,
                Err(TryRecvError::Empty) => return,
                Err(TryRecvError::Disconnected) => {
                    self.panel.job = None;
                    self.preview = None;
                    self.panel.error = Some("the propagation worker stopped".into());
                    return;
                }
            };
            match message {
                PropagationMessage::Wave {
                    wave,
                    changed,
                    class_counts,
                } => {
                    if let Some(preview) = self.preview.as_mut() {
                        let mut lo = usize::MAX;
                        let mut hi = 0;
                        for (i, class) in changed {
                            let i = i as usize;
                            if let Some(c) = preview.class.get_mut(i) {
                                *c = class;
                                lo = lo.min(i);
                                hi = hi.max(i + 1);
                            }
                        }
                        if lo < hi {
                            self.view3d.labels_changed(Some(lo..hi));
                        }
                    }
                    self.panel.wave = wave;
                    self.panel.counts = class_counts;
                    self.status = format!("growing: wave {wave}");
                    self.overlay_dirty |= self.tools.show_points;
                }
                PropagationMessage::Done(result) => {
                    self.panel.job = None;
                    self.preview = None;
                    match result {
                        Ok(done) => {
                            let (labels, report) = *done;
                            let cancelled = report.growing.as_ref().is_some_and(|g| g.cancelled);
                            let waves = report.growing.as_ref().map_or(0, |g| g.waves);
                            let edit = self.doc.set_point_labels(labels, "propagate");
                            self.status = format!(
                                "{} {} points from the photos, grown in {waves} waves{}",
                                if cancelled {
                                    "cancelled:"
                                } else {
                                    "propagated"
                                },
                                report.projected,
                                if cancelled { " (kept)" } else { "" }
                            );
                            self.panel.summary = Some(report.summary);
                            self.record(edit);
                            self.view3d
                                .labels_changed(Some(0..self.doc.point_labels.class.len()));
                        }
                        Err(e) => {
                            self.view3d
                                .labels_changed(Some(0..self.doc.point_labels.class.len()));
                            self.status = format!("propagation failed: {e}");
                            self.panel.error = Some(e);
                        }
                    }
                    return;
                }
            }
        }
    }
}
